"""Replay of a log against a DART model: the data the diagnosis works on, inverse dynamics, forward
simulation and model-implied sensor forces.

**Setup.** :func:`resolve_model` turns the sidecar ``model`` key (or ``--model``) into a DART
skeleton: built-in set-ups are ``hiro3`` and ``hiro3+<tool>`` (HIRO III; the tool is not simulated,
its action enters through the measured fingertip forces) and ``bam-xl330`` (the one-joint servo
pendulum of ``params/bam_xl330_pendulum.urdf``); anything else is a URDF path (relative to the log).
A sensor ``<s>`` reads the force the robot applies on the environment, in the frame of link ``<s>``;
it acts on the robot (as ``−F``) at the origin of its *application link*: ``<finger>_seat`` (the
sphere centre) for HIRO's ``<finger>_sensor``, otherwise the sensor link itself. The reading is the
force transmitted through the sensor, so the bodies beyond it (the seat) are inside the
measurement: the replay skeleton makes them massless instead of counting them twice.

**Filtering (documented choice).** Positions are smoothed and differentiated with a Savitzky-Golay
filter (cubic, window :data:`SG_WINDOW_S` = 0.05 s but at least 21 samples, i.e. 0.105 s at
200 Hz) on the uniform time grid of
the log (an irregular log is first interpolated linearly onto its median step): ``q̂, q̇̂, q̈̂``.
The ``dq`` column is not used for the dynamics (it is often a differently filtered or quantised
estimate); ``τ̇`` (for the time-delay candidate) comes from the same filter applied to ``τ``. On a
passive log the analysed rows carry positions and velocities consistent with ``q̈̂``
(:func:`_consistent`, ``CONSISTENT_PASSIVE``); the forward replay starts from and compares with the
smoothed ``q̂, q̇̂`` (``full_q``, ``full_dq``).

**Rows.** Only rows where every joint torque is known (not empty) and that lie in the sidecar
``segments`` (all rows when absent) are analysed; rows where every joint is at rest
(``|q̇| <`` :data:`V_STILL` = 0.01 rad/s: static friction holds any torque there) are left out of
the fits, and on a passive log so are the rows within half a filter window of a velocity reversal
(:func:`_near_reversal`: the filter spreads the Coulomb friction's jump in q̈ there); at most :data:`MAX_ROWS` rows per part, evenly strided. The rows are split in time into
a *fit* part and a *held-out* part with half of the moving rows each; a single **passive** log
(a decaying free swing, where halves in time would put the large swings in one part and the small
ones in the other) is instead split into alternating blocks of :data:`BLOCK_S` = 0.5 s, each
held-out block forward-simulated from its own measured start; with a second log
(``--heldout``), that whole log is the held-out part.

**Inverse dynamics (replay a).** ``τ_ID = M(q) q̈ + h(q, q̇) + D q̇ + Σ_s J_sᵀ R_s F_s`` [N·m], shape
(n_rows, n_dof), from ``skeleton.computeInverseDynamics`` with the measured sensor forces as
external forces; the residual is ``r = τ_meas − τ_ID``.

**Forward simulation (replay b).** From the measured state ``(q̂, q̇̂)`` at a window start, ``World.step``
with the measured torques (zero-order hold; zero where the actuator is off) and measured sensor
forces; windows are the whole part when every analysed torque is zero (a passive swing), else
:data:`WINDOW_S` long (an actuated robot drifts open loop) (:func:`forward_windows`). Error
``q_sim − q̂`` [rad]. A two-mass joint (``corrections.rotor``: compliance, backlash) integrates its
rotor beside the skeleton (:func:`_coupling`, :func:`_rotor_step`, :func:`_rotor_start`), the world
sub-stepped to resolve the coupling.

**Sensor forces (replay c).** For each sensor, the joints on its own chain (ancestors of the sensor
not shared with another sensor) give ``F_implied − F_meas = (J_ownᵀ R)⁺ r_own`` [N], the force
that would make the torques consistent.
"""

from __future__ import annotations

import hashlib
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import dartpy as dart
import numpy as np
from scipy.signal import savgol_filter

from hiro.errors import HiroInputError
from hiro.logfile import Log

SG_WINDOW_S = 0.05
SG_ORDER = 3
SG_MIN_SAMPLES = 21
MAX_ROWS = 2000
#: Postures whose contact Jacobians :meth:`Replay.jacobians` remembers (oldest dropped first).
JACOBIAN_MEMO = 4
_JAC_MEMO: dict[tuple, dict[str, np.ndarray]] = {}
WINDOW_S = 0.25
#: Simulated time [s] of a part's forward replay at most (evenly chosen windows): 16 windows of
#: :data:`WINDOW_S` on an actuated log, the held-out part of any log up to 8 s whole. The forward
#: error is a figure of the report (and the judge of candidate sets on a passive log, whose swings are
#: shorter); on the 60 s HIRO III log of ``hiro bench diagnose`` 8 s of it cost 1.4 s of ~11 s.
MAX_FORWARD_S = 4.0
V_STILL = 0.01
BLOCK_S = 0.5
#: Phases (fractions of :data:`BLOCK_S`) of the alternating blocks of an actively driven log tried
#: by :func:`_block_phase`: a single wind-up of the controller (a saturation episode of 0.3 s)
#: otherwise falls in one block, and the held-out part never reaches the level it is to test
#: (adversarial draw 845101: the held-out part's largest |u| 0.27 N·m, the fit part's 0.59).
BLOCK_PHASES = (0.0, 0.2, 0.4, 0.6, 0.8)
#: Smallest ratio of the two parts' 99th percentiles of |τ| (:func:`_extremes_ratio`) kept at phase 0.
EXTREMES_BALANCE = 0.75

BUILTIN = {
    "hiro3": "HIRO III alone (hiro/data/hiro3.urdf)",
    "hiro3+<tool>": "HIRO III holding a tool; the tool acts through the measured fingertip forces",
    "bam-xl330": "the BAM XL330 servo pendulum (params/bam_xl330_pendulum.urdf)",
}


def progress(msg: str, enabled: bool) -> None:
    if enabled:
        print(f"  {msg}", file=sys.stderr, flush=True)


#: Gravity when the sidecar has no ``gravity`` key [m/s²].
GRAVITY = (0.0, 0.0, -9.81)


@dataclass
class Setup:
    """A model for replay: how to build the skeleton and where the sensors act."""

    name: str
    urdf: Path
    application: dict[str, str] = field(default_factory=dict)  # sensor link -> application link
    gravity: tuple = GRAVITY  # world gravity [m/s²], the sidecar's ``gravity``
    tool_pose: dict | None = None  # the sidecar's ``tool_pose`` (checked, reported; the tool acts through F)

    def skeleton(self):
        from hiro.model import load_skeleton

        sk = load_skeleton(self.urdf)
        sk.setGravity(np.asarray(self.gravity, float))  # inverse dynamics uses the skeleton's gravity
        return sk


#: Largest accepted |gravity| [m/s²] (a typo like -981 is refused).
MAX_GRAVITY = 100.0


def _vector(side_path, key: str, v, n: int) -> np.ndarray:
    try:
        a = np.asarray(v, float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (n,) or not np.isfinite(a).all():
        raise HiroInputError(f"{side_path}: key {key}: {v!r} is not a list of {n} finite numbers")
    return a


def sidecar_gravity(log) -> tuple:
    """The sidecar's ``gravity`` [m/s²] (3 numbers, |g| ≤ :data:`MAX_GRAVITY`), else :data:`GRAVITY`."""
    from hiro.logfile import sidecar_path

    side = log.sidecar or {}
    if "gravity" not in side:
        return GRAVITY
    where = sidecar_path(log.path) if log.path is not None else "sidecar"
    g = _vector(where, "gravity", side["gravity"], 3)
    if np.linalg.norm(g) > MAX_GRAVITY:
        raise HiroInputError(f"{where}: key gravity: |g| = {np.linalg.norm(g):.4g} m/s^2 is not plausible "
                             f"(at most {MAX_GRAVITY:g}; the unit is m/s^2)")
    return tuple(float(x) for x in g)


def sidecar_tool_pose(log) -> dict | None:
    """The sidecar's ``tool_pose`` checked: ``position`` (3) [m], ``quaternion_wxyz`` (4, unit norm)."""
    from hiro.logfile import sidecar_path

    side = log.sidecar or {}
    if "tool_pose" not in side:
        return None
    where = sidecar_path(log.path) if log.path is not None else "sidecar"
    tp = side["tool_pose"]
    if not isinstance(tp, dict) or set(tp) - {"position", "quaternion_wxyz"}:
        raise HiroInputError(f"{where}: key tool_pose: expected {{\"position\": [x, y, z], "
                             f"\"quaternion_wxyz\": [w, x, y, z]}}, got {tp!r}")
    pos = _vector(where, "tool_pose.position", tp.get("position", [0.0, 0.0, 0.0]), 3)
    quat = _vector(where, "tool_pose.quaternion_wxyz", tp.get("quaternion_wxyz", [1.0, 0.0, 0.0, 0.0]), 4)
    if abs(np.linalg.norm(quat) - 1.0) > 1e-3:
        raise HiroInputError(f"{where}: key tool_pose.quaternion_wxyz: norm {np.linalg.norm(quat):.6g}, "
                             f"a rotation quaternion has norm 1")
    return {"position": pos.tolist(), "quaternion_wxyz": quat.tolist()}


def resolve_model(log: Log, override: str | Path | None = None) -> Setup:
    """The set-up named by ``override`` (``--model``) or the sidecar ``model`` key (see module doc)."""
    from hiro.params import params_dir
    from hiro.robot import FINGERS, hiro_urdf_path

    spec = override if override is not None else log.sidecar.get("model")
    if spec is None:
        raise HiroInputError(f"{log.path}: the sidecar names no model; pass --model URDF "
                             f"(or a built-in set-up: {', '.join(BUILTIN)})")
    spec = str(spec)
    g, pose = sidecar_gravity(log), sidecar_tool_pose(log)
    if spec == "hiro3" or spec.startswith("hiro3+"):
        return Setup(spec, hiro_urdf_path(), {f"{f}_sensor": f"{f}_seat" for f in FINGERS}, g, pose)
    if spec == "bam-xl330":
        return Setup(spec, params_dir() / "bam_xl330_pendulum.urdf", {}, g, pose)
    p = Path(spec)
    if not p.is_absolute() and override is None and log.path is not None:
        p = Path(log.path).parent / p
    if not p.is_file():
        raise HiroInputError(f"model {spec!r}: no such URDF and not a built-in set-up ({', '.join(BUILTIN)})")
    return Setup(p.stem, p, {}, g, pose)


def sg_window(dt: float) -> int:
    """Savitzky-Golay window [samples]: :data:`SG_WINDOW_S`, at least :data:`SG_MIN_SAMPLES`, odd."""
    return max(SG_MIN_SAMPLES, int(round(SG_WINDOW_S / dt))) | 1


def _sg(x: np.ndarray, dt: float, deriv: int) -> np.ndarray:
    n = len(x)
    w = sg_window(dt)
    if n < w:
        w = n if n % 2 else n - 1
    if w <= SG_ORDER:
        raise HiroInputError(f"a run of only {n} analysable rows is too short to differentiate")
    return savgol_filter(x, w, SG_ORDER, deriv=deriv, delta=dt, axis=0, mode="interp")


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Contiguous True runs [a, b) of a boolean mask."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


@dataclass
class Data:
    """The analysed rows of a log, aligned with the model's DOF order.

    Arrays have shape (n, n_dof) unless noted: ``t`` (n,), ``q, dq, ddq`` (filtered), ``tau``,
    ``dtau`` (τ̇), ``F`` sensor -> (n, 3). ``fit`` / ``held`` are index arrays into the rows.
    ``full_*``: the whole analysable time series at the log rate (for forward replay).
    """

    joints: list[str]
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    dtau: np.ndarray
    F: dict[str, np.ndarray]
    fit: np.ndarray
    held: np.ndarray
    dt: float
    passive: bool
    full_t: np.ndarray
    full_q: np.ndarray
    full_dq: np.ndarray
    full_tau: np.ndarray
    full_F: dict[str, np.ndarray]
    t_split: float
    masks: dict | None = None  # part -> bool mask over the full series (interleaved blocks)
    n_analysable: int = 0  # moving rows in both parts before the even thinning to max_rows per part
    split: str = ""  # how the rows were split (halves in time, alternating blocks, the held-out log)
    split_warning: str | None = None  # what the split cannot separate, when it is unbalanced
    dwell: np.ndarray | None = None  # (n, n_dof) bool: a joint at rest for a while (:func:`_dwells`); None if passive

    def take(self, idx: np.ndarray) -> "Data":
        """A view of the rows ``idx`` (full series unchanged)."""
        g = lambda a: a[idx]  # noqa: E731
        return Data(self.joints, g(self.t), g(self.q), g(self.dq), g(self.ddq), g(self.tau), g(self.dtau),
                    {s: g(v) for s, v in self.F.items()}, np.arange(0), np.arange(0), self.dt, self.passive,
                    self.full_t, self.full_q, self.full_dq, self.full_tau, self.full_F, self.t_split, self.masks,
                    self.n_analysable, self.split, self.split_warning,
                    None if self.dwell is None else g(self.dwell))


GAP_S = 1.0


def concat_logs(fit: Log, held: Log) -> tuple[Log, float]:
    """One log of two experiments: ``held`` follows ``fit`` after a gap of :data:`GAP_S` [s].

    Returns the combined log and the split time (the first time of ``held``); forward replays
    restart at the gap, so each experiment is simulated from its own measured initial state.
    """
    shift = float(fit.t[-1] - held.t[0] + GAP_S)
    cat = lambda a, b: {k: np.concatenate([a[k], b[k]]) for k in a if k in b}  # noqa: E731
    segs = []
    for lg, dt in ((fit, 0.0), (held, shift)):
        s = lg.sidecar.get("segments") or [{"name": "all", "t0": float(lg.t[0]), "t1": float(lg.t[-1])}]
        segs += [{"name": x.get("name", ""), "t0": float(x.get("t0", lg.t[0])) + dt,
                  "t1": float(x.get("t1", lg.t[-1])) + dt} for x in s]
    side = dict(fit.sidecar)
    side["segments"] = segs
    log = Log(np.concatenate([fit.t, held.t + shift]), cat(fit.q, held.q), cat(fit.dq, held.dq),
              cat(fit.tau, held.tau), cat(fit.qd, held.qd), cat(fit.f, held.f), cat(fit.fd, held.fd), side, fit.path)
    return log, float(held.t[0] + shift)


def concat_many(logs: list[Log]) -> tuple[Log, list[float]]:
    """Several logs of one device as one, each after the previous with a gap of :data:`GAP_S`;
    returns the log and each part's first time (forward replays restart at every gap)."""
    out, starts = logs[0], [float(logs[0].t[0])]
    for lg in logs[1:]:
        out, t1 = concat_logs(out, lg)
        starts.append(t1)
    return out, starts


def prepare(log: Log, joints: list[str], *, max_rows: int = MAX_ROWS, split_at: float | None = None) -> Data:
    """Select, resample, filter and split the log (see the module docstring); ``split_at`` [s]
    fixes the split time (a held-out experiment appended by :func:`concat_logs`)."""
    missing = [j for j in joints if j not in log.q]
    if missing:
        raise HiroInputError(f"{log.path}: column q:{missing[0]}: missing (the model has joint {missing[0]!r}; "
                             f"the log must have every model joint)")
    no_tau = [j for j in joints if j not in log.tau]
    if no_tau:
        raise HiroInputError(f"{log.path}: column tau:{no_tau[0]}: missing (inverse dynamics needs the torque "
                             f"of every joint; write 0 where the actuator is off)")
    t = np.asarray(log.t, float)
    Q = np.column_stack([log.q[j] for j in joints])
    TAU = np.column_stack([log.tau[j] for j in joints])
    F = {s: np.asarray(v, float) for s, v in log.f.items()}
    dts = np.diff(t)
    dt = float(np.median(dts)) if len(dts) else 1.0
    if len(dts) and (np.abs(dts - dt) > 0.01 * dt).any():
        tg = np.arange(t[0], t[-1] + 0.5 * dt, dt)
        Q = np.column_stack([np.interp(tg, t, Q[:, i]) for i in range(Q.shape[1])])
        known = np.isfinite(TAU).all(axis=1)
        TAU = np.column_stack([np.interp(tg, t, np.nan_to_num(TAU[:, i])) for i in range(TAU.shape[1])])
        TAU[np.interp(tg, t, (~known).astype(float)) > 0] = np.nan
        F = {s: np.column_stack([np.interp(tg, t, v[:, a]) for a in range(3)]) for s, v in F.items()}
        t = tg
    mask = np.isfinite(TAU).all(axis=1)
    if len(t) > 1:  # never differentiate across a gap in time (two experiments)
        gap = np.flatnonzero(np.diff(t) > 1.5 * dt)
        mask[gap] = False
    for v in F.values():
        mask &= np.isfinite(v).all(axis=1)
    segs = log.sidecar.get("segments")
    if segs:
        inseg = np.zeros(len(t), bool)
        for s in segs:
            inseg |= (t >= float(s.get("t0", -np.inf))) & (t <= float(s.get("t1", np.inf)))
        mask &= inseg
    runs = [(a, b) for a, b in _runs(mask) if b - a >= 9]
    if not runs:
        raise HiroInputError(f"{log.path}: no run of rows with every torque known (and inside the sidecar segments)")
    idx = np.concatenate([np.arange(a, b) for a, b in runs])
    q = np.empty((len(idx), len(joints))); dq = np.empty_like(q); ddq = np.empty_like(q); dtau = np.empty_like(q)
    # a passive log's rows get the positions and velocities consistent with q̈ (_consistent); the
    # forward replay keeps the Savitzky-Golay ones (full_q, full_dq: unattenuated states to start from
    # and to compare with)
    consistent = CONSISTENT_PASSIVE and bool(np.all(TAU[idx] == 0.0))
    q_full, dq_full = (np.empty_like(q), np.empty_like(q)) if consistent else (q, dq)
    pos = 0
    for a, b in runs:
        sl = slice(pos, pos + b - a)
        q_full[sl] = _sg(Q[a:b], dt, 0); dq_full[sl] = _sg(Q[a:b], dt, 1); ddq[sl] = _sg(Q[a:b], dt, 2)
        if consistent:
            q[sl], dq[sl] = _consistent(Q[a:b], dt, q_full[sl], dq_full[sl])
        dtau[sl] = _sg(TAU[a:b], dt, 1)
        pos += b - a
    tt, tau = t[idx], TAU[idx]
    Fi = {s: v[idx] for s, v in F.items()}
    # edges of each run are poorly differentiated: drop a half window at both ends
    half = sg_window(dt) // 2
    keep = np.ones(len(idx), bool)
    pos = 0
    for a, b in runs:
        keep[pos:pos + half] = False
        keep[pos + b - a - half:pos + b - a] = False
        pos += b - a
    if REVERSAL_GUARD and bool(np.all(tau == 0.0)):
        keep &= ~_near_reversal(dq, runs, half)
    speed = np.abs(dq).max(axis=1)
    moving = keep & (speed > V_STILL)
    if moving.sum() >= 20:
        keep = moving  # at rest, friction holds any torque in [−f_s, f_s]: nothing to fit there
    motion = np.cumsum(keep)
    split = int(np.searchsorted(motion, 0.5 * motion[-1])) if split_at is None else int(np.searchsorted(tt, split_at))
    rows = np.flatnonzero(keep)
    fit_rows, held_rows = rows[rows < split], rows[rows >= split]
    if len(fit_rows) < 10 or len(held_rows) < 10:
        raise HiroInputError(f"{log.path}: too few analysable rows to fit and hold out ({len(rows)})")
    passive = bool(np.all(tau == 0.0))
    masks = None
    t_split = float(tt[split]) if split < len(tt) else float(tt[-1])
    split_note = "halves in time" if split_at is None else "the held-out log"
    unbalanced = split_at is None and not passive and not _balanced(dq, q, fit_rows, held_rows)
    if unbalanced:
        split_note = (f"alternating {BLOCK_S:g} s blocks (the halves in time differ in direction of motion "
                      f"or range of q)")
    elif split_at is None and not passive and not _command_balanced(tau, fit_rows, held_rows):
        unbalanced = True
        split_note = f"alternating {BLOCK_S:g} s blocks (the halves in time differ in the range of the commanded torque)"
    if passive and split_at is None:
        split_note = f"alternating {BLOCK_S:g} s blocks (a passive log: both parts see large and small swings)"
    if (passive or unbalanced) and split_at is None:
        # one passive log: alternate blocks of BLOCK_S for fit and held-out, so that both parts see
        # the large and the small swings (a free swing decays; halves in time would not)
        span = (tt >= tt[rows[0]]) & (tt <= tt[rows[-1]])
        phase = 0.0 if passive else _block_phase(tt, rows, span, tau, dq, q)
        masks = _block_masks(tt, rows, span, phase)
        fit_rows, held_rows = rows[masks["fit"][rows]], rows[masks["held"][rows]]
        if phase:
            split_note += f", shifted by {phase * BLOCK_S:g} s so that both parts reach the command's extremes"
        t_split = float("nan")
        if len(fit_rows) < 10 or len(held_rows) < 10:
            raise HiroInputError(f"{log.path}: too few analysable rows to fit and hold out ({len(rows)})")
    warning = None
    if split_at is None and not _balanced(dq, q, fit_rows, held_rows):
        warning = ("the fit and held-out parts differ in direction of motion or range of q: the held-out "
                   "test cannot separate direction-dependent laws (Coulomb friction, asymmetry) from an "
                   "offset, nor position-dependent laws outside the fitted range")
    if split_at is None and not passive and not _command_balanced(tau, fit_rows, held_rows):
        warning = ((warning + "; ") if warning else "") + (
            "the fit and held-out parts differ in the range of the commanded torque: the held-out test "
            "cannot check a law of the command's size (a torque saturation) beyond the smaller range")
    n_analysable = len(fit_rows) + len(held_rows)
    stride = lambda r: r[:: max(1, int(math.ceil(len(r) / max_rows)))]  # noqa: E731
    fit_rows, held_rows = stride(fit_rows), stride(held_rows)
    data = Data(list(joints), tt, q, dq, ddq, tau, dtau, Fi, fit_rows, held_rows, dt, passive,
                tt, q_full, dq_full, tau, Fi, t_split, masks, n_analysable, split_note, warning,
                None if passive else _dwells(dq_full, runs, dt))
    return data


#: Shortest stretch at rest [s] that :func:`_dwells` marks (where a joint may be held still).
DWELL_S = 0.03


def _dwells(dq: np.ndarray, runs: list[tuple[int, int]], dt: float) -> np.ndarray:
    """(n, n_dof) bool over the analysable samples (``dq`` (n, n_dof) [rad/s], the filtered velocity;
    runs of consecutive samples ``runs``): the samples of a *dwell*, a stretch of at least
    :data:`DWELL_S` over which a joint is at rest (``|q̇| <`` :data:`V_STILL`), widened by half a
    filter window on each side (the filter spreads the torque that holds the joint over that much).
    A dwell is where a joint may be held by static friction: :mod:`hiro.analyses.diagnosis.stick`
    decides from the residual whether it is."""
    out = np.zeros(dq.shape, bool)
    half = sg_window(dt) // 2
    n_min = max(2, int(round(DWELL_S / dt)))
    pos = 0
    for a, b in runs:
        still = np.abs(dq[pos:pos + b - a]) < V_STILL
        for j in range(still.shape[1]):
            for s0, s1 in _runs(still[:, j]):
                if s1 - s0 >= n_min:
                    out[pos + max(0, s0 - half):pos + min(b - a, s1 + half), j] = True
        pos += b - a
    return out


#: On a passive log, evaluate the inverse dynamics at positions and velocities consistent with the
#: filtered acceleration (:func:`_consistent`) instead of the Savitzky-Golay smoothed ones.
CONSISTENT_PASSIVE = True


def _consistent(x: np.ndarray, dt: float, q_sg: np.ndarray, dq_sg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities (n, n_dof) of which the Savitzky-Golay acceleration ``q̈̂`` is the
    exact second difference: ``q̃ = K ∗ q``, ``q̃̇ = (q̃[i+1] − q̃[i−1]) / 2dt``, with ``K`` the double
    cumulative sum of the filter's second-derivative weights ``k₂`` times ``dt²`` (``Δ²K = k₂``:
    symmetric, positive, unit sum, ``w − 2`` samples), so ``q̈̂ = Δ²(K ∗ q) / dt²`` exactly.

    Why: the cubic filter over ``w`` samples (half width ``T``) attenuates the second derivative of a
    sinusoid of angular frequency ω by about ``(ωT)²/14`` but the position by ``O((ωT)⁴)``; an
    inverse dynamics at (``q̂``, ``q̈̂``) then needs more inertia than there is to balance the
    gravity torque (on the BAM pendulum, 8.5 rad/s and T = 0.05 s: q̈̂ 1.4 % low, the rotor's share
    of the inertia 27 %: the armature +4 to +5 % on the synthetic twins of the BAM logs,
    :mod:`hiro.analyses.bam_twin`). At ``K ∗ q`` every linear term of the equation of motion is
    filtered alike (``K ∗ (I q̈ + c q̇ + k q + τ₀) = I q̈̂ + c q̃̇ + k q̃ + τ₀``); the nonlinear ones
    (gravity) to first order in the attenuation; friction's sign alike except within half a window
    of a reversal (the rows :func:`_near_reversal` leaves out). The first and last half windows
    keep the smoothed values (they are not analysed). ``x`` (n, n_dof) raw positions of one run."""
    from scipy.signal import savgol_coeffs

    n = len(x)
    w = sg_window(dt)
    if n < w:
        w = n if n % 2 else n - 1
    q, dq = q_sg.copy(), dq_sg.copy()
    if w <= SG_ORDER + 2 or n < w + 2:
        return q, dq
    k2 = savgol_coeffs(w, SG_ORDER, deriv=2, delta=dt, use="dot")
    K = (np.cumsum(np.cumsum(k2)) * dt * dt)[:w - 2]
    h = (w - 2) // 2
    for j in range(x.shape[1]):
        qk = np.convolve(x[:, j], K, mode="valid")  # centred on rows h .. n-1-h
        q[h:n - h, j] = qk
        dq[h + 1:n - h - 1, j] = (qk[2:] - qk[:-2]) / (2 * dt)
    return q, dq


#: Leave the rows within half a filter window of a velocity reversal out of a passive log's fits.
REVERSAL_GUARD = True


def _near_reversal(dq: np.ndarray, runs: list[tuple[int, int]], half: int) -> np.ndarray:
    """Rows (of the concatenated runs) within ``half`` samples of a sign change of any joint's
    filtered velocity. There Coulomb friction flips: the acceleration jumps by ``2 f_c / I``
    within one sample, which no cubic over the Savitzky-Golay window follows; the filter spreads
    the jump over the window, and a fit of the inverse-dynamics residual there reads the spread
    jump as inertia (on a simulated BAM swing with a known rotor inertia: +7 % at the 21-sample
    window, +22 % at 41, within 1 % at 11 — the bias the window's length sets)."""
    out = np.zeros(len(dq), bool)
    pos = 0
    for a, b in runs:
        n = b - a
        seg = dq[pos:pos + n]
        for j in range(seg.shape[1]):
            s = np.sign(seg[:, j])
            for k in np.flatnonzero(s[1:] * s[:-1] < 0):
                out[pos + max(0, k - half + 1):pos + min(n, k + half + 1)] = True
        pos += n
    return out


#: Split balance: per moving joint, the share of rows with q̇ > 0 may differ by at most this much
#: between the parts, and each part's q range must cover this fraction of the other's.
BALANCE_DIRECTION = 0.3
BALANCE_RANGE = 0.6


def _balanced(dq: np.ndarray, q: np.ndarray, fit_rows: np.ndarray, held_rows: np.ndarray) -> bool:
    """Do both parts see both directions of motion and the same range of q on every joint that moves?"""
    if len(fit_rows) < 10 or len(held_rows) < 10:
        return True
    for j in range(dq.shape[1]):
        vf, vh = dq[fit_rows, j], dq[held_rows, j]
        if max(np.abs(vf).max(), np.abs(vh).max()) < 2 * V_STILL:
            continue
        if abs(float(np.mean(vf > 0)) - float(np.mean(vh > 0))) > BALANCE_DIRECTION:
            return False
        qf, qh = q[fit_rows, j], q[held_rows, j]
        lo, hi = max(qf.min(), qh.min()), min(qf.max(), qh.max())
        if hi - lo < BALANCE_RANGE * max(np.ptp(qf), np.ptp(qh), 1e-12):
            return False
    return True


def _extremes_ratio(tau: np.ndarray, fit_rows: np.ndarray, held_rows: np.ndarray) -> float:
    """How evenly the two parts reach the commanded torque's extremes: the smallest, over the
    actuated joints, of ``min(U_fit, U_held) / max(U_fit, U_held)``, ``U`` a part's 99th percentile
    of ``|τ|`` (1 when nothing is actuated)."""
    out = 1.0
    for j in range(tau.shape[1]):
        uf, uh = np.abs(tau[fit_rows, j]), np.abs(tau[held_rows, j])
        if not (np.any(uf != 0) or np.any(uh != 0)):
            continue
        a, b = np.percentile(uf, 99), np.percentile(uh, 99)
        out = min(out, min(a, b) / max(a, b, 1e-300))
    return out


def _block_masks(tt, rows, span, phase: float) -> dict:
    """The alternating :data:`BLOCK_S` blocks over ``span`` (bool over the samples ``tt``), counted
    from the first analysed row ``rows[0]`` and shifted by ``phase`` blocks: ``{"fit", "held"}`` masks."""
    blk = np.floor((tt - tt[rows[0]]) / BLOCK_S + phase).astype(int)
    return {"fit": span & (blk % 2 == 0), "held": span & (blk % 2 == 1)}


def _block_phase(tt, rows, span, tau, dq, q) -> float:
    """The phase (fraction of :data:`BLOCK_S`) of the alternating blocks of an actively driven log:
    0 unless both parts reach the command's extremes less evenly than :data:`EXTREMES_BALANCE`
    (:func:`_extremes_ratio`) at phase 0; then the phase of :data:`BLOCK_PHASES` with the most even
    extremes among those whose parts stay balanced in motion and command range (:func:`_balanced`,
    :func:`_command_balanced`), if it reaches :data:`EXTREMES_BALANCE`."""
    def parts(phase):
        m = _block_masks(tt, rows, span, phase)
        return rows[m["fit"][rows]], rows[m["held"][rows]]

    f0, h0 = parts(0.0)
    if len(f0) < 10 or len(h0) < 10 or _extremes_ratio(tau, f0, h0) >= EXTREMES_BALANCE:
        return 0.0
    best, best_e = 0.0, EXTREMES_BALANCE
    for phase in BLOCK_PHASES[1:]:
        f, h = parts(phase)
        if len(f) < 10 or len(h) < 10 or not (_balanced(dq, q, f, h) and _command_balanced(tau, f, h)):
            continue
        e = _extremes_ratio(tau, f, h)
        if e >= best_e:
            best, best_e = phase, e
    return best


def _command_balanced(tau: np.ndarray, fit_rows: np.ndarray, held_rows: np.ndarray) -> bool:
    """Do both parts see the same range of the logged command on every actuated joint? Each part's
    range of ``τ`` must cover :data:`BALANCE_RANGE` of the other's (the rule of :func:`_balanced`
    for q). A law of the command's size (a torque saturation acts only where ``|u|`` exceeds its
    level) cannot be fitted on a part whose commands stay below the level, nor tested on one that
    never reaches it: a growing excitation split in halves in time puts all its large commands in
    the second half (measured: adversarial draw 276609, the first half's largest ``|u|`` a quarter of
    the second's and below the drawn level, the saturation seen on the held-out rows only)."""
    if len(fit_rows) < 10 or len(held_rows) < 10:
        return True
    for j in range(tau.shape[1]):
        uf, uh = tau[fit_rows, j], tau[held_rows, j]
        if not (np.any(uf != 0) or np.any(uh != 0)):
            continue
        lo, hi = max(uf.min(), uh.min()), min(uf.max(), uh.max())
        if hi - lo < BALANCE_RANGE * max(np.ptp(uf), np.ptp(uh), 1e-12):
            return False
    return True


class Replay:
    """A DART skeleton (nominal or extended) that replays :class:`Data`.

    ``setup``: the :class:`Setup`; the skeleton is built fresh so that extending it does not touch
    other replays. ``joints``: the model DOF order used by the data.
    """

    def __init__(self, setup: Setup, sensors: list[str], corrections=None):
        from hiro.analyses.diagnosis.corrections import Corrections

        self.setup = setup
        self.skel = setup.skeleton()
        sk = self.skel
        self.joints = [sk.getDof(i).getName() for i in range(sk.getNumDofs())]
        self.sensors = list(sensors)
        self.app = {}
        for s in self.sensors:
            a = setup.application.get(s, s)
            body_s, body_a = sk.getBodyNode(s), sk.getBodyNode(a)
            if body_s is None:
                raise HiroInputError(f"sensor {s!r}: the model has no link of that name")
            body_a = body_a or body_s
            R_rel = np.asarray(body_a.getWorldTransform().rotation()).T @ np.asarray(body_s.getWorldTransform().rotation())
            self.app[s] = (body_a, R_rel)
            if body_a is not body_s:
                # the reading is the force through the sensor onto what lies beyond it (the seat):
                # that mass is inside the measurement, so it must not be modelled twice
                from hiro.analyses.diagnosis.effects import scale_body

                for b in _subtree(body_a):
                    scale_body(b, 1e-6)
        # the extended model's corrections (hiro.analyses.diagnosis.corrections): read here, written by the effects
        self.corr = corrections if corrections is not None else Corrections(list(self.joints), list(self.sensors))
        if list(self.corr.joints) != list(self.joints):
            raise ValueError("corrections for another model (joint order differs)")
        for s in self.sensors:
            self.corr.f_bias.setdefault(s, np.zeros(3))
            self.corr.f_scale.setdefault(s, 1.0)
        self.corr.apply_to_skeleton(sk)

    # read-only views of the corrections the replay uses
    q_offset = property(lambda self: self.corr.q_offset)
    f_bias = property(lambda self: self.corr.f_bias)
    f_scale = property(lambda self: self.corr.f_scale)
    tau_delay = property(lambda self: self.corr.tau_delay)
    tau_gain = property(lambda self: self.corr.tau_gain)
    extra_terms = property(lambda self: self.corr.extra_terms)
    q_terms = property(lambda self: self.corr.q_terms)
    coulomb = property(lambda self: self.corr.coulomb)
    load_terms = property(lambda self: self.corr.load_terms)

    # -- corrections -------------------------------------------------------------------------
    def true_q(self, q, tau=None):
        out = q - self.q_offset
        for term in self.q_terms:
            out = out - term(q, tau)
        return out

    def true_F(self, F: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {s: (v - self.f_bias.get(s, 0.0)) / self.f_scale.get(s, 1.0) for s, v in F.items() if s in self.app}

    def true_tau(self, data: Data, t: np.ndarray, tau: np.ndarray, dtau: np.ndarray) -> np.ndarray:
        """τ acting at ``t``: the logged torque delayed by ``tau_delay`` (first order), divided by
        the torque sensor's gain ``tau_gain`` (``τ_meas = g τ_true``), through the actuator's
        saturation (``Corrections.actuator``)."""
        return self.corr.actuator((tau - self.tau_delay * dtau) / self.tau_gain)

    # -- inverse dynamics --------------------------------------------------------------------
    def _kinematics_key(self) -> bytes:
        """What the contact Jacobians depend on besides ``q``: every joint's transforms from its
        parent and child bodies, its type, and the sensors' application bodies and frames (the
        corrections change inertia, damping and the position reading, never these; a tolerance
        study that moves a joint changes the key)."""
        parts = []
        for i in range(self.skel.getNumJoints()):
            jt = self.skel.getJoint(i)
            parts.append(jt.getType().encode())
            parts.append(np.asarray(jt.getTransformFromParentBodyNode().matrix(), float).tobytes())
            parts.append(np.asarray(jt.getTransformFromChildBodyNode().matrix(), float).tobytes())
            if hasattr(jt, "getAxis"):
                parts.append(np.asarray(jt.getAxis(), float).tobytes())
        for s, (body, R) in sorted(self.app.items()):
            parts += [s.encode(), body.getName().encode(), np.asarray(R, float).tobytes()]
        return b"|".join(parts)

    def jacobians(self, qt: np.ndarray, sensors=None) -> dict[str, np.ndarray]:
        """Per sensor ``A = J_aᵀ R`` (n, n_dof, 3): joint torque per unit sensor-frame force ``F``
        (the robot receives ``−F`` at the application point, so ``τ_ID`` gains ``+A F``).

        All sensors' Jacobians (``sensors`` None) are remembered for the last
        :data:`JACOBIAN_MEMO` postures ``qt`` of the same kinematics (:meth:`_kinematics_key`): the
        nominal model and every extended one ask for them at the same measured rows, and on a 60 s
        HIRO III log each pass costs 0.2-0.4 s. The arrays returned from the memo are read-only."""
        if sensors is None:
            key = (self._kinematics_key(), qt.shape, hashlib.blake2b(np.ascontiguousarray(qt).tobytes()).digest())
            hit = _JAC_MEMO.get(key)
            if hit is not None:
                return dict(hit)
            out = self._jacobians(qt, None)
            for a in out.values():
                a.flags.writeable = False
            _JAC_MEMO[key] = out
            while len(_JAC_MEMO) > JACOBIAN_MEMO:
                _JAC_MEMO.pop(next(iter(_JAC_MEMO)))
            return dict(out)
        return self._jacobians(qt, sensors)

    def _jacobians(self, qt: np.ndarray, sensors) -> dict[str, np.ndarray]:
        sk = self.skel
        app = {s: v for s, v in self.app.items() if sensors is None or s in sensors}
        out = {s: np.empty((len(qt), len(self.joints), 3)) for s in app}
        if not app:
            return out
        for k in range(len(qt)):
            sk.setPositions(qt[k])
            for s, (body, R) in app.items():
                J = np.asarray(sk.getLinearJacobian(body))
                Rw = np.asarray(body.getWorldTransform().rotation()) @ R
                out[s][k] = J.T @ Rw
        return out

    def base_dynamics(self, qt: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """``M(q) q̈ + h(q, q̇) + D q̇`` (n, n_dof) [N·m] from ``computeInverseDynamics`` (no contact)."""
        sk = self.skel
        out = np.empty_like(qt)
        for k in range(len(qt)):
            sk.setPositions(qt[k]); sk.setVelocities(dq[k]); sk.setAccelerations(ddq[k])
            sk.computeInverseDynamics(False, True, False)
            out[k] = sk.getForces()
        return out

    def combine(self, base: np.ndarray, jac: dict[str, np.ndarray], F: dict[str, np.ndarray]) -> np.ndarray:
        """``τ_ID = base + Σ_s A_s F_s`` with the sensor model applied to the measured ``F``."""
        out = base.copy()
        for s, f in self.true_F(F).items():
            out += np.einsum("nij,nj->ni", jac[s], f)
        return out

    def inverse_dynamics(self, q, dq, ddq, F: dict[str, np.ndarray], tau=None) -> np.ndarray:
        """``τ_ID`` (n, n_dof) [N·m]; see the module docstring. ``q``, ``F``: measured (corrected here).
        A position-sensor term that depends on the transmitted torque (backlash, compliance) reads
        the model's torque at the measured posture, not the measured torque."""
        if self.q_terms:
            q0 = q - self.q_offset
            tau = self.combine(self.base_dynamics(q0, dq, ddq), self.jacobians(q0), F)
        qt = self.true_q(q, tau)
        return self.combine(self.base_dynamics(qt, dq, ddq), self.jacobians(qt), F)

    def model_torque(self, d: Data) -> np.ndarray:
        """The torque the (extended) model needs at the rows of ``d``: ID plus extra terms plus friction."""
        tau = self.inverse_dynamics(d.q, d.dq, d.ddq, d.F, d.tau)
        if self.coulomb.any():  # as the residual sees it: through the acceleration filter
            from hiro.analyses.diagnosis.filtered import sign_seen
            tau = tau + self.coulomb * sign_seen(d)
        for term in self.extra_terms:
            tau = tau + term(d)
        if self.load_terms:
            from hiro.analyses.diagnosis.effects import smooth_sign
            load = np.abs(tau)
            for j, mu in self.load_terms:
                tau[:, j] = tau[:, j] + mu * load[:, j] * smooth_sign(d.dq[:, j])
        return tau

    def residual(self, d: Data) -> np.ndarray:
        """``r = τ_acting − τ_model`` (n, n_dof) [N·m]."""
        return self.true_tau(d, d.t, d.tau, d.dtau) - self.model_torque(d)

    def sensor_residual(self, d: Data, r: np.ndarray, jac: dict | None = None) -> dict[str, np.ndarray]:
        """``F_implied − F_meas`` per sensor (n, 3) [N]: ``A_own⁺ r_own`` on the sensor's own joints
        (those not shared with another sensor), in the sensor's measured units."""
        sk = self.skel
        anc = {s: set(_ancestor_dofs(sk, self.app[s][0])) for s in self.sensors}
        jac = self.jacobians(self.true_q(d.q, d.tau)) if jac is None else jac
        out = {}
        for s in self.sensors:
            others = set().union(*[anc[o] for o in self.sensors if o != s]) if len(self.sensors) > 1 else set()
            cols = sorted(anc[s] - others)
            if not cols:
                continue
            A = jac[s][:, cols, :]  # (n, k, 3)
            # rcond 1e-3: a force direction the sensor's own joints barely feel (a straight, singular
            # finger) is not observable from their torques; it is left out instead of amplified
            out[s] = np.einsum("nij,nj->ni", np.linalg.pinv(A, rcond=1e-3), r[:, cols]) * self.f_scale.get(s, 1.0)
        return out

    # -- forward simulation ------------------------------------------------------------------
    def _rotors(self) -> list[tuple]:
        """The two-mass joints (``corrections.rotor``): ``(j, J, k, gap, c_contact, f_c, c_v)``."""
        out = []
        for name, spec in self.corr.rotor.items():
            if not self.corr.two_mass(name):
                continue
            j = self.joints.index(name)
            J = float(self.corr.armature[name])
            k = float(spec["k"])
            c_contact = 2.0 * ROTOR_ZETA * math.sqrt(k * J)
            out.append((j, J, k, float(spec.get("gap", 0.0)), c_contact, float(self.coulomb[j]),
                        float(self.corr.damping.get(name, 0.0))))
        return out

    def _link_torque(self, qtrue: np.ndarray, d: Data, a: int) -> list[tuple[float, float]]:
        """Per two-mass joint ``(τ, τ̇)`` [N·m, N·m/s] that the link alone needs at row ``a`` (inverse
        dynamics of the skeleton, which holds no rotor inertia there), τ̇ by a central difference."""
        sk = self.skel
        full_ddq = d.ddq if len(d.ddq) == len(d.full_t) else np.zeros_like(d.full_q)
        rows = [max(a - 1, 0), a, min(a + 1, len(d.full_t) - 1)]
        tau = []
        q0, v0 = np.asarray(sk.getPositions()), np.asarray(sk.getVelocities())
        for k in rows:
            sk.setPositions(qtrue[k]); sk.setVelocities(d.full_dq[k]); sk.setAccelerations(full_ddq[k])
            sk.computeInverseDynamics(False, True, False)
            tau.append(np.asarray(sk.getForces()).copy())
        sk.setPositions(q0); sk.setVelocities(v0)
        span = max((rows[2] - rows[0]) * d.dt, 1e-12)
        return [(float(tau[1][j]), float((tau[2][j] - tau[0][j]) / span)) for j, *_ in self._rotors()]

    def _substeps(self, rot: list[tuple], dt: float) -> int:
        """Sub-steps per log step so that the stiffest coupling's mode is resolved
        (``ω dt_sub ≤`` :data:`ROTOR_OMEGA_DT`, ``ω² = k (1/J + 1/M_jj)``)."""
        if not rot:
            return 1
        sk = self.skel
        w = 0.0
        for j, J, k, *_ in rot:
            m = max(float(sk.getMassMatrix()[j, j]), 1e-12)
            w = max(w, math.sqrt(k * (1.0 / J + 1.0 / m)))
        return int(min(MAX_SUBSTEPS, max(1, math.ceil(w * dt / ROTOR_OMEGA_DT))))

    def forward(self, d: Data, part: str = "held", *, max_seconds: float = MAX_FORWARD_S,
                sim_dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Forward replay over the held-out (or fit) time span; returns (t (m,), error (m, n_dof) [rad]).

        Windows as in the module docstring; at most ``max_seconds`` of simulated time (evenly
        chosen windows) to bound the cost on long logs. ``sim_dt`` [s]: the largest simulation step
        (default the log's step; a two-mass joint is sub-stepped to resolve its coupling anyway).
        """
        windows = forward_windows(d, part, max_seconds=max_seconds)
        if not windows:
            return np.zeros(0), np.zeros((0, len(self.joints)))
        ft = d.full_t
        rot = self._rotors()
        nsub = max(self._substeps(rot, d.dt), int(math.ceil(d.dt / (sim_dt or d.dt) - 1e-9)))
        world = dart.simulation.World()
        world.setTimeStep(d.dt / nsub)
        world.setGravity(np.asarray(self.setup.gravity, float))
        sk = self.skel
        world.addSkeleton(sk)
        on_rotor = {r[0] for r in rot}
        for i, c in enumerate(self.coulomb):
            if c > 0 and i not in on_rotor:  # a two-mass joint's friction is on its rotor
                sk.getDof(i).setCoulombFriction(float(c))
        ts, errs = [], []
        zero = np.zeros(3)
        Ft = self.true_F(d.full_F)
        qtrue = self.true_q(d.full_q, d.full_tau)
        tau_full = self.true_tau(d, d.full_t, d.full_tau, _sg(d.full_tau, d.dt, 1) if self.tau_delay.any() else 0.0)
        th = np.zeros(len(rot)); thd = np.zeros(len(rot))
        for a, b in windows:
            sk.setPositions(qtrue[a]); sk.setVelocities(d.full_dq[a])
            if rot:
                link = self._link_torque(qtrue, d, a)
                for r, spec in enumerate(rot):
                    th[r], thd[r] = _rotor_start(spec, qtrue[a], d.full_dq[a], link[r])
            for k in range(a, b):
                if k > a:
                    ts.append(ft[k]); errs.append(sk.getPositions() - qtrue[k])
                if k == b - 1:
                    break
                tau = tau_full[k].copy()
                if self.extra_terms:
                    row = _row_data(d, sk, k)
                    for term in self.extra_terms:
                        tau -= term(row)[0]
                if self.load_terms:
                    # the joint's load: the model's inverse dynamics at the simulated state with the
                    # previous step's acceleration (explicit in the load, as in BAM's simulator)
                    from hiro.analyses.diagnosis.effects import smooth_sign
                    sk.computeInverseDynamics(False, True, False)
                    load = np.abs(np.asarray(sk.getForces()))
                    v = np.asarray(sk.getVelocities())
                    for j, mu in self.load_terms:
                        tau[j] -= mu * load[j] * smooth_sign(v[j])
                motor = np.array([tau_full[k, r[0]] for r in rot])
                for r, row_ in enumerate(rot):
                    tau[row_[0]] -= motor[r]  # the motor drives the rotor, the link feels the coupling
                for _ in range(nsub):
                    f = tau
                    if rot:
                        f = tau.copy()
                        q_l, v_l = np.asarray(sk.getPositions()), np.asarray(sk.getVelocities())
                        for r, (j, J, kk, gap, c_c, f_c, c_v) in enumerate(rot):
                            tc = _coupling(th[r] - q_l[j], thd[r] - v_l[j], kk, gap, c_c)
                            f[j] += tc
                            th[r], thd[r] = _rotor_step(th[r], thd[r], motor[r] - tc, J, f_c, c_v, d.dt / nsub)
                    sk.setForces(f)
                    for s, v in Ft.items():
                        body, R = self.app[s]
                        body.setExtForce(-(R @ v[k]), zero, True, True)
                    world.step()
        for i in range(len(self.coulomb)):
            sk.getDof(i).setCoulombFriction(0.0)
        world.removeSkeleton(sk)
        return np.asarray(ts), np.asarray(errs).reshape(-1, len(self.joints))


def forward_windows(d: Data, part: str = "held", *, max_seconds: float = MAX_FORWARD_S) -> list[tuple[int, int]]:
    """The forward-simulation windows ``[(a, b)]`` (indices into ``d.full_t``) of ``part``
    (``"held"``, ``"fit"`` or ``"all"``): the part's blocks (or its time span) cut at gaps in time;
    for an actuated log further cut into :data:`WINDOW_S` windows; at most ``max_seconds`` of
    simulated time (evenly chosen windows). Each window is simulated from its own measured start
    (row ``a``) and scored on rows ``a+1 .. b-1``. Any other simulator scored "on the same blocks"
    (``analyses/bam_reference.py``) uses these windows."""
    idx = {"held": d.held, "fit": d.fit, "all": np.concatenate([d.fit, d.held])}[part]
    t_lo, t_hi = d.t[idx[0]], d.t[idx[-1]]
    ft = d.full_t
    sel = np.flatnonzero((ft >= t_lo) & (ft <= t_hi))
    if len(sel) < 3:
        return []
    # contiguous pieces of the full series in this span (or in this part's blocks)
    span = d.masks[part] if d.masks and part in d.masks else (ft >= t_lo) & (ft <= t_hi)
    pieces = [(a, b) for a, b in _runs(span) if b - a > 2]
    pieces = [(a, b) for a, b in _split_gaps(ft, pieces, d.dt)]
    win = None if d.passive else max(3, int(round(WINDOW_S / d.dt)))
    windows = []
    for a, b in pieces:
        if win is None:
            windows.append((a, b))
        else:
            windows += [(s, min(s + win, b)) for s in range(a, b - 2, win)]
    budget = int(max_seconds / d.dt)
    total = sum(b - a for a, b in windows)
    if total > budget and len(windows) > 1:
        keep = max(1, int(len(windows) * budget / total))
        pick = np.unique(np.linspace(0, len(windows) - 1, keep).round().astype(int))
        windows = [windows[i] for i in pick]
    return windows


#: Damping of a two-mass coupling as a fraction of its critical damping (assumed: a lightly damped
#: gear mesh; without it a simulated backlash contact rattles forever).
ROTOR_ZETA = 0.05
#: Resolution of the stiffest coupling mode per simulation sub-step [rad] (ω dt_sub).
ROTOR_OMEGA_DT = 0.1
MAX_SUBSTEPS = 64


def _coupling(x: float, xd: float, k: float, gap: float, c: float) -> float:
    """Torque of a rotor on its link [N·m] at deflection ``x = θ − q`` [rad] and rate ``xd``:
    ``k x + c ẋ`` (compliance), or inside a backlash gap ``|x| ≤ gap/2`` nothing and beyond it
    ``k (x ∓ gap/2) + c ẋ`` (the dead zone ``k dz(x, gap/2)``, damped only in contact)."""
    h = 0.5 * gap
    if h > 0:
        if abs(x) <= h:
            return 0.0
        x = x - math.copysign(h, x)
    return k * x + c * xd


def _rotor_start(spec: tuple, q: np.ndarray, dq: np.ndarray, link: tuple[float, float]) -> tuple[float, float]:
    """The rotor's state at a window's start from the link's measured motion: the coupling torque
    is what the link alone needs, ``τ_c = τ_ID,link(q̂, q̇̂, q̈̂)`` (``link`` = (τ_c, τ̇_c)), so the
    deflection is ``x = τ_c/k``, its rate ``τ̇_c/k`` (compliance); with backlash the rotor is taken
    in contact on the side the link needs, ``x = ±gap/2 + τ_c/k``, or in the middle of the gap
    when the link needs less than the rotor's friction."""
    j, J, k, gap, _c, f_c, c_v = spec
    tc, dtc = link
    x, xd = tc / k, dtc / k
    if gap > 0:
        if abs(tc) <= f_c:
            x, xd = 0.0, 0.0
        else:
            x += math.copysign(0.5 * gap, tc)
    return float(q[j] + x), float(dq[j] + xd)


def _rotor_step(th: float, thd: float, torque: float, J: float, f_c: float, c_v: float, h: float):
    """One step of the rotor ``J θ̈ = torque − c_v θ̇ − friction`` [rad, rad/s]: Coulomb friction
    ``f_c`` holds it when it can stop it within the step (the torque that would stop it, clipped
    to ``±f_c``), semi-implicit Euler."""
    net = torque - c_v * thd
    stop = J * thd / h + net
    fr = -math.copysign(min(abs(stop), f_c), stop) if f_c > 0 else 0.0
    thd = thd + (net + fr) / J * h
    return th + thd * h, thd


def _subtree(body) -> list:
    out, todo = [], [body]
    while todo:
        b = todo.pop()
        out.append(b)
        todo += [b.getChildBodyNode(i) for i in range(b.getNumChildBodyNodes())]
    return out


def _ancestor_dofs(sk, body) -> list[int]:
    out = []
    b = body
    while b is not None:
        j = b.getParentJoint()
        for i in range(j.getNumDofs()):
            out.append(int(j.getIndexInSkeleton(i)))
        b = b.getParentBodyNode()
    return out


def _split_gaps(t, pieces, dt):
    for a, b in pieces:
        gaps = np.flatnonzero(np.diff(t[a:b]) > 1.5 * dt)
        start = a
        for g in gaps:
            yield start, a + g + 1
            start = a + g + 1
        yield start, b


def _row_data(d: Data, sk, k: int) -> Data:
    """A one-row :class:`Data` of the current simulated state (for the extra torque terms)."""
    q = np.asarray(sk.getPositions())[None]
    dq = np.asarray(sk.getVelocities())[None]
    z = np.zeros_like(q)
    return Data(d.joints, d.full_t[k:k + 1], q, dq, z, d.full_tau[k:k + 1], z,
                {s: v[k:k + 1] for s, v in d.full_F.items()}, np.arange(0), np.arange(0), d.dt, d.passive,
                d.full_t, d.full_q, d.full_dq, d.full_tau, d.full_F, d.t_split)


def rms(x, axis=None) -> np.ndarray:
    x = np.asarray(x, float)
    if x.size == 0:
        return np.float64(np.nan) if axis is None else np.full(x.shape[1 - axis] if x.ndim == 2 else 0, np.nan)
    return np.sqrt(np.mean(x * x, axis=axis))
