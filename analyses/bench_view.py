"""``hiro bench view``: building the meshcat playback of a 5 s log (target: under 2 s).

The log is a passive simulation of the assembled model (:func:`passive_log`: HIRO III holding the
knife, gravity on, joint damping only, 1 kHz, every robot joint and fingertip sensor logged),
written with :func:`hiro.logfile.write_log` and read back. Timed, ``--repeat`` times each
(median reported):

* ``read+model``: :func:`hiro.viewer.load_log` (CSV parse + assembly of the named model);
* ``build``: :func:`hiro.viewer.log_animation` (DART forward kinematics and the tool pose through
  the loop closures at every display frame, arrow poses, meshcat animation tracks);
* ``send``: scene objects + animation sent to a running meshcat server;
* ``total``: read + build + send, the figure the 2 s target is about;
* ``html export``: meshcat's static export of that scene (``--html``), reported apart.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

DESCRIPTION = "meshcat playback of a 5 s log: read, build, send (median of --repeat runs; target < 2 s)"


def passive_log(path: str | Path, duration: float = 5.0, *, tool: str = "knife", dt: float = 1e-3,
                fingers=None) -> Path:
    """Simulate the assembled model passively for ``duration`` [s] (gravity, joint damping, no
    control) and write it as a ``hiro-log/1`` log at ``path`` (+ sidecar); returns ``path``.
    Columns: ``t``, ``q:<joint>`` for every robot DOF, ``f:<finger>_sensor`` for every finger."""
    from hiro.assembly import assemble
    from hiro.logfile import Log, write_log
    from hiro.robot import FINGERS

    asm = assemble(tool, fingers, time_step=dt)
    sk = asm.robot
    names = [sk.getDof(i).getName() for i in range(sk.getNumDofs())]
    steps = int(round(duration / dt))
    Q = np.empty((steps + 1, len(names)))
    sensors = [f"{f}_sensor" for f in FINGERS]
    F = np.empty((steps + 1, len(sensors), 3))
    for k in range(steps + 1):
        if k:
            asm.world.step()
        Q[k] = sk.getPositions()
        sf = asm.sensor_forces()
        F[k] = [sf[s] for s in sensors]
    side = {"model": f"hiro3+{tool}", "gravity": [0.0, 0.0, -9.81], "fingers": dict(asm.assignment),
            "source": f"passive simulation of the assembled model ({tool}), hiro.analyses.bench_view.passive_log",
            "notes": "simulated; no actuation (joint damping only)"}
    log = Log(t=np.arange(steps + 1) * dt, q={n: Q[:, i] for i, n in enumerate(names)},
              f={s: F[:, i] for i, s in enumerate(sensors)}, sidecar=side)
    return write_log(path, log)


def add_arguments(parser) -> None:
    parser.add_argument("--duration", type=float, default=5.0, help="log length [s] (default 5)")
    parser.add_argument("--repeat", type=int, default=5, help="timed runs (default 5)")
    parser.add_argument("--fps", type=float, default=30.0, help="display frames per second (default 30)")


def run(args) -> dict:
    from hiro.viewer import MeshcatServer, load_log, log_animation
    from hiro.viewer.playback import draw_playback

    with tempfile.TemporaryDirectory() as tmp:
        csv = passive_log(Path(tmp) / "passive.csv", args.duration)
        t_read, t_build, t_send, t_html, frames = [], [], [], [], 0
        with MeshcatServer() as server:
            for _ in range(max(1, args.repeat)):
                t0 = time.perf_counter()
                log, model = load_log(csv)
                t1 = time.perf_counter()
                pb = log_animation(log, model, fps=args.fps)
                t2 = time.perf_counter()
                server.vis.delete()
                draw_playback(server.vis, pb)
                t3 = time.perf_counter()
                html_bytes = len(server.static_html())
                t_html.append(time.perf_counter() - t3)
                t_read.append(t1 - t0)
                t_build.append(t2 - t1)
                t_send.append(t3 - t2)
                frames = pb.info["frames"]
    total = [a + b + c for a, b, c in zip(t_read, t_build, t_send)]
    return {
        "log duration [s]": float(args.duration),
        "log samples": int(round(args.duration * 1000)) + 1,
        "display frames": int(frames),
        "read+model median [s]": statistics.median(t_read),
        "build median [s]": statistics.median(t_build),
        "send median [s]": statistics.median(t_send),
        "total median [s]": statistics.median(total),
        "html export median [s]": statistics.median(t_html),
        "html size [MB]": html_bytes / 1e6,
        "target total [s]": 2.0,
    }
