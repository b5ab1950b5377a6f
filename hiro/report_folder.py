"""One rule for report folders (``--report DIR``): a report never costs the user a file.

A report folder is written to a temporary sibling, closed with a marker file
(:data:`MARKER`, JSON: ``{"format": "hiro-report/1", "command": ..., "files": [...]}``) that
lists every file the command wrote, and renamed into place. Before any work is done,
:func:`check_report_folder` refuses (:class:`hiro.errors.HiroInputError`, one line):

* an empty name, the current folder or one of its parents (``--report .``);
* a folder that holds one of the command's inputs (``--report`` beside the log it reads);
* a missing parent folder (nothing is created above the report);
* a path that exists and is a file or a symbolic link;
* an existing folder that holds anything but a previous report (a folder whose names are all
  listed in its own marker): a folder the command did not create is never deleted;

and a previous report without ``force`` is :class:`hiro.errors.OutputExistsError`. An empty
folder the user made is filled in place, never removed. Replacing a previous report removes only
the files its marker lists; anything else that appeared there meanwhile is kept and the folder
left with it (the new report goes in beside, file by file).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

from hiro.errors import HiroInputError, OutputExistsError

MARKER = ".hiro-report.json"
FORMAT = "hiro-report/1"


def _listed(folder: Path) -> set[str] | None:
    """The file names a previous report's marker lists, or None when ``folder`` is not one."""
    try:
        doc = json.loads((folder / MARKER).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or not isinstance(doc.get("files"), list):
        return None
    return {str(n) for n in doc["files"]}


def is_previous_report(folder: str | Path) -> bool:
    """True when every entry of ``folder`` is a file listed by its own marker (or the marker)."""
    folder = Path(folder)
    listed = _listed(folder)
    if listed is None:
        return False
    for p in folder.iterdir():
        if p.name != MARKER and (p.name not in listed or not p.is_file() or p.is_symlink()):
            return False
    return True


def check_report_folder(folder: str | Path, *, force: bool = False, inputs: Iterable[str | Path] = (),
                        arg: str = "--report") -> Path:
    """Check ``folder`` as a report output (module docstring) before any work; returns it as a Path."""
    s = str(folder)
    if not s.strip():
        raise HiroInputError(f"{arg} {s!r}: empty; name a new folder for the report")
    folder = Path(s)
    a = f"{arg} {folder}"
    here = Path.cwd().resolve()
    real = folder.resolve()
    if real == here or real in here.parents:
        raise HiroInputError(f"{a}: is the current folder or one of its parents; name a new folder for the report")
    for src in inputs:
        src = Path(src).resolve()
        if real == src or real in src.parents:
            raise HiroInputError(f"{a}: holds the input {src.name}; name a new folder for the report")
    if not real.parent.is_dir():
        raise HiroInputError(f"{a}: the parent folder {folder.parent} does not exist; create it first")
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise HiroInputError(f"{a}: exists and is not a folder (a report is a folder); name a new folder")
    if folder.is_dir() and any(folder.iterdir()):
        if not is_previous_report(folder):
            raise HiroInputError(f"{a}: the folder holds files that are not a previous hiro report; "
                                 f"name a new or empty folder")
        if not force:
            raise OutputExistsError(f"{a}: exists already (use --force to replace the previous report)")
    return folder


def write_report_folder(folder: str | Path, fill: Callable[[Path], None], *, command: str, force: bool = False,
                        inputs: Iterable[str | Path] = (), arg: str = "--report") -> Path:
    """Write a report: ``fill(tmp)`` writes the files into a temporary folder, which is then
    marked and put in place under the rule of the module docstring. Returns the folder."""
    inputs = list(inputs)
    folder = check_report_folder(folder, force=force, inputs=inputs, arg=arg)
    tmp = Path(tempfile.mkdtemp(dir=folder.resolve().parent, prefix=f".{folder.name}.tmp."))
    try:
        fill(tmp)
        names = sorted(p.name for p in tmp.iterdir())
        (tmp / MARKER).write_text(json.dumps({"format": FORMAT, "command": command, "files": names}, indent=1) + "\n",
                                  encoding="utf-8")
        for p in tmp.iterdir():
            os.chmod(p, 0o644)
        os.chmod(tmp, 0o755)
        if not folder.exists():
            os.replace(tmp, folder)
            return folder
        # an empty folder the user made, or a previous report (checked above): file by file,
        # removing only what the previous marker lists
        old = _listed(folder) or set()
        for name in old - set(names):
            p = folder / name
            if p.is_file() and not p.is_symlink():
                p.unlink()
        for p in sorted(tmp.iterdir(), key=lambda p: p.name == MARKER):  # the marker last
            os.replace(p, folder / p.name)
        return folder
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
