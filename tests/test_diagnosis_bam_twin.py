"""The BAM free swings' synthetic twins (``hiro.analyses.bam_twin``): the estimator's bias on the
armature measured where the truth is known, and the filter identity that removes it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from test_diagnosis_physics import draw_seed  # one copy (tests/ is on sys.path)


def test_consistent_positions_make_the_filtered_acceleration_an_exact_second_difference():
    """``replay._consistent``: q̃ = K ∗ q with Δ²q̃/dt² equal to the Savitzky-Golay q̈̂ (to rounding),
    and on a sinusoid at the BAM swing's 8.5 rad/s both q̃ and q̈̂ attenuated alike (the plain
    smoothed q̂ is not: that mismatch was the armature's bias)."""
    from hiro.analyses.diagnosis.replay import _consistent, _sg

    dt = 0.005
    t = np.arange(0.0, 2.0, dt)
    x = (0.3 * np.sin(8.46 * t) + 0.1 * t ** 3 + 1e-4 * np.random.default_rng(1).standard_normal(len(t)))[:, None]
    q, dq = _consistent(x, dt, _sg(x, dt, 0), _sg(x, dt, 1))
    a = _sg(x, dt, 2)
    d2 = (q[2:] - 2 * q[1:-1] + q[:-2]) / dt ** 2
    assert np.abs(d2[10:-10] - a[11:-11]).max() < 1e-6 * np.abs(a).max()
    s = np.sin(8.46 * t)[:, None]
    qs, _ = _consistent(s, dt, _sg(s, dt, 0), _sg(s, dt, 1))
    mid = slice(20, -20)
    gain_q = float(np.polyfit(s[mid, 0], qs[mid, 0], 1)[0])
    gain_a = float(np.polyfit(-8.46 ** 2 * s[mid, 0], _sg(s, dt, 2)[mid, 0], 1)[0])
    gain_sg = float(np.polyfit(s[mid, 0], _sg(s, dt, 0)[mid, 0], 1)[0])
    assert gain_a == pytest.approx(gain_q, abs=5e-4)  # Δ² vs d²/dt²: (ω dt)²/12
    assert 1 - gain_a > 0.01 and abs(1 - gain_sg) < 1e-3  # the mismatch the consistent positions remove


def test_the_armature_of_a_bam_twin_is_not_inflated():
    """A twin of the kp 400 drop (fit) and of the kp 100 drop (held out): DART with BAM's M1
    (armature 1.814e-3 kg m², Coulomb, viscous, encoder offset) from the logs' measured states,
    stepped at 0.25 ms, read at the recorder's jittered ~3.5 ms with a read-time jitter that gives
    the logs' own high-pass noise, quantised to 4096 counts per turn, interpolated onto the logs'
    5 ms stamps. The armature comes out within 2.5 %; the estimator before (Savitzky-Golay
    positions beside its attenuated q̈) read +3.7 to +5 % on these twins, +11.8 % on the real log."""
    from hiro.analyses.bam import DATA, drop_logs, import_bam
    from hiro.analyses.bam_twin import hf_noise, matched_jitter, twin
    from hiro.analyses.diagnosis import diagnose

    seed = draw_seed(4100)
    print(f"BAM twin seed {seed}")
    m1 = json.loads((DATA / "params" / "m1.json").read_text())
    kp100, kp400 = (import_bam(f) for f in drop_logs())
    j100, j400 = matched_jitter(kp100, seed=seed), matched_jitter(kp400, seed=seed + 1)
    held, fit = twin(kp100, seed=seed, jitter=j100), twin(kp400, seed=seed + 1, jitter=j400)
    for tw, lg in ((held, kp100), (fit, kp400)):
        assert hf_noise(tw) == pytest.approx(hf_noise(lg), rel=0.2), (seed, hf_noise(tw), hf_noise(lg))
    d = diagnose(fit, heldout=held, keep_series=False)
    arm = {c.effect: c.params for c in d.causes}
    assert "armature" in arm, (seed, d.names())
    assert arm["armature"]["I_a"] == pytest.approx(m1["armature"], rel=0.025), (seed, arm)
    assert d.gain["reduction"] > 0.9, (seed, d.gain)
