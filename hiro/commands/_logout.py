"""Shared by the commands that write a ``hiro-log/1`` log (``simulate``, ``import``)."""

from __future__ import annotations

import json
from pathlib import Path

from hiro.errors import OutputExistsError


def new_log_path(out: str | Path, force: bool) -> Path:
    """The output path, checked before any long work: an existing log is kept unless ``force``."""
    out = Path(out)
    if out.exists() and not force:
        raise OutputExistsError(f"{out}: exists already (use --force to overwrite)")
    return out


def write_and_report(out: Path, log, summary: dict, line: str, as_json: bool) -> int:
    """Write ``log`` atomically (CSV + sidecar), then print ``summary`` as JSON or ``line``."""
    from hiro.logfile import write_log

    write_log(out, log)
    print(json.dumps(summary, indent=2) if as_json else line)
    return 0
