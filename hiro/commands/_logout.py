"""Shared by the commands that write a ``hiro-log/1`` log (``simulate``, ``import``).

A log is two files, ``LOG.csv`` and its sidecar ``LOG.json`` (:func:`hiro.logfile.sidecar_path`).
Both are checked before any long work: neither may be one of the command's inputs (``hiro import
bam X.json --out X.csv`` would write the sidecar over the raw BAM file), an existing log is only
replaced with ``--force``, and an existing ``LOG.json`` is only replaced when it is that log's own
sidecar (``LOG.csv`` exists and the JSON says ``"format": "hiro-log/1"``), never a file that
merely has the same stem (``notes.json`` beside a new ``notes.csv``).
"""

from __future__ import annotations

import json
from pathlib import Path

from hiro.errors import HiroInputError, OutputExistsError


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def _is_log_sidecar(side: Path) -> bool:
    """True when ``side`` is a ``hiro-log/1`` sidecar (a JSON object with that ``format``)."""
    try:
        doc = json.loads(side.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return False
    return isinstance(doc, dict) and doc.get("format") == "hiro-log/1"


def check_log_outputs(out: Path, force: bool, inputs: tuple[str | Path, ...] = ()) -> None:
    """Raise :class:`HiroInputError` when writing the log ``out`` (and its sidecar) would lose a
    file this command did not create (module docstring)."""
    from hiro.logfile import sidecar_path

    side = sidecar_path(out)
    if out.suffix.lower() == ".json" or _same_file(out, side):
        raise HiroInputError(f"--out {out}: a log is a .csv file (its sidecar {side.name} is written beside it)")
    for src in inputs:
        src = Path(src)
        for what, p in (("log", out), ("sidecar", side)):
            if _same_file(p, src):
                raise HiroInputError(f"--out {out}: its {what} {p} is the input file {src}; choose another --out")
    if out.exists() and not force:
        raise OutputExistsError(f"{out}: exists already (use --force to overwrite)")
    if side.exists():
        if side.is_dir():
            raise HiroInputError(f"--out {out}: its sidecar path {side} is a folder; choose another --out")
        if not out.exists() or not _is_log_sidecar(side):
            raise HiroInputError(f"--out {out}: {side} exists and is not this log's sidecar "
                                 f"(it would be overwritten); move it or choose another --out")


def new_log_path(out: str | Path, force: bool, inputs: tuple[str | Path, ...] = ()) -> Path:
    """The output path, checked before any long work (:func:`check_log_outputs`)."""
    out = Path(out)
    check_log_outputs(out, force, inputs)
    return out


def write_and_report(out: Path, log, summary: dict, line: str, as_json: bool) -> int:
    """Write ``log`` atomically (CSV + sidecar), then print ``summary`` as JSON or ``line``."""
    from hiro.logfile import write_log

    write_log(out, log)
    print(json.dumps(summary, indent=2) if as_json else line)
    return 0
