"""``hiro simulate``: simulated experiments that write ``hiro-log/1`` logs.

``hiro simulate excitation``: the identification experiment (multi-sine on every joint under
joint-space control, see :mod:`hiro.simulate`).
``hiro simulate knife-press`` / ``tweezers-grasp``: the force controller (``hiro.control``) on the
simulated plant (``hiro.sim``) with the operator and a virtual environment
(``hiro.analyses.knife_press``, ``hiro.analyses.tweezers_grasp``).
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


def _controller_run(args: argparse.Namespace) -> int:
    import json as _json

    from hiro.control.qp import check_solver

    out = new_log_path(args.out, args.force)
    if not out.parent.is_dir():
        from hiro.errors import HiroInputError
        raise HiroInputError(f"--out {out}: parent folder {out.parent} does not exist")
    check_solver(args.solver)
    if args.report:
        from hiro.analyses.control_report import check_report_dir
        inputs = [out] + ([args.friction_comp] if args.friction_comp else [])
        check_report_dir(args.report, args.force, inputs=inputs)
    if args.friction_comp:
        from hiro.friction_table import load_friction_table
        load_friction_table(args.friction_comp)
    kw = dict(solver=args.solver, arm_qp=not args.no_arm_qp, fingers=args.fingers, stiffness=args.stiffness,
              damping=args.damping, friction_comp=args.friction_comp, progress=not args.quiet)
    if args.experiment == "knife-press":
        from hiro.analyses.knife_press import knife_press as run
    else:
        from hiro.analyses.tweezers_grasp import tweezers_grasp as run
    res = run(args.duration, args.seed, **kw)
    from hiro.logfile import write_log
    write_log(out, res.log)
    if args.report:
        from hiro.analyses.control_report import write_report
        write_report(args.report, res, args.experiment, force=args.force, inputs=inputs)
    summary = {"log": str(out), "sidecar": str(out.with_suffix(".json")), "rows": res.log.n,
               "report": args.report, "metrics": res.metrics, "events": res.events}
    if args.json:
        print(_json.dumps(summary, indent=2, default=float))
    else:
        print(f"wrote {out} ({res.log.n} rows)" + (f" and {args.report}/" if args.report else ""))
        for k, v in res.metrics.items():
            print(f"  {k:<26} {v:.6g}" if isinstance(v, float) else f"  {k:<26} {v}")
        for e in res.events:
            print(f"  event t = {e['t']:.3f} s: {e['kind']} {e.get('finger', '')}")
    return 0


def _controller_parser(ssub, name, help_, desc):
    e = ssub.add_parser(name, help=help_, description=desc)
    e.add_argument("--duration", type=float, default=6.0, metavar="S", help="duration [s] (default 6, at most 60)")
    e.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the sensor noise (same seed, same log)")
    e.add_argument("--out", required=True, metavar="LOG.csv", help="output log (sidecar LOG.json beside it)")
    e.add_argument("--solver", default="daqp", metavar="NAME", help="QP solver: daqp (default), osqp, quadprog, proxqp")
    e.add_argument("--no-arm-qp", action="store_true", help="hold the arm still (no manipulability optimisation)")
    e.add_argument("--fingers", default=None, help="finger set (comma list in contact order); default: hiro connect's choice")
    e.add_argument("--stiffness", type=float, default=None, metavar="N/m", help="environment stiffness (default from params/control.toml)")
    e.add_argument("--damping", type=float, default=None, metavar="Ns/m", help="environment damping")
    e.add_argument("--friction-comp", default=None, metavar="FILE", help="enable friction compensation with this look-up table (TOML)")
    e.add_argument("--report", default=None, metavar="DIR", help="write PNGs (forces, PI, tracking) and metrics.json into DIR")
    e.add_argument("--force", action="store_true", help="overwrite an existing log / report")
    e.add_argument("--quiet", action="store_true", help="no progress on stderr")
    e.add_argument("--json", action="store_true", help="print a JSON summary")
    e.set_defaults(func=_controller_run)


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
    _controller_parser(ssub, "knife-press", "force controller: press the knife into soft tissue and slide it",
                       "The operator presses the knife into a penalty surface and slides it; HIRO displays the "
                       "surface's force through the fingers (eq. 25) while the arm QP keeps the grasp well "
                       "conditioned (eqs. 26-27). Writes a hiro-log/1 log; hiro view LOG plays it back.")
    _controller_parser(ssub, "tweezers-grasp", "force controller: close the tweezers on an elastic object, hold, release",
                       "The operator closes the tweezers on an elastic object between the tips, holds and releases; "
                       "HIRO displays the object's reaction as the hinge torque. Writes a hiro-log/1 log.")
