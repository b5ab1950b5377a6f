"""A minimal progress bar on stderr for long sweeps (shown only on a terminal, or when forced)."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, label: str, *, enabled: bool | None = None, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.label = label
        self.t0 = time.perf_counter()
        self._last = 0.0

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if done < total and now - self._last < 0.1:
            return
        self._last = now
        width = 30
        fill = int(width * done / max(total, 1))
        eta = (now - self.t0) / max(done, 1) * (total - done)
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (width - fill)}] {done}/{total} "
                          f"{now - self.t0:5.1f}s eta {eta:4.1f}s")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()
