"""Issue 9 item 5 (the dynamic effects): a delay common to several joints named once, backlash and
compliance in the forward simulation; each against a finite difference of the replay and against
the adversarial generator (a perturbed, re-simulated plant with coloured, quantised noise)."""

from __future__ import annotations

import numpy as np
import pytest

from hiro.analyses.diagnosis.core import diagnose
from hiro.analyses.diagnosis.effects import BY_NAME


from test_diagnosis_physics import _context, draw_seed   # one copy of each (tests/ is on sys.path)


def test_common_delay_regressor_matches_the_replay_by_finite_difference():
    """The delay of every actuated joint (``where`` = all): ``Φ d`` equals the change of the exact
    replay's residual on every joint when the correction is applied with a small ``d``."""
    from hiro.analyses.diagnosis.corrections import corrections_for
    from hiro.analyses.diagnosis.effects.delay import ALL
    from hiro.analyses.diagnosis.hidden import draw
    from hiro.analyses.diagnosis.replay import Replay

    log = draw(7502, duration=1.5, setups=("hiro3+knife",), clean=True).log
    setup, rp, rows, ctx = _context(log, 150)
    etype = BY_NAME["time_delay"]
    (c,) = [c for c in etype.candidates(ctx) if c.where == ALL]
    assert len(c.cols) >= 10  # every joint that carries a torque
    d = 2e-3
    r0 = rp.residual(rows)
    phi = np.zeros_like(r0)
    phi[:, c.cols] = c.phi[:, :, 0] * d
    ext = Replay(setup, rp.sensors, corrections_for(setup, rp.sensors, [("time_delay", ALL, {"d": d})], rows))
    diff = r0 - ext.residual(rows)
    err = np.sqrt(np.mean((diff - phi) ** 2)) / np.sqrt(np.mean(phi ** 2))
    assert err < 0.05, err
    assert np.abs(diff[:, c.cols]).max(axis=0).min() > 0  # it acts on each of them


def test_a_delay_of_the_whole_actuator_bus_is_named_once():
    """The adversarial generator delays (or advances) every logged joint torque of HIRO III by the
    same d: one cause ``time_delay`` at ``all`` with d within 20 %, no per-joint delays."""
    from hiro.analyses.diagnosis.adversarial import draw_adversarial, score_adversarial

    seed = draw_seed(1)
    print(f"bus delay seed {seed}")
    case = draw_adversarial(seed, duration=4.0, setups=("hiro3",), bus_delay=True)
    (h,) = case.hidden
    assert h.where == "all"
    d = diagnose(case.log, keep_series=False)
    sc = score_adversarial(case, d)
    delays = [c for c in d.causes if c.effect == "time_delay"]
    assert [c.where for c in delays] == ["all"], (seed, h.params, d.names())
    assert delays[0].params["d"] == pytest.approx(h.params["d"], rel=0.2), (seed, h.params, delays[0].params)
    assert sc["exact"], (seed, sc)


# ---- backlash and compliance as a two-mass joint in the forward simulation ------------------------

def _forward_rms(case, causes, part="held", sim_dt=None):
    from hiro.analyses.diagnosis.corrections import corrections_for
    from hiro.analyses.diagnosis.replay import Replay, prepare, resolve_model

    setup = resolve_model(case.log)
    data = prepare(case.log, ["servo"])
    rp = Replay(setup, [], corrections_for(setup, [], causes, data))
    t, e = rp.forward(data, part, sim_dt=sim_dt)
    return float(np.sqrt(np.mean(e ** 2)))


@pytest.mark.parametrize("effect, value, ratio", [("transmission_compliance", {"k": 0.8}, 0.3),
                                                  ("backlash", {"b": 0.05, "tau_eps": 0.01}, 0.6)])
def test_two_mass_replay_follows_a_dart_two_body_plant(effect, value, ratio):
    """The replay's two-mass joint (a rotor beside the skeleton, sub-stepped, started from the
    link's inverse dynamics) against the plant of ``swing.py`` (an extra DART body and joint with a
    spring or a dead zone, stepped at 0.25 ms, perturbed, quantised), with the plant's own values:
    the held-out blocks are predicted better than by the rigid joint with the same rotor inertia
    and friction (measured: compliance 0.0039 against 0.016 rad, backlash 0.0060 against 0.0117 rad:
    the replay's contact is softer than the plant's and its friction law differs), within 7 mrad RMS."""
    from hiro.analyses.diagnosis.swing import draw_swing

    fix = {"f_c": 0.01, "c": 0.004, **({"k": value["k"]} if "k" in value else {"b": value["b"]})}
    case = draw_swing(3, effect, fix=fix)
    h = {x.effect: x.params for x in case.hidden}
    rigid = [(e, "servo", h[e]) for e in ("armature", "coulomb_friction", "viscous_friction")]
    e_rigid = _forward_rms(case, rigid)
    e_two = _forward_rms(case, rigid + [(effect, "servo", value)])
    assert e_two < ratio * e_rigid and e_two < 0.007, (effect, e_two, e_rigid)


def test_compliance_of_a_two_mass_swing_is_named():
    """A free swing of a DART two-body plant whose transmission is a spring (k drawn in 0.4-1.5
    N m/rad): the compliance is named with the rotor, Coulomb and viscous friction, k within 25 %
    and the rotor inertia within 10 % (they are fitted on the forward simulation)."""
    from hiro.analyses.diagnosis.swing import draw_swing

    seed = draw_seed(2)
    print(f"two-mass compliance seed {seed}")
    case = draw_swing(seed, "transmission_compliance")
    h = {x.effect: x.params for x in case.hidden}
    d = diagnose(case.log, keep_series=False)
    p = {c.effect: c.params for c in d.causes}
    assert set(p) == {"armature", "coulomb_friction", "viscous_friction", "transmission_compliance"}, (seed, d.names())
    assert p["transmission_compliance"]["k"] == pytest.approx(h["transmission_compliance"]["k"], rel=0.25), (seed, p, h)
    assert p["armature"]["I_a"] == pytest.approx(h["armature"]["I_a"], rel=0.10), (seed, p, h)


def test_a_rigid_swing_names_no_two_mass_joint():
    """The same plant with a rigid transmission: neither backlash nor compliance (the two-mass
    forms must beat the rigid joint fitted alike, at the same simulation step, on held-out blocks)."""
    from hiro.analyses.diagnosis.swing import draw_swing

    seed = draw_seed(1)
    print(f"rigid swing seed {seed}")
    d = diagnose(draw_swing(seed, None).log, keep_series=False)
    assert not {e for e, _ in d.names()} & {"backlash", "transmission_compliance"}, (seed, d.names())
    # the plant's friction is Coulomb + viscous: no richer law of the family (the Wald test of
    # output_error.simplify_nested; before it, 16 of swings 0-29 named a position-dependent
    # friction with f_1, f_2 a fraction of one standard error from 0)
    friction = {e for e, _ in d.names()} & {"coulomb_friction", "viscous_friction", "position_dependent_friction",
                                            "stribeck_friction", "friction_asymmetry"}
    assert friction == {"coulomb_friction", "viscous_friction"}, (seed, d.names())


def test_a_friction_that_grows_with_the_angle_is_kept_by_the_nested_test():
    """The plant's gearbox friction is f_c (1 + 8 q²) (``draw_swing(friction_q2=8)``): the
    position-dependent friction is named, not simplified to Coulomb, and its f_2 lies within three
    standard errors of the plant's. (Measured on seeds 0-5: 5 of 6 named with f_2 within 1.2
    errors; on seed 3 the swing fixes f_2 too loosely and Coulomb friction is named.)"""
    from hiro.analyses.diagnosis.swing import draw_swing

    seed = draw_seed(0)
    print(f"swing seed {seed}")
    case = draw_swing(seed, None, friction_q2=8.0)
    truth = next(h.params for h in case.hidden if h.effect == "position_dependent_friction")
    d = diagnose(case.log, keep_series=False)
    by = {c.effect: c for c in d.causes}
    assert "position_dependent_friction" in by and "coulomb_friction" not in by, (seed, d.names())
    c = by["position_dependent_friction"]
    assert abs(c.params["f_2"] - truth["f_2"]) < 3 * c.std_error["f_2"], (seed, c.params, c.std_error, truth)
