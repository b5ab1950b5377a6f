"""``hiro import``: convert measured data from other formats into ``hiro-log/1``.

``hiro import bam FILE.json --out LOG.csv``: a BAM servo log (see :mod:`hiro.analyses.bam`).
"""

from __future__ import annotations

import argparse

from hiro.commands._logout import new_log_path, write_and_report


def _bam(args: argparse.Namespace) -> int:
    from hiro.analyses.bam import import_bam

    from hiro.outputs import check_output

    out = new_log_path(check_output(args.out, "--out", force=args.force), args.force, inputs=(args.file,))
    log = import_bam(args.file)
    seg = log.sidecar.get("segments", [])
    summary = {"log": str(out), "rows": log.n, "model": log.sidecar["model"], "segments": seg}
    extra = f", free swing {seg[0]['t0']:.3f}-{seg[0]['t1']:.3f} s" if seg else ""
    return write_and_report(out, log, summary, f"wrote {out} ({log.n} rows, model {summary['model']}{extra})",
                            args.json)


def register(sub) -> None:
    p = sub.add_parser("import", help="convert measured data into hiro-log/1",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    isub = p.add_subparsers(dest="format", metavar="FORMAT", required=True)
    b = isub.add_parser("bam", help="a BAM servo log (JSON)", description="Convert a BAM servo log (JSON) into "
                        "hiro-log/1 (CSV + sidecar): q, dq, qd of joint 'servo', tau 0 where the motor is off.")
    b.add_argument("file", metavar="FILE.json")
    b.add_argument("--out", required=True, metavar="LOG.csv")
    b.add_argument("--force", action="store_true", help="overwrite an existing log")
    b.add_argument("--json", action="store_true", help="print a JSON summary")
    b.set_defaults(func=_bam)
