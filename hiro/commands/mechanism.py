"""``hiro mechanism NAME ANALYSIS``: the source documents' other haptic devices, analysed by the
same engine (DART model with loop closures, ranks and singularities from SVDs, voxel workspace).

NAME: ``seven-dof-haptic`` (seed 000), ``two-dof-haptic`` (seed 002), ``urological-5dof``
(seed 003), or a mechanism ``.urdf`` with its TOML sidecar (``[mechanism]``, ``[[loops]]``,
``[workspace]``, ``[singularities]``; see ``hiro/mechanism.py``).

ANALYSIS: ``mobility`` (Grübler count from the model and the rank of the loop-closure Jacobian),
``workspace`` (voxels, convergence check halving the voxel; for seven-dof-haptic the
intersection of the two halves and the table of reconstruction assumptions), ``singularities``
(the documents' singular sets found numerically, condition-number sweep, J2, tau = J^T f).

``--json`` prints one object (``"format": "hiro-mechanism/1"``); ``--report DIR`` writes
``<analysis>.json``, ``<analysis>.txt`` and, for the workspace, ``workspace.png``.
"""

from __future__ import annotations

import argparse
import sys

from hiro.errors import HiroInputError


def _run(args: argparse.Namespace) -> int:
    from hiro.analyses.mech_run import check_report, dumps, run, summary, write_report
    from hiro.progress import Progress

    if args.report:
        check_report(args.report, args.analysis, force=args.force)
    if args.voxel is not None and not args.voxel > 0:
        raise HiroInputError(f"--voxel {args.voxel}: must be > 0 m")
    if args.samples is not None and not 1 <= args.samples <= 1000:
        raise HiroInputError(f"--samples {args.samples}: give 1..1000 random configurations per singular set")
    res, w = run(args.name, args.analysis, voxel=args.voxel, convergence=not args.no_convergence,
                 assumptions=not args.no_assumptions, samples=args.samples, progress=Progress(f"{args.analysis}"))
    if args.report:
        for p in write_report(args.report, res, w, force=args.force):
            print(f"wrote {p}", file=sys.stderr)
    print(dumps(res) if args.json else summary(res))
    return 0


def register(sub) -> None:
    p = sub.add_parser("mechanism", help="mobility, workspace, singularities of the documents' other haptic devices",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("name", metavar="NAME", help="seven-dof-haptic, two-dof-haptic, urological-5dof, or a mechanism .urdf")
    p.add_argument("analysis", metavar="ANALYSIS", help="mobility, workspace or singularities")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--report", metavar="DIR", default=None, help="write JSON, text and PNG into DIR (its parent must exist)")
    p.add_argument("--force", action="store_true", help="replace existing report files")
    p.add_argument("--voxel", type=float, default=None, metavar="M", help="workspace voxel edge [m] (default: the sidecar's, else 0.008)")
    p.add_argument("--no-convergence", action="store_true", help="workspace: skip the check at half the voxel")
    p.add_argument("--no-assumptions", action="store_true", help="seven-dof-haptic workspace: skip the assumptions table")
    p.add_argument("--samples", type=int, default=None, help="singularities: random configurations per singular set")
    p.set_defaults(func=_run)
