"""The one rule for output paths (``--out``, ``--json``, ``--html``, ``--report``), checked before
any work is done.

:func:`check_output` refuses, with one line naming the argument and the path
(:class:`~hiro.errors.HiroInputError`, exit code 2 on the command line):

* an empty path;
* a missing parent folder (outputs never create folders the user did not ask for);
* a file output that names an existing folder, or a folder output that names an existing file;
* an existing output without ``force`` (:class:`~hiro.errors.OutputExistsError`);
* a file name without one of ``suffixes`` (e.g. ``(".html", ".htm")``).

It never touches the file system. The writing itself goes through
:func:`hiro.atomic.write_atomic` (temporary file, then rename), so only the exact output named is
replaced, and only with ``--force``.
"""

from __future__ import annotations

from pathlib import Path

from hiro.errors import HiroInputError, OutputExistsError


def check_output(path: str | Path, arg: str, *, force: bool = False, folder: bool = False,
                 suffixes: tuple[str, ...] = ()) -> Path:
    """Check the output ``path`` given as command-line argument ``arg`` (e.g. ``"--html"``);
    ``folder=True`` for an output folder (``--report DIR``). Returns the path; raises
    :class:`HiroInputError` (one line) as listed in the module docstring."""
    s = str(path)
    if not s.strip():
        raise HiroInputError(f"{arg}: empty path; give a {'folder' if folder else 'file'} name")
    p = Path(s)
    if suffixes and not folder and p.suffix.lower() not in suffixes:
        raise HiroInputError(f"{arg} {p}: give a file name ending in {' or '.join(suffixes)}")
    if not folder and (p.is_dir() or s.endswith(("/", "\\"))):
        raise HiroInputError(f"{arg} {p}: is a folder; give a file name")
    if folder and p.exists() and not p.is_dir():
        raise HiroInputError(f"{arg} {p}: is a file, not a folder")
    parent = p.resolve().parent if folder else p.absolute().parent
    if not parent.exists():
        raise HiroInputError(f"{arg} {p}: folder {parent} does not exist (create it first)")
    if not parent.is_dir():
        raise HiroInputError(f"{arg} {p}: {parent} is not a folder")
    if p.exists() and not force:
        raise OutputExistsError(f"{arg} {p}: exists already (use --force to overwrite)")
    return p
