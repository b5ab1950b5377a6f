"""Noise that is not white: the effective sample size of a residual from its autocorrelation.

A residual of ``n`` samples whose noise is correlated (a low-passed torque sensor, a quantised
encoder differentiated by a filter, a forward-simulated trajectory) carries the information of
fewer independent samples. With the sample autocorrelation ``ρ_k`` of the (mean-removed) series,

    n_eff = n / (1 + 2 Σ_{k=1}^{K} ρ_k)                                  (Geyer's initial sequence)

summed while the sum of two consecutive lags stays positive (the initial positive sequence
estimator of Geyer 1992, eq. 3.2), at most ``K = n/4``; ``1 <= n_eff <= n``. The Gaussian
likelihood and the information criterion of the diagnosis use ``n_eff`` in place of ``n``:
``ΔBIC = Σ_j n_eff,j ln(RSS_new/RSS_old) + k ln n_eff``.
"""

from __future__ import annotations

import numpy as np

MAX_LAG_FRACTION = 0.25


def autocorrelation(x: np.ndarray, max_lag: int) -> np.ndarray:
    """Sample autocorrelation ``ρ_0..ρ_max_lag`` of a 1-D series (FFT, biased estimator)."""
    x = np.asarray(x, float)
    x = x - x.mean()
    n = len(x)
    if n < 2 or not np.any(x):
        return np.r_[1.0, np.zeros(max_lag)]
    m = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(x, m)
    ac = np.fft.irfft(f * np.conj(f), m)[: max_lag + 1]
    return ac / ac[0]


def effective_n(x: np.ndarray, pieces: list[tuple[int, int]] | None = None) -> float:
    """Effective number of independent samples of the series ``x`` (n,) (module docstring).

    ``pieces``: contiguous runs ``[a, b)`` of ``x`` that are separate in time (blocks of a split):
    the autocorrelation is the sample-weighted mean over the runs.
    """
    x = np.asarray(x, float)
    n = len(x)
    if n < 8:
        return float(max(1, n))
    pieces = pieces or [(0, n)]
    pieces = [(a, b) for a, b in pieces if b - a >= 4]
    if not pieces:
        return float(n)
    lag = max(1, int(MAX_LAG_FRACTION * max(b - a for a, b in pieces)))
    acs, ws = [], []
    for a, b in pieces:
        L = min(lag, b - a - 1)
        ac = np.zeros(lag + 1)
        ac[: L + 1] = autocorrelation(x[a:b], L)
        acs.append(ac)
        ws.append(b - a)
    rho = np.average(np.array(acs), axis=0, weights=ws)
    s = 0.0
    for k in range(1, lag, 2):
        pair = rho[k] + rho[k + 1]
        if pair <= 0:
            break
        s += pair
    return float(np.clip(n / (1.0 + 2.0 * s), 1.0, n))


def effective_n_columns(r: np.ndarray, pieces=None) -> np.ndarray:
    """:func:`effective_n` of each column of ``r`` (n, m) -> (m,)."""
    return np.array([effective_n(r[:, i], pieces) for i in range(r.shape[1])])


def crossvalidated_level(X: np.ndarray, y: np.ndarray, folds: int = 8, ridge: float = 1e-6) -> float:
    """Noise level [units of ``y``] of ``y`` (n,) about a linear fit on ``X`` (n, p) that does not
    see its own fit: ``σ² = mean(e_in · e_cv)``.

    ``e_in = y − X θ`` is the in-sample residual (θ fitted on every row) and ``e_cv`` the residual
    of each of ``folds`` contiguous blocks of rows predicted by the fit on the other blocks
    (``θ_−B = (G − X_Bᵀ X_B)⁻¹ (b − X_Bᵀ y_B)``, ``G = XᵀX + λ n I``, ``b = Xᵀy``). For least squares
    ``e_cv,B = (I − H_BB)⁻¹ e_in,B`` (H the hat matrix), so ``E[e_in,Bᵀ e_cv,B] = σ² n_B`` for
    independent noise whatever the number of parameters: the in-sample residual's deficit
    (``σ²(1 − h)``) and the held-out residual's excess (``σ²/(1 − h)``) cancel in the product.
    A noise correlated over a fraction of a block still leaks some of its level into the fit
    (measured on the adversarial generator's torque noise, low-passed over 50-200 ms, 4 s logs,
    83 columns: 0.71 of the true RMS, median; the in-sample residual gives 0.45).
    ``ridge``: ``λ`` relative to the columns' mean square (they are RMS-scaled here), which keeps the
    reduced problems solvable when a column lives in one block only (its prediction there is then
    shrunk to 0). Such a column is fitted whole in-sample and not at all out of it, so the product
    loses its share: 1/m of its m rows' noise for independent noise, nearly all of it when the noise
    is correlated over those rows (measured, issue 9: leaving out the columns with over half their
    weight in one block raised the wrist levels of 850048 and 912017 from 0.52-0.65 to 0.66-0.93 of
    the noise; not changed)."""
    X = np.asarray(X, float)
    y = np.asarray(y, float)
    n = len(y)
    sc = np.sqrt(np.mean(X * X, axis=0)) if X.size else np.zeros(0)
    X = X[:, sc > 0] / sc[sc > 0]
    if X.shape[1] == 0 or n < 4 * folds:
        return float(np.sqrt(np.mean(y * y)))
    G = X.T @ X + ridge * n * np.eye(X.shape[1])
    b = X.T @ y
    e_in = y - X @ np.linalg.solve(G, b)
    edges = np.linspace(0, n, folds + 1).astype(int)
    e_cv = np.empty(n)
    for a, z in zip(edges[:-1], edges[1:]):
        XB = X[a:z]
        e_cv[a:z] = y[a:z] - XB @ np.linalg.solve(G - XB.T @ XB, b - XB.T @ y[a:z])
    return float(np.sqrt(max(0.0, float(np.mean(e_in * e_cv)))))
