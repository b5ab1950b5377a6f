"""``hiro diagnose LOG``: what the simulation gets wrong, the cause, the extended model, the gain.

Replays the log against the model (inverse dynamics, forward simulation, sensor forces), names the
causes from the candidate-effect library (fitted on one part, scored on a held-out part), extends
the DART model with them and measures the held-out gain. Prints a summary; ``--report DIR`` writes
text, plots and JSON; ``--json FILE`` writes the ``hiro-diagnosis/1`` document (``-`` for stdout).
See the README section "Diagnosis of measured data".
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hiro.errors import OutputExistsError


def _run(args: argparse.Namespace) -> int:
    from hiro.analyses.diagnose import diagnose
    from hiro.analyses.diagnose_report import diagnosis_json, summary_text, write_json, write_report
    from hiro.errors import HiroInputError

    if args.max_causes < 0:
        raise HiroInputError(f"--max-causes must be >= 0, got {args.max_causes}")

    for out in (args.report, args.json if args.json not in (None, "-") else None):
        if out is not None and Path(out).exists() and not args.force:
            raise OutputExistsError(f"{out}: exists already (use --force to overwrite)")
    diag = diagnose(args.log, args.model, heldout=args.heldout, progress_on=not args.quiet,
                    max_causes=args.max_causes)
    if args.json == "-":
        sys.stdout.write(diagnosis_json(diag))
    else:
        sys.stdout.write(summary_text(diag))
        if args.json:
            write_json(args.json, diag, force=args.force)
            print(f"wrote {args.json}")
    if args.report:
        write_report(args.report, diag, force=args.force)
        print(f"wrote report {args.report}/", file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


def register(sub) -> None:
    p = sub.add_parser("diagnose", help="what the simulation gets wrong in a log, the cause, the gain",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", metavar="LOG", help="a hiro-log/1 CSV (sidecar LOG.json beside it)")
    p.add_argument("--model", metavar="URDF", default=None,
                   help="URDF (or built-in set-up: hiro3, hiro3+<tool>, bam-xl330); default: the sidecar's model")
    p.add_argument("--heldout", metavar="LOG2", default=None,
                   help="score on this second log of the same set-up instead of the second half of LOG")
    p.add_argument("--report", metavar="DIR", default=None, help="write summary, plots and JSON into DIR")
    p.add_argument("--json", metavar="FILE", default=None, help="write the hiro-diagnosis/1 JSON (- for stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing report / JSON")
    p.add_argument("--max-causes", type=int, default=4, metavar="N", help="at most N causes (default 4)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=_run)
