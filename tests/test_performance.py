"""W_A variants and W_q (spec §3.4) against direct formulas and the paper's closed forms."""

import numpy as np
import pytest

from hiro.analyses.performance import scale_vector, w_a_all, w_q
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
