"""``solve(a, b)``: :func:`numpy.linalg.solve` without its per-call Python overhead (for 1 kHz loops).

The same LAPACK gufunc (``gesv``) that ``numpy.linalg.solve`` calls, with the same result bit for
bit, minus the type checks and the ``errstate`` context (≈ 3 µs a call). A singular ``a`` gives a
non-finite result here (with a RuntimeWarning from numpy); then ``numpy.linalg.solve`` is called and raises its usual ``LinAlgError``,
so behaviour on bad input is unchanged. Shapes as ``numpy.linalg.solve``: a (..., m, m), b (..., m)
or (..., m, k), float64 arrays.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.linalg import _umath_linalg

_solve = _umath_linalg.solve
_solve1 = _umath_linalg.solve1


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    try:
        x = _solve1(a, b, signature="dd->d") if b.ndim == a.ndim - 1 else _solve(a, b, signature="dd->d")
    except RuntimeWarning:   # warnings raised as errors (a singular a)
        x = None
    if x is None or not math.isfinite(x.sum()):
        return np.linalg.solve(a, b)
    return x
