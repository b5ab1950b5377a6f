"""Force distribution: the desired tool wrench becomes fingertip forces (spec §5.1, issue 8 item 1).

Each tick, for n contacts and a desired generalised tool force F_d (n_wrench = 6 + k: force [N],
moment [N·m] about the tool origin, then one torque [N·m] per revolute tool joint, e.g. the
tweezers' hinge, eqs. 13 and 24)::

    minimise    f_Cᵀ W f_C                                  f_C = col[f_C1 .. f_Cn] ∈ R³ⁿ [N]
    subject to  D_toolᵀ f_C = F_d                           (n_wrench equalities, eqs. 13/24)
                f_Ci ∈ P(max_force_i)                       (finger force limit, below)
                f_Ci · u_i ≤ pull_off_i                     (magnet: tensile component)

f_Ci is the force finger i applies on its sphere, in the frame of D_tool's rows (Σ_b for
:class:`hiro.kinematics.ToolKinematics`); u_i (unit) is the direction along which that force pulls
the ball out of its magnet seat. W = diag(w_i I₃) (``weights`` (n,) or (3n,), default 1).

**Force limit, a polyhedral inner approximation of the ball ‖f_Ci‖ ≤ max_force_i.** P(R) is the
cuboctahedron {|f_x|, |f_y|, |f_z| ≤ R/√2 and |f_x| + |f_y| + |f_z| ≤ √2 R}: its 12 vertices lie on
the sphere of radius R, so every feasible force satisfies ‖f_Ci‖ ≤ R, and every force with
‖f_Ci‖ ≤ R/√2 ≈ 0.71 R is feasible (along a face diagonal the full R is reached, along a body
diagonal 0.82 R). Rows: the box as variable bounds, the octahedron as 4 two-sided rows per contact,
the magnet as 1 row: 5n rows.

**Infeasible ticks.** When no f_C satisfies the equality and the limits (the solver says so), the
second QP returns the least-squares-closest feasible forces::

    minimise ‖D_toolᵀ f_C − F_d‖² + ε f_Cᵀ W f_C   subject to the same limits    (ε = 1e-6)

and the result is flagged ``feasible = False``. A solver failure in that second QP (it is always
feasible: f_C = 0 is) returns f_C = 0. Never NaN.

The solver (``solver``, one of :data:`hiro.control.qp.SOLVERS`) is called through
:class:`hiro.control.qp.DenseQP`: set up on the first tick, updated afterwards.

**No limit active** (``shortcut``, on by default). Without the inequalities the problem's minimiser
is closed form (the KKT system of the equality-constrained problem)::

    f* = W⁻¹ D_tool (D_toolᵀ W⁻¹ D_tool)⁻¹ F_d

and when f* satisfies the equality to round-off (‖D_toolᵀf* − F_d‖ ≤ 1e-9 (1 + ‖F_d‖²)^½; a
rank-deficient D_tool, e.g. two contacts left for a 6-wrench, fails it) and every limit (with no
tolerance) it *is* the QP's solution: an active-set solver (DAQP) starts from the same point with
an empty active set and stops there; the others converge to it within their tolerance. So each
tick first forms f* (a 6×6 solve) and checks it against the rows and the box in one product;
only otherwise is the solver called. ``calls`` / ``solver_calls`` count the ticks and the solver's
share (``hiro bench control`` reports it). The two agree to round-off (test).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hiro.control.qp import DEFAULT_SOLVER, DenseQP
from hiro.errors import HiroInputError
from hiro.fastsolve import solve

#: The octahedral face normals (each row gives the two faces ±s·f ≤ √2 R).
_OCTA = np.array([[1.0, 1.0, 1.0], [1.0, 1.0, -1.0], [1.0, -1.0, 1.0], [-1.0, 1.0, 1.0]])
EPS_LS = 1e-6
_F64 = np.dtype(np.float64)
TOL = 1e-6  # [N]: tolerance on the limits and the equality when checking a solution


class DistributionError(HiroInputError):
    """Bad input to the force distribution (a shape, a negative limit, a non-finite number)."""


@dataclass(frozen=True)
class DistributionLimits:
    """Per-contact limits [N], shapes (n,).

    max_force: bound on the norm of each fingertip force, imposed through the polyhedral inner
        approximation of the module docstring (never exceeded; the full value is reached along
        the polytope's vertex directions).
    pull_off: magnet pull-off force: the tensile component f_Ci · u_i must stay below it.
    """

    max_force: np.ndarray
    pull_off: np.ndarray


class DistributionResult:
    """f_C (3n,) [N]; feasible (False: the least-squares-closest feasible forces were returned,
    the tick flagged); residual (n_wrench,) D_toolᵀ f_C − F_desired, formed when first asked for."""

    __slots__ = ("f_C", "feasible", "_residual", "_D", "_F")

    def __init__(self, f_C: np.ndarray, feasible: bool, residual: np.ndarray | None = None, D=None, F=None):
        self.f_C, self.feasible, self._residual, self._D, self._F = f_C, feasible, residual, D, F

    @property
    def residual(self) -> np.ndarray:
        if self._residual is None:
            self._residual = self._D.T @ self.f_C - self._F
        return self._residual

    def __repr__(self) -> str:
        return f"DistributionResult(f_C={self.f_C!r}, feasible={self.feasible}, residual={self.residual!r})"


class ForceDistribution:
    """The distribution QP of the module docstring, set up once for ``n_contacts`` and ``n_wrench``."""

    def __init__(self, n_contacts: int, n_wrench: int, limits: DistributionLimits,
                 weights: np.ndarray | None = None, solver: str = DEFAULT_SOLVER, shortcut: bool = True):
        n = int(n_contacts)
        if n < 1 or int(n_wrench) < 1:
            raise DistributionError(f"force distribution: need n_contacts >= 1 and n_wrench >= 1, got {n_contacts}, {n_wrench}")
        self.n, self.m = n, int(n_wrench)
        mf = np.asarray(limits.max_force, float).reshape(-1)
        po = np.asarray(limits.pull_off, float).reshape(-1)
        if mf.shape != (n,) or po.shape != (n,):
            raise DistributionError(f"force distribution: max_force and pull_off must have shape ({n},), "
                                    f"got {mf.shape} and {po.shape}")
        if not (np.all(np.isfinite(mf)) and np.all(mf > 0)):
            raise DistributionError(f"force distribution: max_force must be finite and > 0 N, got {mf.tolist()}")
        if not (np.all(np.isfinite(po)) and np.all(po >= 0)):
            raise DistributionError(f"force distribution: pull_off must be finite and >= 0 N, got {po.tolist()}")
        self.limits = DistributionLimits(mf.copy(), po.copy())
        w = np.ones(n) if weights is None else np.asarray(weights, float).reshape(-1)
        if w.shape == (n,):
            w = np.repeat(w, 3)
        if w.shape != (3 * n,) or not np.all(np.isfinite(w)) or not np.all(w > 0):
            raise DistributionError(f"force distribution: weights must be (n,) or (3n,) positive numbers, got shape {w.shape}")
        self.w = w
        self._winv = (1.0 / w)[:, None]        # W⁻¹ as a column scale (3n, 1)
        self.shortcut = bool(shortcut)
        self.calls = 0
        self.solver_calls = 0
        self.H = np.diag(2.0 * w)
        self.g0 = np.zeros(3 * n)
        a = np.repeat(mf / np.sqrt(2.0), 3)
        self.lb, self.ub = -a, a.copy()
        # rows: 4 octahedral rows per contact, then one magnet row per contact
        # C, l, u are views of [C; I], [l; -ub], [u; ub]: the check of a solution (``_inside``) is
        # one product and two comparisons
        self._Cx = np.zeros((8 * n, 3 * n))
        self._Cx[5 * n:] = np.eye(3 * n)
        self._hl, self._hu = np.empty(8 * n), np.empty(8 * n)
        self._hl[5 * n:], self._hu[5 * n:] = -self.ub, self.ub
        self.C, self.l, self.u = self._Cx[:5 * n], self._hl[:5 * n], self._hu[:5 * n]
        for i in range(n):
            self.C[4 * i:4 * i + 4, 3 * i:3 * i + 3] = _OCTA
            self.l[4 * i:4 * i + 4] = -np.sqrt(2.0) * mf[i]
            self.u[4 * i:4 * i + 4] = np.sqrt(2.0) * mf[i]
        self.l[4 * n:] = -np.inf
        self.u[4 * n:] = po
        self.solver = solver
        self.qp_eq = DenseQP(3 * n, self.m, 5 * n, solver)
        self.qp_ls = DenseQP(3 * n, 0, 5 * n, solver)
        self.AT = np.zeros((self.m, 3 * n))
        self._mag_r = np.repeat(4 * n + np.arange(n), 3)          # C[4n + i, 3i:3i+3] = u_i
        self._mag_c = np.arange(3 * n)
        self._first = True
        # the shortcut's check, every limit one-sided: G f ≤ h (octahedron both ways, magnets, box
        # both ways), one product and one comparison
        oct_ = self.C[:4 * n]
        self._G = np.vstack([oct_, -oct_, np.zeros((n, 3 * n)), np.eye(3 * n), -np.eye(3 * n)])
        self._h = np.concatenate([self.u[:4 * n], -self.l[:4 * n], po, self.ub, -self.lb])
        self._gmag_r = np.repeat(8 * n + np.arange(n), 3)         # G[8n + i, 3i:3i+3] = u_i
        self._unit_w = bool(np.all(w == 1.0))
        self._shape = ((3 * n, self.m), (self.m,), (n, 3))

    def _check(self, D_tool, F_desired, pull_dirs):
        n, m = self.n, self.m
        if (type(D_tool) is np.ndarray and type(F_desired) is np.ndarray and type(pull_dirs) is np.ndarray
                and D_tool.dtype == _F64 and F_desired.dtype == _F64 and pull_dirs.dtype == _F64):
            D, F, U = D_tool, F_desired, pull_dirs          # the controller's arrays: no conversion
            if F.ndim != 1:
                F = F.reshape(-1)
        else:
            D = np.asarray(D_tool, float)
            F = np.asarray(F_desired, float).reshape(-1)
            U = np.asarray(pull_dirs, float)
        if D.shape != (3 * n, m) or F.shape != (m,) or U.shape != (n, 3):
            raise DistributionError(f"force distribution: expected D_tool ({3 * n}, {m}), F_desired ({m},), pull_dirs ({n}, 3); "
                                    f"got {D.shape}, {F.shape}, {U.shape}")
        if not math.isfinite(float(D.sum() + F.sum() + U.sum())):   # one sum: NaN or inf anywhere shows
            raise DistributionError("force distribution: D_tool, F_desired and pull_dirs must be finite")
        return D, F, U

    def _inside(self, f: np.ndarray, tol: float) -> bool:
        """The rows as set up for this tick (octahedron, magnets) and the box, in one product."""
        r = self._Cx @ f        # [C f; f]: |f| <= ub + tol is f <= ub + tol and f >= −ub − tol
        return bool((r <= self._hu + tol).all() and (r >= self._hl - tol).all())

    def satisfies_limits(self, f_C: np.ndarray, pull_dirs: np.ndarray, tol: float = TOL) -> bool:
        """True when f_C is inside the polytope and below every magnet's pull-off force."""
        f = np.asarray(f_C).reshape(self.n, 3)
        ok_box = np.all(np.abs(f) <= self.ub.reshape(self.n, 3) + tol)
        ok_oct = np.all(np.abs(f @ _OCTA.T) <= (np.sqrt(2.0) * self.limits.max_force)[:, None] + tol)
        ok_mag = np.all(np.sum(f * pull_dirs, axis=1) <= self.limits.pull_off + tol)
        return bool(ok_box and ok_oct and ok_mag)

    def solve(self, D_tool: np.ndarray, F_desired: np.ndarray, pull_dirs: np.ndarray,
              gram_inv: np.ndarray | None = None) -> DistributionResult:
        """f_C for this tick (module docstring). Shapes (3n, n_wrench), (n_wrench,), (n, 3).
        ``gram_inv``: (D_toolᵀ D_tool)⁻¹ if the caller has it (used with unit weights only)."""
        n = self.n
        self.calls += 1
        if (self.shortcut and type(D_tool) is np.ndarray and type(F_desired) is np.ndarray
                and type(pull_dirs) is np.ndarray and (D_tool.shape, F_desired.shape, pull_dirs.shape) == self._shape
                and D_tool.dtype == _F64 and F_desired.dtype == _F64 and pull_dirs.dtype == _F64):
            # the equality-constrained minimiser; the QP's solution when it violates no limit. A
            # non-finite input gives a non-finite r and goes on to the checks below
            D, F = D_tool, F_desired
            DW = D if self._unit_w else D * self._winv
            DT = D.T
            try:
                f = D @ (gram_inv @ F) if (gram_inv is not None and self._unit_w) else DW @ solve(DT @ DW, F)
            except np.linalg.LinAlgError:   # a singular grasp map: the solver decides
                f = None
            if f is not None:
                # the equality holds to round-off (a rank-deficient grasp map, e.g. two contacts
                # for a 6-wrench, gives a singular or ill-conditioned system: the solver decides)
                res = DT @ f - F
                if float(res @ res) <= 1e-18 * (1.0 + float(F @ F)):
                    self._G[self._gmag_r, self._mag_c] = pull_dirs.ravel()
                    r = self._G @ f
                    if (r <= self._h).all() and math.isfinite(r.sum()):
                        return DistributionResult(f, True, res)
        D, F, U = self._check(D_tool, F_desired, pull_dirs)
        self.solver_calls += 1
        self.C[self._mag_r, self._mag_c] = U.ravel()     # the magnet rows (one fancy assignment)
        self.AT[:] = D.T
        sol = self.qp_eq.solve(self.H if self._first else None, self.g0, self.AT, F, self.C, self.l, self.u, self.lb, self.ub)
        self._first = False
        if sol.ok:
            f = sol.x
            r = D.T @ f - F
            scale = 1.0 + np.abs(F).max()
            if np.abs(r).max() <= 1e-4 * scale and self._inside(f, 1e-4 * scale):
                return DistributionResult(f, True, r)
        # least-squares-closest feasible forces
        H = 2.0 * (D @ D.T) + EPS_LS * self.H
        g = -2.0 * (D @ F)
        sol = self.qp_ls.solve(H, g, None, None, self.C, self.l, self.u, self.lb, self.ub)
        f = sol.x if (sol.ok or self.satisfies_limits(sol.x, U, 1e-4)) else np.zeros(3 * n)
        return DistributionResult(f, False, D.T @ f - F)
