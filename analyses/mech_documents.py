"""What each source document fixes beyond the generic analyses, computed on the DART model.

* seed 003 (urological-5dof): the condition number of the five-bar's translational map (the
  2×2 block ẋ, ẏ ← q̇1, q̇2 of the closed-chain Jacobian) swept over the arm B→E (in DART: the
  translation of the wrist joint ``q3``'s origin on link 4) and q2 − q1; the document: minimum
  when l4 − l2 = l3 (here: arm = l3) and q2 − q1 = 90°. The transmission Jacobian J2 of eq. (11)
  and the actuator-space map J = J1 J2 (eq. 3).
* seed 002 (two-dof-haptic): τ = Jᵀ f (eq. 28) with J from eqs. (15)-(23) against DART's
  generalized external force of a tip force (``BodyNode.addExtForce``).
* seed 000 (seven-dof-haptic): eq. (12), the spatial mechanism's Jacobian in its D-H base frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hiro.mechanism import Mechanism
from hiro.params import load_params, params_dir, value


def _P():
    return load_params(params_dir() / "mechanisms.toml")


# ---- seed 003 -------------------------------------------------------------------------------------

def set_wrist_arm(mech: Mechanism, arm: float) -> None:
    """Put the wrist centre E at ``arm`` [m] from the elbow B along link 4 (DART joint origin)."""
    j = mech.skel.getJoint("q3")
    T = j.getTransformFromParentBodyNode()
    T.set_translation([float(arm), 0.0, 0.0])
    j.setTransformFromParentBodyNode(T)


def five_bar_kappa(mech: Mechanism, q1: float, q2: float) -> float:
    """Condition number of the translational 2×2 block (ẋ, ẏ ← q̇1, q̇2) at (q1, q2), closed in DART."""
    qa = mech.q()[mech.act]
    qa[0], qa[1] = q1, q2
    mech.close(qa)
    J = mech.closed_jacobian(mech.body_jacobian(*mech.spec.end_effector))
    s = np.linalg.svd(J[3:5, :2], compute_uv=False)
    return float(s[0] / s[-1])


@dataclass
class ConditionSweep:
    ratios: np.ndarray           # arm / l3
    dq_deg: np.ndarray           # q2 − q1
    kappa: np.ndarray            # (len(ratios), len(dq))
    best_ratio: float
    best_dq_deg: float
    best_kappa: float
    table3_best_dq_deg: float
    table3_kappa: float

    def as_dict(self) -> dict:
        return {"best_arm_over_l3": self.best_ratio, "best_q2_minus_q1_deg": self.best_dq_deg, "best_kappa": self.best_kappa,
                "published": "minimum when l4 - l2 = l3 and q2 - q1 = 90 deg",
                "table3_arm_m": float(value(_P(), "urological_5dof.arm_BE")),
                "table3_best_q2_minus_q1_deg": self.table3_best_dq_deg, "table3_min_kappa": self.table3_kappa,
                "grid": {"ratios": [float(self.ratios[0]), float(self.ratios[-1]), len(self.ratios)],
                         "dq_deg": [float(self.dq_deg[0]), float(self.dq_deg[-1]), len(self.dq_deg)]}}


def condition_sweep(mech: Mechanism, ratios=None, dq_deg=None, q1: float = math.radians(60.0)) -> ConditionSweep:
    """Sweep arm/l3 and q2 − q1; the minimum is refined by a local bounded search on each axis."""
    from scipy.optimize import minimize

    P = _P()
    l3 = float(value(P, "urological_5dof.l3"))
    arm0 = float(value(P, "urological_5dof.arm_BE"))
    ratios = np.linspace(0.5, 1.6, 23) if ratios is None else np.asarray(ratios, float)
    dq_deg = np.linspace(30.0, 150.0, 25) if dq_deg is None else np.asarray(dq_deg, float)
    q_start = mech.q()
    K = np.empty((len(ratios), len(dq_deg)))
    for i, r in enumerate(ratios):
        set_wrist_arm(mech, r * l3)
        mech.set_q(q_start)
        for k, d in enumerate(dq_deg):
            K[i, k] = five_bar_kappa(mech, q1, q1 + math.radians(d))
    i, k = np.unravel_index(np.argmin(K), K.shape)

    def f(x):
        set_wrist_arm(mech, x[0] * l3)
        mech.set_q(q_start)
        return five_bar_kappa(mech, q1, q1 + math.radians(x[1]))
    res = minimize(f, [ratios[i], dq_deg[k]], method="Nelder-Mead", options={"xatol": 1e-7, "fatol": 1e-12})
    # the lengths of Table 3: the best q2 - q1 and the smallest kappa there
    set_wrist_arm(mech, arm0)
    mech.set_q(q_start)
    from scipy.optimize import minimize_scalar

    r3 = minimize_scalar(lambda d: five_bar_kappa(mech, q1, q1 + math.radians(d)), bounds=(30, 150), method="bounded",
                         options={"xatol": 1e-8})
    mech.set_q(q_start)
    mech.close()
    return ConditionSweep(ratios, dq_deg, K, float(res.x[0]), float(res.x[1]), float(res.fun), float(r3.x), float(r3.fun))


def transmission_jacobian(P: dict | None = None) -> np.ndarray:
    """J2 of eq. (11): q̇ = J2 θ̇ (5×5), from the pulley radii in ``params/mechanisms.toml``
    (placeholders: the document gives none)."""
    P = P if P is not None else _P()
    r = np.asarray(value(P, "urological_5dof.capstan_r"), float)
    R = np.asarray(value(P, "urological_5dof.drive_R"), float)
    Ri2 = np.asarray(value(P, "urological_5dof.idler_R"), float)
    J2 = np.zeros((5, 5))
    J2[0, 0] = -r[0] / R[0]
    J2[1, 1] = -r[1] / R[1]
    J2[2, 1] = r[1] * (Ri2[2] - R[2]) / (R[1] * R[2])
    J2[3, 1] = r[1] * Ri2[3] / (R[1] * R[3])
    J2[4, 1] = r[1] * Ri2[4] / (R[1] * R[4])
    for i in (2, 3, 4):
        J2[i, i] = r[i] / R[i]
    return J2


def eq1a(q, l3: float, arm: float) -> np.ndarray:
    """J1 of eq. (1a) (5×5), rows ẋ, ẏ, ωx, ωy, ωz; columns q̇1..q̇5; ``arm`` is its l4 (B→E).
    A closed form of the document, used to check DART's closed-chain Jacobian."""
    q1, q2, q3, q4, q5 = q
    s1, c1, s2, c2 = math.sin(q1), math.cos(q1), math.sin(q2), math.cos(q2)
    s23, c23, s4, c4 = math.sin(q2 + q3), math.cos(q2 + q3), math.sin(q4), math.cos(q4)
    return np.array([[-l3 * s1, arm * s2, 0, 0, 0],
                     [l3 * c1, -arm * c2, 0, 0, 0],
                     [0, 0, 0, s23, -c23 * c4],
                     [0, 0, 0, -c23, -s23 * c4],
                     [0, 1, 1, 0, -s4]])


def urological_extras(mech: Mechanism) -> dict:
    P = _P()
    sweep = condition_sweep(mech)
    J2 = transmission_jacobian(P)
    J1 = mech.closed_jacobian(mech.body_jacobian(*mech.spec.end_effector))[[3, 4, 0, 1, 2]]
    J = J1 @ J2
    # decoupling (section IV): a pure roll / pitch / yaw joint motion moves one actuator only
    inv = np.linalg.inv(J2)
    decoupled = {f"q{i + 1}": [int(k + 1) for k in np.flatnonzero(np.abs(inv[:, i]) > 1e-12)] for i in range(5)}
    s = np.linalg.svd(J, compute_uv=False)
    return {"condition_sweep": sweep.as_dict(),
            "J2_eq11": J2.tolist(), "J2_source": "structure of eq. 11 [seed]; radii are placeholders [assumed]",
            "actuators_moved_by_each_joint": decoupled,
            "J_actuator_space_singular_values": s.tolist()}


# ---- seed 002 -------------------------------------------------------------------------------------

def two_dof_jacobian(t1: float, t2: float, l2: float) -> np.ndarray:
    """Eqs. (15)-(23) (3×2), with eq. (16)'s sign as the derivative of eq. (3) (see params note)."""
    s1, c1, s2, c2 = math.sin(t1), math.cos(t1), math.sin(t2), math.cos(t2)
    return l2 * np.array([[-c2 * s1, -c1 * s2], [c2 * c1, -s1 * s2], [0.0, c2]])


def statics_check(mech: Mechanism, n: int = 20, seed: int = 0) -> dict:
    """τ = Jᵀ f (eq. 28) against DART: the generalized force of a tip force f applied with
    ``addExtForce`` (``getExternalForces``), at ``n`` random configurations within eq. 29."""
    P = _P()
    l2 = float(value(P, "two_dof_haptic.dh")[1][2])
    rng = np.random.default_rng(seed)
    lo = np.radians(value(P, "two_dof_haptic.lower"))
    hi = np.radians(value(P, "two_dof_haptic.upper"))
    sk, tip = mech.skel, mech.body("tip")
    worst_tau = worst_J = 0.0
    for _ in range(n):
        q = rng.uniform(lo, hi)
        f = rng.normal(0, 2.0, 3)
        mech.set_q(q)
        sk.clearExternalForces()
        tip.addExtForce(f, np.zeros(3), False, True)
        tau_dart = np.asarray(sk.getExternalForces())
        J = two_dof_jacobian(q[0], q[1], l2)
        worst_tau = max(worst_tau, float(np.abs(tau_dart - J.T @ f).max()))
        worst_J = max(worst_J, float(np.abs(mech.point_jacobian("tip") - J).max()))
    sk.clearExternalForces()
    return {"samples": n, "max_abs_tau_error_Nm": worst_tau, "max_abs_jacobian_error_m": worst_J,
            "note": "eq. 16 prints J12 = +l2 c1 s2; DART and the derivative of eq. 3 give -l2 c1 s2"}


# ---- seed 000 -------------------------------------------------------------------------------------

def seven_dof_extras(mech: Mechanism, n_samples: int = 60) -> dict:
    """Eq. (12) (the spatial mechanism's Jacobian in its D-H base frame) from DART, and the
    singular values of the user interface's dependent block A_dep (yaw, prismatic, pitch; the
    closed chain is singular where it loses rank) at random closed configurations over Table 1's
    ranges that keep every joint within its limits."""
    sp_base = np.asarray(mech.body("sp_base").getWorldTransform().rotation())
    idx = [mech.index[j] for j in ("sp_x", "sp_y", "sp_z")]
    Jw = mech.body_jacobian("sp_ujoint")[:, idx]          # [ω; v] world
    J_dh = np.vstack([sp_base.T @ Jw[3:], sp_base.T @ Jw[:3]])   # [v; ω] in the D-H base, as eq. 12
    published = np.asarray(value(_P(), "seven_dof_haptic.published_jacobian_spatial"), float)
    rng = np.random.default_rng(0)
    q0 = mech.q()
    smin, worst_q = [], None
    lo = np.array([mech.skel.getDof(int(i)).getPositionLowerLimit() for i in mech.act])
    hi = np.array([mech.skel.getDof(int(i)).getPositionUpperLimit() for i in mech.act])
    dlo = np.array([mech.skel.getDof(int(i)).getPositionLowerLimit() for i in mech.dep])
    dhi = np.array([mech.skel.getDof(int(i)).getPositionUpperLimit() for i in mech.dep])
    tried = 0
    for _ in range(n_samples):
        # independent coordinates anywhere in their Table 1 ranges; closed from the nominal
        # configuration by continuation; kept when the user interface's joints end inside theirs
        mech.set_q(q0)
        qa = rng.uniform(lo, hi)
        tried += 1
        if mech.close(qa) < 1e-9:
            qd = mech.q()[mech.dep]
            if np.all(qd >= dlo - 1e-9) and np.all(qd <= dhi + 1e-9):
                s = np.linalg.svd(mech.loop_jacobian()[:, mech.dep], compute_uv=False)
                smin.append(float(s[-1] / s[0]))
                if s[-1] / s[0] <= min(smin):
                    worst_q = dict(zip(mech.dofs, np.round(mech.q(), 4).tolist()))
    mech.set_q(q0)
    mech.close()
    return {"eq12_from_dart": np.round(J_dh, 12).tolist(), "eq12_published": published.tolist(),
            "eq12_max_abs_error": float(np.abs(J_dh - published).max()),
            "ui_dependent_block_sigma_ratio_min_max": [min(smin), max(smin)] if smin else None,
            "ui_dependent_block_samples": len(smin), "samples_tried": tried, "worst_configuration": worst_q}
