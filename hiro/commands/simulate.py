"""``hiro simulate``: simulated experiments that write ``hiro-log/1`` logs.

``hiro simulate excitation``: the identification experiment (multi-sine on every joint under
joint-space control, see :mod:`hiro.simulate`). Further experiments (the force controller) are
added as sibling sub-commands of ``simulate``.
"""

from __future__ import annotations

import argparse

from hiro.commands._logout import new_log_path, write_and_report


def _excitation(args: argparse.Namespace) -> int:
    from hiro.simulate import simulate_excitation

    from hiro.outputs import check_output
    from hiro.simulate import check_excitation

    check_excitation(args.duration, args.dt, args.seed)  # the limits, before anything is written or built
    out = new_log_path(check_output(args.out, "--out", force=args.force), args.force)
    log = simulate_excitation(args.duration, args.seed, args.tool, dt=args.dt, progress=not args.quiet)
    summary = {"log": str(out), "sidecar": str(out.with_suffix(".json")), "rows": log.n,
               "joints": len(log.joints), "sensors": log.sensors, "model": log.sidecar["model"]}
    line = f"wrote {out} ({log.n} rows, {len(log.joints)} joints, {len(log.sensors)} sensors, model {summary['model']})"
    return write_and_report(out, log, summary, line, args.json)


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulated experiments writing hiro-log/1 logs",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ssub = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", required=True)
    e = ssub.add_parser("excitation", help="multi-sine identification experiment on every joint",
                        description="Every arm and finger joint follows a persistently exciting multi-sine "
                        "under joint-space control in the DART model; writes LOG.csv and LOG.json.")
    e.add_argument("--tool", default=None, help="tool held by thumb, index and middle (e.g. knife); default: HIRO alone")
    e.add_argument("--duration", type=float, required=True, metavar="S", help="duration [s]")
    e.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the multi-sine (same seed, same log)")
    e.add_argument("--dt", type=float, default=1e-3, metavar="S", help="time step and log period [s] (default 1e-3)")
    e.add_argument("--out", required=True, metavar="LOG.csv", help="output log (sidecar LOG.json beside it)")
    e.add_argument("--force", action="store_true", help="overwrite an existing log")
    e.add_argument("--quiet", action="store_true", help="no progress on stderr")
    e.add_argument("--json", action="store_true", help="print a JSON summary")
    e.set_defaults(func=_excitation)
