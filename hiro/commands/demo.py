"""``hiro demo``: the main job on the two built-in tools (what ``make demo`` runs)."""

from __future__ import annotations


def _run(args) -> int:
    from hiro.analyses.connect import analyse, format_result
    from hiro.progress import Progress

    from hiro.analyses.region import check_poses

    check_poses(args.poses)
    code = 0
    for tool in ("knife", "tweezers"):
        print(f"==== hiro connect {tool} --poses {args.poses}")
        res = analyse(tool, poses=args.poses, progress=Progress(f"connect {tool}"))
        print(format_result(res))
        print()
        code = code or (0 if res.chosen else 1)
    return code


def register(sub) -> None:
    p = sub.add_parser("demo", help="connection analysis of the knife and the tweezers (make demo)",
                       description=__doc__)
    p.add_argument("--poses", type=int, default=200, help="poses of each working region (default 200)")
    p.set_defaults(func=_run)
