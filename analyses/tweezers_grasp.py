"""``hiro simulate tweezers-grasp``: the operator closes the tweezers on an elastic object, holds,
releases.

Set-up: the tweezers held by the connection analysis's fingers (the thumb on the moving arm),
the operator's hand on the reference arm (the tool frame) and a pinch impedance on the hinge
(:class:`hiro.sim.operator.Operator`), an elastic object between the tips
(:class:`hiro.sim.environment.ElasticObject`, width ``width_share`` × the nominal tip gap). The
pinch reference, as shares of the duration T: still (0-10 %), closing by ``close_deg`` (10-35 %),
held (35-70 %), released (70-90 %), still. The controller displays the object's reaction as the
hinge torque (the 7th component of F_tool, eq. 24) while holding the tool's weight and cancelling
its opening spring (the operator feels the object only).

Figures: the RMS of τ_felt − τ_env (the hinge torque the operator's pinch receives against the
object's reaction) after the first transient (0.2 s after the first contact) against the peak
|τ_env|; plus the common figures of :func:`hiro.analyses.knife_press.common_metrics`.
"""

from __future__ import annotations

import math

import numpy as np

from hiro.analyses.experiment import rms, run_loop
from hiro.analyses.knife_press import common_metrics
from hiro.analyses.setup import ExperimentResult, build, check_duration, check_environment, smooth_step
from hiro.control.controller import load_control_params
from hiro.params import value
from hiro.sim.environment import ElasticObject
from hiro.sim.operator import Reference

PHASES = (0.10, 0.35, 0.70, 0.90)


def pinch_reference(p0, R0, th0, T: float, close: float):
    a, b, c, d = (T * s for s in PHASES)

    def ref(t: float) -> Reference:
        s1, d1 = smooth_step(t, a, b)
        s2, d2 = smooth_step(t, c, d)
        th = th0 - close * (s1 - s2)
        dth = -close * (d1 - d2) * np.ones_like(th0)
        return Reference(p0, np.zeros(3), R0, th, dth)

    return ref


def tweezers_grasp(duration: float = 6.0, seed: int = 0, *, solver: str = "daqp", arm_qp: bool = True, fingers=None,
                   stiffness: float | None = None, damping: float | None = None, friction_comp=None,
                   plant_options=None, progress: bool = False, params: dict | None = None,
                   control: dict | None = None) -> ExperimentResult:
    C = control if control is not None else load_control_params()
    check_duration(duration, float(value(C, "tweezers_grasp.max_duration")))
    K = float(value(C, "tweezers_grasp.stiffness")) if stiffness is None else float(stiffness)
    D = float(value(C, "tweezers_grasp.damping")) if damping is None else float(damping)
    check_environment(K, D)
    env = build("tweezers", fingers, seed=seed, solver=solver, arm_qp=arm_qp, friction_comp=friction_comp,
                plant_options=plant_options, params=params, control=C)
    m = env.model
    tips = m.spec.tips
    (l1, o1), (l2, o2) = tips["tip_1"], tips["tip_2"]
    gap0 = float(np.linalg.norm(m.point_world(l1, o1) - m.point_world(l2, o2)))
    obj = ElasticObject(float(value(C, "tweezers_grasp.width_share")) * gap0, K, D, (l1, tuple(o1)), (l2, tuple(o2)))
    env.controller.scene = obj
    th0 = env.plant.tool_skel.getPositions()[6:].copy()
    env.operator.reference = pinch_reference(env.p0, env.R0, th0, duration,
                                             math.radians(float(value(C, "tweezers_grasp.close_deg"))))
    rec = run_loop(env.plant, env.controller, duration, operator=env.operator, scene=None, progress=progress,
                   label="tweezers-grasp")
    log = rec.log
    log.sidecar.update(env.sidecar(f"hiro simulate tweezers-grasp --duration {duration:g} --seed {seed} --solver {solver}"
                                   + ("" if arm_qp else " --no-arm-qp"), rec.events))
    log.sidecar["environment"] = {"kind": "elastic_object", "stiffness_N_per_m": K, "damping_Ns_per_m": D,
                                  "width_m": obj.width, "tips": {k: {"link": l, "position": list(map(float, o))}
                                                                 for k, (l, o) in tips.items()}}
    return ExperimentResult(log, metrics(log, env), rec.split_ns, rec.events)


def metrics(log, env) -> dict:
    t = log.t
    name = [k for k in log.extra if k.startswith("tau_env:")][0].split(":", 1)[1]
    te, tf = log.extra[f"tau_env:{name}"], log.extra[f"tau_felt:{name}"]
    contact = np.flatnonzero(np.abs(te) > 1e-9)
    out = {"hinge_torque_peak_Nm": float(np.abs(te).max())}
    if contact.size:
        sel = t >= t[contact[0]] + 0.2
        out["hinge_rms_error_Nm"] = rms(tf[sel] - te[sel])
        out["hinge_rms_ratio"] = out["hinge_rms_error_Nm"] / out["hinge_torque_peak_Nm"]
        out["transient_until_s"] = float(t[contact[0]] + 0.2)
    else:
        out.update(hinge_rms_error_Nm=math.nan, hinge_rms_ratio=math.nan, transient_until_s=math.nan)
    out.update(common_metrics(log, env))
    return out
