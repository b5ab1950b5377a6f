"""The identification experiment: every joint follows a persistently exciting multi-sine.

``simulate_excitation`` runs the DART model of HIRO III (alone, or holding a tool through the
ball-joint loop closures of :mod:`hiro.assembly`) under joint-space control and returns a
:class:`hiro.logfile.Log` (``hiro-log/1``). The same seed gives the same log.

Reference (per joint ``j``, [rad])::

    q_ref_j(t) = q0_j + s(t) Σ_k a_jk sin(2π f_jk t + φ_jk),   s(t) = ½(1 − cos(π t / T_ramp)) for t < T_ramp, else 1

with ``K`` frequencies per joint drawn in ``[f_min, f_max]`` [Hz] (distinct across joints, so the
joints are not collinear in the regression), random phases and amplitudes that keep the reference
inside the joint limits.

Control: an explicit joint-space PD with gravity feed-forward, applied as joint forces::

    τ_k = K (q_ref,k − q_k) + C (q̇_ref,k − q̇_k) + g(q_k)            [N·m], shape (n_dof,)

with per-joint gains scaled by the joint's own inertia ``I_j = M_jj(q_0)`` (rotor included), so
that every joint has the same bandwidth: ``K_j = I_j ω²``, ``C_j = 2 ζ I_j ω``, ω = 2π·4 Hz,
ζ = 0.7. This keeps ``C_j Δt / I_j ≈ 0.035`` and ``ω Δt ≈ 0.025`` far inside the stability
limits of the explicit step (uniform high gains diverge on the light wrist and finger joints, see
``shared/notes/dart.md``). Because the torque is explicit, it is exactly what acts: constraint
forces (joint friction, joint limits, the tool's loop closures) are not mixed into it, and
``M(q_k)(q̇_{k+1} − q̇_k)/Δt + h(q_k, q̇_k) + D q̇_{k+1} = τ_k + J_cᵀ λ`` (``D`` the URDF damping).
Row ``k`` of the log holds ``t_k, q_k, q̇_k`` and ``τ_k``, the torque that acts from ``t_k`` to
``t_{k+1}``. DART's step is semi-implicit (``q_{k+1} = q_k + Δt q̇_{k+1}``), so the central second
difference of the logged positions at ``t_k`` is exactly ``(q̇_{k+1} − q̇_k)/Δt``, the acceleration
that ``τ_k`` produced: torque and position-derived acceleration are aligned (averaging
``τ_{k−1}, τ_k`` instead would misalign them by half a step and look like a viscous friction
``M ω² Δt / 2``). ``qd`` is ``q_ref``. The fingertip sensors log
:meth:`hiro.assembly.Assembly.sensor_forces` [N, sensor frame] read after the step ``k → k+1``
(the force that acted during it), aligned with ``τ_k`` the same way.

``plant`` lets the hidden-effect generator change the simulated device without the log saying so:
a callable ``plant(skeleton)`` applied before the run, and/or ``extra_torque(q, dq) -> (n_dof,)``
torques that act but are not logged (an unmodelled friction or spring).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Callable

import numpy as np

from hiro.checks import check_seed
from hiro.errors import HiroInputError
from hiro.logfile import Log
from hiro.robot import ARM_JOINTS, FINGERS

#: Closed-loop bandwidth [rad/s] and damping ratio of the joint-space controller.
OMEGA, ZETA = 2 * math.pi * 4.0, 0.7
#: Multi-sine band [Hz] and number of sines per joint.
F_MIN, F_MAX, N_SINES = 0.15, 1.6, 4
T_RAMP = 1.0


@dataclass
class Plant:
    """Changes to the simulated device that the log does not record (for hidden-effect tests)."""

    modify: Callable | None = None
    extra_torque: Callable | None = None
    #: ``actuator(tau_cmd) -> tau_applied`` (n_dof,): what the actuator really applies for the
    #: commanded (logged) torque, e.g. a saturation.
    actuator: Callable | None = None


def multisine(rng: np.random.Generator, n: int, *, k: int = N_SINES, f_min: float = F_MIN, f_max: float = F_MAX):
    """Frequencies [Hz] (n, k), phases [rad] (n, k) and unit-sum weights (n, k) of ``n`` multi-sines.

    The frequencies are a random permutation of ``n k`` log-spaced values in ``[f_min, f_max]``
    (jittered), so no two joints share a frequency.
    """
    grid = np.geomspace(f_min, f_max, n * k)
    grid = grid * (1.0 + 0.02 * rng.uniform(-1, 1, grid.size))
    freqs = rng.permutation(grid).reshape(n, k)
    phases = rng.uniform(0, 2 * math.pi, (n, k))
    w = rng.uniform(0.5, 1.0, (n, k))
    w = w / w.sum(axis=1, keepdims=True)
    return freqs, phases, w


def reference(t: float, q0, amp, freqs, phases, w):
    """``q_ref(t)`` [rad] and ``q̇_ref(t)`` [rad/s], shapes (n,), see the module docstring."""
    arg = 2 * math.pi * freqs * t + phases
    s = np.sum(w * np.sin(arg), axis=1)
    ds = np.sum(w * 2 * math.pi * freqs * np.cos(arg), axis=1)
    if t < T_RAMP:
        r = 0.5 * (1 - math.cos(math.pi * t / T_RAMP))
        dr = 0.5 * math.pi / T_RAMP * math.sin(math.pi * t / T_RAMP)
    else:
        r, dr = 1.0, 0.0
    return q0 + amp * r * s, amp * (r * ds + dr * s)


def _progress(frac: float, enabled: bool) -> None:
    if enabled:
        print(f"\r  simulating {100 * frac:5.1f} %", end="" if frac < 1 else "\n", file=sys.stderr, flush=True)


def simulate_excitation(duration: float, seed: int = 0, tool: str | None = None, *, dt: float = 1e-3,
                        fingers=None, plant: Plant | None = None, progress: bool = False) -> Log:
    """Run the identification experiment for ``duration`` [s]; returns the log (not yet written).

    ``tool``: ``None`` (HIRO alone) or a tool name/path for :func:`hiro.assembly.assemble`
    (``"knife"``: held by thumb, index and middle through ball joints).
    """
    from hiro.assembly import assemble

    check_excitation(duration, dt, seed)
    asm = assemble(tool, fingers, time_step=dt, lock_unused=False)
    sk = asm.robot
    n = sk.getNumDofs()
    names = [sk.getDof(i).getName() for i in range(n)]
    lo = np.array([sk.getDof(i).getPositionLowerLimit() for i in range(n)])
    hi = np.array([sk.getDof(i).getPositionUpperLimit() for i in range(n)])
    is_arm = np.array([nm in ARM_JOINTS for nm in names])
    held = set(asm.assignment) if tool is not None else set()
    q0 = sk.getPositions().copy()
    # free fingers start mid-range (straight fingers sit on the j3 limit); held ones keep their IK pose
    for i, nm in enumerate(names):
        if not is_arm[i] and nm.split("_")[0] not in held:
            q0[i] = lo[i] + 0.4 * (hi[i] - lo[i])
    sk.setPositions(q0)
    amp = np.empty(n)
    for i, nm in enumerate(names):
        room = min(q0[i] - lo[i], hi[i] - q0[i]) * 0.8
        finger = nm.split("_")[0]
        want = 0.25 if is_arm[i] else (0.04 if finger in held else 0.35)
        amp[i] = max(0.0, min(want, room))
    sensors = [f"{f}_sensor" for f in FINGERS]
    model = "hiro3" if tool is None else f"hiro3+{tool}"
    log = _run(sk, asm.world, q0, amp, duration, seed, dt, plant, progress,
               lambda: [asm.sensor_forces()[s] for s in sensors], sensors)
    log.sidecar.update({
        "model": model,
        "source": f"hiro simulate excitation --seed {seed} --duration {duration:g}" + (f" --tool {tool}" if tool else ""),
    })
    if tool is not None:
        log.sidecar["fingers"] = dict(asm.assignment)
        log.sidecar["loop_error_m"] = float(asm.loop_error())
    return log


def simulate_model_excitation(urdf, duration: float, seed: int = 0, *, model_name: str | None = None,
                              amplitude: float = 0.5, dt: float = 1e-3, plant: Plant | None = None,
                              progress: bool = False) -> Log:
    """The same experiment on any URDF (root welded, every DOF excited by ``amplitude`` [rad] around
    the middle of its range, or around 0 when unlimited); no sensors. ``model_name`` goes into the
    sidecar (default: the URDF path)."""
    import dartpy as dart

    from hiro.model import load_skeleton

    check_excitation(duration, dt, seed)
    sk = load_skeleton(urdf)
    world = dart.simulation.World()
    world.setTimeStep(dt)
    world.setGravity(np.array([0.0, 0.0, -9.81]))
    world.addSkeleton(sk)
    n = sk.getNumDofs()
    q0 = np.zeros(n)
    amp = np.full(n, float(amplitude))
    for i in range(n):
        lo, hi = sk.getDof(i).getPositionLowerLimit(), sk.getDof(i).getPositionUpperLimit()
        if math.isfinite(lo) and math.isfinite(hi):
            q0[i] = 0.5 * (lo + hi)
            amp[i] = min(amplitude, 0.4 * (hi - lo))
    sk.setPositions(q0)
    log = _run(sk, world, q0, amp, duration, seed, dt, plant, progress, None, [])
    log.sidecar.update({"model": model_name or str(urdf),
                        "source": f"hiro.simulate.simulate_model_excitation({urdf}, seed={seed}, duration={duration:g})"})
    return log


#: Limits of one simulated experiment (memory ~0.8 kB per step for HIRO's 21 joints and 5 sensors).
MAX_DURATION_S = 600.0
MAX_STEPS = 600_000
DT_RANGE_S = (1e-5, 1e-2)


def check_excitation(duration: float, dt: float, seed: int = 0) -> None:
    """The limits of one experiment (:data:`MAX_DURATION_S`, :data:`DT_RANGE_S`, :data:`MAX_STEPS`) and
    the seed; :class:`HiroInputError` naming the argument."""
    if not math.isfinite(duration) or not 0 < duration <= MAX_DURATION_S:
        raise HiroInputError(f"--duration must be > 0 s and at most {MAX_DURATION_S:g} s, got {duration:g}")
    if not math.isfinite(dt) or not DT_RANGE_S[0] <= dt <= DT_RANGE_S[1]:
        raise HiroInputError(f"--dt must be in [{DT_RANGE_S[0]:g}, {DT_RANGE_S[1]:g}] s, got {dt:g}")
    if duration / dt > MAX_STEPS:
        raise HiroInputError(f"--duration {duration:g} s at --dt {dt:g} s is {duration / dt:.3g} steps; "
                             f"at most {MAX_STEPS} steps per run")
    check_seed(seed)


def _run(sk, world, q0, amp, duration, seed, dt, plant, progress, read_sensors, sensors) -> Log:
    """The control loop of the experiment (module docstring) on skeleton ``sk`` in ``world``."""
    rng = np.random.default_rng(seed)
    n = sk.getNumDofs()
    names = [sk.getDof(i).getName() for i in range(n)]
    freqs, phases, w = multisine(rng, n)
    inertia = np.diag(np.asarray(sk.getMassMatrix())).copy()
    k_c = inertia * OMEGA ** 2
    c_c = 2 * ZETA * inertia * OMEGA
    if plant is not None and plant.modify is not None:
        plant.modify(sk)
    steps = int(round(duration / dt))
    T = np.arange(steps + 1) * dt
    Q = np.empty((steps + 1, n)); V = np.empty((steps + 1, n)); TAU = np.empty((steps + 1, n))
    QD = np.empty((steps + 1, n)); F = np.empty((steps + 1, len(sensors), 3))
    Q[0], V[0] = sk.getPositions(), sk.getVelocities()
    if read_sensors:
        F[0] = read_sensors()
    every = max(1, steps // 50)
    for k in range(steps):
        qr, dqr = reference(T[k], q0, amp, freqs, phases, w)
        QD[k] = qr
        TAU[k] = k_c * (qr - Q[k]) + c_c * (dqr - V[k]) + np.asarray(sk.getGravityForces())
        extra = np.zeros(n) if plant is None or plant.extra_torque is None else plant.extra_torque(Q[k], V[k])
        applied = TAU[k] if plant is None or plant.actuator is None else plant.actuator(TAU[k])
        sk.setForces(applied + extra)
        world.step()
        Q[k + 1], V[k + 1] = sk.getPositions(), sk.getVelocities()
        if read_sensors:
            F[k + 1] = read_sensors()
        if k % every == 0:
            _progress(k / steps, progress)
    _progress(1.0, progress)
    QD[steps] = reference(T[steps], q0, amp, freqs, phases, w)[0]
    TAU[steps] = TAU[steps - 1]
    tau_c = TAU
    if read_sensors:  # F[k+1] is what acted during step k: align it with τ_k
        F[:-1] = F[1:].copy()
    if not np.isfinite(Q).all():
        raise RuntimeError("excitation simulation diverged (non-finite joint positions)")
    side = {
        "gravity": [0.0, 0.0, -9.81],
        "excitation": {"seed": seed, "dt": dt, "band_hz": [F_MIN, F_MAX], "sines_per_joint": N_SINES,
                       "bandwidth_hz": OMEGA / (2 * math.pi), "damping_ratio": ZETA,
                       "amplitude_rad": dict(zip(names, amp.round(6).tolist()))},
        "notes": "simulated: tau is the explicit joint-space controller torque, centred on t (see hiro.simulate)",
    }
    return Log(t=T, q={nm: Q[:, i] for i, nm in enumerate(names)}, dq={nm: V[:, i] for i, nm in enumerate(names)},
               tau={nm: tau_c[:, i] for i, nm in enumerate(names)}, qd={nm: QD[:, i] for i, nm in enumerate(names)},
               f={s: F[:, i] for i, s in enumerate(sensors)}, sidecar=side)
