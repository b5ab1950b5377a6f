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

from dataclasses import dataclass

import numpy as np

from hiro.performance import log_abs_det_gradient, normalise_w_a, scale_vector, w_q, w_q_gradient


@dataclass
class PIState:
    pi: float
    w_a_bar: float
    w_q: float
    grad: np.ndarray        # (6,) ∂PI/∂q_A [1/rad]
    grad_w_a: np.ndarray    # (6,) ∂W̄_A/∂q_A
    grad_w_q: np.ndarray    # (6,)


def pi_gradient(model, alpha: float, beta: float, gamma: float, revolute=None) -> PIState:
    """PI and its analytic gradient over the arm joints at the model's current state."""
    n = model.n
    rev = [True] * model.k if revolute is None else revolute
    s = scale_vector(model.n_tool, rev, model.L)
    Dh = model.D_tool * s
    grasp = float(np.prod(np.linalg.svd(Dh, compute_uv=False)))
    q = model.robot.getPositions()
    J, Z, JA = model.Jw, model.Zw, model.JA
    detJ = float(np.prod(np.abs(np.linalg.det(J / model.L))))
    dqdA = -np.linalg.solve(J, JA)                                   # (n, 3, 6)
    glog = np.einsum("nj,njk->k", log_abs_det_gradient(J, Z), dqdA)
    qF = q[model.fidx]
    wq = float(np.sum(w_q(qF, model.flo, model.fhi, gamma)))
    gwq = np.einsum("nj,njk->k", w_q_gradient(qF, model.flo, model.fhi, gamma), dqdA)
    d = model.n_tool + 3 * n
    wab = float(normalise_w_a(grasp * detJ, d))
    g_wa = wab / d * glog
    grad = alpha * g_wa + beta * gwq
    return PIState(alpha * wab + beta * wq, wab, wq, grad, g_wa, gwq)


def pi_task(grad: np.ndarray, weight: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(H, c) = (0, −weight ∇PI): minimising it raises PI to first order."""
    return np.zeros((grad.size, grad.size)), -weight * np.asarray(grad)


def motion_cost(gamma_matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H, c) = (Γ, 0): Q_A of eq. (27)."""
    G = np.asarray(gamma_matrix, float)
    return G, np.zeros(G.shape[0])
