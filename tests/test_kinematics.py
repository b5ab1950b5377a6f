"""Closed-chain kinematics against finite differences of DART's forward kinematics (spec §3-4, §6.3)."""

import numpy as np
import pytest

from hiro.assembly import assemble
from hiro.kinematics import kabsch, min_norm_forces, skew, so3_exp, tool_forward_kinematics, tool_wrench

H = 1e-6


def rel_err(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-12)


@pytest.fixture(scope="module", params=["knife", "tweezers"])
def asm(request):
    return assemble(request.param)


def test_contact_jacobian_matches_finite_differences(asm):
    hand = asm.hand
    for f in asm.fingers:
        q0 = hand.get_q(f)
        J = hand.contact_jacobian(f)
        Jfd = np.zeros((3, 3))
        for j in range(3):
            dq = np.zeros(3); dq[j] = H
            hand.set_q(f, q0 + dq); p1 = hand.seat_base(f)
            hand.set_q(f, q0 - dq); p0 = hand.seat_base(f)
            Jfd[:, j] = (p1 - p0) / (2 * H)
        hand.set_q(f, q0)
        assert rel_err(J, Jfd) < 1e-6
        # D_Fi J_Fi (eq. 10-11) is the same map
        assert rel_err(hand.D_F(f) @ hand.finger_jacobian(f), J) < 1e-9


def test_finger_jacobian_matches_finite_differences(asm):
    hand = asm.hand
    f = asm.fingers[0]
    q0 = hand.get_q(f)
    J = hand.finger_jacobian(f)
    tip = hand.tip[f]

    def pose():
        T = tip.getWorldTransform()
        return hand.R_wb.T @ (T.translation() - hand.p_wb), hand.R_wb.T @ T.rotation()

    Jfd = np.zeros((6, 3))
    for j in range(3):
        dq = np.zeros(3); dq[j] = H
        hand.set_q(f, q0 + dq); p1, R1 = pose()
        hand.set_q(f, q0 - dq); p0, R0 = pose()
        W = (R1 - R0) / (2 * H) @ ((R1 + R0) / 2).T  # [ω×]
        Jfd[:3, j] = (p1 - p0) / (2 * H)
        Jfd[3:, j] = [W[2, 1], W[0, 2], W[1, 0]]
    hand.set_q(f, q0)
    assert rel_err(J, Jfd) < 1e-6


def test_D_tool_matches_finite_differences_and_the_paper_formulas(asm):
    tk = asm.tool
    T0, j0 = tk.pose_base(), tk.joint_positions()
    D = asm.D_tool()
    n = tk.n
    assert D.shape == (9, 6 if asm.tool_spec.name == "knife" else 7)
    Dfd = np.zeros_like(D)
    for k in range(n):
        v = np.zeros(n); v[k] = 1.0
        tk.set_pose_base(T0, j0); tk.move(v, H); c1 = np.concatenate([tk.contact_base(c) for c in asm.contacts])
        tk.set_pose_base(T0, j0); tk.move(v, -H); c0 = np.concatenate([tk.contact_base(c) for c in asm.contacts])
        Dfd[:, k] = (c1 - c0) / (2 * H)
    tk.set_pose_base(T0, j0)
    assert rel_err(D, Dfd) < 1e-6
    # eq. (8)/(21): [I, -[(R p)x]] (and a zero hinge column for contacts on the tool-frame link)
    origin = T0[:3, 3]
    for i, c in enumerate(asm.contacts):
        r = tk.contact_base(c) - origin
        assert np.allclose(D[3 * i:3 * i + 3, :3], np.eye(3), atol=1e-12)
        assert np.allclose(D[3 * i:3 * i + 3, 3:6], -skew(r), atol=1e-12)
        if n == 7:
            on_arm1 = asm.tool_spec.contact_parent[c] == "arm1"
            col = D[3 * i:3 * i + 3, 6]
            if on_arm1:  # eq. (20): bR_tool (e x R_e(θ) p_C1), hinge at the tool origin
                e = T0[:3, :3] @ np.array([0, 0, 1.0])
                assert np.allclose(col, np.cross(e, r), atol=1e-12)
            else:
                assert np.allclose(col, 0, atol=1e-15)


def test_closure_error_is_second_order(asm):
    """q̇ = J_CF⁻¹ D_tool v_tool keeps the contacts closed to O(h²) (spec §6.3)."""
    rng = np.random.default_rng(3)
    v = rng.normal(size=asm.tool.n) * np.r_[0.05, 0.05, 0.05, 0.5, 0.5, 0.5, [0.5] * (asm.tool.n - 6)]
    T0, j0 = asm.tool.pose_base(), asm.tool.joint_positions()
    q0 = {f: asm.hand.get_q(f) for f in asm.fingers}
    qdot = np.linalg.solve(asm.J_CF(), asm.D_tool() @ v)
    errs = []
    for h in (1e-2, 1e-3, 1e-4):
        asm.tool.set_pose_base(T0, j0)
        asm.tool.move(v, h)
        for i, f in enumerate(asm.fingers):
            asm.hand.set_q(f, q0[f] + h * qdot[3 * i:3 * i + 3])
        errs.append(max(np.linalg.norm(asm.hand.seat_base(f) - asm.tool.contact_base(c)) for f, c in asm.pairs))
    for f in asm.fingers:
        asm.hand.set_q(f, q0[f])
    asm.tool.set_pose_base(T0, j0)
    orders = [np.log10(errs[i] / errs[i + 1]) for i in range(2)]
    print(f"{asm.tool_spec.name}: closure mismatch {errs} -> order {orders}")
    assert all(1.8 < o < 2.2 for o in orders), (errs, orders)


def test_ranks_knife_6_tweezers_7():
    assert np.linalg.matrix_rank(assemble("knife").D_tool(), tol=1e-9) == 6
    assert np.linalg.matrix_rank(assemble("tweezers").D_tool(), tol=1e-9) == 7


def test_rigid_tool_with_two_fingers_loses_the_spin_about_the_sphere_line():
    asm = assemble("knife", {"thumb": "contact_1", "middle": "contact_3"})
    D = asm.D_tool()
    assert D.shape == (6, 6)
    s = np.linalg.svd(D, compute_uv=False)
    assert np.linalg.matrix_rank(D, tol=1e-9) == 5
    null = np.linalg.svd(D)[2][-1]
    c1, c3 = asm.tool.contact_base("contact_1"), asm.tool.contact_base("contact_3")
    axis = (c3 - c1) / np.linalg.norm(c3 - c1)
    w = null[3:]
    assert abs(abs(w @ axis) - np.linalg.norm(w)) < 1e-9, "lost motion is a pure rotation about the C1-C3 line"
    origin = asm.tool.pose_base()[:3, 3]
    # the line's points do not move: ṗ_tool + ω × (c1 − origin) = 0
    assert np.allclose(null[:3] + np.cross(w, c1 - origin), 0, atol=1e-9)
    assert s[-1] < 1e-12 * s[0] + 1e-12


def test_statics_equal_sum_of_forces_and_moments(asm):
    rng = np.random.default_rng(1)
    f = rng.normal(size=9)
    W = tool_wrench(asm.D_tool(), f)
    origin = asm.tool.pose_base()[:3, 3]
    F = sum(f[3 * i:3 * i + 3] for i in range(3))
    M = sum(np.cross(asm.tool.contact_base(c) - origin, f[3 * i:3 * i + 3]) for i, c in enumerate(asm.contacts))
    assert np.allclose(W[:3], F, atol=1e-12) and np.allclose(W[3:6], M, atol=1e-12)
    if asm.tool.n == 7:
        i1 = asm.contacts.index("contact_1")
        e = asm.tool.pose_base()[:3, :3] @ np.array([0, 0, 1.0])
        tau = np.cross(e, asm.tool.contact_base("contact_1") - origin) @ f[3 * i1:3 * i1 + 3]
        assert W[6] == pytest.approx(tau, abs=1e-12)
    # the minimum-norm distribution displays exactly the asked wrench
    Fd = rng.normal(size=asm.tool.n)
    assert np.allclose(tool_wrench(asm.D_tool(), min_norm_forces(asm.D_tool(), Fd)), Fd)


def test_tool_forward_kinematics_recovers_the_pose(asm):
    tk, hand = asm.tool, asm.hand
    T0, j0 = tk.pose_base(), tk.joint_positions()
    q0 = {f: hand.get_q(f) for f in asm.fingers}
    # move the tool, follow with the fingers (IK), then forget the tool pose and recover it
    from hiro.ik import solve_finger_ik
    T1 = T0.copy(); T1[:3, 3] += [0.003, -0.002, 0.004]; T1[:3, :3] = so3_exp([0.05, -0.03, 0.04]) @ T0[:3, :3]
    j1 = j0 + 0.05 if tk.k else None
    tk.set_pose_base(T1, j1)
    q1 = {f: solve_finger_ik(hand, f, tk.contact_base(c)).q for f, c in asm.pairs}
    tk.set_pose_base(T0, j0)
    res = tool_forward_kinematics(hand, tk, asm.pairs, q1)
    assert res.residual < 1e-9
    assert np.allclose(res.pose, T1, atol=1e-8)
    if tk.k:
        assert np.allclose(res.joints, j1, atol=1e-8)
    for f in asm.fingers:
        hand.set_q(f, q0[f])
    tk.set_pose_base(T0, j0)


def test_kabsch_is_exact_on_a_rigid_motion():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(4, 3))
    R = so3_exp([0.3, -0.2, 1.1]); t = np.array([0.1, 0.2, -0.3])
    T = kabsch(P, P @ R.T + t)
    assert np.allclose(T[:3, :3], R) and np.allclose(T[:3, 3], t)


def _triangle_tool(tmp_path, scale):
    """A rigid tool with spheres on a 50 mm × 40 mm isosceles triangle (× scale), origin at the centroid."""
    P = np.array([[0, 0, 0], [0.05, 0, 0], [0.025, 0.04, 0]]) * scale
    P -= P.mean(0)
    links = "".join(
        f'<link name="contact_{i+1}"><inertial><mass value="0.001"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial></link>'
        f'<joint name="c{i+1}" type="fixed"><parent link="tri"/><child link="contact_{i+1}"/><origin xyz="{p[0]} {p[1]} {p[2]}"/></joint>'
        for i, p in enumerate(P))
    f = tmp_path / f"tri{scale}.urdf"
    f.write_text(f'<robot name="tri"><link name="tri"><inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link>{links}</robot>')
    f.with_suffix(".toml").write_text("[pose]\nposition = [0.1, 0.0, 0.07]\nrpy_deg = [10, 20, 30]\n")
    return f


def test_triangle_sigma_min_and_size_cubed_scaling(tmp_path):
    """Spec §6.3: a 50 × 40 mm triangle has σ_min(D_tool) ≈ 0.033 m (≈ 31 N of fingertip force per
    N·m of tool moment), and sqrt(det(D_toolᵀD_tool)) scales as size³."""
    from hiro.assembly import load_robot
    from hiro.kinematics import Hand, ToolKinematics
    from hiro.tooldesc import load_tool
    hand = Hand(load_robot())
    vals = {}
    for scale in (1.0, 2.0):
        spec = load_tool(_triangle_tool(tmp_path, scale))
        tk = ToolKinematics(spec.skeleton(), spec.contacts, hand)
        tk.set_pose_base(spec.pose)
        D = tk.D_tool(spec.contacts)
        vals[scale] = (np.linalg.svd(D, compute_uv=False)[-1], np.sqrt(np.linalg.det(D.T @ D)))
    assert vals[1.0][0] == pytest.approx(0.033, abs=0.0005)
    assert 1.0 / vals[1.0][0] == pytest.approx(31, abs=0.6)
    assert vals[2.0][1] / vals[1.0][1] == pytest.approx(8.0, rel=1e-9)
