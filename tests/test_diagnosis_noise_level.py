"""Issue 9, coloured noise: the noise scale of a joint whose residual is a slowly coloured torque
noise is not absorbed by the in-sample fit of the noise model (the wrist joints' false causes)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from test_diagnosis_physics import draw_seed  # one copy (tests/ is on sys.path)


def _design(rng, t: np.ndarray) -> np.ndarray:
    """~80 columns like the noise model's: smooth laws of a slow multi-sine "state" and the quantile
    bin indicators of it, its rate and its acceleration (12 bins each)."""
    from hiro.analyses.diagnosis.core import _bin_indicators

    f = rng.uniform(0.15, 1.6, 4)
    q = sum(np.sin(2 * np.pi * fk * t + p) / (1 + k) for k, (fk, p) in enumerate(zip(f, rng.uniform(0, 6, 4))))
    dq, ddq = np.gradient(q, t), np.gradient(np.gradient(q, t), t)
    smooth = np.column_stack([q ** k for k in range(4)] + [np.tanh(dq / 0.05), dq, ddq, np.sin(3 * q), np.cos(3 * q)])
    return np.column_stack([smooth, _bin_indicators(q, (dq > 0).astype(int)), _bin_indicators(dq),
                            _bin_indicators(ddq)])


def test_crossvalidated_level_of_white_and_of_low_passed_noise():
    """White noise: the level is the noise's RMS (the in-sample deficit and the held-out excess
    cancel). Torque noise low-passed over 50-200 ms, 4 s at 1 kHz (10-40 independent samples) about
    ~70 in-sample parameters: the in-sample residual loses a quarter of its RMS, the level little."""
    from hiro.analyses.diagnosis.noise import crossvalidated_level

    seed = draw_seed(9104)
    print("seed", seed)
    rng = np.random.default_rng(seed)
    t = np.arange(4000) * 1e-3
    X = _design(rng, t)
    w = rng.normal(0, 0.02, len(t))
    assert crossvalidated_level(X, w) == pytest.approx(0.02, rel=0.06)
    ratios, inside = [], []
    for _ in range(12):
        e = lfilter([1.0], [1.0, -np.exp(-1e-3 / rng.uniform(0.05, 0.2))], rng.normal(size=len(t)))
        e = 0.02 * e / np.sqrt(np.mean(e * e))
        ratios.append(crossvalidated_level(X, e) / 0.02)
        e_in = e - X @ np.linalg.lstsq(X, e, rcond=None)[0]
        inside.append(np.sqrt(np.mean(e_in ** 2)) / 0.02)
    print("level / true", np.round(ratios, 2), "in-sample / true", np.round(inside, 2))
    assert np.median(inside) < 0.8  # measured 0.72 (seed 9104)
    assert np.median(ratios) > 0.8 and max(ratios) < 1.3  # measured 0.89, at most 1.09
    assert np.median(np.array(ratios) - np.array(inside)) > 0.1

