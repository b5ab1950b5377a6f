"""``hiro stiffness``: the displayable-stiffness sweep of the paper's Fig. 21, in simulation.

Protocol (spec §5.2, [seed]): for each virtual damping D (steps of 5 N·s/m), raise the virtual
stiffness K in steps until the device vibrates; the largest K before that is the maximum
displayable stiffness for that D. Here the participant is the operator model holding the knife
still, pressed onto the penalty surface (the reference goes down over 0.3 s to a depth that asks
about ``press_force`` of the surface, then holds). A run at (K, D) **fails** when

* the surface force oscillates in the last ``window`` seconds with a peak-to-peak above
  ``osc_threshold`` × ``press_force`` (20 %; sustained: the second half of the window at least
  half the first), or
* contact is lost in that window (the surface force drops to zero; a bounce during the press
  transient before the window is not a failure: it is not the sustained vibration the protocol
  is about), or
* the fingers saturate (the distribution is infeasible on more than 5 % of the hold's ticks).

K_max(D) is found by bisection on the K grid ``k_step`` (stable at K, unstable above assumed
monotone), up to ``k_max``. Beside it the passivity bound of a sampled virtual wall (Colgate):
b > K T/2 + B, i.e. K < 2 (b − B)/T, with T the period and b the device's own damping at the
working point along the surface normal, from the finger damping (controller K3 + the plant's
viscous friction) through the closed chain: B_tool = D_toolᵀ J_CF⁻ᵀ diag(d) J_CF⁻¹ D_tool and
b = 1 / (nᵀ D_p B_tool⁻¹ D_pᵀ n). The published figure: ≈ 6 kN/m for the real device [seed].

The plant runs ``substeps`` (``[stiffness_sweep] substeps``, 10) DART steps per 1 ms period, the
command held: a device integrated at the control period itself (N = 1) has no zero-order-hold
energy leak, and its boundary is DART's integrator limit K < 4m/T² − 2(b + D)/T, which falls with
D (the ``hiro stiffness`` of before, 56 kN/m at D = 0 down to none from D = 30). Beside each row
the 1-DOF theory of :mod:`hiro.analyses.stiffness_theory` at the model's projected masses and
dampings (:func:`~hiro.analyses.stiffness_theory.loop_from_model`), with the same N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hiro.analyses.setup import build, choose_fingers
from hiro.control.controller import load_control_params
from hiro.errors import HiroInputError
from hiro.params import load_params, value
from hiro.sim.environment import ElasticObject, PenaltySurface
from hiro.sim.operator import Reference
from hiro.sim.plant import PlantOptions

HOLD_START = 0.5
TOOLS = ("knife", "tweezers")


@dataclass
class Trial:
    K: float
    D: float
    stable: bool
    reason: str
    ptp_N: float     # peak-to-peak of the surface force over the last half window


def trial(K: float, D: float, fingers, *, duration: float = 1.5, window: float = 0.6, press_force: float = 1.0,
          osc_threshold: float = 0.2, params=None, control=None, substeps: int = 1, logs: dict | None = None,
          tool: str = "knife") -> Trial:
    """One (K, D) run: the operator presses (knife) or pinches (tweezers) with about ``press_force``
    [N] and holds; judged on the last ``window`` seconds (module docstring)."""
    e = build(tool, fingers, params=params, control=control, plant_options=PlantOptions(substeps=substeps))
    env, probe = (_knife_setup if tool == "knife" else _tweezers_setup)(e, K, D, press_force)
    e.controller.scene = env
    steps = int(round(duration / e.plant.dt))
    depth_log = np.zeros(steps)
    force_log = np.zeros(steps)
    feas = np.zeros(steps, bool)
    for k in range(steps):
        r = e.plant.read()
        cmd = e.controller.tick(r)
        e.plant.apply(cmd)
        depth_log[k], force_log[k] = probe()
        feas[k] = e.controller.rec.feasible
    t = np.arange(steps) * e.plant.dt
    if logs is not None:
        logs.update(t=t, depth=depth_log, force=force_log, feasible=feas)
    hold = t >= HOLD_START
    win = t >= duration - window
    f = force_log[win]
    half = f.size // 2
    ptp1, ptp2 = float(np.ptp(f[:half])), float(np.ptp(f[half:]))
    if not np.all(np.isfinite(depth_log)):
        return Trial(K, D, False, "diverged", float("nan"))
    if np.any(depth_log[win] <= 0):
        return Trial(K, D, False, "contact lost", ptp2)
    if ptp2 > osc_threshold * press_force and ptp2 >= 0.5 * ptp1:
        return Trial(K, D, False, "sustained oscillation", ptp2)
    if np.mean(~feas[hold]) > 0.05:
        return Trial(K, D, False, "finger forces saturate", ptp2)
    return Trial(K, D, True, "stable", ptp2)


def _ramp(t: float) -> tuple[float, float]:
    """The press reference's half-cosine over the first 0.3 s: share and its rate [1/s]."""
    s = min(1.0, t / 0.3)
    return 0.5 * (1 - math.cos(math.pi * s)), (0.5 * math.pi / 0.3 * math.sin(math.pi * s) if t < 0.3 else 0.0)


def _knife_setup(e, K, D, press_force):
    """The surface ``knife_press.surface_below_tip`` below the blade tip; the hand's reference goes
    down far enough to press with ``press_force`` through the arm spring."""
    m, C = e.model, e.control
    link, off = m.spec.working_point
    tip0 = m.point_world(link, off)
    gap = float(value(C, "knife_press.surface_below_tip"))
    surf = PenaltySurface(tip0 - np.array([0, 0, gap]), K, D, 0.0, link=link, offset=off)
    depth = gap + press_force / e.operator.p.K_arm + (press_force / K if K > 0 else 0.0)
    p0, R0 = e.p0, e.R0

    def ref(t):
        w, dw = _ramp(t)
        return Reference(p0 - np.array([0, 0, depth * w]), np.array([0, 0, -depth * dw]), R0, np.zeros(0), np.zeros(0))

    e.operator.reference = ref
    return surf, lambda: (surf.depth, surf.F_world[2])


def _tweezers_setup(e, K, D, press_force):
    """An elastic object ``stiffness_sweep.tweezers_clearance`` narrower than the nominal tip gap;
    the pinch reference closes the hinge by the angle to touch it plus the pinch spring's share of
    squeezing it with ``press_force`` (gap rate per hinge rate from the model, ds/dθ)."""
    m, C = e.model, e.control
    r = e.plant.read()
    m.update(r.q, r.dq)                               # the model at the start state (for ds/dθ)
    (l1, o1), (l2, o2) = m.spec.tips["tip_1"], m.spec.tips["tip_2"]
    gap0 = float(np.linalg.norm(m.point_world(l1, o1) - m.point_world(l2, o2)))
    clear = float(value(C, "stiffness_sweep.tweezers_clearance"))
    obj = ElasticObject(gap0 - clear, K, D, (l1, tuple(o1)), (l2, tuple(o2)))
    dsdth = abs(float(_gap_direction(m)[6]))          # m/rad
    th0 = e.plant.tool_skel.getPositions()[6:].copy()
    K_p = e.operator.p.K_pinch
    close = (clear + (press_force / K if K > 0 else 0.0)) / dsdth + press_force * dsdth / K_p
    p0, R0 = e.p0, e.R0
    sign = -1.0 if _gap_direction(m)[6] > 0 else 1.0   # the hinge direction that closes the gap

    def ref(t):
        w, dw = _ramp(t)
        return Reference(p0, np.zeros(3), R0, th0 + sign * close * w, sign * close * dw * np.ones_like(th0))

    e.operator.reference = ref
    return obj, lambda: ((obj.width - obj.gap) if np.isfinite(obj.gap) else 0.0, obj.force)


def _gap_direction(m) -> np.ndarray:
    """d (6+k,): ṡ = dᵀ v_tool, the tweezers' tip-gap rate (the object's generalised force is F d)."""
    (l1, o1), (l2, o2) = m.spec.tips["tip_1"], m.spec.tips["tip_2"]
    u = m.point_world(l1, o1) - m.point_world(l2, o2)
    u /= np.linalg.norm(u)
    return (m.point_map(l1, o1) - m.point_map(l2, o2)).T @ u


def env_direction(m, tool: str) -> np.ndarray:
    """d (6+k,) of the environment's 1-DOF coordinate on v_tool: the blade tip's velocity along the
    surface normal (world z) for the knife, the tip-gap rate for the tweezers."""
    if tool == "knife":
        link, off = m.spec.working_point
        return m.point_map(link, off).T @ np.array([0.0, 0.0, 1.0])
    return _gap_direction(m)


def device_damping(fingers, params=None, control=None, tool: str = "knife") -> float:
    """b [N·s/m]: the device's own damping along the environment's coordinate (the knife's blade
    tip along the surface normal, the tweezers' tip gap; module docstring), at the nominal pose:
    b = 1/(dᵀ B_tool⁻¹ d) with d = :func:`env_direction`."""
    from hiro.control.model import ControlModel

    P = params if params is not None else load_params()
    C = control if control is not None else load_control_params()
    m = ControlModel(tool, fingers, params=P)
    m.update(m.q0, np.zeros(m.ndof))
    dj = float(value(C, "finger.K3")) + float(np.mean(value(P, "finger.damping")))
    n3 = 3 * m.n
    Jcf = np.zeros((n3, n3))
    for i in range(m.n):
        Jcf[3 * i:3 * i + 3, 3 * i:3 * i + 3] = m.Jc[i]
    A = np.linalg.solve(Jcf, m.D_tool)                      # q̇_F = J_CF⁻¹ D_tool v
    B_tool = dj * A.T @ A
    d = env_direction(m, tool)
    return float(1.0 / (d @ np.linalg.solve(B_tool, d)))


def sweep(dampings, *, k_step: float | None = None, k_max: float | None = None, fingers=None, duration: float = 1.5,
          progress=None, params=None, control=None, substeps: int | None = None, theory: bool = True,
          tool: str = "knife") -> dict:
    P = params if params is not None else load_params()
    C = control if control is not None else load_control_params()
    N = int(value(C, "stiffness_sweep.substeps")) if substeps is None else int(substeps)
    if N < 1:
        raise HiroInputError(f"--substeps must be >= 1, got {N}")
    ks = float(value(C, "stiffness_sweep.k_step")) if k_step is None else float(k_step)
    km = float(value(C, "stiffness_sweep.k_max")) if k_max is None else float(k_max)
    if not (ks > 0 and km > ks):
        raise HiroInputError(f"--k-step and --k-max must satisfy 0 < k_step < k_max, got {ks}, {km}")
    dampings = [float(x) for x in dampings]
    if any(not (math.isfinite(x) and x >= 0) for x in dampings):
        raise HiroInputError(f"--damping values must be >= 0 N s/m, got {dampings}")
    if not (math.isfinite(duration) and 1.0 <= duration <= 60.0):
        raise HiroInputError(f"--trial-duration must be between 1 and 60 s (the judged window is the last 0.6 s "
                             f"after a 0.3 s press), got {duration}")
    if tool not in TOOLS:
        raise HiroInputError(f"--tool {tool}: the stiffness sweep knows {', '.join(TOOLS)}")
    fs = choose_fingers(tool, fingers, P)
    dt = float(value(P, "control.period"))
    b = device_damping(fs, P, C, tool=tool)
    loop = numbers = None
    if theory:
        from hiro.analyses.stiffness_theory import k_max as theory_k_max, loop_from_model
        loop, numbers = loop_from_model(fs, P, C, substeps=N, tool=tool)
    rows, trials = [], []
    n_grid = int(km // ks)
    for i, D in enumerate(dampings):
        lo, hi = 0, n_grid + 1     # grid index: lo stable (K = 0 trivially), hi unstable (beyond k_max)
        last = {}
        while hi - lo > 1:
            mid = (lo + hi) // 2
            tr = trial(mid * ks, D, fs, duration=duration, params=P, control=C, substeps=N, tool=tool)
            trials.append(tr)
            last[mid] = tr
            if tr.stable:
                lo = mid
            else:
                hi = mid
        reason = last[hi].reason if hi in last else f"stable up to k_max = {km:g} N/m"
        row = {"D": D, "K_max": lo * ks, "first_unstable_K": hi * ks if hi <= n_grid else None,
               "reason": reason, "passivity_K_max": max(0.0, 2.0 * (b - D) / dt)}
        if loop is not None:
            row["theory_K_max"] = theory_k_max(loop, D, k_hi=max(4.0 * km, 4e5))
        rows.append(row)
        if progress is not None:
            progress(i + 1, len(dampings))
    th = None
    if loop is not None:
        th = {"model": "analyses/stiffness_theory.py, 1-DOF along " + ("the surface normal at the blade tip" if tool == "knife"
                                                                      else "the tips' gap"),
              "loop": dict(loop.__dict__), "projected": numbers}
    return {"tool": tool, "fingers": fs, "k_step": ks, "k_max": km, "period_s": dt, "substeps": N,
            "device_damping_b": b, "theory": th,
            "published_max_stiffness": float(value(P, "experiment.max_displayable_stiffness")),
            "rows": rows, "trials": [tr.__dict__ for tr in trials]}


def format_table(res: dict) -> str:
    lines = [f"displayable stiffness, {res['tool']} held by {', '.join(res['fingers'])}; K step {res['k_step']:g} N/m, "
             f"T = {res['period_s'] * 1e3:g} ms, plant sub-steps {res.get('substeps', 1)}, "
             f"device damping b = {res['device_damping_b']:.3g} N s/m",
             f"{'D [N s/m]':>10} {'K_max [N/m]':>12} {'first unstable':>15} {'1-DOF theory':>13} "
             f"{'passivity 2(b-D)/T':>19}  reason"]
    for r in res["rows"]:
        fu = f"{r['first_unstable_K']:.0f}" if r["first_unstable_K"] is not None else "-"
        th = f"{r['theory_K_max']:.0f}" if r.get("theory_K_max") is not None else "-"
        lines.append(f"{r['D']:10.1f} {r['K_max']:12.0f} {fu:>15} {th:>13} {r['passivity_K_max']:19.0f}  {r['reason']}")
    if res.get("theory"):
        L, pr = res["theory"]["loop"], res["theory"]["projected"]
        lines.append(f"theory (eigenvalues of the 1 kHz loop, analyses/stiffness_theory.py): m_f {L['m_f'] * 1e3:.1f} g "
                     f"(fingers), m_t {L['m_t'] * 1e3:.1f} g ({res['tool']} {pr['m_knife'] * 1e3:.1f} g + fingertips "
                     f"{pr['m_fingertips'] * 1e3:.2f} g), b_plant {L['b_p']:.2f}, K3 {L['c_s']:.2f} N s/m, "
                     f"hand {L['m_h'] * 1e3:.1f} g behind {L['K_g']:.0f} N/m, {L['substeps']} sub-steps")
    lines.append(f"published (real device, participants): about {res['published_max_stiffness']:.0f} N/m [seed]")
    return "\n".join(lines)


def plot(res: dict, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    D = [r["D"] for r in res["rows"]]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(D, [r["K_max"] for r in res["rows"]], "o-", label="simulated K_max")
    if all(r.get("theory_K_max") is not None for r in res["rows"]):
        ax.plot(D, [r["theory_K_max"] for r in res["rows"]], "s-.", label="1-DOF theory (eigenvalues)")
    ax.plot(D, [r["passivity_K_max"] for r in res["rows"]], "--", label="passivity 2(b − D)/T")
    ax.axhline(res["published_max_stiffness"], color="k", ls=":", label="≈ 6 kN/m reported")
    ax.set_xlabel("virtual damping D [N s/m]"); ax.set_ylabel("max displayable K [N/m]"); ax.legend()
    ax.set_title("displayable stiffness (Fig. 21 analogue)")
    fig.tight_layout(); fig.savefig(path, dpi=100); plt.close(fig)
