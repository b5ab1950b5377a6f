"""hiro.viewer without a browser: the scene comes from DART, the overlays' numbers, the server is
always cleaned up, bad input gives one line and exit code 2. (Rendering: test_viewer_browser.py.)"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hiro.model import load_skeleton
from hiro.viewer import MeshcatServer, Scene, inspect_assembly, load_log, log_animation
from hiro.viewer.arrows import ArrowStyle, arrow_matrices
from hiro.viewer.ellipsoid import manipulability_ellipsoid
from hiro.viewer.playback import LogModelMismatchError, frame_times
from hiro.viewer.scene import count_bodies

DATA = Path(__file__).parent / "data" / "viewer"
PROBE = DATA / "probe_tool.urdf"


def run_hiro(*args, timeout=120):
    exe = Path(sys.executable).with_name("hiro")
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def asm():
    from hiro.assembly import assemble

    a = assemble("knife")
    a.step(50)
    return a


@pytest.fixture(scope="module")
def passive_csv(tmp_path_factory):
    from hiro.analyses.bench_view import passive_log

    return passive_log(tmp_path_factory.mktemp("log") / "passive.csv", 0.5)


# ------------------------------------------------------------------ scene from the DART model

def test_scene_has_one_group_per_visual_body_with_dart_transforms():
    """Every shape type of the fixture (box, cylinder, sphere, STL mesh) is drawn, placed as DART
    places it; the cylinder's meshcat +y axis lies along DART's cylinder axis (here the tool x)."""
    sk = load_skeleton(PROBE, floating=True)
    scene = Scene(sk)
    assert scene.skipped == []
    assert sorted(b.name for b in scene.bodies) == ["contact_1", "contact_2", "contact_3", "probe", "shaft", "tip"]
    assert len(scene.bodies) == count_bodies(sk) == 6
    shaft = scene.body("probe", "shaft")
    T = shaft.world_transform() @ shaft.shapes[0].T_body_geom
    np.testing.assert_allclose(np.abs(T[:3, 1]), [1, 0, 0], atol=1e-6)  # cylinder axis (y) -> tool x
    np.testing.assert_allclose(T[:3, 3], [0.06, 0, 0], atol=1e-6)       # shape centre 3 cm along the shaft
    tip = scene.body("probe", "tip")
    assert type(tip.shapes[0].geometry).__name__ == "MeshGeometry"
    np.testing.assert_allclose(np.diag(tip.shapes[0].T_body_geom)[:3], [0.01] * 3)  # the URDF mesh scale
    np.testing.assert_allclose(tip.world_transform()[:3, 3], [0.09, 0, 0], atol=1e-9)


def test_hiro_scene_counts_every_visual_link_and_no_massless_rotor(asm):
    scene = Scene(asm.world)
    robot = [b for b in scene.bodies if b.skeleton == asm.robot.getName()]
    tool = [b for b in scene.bodies if b.skeleton == asm.tool_skel.getName()]
    assert len(robot) == count_bodies(asm.robot) and len(tool) == count_bodies(asm.tool_skel)
    names = {b.name for b in robot}
    assert {"arm_base", "hand_base", "thumb_l3", "little_seat", "index_sensor"} <= names
    assert not any(n.endswith("_rotor") for n in names)  # rotor links have no visual
    assert {"contact_1", "contact_2", "contact_3"} <= {b.name for b in tool}


def test_highlight_and_grey_follow_the_assignment(asm):
    from hiro.viewer import colors
    from hiro.viewer.inspection import finger_style

    scene = Scene(asm.world, style=finger_style(asm.assignment))
    col = {b.name: b.shapes[0] for b in scene.bodies}
    for f in ("thumb", "index", "middle"):
        assert all(col[f"{f}_{l}"].color == colors.CONNECTED for l in ("l1", "l2", "l3"))
    for f in ("ring", "little"):
        assert all(col[f"{f}_{l}"].color == colors.UNUSED and col[f"{f}_{l}"].opacity < 1
                   for l in ("l1", "l2", "l3", "sensor", "seat"))
    assert col["contact_1"].color == colors.CONNECTED
    assert col["arm_base"].color not in (colors.CONNECTED, colors.UNUSED)


# ------------------------------------------------------------------ overlays

def test_arrow_spans_its_vector():
    style = ArrowStyle(0xFF00FF)
    o, v, scale = np.array([0.1, 0.2, 0.3]), np.array([1.0, -2.0, 2.0]), 0.01  # |v| = 3 N -> 3 cm
    M = arrow_matrices(o, v, scale, style)
    tip_local = np.array([0, 0.5, 0, 1.0])  # top of the unit cone
    tip = M[""] @ M["head"] @ tip_local
    np.testing.assert_allclose(tip[:3], o + v * scale, atol=1e-12)
    base = M[""] @ M["shaft"] @ np.array([0, -0.5, 0, 1.0])
    np.testing.assert_allclose(base[:3], o, atol=1e-12)
    down = arrow_matrices(o, [0, -1.0, 0], 1.0, style)  # the antiparallel case of the rotation
    np.testing.assert_allclose((down[""] @ down["head"] @ tip_local)[:3], o + [0, -1, 0], atol=1e-12)
    zero = arrow_matrices(o, [0.0, 0.0, 0.0], 1.0, style)  # a zero force leaves no visible disc
    for part in ("shaft", "head"):
        assert np.abs(zero[part][:3, :3]).max() < 1e-8


def test_unavailable_reason_names_the_missing_browser(monkeypatch):
    from hiro.viewer import browser

    monkeypatch.setattr(browser, "CHROMIUM", "/nonexistent/chromium")
    monkeypatch.setattr(browser.shutil, "which", lambda name: None)
    reason = browser.unavailable_reason()
    assert reason and "chromium" in reason and "make browser" in reason


def test_inspection_wrench_is_D_tool_transpose_f_C(asm):
    """Arrows: one per connected finger at its sphere centre, plus the tool force and moment;
    the force arrow is F_tool = D_toolᵀ f_C rotated to the world."""
    from hiro.kinematics import min_norm_forces

    F_des = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    f_C = min_norm_forces(asm.D_tool(), F_des)
    ins = inspect_assembly(asm, f_C=f_C)
    paths = [a.path for a in ins.arrows]
    assert paths == ["forces/thumb_sensor", "forces/index_sensor", "forces/middle_sensor", "wrench/force", "wrench/moment"]
    R_wb = asm.hand.R_wb
    np.testing.assert_allclose(ins.arrows[3].vector, R_wb @ F_des[:3], atol=1e-9)
    np.testing.assert_allclose(ins.arrows[0].origin, asm.hand.seat_world("thumb"), atol=1e-12)
    np.testing.assert_allclose(sum(a.vector for a in ins.arrows[:3]), R_wb @ F_des[:3], atol=1e-9)


def test_sensor_forces_and_f_C_give_the_same_arrows(asm):
    forces = asm.sensor_forces()
    a = inspect_assembly(asm, forces)
    from hiro.viewer.inspection import contact_forces_base

    b = inspect_assembly(asm, f_C=contact_forces_base(asm, forces))
    for x, y in zip(a.arrows, b.arrows):
        np.testing.assert_allclose(x.vector, y.vector, atol=1e-12)


@pytest.mark.parametrize("tool", ["knife", "tweezers"])
def test_hold_forces_carry_the_tool_weight(tool):
    """--forces hold: D_toolᵀ f_C equals the gravity wrench, the finger forces add up to the
    tool's weight (upwards), and the moment about the tool origin is r_com × (−m g)."""
    from hiro.assembly import assemble
    from hiro.viewer.inspection import gravity_wrench, hold_forces

    a = assemble(tool)
    skel = a.tool_skel
    m = sum(skel.getBodyNode(i).getMass() for i in range(skel.getNumBodyNodes()))
    com = sum(skel.getBodyNode(i).getMass() * np.asarray(skel.getBodyNode(i).getCOM())
              for i in range(skel.getNumBodyNodes())) / m
    W = gravity_wrench(a)
    f = hold_forces(a)
    R = a.hand.R_wb
    np.testing.assert_allclose(a.D_tool().T @ f, W, atol=1e-9)
    np.testing.assert_allclose(R @ f.reshape(-1, 3).sum(0), [0, 0, m * 9.81], atol=1e-6)
    r = com - skel.getRootBodyNode().getWorldTransform().translation()
    np.testing.assert_allclose(R @ W[3:6], np.cross(r, [0, 0, m * 9.81]), atol=1e-6)


def test_show_connection_writes_the_chosen_set(tmp_path):
    from hiro.viewer import show_connection

    out = show_connection("knife", {"thumb": "contact_1", "index": "contact_2", "middle": "contact_3"},
                          html=tmp_path / "c.html")
    assert out == tmp_path / "c.html" and out.stat().st_size > 100_000
    text = out.read_text()
    assert "new MeshCat.Viewer" in text and "http://" not in text.split("<script>", 2)[-1][:200]


def test_manipulability_ellipsoid_matches_sampled_joint_speeds(asm):
    """Every reachable ṗ_tool from ‖q̇‖ = 1 lies inside the ellipsoid, and the extreme ones touch it."""
    D, J = asm.D_tool(), asm.J_CF()
    radii, R = manipulability_ellipsoid(D, J)
    assert np.all(radii > 0) and np.linalg.det(R) == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    v = rng.normal(size=(4000, D.shape[1]))
    qd = np.linalg.solve(J, D @ v.T).T
    qd /= np.linalg.norm(qd, axis=1, keepdims=True)  # closure-consistent joint speeds, unit norm
    p = (np.linalg.pinv(D) @ J @ qd.T).T[:, :3]
    r = np.sqrt(np.sum(((p @ R) / radii) ** 2, axis=1))
    assert r.max() <= 1 + 1e-9 and r.max() > 0.5
    # each semi-axis end is reached by a closure-consistent unit joint speed
    A = D.T @ np.linalg.solve(J @ J.T, D)
    Ainv = np.linalg.inv(A)
    for i in range(3):
        e = np.zeros(D.shape[1])
        e[:3] = R[:, i]
        v = Ainv @ e / np.sqrt(e @ Ainv @ e)
        qd = np.linalg.solve(J, D @ v)
        assert np.linalg.norm(qd) == pytest.approx(1.0, rel=1e-9)
        np.testing.assert_allclose(v[:3], R[:, i] * radii[i], atol=1e-9)


def test_frame_times_thin_to_display_rate():
    t = np.arange(5001) * 1e-3
    ft = frame_times(t, 30.0)
    assert len(ft) == 151 and ft[0] == 0.0 and ft[-1] == pytest.approx(5.0)


# ------------------------------------------------------------------ playback on a passive simulation

def test_playback_tracks_follow_the_logged_joints_and_the_closed_loop(passive_csv):
    """The log of a passive simulation (write_log) plays back: one position/quaternion track per
    drawn body, the tool pose found through the loop closures matches the logged fingers."""
    log, model = load_log(passive_csv)
    assert model.asm is not None and model.asm.tool_skel.getName() == "knife"
    pb = log_animation(log, model, fps=30.0)
    assert pb.info["frames"] == 16 and pb.info["samples"] == 501
    assert pb.info["tool pose from loop closure, max residual [m]"] < 1e-4
    assert len(pb.animation.clips) == len(pb.scene.bodies) + 3 * len(pb.arrows)
    assert len(pb.arrows) == 5 + 2  # five sensors logged + tool force + tool moment
    # the last frame: set DART to the log's last sample and compare a fingertip's track
    sk = model.asm.robot
    for j, y in log.q.items():
        sk.getDof(j).setPosition(float(y[-1]))
    tip = sk.getBodyNode("index_l3").getWorldTransform().translation()
    np.testing.assert_allclose(pb.track("hiro/hiro3/index_l3")[-1], tip, atol=1e-9)
    knife = pb.track("hiro/knife/knife")
    assert np.linalg.norm(np.subtract(knife[-1], knife[0])) > 0.01  # the tool sagged with the arm


def test_playback_of_hiro_alone_keeps_the_model_colours(tmp_path):
    """A log of HIRO alone (no tool, no finger connected): nothing is greyed or highlighted, and
    the logged joint moves its finger."""
    from hiro.logfile import Log, write_log
    from hiro.viewer import colors

    t = np.linspace(0, 1, 101)
    csv = write_log(tmp_path / "alone.csv", Log(t=t, q={"index_j2": 0.8 * t}, sidecar={"model": "hiro3"}))
    log, model = load_log(csv)
    pb = log_animation(log, model)
    assert not any(s.color in (colors.UNUSED, colors.CONNECTED) for b in pb.scene.bodies for s in b.shapes)
    assert pb.arrows == {} and pb.info["frames"] == 31
    pos = pb.track("hiro/hiro3/index_l3")
    still = pb.track("hiro/hiro3/ring_l3")
    assert np.linalg.norm(np.subtract(pos[-1], pos[0])) > 0.005
    assert np.linalg.norm(np.subtract(still[-1], still[0])) < 1e-12


# ------------------------------------------------------------------ the server is always cleaned up

def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:
        return f.read().split()[2] != "Z"


def test_server_is_killed_on_exception():
    with pytest.raises(RuntimeError):
        with MeshcatServer() as server:
            pid = server.proc.pid
            assert _alive(pid)
            raise RuntimeError("boom")
    assert not _alive(pid)


def test_publish_kills_the_server_when_drawing_fails():
    from hiro.viewer.publish import publish

    pids = []

    def draw(vis):
        pids.append(vis.window.server_proc.pid)
        raise ValueError("bad scene")

    with pytest.raises(ValueError):
        publish(draw, block=False)
    assert pids and not _alive(pids[0])


def test_server_dies_with_a_killed_parent(tmp_path):
    """Even `kill -9` of the viewer process takes the meshcat server with it (PDEATHSIG)."""
    code = ("import sys, time\nfrom hiro.viewer import MeshcatServer\ns = MeshcatServer()\n"
            "print(s.proc.pid, flush=True)\ntime.sleep(60)\n")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    pid = int(child.stdout.readline())
    assert _alive(pid)
    child.kill()
    child.wait()
    for _ in range(50):
        if not _alive(pid):
            break
        time.sleep(0.1)
    assert not _alive(pid)


def test_ctrl_c_stops_serving_and_the_server(tmp_path):
    # Ctrl-C as in a terminal: a suite started in the background without job control (`cmd &` in a
    # script) runs with SIGINT ignored, which every child inherits; restore the default for the child
    p = subprocess.Popen([str(Path(sys.executable).with_name("hiro")), "view", "knife", "--settle", "0"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        lines = []
        for _ in range(40):
            line = p.stdout.readline()
            lines.append(line)
            if line.startswith("serving"):
                break
        assert any(l.startswith("meshcat: http://127.0.0.1:") for l in lines), lines
        kids = subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True, text=True).stdout.split()
        assert kids, "no meshcat server child"
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=30) == 0
        time.sleep(0.2)
        assert not any(_alive(int(k)) for k in kids)
    finally:
        if p.poll() is None:
            p.kill()


# ------------------------------------------------------------------ bad input: one line, exit 2

def test_unknown_tool_one_line_exit_2():
    r = run_hiro("view", "spoon", "--html", "/tmp/never.html")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "spoon" in r.stderr


def test_log_that_does_not_match_the_model_one_line_exit_2(tmp_path):
    from hiro.logfile import Log, write_log

    csv = tmp_path / "other.csv"
    write_log(csv, Log(t=np.arange(10) * 0.01, q={"elbow": np.zeros(10)}, sidecar={"model": "hiro3+knife"}))
    r = run_hiro("view", csv, "--html", tmp_path / "x.html")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "q:elbow" in r.stderr and "hiro3+knife" in r.stderr
    assert not (tmp_path / "x.html").exists()
    write_log(csv, Log(t=np.arange(10) * 0.01, q={"thumb_j1": np.zeros(10)},
                       f={"wrist_sensor": np.zeros((10, 3))}, sidecar={"model": "hiro3"}))
    with pytest.raises(LogModelMismatchError, match="wrist_sensor"):
        log, model = load_log(csv)
        log_animation(log, model)


def test_view_help():
    r = run_hiro("view", "--help")
    assert r.returncode == 0 and "--html" in r.stdout and "--fingers" in r.stdout
