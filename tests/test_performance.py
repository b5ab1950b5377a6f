"""W_A variants and W_q (spec §3.4) against direct formulas and the paper's closed forms."""

import numpy as np
import pytest

from hiro.performance import (log_abs_det_gradient, normalise_w_a, performance_index, scale_vector, w_a_all,
                              w_a_dimension, w_q, w_q_gradient)
from hiro.assembly import assemble
from hiro.kinematics import so3_exp


@pytest.fixture(scope="module")
def knife():
    return assemble("knife")


def test_grasp_determinant_closed_form_and_rotation_invariance(knife):
    """det(D_toolᵀD_tool) = 27 det(Σ ‖p̃‖²I − p̃p̃ᵀ), invariant to R_tool (spec §3.3)."""
    D = knife.D_tool()
    pts = np.array([knife.tool.contact_base(c) for c in knife.contacts])
    pt = pts - pts.mean(0)
    I = sum((p @ p) * np.eye(3) - np.outer(p, p) for p in pt)
    assert np.linalg.det(D.T @ D) == pytest.approx(27 * np.linalg.det(I), rel=1e-9)
    T0 = knife.tool.pose_base()
    T1 = T0.copy(); T1[:3, :3] = so3_exp([0.4, -0.7, 0.2]) @ T0[:3, :3]
    knife.tool.set_pose_base(T1)
    assert np.linalg.det(knife.D_tool().T @ knife.D_tool()) == pytest.approx(np.linalg.det(D.T @ D), rel=1e-9)
    knife.tool.set_pose_base(T0)


def test_variants_match_their_definitions(knife):
    L = 0.11
    s = scale_vector(6, [], L)
    Dh = knife.D_tool() * s
    blocks = np.array([knife.hand.contact_jacobian(f) / L for f in knife.fingers])
    Jh = np.zeros((9, 9))
    for i in range(3):
        Jh[3 * i:3 * i + 3, 3 * i:3 * i + 3] = blocks[i]
    wa = {k: float(v[0]) for k, v in w_a_all(Dh[None], blocks[None]).items()}
    A = np.sqrt(np.linalg.det(Dh.T @ Dh))
    B = np.linalg.solve(Jh, Dh)
    Jt = np.linalg.solve(Dh.T @ Dh, Dh.T @ Jh)
    assert wa["A"] == pytest.approx(A, rel=1e-9)
    assert wa["B"] == pytest.approx(np.sqrt(np.linalg.det(B.T @ B)), rel=1e-9)
    assert wa["C"] * wa["B"] == pytest.approx(1.0, rel=1e-12)
    assert wa["D"] == pytest.approx(np.sqrt(np.linalg.det(Jt @ Jt.T)), rel=1e-7)
    assert wa["E"] == pytest.approx(A * abs(np.linalg.det(Jh)), rel=1e-9)


def test_w_q_is_near_zero_inside_and_large_at_the_limits():
    lo, hi = np.zeros(3), np.ones(3)
    assert w_q(np.full(3, 0.5), lo, hi, 15.0) == pytest.approx(-6 * np.exp(-7.5), rel=1e-12)
    assert w_q(np.array([0.0, 0.5, 0.5]), lo, hi, 15.0) < -1.0
    assert w_q(np.array([0.0, 0.5, 0.5]), lo, hi, 15.0) < w_q(np.array([0.05, 0.5, 0.5]), lo, hi, 15.0)


def test_e_vanishes_at_a_finger_singularity():
    Dh = np.random.default_rng(0).normal(size=(1, 9, 6))
    blocks = np.array([[np.eye(3), np.eye(3), np.diag([1.0, 1.0, 0.0])]])
    wa = w_a_all(Dh, blocks)
    assert wa["E"][0] == 0.0 and wa["C"][0] == 0.0 and np.isinf(wa["B"][0]) and wa["A"][0] > 0


def test_normalised_w_a_is_the_geometric_mean_of_the_singular_values_and_commensurate(knife):
    """W̄_A = W_A^(1/d) (d = 6 + 3n for E): the geometric mean of the singular values of D̂ and
    Ĵ_CF; for the knife it is O(0.1-1), the size of W_q near a limit, not 1e-3."""
    L = 0.11
    Dh = knife.D_tool() * scale_vector(6, [], L)
    blocks = np.array([knife.hand.contact_jacobian(f) / L for f in knife.fingers])
    E = float(w_a_all(Dh[None], blocks[None])["E"][0])
    d = w_a_dimension("E", 6, 3)
    assert d == 15
    sv = np.concatenate([np.linalg.svd(Dh, compute_uv=False)] + [np.linalg.svd(b, compute_uv=False) for b in blocks])
    assert float(normalise_w_a(E, d)) == pytest.approx(np.exp(np.mean(np.log(sv))), rel=1e-9)
    assert E < 1e-2 and 0.1 < float(normalise_w_a(E, d)) < 1.0
    # a joint 0.1 rad from its limit costs the same order as W̄_A
    wq_near = w_q(np.array([0.1, 0.5, 0.5]), np.zeros(3), np.ones(3), 15.0)
    assert 0.1 < abs(wq_near) / float(normalise_w_a(E, d)) < 1.0
    # monotone: same ranking as W_A for equal d; zero stays zero
    vals = np.array([1e-5, 3e-4, 2e-3, 0.0])
    assert np.array_equal(np.argsort(normalise_w_a(vals, d)), np.argsort(vals))
    assert float(normalise_w_a(0.0, d)) == 0.0
    assert float(performance_index(0.5, -0.1, 2.0, 3.0)) == pytest.approx(0.7)


def test_w_q_gradient_matches_finite_differences():
    rng = np.random.default_rng(3)
    lo, hi = -np.ones(3), np.ones(3) * 1.5
    q = rng.uniform(-0.8, 1.3, 3)
    g = w_q_gradient(q, lo, hi, 15.0)
    h = 1e-6
    fd = np.array([(w_q(q + h * e, lo, hi, 15.0) - w_q(q - h * e, lo, hi, 15.0)) / (2 * h) for e in np.eye(3)])
    assert np.allclose(g, fd, rtol=1e-6, atol=1e-8)


def test_log_det_gradient_of_a_finger_matches_finite_differences(knife):
    """∂ log|det(D_Fi J_Fi)|/∂q_i from ẑ × J against central differences through DART."""
    import dartpy as dart
    hand = knife.hand
    sk = knife.robot
    q0 = sk.getPositions().copy()
    W = dart.dynamics.Frame.World()
    for f in ("thumb", "index"):
        idx = hand.dof_lists[f]
        Jl = sk.getLinearJacobian(hand.seat[f], W)[:, idx]
        Ja = sk.getAngularJacobian(hand.seat[f], W)[:, idx]
        g = log_abs_det_gradient(Jl, Ja)
        fd = np.zeros(3)
        h = 1e-6
        for j in range(3):
            vals = []
            for s in (h, -h):
                q = q0.copy(); q[idx[j]] += s
                sk.setPositions(q)
                vals.append(np.log(abs(np.linalg.det(sk.getLinearJacobian(hand.seat[f], W)[:, idx]))))
            fd[j] = (vals[0] - vals[1]) / (2 * h)
        sk.setPositions(q0)
        assert np.allclose(g, fd, rtol=1e-5, atol=1e-6), (f, g, fd)
