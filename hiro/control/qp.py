"""The one place that calls a QP solver: a dense QP of fixed size, set up once, updated each tick.

Every QP of the controller (the force distribution, the arm QP) is written in one form::

    minimise    ½ xᵀ H x + gᵀ x                      x ∈ Rⁿ
    subject to  A x = b                              (n_eq rows)
                l ≤ C x ≤ u                          (n_in rows, two-sided; ±inf allowed)
                lb ≤ x ≤ ub                          (box; ±inf allowed)

and solved by one of :data:`SOLVERS`, each through its native interface, set up on the first
call and only updated afterwards (warm-started where the solver supports it):

* ``daqp``: DAQP dual active-set (``daqp.Model``: ``setup`` once, ``update`` + ``solve``; the
  active set of the previous tick is the warm start). The default (``hiro bench control``).
* ``osqp``: OSQP ADMM (``osqp.OSQP``: the sparsity pattern is declared dense once, ``update``
  replaces the values, warm-started from the previous primal/dual; eps 1e-7, no polishing: OSQP 1.x prints on every
  polish).
* ``quadprog``: Goldfarb-Idnani (``quadprog.solve_qp``; stateless, no warm start).
* ``proxqp``: ProxQP dense (``proxsuite.proxqp.dense.QP``: ``init`` then one ``solve`` right away,
  as ProxQP 0.8 segfaults on ``update`` before the first solve, then ``update`` + ``solve`` warm
  from the previous result).

``solve`` returns a :class:`QPSolution`; ``ok`` is False when the solver reports the problem
infeasible or fails. ``x`` is then the last iterate or zeros, never NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hiro.errors import HiroInputError

SOLVERS = ("daqp", "osqp", "quadprog", "proxqp")
DEFAULT_SOLVER = "daqp"
BIG = 1e20  # stands for infinity in solvers that want finite bounds


class UnknownSolverError(HiroInputError):
    """A ``--solver`` name that is not one of :data:`SOLVERS` or whose package is missing."""


def check_solver(name: str) -> str:
    if name not in SOLVERS:
        raise UnknownSolverError(f"--solver: unknown QP solver {name!r}; use one of {', '.join(SOLVERS)}")
    return name


def solver_available(name: str) -> bool:
    mod = {"daqp": "daqp", "osqp": "osqp", "quadprog": "quadprog", "proxqp": "proxsuite"}[check_solver(name)]
    try:
        __import__(mod)
    except ImportError:
        return False
    return True


@dataclass
class QPSolution:
    x: np.ndarray
    ok: bool
    status: str


class DenseQP:
    """A dense QP of fixed size ``n`` variables, ``n_eq`` equalities, ``n_in`` two-sided rows.

    ``solve(H, g, A, b, C, l, u, lb, ub)``: shapes (n,n), (n,), (n_eq,n), (n_eq,), (n_in,n),
    (n_in,), (n_in,), (n,), (n,); pass ``None`` for an absent part.
    """

    def __init__(self, n: int, n_eq: int = 0, n_in: int = 0, solver: str = DEFAULT_SOLVER):
        self.solver = check_solver(solver)
        if not solver_available(solver):
            raise UnknownSolverError(f"--solver {solver}: its Python package is not installed "
                                     f"(pip install {'proxsuite' if solver == 'proxqp' else solver})")
        self.n, self.n_eq, self.n_in = int(n), int(n_eq), int(n_in)
        self._ready = False
        self._zero = np.zeros(self.n)
        n_ = self.n
        self._empty = {"A": np.zeros((0, n_)), "b": np.zeros(0), "C": np.zeros((0, n_)),
                       "l": np.full(self.n_in, -math.inf), "u": np.full(self.n_in, math.inf),
                       "lb": np.full(n_, -math.inf), "ub": np.full(n_, math.inf)}
        for v in self._empty.values():
            v.flags.writeable = False
        self._impl = {"daqp": _Daqp, "osqp": _Osqp, "quadprog": _Quadprog, "proxqp": _ProxQP}[solver](self.n, self.n_eq, self.n_in)

    def solve(self, H, g, A=None, b=None, C=None, l=None, u=None, lb=None, ub=None) -> QPSolution:
        """``H=None``: the Hessian of the previous call (not sent to the solver again)."""
        if H is None:
            H, self._impl.h_new = self._H, False
        else:
            self._H, self._impl.h_new = H, True
        e = self._empty        # absent parts: the same (never written) arrays every call
        A = e["A"] if A is None else A
        b = e["b"] if b is None else b
        C = e["C"] if C is None else C
        l = e["l"] if l is None else l
        u = e["u"] if u is None else u
        lb = e["lb"] if lb is None else lb
        ub = e["ub"] if ub is None else ub
        try:
            x, ok, status = self._impl.solve(H, g, A, b, C, l, u, lb, ub)
        except ValueError as exc:  # quadprog: "constraints are inconsistent", "matrix G is not positive definite"
            x, ok, status = None, False, str(exc)
        if x is None or not np.isfinite(x).all():
            return QPSolution(self._zero.copy(), False, status if x is None else "non-finite")
        return QPSolution(np.array(x, float), ok, status)     # a copy: a solver may reuse its buffer


def _fin(v):
    return np.minimum(np.maximum(v, -BIG), BIG)     # np.clip(v, -BIG, BIG), cheaper


class _Daqp:
    def __init__(self, n, n_eq, n_in):
        import daqp

        self.model = daqp.Model()
        self.n, self.n_eq, self.n_in = n, n_eq, n_in
        m = n_eq + n_in
        self.M = np.zeros((m, n))
        self.bu = np.zeros(n + m)
        self.bl = np.zeros(n + m)
        self.sense = np.zeros(n + m, dtype=np.int32)
        self.sense[n:n + n_eq] = 5
        self.ready = False
        self._lb = self._ub = self._l = self._u = None

    def solve(self, H, g, A, b, C, l, u, lb, ub):
        n, ne = self.n, self.n_eq
        if ne:
            self.M[:ne] = A
        if self.n_in:
            self.M[ne:] = C
        if lb is not self._lb or ub is not self._ub:      # the same (unchanged) arrays: no refill
            np.minimum(np.maximum(ub, -BIG, out=self.bu[:n]), BIG, out=self.bu[:n])    # _fin, in place
            np.minimum(np.maximum(lb, -BIG, out=self.bl[:n]), BIG, out=self.bl[:n])
            self._lb, self._ub = lb, ub
        if ne:
            self.bu[n:n + ne] = b
            self.bl[n:n + ne] = b
        if l is not self._l or u is not self._u:
            self.bu[n + ne:], self.bl[n + ne:] = _fin(u), _fin(l)
            self._l, self._u = l, u
        H = np.ascontiguousarray(H, float)
        g = np.ascontiguousarray(g, float)
        if not self.ready:
            flag = self.model.setup(H, g, self.M, self.bu, self.bl, self.sense.copy())
            flag = flag[0] if isinstance(flag, tuple) else flag
            if flag < 0:
                return None, False, f"daqp setup {flag}"
            self.ready = True
        else:
            Hu = H if self.h_new else None
            if self.M.shape[0]:
                self.model.update(H=Hu, f=g, A=self.M, bupper=self.bu, blower=self.bl)
            else:
                self.model.update(H=Hu, f=g, bupper=self.bu, blower=self.bl)
        x, _, flag, _ = self.model.solve()
        if flag < 0:  # infeasible or failed: the next tick starts from a fresh set-up
            self.ready = False
        return x, flag >= 1, f"daqp {flag}"


class _Osqp:
    def __init__(self, n, n_eq, n_in):
        import osqp
        from scipy import sparse

        self.osqp, self.sparse = osqp, sparse
        self.n, self.n_eq, self.n_in = n, n_eq, n_in
        m = n_eq + n_in + n
        self.m = m
        self.M = np.zeros((m, n))
        self.M[n_eq + n_in:] = np.eye(n)
        self.l = np.zeros(m)
        self.u = np.zeros(m)
        self.iu = np.triu_indices(n)
        # column-major order of the upper triangle (CSC data order)
        order = np.lexsort((self.iu[0], self.iu[1]))
        self.iu = (self.iu[0][order], self.iu[1][order])
        self.prob = None

    def _csc_dense(self, Mat):
        r, c = Mat.shape
        return self.sparse.csc_matrix((Mat.ravel(order="F"), np.tile(np.arange(r), c), np.arange(0, r * c + 1, r)), shape=(r, c))

    def solve(self, H, g, A, b, C, l, u, lb, ub):
        n, ne, ni = self.n, self.n_eq, self.n_in
        self.M[:ne] = A
        self.M[ne:ne + ni] = C
        self.l[:ne], self.u[:ne] = b, b
        self.l[ne:ne + ni], self.u[ne:ne + ni] = _fin(l), _fin(u)
        self.l[ne + ni:], self.u[ne + ni:] = _fin(lb), _fin(ub)
        Px = np.asarray(H, float)[self.iu] if (self.h_new or self.prob is None) else None
        if self.prob is None:
            P = self.sparse.csc_matrix((Px, self.iu[0], np.concatenate([[0], np.cumsum(np.arange(1, n + 1))])), shape=(n, n))
            self.prob = self.osqp.OSQP()
            self.prob.setup(P, np.asarray(g, float), self._csc_dense(self.M), self.l, self.u, verbose=False,
                            eps_abs=1e-7, eps_rel=1e-7, polishing=False, warm_starting=True, max_iter=4000)
        else:
            if self.h_new:
                self.prob.update(q=np.asarray(g, float), l=self.l, u=self.u, Px=Px, Ax=self.M.ravel(order="F"))
            else:
                self.prob.update(q=np.asarray(g, float), l=self.l, u=self.u, Ax=self.M.ravel(order="F"))
        res = self.prob.solve(raise_error=False)
        status = str(res.info.status)
        ok = status.lower() in ("solved", "solved inaccurate")
        return res.x, ok, f"osqp {status}"


class _Quadprog:
    def __init__(self, n, n_eq, n_in):
        import quadprog

        self.qp = quadprog
        self.n = n

    def solve(self, H, g, A, b, C, l, u, lb, ub):
        n = self.n
        rows = [A]
        rhs = [b]
        I = np.eye(n)
        for Mat, lo, hi in ((C, l, u), (I, lb, ub)):
            fl, fu = np.isfinite(lo), np.isfinite(hi)
            rows += [Mat[fl], -Mat[fu]]
            rhs += [lo[fl], -hi[fu]]
        Cm = np.vstack(rows).T
        x = self.qp.solve_qp(np.asarray(H, float), -np.asarray(g, float), np.ascontiguousarray(Cm), np.concatenate(rhs),
                             A.shape[0])[0]
        return x, True, "quadprog solved"


class _ProxQP:
    def __init__(self, n, n_eq, n_in):
        import proxsuite

        self.px = proxsuite.proxqp
        self.n, self.n_eq, self.n_in = n, n_eq, n_in
        self.qp = None
        self.C = np.zeros((n_in + n, n))
        self.C[n_in:] = np.eye(n)
        self.l = np.zeros(n_in + n)
        self.u = np.zeros(n_in + n)

    def solve(self, H, g, A, b, C, l, u, lb, ub):
        n, ni = self.n, self.n_in
        self.C[:ni] = C
        self.l[:ni], self.u[:ni] = _fin(l), _fin(u)
        self.l[ni:], self.u[ni:] = _fin(lb), _fin(ub)
        H = np.asarray(H, float)
        g = np.asarray(g, float)
        Aeq = np.asarray(A, float) if self.n_eq else None
        beq = np.asarray(b, float) if self.n_eq else None
        if self.qp is None:
            self.qp = self.px.dense.QP(n, self.n_eq, ni + n)
            self.qp.settings.eps_abs = 1e-7
            self.qp.settings.eps_rel = 0.0
            self.qp.settings.verbose = False
            self.qp.init(H, g, Aeq, beq, self.C, self.l, self.u)
            self.qp.solve()  # before any update (ProxQP 0.8 warm-start trap)
            self.qp.settings.initial_guess = self.px.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        else:
            self.qp.update(H if self.h_new else None, g, Aeq, beq, self.C, self.l, self.u)
            self.qp.solve()
        st = self.qp.results.info.status
        ok = st == self.px.QPSolverOutput.PROXQP_SOLVED
        return self.qp.results.x.copy(), ok, f"proxqp {st.name}"
