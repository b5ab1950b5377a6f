"""Issue 9, the actuator: a torque saturation whose large commands a split in halves would put in
one part, and an actuator dead band (outside the vocabulary) that must come back ``unexplained``
rather than as the offset or gain that takes part of it. Hidden effects from the adversarial
generator (perturbed plant, re-simulated effect, coloured quantised noise); the analysis is never
told what was drawn."""

from __future__ import annotations

import numpy as np
import pytest

from hiro.analyses.diagnosis.core import diagnose

from test_diagnosis_physics import draw_seed  # one copy (tests/ is on sys.path)


def _first(seed: int, effect: str, **kw):
    """The first adversarial draw of ``effect`` on the pendulum from ``seed`` on (4 s logs)."""
    from hiro.analyses.diagnosis.adversarial import draw_adversarial

    for s in range(seed, seed + 200):
        c = draw_adversarial(s, duration=4.0, **kw)
        if c.setup == "pendulum" and len(c.hidden) == 1 and c.hidden[0].effect == effect:
            return s, c
    raise AssertionError(f"no {effect} on the pendulum drawn from seeds {seed}..{seed + 199}")


def test_a_saturation_whose_large_commands_come_late_is_named():
    """A saturation on a pendulum whose excitation grows: halves in time would hold the commands
    beyond the level out of the fit (draw 276609: the first half's largest |u| below the level),
    the split balances the range of the command instead; named with its limit, nothing left."""
    s, case = _first(draw_seed(276609), "torque_saturation", outside=False)
    print(f"saturation seed {s}")
    d = diagnose(case.log, keep_series=False)
    assert d.names() == {("torque_saturation", "servo")}, (s, d.names(), d.unexplained)
    assert d.causes[0].params["limit"] == pytest.approx(case.hidden[0].params["limit"], rel=0.15), (s, d.causes[0].params)
    assert not d.unexplained, (s, d.unexplained)


def test_a_single_wind_up_is_split_between_the_parts():
    """A mass error beside a saturation on a pendulum whose controller winds up once (draw 845101,
    |u| beyond the level from 1.0 to 1.3 s only): alternating 0.5 s blocks at phase 0 put the whole
    episode in the fit part (held-out part's largest |u| 0.27 N·m, fit part's 0.59), the held-out
    test could not check the saturation, and the servo came back ``unexplained``. The blocks are
    shifted until both parts reach the command's extremes (replay._block_phase): both causes named.
    A log whose parts already reach them keeps phase 0 (the rule changes nothing else)."""
    from hiro.analyses.diagnosis.adversarial import draw_adversarial, score_adversarial
    from hiro.analyses.diagnosis.replay import EXTREMES_BALANCE, _extremes_ratio, prepare

    seed = draw_seed(845101)
    case = draw_adversarial(seed, duration=4.0)
    print(f"seed {seed}: {case.setup} {[(h.effect, h.where, h.params) for h in case.hidden]}")
    data = prepare(case.log, ["servo"]) if case.setup == "pendulum" else None
    if seed == 845101:  # the draw this test was written on (HIRO_TEST_SEED replays another)
        assert "shifted" in data.split, data.split
        assert _extremes_ratio(data.tau, data.fit, data.held) >= EXTREMES_BALANCE
        d = diagnose(case.log, keep_series=False)
        assert score_adversarial(case, d)["exact"], (d.names(), d.unexplained)
        sat = [c for c in d.causes if c.effect == "torque_saturation"][0]
        assert sat.params["limit"] == pytest.approx(case.hidden[1].params["limit"], rel=0.15), sat.params
    # a balanced command keeps phase 0: a steady excitation, both parts alike
    t = np.arange(4000) * 1e-3
    u = np.sin(2 * np.pi * 0.9 * t)[:, None]
    f, h = np.flatnonzero(np.floor(t / 0.5) % 2 == 0), np.flatnonzero(np.floor(t / 0.5) % 2 == 1)
    assert _extremes_ratio(u, f, h) > 0.95
    u[1000:1300] *= 3  # one wind-up, in one block
    assert _extremes_ratio(u, f, h) < 0.5


def test_a_dead_band_is_unexplained_not_a_cause():
    """An actuator dead band ``sign(u) max(|u| − δ, 0)`` (outside the vocabulary): the pendulum's
    residual steps where the command changes sign; no cause is named (draw 276605 named a mass
    error, a gain that takes the part following u) and the servo is ``unexplained`` with the step."""
    s, case = _first(draw_seed(276605), "actuator_dead_band", outside=True)
    print(f"dead band seed {s}")
    d = diagnose(case.log, keep_series=False)
    assert not d.causes, (s, d.names())
    assert [u["where"] for u in d.unexplained] == ["servo"], (s, d.unexplained)
    assert not d.ambiguous, (s, d.ambiguous)  # no ambiguity left of a cause that is not named


class _Rows:
    def __init__(self, tau, dq):
        self.tau, self.dq = tau[:, None], dq[:, None]


def test_the_command_step_tells_a_dead_band_from_friction_and_noise():
    """:func:`command_step` on synthetic rows: a step where the command changes sign is supported;
    a Coulomb friction (a step where the *velocity* changes sign, the command leading it), an
    offset and a gain are not, nor is low-passed noise of the same size."""
    from scipy.signal import lfilter

    from hiro.analyses.diagnosis.command import command_step

    rng = np.random.default_rng(draw_seed(5))
    n = 4000
    t = np.arange(n) * 1e-3
    q = 0.5 * np.sin(2 * np.pi * 0.7 * t) + 0.2 * np.sin(2 * np.pi * 1.9 * t)
    dq = np.gradient(q, t)
    u = 0.05 * np.gradient(dq, t) / 20 + 0.02 * np.sign(dq) + 0.01  # leads the velocity
    noise = lfilter([1.0], [1.0, -np.exp(-1e-3 / 0.1)], rng.normal(size=n))
    noise *= 2e-3 / noise.std()
    idx = np.concatenate([np.flatnonzero((t % 1.0) < 0.5), np.flatnonzero((t % 1.0) >= 0.5)])  # blocks
    rows, nf = _Rows(u[idx], dq[idx]), int(np.sum((t % 1.0) < 0.5))
    ne = (40.0, 40.0)
    band = 0.006
    for law, supported in ((np.sign(u) * np.minimum(np.abs(u), band), True), (0.006 * np.tanh(dq / 0.02), False),
                           (np.full(n, 0.006), False), (0.1 * u, False), (np.zeros(n), False)):
        r = (law + noise)[idx][:, None]
        st = command_step(rows, r, nf, 0, ne)
        assert st is not None and st["supported"] == supported, (supported, st)
    assert command_step(_Rows(np.abs(u[idx]) + 0.01, dq[idx]), noise[idx][:, None], nf, 0, ne) is None  # one sign


def test_a_dead_band_that_is_an_offset_on_its_trajectory_is_not_drawn():
    """The generator's observability rule: a command that never changes sign nor enters the band
    loses only the constant δ (a torque offset): no dead band is drawn there; one that crosses zero is."""
    from types import SimpleNamespace

    from hiro.analyses.diagnosis.adversarial import _size_extra

    t = np.linspace(0, 4, 4001)
    for tau, drawn in ((0.05 + 0.01 * np.sin(3 * t), False), (0.05 * np.sin(3 * t), True)):
        log = SimpleNamespace(q={"servo": np.sin(t)}, dq={"servo": np.cos(t)}, tau={"servo": tau}, t=t)
        h = _size_extra(np.random.default_rng(0), "pendulum", log, "actuator_dead_band", "servo")
        assert (h is not None) == drawn, (drawn, h)


def test_the_commands_saturation_regressors_do_not_fit_its_own_noise():
    """The logged command carries the torque noise that the residual is made of; the saturation
    regressors at the grid's levels live in its tails, where that noise decides how far the
    command goes beyond a level. With no saturation in the data they fitted the noise to itself,
    out of sample too: the cross-validated level of a low-passed noise (50-200 ms) fell to ~0.4 of
    it (the arm's wrist joints: a clean log named a spring on arm_j6). They stay in the level's
    design only when they lower it by more than core.SAT_LEVEL_GAIN; a saturation that dominates the
    residual keeps them (the test below)."""
    from types import SimpleNamespace

    from scipy.signal import lfilter

    from hiro.analyses.diagnosis.core import LEVEL_FOLDS, _level_design, heldout_noise_level
    from hiro.analyses.diagnosis.noise import crossvalidated_level

    rng = np.random.default_rng(draw_seed(5152))
    n = 4000
    t = np.arange(n) * 1e-3
    q = 0.4 * np.sin(2 * np.pi * 0.7 * t) + 0.1 * np.sin(2 * np.pi * 1.7 * t + 1.0)
    rows = SimpleNamespace(t=t, q=q[:, None], dq=np.gradient(q, t)[:, None], ddq=np.gradient(np.gradient(q, t), t)[:, None])
    gated, with_sat = [], []
    for _ in range(6):
        e = lfilter([1.0], [1.0, -np.exp(-1e-3 / rng.uniform(0.05, 0.2))], rng.normal(size=n))
        e = 0.02 * e / np.sqrt(np.mean(e * e))
        rows.tau = (0.15 * np.sin(2 * np.pi * 0.7 * t + 0.4) + e)[:, None]
        gated.append(heldout_noise_level([], e[:, None], rows, periodic=False)[0] / 0.02)
        with_sat.append(crossvalidated_level(_level_design({}, e[:, None], rows, 0, False), e, LEVEL_FOLDS) / 0.02)
    print("level / noise: gated", np.round(gated, 2), "with the saturation columns", np.round(with_sat, 2))
    assert max(with_sat) < 0.55  # measured 0.33-0.45: the noise fitted to itself
    assert min(gated) > 0.6  # measured 0.70-1.05


def test_a_saturated_command_does_not_raise_the_noise_level():
    """The cross-validated noise level (core.heldout_noise_level) of a residual that is white noise
    plus a hard saturation of the logged command (a controller wound up beyond the level on most
    rows): the level is the noise's (0.6-1.15 of it), because the saturation's regressors are in its
    design. Left out (before), the level took the saturation's excess as noise (6.7x here), and the
    saturation was then too small to be named (draw 276609, checked below)."""
    from types import SimpleNamespace

    from hiro.analyses.diagnosis.adversarial import draw_adversarial, score_adversarial
    from hiro.analyses.diagnosis.core import heldout_noise_level
    from hiro.analyses.diagnosis.effects.actuator import saturation_excess

    rng = np.random.default_rng(draw_seed(5151))
    n = 4000
    t = np.arange(n) * 1e-3
    q = 0.4 * np.sin(2 * np.pi * 0.7 * t)
    u = 0.3 * np.sin(2 * np.pi * 0.7 * t + 0.4) * (1 + t / 4) + 0.02 * rng.standard_normal(n)
    sigma = 0.004
    r = saturation_excess(u, 0.12) + sigma * rng.standard_normal(n)  # r = τ_log − τ_ID gains θ φ_L(u), θ = 1
    rows = SimpleNamespace(t=t, q=q[:, None], dq=np.gradient(q, t)[:, None], ddq=np.gradient(np.gradient(q, t), t)[:, None],
                           tau=u[:, None])
    level = heldout_noise_level([], r[:, None], rows, periodic=False)[0]
    # measured 0.73 sigma: the model's torque u - r is clipped at the level, so its bins hold the
    # clipped rows by the noise of r and take a quarter of it (the test's earlier residual, -phi,
    # was a saturation of the wrong sign, which the self-noise check of the level now rejects)
    assert 0.6 * sigma < level < 1.15 * sigma, level
    case = draw_adversarial(draw_seed(276609), duration=4.0)
    d = diagnose(case.log, keep_series=False)
    if case.setup == "pendulum" and [h.effect for h in case.hidden] == ["torque_saturation"]:
        assert score_adversarial(case, d)["exact"], (d.names(), d.unexplained)


def _commanded_joint(rng, loss: float, amp: float = 1.0, frac: float = 0.3, n: int = 3000):
    """A joint whose logged command ``u = v + n`` carries a torque-sensor noise ``n`` (RMS 0.02 N·m,
    low-passed over 50-200 ms) that the residual ``r = n + loss·φ_L(v)`` shares (the actuator clips
    the true command ``v``, of size ``amp`` (1: 0.06 N·m RMS, a wrist joint's), beyond the level
    ``L`` that ``frac`` of the rows exceed): rows, ``r``,
    ``u``, the level, the noise-free column φ_L(v) and the support basis (offset, Coulomb, viscous,
    spring, the model's torque ``u − r``)."""
    from types import SimpleNamespace

    from scipy.signal import lfilter

    from hiro.analyses.diagnosis.core import model_load
    from hiro.analyses.diagnosis.effects.actuator import level_basis, saturation_excess

    dt = 2e-3
    t = np.arange(n) * dt
    q = 0.4 * np.sin(2 * np.pi * 0.5 * t) + 0.1 * np.sin(2 * np.pi * 1.3 * t + 1.0)
    v = amp * (0.08 * np.sin(2 * np.pi * 0.5 * t + 0.5) + 0.03 * np.sin(2 * np.pi * 1.1 * t))
    e = lfilter([1.0], [1.0, -np.exp(-dt / rng.uniform(0.05, 0.2))], rng.normal(size=n))
    e = 0.02 * e / np.sqrt(np.mean(e * e))
    u = v + e
    lim = float(np.quantile(np.abs(v), 1 - frac))
    r = e + loss * saturation_excess(v, lim)
    rows = SimpleNamespace(t=t, q=q[:, None], dq=np.gradient(q, t)[:, None], tau=u[:, None])
    B = np.column_stack([level_basis(rows, 0, n, n), model_load(rows, r[:, None], 0)])
    return rows, r, u, lim, saturation_excess(v, lim), B


@pytest.mark.parametrize("k", range(4))
def test_the_saturation_loss_is_corrected_for_the_commands_own_noise(k):
    """Errors in variables (core.self_noise_corrected_loss): a saturation column of the logged
    command holds the noise the residual is made of, so on a joint with no saturation its fitted loss
    is far from 0; corrected by Stein's lemma (E[n φ_L(v + n)] = σ² P(|u| > L)) it is what the
    noise-free command's column gives (the oracle, which only the coloured noise's chance
    correlation moves). A hard saturation keeps its loss of 1. core.self_fitted_column tells the two
    apart."""
    from hiro.analyses.diagnosis.core import self_fitted_column, self_noise_corrected_loss

    rng = np.random.default_rng(draw_seed(9120) + k)
    rows, r, u, lim, phi_v, B = _commanded_joint(rng, loss=0.0)
    phi_u = np.sign(u) * np.maximum(np.abs(u) - lim, 0.0)
    nb = int(np.sum(np.abs(u) > lim))
    A = np.column_stack([B[:, :-1], phi_u])
    raw, corrected = self_noise_corrected_loss(A, r, nb)
    oracle = float(np.linalg.lstsq(np.column_stack([B[:, :-1], phi_v]), r, rcond=None)[0][-1])
    print(f"no saturation: raw {raw:.3f} corrected {corrected:.3f} noise-free column {oracle:.3f}")
    assert raw > 0.4  # the noise fitted to itself (measured 0.50-0.75)
    assert abs(corrected) < 0.4 and abs(oracle) < 0.4  # chance correlations of a coloured noise
    assert self_fitted_column(u, phi_u, r, B, lim)
    # a hard saturation of a size the diagnosis names (the clipped part 2.5 x the noise)
    rows, r, u, lim, phi_v, B = _commanded_joint(rng, loss=1.0, amp=4.0)
    phi_u = np.sign(u) * np.maximum(np.abs(u) - lim, 0.0)
    print(f"clipped part / noise {np.sqrt(np.mean(phi_v ** 2)) / 0.02:.2f}")
    raw, corrected = self_noise_corrected_loss(np.column_stack([B, phi_u]), r, int(np.sum(np.abs(u) > lim)))
    print(f"hard saturation: raw {raw:.3f} corrected {corrected:.3f}")
    assert corrected == pytest.approx(1.0, abs=0.1)
    assert not self_fitted_column(u, phi_u, r, B, lim)


def test_a_clean_wrist_whose_command_is_near_its_noise_names_nothing():
    """The clean adversarial draw 912017 (6 s, HIRO, no effect): arm_j6's command is 0.07 N·m RMS
    beside a torque noise of 0.02 N·m low-passed over 50-200 ms. Its saturation columns fitted that
    noise to itself: they lowered the joint's noise level to a third of the noise (0.0067 N·m),
    and a soft-knee saturation (limit 0.052 N·m, loss 0.32) was named, then, with the candidate's
    self-noise check alone, an ``unexplained`` at 2.9 "noises". Both come from the command's own
    noise (core.self_fitted_column): nothing is named, nothing is left unexplained, and the level
    is the noise's order."""
    from hiro.analyses.diagnosis.adversarial import draw_adversarial
    from hiro.analyses.diagnosis.hidden import NOISE

    case = draw_adversarial(912017, duration=6.0, clean=True)
    d = diagnose(case.log, keep_series=False)
    sigma = d.nominal["tau"]["arm_j6"]["noise"]
    print("arm_j6 level", sigma, "causes", d.names(), "unexplained", [u["where"] for u in d.unexplained])
    assert sigma > 0.4 * NOISE["arm"], sigma  # measured 0.52 of it; 0.34 with the self-fitted columns
    assert not d.causes and not d.unexplained, (d.names(), d.unexplained)
