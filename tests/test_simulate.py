"""hiro simulate excitation: deterministic, every joint moves, the logged torque is what acts."""

from __future__ import annotations

import numpy as np

from hiro.cli import main
from hiro.logfile import read_log
from hiro.model import load_skeleton
from hiro.robot import hiro_urdf_path
from hiro.simulate import simulate_excitation


def test_same_seed_same_log_and_every_joint_moves(tmp_path):
    a = tmp_path / "a.csv"
    assert main(["simulate", "excitation", "--duration", "1.5", "--seed", "4", "--out", str(a), "--quiet"]) == 0
    log = read_log(a, load_skeleton(hiro_urdf_path()))
    assert len(log.joints) == 21 and log.sidecar["model"] == "hiro3"
    again = simulate_excitation(1.5, seed=4)
    for j in log.joints:
        np.testing.assert_allclose(log.q[j], again.q[j], rtol=1e-8, atol=1e-9)
        assert np.ptp(log.q[j]) > 0.02, j
    assert main(["simulate", "excitation", "--duration", "1", "--out", str(a), "--quiet"]) == 2


def test_logged_torque_matches_dart_inverse_dynamics():
    """M(q_k)(q̇_{k+1} − q̇_k)/Δt + h(q_k, q̇_k) + D q̇_{k+1} = τ_k on the logged data (no constraint acts)."""
    log = simulate_excitation(1.2, seed=2)
    sk = load_skeleton(hiro_urdf_path())
    names = [sk.getDof(i).getName() for i in range(sk.getNumDofs())]
    Q = np.column_stack([log.q[n] for n in names]); V = np.column_stack([log.dq[n] for n in names])
    TAU = np.column_stack([log.tau[n] for n in names])
    D = np.array([sk.getDof(i).getDampingCoefficient() for i in range(len(names))])
    dt = log.t[1] - log.t[0]
    for k in range(200, 1100, 50):
        sk.setPositions(Q[k]); sk.setVelocities(V[k])
        lhs = sk.getMassMatrix() @ ((V[k + 1] - V[k]) / dt) + sk.getCoriolisAndGravityForces() + D * V[k + 1]
        np.testing.assert_allclose(lhs, TAU[k], atol=1e-8 + 1e-6 * np.abs(TAU[k]).max())


def test_knife_loops_closed_and_sensors_read_contact_forces():
    log = simulate_excitation(1.0, seed=1, tool="knife")
    assert log.sidecar["model"] == "hiro3+knife" and log.sidecar["loop_error_m"] < 1e-3
    held = [f"{f}_sensor" for f in log.sidecar["fingers"]]
    for s in held:
        assert np.linalg.norm(log.f[s], axis=1).max() > 0.05, s
