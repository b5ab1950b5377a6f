"""Benchmark of the connection analysis: ``hiro connect knife --poses 1000``.

Prints the wall time (median of ``--repeat`` runs, in process; the command-line start-up is
measured once separately) and set-evaluations per second, where one set-evaluation is one finger
set × one assignment × one pose. Target: all sets × assignments × 1000 poses in under 5 s.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

DESCRIPTION = "connection analysis: wall time of `hiro connect knife --poses 1000`, set-evaluations/s"


def add_arguments(p) -> None:
    p.add_argument("--tool", default="knife")
    p.add_argument("--poses", type=int, default=1000)
    p.add_argument("--repeat", type=int, default=3)


def run(args) -> dict:
    from hiro.analyses.connect import analyse

    times = []
    res = None
    for _ in range(args.repeat):
        t = time.perf_counter()
        res = analyse(args.tool, poses=args.poses)
        times.append(time.perf_counter() - t)
    n_sets = len(res.sets)
    med = statistics.median(times)
    exe = Path(sys.executable).with_name("hiro")
    t = time.perf_counter()
    subprocess.run([str(exe), "connect", args.tool, "--poses", str(args.poses), "--json"],
                   capture_output=True, check=False)
    cli = time.perf_counter() - t
    return {"tool": args.tool, "poses": args.poses, "sets_x_assignments": n_sets,
            "set_evaluations": n_sets * args.poses, "median_s": med, "min_s": min(times),
            "cli_wall_s": cli, "set_evaluations_per_s": n_sets * args.poses / med,
            "target_s": 5.0, "meets_target": cli < 5.0,
            "chosen": ",".join(res.chosen.fingers) if res.chosen else None}
