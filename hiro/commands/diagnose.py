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


def _inputs(logs: list[str], heldout: list[str] | None, baseline: str | None = None) -> list[Path]:
    """The files the command reads: each log and its sidecar, the baseline (never overwritten)."""
    from hiro.logfile import sidecar_path

    out = []
    for p in list(logs) + list(heldout or []):
        out += [Path(p), sidecar_path(p)]
    if baseline:
        out.append(Path(baseline))
    return out


def _check_json_out(path: Path, force: bool, inputs: list[Path]) -> None:
    from hiro.errors import HiroInputError

    for src in inputs:
        if path.resolve() == src.resolve():
            raise HiroInputError(f"--json {path}: is the input file {src}; choose another output")
    if path.is_dir():
        raise HiroInputError(f"--json {path}: is a folder; name a file")
    if not path.resolve().parent.is_dir():
        raise HiroInputError(f"--json {path}: the parent folder {path.parent} does not exist; create it first")
    if path.exists() and not force:
        raise OutputExistsError(f"{path}: exists already (use --force to overwrite)")


def _run(args: argparse.Namespace) -> int:
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.analyses.diagnosis.report import (check_report_folder, diagnosis_json, summary_text, write_json,
                                               write_report)
    from hiro.errors import HiroInputError

    if args.max_causes < 0:
        raise HiroInputError(f"--max-causes must be >= 0, got {args.max_causes}")

    inputs = _inputs(args.log, args.heldout, args.baseline)
    if args.baseline is not None and not Path(args.baseline).is_file():
        raise HiroInputError(f"--baseline {args.baseline}: no such file")
    if args.report is not None:
        check_report_folder(args.report, force=args.force, inputs=inputs)
    if args.json not in (None, "-"):
        from hiro.outputs import check_output

        _check_json_out(Path(args.json), args.force, inputs)
        check_output(args.json, "--json", force=args.force)
    diag = diagnose(args.log if len(args.log) > 1 else args.log[0], args.model, heldout=args.heldout,
                    progress_on=not args.quiet, max_causes=args.max_causes, baseline=args.baseline)
    if args.json == "-":
        sys.stdout.write(diagnosis_json(diag))
    else:
        sys.stdout.write(summary_text(diag))
        if args.json:
            write_json(args.json, diag, force=args.force)
            print(f"wrote {args.json}")
    if args.report:
        folder = write_report(args.report, diag, force=args.force, inputs=inputs)
        print(f"wrote report {str(folder).rstrip('/')}/", file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


def register(sub) -> None:
    p = sub.add_parser("diagnose", help="what the simulation gets wrong in a log, the cause, the gain",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", metavar="LOG", nargs="+",
                   help="hiro-log/1 CSVs (sidecar LOG.json beside each) of one device: one model, one set of causes")
    p.add_argument("--model", metavar="URDF", default=None,
                   help="URDF (or built-in set-up: hiro3, hiro3+<tool>, bam-xl330); default: the sidecar's model")
    p.add_argument("--heldout", metavar="LOG2", nargs="+", default=None,
                   help="score on these logs of the same set-up instead of held-out blocks of LOG")
    p.add_argument("--baseline", metavar="PARAMS", default=None,
                   help="published parameters (a BAM M1 JSON) put into the DART model and scored on the same "
                        "held-out rows")
    p.add_argument("--report", metavar="DIR", default=None, help="write summary, plots and JSON into DIR")
    p.add_argument("--json", metavar="FILE", default=None, help="write the hiro-diagnosis/1 JSON (- for stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing report / JSON")
    p.add_argument("--max-causes", type=int, default=4, metavar="N", help="at most N causes (default 4)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=_run)
