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
