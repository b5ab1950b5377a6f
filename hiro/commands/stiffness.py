"""``hiro stiffness``: the displayable-stiffness sweep (the paper's Fig. 21) in simulation.

For D = 0, 5, ... (the 5 N·s/m step of the paper) up to ``--damping-max``, the largest virtual
stiffness K the force controller displays on the knife without sustained oscillation or loss of
contact (bisection on a ``--k-step`` grid), beside the 1-DOF sampled-wall theory's K_max(D)
(eigenvalues of the 1 kHz loop, :mod:`hiro.analyses.stiffness_theory`), the passivity bound
K < 2(b − D)/T and the ≈ 6 kN/m reported for the real device (see :mod:`hiro.analyses.stiffness`).
The plant runs ``--substeps`` DART steps per period (default 10).
"""

from __future__ import annotations

import argparse
import json

from hiro.errors import HiroInputError


def _run(args: argparse.Namespace) -> int:
    from hiro.analyses.stiffness import format_table, plot, sweep
    from hiro.params import value
    from hiro.progress import Progress

    from hiro.analyses.stiffness import TOOLS
    if args.tool not in TOOLS:
        raise HiroInputError(f"--tool {args.tool}: the stiffness sweep knows {', '.join(TOOLS)}")
    if args.substeps is not None and args.substeps < 1:
        raise HiroInputError(f"--substeps must be >= 1, got {args.substeps}")
    from hiro.control.controller import load_control_params

    C = load_control_params()
    dmax = float(value(C, "stiffness_sweep.damping_max")) if args.damping_max is None else args.damping_max
    if not (dmax >= 0) or not (args.damping_step > 0):
        raise HiroInputError(f"--damping-max must be >= 0 and --damping-step > 0, got {dmax}, {args.damping_step}")
    report = None
    if args.report:
        from hiro.analyses.control_report import check_report_dir
        report = check_report_dir(args.report, args.force)
    n = int(dmax // args.damping_step) + 1
    dampings = [i * args.damping_step for i in range(n)]
    res = sweep(dampings, k_step=args.k_step, k_max=args.k_max, fingers=args.fingers,
                duration=args.trial_duration, substeps=args.substeps, tool=args.tool,
                progress=None if args.quiet else Progress("stiffness"))
    if report is not None:
        from hiro.report_folder import write_report_folder

        def fill(tmp):
            plot(res, tmp / "stiffness.png")
            (tmp / "stiffness.json").write_text(json.dumps(res, indent=2, default=float), encoding="utf-8")
            (tmp / "stiffness.txt").write_text(format_table(res) + "\n", encoding="utf-8")

        write_report_folder(report, fill, command="hiro stiffness", force=args.force)
    if args.json:
        print(json.dumps(res, indent=2, default=float))
    else:
        print(format_table(res))
        if report is not None:
            print(f"wrote {report}/ (stiffness.png, stiffness.json, stiffness.txt)")
    return 0


def register(sub) -> None:
    p = sub.add_parser("stiffness", help="displayable-stiffness sweep (Fig. 21 analogue)", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tool", default="knife", help="knife (the blade tip on a surface) or tweezers (an object between the tips)")
    p.add_argument("--fingers", default=None, help="finger set; default: hiro connect's choice")
    p.add_argument("--damping-max", type=float, default=None, metavar="Ns/m", help="largest D (default 50, params/control.toml)")
    p.add_argument("--damping-step", type=float, default=5.0, metavar="Ns/m", help="D step (default 5, the paper's)")
    p.add_argument("--k-step", type=float, default=None, metavar="N/m", help="K grid step (default params/control.toml)")
    p.add_argument("--k-max", type=float, default=None, metavar="N/m", help="largest K tried")
    p.add_argument("--substeps", type=int, default=None, metavar="N",
                   help="plant sub-steps per 1 ms period (default 10, params/control.toml; 1: the plant of hiro simulate)")
    p.add_argument("--trial-duration", type=float, default=1.5, metavar="S", help="simulated seconds per (K, D) trial")
    p.add_argument("--report", default=None, metavar="DIR", help="write stiffness.png, stiffness.json, stiffness.txt into DIR")
    p.add_argument("--force", action="store_true", help="overwrite an existing report")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_run)
