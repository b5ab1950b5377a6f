"""Benchmark of the Dask-parallel searches: ``hiro design knife`` (each sphere in a 20 mm box) or
``hiro place knife``, the same search with 1 and with 2 local Dask workers.

Prints the wall time of each (cluster start-up included, and without it), the speed-up, and
whether both gave the same answer (same candidate vector and energy: the population is gathered
in order, so the worker count must not matter). Target: the knife search under 60 s with 2 workers.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

DESCRIPTION = "Dask scaling of `hiro design/place knife`: wall time with 1 and 2 workers, same result"


def add_arguments(p) -> None:
    p.add_argument("--tool", default="knife")
    p.add_argument("--search", choices=["design", "place"], default="design")
    p.add_argument("--contacts", default=None, help="design SPEC (default: each sphere in a 20 mm box)")
    p.add_argument("--workers", default="1,2", help="worker counts to compare (default 1,2)")
    p.add_argument("--popsize", type=int, default=24)
    p.add_argument("--iterations", type=int, default=15)
    p.add_argument("--seed", type=int, default=0)


def _box20(tool: str, folder: Path) -> Path:
    from hiro.tooldesc import load_tool

    spec = load_tool(tool)
    f = folder / "contacts_box20.toml"
    f.write_text("".join(f"[contacts.{c}]\nbox_mm = [20, 20, 20]\n" for c in spec.contacts))
    return f


def run(args) -> dict:
    import tempfile

    from hiro.analyses.search import open_client

    counts = [int(s) for s in str(args.workers).split(",") if s.strip()]
    out: dict = {"tool": args.tool, "search": args.search, "popsize": args.popsize, "iterations": args.iterations,
                 "seed": args.seed}
    answers = []
    with tempfile.TemporaryDirectory() as tmp:
        spec_file = args.contacts or (_box20(args.tool, Path(tmp)) if args.search == "design" else None)
        for n in counts:
            t0 = time.perf_counter()
            with open_client(workers=n) as client:
                t1 = time.perf_counter()
                if args.search == "design":
                    from hiro.analyses.design import design
                    r = design(args.tool, spec_file, client=client, seed=args.seed, popsize=args.popsize,
                               iterations=args.iterations)
                    key = (r.design["energy"], tuple(np.round(r.T.ravel(), 12)),
                           tuple(np.round(np.concatenate([v for _, v in sorted(r.positions.items())]), 12)))
                    out["max_force_before_N"] = r.baseline["max_fingertip_force"]
                    out[f"max_force_after_N_{n}w"] = r.design["max_fingertip_force"]
                    evals = r.search["evaluations"]
                else:
                    from hiro.analyses.placement import place
                    r = place(args.tool, client=client, seed=args.seed, popsize=args.popsize,
                              iterations=args.iterations)
                    key = (r.best["score"], tuple(np.round(r.T.ravel(), 12)))
                    out["pi_before"] = r.start["pi"] if r.start else None
                    out[f"pi_after_{n}w"] = r.best["pi"]
                    evals = r.search["evaluations"]
                t2 = time.perf_counter()
            out[f"wall_s_{n}w"] = t2 - t0
            out[f"search_s_{n}w"] = t2 - t1
            out[f"evaluations_per_s_{n}w"] = evals / (t2 - t1)
            answers.append(key)
    out["evaluations"] = evals
    out["same_result"] = all(a == answers[0] for a in answers)
    if len(counts) >= 2:
        out["speedup"] = out[f"wall_s_{counts[0]}w"] / out[f"wall_s_{counts[-1]}w"]
    if 2 in counts:
        out["target_s"] = 60.0
        out["meets_target"] = out["wall_s_2w"] < 60.0
    return out
