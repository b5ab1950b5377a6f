"""The ``unexplained`` verdict's chance level under slowly coloured noise (issue 9): a structure in q
left by an effect outside the vocabulary is found although the held-out part has only 10-20
effective samples; a coloured noise whose scale the noise model underestimates 3x is not called
structured; and a Stribeck fit without its Coulomb part is not a plausible friction."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from scipy.signal import lfilter

from hiro.analyses.diagnosis.noise import effective_n
from hiro.analyses.diagnosis.verdicts import unexplained

DT, N = 1e-3, 4000


def _rows(rng, tau_c: float = 0.15):
    """A slow motion that does not repeat (white noise low-passed twice over 0.08 s, 0.05 rad RMS)
    at 1 kHz, alternating 0.5 s blocks (fit rows first), and a unit-RMS first-order low-passed
    noise of time constant ``tau_c`` [s] in the same order."""
    t = np.arange(N) * DT
    a = np.exp(-DT / 0.08)
    q = lfilter([1.0], [1.0, -a], lfilter([1.0], [1.0, -a], rng.normal(size=N)))
    q = 0.05 * (q - q.mean()) / np.std(q)
    dq = np.gradient(q, DT)
    ddq = np.gradient(dq, DT)
    e = lfilter([1.0], [1.0, -np.exp(-DT / tau_c)], rng.normal(size=N))
    e /= np.sqrt(np.mean(e * e))
    fit = (np.floor(t / 0.5) % 2) == 0
    order = np.r_[np.flatnonzero(fit), np.flatnonzero(~fit)]
    rows = SimpleNamespace(t=t[order], q=q[order, None], dq=dq[order, None], ddq=ddq[order, None],
                           tau=0.05 * np.sin(2 * np.pi * 0.55 * t[order] + 1.0)[:, None])
    return rows, e[order], int(fit.sum())


def test_a_local_structure_in_q_under_slow_noise_is_unexplained():
    """A bump in q (a detent's shape, width 1/15 of the range) at ~3x the noise, noise low-passed over
    0.1 s: 8-19 effective held-out samples, where the analytic chance level 4 √(2 bins)/n_eff was
    above 1 for every binning. Found, as a structure in q, in two fixed draws (a third, whose
    held-out part has 2x the noise and R² 0.4, stays below the rules either way)."""
    for seed in (1, 2):
        rng = np.random.default_rng(seed)
        rows, e, nf = _rows(rng, tau_c=0.1)
        q = rows.q[:, 0]
        w = np.ptp(q) / 15.0
        x = (q - np.quantile(q, 0.6)) / w
        bump = x * np.exp(0.5 * (1 - x * x))
        sigma = 0.001
        r = sigma * (2.8 * bump / np.sqrt(np.mean(bump ** 2)) + e)
        rows.tau = rows.tau + r[:, None]
        ne = effective_n(e[nf:])
        assert ne < 25, ne
        out = unexplained(rows, r[:, None], nf, np.array([sigma]), ["j"], np.array([ne]))
        assert [u["where"] for u in out] == ["j"], (seed, ne, out)
        assert out[0]["strongest"].startswith("q"), (seed, out[0])
        assert out[0]["ratio"] < 4.0  # not the size-only rule: the structure test found it


def test_slow_noise_of_an_underestimated_scale_is_not_structure():
    """A coloured noise 3x the scale the noise model gives (a slow noise whose lag-1 correlation
    the in-sample bins lowered: an arm joint's 0.02 N m read as 0.007 N m), with a torque that
    contains it: not structured in any of five draws (bins against the model's torque, learned away
    from each held-out run, against the chance of the residual shifted in time)."""
    for seed in range(10, 15):
        rng = np.random.default_rng(seed)
        rows, e, nf = _rows(rng, tau_c=0.18)
        sigma = 0.007
        r = 2.9 * sigma * e
        rows.tau = rows.tau + r[:, None]
        out = unexplained(rows, r[:, None], nf, np.array([sigma]), ["j"], np.array([effective_n(e[nf:])]))
        assert out == [], (seed, out)


def test_a_stribeck_hump_without_coulomb_part_is_not_plausible():
    """f_c at its bound 0 beside a hump (what a detent where the joint dwells fits): implausible;
    the generator's own ratios (f_s/f_c up to ~41) stay plausible."""
    from hiro.analyses.diagnosis.effects.stribeck import Stribeck

    st = Stribeck()
    assert not st.plausible({"f_c": 0.0, "f_s": 0.0104, "v_s": 0.05}, None, "j")
    assert st.plausible({"f_c": 0.00219, "f_s": 0.02869, "v_s": 0.05}, None, "j")
    assert st.plausible({"f_c": 0.1, "f_s": 0.1 * 41, "v_s": 0.05}, None, "j")
    assert not st.plausible({"f_c": 0.01, "f_s": 0.009, "v_s": 0.05}, None, "j")
