"""Independent pieces of one computation on a second core, by ``fork``.

The diagnosis runs one BLAS thread (its linear algebra is thousands of small problems) and
``dartpy`` holds the GIL, so threads do not help; the machine this project is measured on has two
cores. :func:`split_map` computes ``[fn(x) for x in items]`` with every other item in a forked
child process, which has the parent's memory (copy on write: nothing is pickled on the way in)
and sends its results back through a pipe (pickled). The results are those of the serial loop,
bit for bit: each item is computed by the same code on the same data, only elsewhere.

Used where the pieces are large and independent: the two halves of a long log's number parsing
(:func:`hiro.logfile.read_log`); in the diagnosis the per-joint noise levels and the nominal and
extended forward replays (on the 60 s log of ``hiro bench diagnose`` 0.5 s, 0.45 s and 0.45 s
saved). Not the candidates: one effect (the Stribeck friction) is most of their time, and the
cogging candidates would send 60 MB back. Falls back to the serial loop when there is one core,
when ``fork`` is not available, when the environment variable :data:`WORKERS_ENV` is ``1``, and
when the child fails for any reason other than an exception in ``fn`` (which is raised in the
parent as it would have been serially): it dies, or its results do not pickle.
"""

from __future__ import annotations

import os
import pickle
import sys
from typing import Any, Callable, Sequence

#: ``HIRO_WORKERS=1`` turns the forked child off (``HIRO_WORKERS=2`` forces it on one core).
WORKERS_ENV = "HIRO_WORKERS"


def workers() -> int:
    """Processes :func:`split_map` uses: 2 when this process may run on two or more cores (or
    :data:`WORKERS_ENV` says 2), else 1."""
    env = os.environ.get(WORKERS_ENV, "").strip()
    if env:
        try:
            return 2 if int(env) >= 2 else 1
        except ValueError:
            return 1
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return 2 if n >= 2 else 1


class _ChildFailed(Exception):
    pass


def split_map(fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
    """``[fn(x) for x in items]``, the odd-indexed items computed in a forked child.

    ``fn`` must not depend on state it changes in the parent's process (the child's changes are
    lost, the parent's are not seen by the child after the fork): a pure function of its item and of
    data that exist before the call."""
    items = list(items)
    if len(items) < 2 or workers() < 2 or not hasattr(os, "fork"):
        return [fn(x) for x in items]
    try:
        theirs = _forked(fn, items[1::2])
    except OSError:
        return [fn(x) for x in items]
    try:
        mine = [fn(x) for x in items[0::2]]
    except BaseException:
        try:
            theirs()  # reap the child before the exception goes on
        except BaseException:  # noqa: BLE001
            pass
        raise
    try:
        got = theirs()
    except _ChildFailed:
        got = [fn(x) for x in items[1::2]]
    out = [None] * len(items)
    out[0::2], out[1::2] = mine, got
    return out


def _forked(fn: Callable[[Any], Any], items: list[Any]) -> Callable[[], list[Any]]:
    """Fork a child that computes ``[fn(x) for x in items]``; returns a function that waits for it
    and returns its results (or raises the exception ``fn`` raised there)."""
    r, w = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: compute, send, leave without running the parent's exit handlers
        code = 0
        try:
            os.close(r)
            try:
                payload = (True, [fn(x) for x in items])
            except BaseException as exc:  # noqa: BLE001 (sent to the parent, raised there)
                payload = (False, exc)
            try:
                data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
            except Exception:  # noqa: BLE001
                if payload[0]:
                    raise  # results that do not pickle: the parent computes them itself
                data = pickle.dumps((False, RuntimeError(repr(payload[1]))), protocol=pickle.HIGHEST_PROTOCOL)
            with os.fdopen(w, "wb") as f:
                f.write(data)
        except BaseException:  # noqa: BLE001
            code = 1
        finally:
            os._exit(code)
    os.close(w)

    def wait() -> list[Any]:
        with os.fdopen(r, "rb") as f:
            data = f.read()
        _, status = os.waitpid(pid, 0)
        if not data or not os.WIFEXITED(status) or os.WEXITSTATUS(status) != 0:
            raise _ChildFailed()
        try:
            ok, value = pickle.loads(data)
        except Exception as exc:  # noqa: BLE001
            raise _ChildFailed() from exc
        if not ok:
            raise value
        return value

    return wait
