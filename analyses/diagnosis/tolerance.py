"""The model's stated uncertainty, as a torque: what the residual may be on a correct model.

A DART model is built from nominal link inertias and lengths; the device differs from them within
stated tolerances (``params/diagnosis.toml``: every link's mass and inertia within ``±ε_I``
relative, every joint's offset from its parent within ``±ε_L``). On a gravity-loaded joint such a
difference leaves a smooth, state-dependent residual of a few times the sensor noise, which is not
evidence of an unnamed effect. With ``p_i`` the relative change of link ``i``'s inertia (or of
joint ``i``'s offset) and ``∂τ_ID/∂p_i`` its effect on the inverse-dynamics torque (a finite
difference of DART's inverse dynamics, never a second model), the residual the tolerances can
produce on joint ``j`` has the RMS

.. math::  σ_{tol,j} = \\sqrt{ Σ_i ε_i² \\, \\overline{(∂τ_{ID,j}/∂p_i)²} }      [N·m]

(every parameter at its tolerance, the independent contributions added in quadrature, the mean
over the analysed rows). The ``unexplained`` verdict (:mod:`hiro.analyses.diagnosis.verdicts`)
compares a joint's residual with ``\\sqrt{σ_j² + σ_{tol,j}²}``: the noise scale plus the model's own
uncertainty, not a threshold tuned to any draw. The adversarial generator perturbs its plant within
the same tolerances (it is the device the model is stated to describe); the drawn values the
diagnosis never sees.
"""

from __future__ import annotations

import numpy as np

#: Rows used for the finite differences (evenly thinned): the RMS of a smooth torque needs few.
TOL_ROWS = 400


def stated_tolerances() -> tuple[float, float]:
    """``(ε_I, ε_L)`` from ``params/diagnosis.toml``."""
    from hiro.params import load_params, params_dir, value

    p = load_params(params_dir() / "diagnosis.toml")
    return float(value(p, "tolerance.inertia")), float(value(p, "tolerance.length"))


def tolerance_scale(replay, rows, cols=None, tolerances: tuple[float, float] | None = None) -> np.ndarray:
    """``σ_tol`` (n_dof,) [N·m] of the (extended) ``replay`` on the rows ``rows`` (module docstring);
    only the joint columns ``cols`` are computed (others 0). The replay's skeleton is restored."""
    n_dof = len(replay.joints)
    out = np.zeros(n_dof)
    cols = list(range(n_dof)) if cols is None else sorted(int(c) for c in cols)
    if not cols or len(rows.t) < 2:
        return out
    take = np.unique(np.linspace(0, len(rows.t) - 1, min(TOL_ROWS, len(rows.t))).round().astype(int))
    acc = np.zeros(n_dof)
    for eps, dt in sensitivities(replay, rows.take(take), tolerances):
        acc += eps ** 2 * np.mean(dt ** 2, axis=0)
    out[cols] = np.sqrt(acc[cols])
    return out


def sensitivities(replay, d, tolerances: tuple[float, float] | None = None, cols=None):
    """Yield ``(ε_i, ∂τ_ID/∂p_i)`` for every stated model parameter ``p_i`` (a link's mass and
    inertia, a joint's offset from its parent, both relative), the derivative (n_rows, n_dof)
    [N·m] on the rows of ``d`` by a finite difference of the replay's own inverse dynamics. The
    replay's skeleton is restored after each. ``cols``: only the parameters that can move the
    torque of one of these joint columns (a link below one of them)."""
    from hiro.analyses.diagnosis.effects import scale_body

    eps_i, eps_l = stated_tolerances() if tolerances is None else tolerances
    q = replay.true_q(d.q, d.tau)
    F = d.F

    def tau():
        return replay.combine(replay.base_dynamics(q, d.dq, d.ddq), replay.jacobians(q), F)

    sk = replay.skel
    wanted = None if cols is None else {int(c) for c in cols}

    def moves(body) -> bool:  # the body hangs below one of the wanted joints
        return wanted is None or any(int(body.getDependentGenCoordIndex(k)) in wanted
                                     for k in range(body.getNumDependentGenCoords()))

    t0 = tau()
    h = 1e-2  # a relative step: inverse dynamics is linear in inertia, smooth in the lengths
    for i in range(sk.getNumBodyNodes()):
        b = sk.getBodyNode(i)
        if b.getMass() <= 1e-5 or eps_i <= 0 or not moves(b):
            continue
        scale_body(b, 1 + h)
        dt = (tau() - t0) / h
        scale_body(b, 1 / (1 + h))
        yield eps_i, dt
    for i in range(sk.getNumJoints()):
        jt = sk.getJoint(i)
        T = jt.getTransformFromParentBodyNode()
        x = np.asarray(T.translation()).copy()
        if eps_l <= 0 or not np.any(x) or not moves(jt.getChildBodyNode()):
            continue
        T.set_translation(x * (1 + h))
        jt.setTransformFromParentBodyNode(T)
        dt = (tau() - t0) / h
        T.set_translation(x)
        jt.setTransformFromParentBodyNode(T)
        yield eps_l, dt
