"""The displayable-stiffness sweep: a finite boundary exists; how it moves with damping."""

import pytest

from hiro.analyses.stiffness import sweep

FINGERS = {"thumb": "contact_1", "index": "contact_2", "ring": "contact_3"}


def test_sweep_finds_a_finite_boundary_and_its_trend_with_damping():
    res = sweep([0.0, 10.0], k_step=10000.0, k_max=160000.0, fingers=FINGERS, duration=1.2)
    rows = {r["D"]: r for r in res["rows"]}
    print("K_max by D:", {d: r["K_max"] for d, r in rows.items()}, "b =", res["device_damping_b"])
    r0 = rows[0.0]
    assert 0 < r0["K_max"] < 160000.0 and r0["first_unstable_K"] == r0["K_max"] + 10000.0
    assert r0["reason"] in ("sustained oscillation", "contact lost", "finger forces saturate")
    # in this simulation the virtual damping lowers the boundary, as the sampled-wall passivity
    # bound b > KT/2 + B predicts (the paper's Fig. 21 reports the opposite trend, see README)
    assert rows[10.0]["K_max"] < r0["K_max"]
    assert rows[10.0]["passivity_K_max"] == pytest.approx(max(0.0, 2 * (res["device_damping_b"] - 10.0) / 1e-3))
    # stable below, unstable at the first unstable K
    t = {(tr["K"], tr["D"]): tr for tr in res["trials"]}
    assert t[(r0["first_unstable_K"], 0.0)]["stable"] is False


def test_bad_sweep_parameters(hiro_cli):
    r = hiro_cli("stiffness", "--k-step", "-1", "--quiet")
    assert r.returncode == 2 and "--k-step" in r.stderr
    r = hiro_cli("stiffness", "--tool", "tweezers", "--quiet")
    assert r.returncode == 2 and "--tool" in r.stderr
