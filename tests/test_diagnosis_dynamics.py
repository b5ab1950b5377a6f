"""Issue 9 item 5 (the dynamic effects): a delay common to several joints named once, backlash and
compliance in the forward simulation; each against a finite difference of the replay and against
the adversarial generator (a perturbed, re-simulated plant with coloured, quantised noise)."""

from __future__ import annotations

import os
import random

import numpy as np
import pytest

from hiro.analyses.diagnosis.core import diagnose
from hiro.analyses.diagnosis.effects import BY_NAME, Context


def draw_seed(default: int) -> int:
    """The test's seed: ``HIRO_TEST_SEED`` if set, a fresh one with ``HIRO_RANDOM_SEEDS=1``, else
    ``default`` (reproducible ``make test``); printed by the tests."""
    if os.environ.get("HIRO_TEST_SEED"):
        return int(os.environ["HIRO_TEST_SEED"])
    if os.environ.get("HIRO_RANDOM_SEEDS"):
        return random.SystemRandom().randrange(1, 10 ** 6)
    return default


def _context(log, max_rows=150):
    from hiro.analyses.diagnosis.replay import Replay, prepare, resolve_model

    setup = resolve_model(log)
    rp = Replay(setup, [s for s in log.sensors if s in log.f])
    data = prepare(log, rp.joints, max_rows=max_rows)
    rows = data.take(np.concatenate([data.fit, data.held]))
    tau_id = rp.inverse_dynamics(rows.q, rows.dq, rows.ddq, rows.F)
    return setup, rp, rows, Context(rp, rows, tau_id, set(range(len(rp.joints))), set(rp.sensors))


def test_common_delay_regressor_matches_the_replay_by_finite_difference():
    """The delay of every actuated joint (``where`` = all): ``Φ d`` equals the change of the exact
    replay's residual on every joint when the correction is applied with a small ``d``."""
    from hiro.analyses.diagnosis.corrections import corrections_for
    from hiro.analyses.diagnosis.effects.delay import ALL
    from hiro.analyses.diagnosis.hidden import draw
    from hiro.analyses.diagnosis.replay import Replay

    log = draw(7502, duration=1.5, setups=("hiro3+knife",), clean=True).log
    setup, rp, rows, ctx = _context(log)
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
