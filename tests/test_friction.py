"""Friction compensation (seeds 000/001): the look-up table and its rules, and a plant with 30 %
more finger friction than the table: compensation on restores force tracking; a stationary
joint does not drift."""

import numpy as np
import pytest

from hiro.analyses.knife_press import knife_press
from hiro.control.friction import FrictionCompensation
from hiro.friction_table import FrictionTableError, load_friction_table
from hiro.params import params_dir
from hiro.sim.plant import PlantOptions

TABLE = params_dir() / "friction_hiro3.toml"


def test_lookup_and_the_60_percent_and_hold_off_rules():
    tab = load_friction_table(TABLE)
    jf = tab.joints["index_j2"]
    for q in np.linspace(jf.q[0] - 0.1, jf.q[-1] + 0.1, 37):
        assert tab.stiction("index_j2", q, +1) == pytest.approx(np.interp(q, jf.q, jf.forward))
        assert tab.stiction("index_j2", q, -1) == pytest.approx(np.interp(q, jf.q, jf.reverse))
    fc = FrictionCompensation(tab, {"index_j2": 0}, 1e-3, v_detect=0.01, v_full=0.2)
    q = np.array([0.3])
    ts = tab.stiction("index_j2", 0.3, +1)
    assert fc.torque(q, np.array([0.0]), 1)[0] == 0.0                      # never moved: off
    assert fc.torque(q, np.array([0.2]), 1)[0] == pytest.approx(ts)         # full value at v_full
    assert fc.torque(q, np.array([0.1]), 1)[0] == pytest.approx(0.8 * ts)   # linear in between
    for k in range(99):                                                     # still, within 100 ms: 60 %
        assert fc.torque(q, np.array([0.0]), 1)[0] == pytest.approx(0.6 * ts)
    fc.torque(q, np.array([0.0]), 1)
    assert fc.torque(q, np.array([0.0]), 1)[0] == 0.0                       # still > 100 ms: off
    assert fc.torque(q, np.array([-0.05]), 1)[0] == pytest.approx(-tab.stiction("index_j2", 0.3, -1) * 0.7)


def test_bad_table(tmp_path):
    p = tmp_path / "f.toml"
    p.write_text("[joints.index_j2]\nq_deg = [0, 1]\nforward = [0.1]\nreverse = [0.1, 0.1]\n")
    with pytest.raises(FrictionTableError, match="one length"):
        load_friction_table(p)
    p.write_text("[joints.index_j2]\nq_deg = [1, 0]\nforward = [0.1, 0.1]\nreverse = [0.1, 0.1]\n")
    with pytest.raises(FrictionTableError, match="increasing"):
        load_friction_table(p)


def test_compensation_restores_tracking_with_30_percent_more_plant_friction():
    tab = load_friction_table(TABLE)
    fs = ["thumb", "index", "ring"]
    plant = dict(friction=tab, friction_scale=1.3)
    off = knife_press(5.0, 2, fingers=fs, arm_qp=False, plant_options=PlantOptions(**plant))
    on = knife_press(5.0, 2, fingers=fs, arm_qp=False, plant_options=PlantOptions(**plant), friction_comp=TABLE)
    e_off, e_on = off.metrics["force_rms_error_N"], on.metrics["force_rms_error_N"]
    print(f"plant friction 1.3x table: RMS force error {e_off:.4f} N without, {e_on:.4f} N with compensation "
          f"(peak {on.metrics['force_peak_N']:.3f} N)")
    assert e_on < 0.6 * e_off
    # stationary joints (the operator holds still for the first 10 % = 0.5 s): no drift with compensation on
    sel = (on.log.t > 0.15) & (on.log.t < 0.45)
    drift = max(float(np.ptp(on.log.q[f"{f}_j{j}"][sel])) for f in fs for j in (1, 2, 3))
    print(f"largest joint motion while still, compensation on: {drift:.2e} rad")
    assert drift < 2e-3
