"""Serving a drawn scene until Ctrl-C, or writing it as one offline HTML file.

:func:`publish` starts a :class:`~hiro.viewer.server.MeshcatServer`, lets ``draw(vis)`` fill it,
then either

* ``html=FILE``: writes meshcat's static export (a self-contained page that renders from
  ``file://``, three.js included, no network) and stops the server; or
* serves: prints the URL and, with ``block=True``, waits until Ctrl-C; with ``block=False`` it
  returns the running server to the caller, who must ``close()`` it (tests do).

The server is killed on every way out: normal return, exception, Ctrl-C.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Callable

from hiro.atomic import write_atomic
from hiro.outputs import check_output

from .server import MeshcatServer


def write_html(path: str | Path, html: str, *, force: bool = False) -> Path:
    """Write ``html`` to ``path`` atomically (temp file + rename); returns the path. The path
    obeys :func:`hiro.outputs.check_output` (an existing file is replaced only with ``force``)."""
    path = check_output(path, "--html", force=force, suffixes=(".html", ".htm"))
    write_atomic(path, html)
    return path


def publish(draw: Callable, *, html: str | Path | None = None, block: bool = True, out=None,
            force: bool = False):
    """Draw into a fresh meshcat server and write, serve or hand it over (module docstring).

    ``draw(vis)`` receives the ``meshcat.Visualizer``. Returns the written :class:`Path` with
    ``html``; ``None`` after serving with ``block``; else the running :class:`MeshcatServer`.
    ``out``: where the URL is printed (default stdout). ``force``: replace an existing ``html``.
    """
    if html is not None:
        check_output(html, "--html", force=force, suffixes=(".html", ".htm"))  # before any work
    out = sys.stdout if out is None else out
    server = MeshcatServer()
    try:
        draw(server.vis)
        if html is not None:
            return write_html(html, server.static_html(), force=force)
        print(f"meshcat: {server.url}", file=out, flush=True)
        if not block:
            handed_over, server = server, None
            return handed_over
        print("serving; press Ctrl-C to stop", file=out, flush=True)
        while server.alive:
            time.sleep(0.2)
        raise RuntimeError(f"the meshcat server stopped unexpectedly (exit code {server.proc.returncode})")
    except KeyboardInterrupt:
        return None
    finally:
        if server is not None:
            server.close()
