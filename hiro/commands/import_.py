"""``hiro import``: convert measured data from other formats into ``hiro-log/1``.

``hiro import bam FILE.json --out LOG.csv``: a BAM servo log (see :mod:`hiro.analyses.bam`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hiro.errors import OutputExistsError


def _bam(args: argparse.Namespace) -> int:
    from hiro.analyses.bam import import_bam
    from hiro.logfile import write_log

    out = Path(args.out)
    if out.exists() and not args.force:
        raise OutputExistsError(f"{out}: exists already (use --force to overwrite)")
    log = import_bam(args.file)
    write_log(out, log)
    seg = log.sidecar.get("segments", [])
    summary = {"log": str(out), "rows": log.n, "model": log.sidecar["model"], "segments": seg}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        extra = f", free swing {seg[0]['t0']:.3f}-{seg[0]['t1']:.3f} s" if seg else ""
        print(f"wrote {out} ({log.n} rows, model {summary['model']}{extra})")
    return 0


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
