"""hiro view rendered by real meshcat in headless Chromium: the objects, from the page
(``viewer.scene.traverse``), and the colours, from the screenshot. Skipped, with the reason, where
Chromium/ChromeDriver are not installed (``make browser`` installs them as root)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from hiro.viewer import Browser, colors, unavailable_reason
from hiro.viewer.scene import count_bodies

_REASON = unavailable_reason()
#: Under CI=true (``.ci/run``) the browser must be there: a missing one fails instead of skipping.
IN_CI = os.environ.get("CI", "").strip().lower() == "true"
if _REASON is not None and IN_CI:
    pytest.fail(f"CI=true but the viewer browser tests cannot run: {_REASON}", pytrace=False)
pytestmark = [pytest.mark.browser, pytest.mark.skipif(_REASON is not None, reason=f"browser tests skipped: {_REASON}")]

DATA = Path(__file__).parent / "data" / "viewer"
F_DES = np.array([0.5, 0.0, 2.0, 0.0, 0.0, 0.05])  # tool wrench [N, N·m] in the hand base


@pytest.fixture(scope="module")
def browser():
    from hiro.viewer.browser import BrowserError

    try:
        b = Browser(size=(1024, 768))
    except BrowserError as exc:  # installed but cannot run here
        if IN_CI:
            pytest.fail(f"CI=true but headless Chromium does not start: {exc}", pytrace=False)
        pytest.skip(f"browser tests skipped: {exc}")
    with b:
        yield b


@pytest.fixture(scope="module")
def asm():
    from hiro.assembly import assemble

    return assemble("knife", ["thumb", "index", "middle"])


def _f_C(asm):
    from hiro.kinematics import min_norm_forces

    return min_norm_forces(asm.D_tool(), F_DES)


def _bodies(objs, root="Scene/meshcat/hiro/"):
    """meshcat body paths ``<skeleton>/<body>`` of the drawn shapes (``.../<body>/<k>``)."""
    out = set()
    for path, _, _ in objs:
        if path.startswith(root):
            rest = path[len(root):].split("/")
            if rest[0] not in ("forces", "wrench", "ellipsoid") and len(rest) == 3:
                out.add(f"{rest[0]}/{rest[1]}")
    return out


def _pixels(img, color):
    return int(colors.hue_mask(img, color).sum())


@pytest.fixture(scope="module")
def knife_page(asm, browser, tmp_path_factory):
    """The static export of `hiro view knife` with known forces, loaded from file:// ."""
    from hiro.viewer import show_assembly

    html = show_assembly(asm, f_C=_f_C(asm), html=tmp_path_factory.mktemp("v") / "knife.html")
    browser.open(html)
    objs = browser.wait_for(lambda o: any(p.endswith("wrench/moment/head") for p, _, _ in o))
    return objs, browser.screenshot()


def test_page_has_one_object_per_body_contact_sphere_and_force_arrow(asm, knife_page):
    objs, _ = knife_page
    bodies = _bodies(objs)
    assert len(bodies) == count_bodies(asm.world)
    assert {"knife/contact_1", "knife/contact_2", "knife/contact_3"} <= bodies
    assert {"hiro3/arm_base", "hiro3/hand_base", "hiro3/ring_l3", "hiro3/thumb_seat"} <= bodies
    arrows = sorted(p.split("/hiro/", 1)[1] for p, _, _ in objs if "/hiro/forces/" in p or "/hiro/wrench/" in p)
    want = sorted(f"{a}/{part}" for a in ["forces/thumb_sensor", "forces/index_sensor", "forces/middle_sensor",
                                          "wrench/force", "wrench/moment"] for part in ("shaft", "head"))
    assert arrows == want
    colour = {p.split("/hiro/", 1)[1]: c for p, c, _ in objs if "/hiro/" in p}
    assert colour["forces/index_sensor/head"] == colors.FINGER_FORCE
    assert colour["wrench/force/shaft"] == colors.TOOL_FORCE
    assert colour["hiro3/index_l2/0"] == colors.CONNECTED
    assert colour["hiro3/little_l2/0"] == colors.UNUSED


def test_screenshot_shows_the_arrow_and_highlight_colours(knife_page):
    _, img = knife_page
    n = {k: _pixels(img, getattr(colors, k)) for k in ("CONNECTED", "FINGER_FORCE", "TOOL_FORCE", "TOOL_MOMENT")}
    print("pixels per overlay colour:", n)
    assert n["CONNECTED"] > 1000
    assert n["FINGER_FORCE"] > 200
    assert n["TOOL_FORCE"] > 200
    assert n["TOOL_MOMENT"] > 200


def test_without_overlays_those_colours_are_absent(asm, browser, tmp_path):
    """The control: the same model with no finger connected and no arrow has (almost) no pixel of
    the overlay colours, so the counts above come from the overlays, not from the model."""
    from hiro.viewer import Inspection, draw_inspection
    from hiro.viewer.publish import publish

    centre = asm.tool_skel.getRootBodyNode().getWorldTransform().translation()
    html = publish(lambda vis: draw_inspection(vis, asm.world, Inspection(centre=centre)),
                   html=tmp_path / "plain.html")
    browser.open(html)
    objs = browser.wait_for(lambda o: len(_bodies(o)) == count_bodies(asm.world))
    assert not any("/hiro/forces/" in p or "/hiro/wrench/" in p for p, _, _ in objs)
    img = browser.screenshot()
    n = {k: _pixels(img, getattr(colors, k)) for k in ("CONNECTED", "FINGER_FORCE", "TOOL_FORCE", "TOOL_MOMENT")}
    print("pixels per overlay colour, no overlays:", n)
    assert max(n.values()) < 30


def test_live_server_page_receives_the_scene(asm, browser):
    """Serving (not the export): the browser at the printed URL gets every object over the
    websocket; the server is gone after close()."""
    import io

    from hiro.viewer import show_assembly

    out = io.StringIO()
    server = show_assembly(asm, f_C=_f_C(asm), block=False, out=out)
    try:
        assert server.url in out.getvalue()
        browser.open(server.url)
        objs = browser.wait_for(lambda o: len(_bodies(o)) == count_bodies(asm.world)
                                and any(p.endswith("wrench/force/head") for p, _, _ in o))
        assert {"knife/contact_1", "knife/contact_2", "knife/contact_3"} <= _bodies(objs)
    finally:
        server.close()
    assert not server.alive


def test_any_tool_urdf_shows_without_viewer_code(browser, tmp_path):
    """A tool the viewer has never seen (box, cylinder, sphere and STL mesh links) next to HIRO:
    every body of both skeletons is on the page."""
    import dartpy as dart

    from hiro.model import load_skeleton
    from hiro.robot import hiro_urdf_path
    from hiro.viewer import Inspection, draw_inspection
    from hiro.viewer.publish import publish

    world = dart.simulation.World()
    world.addSkeleton(load_skeleton(hiro_urdf_path(), name="hiro3"))
    world.addSkeleton(load_skeleton(DATA / "probe_tool.urdf", floating=True))
    html = publish(lambda vis: draw_inspection(vis, world, Inspection(connected={"thumb": "contact_1"})),
                   html=tmp_path / "probe.html")
    browser.open(html)
    objs = browser.wait_for(lambda o: len(_bodies(o)) >= count_bodies(world))
    bodies = _bodies(objs)
    assert len(bodies) == count_bodies(world)
    assert {f"probe/{b}" for b in ("probe", "shaft", "tip", "contact_1", "contact_2", "contact_3")} <= bodies


def _probe_tool(tmp_path):
    """The probe fixture as a complete tool description: its contact spheres moved to the knife's
    contact layout and a sidecar with the knife's nominal pose (so the fingers reach them, however
    the built-in placeholders change)."""
    import shutil
    import xml.etree.ElementTree as ET

    from hiro.tooldesc import resolve_tool_path

    knife = resolve_tool_path("knife")
    k_origin = {j.find("child").get("link"): j.find("origin").get("xyz")
                for j in ET.parse(knife).getroot().findall("joint") if j.find("child").get("link").startswith("contact_")}
    tree = ET.parse(DATA / "probe_tool.urdf")
    for j in tree.getroot().findall("joint"):
        child = j.find("child").get("link")
        if child in k_origin:
            j.find("origin").set("xyz", k_origin[child])
    urdf = tmp_path / "probe_tool.urdf"
    tree.write(urdf)
    shutil.copy(DATA / "tip.stl", tmp_path / "tip.stl")
    toml = knife.with_suffix(".toml").read_text()
    pose = toml[toml.index("[pose]"):]
    pose = pose[:pose.index("\n[", 1) + 1] if "\n[" in pose[1:] else pose
    (tmp_path / "probe_tool.toml").write_text('[tool]\nname = "probe"\n\n' + pose)
    return urdf


def test_hiro_view_of_an_unseen_tool_urdf(browser, tmp_path):
    """`hiro view some_tool.urdf --html`: every body of the new tool (box, cylinder, STL mesh,
    contact spheres) is on the page, the held contacts highlighted, one arrow per finger."""
    import subprocess
    import sys

    urdf = _probe_tool(tmp_path)
    html = tmp_path / "probe.html"
    hiro = Path(sys.executable).with_name("hiro")
    r = subprocess.run([str(hiro), "view", str(urdf), "--fingers", "thumb,index,middle", "--html", str(html)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    browser.open(html)
    objs = browser.wait_for(lambda o: any(p.endswith("wrench/force/head") for p, _, _ in o))
    bodies = _bodies(objs)
    assert {f"probe/{b}" for b in ("probe", "shaft", "tip", "contact_1", "contact_2", "contact_3")} <= bodies
    colour = {p.split("/hiro/", 1)[1]: c for p, c, _ in objs if "/hiro/" in p}
    assert all(colour[f"probe/contact_{k}/0"] == colors.CONNECTED for k in (1, 2, 3))
    assert sum(1 for p in colour if p.startswith("forces/") and p.endswith("/head")) == 3


_SEEK = """
const want = arguments[0]; let found = null;
viewer.scene.traverse(o => { const n = []; for (let p = o; p; p = p.parent) { if (p.name) n.unshift(p.name); }
  if (n.join('/') === want) found = o; });
viewer.animator.seek(arguments[1]);
return found ? [found.position.x, found.position.y, found.position.z] : null;
"""


def test_playback_of_a_passive_simulation_log_animates_in_the_page(browser, tmp_path):
    """`hiro view LOG --html`: the page holds one animation action per animated node, as long as
    the log; seeking moves the tool where the Python side put it at that frame."""
    from hiro.analyses.bench_view import passive_log
    from hiro.viewer import load_log, log_animation, show_log

    csv = passive_log(tmp_path / "passive.csv", 1.0)
    pb = log_animation(*load_log(csv), fps=30.0)
    html = show_log(pb, html=tmp_path / "passive.html")
    browser.open(html)
    objs = browser.wait_for(lambda o: len(_bodies(o)) == len(pb.scene.bodies))
    assert sum(1 for p, _, _ in objs if "/hiro/forces/" in p) == 2 * 5
    n_actions, duration = browser.run("return [viewer.animator.actions.length, viewer.animator.duration]")
    assert n_actions == len(pb.animation.clips)
    assert duration == pytest.approx(1.0, abs=1e-6)
    values = pb.track("hiro/knife/knife")
    for frame in (0, 15, 30):
        got = browser.run(_SEEK, "Scene/meshcat/hiro/knife/knife", frame / 30.0)
        np.testing.assert_allclose(got, values[frame], atol=1e-5)
    assert np.linalg.norm(np.subtract(values[30], values[0])) > 0.01


# ------------------------------------------------------------------ camera framing

_HIDE = """
const mode = arguments[0];
viewer.scene.traverse(o => {
  const n = []; for (let p = o; p; p = p.parent) { if (p.name) n.unshift(p.name); }
  const path = n.join('/');
  if (!path.startsWith('Scene/meshcat/hiro')) return;
  const rest = path.slice('Scene/meshcat/hiro/'.length).split('/');
  if (mode === 'all') { if (path === 'Scene/meshcat/hiro') o.visible = false; return; }
  const overlay = ['forces', 'wrench'].includes(rest[0]) && rest.length === 2 || rest[0] === 'ellipsoid';
  o.visible = mode === 'show' || !(overlay || rest.length === 2 && rest[1].startsWith('arm_'));
  if (path === 'Scene/meshcat/hiro') o.visible = mode !== 'all';
});
viewer.set_dirty();
"""


def _background(browser) -> np.ndarray:
    """Screenshot of the page with the whole model hidden (the sky gradient); the page is restored."""
    browser.run(_HIDE, "all")
    bg = browser.screenshot(0.5)
    browser.run(_HIDE, "show")
    return bg


def _focus_mask(browser, bg=None) -> np.ndarray:
    """Pixels covered by the hand and the tool (the arm and the overlays hidden), against the
    background ``bg`` (:func:`_background` when not given)."""
    bg = _background(browser) if bg is None else bg
    browser.run(_HIDE, "focus")
    a = browser.screenshot(0.5)
    browser.run(_HIDE, "show")
    return np.abs(a.astype(int) - bg.astype(int)).max(axis=2) > 10


def test_camera_frames_the_hand_and_the_tool(asm, browser, tmp_path):
    """`hiro view knife --html` (the static page, 1024×768): the hand and the knife fill well over
    10 % of the screenshot (meshcat's default view of this model gave 5 %) and are not cut off at
    the border; the same for the tweezers served live."""
    from hiro.assembly import assemble
    from hiro.viewer import show_assembly
    from hiro.viewer.inspection import hold_forces

    html = show_assembly(asm, f_C=_f_C(asm), html=tmp_path / "knife.html")
    browser.open(html)
    browser.wait_for(lambda o: any(p.endswith("wrench/moment/head") for p, _, _ in o))
    assert browser.screenshot(0.5).shape[:2] == (768, 1024)
    mask = _focus_mask(browser)
    border = np.concatenate([mask[:2].ravel(), mask[-2:].ravel(), mask[:, :2].ravel(), mask[:, -2:].ravel()])
    print(f"knife: hand + tool fill {mask.mean():.1%} of the page, {border.mean():.1%} of the border")
    assert mask.mean() > 0.18
    assert border.mean() < 0.05
    asm = assemble("tweezers", {"thumb": "contact_1", "index": "contact_2", "middle": "contact_3"})
    server = show_assembly(asm, f_C=hold_forces(asm), block=False, out=__import__("io").StringIO())
    try:
        browser.open(server.url)
        browser.wait_for(lambda o: len(_bodies(o)) == count_bodies(asm.world))
        browser.screenshot(0.5)
        fill = _focus_mask(browser).mean()
    finally:
        server.close()
    print(f"tweezers (live): hand + tool fill {fill:.1%}")
    assert fill > 0.15


def test_playback_camera_keeps_the_whole_motion_in_view(browser, tmp_path):
    """A log in which the arm carries the hand ~10 cm around: at every seek time the hand is in
    the picture, not cut off at the border, and large (framed on the whole motion, not on the
    first frame)."""
    from hiro.logfile import write_log
    from hiro.simulate import simulate_excitation
    from hiro.viewer import load_log, log_animation, show_log

    csv = tmp_path / "arm.csv"
    write_log(csv, simulate_excitation(3.0, seed=5))
    pb = log_animation(*load_log(csv), fps=10.0)
    hand = pb.track("hiro/hiro3/hand_base")
    travel = float(np.linalg.norm(hand.max(axis=0) - hand.min(axis=0)))
    assert travel > 0.05
    html = show_log(pb, html=tmp_path / "arm.html")
    browser.open(html)
    browser.wait_for(lambda o: len(_bodies(o)) == len(pb.scene.bodies))
    bg = _background(browser)
    fills, union = [], np.zeros(bg.shape[:2], bool)
    for t in np.linspace(0.0, 3.0, 6):
        browser.run("viewer.animator.seek(arguments[0]); viewer.set_dirty();", float(t))
        mask = _focus_mask(browser, bg)
        edge = mask[:3].any() or mask[-3:].any() or mask[:, :3].any() or mask[:, -3:].any()
        assert not edge, f"the hand touches the border at t = {t} s"
        fills.append(mask.mean())
        union |= mask
    rows, cols = np.flatnonzero(union.any(axis=1)), np.flatnonzero(union.any(axis=0))
    span = max((rows[-1] - rows[0]) / union.shape[0], (cols[-1] - cols[0]) / union.shape[1])
    print(f"hand travel {travel * 1000:.0f} mm; hand fill per seek time {[f'{f:.1%}' for f in fills]}; "
          f"the motion spans {span:.0%} of the page")
    assert min(fills) > 0.03
    assert span > 0.6  # framed on the whole motion: it uses most of the page
