"""A joint held by static friction (stick) is named as such (analyses/diagnosis/stick.py).

The adversarial draw 845171 (a fresh seed of the last round) hides a Coulomb friction of
0.166 N·m on arm_j6, a light wrist joint driven with ~0.2 N·m RMS: the joint sticks at every
reversal while its controller winds up, and the diagnosis returns ``unexplained`` on arm_j6 (the
Coulomb law explains the sliding rows, not the holding torque). The entry must say that the joint
is held at rest, on what share of the rows and with what holding torque (at most the friction's
level, plus the filter's spread); a clean draw whose encoder reads one count for up to 80 ms at
slow reversals (776539) must not be reported held."""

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
        u = [u for u in d.unexplained if u["where"] == "arm_j6"]
        assert all("static friction" in x["note"] and x["held_still"] == h for x in u), u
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
