"""Force distribution QP (issue 8 item 1) against scipy's SLSQP on the same problem, for every solver."""

import numpy as np
import pytest
from scipy.optimize import minimize

from hiro.control.distribution import DistributionError, DistributionLimits, ForceDistribution
from hiro.control.qp import SOLVERS, solver_available
from hiro.kinematics import skew

SOLVERS_HERE = [s for s in SOLVERS if solver_available(s)]


def grasp_map(points):
    """D_tool (3n × 6) of a rigid tool: ṗ_Ci = ṗ − [r_i×] ω."""
    return np.vstack([np.hstack([np.eye(3), -skew(r)]) for r in points])


PTS = np.array([[0.0, 0.025, 0.0], [0.040, -0.015, 0.0], [-0.030, -0.015, 0.010]])
U = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.6, 0.8]])
LIM = DistributionLimits(np.array([3.6, 3.6, 3.0]), np.array([1.0, 4.5, 4.5]))
SQ2 = np.sqrt(2.0)


def polytope_constraints(lim, U, n):
    cons = []
    octa = np.array([[1, 1, 1], [1, 1, -1], [1, -1, 1], [-1, 1, 1]], float)
    for i in range(n):
        R = lim.max_force[i]
        sl = slice(3 * i, 3 * i + 3)
        for s in octa:
            cons.append({"type": "ineq", "fun": lambda f, s=s, sl=sl, R=R: SQ2 * R - s @ f[sl]})
            cons.append({"type": "ineq", "fun": lambda f, s=s, sl=sl, R=R: SQ2 * R + s @ f[sl]})
        cons.append({"type": "ineq", "fun": lambda f, i=i, sl=sl: lim.pull_off[i] - U[i] @ f[sl]})
    bounds = [(-R / SQ2, R / SQ2) for R in np.repeat(lim.max_force, 3)]
    return cons, bounds


def reference(D, F, lim, U, ls=False):
    n = D.shape[0] // 3
    cons, bounds = polytope_constraints(lim, U, n)
    if ls:
        def fun(f):
            return np.sum((D.T @ f - F) ** 2) + 1e-6 * f @ f
    else:
        cons = cons + [{"type": "eq", "fun": lambda f: D.T @ f - F}]

        def fun(f):
            return f @ f
    # the least-squares objective is ~10² N² at an infeasible wrench: an ftol of 1e-14 asks for
    # rounding error and SLSQP then stops with "positive directional derivative" depending on the
    # BLAS's summation order (seen single-threaded); the comparison below is at 1e-3
    r = minimize(fun, np.zeros(3 * n), method="SLSQP", constraints=cons, bounds=bounds,
                 options={"ftol": 1e-10 if ls else 1e-14, "maxiter": 500})
    assert r.success, r.message
    return r.x


@pytest.mark.parametrize("solver", SOLVERS_HERE)
def test_feasible_wrenches_match_the_reference_and_respect_the_limits(solver):
    D = grasp_map(PTS)
    fd = ForceDistribution(3, 6, LIM, solver=solver)
    rng = np.random.default_rng(1)
    active = 0
    for _ in range(12):
        F = np.concatenate([rng.normal(0, 1.5, 3), rng.normal(0, 0.03, 3)])
        res = fd.solve(D, F, U)
        if not res.feasible:
            continue
        ref = reference(D, F, LIM, U)
        assert np.max(np.abs(res.residual)) < 1e-5
        assert np.allclose(res.f_C, ref, atol=2e-4), (solver, res.f_C - ref)
        f = res.f_C.reshape(3, 3)
        assert np.all(np.linalg.norm(f, axis=1) <= LIM.max_force + 1e-6)
        assert np.all(np.sum(f * U, axis=1) <= LIM.pull_off + 1e-6)
        # the unconstrained minimum-norm solution differs when a limit is active
        mn = D @ np.linalg.solve(D.T @ D, F)
        active += not np.allclose(mn, res.f_C, atol=1e-4)
    assert active >= 1  # the draws exercise the limits


@pytest.mark.parametrize("solver", SOLVERS_HERE)
def test_magnet_limit_moves_force_to_other_contacts(solver):
    """Lifting the tool off contact 1 (pull along u_1) is capped at its 1 N pull-off force."""
    D = grasp_map(PTS)
    fd = ForceDistribution(3, 6, LIM, solver=solver)
    F = np.array([0.0, 0.0, 1.6, 0.025, 0.0, 0.0])  # up, with a moment about x loading contact 1
    mn = (D @ np.linalg.solve(D.T @ D, F)).reshape(3, 3)
    assert mn[0] @ U[0] > LIM.pull_off[0]  # the unconstrained share would tear contact 1 off
    res = fd.solve(D, F, U)
    assert res.feasible
    assert res.f_C[:3] @ U[0] <= LIM.pull_off[0] + 1e-6
    assert np.max(np.abs(res.residual)) < 1e-5


@pytest.mark.parametrize("solver", SOLVERS_HERE)
def test_infeasible_wrench_returns_the_closest_feasible_forces(solver):
    D = grasp_map(PTS)
    fd = ForceDistribution(3, 6, LIM, solver=solver)
    F = np.array([0.0, 0.0, -30.0, 0.2, -0.1, 0.0])  # far beyond 3 × 3.6 N
    res = fd.solve(D, F, U)
    assert not res.feasible
    assert np.all(np.isfinite(res.f_C))
    assert np.allclose(res.residual, D.T @ res.f_C - F)
    assert fd.satisfies_limits(res.f_C, U)
    ref = reference(D, F, LIM, U, ls=True)
    # the least-squares distance is what is unique (f may move in the null space of D_toolᵀ)
    assert np.linalg.norm(res.residual) == pytest.approx(np.linalg.norm(D.T @ ref - F), rel=1e-3)
    # the tick after an infeasible one is solved normally
    ok = fd.solve(D, np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0]), U)
    assert ok.feasible and np.max(np.abs(ok.residual)) < 1e-5


def test_degenerate_map_never_gives_nan():
    fd = ForceDistribution(3, 6, LIM)
    res = fd.solve(np.zeros((9, 6)), np.ones(6), U)
    assert not res.feasible and np.all(np.isfinite(res.f_C)) and np.all(np.isfinite(res.residual))


def test_bad_input_is_named():
    with pytest.raises(DistributionError, match="max_force"):
        ForceDistribution(3, 6, DistributionLimits(np.array([1.0, -1.0, 1.0]), np.ones(3)))
    with pytest.raises(DistributionError, match="shape"):
        ForceDistribution(3, 6, DistributionLimits(np.ones(2), np.ones(3)))
    fd = ForceDistribution(3, 6, LIM)
    with pytest.raises(DistributionError, match="D_tool"):
        fd.solve(np.zeros((6, 6)), np.zeros(6), U)
    with pytest.raises(DistributionError, match="finite"):
        fd.solve(np.full((9, 6), np.nan), np.zeros(6), U)
    from hiro.control.qp import UnknownSolverError, DenseQP
    with pytest.raises(UnknownSolverError, match="--solver"):
        DenseQP(3, solver="gurobi")


@pytest.mark.parametrize("solver", SOLVERS_HERE)
def test_shortcut_gives_the_solvers_answer_and_calls_it_exactly_when_a_limit_binds(solver):
    """The closed-form equality-constrained minimiser is returned only when it violates no limit
    (then it is the QP's solution: the solver, run on the same tick, agrees); when a limit binds
    the solver runs and the answer is the solver's. Wrenches and pull directions drawn at random,
    weights unequal, about half the draws large enough that some limit is active."""
    rng = np.random.default_rng(20261215)
    w = np.array([1.0, 2.5, 0.7])
    with_cut = ForceDistribution(3, 6, LIM, weights=w, solver=solver)
    without = ForceDistribution(3, 6, LIM, weights=w, solver=solver, shortcut=False)
    bound = 0
    for k in range(40):
        pts = PTS + rng.normal(0, 0.004, PTS.shape)
        D = grasp_map(pts)
        Uk = U + rng.normal(0, 0.2, U.shape)
        Uk /= np.linalg.norm(Uk, axis=1, keepdims=True)
        F = rng.normal(0, 1.0 if k % 2 else 4.0, 6) * np.array([1, 1, 1, 0.02, 0.02, 0.02])
        before = with_cut.solver_calls
        a, b = with_cut.solve(D, F, Uk), without.solve(D, F, Uk)
        called = with_cut.solver_calls > before
        # the closed form, and whether it is inside every limit, computed here independently
        Wi = np.repeat(1.0 / w, 3)[:, None]
        f_star = Wi * D @ np.linalg.solve(D.T @ (Wi * D), F)
        inside = with_cut.satisfies_limits(f_star, Uk, tol=-1e-9)
        outside = not with_cut.satisfies_limits(f_star, Uk, tol=1e-9)
        assert not (inside and called) and not (outside and not called), (k, inside, outside, called)
        bound += called
        assert np.allclose(a.residual, D.T @ a.f_C - F)
        if solver == "proxqp" and not (a.feasible and b.feasible):
            # ProxQP (eps 1e-7, warm-started: path dependent) sometimes misses the 1e-4 equality
            # check on these unequally weighted draws and flags the tick; the shortcut's exact
            # answer is never flagged
            assert a.feasible or called
            continue
        assert a.feasible == b.feasible
        tol = 1e-6 if solver != "proxqp" else 2e-3    # ProxQP's eps (README: up to 9e-4 off)
        assert np.allclose(a.f_C, b.f_C, atol=tol * (1 + np.abs(b.f_C).max())), (k, a.f_C, b.f_C)
        assert np.allclose(a.residual, D.T @ a.f_C - F)
    assert with_cut.calls == 40 and without.solver_calls == 40
    assert 5 <= bound <= 35, bound      # both branches exercised


@pytest.mark.parametrize("solver", ["daqp", "quadprog"])
def test_shortcut_leaves_a_rank_deficient_grasp_to_the_solver(solver):
    """Two contacts left for a 6-wrench (a ball came off): D_toolᵀ D_tool is singular, the closed
    form is garbage; the shortcut must not return it (it did, before the equality check)."""
    lim = DistributionLimits(np.array([3.6, 3.6]), np.array([4.5, 4.5]))
    D = grasp_map(PTS[:2])
    rng = np.random.default_rng(7)
    with_cut = ForceDistribution(2, 6, lim, solver=solver)
    without = ForceDistribution(2, 6, lim, solver=solver, shortcut=False)
    for _ in range(10):
        F = rng.normal(0, 0.3, 6) * np.array([1, 1, 1, 0.02, 0.02, 0.02])
        a, b = with_cut.solve(D, F, U[:2]), without.solve(D, F, U[:2])
        assert a.feasible == b.feasible and np.allclose(a.f_C, b.f_C, atol=1e-6)
    assert with_cut.solver_calls == 10
