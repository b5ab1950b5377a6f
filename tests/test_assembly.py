"""Assembly: IK, loop closures, the assembled world simulates; bad input is one line, exit 2."""

import json

import numpy as np
import pytest

from hiro.assembly import assemble
from hiro.errors import HiroInputError, UnknownFingerError, UnreachableError


@pytest.mark.parametrize("tool", ["knife", "tweezers"])
def test_ten_seconds_passive_simulation_keeps_the_loops_closed(tool):
    """Gravity on, only joint damping (no control): 10 s at 1 kHz, no NaN, loop error < 0.1 mm."""
    asm = assemble(tool)
    assert asm.loop_error() < 1e-9
    start = asm.tool_skel.getRootBodyNode().getWorldTransform().translation().copy()
    worst = 0.0
    for _ in range(1000):
        asm.step(10)
        q = asm.robot.getPositions()
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(asm.tool_skel.getPositions()))
        worst = max(worst, asm.loop_error())
    print(f"{tool}: max loop-closure error over 10 s = {worst * 1000:.4f} mm")
    assert worst < 1e-4
    # the tool did move (the unactuated arm sags under gravity): the loops were really loaded
    moved = np.linalg.norm(asm.tool_skel.getRootBodyNode().getWorldTransform().translation() - start)
    assert moved > 0.05
    forces = asm.sensor_forces()
    held = sum(np.linalg.norm(forces[f"{f}_sensor"]) for f in asm.fingers)
    free = sum(np.linalg.norm(forces[f"{f}_sensor"]) for f in ("ring", "little"))
    assert held > 0.05 > free * 10


def test_static_hold_sensor_forces_carry_the_tool_weight():
    """Arm and fingers locked: the fingertip sensors together carry the tool's weight."""
    import dartpy as dart
    asm = assemble("knife")
    for i in range(asm.robot.getNumJoints()):
        j = asm.robot.getJoint(i)
        if j.getNumDofs():
            j.setActuatorType(dart.dynamics.ActuatorType.LOCKED)
    asm.step(300)
    total = np.zeros(3)
    for f in asm.fingers:
        R = asm.hand.sensor[f].getWorldTransform().rotation()
        total += R @ asm.sensor_forces()[f"{f}_sensor"]
    weight = asm.tool_skel.getMass() * 9.81
    assert total[2] == pytest.approx(weight, rel=0.02)
    assert np.linalg.norm(total[:2]) < 0.02 * weight


def test_unused_fingers_are_held_straight():
    asm = assemble("knife", ["thumb", "index", "middle"])
    asm.step(500)
    for f in ("ring", "little"):
        assert np.allclose(asm.hand.get_q(f), 0.0, atol=1e-9)


def test_unknown_finger_and_contact():
    with pytest.raises(UnknownFingerError, match="pinky"):
        assemble("knife", ["thumb", "pinky"])
    with pytest.raises(HiroInputError, match="contact_9"):
        assemble("knife", {"thumb": "contact_9"})


def test_unreachable_contact_names_contact_finger_and_distance():
    T = np.eye(4)
    T[:3, 3] = [0.5, 0.0, 0.3]
    with pytest.raises(UnreachableError) as ei:
        assemble("knife", pose=T)
    e = ei.value
    assert e.contact == "contact_1" and e.finger == "thumb" and e.distance > 0.2
    assert "mm away" in str(e)


def test_model_command_json(hiro_cli):
    r = hiro_cli("model", "tweezers", "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["D_tool_shape"] == [9, 7] and s["rank_D_tool"] == 7 and s["J_CF_shape"] == [9, 9]
    assert {c["finger"] for c in s["contacts"]} == {"thumb", "index", "middle"}
    assert s["loop_closure_error_m"] < 1e-9
    hiro = next(sk for sk in s["skeletons"] if sk["name"] == "hiro3")
    assert hiro["dofs"] == 21
    assert sum(j["locked"] for j in hiro["joints"] if j["dofs"] == 1) == 6  # ring and little


BAD_TOOLS = {
    "not_xml.urdf": ("<robot name='x'><link name='a'>", None, "not well-formed XML"),
    "no_contacts.urdf": ("<robot name='x'><link name='a'/></robot>", "[pose]\nposition=[0.1,0,0.07]\n", "at least two contact spheres"),
    "bad_parent.urdf": ("<robot name='x'><link name='a'/><link name='contact_1'/><joint name='j' type='fixed'>"
                        "<parent link='zz'/><child link='contact_1'/></joint></robot>", "[pose]\n", "parent link 'zz'"),
}


@pytest.mark.parametrize("fname", sorted(BAD_TOOLS))
def test_malformed_tool_is_one_line_exit_2(tmp_path, hiro_cli, fname):
    urdf_text, toml_text, msg = BAD_TOOLS[fname]
    urdf = tmp_path / fname
    urdf.write_text(urdf_text)
    if toml_text is not None:
        urdf.with_suffix(".toml").write_text(toml_text)
    before = urdf.read_bytes()
    r = hiro_cli("model", urdf)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert fname in r.stderr and msg in r.stderr
    assert urdf.read_bytes() == before


def _set_pose_position(toml: str, new: str) -> str:
    """Replace the [pose] position line of a sidecar."""
    import re
    return re.sub(r"(?m)^position = \[[^\]]*\]", f"position = {new}", toml, count=1)


def _knife_copy(tmp_path, toml_edit):
    from hiro.tooldesc import tools_dir
    urdf = tmp_path / "myknife.urdf"
    urdf.write_text((tools_dir() / "knife.urdf").read_text())
    toml = (tools_dir() / "knife.toml").read_text()
    urdf.with_suffix(".toml").write_text(toml_edit(toml))
    return urdf


@pytest.mark.parametrize("edit,msg", [
    (lambda t: t.replace("[pose]", "[posture]"), "unknown key 'posture'; did you mean 'pose'"),
    (lambda t: _set_pose_position(t, "[0.130, 0.015]"), "position must be 3"),
    (lambda t: t + "\n[joints.hinge]\nstiffness = 1.0\n", "does not have"),
    (lambda t: t.replace("cone_deg = 5.0", "cone_deg = -3"), "cone_deg must be >= 0"),
    (lambda t: t + "\n[[[", "not valid TOML"),
])
def test_malformed_sidecar_is_one_line_exit_2(tmp_path, hiro_cli, edit, msg):
    urdf = _knife_copy(tmp_path, edit)
    r = hiro_cli("model", urdf)
    assert r.returncode == 2, r.stdout
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "myknife.toml" in r.stderr and msg in r.stderr


def test_missing_sidecar_and_unknown_finger_and_unreachable_pose_exit_2(tmp_path, hiro_cli):
    urdf = _knife_copy(tmp_path, lambda t: t)
    urdf.with_suffix(".toml").unlink()
    r = hiro_cli("model", urdf)
    assert r.returncode == 2 and "missing TOML sidecar" in r.stderr
    r = hiro_cli("model", "knife", "--fingers", "thumb,pinky")
    assert r.returncode == 2 and "unknown finger 'pinky'" in r.stderr and "Traceback" not in r.stderr
    far = _knife_copy(tmp_path, lambda t: _set_pose_position(t, "[0.6, 0.0, 0.3]"))
    r = hiro_cli("model", far)
    assert r.returncode == 2 and "unreachable by the thumb" in r.stderr and "mm away" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
