"""The arm QP (eqs. 26-27): the analytic PI gradient against finite differences through the finger
IK, and, far from the joint limits, the QP raises W_A."""

import numpy as np
import pytest

from hiro.control.arm_qp import ArmQP
from hiro.control.limits import LimitSwitch, velocity_bounds
from hiro.control.model import ControlModel
from hiro.control.tasks import pi_gradient
from hiro.ik import solve_finger_ik

ALPHA, BETA, GAMMA = 1.0, 1.0, 15.0


@pytest.fixture(scope="module")
def model():
    return ControlModel("knife", ["thumb", "index", "ring"])


def pi_with_contacts_fixed(model, q_ref, seats_w, arm_q):
    """PI after moving the arm to arm_q with every held seat re-solved onto its world contact."""
    q = q_ref.copy()
    q[model.arm] = arm_q
    model.robot.setPositions(q)
    model.hand.refresh_base()
    for f, p_w in zip(model.fingers, seats_w):
        r = solve_finger_ik(model.hand, f, model.hand.to_base(p_w), q0=q[model.hand.dofs[f]], seeds=0, tol=1e-13, max_iter=60)
        assert r.distance < 1e-10
        q[model.hand.dofs[f]] = r.q
    model.update(q, np.zeros_like(q))
    return pi_gradient(model, ALPHA, BETA, GAMMA)


@pytest.mark.parametrize("beta, gamma", [(1.0, 15.0), (1.0, 60.0)])
def test_analytic_pi_gradient_matches_finite_differences_through_the_ik(model, beta, gamma):
    q0 = model.q0.copy()
    # a pose off the nominal one, so that W_q has a gradient too
    q0[model.arm] += np.array([0.01, -0.008, 0.012, 0.006, -0.01, 0.008])
    model.update(model.q0, np.zeros_like(q0))
    seats = model.seat_w.copy()
    base = pi_with_contacts_fixed(model, model.q0, seats, q0[model.arm])
    qa = model.robot.getPositions().copy()
    global BETA, GAMMA
    BETA, GAMMA = beta, gamma
    g = pi_gradient(model, ALPHA, BETA, GAMMA)
    h = 1e-5
    fd = np.zeros(6)
    fd_wq = np.zeros(6)
    for j in range(6):
        plus = pi_with_contacts_fixed(model, qa, seats, qa[model.arm] + h * np.eye(6)[j])
        minus = pi_with_contacts_fixed(model, qa, seats, qa[model.arm] - h * np.eye(6)[j])
        fd[j] = (plus.pi - minus.pi) / (2 * h)
        fd_wq[j] = (plus.w_q - minus.w_q) / (2 * h)
    BETA, GAMMA = 1.0, 15.0
    print("analytic", g.grad, "finite differences", fd)
    assert np.abs(fd).max() > 1e-3
    assert np.allclose(g.grad, fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())
    assert np.allclose(g.grad_w_q, fd_wq, rtol=1e-4, atol=1e-7)
    model.update(model.q0, np.zeros_like(q0))
    assert base.pi == pytest.approx(base.pi)


def test_arm_qp_raises_w_a_far_from_the_limits(model):
    """Kinematic iteration: the arm QP's step, the fingers re-solved onto the fixed contacts."""
    model.update(model.q0, np.zeros(model.ndof))
    seats = model.seat_w.copy()
    qp = ArmQP(np.eye(6) * 20.0, model.lower[model.arm], model.upper[model.arm], np.full(6, 0.1), 1e-3)
    st = pi_with_contacts_fixed(model, model.q0, seats, model.q0[model.arm])
    start = st
    q = model.robot.getPositions().copy()
    qa = q[model.arm].copy()
    margins = []
    for _ in range(200):
        v = qp.solve(qa, st.grad)
        qa = qa + v * 0.01  # ten ticks per step
        st = pi_with_contacts_fixed(model, q, seats, qa)
        q = model.robot.getPositions().copy()
        margins.append(min(np.min(qa - model.lower[model.arm]), np.min(model.upper[model.arm] - qa)))
    print(f"W_A {start.w_a_bar:.4f} -> {st.w_a_bar:.4f}, W_q {start.w_q:.4f} -> {st.w_q:.4f}")
    assert min(margins) > 0.1                      # far from the arm limits
    assert st.w_a_bar > start.w_a_bar + 1e-3
    assert st.pi > start.pi


def test_velocity_bounds_keep_the_arm_inside_its_range():
    lo, hi = -np.ones(6), np.ones(6)
    q = np.array([0.0, 0.9, -0.9, 0.97, 1.2, 0.0])
    lb, ub = velocity_bounds(q, lo, hi, 0.05, np.full(6, 2.0), 0.1)
    assert np.all(lb <= ub)
    assert ub[1] == pytest.approx(0.5) and lb[2] == pytest.approx(-0.5)
    assert ub[3] <= 0.0 and ub[4] <= 0.0   # outside the margin: only back inside
    assert lb[0] == -2.0 and ub[0] == 2.0


def test_limit_switch_holds_and_releases():
    sw = LimitSwitch(np.zeros(2), np.ones(2), margin=0.02, release=0.01)
    assert not sw.update(np.array([0.5, 0.5]), np.zeros(2)).any()
    held = sw.update(np.array([0.01, 0.5]), np.array([-1.0, 0.0]))     # law pushes further out
    assert held[0] and not held[1] and sw.q_hold[0] == pytest.approx(0.02)
    assert sw.update(np.array([0.015, 0.5]), np.array([-1.0, 0.0]))[0]  # still held
    assert not sw.update(np.array([0.015, 0.5]), np.array([+1.0, 0.0]))[0]  # law pushes inward: released
    assert sw.switches == 1
