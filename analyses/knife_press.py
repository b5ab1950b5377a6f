"""``hiro simulate knife-press``: the operator presses the knife into soft tissue and slides it.

Set-up: the knife held by the fingers the connection analysis chooses (``hiro connect knife``;
or ``fingers``), the operator's hand (:class:`hiro.sim.operator.Operator`) on the knife's grip
(the tool frame origin), a penalty surface (:class:`hiro.sim.environment.PenaltySurface`) a little
below the blade tip (the sidecar's working point). The operator's reference, as shares of the
duration T: still (0-10 %), down by ``press_depth`` (10-30 %), a slide of ``slide`` along the world
x (30-65 %), still (65-80 %), back up (80-100 %), each a smooth cosine step. The controller
displays the surface's force: the fingers push the blade up, the operator feels it.

Figures (:func:`metrics`): the RMS of ‖F_felt − F_env‖ after the first transient (from 0.2 s after
the first contact) against the peak ‖F_env‖; the largest loop-closure error; the largest
fingertip force reading against ``finger.max_fingertip_force``; the PI at the start and the end;
the share of ticks the distribution was infeasible; the events.
"""

from __future__ import annotations

import math

import numpy as np

from hiro.analyses.experiment import rms, run_loop
from hiro.analyses.setup import ExperimentResult, build, check_duration, check_environment, smooth_step
from hiro.control.controller import load_control_params
from hiro.params import value
from hiro.sim.environment import PenaltySurface
from hiro.sim.operator import Reference

PHASES = (0.10, 0.30, 0.65, 0.80)


def knife_reference(p0, R0, T: float, depth: float, slide: float):
    a, b, c, d = (T * s for s in PHASES)

    none = np.zeros(0)

    def ref(t: float) -> Reference:
        z, dz = smooth_step(t, a, b)
        x, dx = smooth_step(t, b, c)
        u, du = smooth_step(t, d, T)
        p = p0 + np.array([slide * x, 0.0, -depth * (z - u)])
        v = np.array([slide * dx, 0.0, -depth * (dz - du)])
        return Reference(p, v, R0, none, none)

    return ref


def knife_press(duration: float = 6.0, seed: int = 0, *, solver: str = "daqp", arm_qp: bool = True, fingers=None,
                stiffness: float | None = None, damping: float | None = None, friction_comp=None,
                plant_options=None, progress: bool = False, depth: float | None = None,
                slide: float | None = None, params: dict | None = None, control: dict | None = None) -> ExperimentResult:
    C = control if control is not None else load_control_params()
    check_duration(duration, float(value(C, "knife_press.max_duration")))
    K = float(value(C, "knife_press.stiffness")) if stiffness is None else float(stiffness)
    D = float(value(C, "knife_press.damping")) if damping is None else float(damping)
    check_environment(K, D)
    env = build("knife", fingers, seed=seed, solver=solver, arm_qp=arm_qp, friction_comp=friction_comp,
                plant_options=plant_options, params=params, control=C)
    spec = env.model.spec
    link, off = spec.working_point
    tip0 = env.model.point_world(link, off)
    surface = PenaltySurface(tip0 - np.array([0, 0, float(value(C, "knife_press.surface_below_tip"))]), K, D,
                             float(value(C, "knife_press.drag")), link=link, offset=off)
    env.controller.scene = surface
    dep = float(value(C, "knife_press.press_depth")) if depth is None else depth
    sl = float(value(C, "knife_press.slide")) if slide is None else slide
    env.operator.reference = knife_reference(env.p0, env.R0, duration, dep, sl)
    rec = run_loop(env.plant, env.controller, duration, operator=env.operator, scene=surface, progress=progress,
                   label="knife-press")
    log = rec.log
    log.sidecar.update(env.sidecar(f"hiro simulate knife-press --duration {duration:g} --seed {seed} --solver {solver}"
                                   + ("" if arm_qp else " --no-arm-qp"), rec.events))
    log.sidecar["environment"] = {"kind": "penalty_surface", "stiffness_N_per_m": K, "damping_Ns_per_m": D,
                                  "point": surface.point.round(6).tolist(), "normal": [0, 0, 1],
                                  "working_point": {"link": link, "position": list(map(float, off))}}
    return ExperimentResult(log, metrics(log, env), rec.split_ns, rec.events)


def metrics(log, env) -> dict:
    t = log.t
    Fe = np.column_stack([log.extra[f"F_env:{a}"] for a in "xyz"])
    Ff = np.column_stack([log.extra[f"F_felt:{a}"] for a in "xyz"])
    ne = np.linalg.norm(Fe, axis=1)
    contact = np.flatnonzero(ne > 1e-9)
    out = {"force_peak_N": float(ne.max()) if ne.size else 0.0}
    if contact.size:
        t_c = t[contact[0]] + 0.2
        sel = t >= t_c
        err = np.linalg.norm(Ff[sel] - Fe[sel], axis=1)
        out.update(force_rms_error_N=rms(err), transient_until_s=float(t_c))
        out["force_rms_ratio"] = out["force_rms_error_N"] / out["force_peak_N"] if out["force_peak_N"] > 0 else math.nan
    else:
        out.update(force_rms_error_N=math.nan, force_rms_ratio=math.nan, transient_until_s=math.nan)
    out.update(common_metrics(log, env))
    return out


def common_metrics(log, env) -> dict:
    held = [f"{f}_sensor" for f in env.model.fingers]
    fmax = max(float(np.linalg.norm(log.f[s], axis=1).max()) for s in held)
    pi = log.extra["pi"]
    return {"loop_error_max_mm": float(np.max(log.extra["loop_error_mm"])),
            "fingertip_force_max_N": fmax, "fingertip_force_limit_N": float(value(env.params, "finger.max_fingertip_force")),
            "pi_start": float(pi[0]), "pi_end": float(pi[-1]), "pi_min": float(pi.min()),
            "w_a_start": float(log.extra["w_a"][0]), "w_a_end": float(log.extra["w_a"][-1]),
            "infeasible_share": float(1.0 - np.mean(log.extra["feasible"])),
            "position_mode_ticks": int(np.count_nonzero(log.extra["mode_position"])),
            "fingers": list(env.model.fingers)}
