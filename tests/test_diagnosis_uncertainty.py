"""Standard errors of the named causes (analyses/diagnosis/uncertainty.py).

Each number is checked against what it claims to be: the spread of the estimate over repeated
noise draws (Monte Carlo, white and coloured), the closed-form delta method of a spring's
reference point, ordinary least squares for a linear forward model, and the truth of re-simulated
free swings whose plant is not the diagnosis model.
"""

from __future__ import annotations

import numpy as np
import pytest

from test_diagnosis_physics import draw_seed  # fixed by default, HIRO_RANDOM_SEEDS=1 draws new ones

from hiro.analyses.diagnosis import uncertainty as unc
from hiro.analyses.diagnosis.noise import effective_n_columns


def _ar1(rng, n, rho, sd):
    e = np.empty(n)
    w = rng.standard_normal(n) * sd * np.sqrt(1 - rho ** 2)
    e[0] = rng.standard_normal() * sd
    for i in range(1, n):
        e[i] = rho * e[i - 1] + w[i]
    return e


def _problem(n=2000):
    """Two causes on two joint columns: A (1 parameter) on both, B (2 parameters) on column 1,
    with regressors that vary slowly against the noise's correlation time."""
    t = np.arange(n)
    a = np.stack([np.sin(2 * np.pi * t / 700), 0.5 * np.cos(2 * np.pi * t / 900)], axis=1)[:, :, None]  # (n, 2, 1)
    b = np.stack([np.sign(np.sin(2 * np.pi * t / 800)), np.sin(2 * np.pi * t / 1300) ** 2], axis=1)[:, None, :]  # (n, 1, 2)
    return a, b


def _fit(a, b, y, sigma):
    n = len(y)
    X = np.zeros((n, 2, 3))
    X[:, :, 0] = a[:, :, 0]
    X[:, 1, 1:] = b[:, 0, :]
    Xw = (X / sigma[None, :, None]).reshape(2 * n, 3)
    yw = (y / sigma[None, :]).reshape(-1)
    th = np.linalg.lstsq(Xw, yw, rcond=None)[0]
    return th, y - X @ th


@pytest.mark.parametrize("rho", [0.0, 0.95])
def test_the_sandwich_matches_the_spread_of_the_estimates(rho):
    seed = draw_seed(11)
    print(f"seed {seed}")
    rng = np.random.default_rng(seed)
    a, b = _problem()
    n = len(a)
    sigma = np.array([0.02, 0.005])
    truth = np.array([0.3, 0.01, -0.02])
    clean = np.zeros((n, 2))
    clean += a[:, :, 0] * truth[0]
    clean[:, 1] += b[:, 0, :] @ truth[1:]
    ths, ses, white = [], [], []
    for _ in range(150):
        y = clean + np.stack([_ar1(rng, n, rho, s) for s in sigma], axis=1)
        th, res = _fit(a, b, y, sigma)
        cov = unc.torque_covariance([a, b], [np.array([0, 1]), np.array([1])], res, sigma, effective_n_columns(res))
        cov_w = unc.torque_covariance([a, b], [np.array([0, 1]), np.array([1])], res, sigma, np.full(2, float(n)))
        ths.append(th)
        ses.append(np.sqrt(np.diag(cov)))
        white.append(np.sqrt(np.diag(cov_w)))
    spread = np.std(ths, axis=0)
    ratio = np.mean(ses, axis=0) / spread
    assert np.all((ratio > 0.7) & (ratio < 1.45)), (ratio, spread)
    assert np.all(np.abs(np.mean(ths, axis=0) - truth) < 3 * spread / np.sqrt(150))
    if rho > 0:  # without the effective sample size the error is several times too small
        assert np.all(np.mean(white, axis=0) / spread < 0.45)


def test_the_delta_method_gives_the_spring_reference_points_error():
    from hiro.analyses.diagnosis.effects import BY_NAME

    spring = BY_NAME["position_dependent_torque"]
    theta = np.array([-0.14, 0.0098])  # k, −k q_0
    cov = np.array([[2.0e-5, -1.5e-6], [-1.5e-6, 4.0e-7]])
    se = unc.param_errors(lambda x: spring.params(x, {}, None, "servo"), theta, cov, ["k", "q_0"])
    k, c = theta
    d = np.array([c / k ** 2, -1 / k])  # ∂q_0/∂(k, θ_1), q_0 = −θ_1/k
    assert se["k"] == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-9)
    assert se["q_0"] == pytest.approx(np.sqrt(d @ cov @ d), rel=1e-5)


def test_the_forward_form_is_least_squares_on_a_linear_model():
    rng = np.random.default_rng(3)
    X = rng.standard_normal((400, 3))
    y = X @ np.array([1.0, -2.0, 0.5]) + 0.1 * rng.standard_normal(400)
    th = np.linalg.lstsq(X, y, rcond=None)[0]
    cov = unc.forward_covariance(lambda x: X @ x - y, th, lambda e: float(len(e)))
    e = X @ th - y
    ols = float(e @ e) / (400 - 3) * np.linalg.inv(X.T @ X)
    assert np.allclose(cov, ols, rtol=1e-5)
    # half the samples independent: the variance doubles
    cov2 = unc.forward_covariance(lambda x: X @ x - y, th, lambda e: len(e) / 2)
    assert np.allclose(cov2, 2 * ols, rtol=1e-5)
    # a singular problem has no standard error (not a huge number)
    Xs = np.column_stack([X[:, 0], X[:, 0]])
    assert unc.forward_covariance(lambda x: Xs @ x - y, np.zeros(2), lambda e: float(len(e))) is None


def test_a_free_swings_armature_comes_with_an_error_that_covers_the_plant():
    """Re-simulated free swings (the plant has a rotor body and perturbed inertias, not the
    diagnosis model's armature): the named armature lies within three of its standard errors of
    the plant's rotor inertia, and the error is informative (< 5 %). (Measured on seeds 0-29: 30 of
    30 within three errors, 28 within two, the 6 that name a spurious compliance beside the
    armature included: the compliance's parameter is in the Jacobian too.)"""
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.analyses.diagnosis.swing import draw_swing

    seed = draw_seed(0)
    print(f"seed {seed}")
    for s in (seed, seed + 1):
        case = draw_swing(s)
        truth = next(h.params["I_a"] for h in case.hidden if h.effect == "armature")
        d = diagnose(case.log, keep_series=False)
        arm = next(c for c in d.causes if c.effect == "armature")
        se = arm.std_error["I_a"]
        assert 0 < se < 0.05 * truth, (s, se, truth)
        assert abs(arm.params["I_a"] - truth) < 3 * se, (s, arm.params["I_a"], truth, se)
        assert "std_error" in arm.to_json()


def test_the_stated_tolerances_give_the_spread_of_the_fit_over_plants():
    """The model's stated tolerances (type B): plants drawn uniformly within ±ε of the model, no
    noise; the spread of the fitted θ over the plants is what model_covariance says."""
    seed = draw_seed(12)
    print(f"seed {seed}")
    rng = np.random.default_rng(seed)
    a, b = _problem(600)
    n = len(a)
    sigma = np.array([0.02, 0.005])
    t = np.arange(n)
    # three stated parameters, their torque sensitivities (smooth functions of the state)
    sens = [(0.002, np.stack([np.sin(2 * np.pi * t / 500), 0.3 * np.cos(2 * np.pi * t / 650)], axis=1)),
            (0.001, np.stack([0.2 * np.ones(n), np.sin(2 * np.pi * t / 800) ** 2], axis=1)),
            (0.002, np.stack([np.zeros(n), np.cos(2 * np.pi * t / 300)], axis=1))]
    C = unc.model_covariance([a, b], [np.array([0, 1]), np.array([1])], sigma, sens)
    ths = []
    for _ in range(2000):
        y = sum(eps * rng.uniform(-1, 1) * d for eps, d in sens)
        ths.append(_fit(a, b, y, sigma)[0])
    ratio = np.sqrt(np.diag(C)) / np.std(ths, axis=0)
    assert np.all((ratio > 0.9) & (ratio < 1.1)), ratio


def test_the_nested_wald_statistic_is_the_constraints_chi_square():
    """``output_error.nested_wald``: for a position-dependent friction the constraints are f_1 = 0
    and f_2 = 0, so W = gᵀ S⁻¹ g over their 2×2 block of the covariance; for a Stribeck friction
    f_s − f_c = 0, so W = (f_s − f_c)² / (σ_s² + σ_c² − 2 σ_sc); a law outside the table gives
    ``None``. The covariance is a random SPD matrix over every free parameter of the set."""
    from hiro.analyses.diagnosis.output_error import _free, nested_wald

    rng = np.random.default_rng(draw_seed(5))
    cs = [("armature", "servo", {"I_a": 2e-3}),
          ("position_dependent_friction", "servo", {"f_0": 0.01, "f_1": 0.003, "f_2": -0.02, "q_mean": 0.01}),
          ("stribeck_friction", "j2", {"f_c": 0.01, "f_s": 0.014, "v_s": 0.05})]
    keys = [(i, k) for i, c in enumerate(cs) for k in _free(c[2])]
    A = rng.normal(size=(len(keys), len(keys)))
    cov = A @ A.T * 1e-5 + np.eye(len(keys)) * 1e-7
    pos = {k: a for a, k in enumerate(keys)}
    W, q = nested_wald(cs, keys, cov, 1)
    ix = [pos[(1, "f_1")], pos[(1, "f_2")]]
    g = np.array([0.003, -0.02])
    assert q == 2 and W == pytest.approx(g @ np.linalg.solve(cov[np.ix_(ix, ix)], g), rel=1e-9)
    W, q = nested_wald(cs, keys, cov, 2)
    s, c = pos[(2, "f_s")], pos[(2, "f_c")]
    assert q == 1 and W == pytest.approx(0.004 ** 2 / (cov[s, s] + cov[c, c] - 2 * cov[s, c]), rel=1e-9)
    assert nested_wald(cs, keys, cov, 0) is None
