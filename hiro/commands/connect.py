"""``hiro connect TOOL``: which fingers must hold the tool, on which spheres, and how well.

Exit codes: 0 a finger set was chosen; 1 no finger set works (the reasons are printed);
2 bad input (one line naming the file or argument).
"""

from __future__ import annotations

import json


def _run(args) -> int:
    from hiro.analyses.connect import analyse, format_result
    from hiro.progress import Progress

    from hiro.checks import parse_finger_list
    from hiro.outputs import check_output

    from hiro.analyses.region import check_poses
    from hiro.checks import check_seed

    check_poses(args.poses)
    check_seed(args.seed)
    fingers = parse_finger_list(args.fingers)
    if args.html is not None:
        check_output(args.html, "--html", force=args.force, suffixes=(".html", ".htm"))
    res = analyse(args.tool, poses=args.poses, fingers=fingers, variant=args.variant, seed=args.seed,
                  min_reach=args.min_reach,
                  progress=Progress(f"connect {args.tool}", enabled=True if args.progress else None))
    if args.json:
        print(json.dumps(res.as_json(), indent=2))
    else:
        print(format_result(res, all_sets=args.all))
    if args.view or args.html:
        if res.chosen is None:
            print("nothing to view: no finger set works")
        else:
            from hiro.viewer.show import show_connection
            path = show_connection(args.tool, res.chosen.assignment, html=args.html, force=args.force)
            if args.html:
                print(f"wrote {path}")
    return 0 if res.chosen is not None else 1


def register(sub) -> None:
    p = sub.add_parser("connect", help="connection analysis: pick the finger set that holds a tool",
                       description=__doc__)
    p.add_argument("tool", help="built-in tool (knife, tweezers) or a tool .urdf path (with its .toml sidecar)")
    p.add_argument("--poses", type=int, default=200, help="poses of the working region to evaluate (default 200; pose 0 is nominal)")
    p.add_argument("--fingers", default=None, help="restrict the finger pool, e.g. thumb,index,middle,ring")
    p.add_argument("--variant", default="E", choices=["A", "B", "C", "D", "E"], help="W_A variant for PI (default E)")
    p.add_argument("--seed", type=int, default=0, help="seed of the working-region sampler")
    p.add_argument("--min-reach", type=float, default=0.95,
                   help="reject a set reachable at fewer than this fraction of the poses (default 0.95)")
    p.add_argument("--all", action="store_true", help="list every set and assignment, not a digest")
    p.add_argument("--json", action="store_true", help="print one JSON object (format hiro-connect/1)")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
    p.add_argument("--view", action="store_true", help="show the chosen set in meshcat")
    p.add_argument("--html", default=None, help="with --view: write a self-contained HTML file instead of serving")
    p.add_argument("--force", action="store_true", help="overwrite an existing --html file")
    p.set_defaults(func=_run)
