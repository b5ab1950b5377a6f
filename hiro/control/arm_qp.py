"""The arm QP (eqs. 26-27): stacks the objective pieces of :mod:`hiro.control.tasks` and the
bounds of :mod:`hiro.control.limits` and calls the solver (:class:`hiro.control.qp.DenseQP`,
set up once):

    minimise   ½ vᵀ Γ v − ∇PIᵀ v              v = q̇_Ad (6,) [rad/s]
    subject to lb ≤ v ≤ ub                     joint position (with margin) and velocity limits

then q_Ad ← q_Ad + v Δt each tick; v is held for ``horizon`` ticks between QPs. The arm torque of eq. (26) is formed by the controller:
τ_A = K4 (q_Ad − q_A) + K5 (q̇_Ad − q̇_A) + g_A(q) + Σ_i J_i,Aᵀ f_di (the reaction of the finger
forces, J_i,A the seat's linear Jacobian over the arm: the same as J_Aᵀ col[Σ F_di, Σ (p_i − p_hb) × F_di]).
"""

from __future__ import annotations

import numpy as np

from hiro.control.limits import velocity_bounds
from hiro.control.qp import DenseQP
from hiro.control.tasks import motion_cost, pi_task


class ArmQP:
    def __init__(self, gamma_matrix: np.ndarray, lower: np.ndarray, upper: np.ndarray, v_max: np.ndarray,
                 dt: float, margin: float = np.radians(3.0), solver: str = "daqp"):
        self.G = np.asarray(gamma_matrix, float)
        self.lower, self.upper, self.v_max = lower, upper, np.asarray(v_max, float)
        self.dt, self.margin = dt, margin
        self.qp = DenseQP(6, 0, 0, solver)
        self.last_ok = True
        self._first = True
        self.solver = solver
        # the Hessian does not depend on the state: Γ (motion cost) + 0 (the PI task is linear)
        H1, self._c1 = motion_cost(self.G)
        self.H = H1 + pi_task(np.zeros(6))[0]

    def solve(self, q_d: np.ndarray, grad_pi: np.ndarray, horizon: int = 1) -> np.ndarray:
        """v (6,) [rad/s], held for ``horizon`` ticks (the position bounds cover all of them)."""
        c = self._c1 + pi_task(grad_pi)[1]
        lb, ub = velocity_bounds(q_d, self.lower, self.upper, self.margin, self.v_max, self.dt * horizon)
        sol = self.qp.solve(self.H if self._first or self.solver == "quadprog" else None, c, lb=lb, ub=ub)
        self._first = False
        self.last_ok = sol.ok
        return np.minimum(np.maximum(sol.x, lb), ub) if sol.ok else np.zeros(6)     # np.clip, cheaper
