"""The simulated plant: magnet detachment, sensor model, operator, environments."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hiro.analyses.experiment import run_loop
from hiro.analyses.setup import build, smooth_step
from hiro.logfile import read_log, write_log
from hiro.params import load_params
from hiro.sim.environment import EnvironmentError, PenaltySurface
from hiro.sim.operator import Reference, rotvec
from hiro.sim.plant import PlantOptions
from hiro.sim.sensor import SensorModel

FINGERS3 = ["thumb", "index", "ring"]


def test_a_pull_beyond_the_magnet_detaches_the_ball_and_the_run_reports_it(tmp_path):
    """The operator yanks the knife away; the plant's magnets hold 0.5 N (the controller's model
    thinks 4.5 N). Each ball comes off, its constraint is removed, the sidecar has the events,
    and the controller notices from its readings alone."""
    e = build("knife", FINGERS3, plant_options=PlantOptions(pull_off=0.5))
    p0, R0 = e.p0, e.R0

    def ref(t):
        s, ds = smooth_step(t, 0.2, 0.3)
        return Reference(p0 + np.array([0, 0, 0.03 * s]), np.array([0, 0, 0.03 * ds]), R0, np.zeros(0), np.zeros(0))

    e.operator.reference = ref
    n_con = e.plant.world.getConstraintSolver().getNumConstraints()
    rec = run_loop(e.plant, e.controller, 0.6, operator=e.operator)
    det = [ev for ev in rec.events if ev["kind"] == "magnet_detached"]
    assert det and all(ev["tensile_force_N"] > 0.5 and 0.2 < ev["t"] < 0.35 for ev in det)
    assert e.plant.world.getConstraintSolver().getNumConstraints() == n_con - len(det)
    assert not any(e.plant.magnets.attached[ev["finger"]] for ev in det)
    seen = {ev["finger"]: ev["t"] for ev in rec.events if ev["kind"] == "contact_lost_detected"}
    for ev in det:
        assert ev["finger"] in seen and seen[ev["finger"]] > ev["t"]   # detected after, from the readings
    rec.log.sidecar["events"] = rec.events
    rec.log.sidecar["model"] = "hiro3+knife"
    log = read_log(write_log(tmp_path / "yank.csv", rec.log))
    assert [ev["finger"] for ev in log.sidecar["events"] if ev["kind"] == "magnet_detached"] == [ev["finger"] for ev in det]


def test_sensor_model_range_resolution_noise():
    P = load_params()
    rng = np.random.default_rng(0)
    s = SensorModel(P, rng, noise=0.0)
    f = np.array([[0.01234, -0.0049, 30.0]] * 5)
    r = s.read(f)
    assert np.allclose(r[0], [0.01, -0.0, 20.0])           # quantised to 0.01 N, z clipped at its 20 N range
    s2 = SensorModel(P, np.random.default_rng(1), noise=0.05)
    x = np.array([s2.read(np.zeros((5, 3))) for _ in range(400)])
    assert 0.04 < x.std() < 0.06 and abs(x.mean()) < 0.01
    bias = np.zeros((5, 3)); bias[1, 2] = 0.3
    assert SensorModel(P, rng, bias=bias, noise=0.0).read(np.zeros((5, 3)))[1, 2] == pytest.approx(0.3)


def test_rotvec_matches_scipy():
    rng = np.random.default_rng(2)
    for _ in range(20):
        v = rng.normal(size=3); v *= rng.uniform(0, 3.0) / np.linalg.norm(v)
        R = Rotation.from_rotvec(v).as_matrix()
        assert np.allclose(rotvec(R), v, atol=1e-9)


def test_environment_rejects_negative_stiffness():
    with pytest.raises(EnvironmentError, match="stiffness"):
        PenaltySurface(np.zeros(3), -1.0, 0.0)
    with pytest.raises(EnvironmentError, match="damping"):
        PenaltySurface(np.zeros(3), 1.0, -2.0)
