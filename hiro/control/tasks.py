"""Pieces of the arm QP's objective (eq. 27), each a function of the model state returning (H, c)
of ½ vᵀ H v + cᵀ v over the arm joint velocities v (6,) [rad/s].

**PI task** (:func:`pi_gradient`, :func:`pi_task`): raise PI = α W̄_A + β W_q (eq. 14 with the
normalised W̄_A = W_A^(1/d) of :mod:`hiro.performance`, variant E) of the held fingers. The
contacts are held in the world while the arm moves, so (``hiro.performance`` docstring)

    dq_Fi/dq_A = −J_i⁻¹ J_i,A                          J_i, J_i,A: the seat's world linear Jacobian
                                                       over finger i's joints (3×3) and the arm (3×6)
    ∂ log W_E/∂q_A = Σ_i g_iᵀ dq_Fi/dq_A,  g_ij = tr(J_i⁻¹ ∂J_i/∂q_ij)     (D_tool's factor is constant)
    ∂W̄_A/∂q_A = (W̄_A/d) ∂ log W_E/∂q_A,   ∂W_q/∂q_A = Σ_i (∂W_q/∂q_Fi)ᵀ dq_Fi/dq_A

all from the model's DART Jacobians: no finite differences, no IK. The task is linear:
H = 0, c = −∇PI.

**Motion cost** Q_A (:func:`motion_cost`): ½ vᵀ Γ v, Γ (6×6) [s/rad² per PI unit], limits the arm
motion (eq. 27's −½ ΔqᵀΓΔq with Δq = v Δt absorbed in Γ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hiro.fastsolve import det, inv
from hiro.performance import log_abs_det_gradient, scale_vector


_SCALE: dict = {}   # scale_vector per (n_tool, revolute joints, L): constant, kept


@dataclass
class PIState:
    pi: float
    w_a_bar: float
    w_q: float
    grad: np.ndarray        # (6,) ∂PI/∂q_A [1/rad]
    grad_w_a: np.ndarray    # (6,) ∂W̄_A/∂q_A
    grad_w_q: np.ndarray    # (6,)


def pi_gradient(model, alpha: float, beta: float, gamma: float, revolute=None) -> PIState:
    """PI and its analytic gradient over the arm joints at the model's current state (the joint
    angles of its last :meth:`~hiro.control.model.ControlModel.update`)."""
    n = model.n
    rev = [True] * model.k if revolute is None else revolute
    key = (model.n_tool, tuple(rev), model.L)
    s = _SCALE.get(key)
    if s is None:
        s = _SCALE[key] = scale_vector(*key)
    # Π σ(D̂_tool) = √det(D̂ᵀD̂) (performance._sqrt_det_gram by the singular values; the 6×6 Gram
    # determinant is the same number, a tenth of the cost)
    Dh = model.D_tool * s
    grasp = math.sqrt(max(float(det(Dh.T @ Dh)), 0.0))
    J, Z, JA = model.Jw, model.Zw, model.JA
    detJ = abs(math.prod(det(J).tolist())) / model.L ** (3 * n)      # Π |det(J_i / L)|
    Jinv = inv(J)
    dqdA = -(Jinv @ JA)                                    # (n, 3, 6) dq_F/dq_A = −J⁻¹ J_A
    qF = model.q[model.fidx]
    # W_q (eq. 16) and its gradient from the same two exponentials (performance.w_q, w_q_gradient)
    ea = np.exp(-gamma * (qF - model.flo))
    eb = np.exp(gamma * (qF - model.fhi))
    wq = -float((ea + eb).sum())
    # Σ_i (∂ log|det J_i|/∂q_Fi · α W̄_A/d + β ∂W_q/∂q_Fi) dq_Fi/dq_A, one contraction for both
    d = model.n_tool + 3 * n
    wab = max(grasp * detJ, 0.0) ** (1.0 / d)          # performance.normalise_w_a, on a Python float
    gw = np.empty((2, 3 * n))                             # [∂ log|det J_i|/∂q_Fi ; ∂W_q/∂q_Fi], stacked
    gw[0] = log_abs_det_gradient(J, Z, Jinv).ravel()
    np.multiply(gamma, ea - eb, out=gw[1].reshape(n, 3))
    glog, gwq = gw @ dqdA.reshape(3 * n, 6)               # Σ_i over the fingers in one product
    g_wa = wab / d * glog
    grad = alpha * g_wa + beta * gwq
    return PIState(alpha * wab + beta * wq, wab, wq, grad, g_wa, gwq)


def pi_task(grad: np.ndarray, weight: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(H, c) = (0, −weight ∇PI): minimising it raises PI to first order. H is a shared read-only
    zero matrix (the task is linear)."""
    n = grad.size
    H = _ZEROS.get(n)
    if H is None:
        H = _ZEROS[n] = np.zeros((n, n))
        H.flags.writeable = False
    return H, -weight * np.asarray(grad)


_ZEROS: dict = {}


def motion_cost(gamma_matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H, c) = (Γ, 0): Q_A of eq. (27)."""
    G = np.asarray(gamma_matrix, float)
    return G, np.zeros(G.shape[0])
