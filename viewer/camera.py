"""Where the camera looks: it frames what the view is about, the hand and the tool.

meshcat's orbit camera always looks at the meshcat origin; the scene group is shifted so that the
target point sits there, and the camera is put at ``distance`` along a fixed viewing direction
(front-right, above; :data:`DIRECTION`, world z up).

:func:`frame_points` chooses target and distance from points to keep in view (the corners of the
DART bounding boxes of the focus bodies' visual shapes, at one pose or at every frame of a
playback): the target is the centre of their axis-aligned box, the distance the smallest at which
every point projects inside the perspective camera's field of view (meshcat's default camera,
vertical field of view :data:`FOV_Y_DEG`; ``aspect`` = width / height of the page), times
:data:`MARGIN`. For a point p (relative to the target) at depth ``d − p·u`` along the viewing
direction u, it needs ``|p·up| ≤ (d − p·u) tan(fov_y/2)`` and ``|p·right| ≤ (d − p·u) tan(fov_x/2)``,
so ``d = max_p (p·u + max(|p·up| / tan(fov_y/2), |p·right| / tan(fov_x/2)))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FOV_Y_DEG = 75.0  # meshcat 0.3.2's default PerspectiveCamera
DIRECTION = np.array([0.45, -0.55, 0.7])  # from the target toward the camera, world frame (z up)
MARGIN = 1.05
ASPECT = 4.0 / 3.0  # 1024 × 768
MIN_DISTANCE = 0.05  # m: a point-like scene is still seen from 5 cm


@dataclass(frozen=True)
class View:
    """Camera target ``centre`` (3,) [m, world] and ``distance`` [m] from it."""

    centre: np.ndarray
    distance: float


def shape_corners(body) -> np.ndarray:
    """(8 k, 3) corners, in the body frame [m], of the bounding boxes of the ``k`` visible visual
    shapes of a DART body node (empty (0, 3) when it has none)."""
    out = []
    for i in range(body.getNumShapeNodes()):
        sn = body.getShapeNode(i)
        va = sn.getVisualAspect()
        if va is None or va.isHidden():
            continue
        bb = sn.getShape().getBoundingBox()
        lo, hi = np.asarray(bb.getMin(), float), np.asarray(bb.getMax(), float)
        c = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        T = np.asarray(sn.getRelativeTransform().matrix())
        out.append(c @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out) if out else np.zeros((0, 3))


def is_focus(skeleton: str, body: str) -> bool:
    """The bodies a view is about: everything but HIRO's arm (``arm_*``): the hand, the fingers,
    the tool. (A model without a hand, e.g. a pendulum, is all focus.)"""
    return not body.startswith("arm_")


def frame_points(points, *, aspect: float | None = None, direction=None, margin: float | None = None) -> View:
    """The :class:`View` that keeps every point of ``points`` (n, 3) [m, world] in sight (module
    docstring); defaults :data:`ASPECT`, :data:`DIRECTION`, :data:`MARGIN`."""
    aspect = ASPECT if aspect is None else aspect
    margin = MARGIN if margin is None else margin
    p = np.asarray(points, float).reshape(-1, 3)
    p = p[np.all(np.isfinite(p), axis=1)]
    if p.size == 0:
        return View(np.zeros(3), 0.25)
    u = np.asarray(DIRECTION if direction is None else direction, float)
    u = u / np.linalg.norm(u)
    right = np.cross(-u, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -u)
    ty = math.tan(math.radians(FOV_Y_DEG) / 2)
    tx = ty * aspect
    centre = 0.5 * (p.min(axis=0) + p.max(axis=0))
    for _ in range(4):  # fit the distance, then centre the projected extent on the screen, repeat
        r = p - centre
        d = float(np.max(r @ u + np.maximum(np.abs(r @ up) / ty, np.abs(r @ right) / tx)))
        depth = np.maximum(d - r @ u, 1e-9)
        sx, sy = (r @ right) / (depth * tx), (r @ up) / (depth * ty)  # screen coordinates in [-1, 1]
        cx, cy = 0.5 * (sx.max() + sx.min()), 0.5 * (sy.max() + sy.min())
        centre = centre + right * cx * d * tx + up * cy * d * ty
    r = p - centre
    d = float(np.max(r @ u + np.maximum(np.abs(r @ up) / ty, np.abs(r @ right) / tx)))
    return View(centre, max(d * margin, MIN_DISTANCE))


def set_camera(vis, distance: float = 0.25, direction=DIRECTION) -> None:
    """Hide meshcat's grid and axes (a floor and a frame that mean nothing here, the axes' colours
    would mix with the overlays') and put the camera ``distance`` [m] from the meshcat origin along
    ``direction`` (meshcat 0.3.2 has no set_cam_pos: the camera object's ``position`` is in the
    y-up frame, ``[x, z, -y]``)."""
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    d = np.asarray(direction, float)
    x, y, z = distance * d / np.linalg.norm(d)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(x), float(z), float(-y)])


def show_view(vis, view: View, root: str = "hiro") -> None:
    """Shift the scene group ``root`` so that ``view.centre`` sits at the meshcat origin (where the
    orbit camera looks) and place the camera ``view.distance`` away."""
    shift = np.eye(4)
    shift[:3, 3] = -np.asarray(view.centre, float)
    vis[root].set_transform(shift)
    set_camera(vis, view.distance)


def scene_view(scene, transforms=None, *, extra=None, max_frames: int = 200, **kwargs) -> View:
    """The :class:`View` of a :class:`~hiro.viewer.scene.Scene` that frames its focus bodies
    (:func:`is_focus`; all bodies when none is): at their current pose, or over every frame of
    ``transforms`` (m, n_bodies, 4, 4) world transforms of ``scene.bodies`` (a playback: the
    whole motion stays in view; at most ``max_frames`` evenly spaced frames are used).
    ``extra`` (k, 3): more world points to keep in view (e.g. the tips of the force arrows).
    ``kwargs`` go to :func:`frame_points`."""
    bodies = scene.bodies
    sel = [i for i, b in enumerate(bodies) if is_focus(b.skeleton, b.name)] or list(range(len(bodies)))
    if transforms is None:
        T = np.array([bodies[i].world_transform() for i in sel])[None]
    else:
        T = np.asarray(transforms, float)
        step = max(1, int(math.ceil(T.shape[0] / max_frames)))
        T = np.concatenate([T[::step], T[-1:]])[:, sel]
    pts = []
    for j, i in enumerate(sel):
        c = shape_corners(bodies[i].body)
        if len(c):
            pts.append(np.einsum("mab,nb->mna", T[:, j, :3, :3], c).reshape(-1, 3)
                       + np.repeat(T[:, j, :3, 3], len(c), axis=0))
    if extra is not None:
        pts.append(np.asarray(extra, float).reshape(-1, 3))
    return frame_points(np.vstack(pts) if pts else np.zeros((0, 3)), **kwargs)
