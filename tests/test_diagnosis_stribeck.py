"""Issue 9 item 5, "Stribeck below today's velocity grid": a friction that changes within a few
milliseconds at a reversal shows in the inverse-dynamics residual through the acceleration
filter's kernel (analyses/diagnosis/filtered.py); the Stribeck and Coulomb regressors go through
the same kernel. Against the filter itself, and against the adversarial generator (a perturbed,
re-simulated plant with coloured, quantised noise; the diagnosis is never told what was drawn)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.core import diagnose
from hiro.logfile import Log

from test_diagnosis_physics import _first_draw, draw_seed   # one copy of each (tests/ is on sys.path)


def test_the_acceleration_kernel_is_what_the_filtered_acceleration_sees():
    """A joint whose true acceleration has a 4 ms pulse (a Stribeck hump crossed at a reversal): the
    Savitzky-Golay acceleration of its (integrated) position equals ``g * q̈`` from
    :func:`through_filter` at every analysed row of both runs of the log (a gap of unknown torque
    splits it), and differs from ``q̈`` itself by most of the pulse."""
    from hiro.analyses.diagnosis.filtered import through_filter
    from hiro.analyses.diagnosis.replay import prepare

    dt = 1e-3
    t = np.arange(0.0, 3.0, dt)
    acc = 2.0 * np.sin(2 * np.pi * 0.7 * t) + 1.3 * np.cos(2 * np.pi * 1.9 * t)
    pulses = (0.8, 1.55, 2.4)
    for tp in pulses:
        acc = acc + 40.0 * np.exp(-0.5 * ((t - tp) / 0.002) ** 2)
    vel = np.cumsum(acc) * dt
    q = np.cumsum(vel) * dt
    tau = 0.1 + 0.0 * t
    tau[1200:1230] = np.nan  # a gap: two runs, each filtered on its own
    log = Log(t=t, q={"j": q}, dq={"j": vel}, tau={"j": tau}, sidecar={})
    data = prepare(log, ["j"])
    rows = data.take(np.concatenate([data.fit, data.held]))
    seen = through_filter(rows, lambda qq, dq: np.interp(rows.full_t, t, acc))
    assert len(np.unique(np.diff(rows.full_t) > 1.5 * dt)) == 2  # the gap is there
    err = rows.ddq[:, 0] - seen
    assert np.sqrt(np.mean(err ** 2)) < 2e-3 * np.sqrt(np.mean(rows.ddq[:, 0] ** 2)), np.abs(err).max()
    at = np.array([np.argmin(np.abs(rows.t - tp)) for tp in pulses])
    true_at = np.interp(rows.t[at], t, acc)
    assert np.all(np.abs(rows.ddq[at, 0] - true_at) > 0.5 * 40.0)  # the filter spreads the pulse


def test_stribeck_on_the_pendulum_is_named_and_coulomb_is_not_read_as_stribeck():
    """The first Stribeck draw (f_s several times f_c, v_s in 0.05-0.2 rad/s, the hump crossed in
    a few ms at each reversal) and the first Coulomb draw of the adversarial pendulum from a seed:
    the Stribeck friction is named at the servo, or Coulomb with Stribeck as its ``ambiguous``
    alternative (before the regressors went through the filter's kernel: plain Coulomb with no
    word, or ``unexplained`` with nothing named), the Coulomb friction as Coulomb within 15 % and
    without a Stribeck alternative."""
    from hiro.analyses.diagnosis.adversarial import score_adversarial

    seed = draw_seed(276635)
    print(f"stribeck seed {seed}")
    s, case = _first_draw(seed, "stribeck_friction", outside=False, n_effects=1)
    d = diagnose(case.log, keep_series=False)
    hump = [a for a in d.ambiguous if any(x["effect"] == "stribeck_friction" for x in a["alternative"])]
    # named, or (a hump crossed too fast for the filtered velocity) Coulomb with Stribeck as the
    # ambiguous alternative and the slow sweep that separates them
    assert d.names() == {("stribeck_friction", "servo")} or (
        d.names() == {("coulomb_friction", "servo")} and hump and "slow sweep" in hump[0]["separating_experiment"]), (
        s, case.hidden, d.names(), d.ambiguous, d.unexplained)
    assert score_adversarial(case, d)["exact"] and not d.unexplained, (s, d.unexplained)
    print(f"coulomb from seed {seed + 60}")
    s2, case2 = _first_draw(seed + 60, "coulomb_friction", outside=False, n_effects=1)
    d2 = diagnose(case2.log, keep_series=False)
    assert d2.names() == {("coulomb_friction", "servo")}, (s2, case2.hidden, d2.names())
    assert not [a for a in d2.ambiguous if any(x["effect"] == "stribeck_friction" for x in a["alternative"])], (
        s2, d2.ambiguous)
    assert abs(d2.causes[0].params["f_c"] / case2.hidden[0].params["f_c"] - 1) < 0.15, (s2, d2.causes[0].params)


def test_a_law_stretched_to_the_end_of_its_range_is_not_named():
    """A pendulum draw of the adversarial generator with a Stribeck hump 24x its Coulomb level
    beside a viscous friction: before, the bounded fit stopped a mass error at the end of its
    physical range (scale 0.5, −50 %) and named it with a saturation to absorb the hump's
    reversals; a fit on a range end is the law stretched past physics (effects.base.pinned), not
    evidence for it. Now: Stribeck and viscous, and no named parameter on a range end."""
    from hiro.analyses.diagnosis.adversarial import draw_adversarial, score_adversarial
    from hiro.analyses.diagnosis.effects import BY_NAME
    from hiro.analyses.diagnosis.effects.base import Candidate, pinned

    seed = draw_seed(276565)
    case = draw_adversarial(seed, duration=4.0)
    print(f"seed {seed}: {case.setup} {[(h.effect, h.where) for h in case.hidden]}")
    d = diagnose(case.log, keep_series=False)
    mass = [c for c in d.causes if c.effect == "mass_error"]
    assert not mass or 0.5 < mass[0].params["scale"] < 2.0, mass
    if seed == 276565:  # the draw this test was written on (HIRO_TEST_SEED replays another)
        assert score_adversarial(case, d)["exact"], (d.names(), case.hidden)
    # the rule itself: a range end counts, a natural end (no friction, an ideal saturation) does not
    c = Candidate("mass_error", "x", np.zeros(1, int), np.zeros((1, 1, 1)), 1, lb=np.array([-0.5]), ub=np.array([1.0]))
    assert pinned(BY_NAME["mass_error"], c, np.array([-0.5])) and pinned(BY_NAME["mass_error"], c, np.array([1.0]))
    assert not pinned(BY_NAME["mass_error"], c, np.array([-0.4999]))
    f = Candidate("coulomb_friction", "x", np.zeros(1, int), np.zeros((1, 1, 1)), 1, lb=np.zeros(1), ub=np.full(1, np.inf))
    assert not pinned(BY_NAME["coulomb_friction"], f, np.zeros(1))
    s = Candidate("torque_saturation", "x", np.zeros(1, int), np.zeros((1, 1, 1)), 2, lb=np.array([0.25]), ub=np.array([1.0]))
    assert not pinned(BY_NAME["torque_saturation"], s, np.array([1.0])) and pinned(BY_NAME["torque_saturation"], s, np.array([0.25]))
