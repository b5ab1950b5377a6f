"""Issue 9, effects outside the vocabulary and the noise scale of coloured noise: a pre-sliding
hysteresis shows as a function of the distance since the last reversal, and a gravity-loaded arm
joint's noise scale stays near the noise (seeded plants that are not the diagnosis model)."""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from test_diagnosis_physics import draw_seed   # one copy (tests/ is on sys.path)


def _dahl(q: np.ndarray, f_c: float, q_c: float) -> np.ndarray:
    """Dahl's friction dF/dq = (F_c/q_c)(1 − F sign(dq)/F_c) along the path q (n,) [N·m]."""
    F = np.zeros(len(q))
    for i in range(1, len(q)):
        d = q[i] - q[i - 1]
        F[i] = np.clip(F[i - 1] + (f_c / q_c) * (1 - F[i - 1] * np.sign(d) / f_c) * d, -f_c, f_c)
    return F


def test_hysteresis_is_structured_by_the_distance_since_reversal():
    """A Dahl friction (pre-sliding distance a fifth of the range) in coloured noise, fitted on
    alternating blocks and scored on the others: the residual is a function of the distance since
    the last reversal per direction (held-out R² high, higher than of q per direction); the
    coloured noise alone is not."""
    from hiro.analyses.diagnosis.verdicts import _binned_r2, since_reversal

    seed = draw_seed(9)
    print(f"hysteresis seed {seed}")
    rng = np.random.default_rng(seed)
    t = np.arange(8000) * 1e-3
    ph = rng.uniform(0, 2 * np.pi, 3)
    q = (0.5 * np.sin(2 * np.pi * 0.6 * t + ph[0]) + 0.25 * np.sin(2 * np.pi * 1.1 * t + ph[1])
         + 0.15 * np.sin(2 * np.pi * 1.7 * t + ph[2]))
    dq = np.gradient(q, t)
    e = lfilter([1.0], [1.0, -np.exp(-1e-3 / 0.1)], rng.normal(size=len(t)))
    e = 0.002 * e / np.sqrt(np.mean(e * e))
    y = -_dahl(q, 0.01, 0.2 * np.ptp(q)) + e
    # the distance since reversal: 0 at every sign change of dq, growing with |q − q_rev|
    x = since_reversal(t, q, dq)
    rev = np.flatnonzero(np.sign(dq[1:]) != np.sign(dq[:-1])) + 1
    assert np.all(x[rev] == 0) and np.allclose(x[rev[0] + 5], abs(q[rev[0] + 5] - q[rev[0]]))
    fit = (np.floor(t / 0.5) % 2) == 0
    order = np.r_[np.flatnonzero(fit), np.flatnonzero(~fit)]
    nf = int(fit.sum())
    s = (dq[order] > 0).astype(int)
    by = (s[:nf], s[nf:])
    xo, qo, yo, eo = x[order], q[order], y[order], e[order]
    r2 = _binned_r2(xo[:nf], yo[:nf], xo[nf:], yo[nf:], by=by)[0]
    r2_q = _binned_r2(qo[:nf], yo[:nf], qo[nf:], yo[nf:], by=by)[0]
    assert r2 > 0.6 and r2 > r2_q + 0.1, (seed, r2, r2_q)
    assert _binned_r2(xo[:nf], eo[:nf], xo[nf:], eo[nf:], by=by)[0] < 0.1, seed


def test_noise_scale_of_a_gravity_loaded_arm_joint_is_near_its_noise():
    """A clean HIRO log (perturbed plant, torque noise of 0.02 N·m RMS low-passed over 50-200 ms):
    the noise scale of the arm's shoulder joint, whose floor is the replay's resolution (0.3 % of
    its gravity torque), is not that floor multiplied by the colour correction 1/√(1 − ρ₁) (which
    made it about 5x the noise and hid a Coulomb friction 5x the noise)."""
    from hiro.analyses.diagnosis.adversarial import draw_adversarial
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.analyses.diagnosis.hidden import NOISE

    seed = draw_seed(776525)
    print(f"clean arm seed {seed}")
    case = draw_adversarial(seed, duration=4.0, setups=("hiro3",), clean=True)
    d = diagnose(case.log, keep_series=False)
    for j in ("arm_j2", "arm_j3"):
        sigma = d.nominal["tau"][j]["noise"]
        assert 0.4 * NOISE["arm"] <= sigma <= 2.5 * NOISE["arm"], (seed, j, sigma)
    assert not d.causes and not d.unexplained, (seed, d.names(), d.unexplained)
