"""Synthetic twins of the BAM free swings: the estimator's bias, measured where the truth is known.

A twin of a BAM log (:func:`twin`) is the log with its free swing replaced by a DART simulation of
the pendulum with *given* parameters (by default BAM's published M1, ``data/bam-xl330/params/m1.json``:
armature, Coulomb ``friction_base``, ``friction_viscous``, ``q_offset``), on the same mass and
length as the import (``params/bam_xl330_pendulum.urdf``), started from the log's measured state at
the start of its ``free-swing`` segment, and read the way the log was made:

1. the plant steps at :data:`PLANT_DT` (continuous physics, not the replay's 5 ms step; DART's
   Coulomb friction is its joint-friction constraint);
2. the XL330 is read at the raw recorder's irregular rate (:data:`RAW_DT`, one read in
   :data:`RAW_SLOW_EVERY` taking :data:`RAW_SLOW_DT`, 2 % spread: the two raw BAM logs,
   ``bam/data.bak/raw`` at BAM commit af22604, read at 3.50 ms, 25 % of the reads at 5.35 ms), each
   reading taken at its stamp plus a read-time jitter (``jitter`` [s] RMS) and quantised to 4096
   counts per turn;
3. the readings are linearly interpolated onto the log's own time stamps (what BAM's
   ``process.py`` did to make the 200 Hz log).

The noise is matched to the log's (:func:`matched_jitter`): on the real free swings the high-pass
residual of the position (the position minus its Savitzky-Golay fit, :func:`hf_noise`) grows with
the speed, from 0.03-0.07 mrad at rest to ~1 mrad at 2-5 rad/s, about twice what quantisation and
interpolation alone give at speed: a reading taken at an uncertain time. Before the free swing
(motor on, torque unknown: rows the diagnosis does not use) the twin keeps the log's positions.

The plant's model is the diagnosis model with M1 in it, on purpose: the twin isolates the
estimator (filter, row selection, integrator, friction smoothing) from the physics, so a fitted
armature off by some per cent on the twin is the method's bias, not the device's.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

#: Plant integration step [s].
PLANT_DT = 2.5e-4
#: Read period of the XL330 recorder [s] and the longer read, one in RAW_SLOW_EVERY (measured on the
#: two raw BAM logs: 3.50 ms, 25 % of the reads 5.35 ms; 1510 reads in 6 s).
RAW_DT = 3.50e-3
RAW_SLOW_DT = 5.35e-3
RAW_SLOW_EVERY = 4
RAW_SPREAD = 0.02
COUNTS = 4096


def m1_causes(joints=("servo",)) -> list[tuple[str, str, dict]]:
    """BAM's published M1 as the diagnosis's causes (:func:`hiro.analyses.diagnosis.baseline.load_baseline`)."""
    from hiro.analyses.bam import DATA
    from hiro.analyses.diagnosis.baseline import load_baseline

    return load_baseline(DATA / "params" / "m1.json", list(joints))


def _raw_times(t0: float, t1: float, rng) -> np.ndarray:
    n = int((t1 - t0) / RAW_DT) + 8
    steps = np.where(rng.random(n) < 1.0 / RAW_SLOW_EVERY, RAW_SLOW_DT, RAW_DT)
    steps = steps * (1 + RAW_SPREAD * rng.standard_normal(n))
    t = t0 + np.concatenate([[0.0], np.cumsum(steps)])
    return t[t <= t1 + RAW_SLOW_DT]


def twin(log, causes: list[tuple[str, str, dict]] | None = None, *, seed: int = 0, raw: bool = True,
         plant_dt: float = PLANT_DT, jitter: float = 0.0):
    """A copy of the imported BAM ``log`` (:func:`hiro.analyses.bam.import_bam`) whose free swing
    is the DART pendulum with ``causes`` (default :func:`m1_causes`) from the log's measured state
    at the segment start (module docstring). ``raw``: read at the recorder's jittered rate drawn
    from ``seed`` and interpolate onto the log's stamps (else read at the stamps themselves)."""
    import dartpy as dart

    from hiro.analyses.diagnosis.corrections import corrections_for
    from hiro.analyses.diagnosis.replay import Replay, resolve_model, sg_window, _sg

    causes = m1_causes() if causes is None else causes
    setup = resolve_model(log)
    rp = Replay(setup, [], corrections_for(setup, [], causes))
    sk = rp.skel
    t = np.asarray(log.t, float)
    q_log = np.asarray(log.q["servo"], float)
    seg = log.sidecar["segments"][0]
    i0 = int(np.searchsorted(t, float(seg["t0"])))
    dt = float(np.median(np.diff(t)))
    # the measured state at the segment start: the diagnosis's own filter over the free swing
    w = sg_window(dt)
    q_f = _sg(q_log[i0:i0 + 4 * w], dt, 0)[w // 2]
    v_f = _sg(q_log[i0:i0 + 4 * w], dt, 1)[w // 2]
    i0 += w // 2
    # the encoder offset is a position-sensor term (corrections.q_terms), read it from the causes
    delta = sum(float(p["delta"]) for e, _, p in causes if e == "encoder_offset")
    world = dart.simulation.World()
    world.setTimeStep(plant_dt)
    world.setGravity(np.asarray(setup.gravity, float))
    world.addSkeleton(sk)
    for i, c in enumerate(rp.coulomb):
        sk.getDof(i).setCoulombFriction(float(c))
    sk.setPositions([q_f - delta])
    sk.setVelocities([v_f])
    rng = np.random.default_rng(seed)
    t_read = _raw_times(t[i0], t[-1], rng) if raw else t[i0:]
    # the reading is taken at the stamp plus a jitter (the recorder stamps it on the host)
    t_true = t_read + jitter * rng.standard_normal(len(t_read)) if jitter > 0 else t_read
    t_true[0] = t_read[0]
    order = np.argsort(t_true)
    qs = np.empty(len(t_read))
    qs[order[0]] = q_f - delta
    sim_t = t[i0]
    q_prev, q_now = q_f - delta, q_f - delta
    for k in order[1:]:
        while sim_t < t_true[k] - 1e-12:
            q_prev = q_now
            world.step()
            sim_t += plant_dt
            q_now = float(sk.getPositions()[0])
        # linear between the plant's two steps around the reading time
        qs[k] = q_now + (q_now - q_prev) * (t_true[k] - sim_t) / plant_dt
    ts = list(t_read)
    world.removeSkeleton(sk)
    res = 2 * np.pi / COUNTS
    reading = np.round((np.asarray(qs) + delta) / res) * res
    out = copy.copy(log)
    q = q_log.copy()
    q[i0:] = np.interp(t[i0:], np.asarray(ts), reading)
    out.q = {"servo": q}
    out.dq = {"servo": np.gradient(q, t)}
    out.sidecar = dict(log.sidecar, source=f"twin of {log.sidecar.get('source', 'a BAM log')} "
                       f"(hiro.analyses.bam_twin, seed {seed})")
    out.path = None if log.path is None else Path(str(log.path) + ".twin")
    return out


def matched_jitter(log, causes=None, *, seed: int = 0, raw: bool = True) -> float:
    """The read-time jitter [s] (RMS) with which the twin's :func:`hf_noise` is the log's: on the
    real BAM swings the high-pass residual grows with the speed (0.1 mrad at rest, ~1 mrad at
    3 rad/s), the signature of a reading taken at an uncertain time, not of quantisation alone.
    Secant on the noise variance, which is linear in ``jitter²``."""
    target = hf_noise(log) ** 2
    h0 = hf_noise(twin(log, causes, seed=seed, raw=raw)) ** 2
    if target <= h0:
        return 0.0
    j1 = 3e-4
    h1 = hf_noise(twin(log, causes, seed=seed, raw=raw, jitter=j1)) ** 2
    if h1 <= h0:
        return 0.0
    return float(j1 * np.sqrt((target - h0) / (h1 - h0)))


def hf_noise(log) -> float:
    """RMS [rad] of the free swing's position minus its Savitzky-Golay fit (the diagnosis's filter):
    the encoder noise as the diagnosis sees it."""
    from hiro.analyses.diagnosis.replay import _sg

    t = np.asarray(log.t, float)
    seg = log.sidecar["segments"][0]
    m = (t >= seg["t0"]) & (t <= seg["t1"])
    q = np.asarray(log.q["servo"], float)[m]
    dt = float(np.median(np.diff(t)))
    return float(np.sqrt(np.mean((q - _sg(q, dt, 0)) ** 2)))
