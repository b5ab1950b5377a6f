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



def test_a_ripple_left_in_the_level_is_removed_by_its_own_regressor(monkeypatch):
    """A cogging of several periods over the range is a residual that 12 quantile bins of the state
    cannot follow: with those alone the level takes it as noise (845191: a cogging 6 x the noise
    on arm_j2 raised its level to 0.062 N·m; the joint then fell under the screening ratio, 1.38 <
    1.4, and no cogging candidate was built). The level's design carries the noise model's fine
    uniform bins of ``q`` (core.LEVEL_FINE) and the cogging candidate's own regressor
    (core.LevelWith): the level is then the noise's again; a regressor of a ripple that is not there
    does not lower the level of a coloured noise (cross-validated: its fit to the noise does not
    carry over). The measured torque is the model's plus the residual (the command carries the
    noise: its saturation columns must not fit it, core.SAT_LEVEL_GAIN). Then the diagnosis names
    that draw's cogging exactly."""
    from types import SimpleNamespace

    from hiro.analyses.diagnosis.adversarial import draw_adversarial, score_adversarial
    from hiro.analyses.diagnosis import core
    from hiro.analyses.diagnosis.core import LevelWith, _levels, diagnose
    from hiro.analyses.diagnosis.effects import Candidate
    from hiro.analyses.diagnosis.effects.cogging import fourier_columns

    seed = draw_seed(9105)
    rng = np.random.default_rng(seed)
    n = 4000
    t = np.arange(n) * 1e-3
    q = 0.4 * np.sin(2 * np.pi * 0.6 * t) + 0.15 * np.sin(2 * np.pi * 1.1 * t + 1.0)
    dq = np.gradient(q, t)
    model = 0.3 * np.sin(2 * np.pi * 0.6 * t + 0.5)  # the model's torque; measured = model + residual

    def rows_of(r):
        return SimpleNamespace(t=t, q=q[:, None], dq=dq[:, None], ddq=np.gradient(dq, t)[:, None],
                               tau=(model + r)[:, None])

    period = float(np.ptp(q)) / 6.3
    phi = np.stack(fourier_columns(q, period, 1), -1)[:, None, :]
    cand = Candidate("cogging_torque", "j", np.array([0]), phi, 3)
    sigma = 0.02
    tau_c = rng.uniform(0.05, 0.2)
    noise = lfilter([1.0], [1.0, -np.exp(-1e-3 / tau_c)], rng.normal(size=n))
    noise *= sigma / np.sqrt(np.mean(noise ** 2))
    ripple = 0.06 * np.sin(2 * np.pi * q / period + rng.uniform(0, 6))
    lev_noise, keep_noise = _levels([], noise[:, None], rows_of(noise), True)
    level, keep = _levels([], (ripple + noise)[:, None], rows_of(ripple + noise), True)
    monkeypatch.setattr(core, "LEVEL_FINE", False)
    coarse = _levels([], (ripple + noise)[:, None], rows_of(ripple + noise), True)[0][0]
    monkeypatch.setattr(core, "LEVEL_FINE", True)
    level_noise = lev_noise[0]
    with_own = LevelWith([], (ripple + noise)[:, None], rows_of(ripple + noise), True, np.array([1e-4]), level,
                         keep)(cand)[0]
    alone = LevelWith([], noise[:, None], rows_of(noise), True, np.array([1e-4]), lev_noise, keep_noise)(cand)[0]
    print(seed, level_noise, level[0], coarse, with_own, alone)
    assert level_noise > 0.5 * sigma  # the command's noise is not fitted to itself (SAT_LEVEL_GAIN)
    assert coarse > 1.8 * level_noise  # coarse bins alone: the ripple taken as noise
    assert level[0] < 1.35 * level_noise  # the fine bins of q follow it
    assert with_own == pytest.approx(level_noise, rel=0.15)  # ... and removed by its own regressor
    assert alone >= 0.85 * level_noise  # a regressor of no ripple leaves the noise's level
    case = draw_adversarial(845191, duration=4.0)
    d = diagnose(case.log, keep_series=False)
    assert [h.effect for h in case.hidden] == ["cogging_torque"]
    assert score_adversarial(case, d)["exact"], (d.names(), d.unexplained)


def test_a_state_bin_of_the_measured_torque_does_not_fit_its_own_noise():
    """A joint whose torque is within its sensor noise: the measured torque is mostly that noise,
    and the residual is the same noise. Bins of the measured torque learned on the fit rows then
    "predict" the held-out residual (the noise fitted to itself); the verdict's ``tau`` structure
    bins the model's torque (core.model_load) and finds nothing."""
    from types import SimpleNamespace

    from hiro.analyses.diagnosis.verdicts import _binned_r2, structure_r2

    seed = draw_seed(9107)
    print("seed", seed)
    rng = np.random.default_rng(seed)
    t = np.arange(4000) * 1e-3
    q = 0.3 * np.sin(2 * np.pi * 0.7 * t) + 0.1 * np.sin(2 * np.pi * 1.9 * t + 1.0)
    dq, ddq = np.gradient(q, t), np.gradient(np.gradient(q, t), t)
    e = lfilter([1.0], [1.0, -np.exp(-1e-3 / 0.08)], rng.normal(size=len(t)))
    noise = 0.02 * e / np.sqrt(np.mean(e * e))
    tau_model = 0.01 * np.sin(2 * np.pi * 0.7 * t + 0.4)
    tau = tau_model + noise
    col = lambda x: x[:, None]  # noqa: E731
    rows = SimpleNamespace(q=col(q), dq=col(dq), ddq=col(ddq), tau=col(tau), t=t)
    nf = 2000
    r = col(noise)
    self_fit, _ = _binned_r2(tau[:nf], noise[:nf], tau[nf:], noise[nf:])
    r2_load = structure_r2(rows, r, nf, 0)["tau"][0]
    print("held-out R² of bins of the measured torque", round(self_fit, 3), "of the model's torque", round(r2_load, 3))
    assert self_fit > 0.5  # the noise predicts itself
    assert r2_load < 0.1
