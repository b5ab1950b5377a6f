"""Force and moment arrows: meshcat has no arrow primitive, so an arrow is a shaft plus a cone.

An arrow at meshcat path ``P`` is three nodes:

* ``P``: a group at the arrow's origin whose +y axis points along the vector (position, rotation);
* ``P/shaft``: a unit cylinder (axis y) scaled to the shaft length ``L - h`` and moved to span it;
* ``P/head``: a cone (apex +y) of length ``h = min(head_fraction · L, head_max)``, scaled with it.

The total length is ``L = scale · |v|`` [m] for a vector ``v`` [N or N·m] and ``scale`` [m/N];
an arrow shorter than 1 µm is shrunk to nothing (no flat disc for a zero force).
:func:`arrow_frames` computes the node poses for ``n`` vectors at once (used for playback tracks);
:func:`arrow_matrices` gives the same as 4x4 transforms for a static scene.
"""

from __future__ import annotations

from dataclasses import dataclass

import meshcat.geometry as g
import numpy as np

from hiro import rotations

_TINY = 1e-9


@dataclass(frozen=True)
class ArrowStyle:
    """Look of an arrow: ``color`` 0xRRGGBB, ``radius`` of the shaft [m], head radius and maximum
    head length [m], head length as a fraction of the arrow."""

    color: int
    radius: float = 0.0025
    head_radius: float = 0.006
    head_max: float = 0.02
    head_fraction: float = 0.35


def add_arrow(vis, style: ArrowStyle) -> None:
    """Create the shaft and head objects of an arrow under the meshcat visualizer path ``vis``.

    Arrows are drawn on top of the model (no depth test, in three.js's transparent pass, which
    comes after the opaque bodies), so a force inside the tool body still shows."""
    mat = g.MeshLambertMaterial(color=style.color, transparent=True, opacity=1.0, depthTest=False)
    vis["shaft"].set_object(g.Cylinder(1.0, style.radius), mat)
    vis["head"].set_object(g.Cylinder(1.0, radiusTop=0.0, radiusBottom=style.head_radius), mat)


def _quat_y_to(d: np.ndarray) -> np.ndarray:
    """Quaternions (n, 4) as x, y, z, w (three.js order) rotating +y onto unit vectors d (n, 3)."""
    return rotations.y_onto(d)


def arrow_frames(origins, vectors, scale: float, style: ArrowStyle) -> dict[str, np.ndarray]:
    """Node poses of ``n`` arrows.

    ``origins`` (n, 3) [m] and ``vectors`` (n, 3) in world coordinates; ``scale`` [m per unit].
    Returns arrays keyed ``position`` (n, 3), ``quaternion`` (n, 4, x y z w) of the group and
    ``shaft_position``, ``shaft_scale``, ``head_position``, ``head_scale`` (n, 3) of the children.
    """
    o = np.atleast_2d(np.asarray(origins, float))
    v = np.atleast_2d(np.asarray(vectors, float))
    n = np.linalg.norm(v, axis=1)
    d = np.where(n[:, None] > _TINY, v / np.maximum(n, _TINY)[:, None], [0.0, 0.0, 1.0])
    L = n * float(scale)
    h = np.minimum(style.head_fraction * L, style.head_max)
    s = np.maximum(L - h, _TINY)
    h = np.maximum(h, _TINY)
    zeros = np.zeros_like(L)
    ones = np.where(L > 1e-6, 1.0, _TINY)  # a (near) zero vector: shrink the whole arrow away
    return {
        "position": o,
        "quaternion": _quat_y_to(d),
        "shaft_position": np.column_stack([zeros, s / 2, zeros]),
        "shaft_scale": np.column_stack([ones, s, ones]),
        "head_position": np.column_stack([zeros, s + h / 2, zeros]),
        "head_scale": np.column_stack([ones, h, ones]),
    }


def _matrix(position, quaternion=None, scale=None) -> np.ndarray:
    T = np.eye(4)
    if quaternion is not None:
        T[:3, :3] = rotations.from_quat_xyzw(quaternion)
    if scale is not None:
        T[:3, :3] = T[:3, :3] @ np.diag(scale)
    T[:3, 3] = position
    return T


def arrow_matrices(origin, vector, scale: float, style: ArrowStyle) -> dict[str, np.ndarray]:
    """4x4 transforms of one arrow's nodes, keyed ``""`` (the group), ``"shaft"`` and ``"head"``."""
    f = arrow_frames(origin, vector, scale, style)
    return {
        "": _matrix(f["position"][0], f["quaternion"][0]),
        "shaft": _matrix(f["shaft_position"][0], scale=f["shaft_scale"][0]),
        "head": _matrix(f["head_position"][0], scale=f["head_scale"][0]),
    }


def set_arrow(vis, origin, vector, scale: float, style: ArrowStyle) -> None:
    """Place an arrow created by :func:`add_arrow` (static scene)."""
    for child, T in arrow_matrices(origin, vector, scale, style).items():
        (vis[child] if child else vis).set_transform(T)


def auto_scale(vectors, length: float = 0.08) -> float:
    """A scale [m per unit] that draws the longest of ``vectors`` (k, 3) ``length`` [m] long."""
    v = np.atleast_2d(np.asarray(vectors, float))
    m = float(np.max(np.linalg.norm(v, axis=1))) if v.size else 0.0
    return length / m if m > _TINY else 0.0
