"""``hiro place TOOL``: search the tool's nominal pose in the hand frame for the finger sets that can
hold it (maximise the worst-case PI over the working region, every region pose reachable).

Seeded differential evolution whose population is evaluated on Dask (a local cluster with one
worker per core, or ``--scheduler ADDRESS``); the same seed gives the same pose whatever the
number of workers. Prints the best pose per finger set; ``--out SIDECAR`` writes a copy of the
tool's sidecar with the chosen ``[pose]`` (a new file; an existing one only with ``--force``),
and, when no URDF of the same stem sits beside it, a copy of the tool's URDF so that
``hiro connect SIDECAR`` finds the pair.

Exit codes: 0 a pose was found where a set holds the tool over the whole region; 1 none found;
2 bad input (one line naming the file or argument).
"""

from __future__ import annotations

import json


def add_cluster_arguments(p) -> None:
    p.add_argument("--workers", type=int, default=None, help="local Dask workers (default: one per core)")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--threads", action="store_true", help="local cluster of threads in this process (no worker processes)")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")


def check_fingers(text):
    """``--fingers``: None (all five) or a list of known fingers; an empty list is refused."""
    from hiro.checks import parse_finger_list
    from hiro.kinematics import check_finger

    fingers = parse_finger_list(text)
    for f in fingers or []:
        check_finger(f)
    return fingers


def plan_outputs(args, spec) -> dict:
    """The files the command will write, checked before any work."""
    from hiro.analyses.toolwrite import check_output

    if not args.out:
        return {}
    side = check_output(args.out, args.force, "--out", [spec.sidecar], suffixes=(".toml",))
    urdf = side.with_suffix(".urdf")
    out = {"sidecar": side}
    if urdf.exists():
        if urdf.resolve() != spec.urdf.resolve() and urdf.read_bytes() != spec.urdf.read_bytes():
            from hiro.errors import HiroInputError
            raise HiroInputError(f"--out {side}: {urdf.name} beside it is a different tool; choose another name")
    else:
        out["urdf"] = urdf
    return out


def _run(args) -> int:
    from hiro.checks import check_seed

    check_seed(args.seed)  # before any work (numpy refuses a negative seed with a traceback)
    from hiro.analyses.placement import format_place, place
    from hiro.analyses.search import open_client
    from hiro.analyses.toolwrite import sidecar_with_pose
    from hiro.atomic import write_atomic
    from hiro.progress import Progress
    from hiro.tooldesc import load_tool

    spec = load_tool(args.tool, require_pose=False)
    outs = plan_outputs(args, spec)
    fingers = check_fingers(args.fingers)
    with open_client(args.scheduler, args.workers, processes=not args.threads) as client:
        res = place(spec, client=client, fingers=fingers, variant=args.variant, seed=args.seed, poses=args.poses,
                    check_poses=args.check_poses, popsize=args.popsize, iterations=args.iterations,
                    span_mm=args.span_mm, rot_span_deg=args.rot_span_deg,
                    progress=Progress(f"place {spec.name}", enabled=True if args.progress else None))
    found = res.best["fingers"] is not None
    written = []
    if outs and found:
        note = (f"found by `hiro place` (seed {args.seed}): {','.join(res.best['fingers'])}, worst-case PI "
                f"{res.best['pi']:.4f} over {args.check_poses} region poses")
        text = sidecar_with_pose(spec.sidecar.read_text(encoding="utf-8"), res.T, note)
        written.append(str(write_atomic(outs["sidecar"], text)))
        if "urdf" in outs:
            written.append(str(write_atomic(outs["urdf"], spec.urdf.read_bytes())))
    return report(args, res, format_place(res), written, outs, found,
                  "nothing written: no pose holds the tool over the whole region")


def report(args, res, table: str, written: list[str], outs: dict, ok: bool, failure: str) -> int:
    """What `place` and `design` print: the JSON (with the files written) or the table, the files
    written, and ``failure`` when outputs were asked for but nothing passed; exit 0 if ``ok`` else 1."""
    if args.json:
        d = res.as_json()
        d["written"] = written
        print(json.dumps(d, indent=2))
    else:
        print(table)
        for w in written:
            print(f"wrote {w}")
        if outs and not ok:
            print(failure)
    return 0 if ok else 1


def register(sub) -> None:
    p = sub.add_parser("place", help="search the tool's nominal pose in the hand (parallel on Dask)",
                       description=__doc__)
    p.add_argument("tool", help="built-in tool (knife, tweezers) or a tool .urdf path (its sidecar may lack [pose])")
    p.add_argument("--fingers", default=None, help="restrict the finger pool, e.g. thumb,index,middle,ring")
    p.add_argument("--out", default=None, help="write the sidecar with the chosen [pose] to this .toml")
    p.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    p.add_argument("--seed", type=int, default=0, help="seed of the search and of the region draws (default 0)")
    p.add_argument("--poses", type=int, default=12, help="region poses per candidate during the search (default 12)")
    p.add_argument("--check-poses", type=int, default=200,
                   help="region poses of the final check, as `hiro connect --poses` (default 200)")
    p.add_argument("--popsize", type=int, default=24, help="population size (default 24)")
    p.add_argument("--iterations", type=int, default=15, help="generations (default 15)")
    p.add_argument("--span-mm", type=float, default=None,
                   help="position bounds around the start, ± mm (default 40 with a [pose], 80 without)")
    p.add_argument("--rot-span-deg", type=float, default=180.0, help="rotation-vector bounds, ± deg (default 180)")
    p.add_argument("--variant", default="E", choices=["A", "B", "C", "D", "E"], help="W_A variant for PI (default E)")
    p.add_argument("--json", action="store_true", help="print one JSON object (format hiro-design/1)")
    add_cluster_arguments(p)
    p.set_defaults(func=_run)
