"""Playing a ``hiro-log/1`` log back as a meshcat animation, thinned to display rate.

Steps (:func:`log_animation`):

1. :func:`check_log_matches` — every ``q:<joint>`` names a degree of freedom and every
   ``f:<sensor>`` a body of the model's world, or :class:`LogModelMismatchError` (one line);
2. :func:`frame_times` — the display frames ``t_k = t_0 + k / fps`` [s], ``k = 0..m-1``, and the
   positions and forces linearly interpolated there (a 1 kHz log is not sent sample by sample);
3. per frame: set the logged joints in DART; place the tool — from its own logged DOFs when the
   log has them all, else from the finger angles through the loop closures
   (:func:`hiro.kinematics.tool_forward_kinematics`); read every drawn body's world transform;
4. one meshcat ``Animation``: position and quaternion tracks per body group, and per force arrow
   the group pose plus the shaft/head position and scale tracks (:mod:`hiro.viewer.arrows`).
   Fingertip force ``f:<sensor>`` [N] (sensor frame) is drawn in the world at the sphere seat of
   that finger (``<finger>_seat``) when there is one, else at the sensor origin; with a tool and
   every connected finger's sensor logged, the tool wrench ``D_toolᵀ f_C`` too.

The animation runs in real time (clip ``fps`` = display rate) and shows in meshcat's
"Animations" controls; it is part of the static HTML export as well.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import meshcat.animation as ma
import numpy as np
from meshcat.path import Path as MeshcatPath

from hiro import rotations
from hiro.errors import HiroInputError

from .arrows import arrow_frames, auto_scale
from .camera import View, scene_view, show_view
from .inspection import FINGER_FORCE_STYLE, TOOL_FORCE_STYLE, TOOL_MOMENT_STYLE, finger_style
from .scene import Scene, skeletons_of

DISPLAY_FPS = 30.0


class LogModelMismatchError(HiroInputError):
    """A log that names joints or sensors the model does not have."""


@dataclass
class Model:
    """What a log is played on: a DART ``world``, an optional assembly ``asm`` (HIRO + tool,
    for the loop closures and the wrench) and a ``name`` for messages."""

    world: object
    name: str
    asm: object | None = None


def read_sidecar(csv_path: str | Path) -> dict:
    """The JSON sidecar next to a log (``{}`` when absent)."""
    p = Path(csv_path).with_suffix(".json")
    if not p.is_file():
        return {}
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise HiroInputError(f"{p}: not a JSON sidecar ({exc})") from None


def model_for(spec: str | None, *, fingers=None, log_path: str | Path | None = None) -> Model:
    """The model a log names (sidecar ``model`` or ``--model``): ``hiro3``, ``hiro3+<tool>``
    (a built-in tool name or a tool URDF path; ``fingers`` from the sidecar), another built-in
    set-up of the diagnosis engine (:func:`hiro.analyses.diagnosis.replay.resolve_model`, e.g.
    ``bam-xl330``), or a path to any URDF (relative to the log), loaded alone with a fixed base.
    Default ``hiro3``."""
    import dartpy as dart

    from hiro.assembly import assemble

    spec = (spec or "hiro3").strip()
    base = Path(log_path).parent if log_path else Path(".")
    if spec == "hiro3" or spec.startswith("hiro3+"):
        tool = spec.split("+", 1)[1] if "+" in spec else None
        if tool and (tool.endswith(".urdf") or tool.endswith(".toml")) and not Path(tool).is_absolute():
            tool = str(base / tool)
        asm = assemble(tool, fingers if tool else None, gravity=(0.0, 0.0, 0.0))
        return Model(asm.world, spec, asm)
    from hiro.model import load_skeleton

    p = Path(spec)
    if not p.is_absolute():
        p = base / p
    if p.suffix != ".urdf":
        try:  # the diagnosis engine's other built-in set-ups (e.g. bam-xl330)
            from types import SimpleNamespace

            from hiro.analyses.diagnosis.replay import resolve_model
        except ImportError:
            resolve_model = None
        if resolve_model is None:
            raise HiroInputError(f"model {spec!r}: give hiro3, hiro3+<tool> or a path to a .urdf")
        p = resolve_model(SimpleNamespace(sidecar={"model": spec}, path=log_path), None).urdf
    world = dart.simulation.World()
    world.addSkeleton(load_skeleton(p))
    return Model(world, str(spec))


def _find_dof(world, name: str):
    for sk in skeletons_of(world):
        d = sk.getDof(name)
        if d is not None:
            return sk, d.getIndexInSkeleton()
    return None


def _find_body(world, name: str):
    for sk in skeletons_of(world):
        b = sk.getBodyNode(name)
        if b is not None:
            return b
    return None


def check_log_matches(log, model: Model) -> None:
    """Raise :class:`LogModelMismatchError` (one line, naming the file and the first unknown
    column) unless every logged joint and sensor exists in ``model``."""
    where = getattr(log, "path", None) or "log"
    if len(log.t) == 0:
        raise LogModelMismatchError(f"{where}: has no rows")
    for j in log.q:
        if _find_dof(model.world, j) is None:
            raise LogModelMismatchError(
                f"{where}: column q:{j} names joint {j!r}, which model {model.name} does not have")
    for s in log.f:
        if _find_body(model.world, s) is None:
            raise LogModelMismatchError(
                f"{where}: column f:{s}:x names sensor {s!r}, which model {model.name} has no link for")
    if not log.q and not log.f:
        raise LogModelMismatchError(f"{where}: has neither q: nor f: columns; nothing to play back")


#: The most display frames one playback builds (memory and the page's size grow with it).
MAX_FRAMES = 100_000


def frame_times(t: np.ndarray, fps: float = DISPLAY_FPS) -> np.ndarray:
    """Display frame times [s]: ``t[0] + k/fps`` up to ``t[-1]`` (at least one frame)."""
    t = np.asarray(t, float)
    if not fps > 0 or not np.isfinite(fps):
        raise HiroInputError(f"--fps must be > 0, got {fps}")
    span = (t[-1] - t[0]) * fps
    if span + 1 > MAX_FRAMES:
        raise HiroInputError(f"--fps {fps:g}: {span + 1:.3g} display frames for {t[-1] - t[0]:g} s of log; "
                             f"at most {MAX_FRAMES} (lower --fps)")
    m = int(np.floor(span + 1e-9)) + 1
    return t[0] + np.arange(m) / fps


def _interp(t_frames, t, y):
    y = np.asarray(y, float)
    if y.ndim == 1:
        return np.interp(t_frames, t, y)
    return np.column_stack([np.interp(t_frames, t, y[:, k]) for k in range(y.shape[1])])


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    """(m, 3, 3) rotation matrices -> (m, 4) unit quaternions x, y, z, w (three.js order)."""
    return rotations.quat_xyzw(R).reshape(-1, 4)


def _track(name: str, jstype: str, values: np.ndarray) -> ma.AnimationTrack:
    vals = np.asarray(values, float).tolist()
    return ma.AnimationTrack(name, jstype, list(range(len(vals))), vals)


@dataclass
class Playback:
    """The result of :func:`log_animation`: the meshcat ``animation``, the ``scene`` it moves,
    the frame ``times`` [s], the force ``arrows`` (path -> style) and figures for the report."""

    animation: ma.Animation
    scene: Scene
    times: np.ndarray
    arrows: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))
    distance: float = 0.25

    def track(self, path: str, name: str = "position") -> np.ndarray:
        """Track ``name`` (position (m, 3) [m], quaternion (m, 4) x y z w, scale (m, 3)) of the
        node at meshcat ``path`` below ``/meshcat``, e.g. ``hiro/knife/knife``; KeyError if none."""
        return np.asarray(self.animation.clips[_mpath(path)].tracks[name].values, float)


def _mpath(*parts: str) -> MeshcatPath:
    """The meshcat path ``/meshcat/<parts...>`` (what ``vis[a][b]...`` addresses)."""
    return MeshcatPath(("meshcat",) + tuple(x for p in parts for x in p.split("/") if x))


def log_animation(log, model: Model, *, fps: float = DISPLAY_FPS, root: str = "hiro",
                  force_scale: float | None = None) -> Playback:
    """Build the animation of ``log`` on ``model`` (module docstring); nothing is sent yet
    (:func:`draw_playback` does). Leaves the model's skeletons at the last frame.
    ``force_scale`` [m/N]: arrow length per newton (default: the longest force 8 cm)."""
    check_log_matches(log, model)
    world, asm = model.world, model.asm
    t = np.asarray(log.t, float)
    times = frame_times(t, fps)
    m = len(times)
    connected = dict(getattr(asm, "assignment", {}) or {})
    scene = Scene(world, root=root, style=finger_style(connected) if connected else None)

    # joint trajectories at the frames, grouped per skeleton
    per_skel: dict[int, tuple[object, list[int], list[np.ndarray]]] = {}
    for j, y in log.q.items():
        sk, idx = _find_dof(world, j)
        entry = per_skel.setdefault(id(sk), (sk, [], []))
        entry[1].append(idx)
        entry[2].append(_interp(times, t, y))
    tool = asm.tool_skel if asm is not None else None
    tool_logged = tool is not None and id(tool) in per_skel and len(per_skel[id(tool)][1]) == tool.getNumDofs()
    closes_loop = tool is not None and not tool_logged and bool(connected)
    if tool is not None:
        from hiro.kinematics import tool_forward_kinematics, tool_wrench

    forces = {s: _interp(times, t, np.nan_to_num(y)) for s, y in log.f.items()}
    sensor_body = {s: _find_body(world, s) for s in forces}
    seat_body = {}
    for s, b in sensor_body.items():
        seat = _find_body(world, s[: -len("_sensor")] + "_seat") if s.endswith("_sensor") else None
        seat_body[s] = seat if seat is not None else b
    wrench_ok = tool is not None and connected and all(f"{f}_sensor" in forces for f in connected)

    nb = len(scene.bodies)
    T = np.empty((m, nb, 4, 4))
    f_origin = {s: np.empty((m, 3)) for s in forces}
    f_world = {s: np.empty((m, 3)) for s in forces}
    W = np.zeros((m, 6)) if wrench_ok else None
    tool_origin = np.empty((m, 3)) if wrench_ok else None
    residual = 0.0
    for k in range(m):
        for sk, idx, ys in per_skel.values():
            q = sk.getPositions()
            q[idx] = [y[k] for y in ys]
            sk.setPositions(q)
        if asm is not None:
            asm.hand.refresh_base()  # the arm may be logged too
        if closes_loop:
            fk = tool_forward_kinematics(asm.hand, asm.tool, asm.pairs)
            residual = max(residual, fk.residual)
        for i, b in enumerate(scene.bodies):
            T[k, i] = b.body.getWorldTransform().matrix()
        for s in forces:
            R_ws = sensor_body[s].getWorldTransform().rotation()
            f_world[s][k] = R_ws @ forces[s][k]
            f_origin[s][k] = seat_body[s].getWorldTransform().translation()
        if wrench_ok:
            R_wb = asm.robot.getBodyNode("hand_base").getWorldTransform().rotation()
            f_C = np.concatenate([R_wb.T @ f_world[f"{f}_sensor"][k] for f, _ in asm.pairs])
            w = tool_wrench(asm.D_tool(), f_C)
            W[k] = np.concatenate([R_wb @ w[:3], R_wb @ w[3:6]])
            tool_origin[k] = tool.getRootBodyNode().getWorldTransform().translation()

    anim = ma.Animation(default_framerate=fps)
    for i, b in enumerate(scene.bodies):
        anim.clips[_mpath(b.path)] = ma.AnimationClip(tracks={
            "position": _track("position", "vector3", T[:, i, :3, 3]),
            "quaternion": _track("quaternion", "quaternion", _quat_xyzw(T[:, i, :3, :3])),
        }, fps=fps)
    arrows = {}
    vecs = [f_world[s] for s in forces] + ([W[:, :3]] if wrench_ok else [])
    fs = auto_scale(np.vstack(vecs)) if (force_scale is None and vecs) else float(force_scale or 0.0)
    items = [(f"forces/{s}", f_origin[s], f_world[s], FINGER_FORCE_STYLE, fs) for s in forces]
    if wrench_ok:
        items += [("wrench/force", tool_origin, W[:, :3], TOOL_FORCE_STYLE, fs),
                  ("wrench/moment", tool_origin, W[:, 3:], TOOL_MOMENT_STYLE, auto_scale(W[:, 3:]))]
    for path, origin, vec, style, scale in items:
        fr = arrow_frames(origin, vec, scale, style)
        anim.clips[_mpath(root, path)] = ma.AnimationClip(tracks={
            "position": _track("position", "vector3", fr["position"]),
            "quaternion": _track("quaternion", "quaternion", fr["quaternion"])}, fps=fps)
        for child in ("shaft", "head"):
            anim.clips[_mpath(root, path, child)] = ma.AnimationClip(tracks={
                "position": _track("position", "vector3", fr[f"{child}_position"]),
                "scale": _track("scale", "vector3", fr[f"{child}_scale"])}, fps=fps)
        arrows[path] = style
    info = {"frames": m, "fps": fps, "duration [s]": float(t[-1] - t[0]), "samples": int(len(t)),
            "bodies": nb, "force arrows": len(arrows)}
    if closes_loop:
        info["tool pose from loop closure, max residual [m]"] = residual
    view = scene_view(scene, T)  # the whole motion of the hand and the tool stays in view
    return Playback(anim, scene, times, arrows, info, view.centre, view.distance)


def draw_playback(vis, pb: Playback, *, root: str = "hiro", play: bool = True) -> None:
    """Send the scene, the arrow objects and the animation of ``pb`` to ``vis``; the camera frames
    the hand and the tool over the whole motion (``pb.centre`` at meshcat's origin, the camera
    ``pb.distance`` away; :func:`hiro.viewer.camera.scene_view`)."""
    from .arrows import add_arrow

    show_view(vis, View(pb.centre, pb.distance), root)
    pb.scene.draw(vis)
    for path, style in pb.arrows.items():
        add_arrow(vis[root][path], style)
    vis.set_animation(pb.animation, play=play, repetitions=1)
