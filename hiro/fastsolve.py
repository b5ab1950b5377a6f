"""Small dense linear algebra for 1 kHz loops: :func:`numpy.linalg.solve`, ``inv``, ``det`` and
``svd(compute_uv=False)`` without numpy.linalg's per-call Python overhead.

Each calls the same LAPACK gufunc that numpy.linalg calls, so the result is the same bit for bit,
minus the type checks and the ``errstate`` context (≈ 3-5 µs a call). When the result is not
finite (a singular matrix, an SVD that did not converge; numpy then also emits a RuntimeWarning)
the numpy.linalg function is called instead and raises its usual ``LinAlgError`` (or returns what
it returns), so behaviour on bad input is unchanged. Inputs: float64 arrays, shapes as numpy.linalg
(a (..., m, m), b (..., m) or (..., m, k); svd of (..., r, c)).
"""

from __future__ import annotations

import math

import numpy as np

try:  # numpy's private gufunc module (numpy 1.x and 2.x); without it, plain numpy.linalg
    from numpy.linalg import _umath_linalg

    _solve, _solve1 = _umath_linalg.solve, _umath_linalg.solve1
    _inv, _det, _svd = _umath_linalg.inv, _umath_linalg.det, _umath_linalg.svd
except (ImportError, AttributeError):  # pragma: no cover
    def _solve(a, b, signature=None):
        return np.linalg.solve(a, b)

    def _solve1(a, b, signature=None):
        return np.linalg.solve(a, b)

    def _inv(a, signature=None):
        return np.linalg.inv(a)

    def _det(a, signature=None):
        return np.linalg.det(a)

    def _svd(a, signature=None):
        return np.linalg.svd(a, compute_uv=False)


def _finite(x) -> bool:
    return x is not None and math.isfinite(x.sum())


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    try:
        x = _solve1(a, b, signature="dd->d") if b.ndim == a.ndim - 1 else _solve(a, b, signature="dd->d")
    except RuntimeWarning:   # warnings raised as errors (a singular a)
        x = None
    return x if _finite(x) else np.linalg.solve(a, b)


def inv(a: np.ndarray) -> np.ndarray:
    try:
        x = _inv(a, signature="d->d")
    except RuntimeWarning:
        x = None
    return x if _finite(x) else np.linalg.inv(a)


def det(a: np.ndarray) -> np.ndarray:
    try:
        x = _det(a, signature="d->d")
    except RuntimeWarning:
        x = None
    return x if _finite(np.asarray(x)) else np.linalg.det(a)


def singular_values(a: np.ndarray) -> np.ndarray:
    """``numpy.linalg.svd(a, compute_uv=False)``."""
    try:
        x = _svd(a, signature="d->d")
    except RuntimeWarning:
        x = None
    return x if _finite(x) else np.linalg.svd(a, compute_uv=False)
