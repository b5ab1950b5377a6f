"""The closed loop of the force-controller experiments: plant and controller through
:class:`hiro.interface.Plant` only, recorded into a ``hiro-log/1`` log.

Row k of the log: t_k, the readings at t_k (``q``, ``dq``, ``f``), the command computed from them
and held from t_k to t_k+1 (``tau``, the torque the plant applied after its effort clip), ``qd``
(the arm's q_Ad; a joint held at its limit or an unused finger: its hold target; empty while a joint is under its force law), ``fd`` (the desired force of each
held finger, rotated into its sensor frame), and extra columns: ``pi``, ``w_a``, ``w_q`` (the
performance index of the held fingers over time), ``feasible`` (1/0: the distribution QP met
the equality within the limits), ``loop_error_mm`` (plant truth), ``F_env:x|y|z`` and
``F_felt:x|y|z`` [N, world] (what the environment computes and what the operator's hand receives),
``tau_env`` / ``tau_felt`` [N·m] for a tool joint (the tweezers' hinge), ``mode_position`` (number
of joints in position control). Events (a ball off its magnet, from the plant; a contact loss the
controller detected from its readings) go into the sidecar's ``events``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hiro.interface import POSITION
from hiro.logfile import Log
from hiro.progress import Progress
from hiro.robot import FINGERS


@dataclass
class Recording:
    log: Log
    split_ns: dict[str, np.ndarray] = field(default_factory=dict)
    events: list = field(default_factory=list)


def run_loop(plant, controller, duration: float, *, operator=None, scene=None, progress: bool = False,
             label: str = "simulating") -> Recording:
    """Run ``duration`` [s] of the closed loop; returns the log (not written) and the tick splits."""
    steps = int(round(duration / plant.dt))
    m = controller.m
    names = m.names
    nd = m.ndof
    n = m.n
    k_tool = m.k
    T = np.zeros(steps)
    Q = np.zeros((steps, nd)); V = np.zeros((steps, nd)); TAU = np.zeros((steps, nd)); QD = np.full((steps, nd), np.nan)
    F = np.zeros((steps, 5, 3)); FD = np.zeros((steps, n, 3))
    PI = np.zeros((steps, 3)); FEAS = np.zeros(steps); LOOP = np.zeros(steps); MODE = np.zeros(steps)
    FENV = np.zeros((steps, 3)); FFELT = np.zeros((steps, 3))
    TENV = np.zeros((steps, k_tool)); TFELT = np.zeros((steps, k_tool))
    split = {k: np.zeros(steps, np.int64) for k in ("model", "distribution", "arm_qp", "rest")}
    sidx = [FINGERS.index(f) for f in m.fingers]
    bar = Progress(label) if progress else None
    for k in range(steps):
        r = plant.read()
        cmd = controller.tick(r)
        rec = controller.rec
        plant.apply(cmd)
        T[k], Q[k], V[k], F[k] = r.t, r.q, r.dq, r.forces
        TAU[k] = plant.tau_applied
        QD[k, m.arm] = rec.q_Ad
        h = np.flatnonzero(cmd.mode == POSITION)
        if h.size:
            QD[k, h] = np.where(rec.held[h], controller.switch.q_hold[h], controller.q_posture[h])
        fw = rec.f_d @ m.R_wb.T
        for i, j in enumerate(sidx):
            FD[k, i] = m.R_ws_held[i].T @ fw[i]
        PI[k] = rec.pi, rec.w_a, rec.w_q
        FEAS[k] = 1.0 if rec.feasible else 0.0
        LOOP[k] = plant.loop_error() * 1e3
        MODE[k] = int(np.count_nonzero(rec.held))
        if scene is not None and hasattr(scene, "F_world"):
            FENV[k] = scene.F_world
        if operator is not None:
            FFELT[k] = operator.felt_force
            if k_tool:
                TFELT[k] = operator.felt_pinch
        if k_tool:
            TENV[k] = rec.F_env[6:]
        for key, v in rec.split_ns.items():
            split[key][k] = v
        if bar is not None and k % 100 == 0:
            bar(k, steps)
    if bar is not None:
        bar(steps, steps)
    if not np.all(np.isfinite(Q)):
        raise RuntimeError("the closed loop diverged (non-finite joint positions)")
    extra = {"pi": PI[:, 0], "w_a": PI[:, 1], "w_q": PI[:, 2], "feasible": FEAS, "loop_error_mm": LOOP,
             "mode_position": MODE}
    for a, ax in enumerate("xyz"):
        extra[f"F_env:{ax}"] = FENV[:, a]
        extra[f"F_felt:{ax}"] = FFELT[:, a]
    for j in range(k_tool):
        nm = m.tool.skel.getDof(6 + j).getName()
        extra[f"tau_env:{nm}"] = TENV[:, j]
        extra[f"tau_felt:{nm}"] = TFELT[:, j]
    qd = {nm: QD[:, i] for i, nm in enumerate(names) if np.any(np.isfinite(QD[:, i]))}  # empty while not commanded
    log = Log(t=T, q={nm: Q[:, i] for i, nm in enumerate(names)}, dq={nm: V[:, i] for i, nm in enumerate(names)},
              tau={nm: TAU[:, i] for i, nm in enumerate(names)}, qd=qd,
              f={f"{f}_sensor": F[:, j] for j, f in enumerate(FINGERS)},
              fd={f"{m.fingers[i]}_sensor": FD[:, i] for i in range(n)}, extra=extra)
    events = list(plant.events) + list(controller.events)
    return Recording(log, split, sorted(events, key=lambda e: e["t"]))


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")
