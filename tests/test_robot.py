"""The parameter file, the generated URDF, and the adjustable joint dynamics."""

import numpy as np
import pytest

from hiro.errors import HiroInputError
from hiro.model import get_armature, load_skeleton, set_armature, set_damping
from hiro.params import load_params, placeholders, value
from hiro.robot import ALL_JOINTS, hiro_urdf_path, urdf_text


def test_shipped_urdf_is_generated_from_the_parameter_file():
    assert hiro_urdf_path().read_text() == urdf_text(), "run `python -m hiro.robot` to regenerate hiro3.urdf"


def test_every_geometric_number_is_flagged_placeholder():
    P = load_params()
    ph = placeholders(P)
    for key in ("finger.l0", "finger.l1", "finger.l2", "arm.upper_arm", "finger.lower_deg", "arm.lower_deg"):
        assert key in ph
    assert P["experiment.max_displayable_stiffness"].source == "seed"
    assert P["meta.active_dof"].value == 21


def test_hiro_structure_21_dof_and_frames():
    sk = load_skeleton(hiro_urdf_path())
    assert sk.getNumDofs() == 21
    assert sorted(sk.getDof(i).getName() for i in range(21)) == sorted(ALL_JOINTS)
    for f in ("thumb", "index", "middle", "ring", "little"):
        assert sk.getBodyNode(f"{f}_sensor") is not None and sk.getBodyNode(f"{f}_seat") is not None
        seat = sk.getBodyNode(f"{f}_seat").getTransform(sk.getBodyNode(f"{f}_l3")).translation()
        assert np.allclose(seat, [value(load_params(), "finger.l2"), 0, 0])
    lo = sk.getDof("thumb_j1").getPositionLowerLimit()
    hi = sk.getDof("thumb_j1").getPositionUpperLimit()
    assert np.isclose(np.degrees(lo), -30) and np.isclose(np.degrees(hi), 60)


def test_armature_adds_exactly_to_the_mass_matrix_diagonal():
    sk = load_skeleton(hiro_urdf_path())
    P = load_params()
    expected = value(P, "finger.rotor_inertia") * value(P, "finger.gear_ratio")[2] ** 2
    assert get_armature(sk, "index_j3") == pytest.approx(expected, rel=1e-6)
    i = sk.getDof("index_j3").getIndexInSkeleton()
    M0 = sk.getMassMatrix()[i, i]
    set_armature(sk, "index_j3", expected + 5e-4)
    assert sk.getMassMatrix()[i, i] - M0 == pytest.approx(5e-4, rel=1e-6)
    set_damping(sk, "index_j3", 0.3)
    assert sk.getJoint("index_j3").getDampingCoefficient(0) == 0.3


def test_armature_on_a_model_without_rotor_bodies(tmp_path):
    urdf = tmp_path / "pend.urdf"
    urdf.write_text("""<robot name="p"><link name="base"/><link name="arm"><inertial><origin xyz="0 0 -0.1"/>
    <mass value="0.5"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
    <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="10"/></joint></robot>""")
    sk = load_skeleton(urdf)
    M0 = sk.getMassMatrix()[0, 0]
    assert M0 == pytest.approx(1e-4 + 0.5 * 0.01)
    set_armature(sk, "j", 2e-3)
    assert sk.getMassMatrix()[0, 0] - M0 == pytest.approx(2e-3, rel=1e-6)
    assert get_armature(sk, "j") == pytest.approx(2e-3, rel=1e-6)
    with pytest.raises(HiroInputError, match="no joint 'nope'"):
        set_armature(sk, "nope", 1e-3)


def _segment_distance(p, a, b):
    """Distance of point p from the segment a-b, and the parameter of the nearest point."""
    d = b - a
    s = 0.0 if d @ d < 1e-18 else float(np.clip((p - a) @ d / (d @ d), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * d))), s


def test_arm_links_lie_between_their_joint_and_the_next():
    """Each arm link's centre of mass and visual lie on the segment from its joint to the next joint
    (the hand base after arm_l6), at a nominal, non-straight pose; the visuals chain end to end."""
    import dartpy as dart

    sk = load_skeleton(hiro_urdf_path())
    P = load_params()
    for j, q in zip(("arm_j1", "arm_j2", "arm_j3", "arm_j4", "arm_j5", "arm_j6"),
                    np.radians(value(P, "arm.nominal_deg"))):
        sk.getDof(j).setPosition(float(q))
    origins = [sk.getJoint(f"arm_j{i}").getChildBodyNode().getTransform().multiply(
        sk.getJoint(f"arm_j{i}").getTransformFromChildBodyNode()).translation() for i in range(1, 7)]
    origins.append(sk.getBodyNode("hand_base").getTransform().translation())
    lengths = {2: value(P, "arm.upper_arm"), 3: value(P, "arm.forearm"), 6: value(P, "arm.wrist_to_hand")}
    ends = []
    for i in range(1, 7):
        body = sk.getBodyNode(f"arm_l{i}")
        a, b = origins[i - 1], origins[i]
        assert np.linalg.norm(b - a) == pytest.approx(lengths.get(i, 0.0), abs=1e-9)
        dist, s = _segment_distance(body.getCOM(), a, b)
        assert dist < 1e-9, f"arm_l{i}: centre of mass {dist * 1e3:.1f} mm off its segment"
        if lengths.get(i, 0.0) > 0:
            assert s == pytest.approx(0.5, abs=1e-6)
        for k in range(body.getNumShapeNodes()):
            node = body.getShapeNode(k)
            shape = node.getShape()
            if not isinstance(shape, dart.dynamics.CylinderShape):
                continue
            T = node.getWorldTransform()
            axis = T.rotation() @ np.array([0.0, 0.0, 1.0])
            c = T.translation()
            h = shape.getHeight()
            p0, p1 = c - axis * h / 2, c + axis * h / 2
            assert h == pytest.approx(np.linalg.norm(b - a), abs=1e-9), f"arm_l{i}: visual length"
            assert min(np.linalg.norm(p0 - a) + np.linalg.norm(p1 - b),
                       np.linalg.norm(p1 - a) + np.linalg.norm(p0 - b)) < 1e-9, f"arm_l{i}: visual off its segment"
            ends.append((p0, p1))
    assert len(ends) == 3, "upper arm, forearm and wrist each have one cylinder"
    # connected: each cylinder touches the next one's end
    for (a0, a1), (b0, b1) in zip(ends, ends[1:]):
        assert min(np.linalg.norm(x - y) for x in (a0, a1) for y in (b0, b1)) < 1e-9


def test_arm_base_box_sits_under_the_shoulder():
    """The arm's base box is drawn at the shoulder (arm_j1), not at the world origin 0.43 m away."""
    sk = load_skeleton(hiro_urdf_path())
    base = sk.getBodyNode("arm_base")
    j1 = sk.getJoint("arm_j1").getTransformFromParentBodyNode().translation()
    boxes = [base.getShapeNode(k).getWorldTransform().translation() for k in range(base.getNumShapeNodes())]
    assert boxes, "arm_base has a visual"
    assert min(np.linalg.norm(c - j1) for c in boxes) < 0.05
