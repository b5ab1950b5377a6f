"""The meshcat server subprocess, started so that it never outlives the viewer.

``meshcat.Visualizer()`` starts ``python -m meshcat.servers.zmqserver`` in its own session, so it
survives Ctrl-C and a killed script. :class:`MeshcatServer` starts the same server itself:

* with ``PR_SET_PDEATHSIG = SIGKILL`` (Linux), so the kernel kills it when this process dies,
  even by ``kill -9``;
* as a context manager whose exit (normal, exception, Ctrl-C) kills ``vis.window.server_proc``
  and waits for it; :meth:`close` is idempotent and also registered with :mod:`atexit`.

Inside, ``server.vis`` is an ordinary ``meshcat.Visualizer`` and ``server.url`` its web URL
(a free port chosen by the server, never a fixed one).
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import io
import os
import re
import signal
import subprocess
import sys

import meshcat
from meshcat.visualizer import ViewerWindow

from hiro.errors import HiroError


class ViewerServerError(HiroError):
    """The meshcat server did not start."""


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class MeshcatServer:
    """A meshcat server subprocess and a visualizer connected to it; see the module docstring."""

    def __init__(self, timeout: float = 20.0):
        env = dict(os.environ)
        env["PYTHONPATH"] = os.path.dirname(os.path.dirname(meshcat.__file__))
        self.proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env, start_new_session=True,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )
        atexit.register(self.close)
        try:
            zmq_url = self._read_line(r"^zmq_url=(.*)$")
            self.url = self._read_line(r"^web_url=(.*)$")
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                window = ViewerWindow(zmq_url=zmq_url, start_server=False, server_args=[])
            window.server_proc = self.proc
            self.vis = meshcat.Visualizer(window=window)
        except BaseException:
            self.close()
            raise

    def _read_line(self, pattern: str) -> str:
        while True:
            line = self.proc.stdout.readline().decode("utf-8", "replace").strip()
            m = re.match(pattern, line)
            if m:
                return m.group(1)
            if not line and self.proc.poll() is not None:
                raise ViewerServerError(f"the meshcat server exited with code {self.proc.returncode}")

    @property
    def alive(self) -> bool:
        return self.proc.poll() is None

    def static_html(self) -> str:
        """meshcat's static export: one self-contained HTML page with the current scene."""
        return self.vis.static_html()

    def close(self) -> None:
        """Kill the server subprocess and wait for it (idempotent)."""
        if self.proc.poll() is None:
            self.proc.kill()
        with contextlib.suppress(Exception):
            self.proc.wait(timeout=10)
        with contextlib.suppress(Exception):
            self.proc.stdout.close()
        atexit.unregister(self.close)

    def __enter__(self) -> "MeshcatServer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
