"""The displayable-stiffness sweep: a finite boundary that rises with damping, in agreement with the
1-DOF sampled-wall theory; the plant integrated at the control period shows the integrator's
falling boundary instead (the theory predicts both)."""

import pytest

from hiro.analyses.stiffness import sweep, trial
from hiro.analyses.stiffness_theory import k_max as theory_k_max, loop_from_model

FINGERS = {"thumb": "contact_1", "index": "contact_2", "ring": "contact_3"}
FACTOR = 1.5     # sim vs 1-DOF theory, D = 5 and 10 N s/m (full sweep, 250 N/m steps: 1.00 and 0.96)


@pytest.fixture(scope="module")
def res():
    # k_max one step above the D = 10 theory boundary (30.5 kN/m): at 30 kN/m the loop is marginal and
    # round-off decides between stable and not (hiro bench control speed-ups moved it: 1e-13 grows)
    return sweep([0.0, 5.0, 10.0], k_step=7500.0, k_max=37500.0, fingers=FINGERS, duration=1.2, substeps=10)


def test_sweep_finds_a_finite_boundary_that_rises_with_damping(res):
    rows = {r["D"]: r for r in res["rows"]}
    print("K_max by D:", {d: r["K_max"] for d, r in rows.items()},
          "theory:", {d: round(r["theory_K_max"]) for d, r in rows.items()})
    for r in rows.values():      # finite: an unstable K was found on the grid, just above K_max
        assert r["first_unstable_K"] == r["K_max"] + 7500.0
        assert r["reason"] in ("sustained oscillation", "contact lost", "finger forces saturate")
    assert rows[0.0]["K_max"] < rows[5.0]["K_max"] < rows[10.0]["K_max"]
    assert rows[10.0]["passivity_K_max"] == pytest.approx(max(0.0, 2 * (res["device_damping_b"] - 10.0) / 1e-3))
    t = {(tr["K"], tr["D"]): tr for tr in res["trials"]}
    assert t[(rows[5.0]["first_unstable_K"], 5.0)]["stable"] is False


def test_sweep_agrees_with_the_1dof_theory(res):
    for r in res["rows"]:
        if r["D"] == 0.0:
            continue    # D = 0 rests on K3's few N s/m alone: sim below 7.5 kN/m, theory 2.4 kN/m
        th = r["theory_K_max"]
        assert th / FACTOR - res["k_step"] <= r["K_max"] <= th * FACTOR, (r["D"], r["K_max"], th)


def test_plant_stepped_at_the_period_shows_the_integrator_limit():
    # N = 1: the theory's K_max ≈ 4m/T² − 2(b + D)/T (falling with D) brackets the sim's boundary
    p, _ = loop_from_model(FINGERS, substeps=1)
    th5, th15 = theory_k_max(p, 5.0, 2e5), theory_k_max(p, 15.0, 2e5)
    assert th15 < th5 - 15000          # falls about 2/T per N s/m
    assert trial(0.8 * th5, 5.0, FINGERS, duration=1.2, substeps=1).stable
    assert not trial(1.25 * th5, 5.0, FINGERS, duration=1.2, substeps=1).stable


def test_bad_sweep_parameters(hiro_cli):
    r = hiro_cli("stiffness", "--k-step", "-1", "--quiet")
    assert r.returncode == 2 and "--k-step" in r.stderr
    r = hiro_cli("stiffness", "--tool", "scalpel", "--quiet")
    assert r.returncode == 2 and "--tool" in r.stderr
    r = hiro_cli("stiffness", "--substeps", "0", "--quiet")
    assert r.returncode == 2 and "--substeps" in r.stderr
    r = hiro_cli("stiffness", "--trial-duration", "0.2", "--quiet")
    assert r.returncode == 2 and "--trial-duration" in r.stderr


def test_tweezers_boundary_is_bracketed_by_the_theory():
    # the tweezers (object between the tips, 10 sub-steps), D = 5 N s/m: stable at 0.75 x the
    # theory's K_max, unstable at 1.33 x (the full sweep measured 15 750 against 14 949 N/m)
    fs = {"thumb": "contact_1", "index": "contact_2", "middle": "contact_3"}
    p, _ = loop_from_model(fs, substeps=10, tool="tweezers")
    th = theory_k_max(p, 5.0, 2e5)
    assert 10000 < th < 25000
    assert trial(0.75 * th, 5.0, fs, duration=1.2, substeps=10, tool="tweezers").stable
    assert not trial(1.33 * th, 5.0, fs, duration=1.2, substeps=10, tool="tweezers").stable
