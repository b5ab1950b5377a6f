"""A joint held by static friction (stick) is found, and its friction is fitted on the sliding rows
(analyses/diagnosis/stick.py).

The adversarial draw 845171 (a fresh seed of an earlier round) hides a Coulomb friction of
0.166 N·m on arm_j6, a light wrist joint driven with ~0.2 N·m RMS: the joint sticks at every
reversal while its controller winds up. Judged on every row the diagnosis returned
``unexplained`` on arm_j6 (the Coulomb law explains the sliding rows, not the holding torque; a
low torque saturation fitted the stuck rows better). The held rows are reported (share, holding
torque: at most the friction's level plus the filter's spread); the selection judges the joint on
its sliding rows, and the named Coulomb friction holds it at rest: the answer is that friction,
within 15 %, and nothing else. A clean draw whose encoder reads one count for up to 80 ms at slow
reversals (776539) must not be reported held."""

from __future__ import annotations

from hiro.analyses.diagnosis.core import diagnose

from test_diagnosis_physics import draw_seed   # one copy (tests/ is on sys.path)


def test_a_joint_held_by_static_friction_is_reported_held():
    from hiro.analyses.diagnosis.adversarial import draw_adversarial

    seed = draw_seed(845171)
    case = draw_adversarial(seed, duration=4.0)
    print(f"seed {seed}: {case.setup} {[(h.effect, h.where, h.params) for h in case.hidden]}")
    d = diagnose(case.log, keep_series=False)
    held = d.info.get("held_still", {})
    print(held, [(u["where"], u.get("held_still")) for u in d.unexplained])
    stuck = [h for h in case.hidden if h.effect == "coulomb_friction" and h.where in held]
    if seed == 845171:  # the draw this test was written on (HIRO_TEST_SEED replays another)
        assert [h.where for h in stuck] == ["arm_j6"], held
        h = held["arm_j6"]
        assert 0.1 < h["share"] < 0.8, h
        assert 0.6 < h["holding_torque_max"] / stuck[0].params["f_c"] < 1.6, h
        assert d.names() == {("coulomb_friction", "arm_j6")} and not d.unexplained, (d.names(), d.unexplained)
        f_c = d.causes[0].params["f_c"]
        assert abs(f_c / stuck[0].params["f_c"] - 1) < 0.15, f_c
    # every joint reported is held on at least the reported share, with a holding torque
    from hiro.analyses.diagnosis.stick import MIN_SHARE

    for j, h in held.items():
        assert h["share"] >= MIN_SHARE and h["holding_torque_max"] > 0 and h["rows"] > 0, (j, h)


def test_a_dwell_at_a_slow_reversal_of_a_clean_joint_is_not_held():
    from hiro.analyses.diagnosis.adversarial import draw_adversarial

    case = draw_adversarial(776539, duration=4.0, clean=True)
    assert case.hidden == []
    d = diagnose(case.log, keep_series=False)
    assert d.info.get("held_still", {}) == {}, d.info.get("held_still")
    assert not d.causes and not d.unexplained, (d.names(), d.unexplained)


def test_the_held_rows_leave_the_selection_and_a_named_friction_holds_them():
    """mask_held: the held rows of a joint are 0 in its own residual column and in every candidate's
    regressor on that column (the other columns untouched), its effective sample sizes scaled by
    the share kept. stick_residual: on the held rows the named Coulomb friction takes the residual
    up to f_c (what exceeds it stays); a joint held with no friction named keeps its residual."""
    import numpy as np

    from types import SimpleNamespace

    from hiro.analyses.diagnosis.effects import Candidate
    from hiro.analyses.diagnosis.stick import mask_held, stick_residual

    rng = np.random.default_rng(3)
    n, nf = 400, 200
    r = rng.normal(0, 1, (n, 2))
    m = np.zeros(n, bool)
    m[50:150] = True  # half the fit rows held, none of the held-out ones
    phi = rng.normal(0, 1, (n, 2, 1))
    c = Candidate("viscous_friction", "j0", np.array([0, 1]), phi, 1)
    ne = (np.array([100.0, 100.0]), np.array([80.0, 80.0]))
    r_m, ne_m = mask_held([c], r, {0: m}, ne, nf)
    assert np.all(r_m[m, 0] == 0) and np.array_equal(r_m[~m, 0], r[~m, 0]) and np.array_equal(r_m[:, 1], r[:, 1])
    assert np.all(c.phi[m, 0, :] == 0) and np.array_equal(c.phi[:, 1, :], phi[:, 1, :]) and phi[m, 0, 0].any()
    assert ne_m[0][0] == 50.0 and ne_m[1][0] == 80.0 and ne_m[0][1] == 100.0 and ne[0][0] == 100.0
    causes = [SimpleNamespace(effect="coulomb_friction", where="j0", params={"f_c": 0.5})]
    out = stick_residual(r, {0: m, 1: m}, causes, ["j0", "j1"])
    expect = np.where(np.abs(r[m, 0]) > 0.5, r[m, 0] - 0.5 * np.sign(r[m, 0]), 0.0)
    assert np.allclose(out[m, 0], expect) and np.array_equal(out[~m, 0], r[~m, 0])
    assert np.array_equal(out[:, 1], r[:, 1])  # held, no friction named: unchanged
