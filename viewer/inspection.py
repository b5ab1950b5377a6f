"""The static inspection view: which fingers hold the tool, which way the forces push.

Two layers:

* :func:`draw_inspection` draws any DART world (:class:`~hiro.viewer.scene.Scene`) plus the
  overlays of an :class:`Inspection` — connected fingers highlighted, unused fingers greyed,
  arrows, an ellipsoid — into a meshcat visualizer. Everything it draws is in world coordinates.
* :func:`inspect_assembly` turns an :class:`hiro.assembly.Assembly` and its forces into an
  :class:`Inspection`: fingertip force arrows at the sphere centres, the tool-wrench
  ``col[F_tool, τ_tool] = D_toolᵀ f_C`` (force and moment arrows at the tool origin), and
  optionally the manipulability ellipsoid (:mod:`hiro.viewer.ellipsoid`).

meshcat paths (under ``/meshcat/hiro``): the bodies (see :mod:`hiro.viewer.scene`), then
``forces/<sensor>``, ``wrench/force``, ``wrench/moment``, ``ellipsoid``. The camera frames the
hand and the tool (:mod:`hiro.viewer.camera`): the group ``hiro`` is shifted so that the centre of
their bounding box sits at meshcat's origin, where the camera looks, from a distance at which they
fill the page.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import meshcat.geometry as g
import numpy as np

from hiro.robot import FINGERS

from . import colors
from .arrows import ArrowStyle, add_arrow, auto_scale, set_arrow
from .camera import View, scene_view, show_view
from .scene import Look, Scene

FINGER_LINKS = ("l1", "l2", "l3")
FINGER_FORCE_STYLE = ArrowStyle(colors.FINGER_FORCE)
TOOL_FORCE_STYLE = ArrowStyle(colors.TOOL_FORCE, radius=0.0035, head_radius=0.008)
TOOL_MOMENT_STYLE = ArrowStyle(colors.TOOL_MOMENT, radius=0.0035, head_radius=0.008)


@dataclass
class Arrow:
    """One arrow: meshcat ``path`` (relative to the scene root), ``origin`` (3,) [m] and
    ``vector`` (3,) in world coordinates [N or N·m], drawn ``scale`` [m per unit] long."""

    path: str
    origin: np.ndarray
    vector: np.ndarray
    style: ArrowStyle
    scale: float = 0.0


@dataclass
class Inspection:
    """What the view shows on top of the model.

    ``connected``: finger -> tool contact it holds. ``arrows``: list of :class:`Arrow`.
    ``ellipsoid``: ``(centre (3,), R (3, 3), radii (3,))`` in world coordinates [m] or None.
    ``centre``: world point [m] put at the meshcat origin (camera target) and ``distance`` [m]
    of the camera from it; ``None`` (default): framed on the hand and the tool at draw time
    (:func:`hiro.viewer.camera.scene_view`).
    ``numbers``: the figures behind the overlays (printed by the command line).
    """

    connected: dict[str, str] = field(default_factory=dict)
    arrows: list[Arrow] = field(default_factory=list)
    ellipsoid: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    centre: np.ndarray | None = None
    distance: float | None = None
    numbers: dict = field(default_factory=dict)


def finger_style(connected: dict[str, str], fingers=FINGERS):
    """The :data:`~hiro.viewer.scene.Style` of the view: links ``<finger>_l1..l3`` of connected
    fingers and the contacts they hold in :data:`colors.CONNECTED`; every body of the other
    fingers in translucent :data:`colors.UNUSED`; everything else in the model's colours."""
    held = set(connected.values())

    def style(skeleton: str, body: str):
        for f in fingers:
            if body.startswith(f + "_"):
                if f not in connected:
                    return Look(colors.UNUSED, colors.UNUSED_OPACITY)
                if body[len(f) + 1:] in FINGER_LINKS:
                    return Look(colors.CONNECTED)
                return None
        if body in held:
            return Look(colors.CONNECTED)
        return None

    return style


def draw_inspection(vis, world, inspection: Inspection, *, root: str = "hiro") -> Scene:
    """Draw ``world`` and the overlays of ``inspection`` under ``vis[root]``; returns the scene."""
    scene = Scene(world, root=root, style=finger_style(inspection.connected))
    view = scene_view(scene)  # the hand and the tool (the arrows may reach out of the frame)
    view = View(view.centre if inspection.centre is None else np.asarray(inspection.centre, float),
                view.distance if inspection.distance is None else float(inspection.distance))
    show_view(vis, view, root)
    scene.draw(vis)
    for a in inspection.arrows:
        node = vis[root][a.path]
        add_arrow(node, a.style)
        set_arrow(node, a.origin, a.vector, a.scale, a.style)
    if inspection.ellipsoid is not None:
        c, R, radii = inspection.ellipsoid
        node = vis[root]["ellipsoid"]
        node.set_object(g.Ellipsoid([float(r) for r in radii]),
                        g.MeshLambertMaterial(color=colors.ELLIPSOID, opacity=colors.ELLIPSOID_OPACITY))
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, c
        node.set_transform(T)
    return scene


# ---------------------------------------------------------------- from an assembly

def contact_forces_base(asm, forces: dict[str, np.ndarray]) -> np.ndarray:
    """f_C (3n,) [N] in Σ_b, in ``asm.pairs`` order, from sensor-frame readings
    ``<finger>_sensor -> (3,)`` (missing fingers count as zero)."""
    R_wb = asm.hand.R_wb
    out = []
    for f, _ in asm.pairs:
        v = np.asarray(forces.get(f"{f}_sensor", np.zeros(3)), float)
        R_ws = asm.robot.getBodyNode(f"{f}_sensor").getWorldTransform().rotation()
        out.append(R_wb.T @ (R_ws @ v))
    return np.concatenate(out) if out else np.zeros(0)


def gravity_wrench(asm, h: float = 1e-6) -> np.ndarray:
    """col[F_tool, τ_tool] (6+k,) [N, N·m] in Σ_b that the fingers must apply to hold the tool
    still against gravity: the gradient of the tool's potential energy U = −Σ_b m_b gᵀ p_b
    (world gravity of the assembly, centres of mass of every tool body) with respect to
    v_tool = [ᵇṗ, ᵇω, θ̇] — central differences of :meth:`ToolKinematics.move` (error O(h²)),
    the tool state restored afterwards."""
    tool = asm.tool
    skel = asm.tool_skel
    g = np.asarray(asm.world.getGravity(), float)
    q0 = skel.getPositions().copy()

    def U() -> float:
        return -sum(skel.getBodyNode(i).getMass() * g @ np.asarray(skel.getBodyNode(i).getCOM())
                    for i in range(skel.getNumBodyNodes()))

    n = skel.getNumDofs()
    W = np.zeros(n)
    try:
        for i in range(n):
            e = np.zeros(n)
            e[i] = 1.0
            tool.move(e, h)
            up = U()
            skel.setPositions(q0)
            tool.move(e, -h)
            down = U()
            skel.setPositions(q0)
            W[i] = (up - down) / (2 * h)
    finally:
        skel.setPositions(q0)
    return W


def hold_forces(asm) -> np.ndarray:
    """f_C (3n,) [N] in Σ_b, ``asm.pairs`` order: the minimum-norm finger forces at the spheres
    that hold the tool still against gravity, D_toolᵀ f_C = :func:`gravity_wrench` (no internal
    squeeze). Exact when D_tool has full column rank (a tool the fingers fully constrain)."""
    from hiro.kinematics import min_norm_forces

    D = asm.D_tool()
    W = gravity_wrench(asm)
    try:
        return min_norm_forces(D, W)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(D.T) @ W


def inspect_assembly(asm, forces: dict[str, np.ndarray] | None = None, *, f_C=None, wrench=None,
                     ellipsoid: bool = False, force_scale: float | None = None,
                     moment_scale: float | None = None) -> Inspection:
    """The :class:`Inspection` of an assembly.

    ``forces``: fingertip sensor readings ``<finger>_sensor -> (3,)`` [N] in the sensor frame
    (what ``asm.sensor_forces()`` returns; default: that). Alternatively ``f_C`` (3n,) [N]: the
    forces the fingers apply at the spheres, in Σ_b, in ``asm.pairs`` order. Only connected
    fingers get an arrow. ``wrench``: ``col[F_tool, τ_tool]`` [N, N·m] in Σ_b (default
    ``D_toolᵀ f_C``). ``force_scale`` [m/N], ``moment_scale`` [m/(N·m)]: arrow lengths (default:
    the longest arrow of each kind 8 cm). ``ellipsoid``: add the manipulability ellipsoid.
    """
    from hiro.kinematics import tool_wrench

    hand = asm.hand
    R_wb = hand.R_wb
    pairs = list(asm.pairs)
    if f_C is None:
        f_C = contact_forces_base(asm, asm.sensor_forces() if forces is None else forces)
    f_C = np.asarray(f_C, float).reshape(-1)
    if f_C.size != 3 * len(pairs):
        raise ValueError(f"f_C has {f_C.size} entries, the assembly has {len(pairs)} contacts (3 each)")
    ins = Inspection(connected=dict(asm.assignment))
    fw = f_C.reshape(-1, 3) @ R_wb.T  # world frame
    tool = asm.tool_skel
    origin = hand.p_wb.copy()
    F = M = None
    if tool is not None:
        origin = np.asarray(tool.getRootBodyNode().getWorldTransform().translation(), float)
        W = tool_wrench(asm.D_tool(), f_C) if wrench is None else np.asarray(wrench, float)
        F, M = R_wb @ W[:3], R_wb @ W[3:6]
        ins.numbers["F_tool force [N, hand base]"] = W[:3].round(4).tolist()
        ins.numbers["F_tool moment about the tool origin [N m, hand base]"] = W[3:6].round(5).tolist()
        if W.size > 6:
            ins.numbers["tau_tool, tool joints [N m or N]"] = W[6:].round(5).tolist()
    # one force scale for fingertip and tool forces, so that their lengths compare
    fs = auto_scale(fw if F is None else np.vstack([fw, F])) if force_scale is None else float(force_scale)
    for (f, c), v in zip(pairs, fw):
        ins.arrows.append(Arrow(f"forces/{f}_sensor", hand.seat_world(f), v, FINGER_FORCE_STYLE, fs))
    if tool is not None:
        ms = auto_scale(M) if moment_scale is None else float(moment_scale)
        ins.arrows.append(Arrow("wrench/force", origin, F, TOOL_FORCE_STYLE, fs))
        ins.arrows.append(Arrow("wrench/moment", origin, M, TOOL_MOMENT_STYLE, ms))
        if ellipsoid:
            from .ellipsoid import manipulability_ellipsoid

            radii, R = manipulability_ellipsoid(asm.D_tool(), asm.J_CF())
            ins.numbers["manipulability radii [m/s per rad/s]"] = radii.round(4).tolist()
            ins.ellipsoid = (origin, R_wb @ R, radii * (0.04 / max(float(radii.max()), 1e-12)))
    for (f, _), v in zip(pairs, f_C.reshape(-1, 3)):
        ins.numbers[f"f_C {f} [N, hand base]"] = v.round(4).tolist()
    return ins
