"""A meshcat scene built from a DART world: every visual shape of every body, nothing else.

The scene is read from the model, never from a second description: for each skeleton, each body
node, each shape node with a visible ``VisualAspect``, the shape (see :mod:`hiro.viewer.shapes`),
its colour (the aspect's RGBA unless a style overrides it) and its fixed transform relative to the
body. So any tool URDF that DART loads shows without viewer code.

meshcat paths (under the visualizer root ``/meshcat``)::

    <root>/<skeleton>/<body>            group; its transform is the body's world transform
    <root>/<skeleton>/<body>/<k>        shape node k of the body (object, fixed relative transform)

``root`` defaults to ``hiro``. Only bodies with at least one drawable shape get a group; their
world transforms are what :meth:`Scene.update` sends and what playback animates.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Iterable

import meshcat.geometry as g
import numpy as np

from .colors import rgba_to_hex
from .shapes import UnsupportedShapeError, meshcat_geometry


@dataclass(frozen=True)
class Look:
    """Colour override of a body: ``color`` 0xRRGGBB and ``opacity`` in [0, 1]."""

    color: int
    opacity: float = 1.0


#: ``style(skeleton_name, body_name) -> Look | None``; None keeps the model's colours.
Style = Callable[[str, str], "Look | None"]


@dataclass
class ShapeVisual:
    geometry: g.Geometry
    T_body_geom: np.ndarray  # (4, 4): body frame -> meshcat geometry frame
    color: int
    opacity: float


@dataclass
class BodyVisual:
    """The drawable part of one DART body node: its meshcat ``path`` and its shapes."""

    skeleton: str
    name: str
    path: str
    body: object  # dartpy.dynamics.BodyNode
    shapes: list[ShapeVisual] = field(default_factory=list)

    def world_transform(self) -> np.ndarray:
        """(4, 4) world transform of the body frame [m]."""
        return np.asarray(self.body.getWorldTransform().matrix())


def skeletons_of(world_or_skeletons) -> list:
    """The skeletons of a ``dartpy.simulation.World`` (or an iterable of skeletons, or one)."""
    if hasattr(world_or_skeletons, "getNumSkeletons"):
        w = world_or_skeletons
        return [w.getSkeleton(i) for i in range(w.getNumSkeletons())]
    if hasattr(world_or_skeletons, "getNumBodyNodes"):
        return [world_or_skeletons]
    return list(world_or_skeletons)


class Scene:
    """The visual shapes of a DART world, ready to be drawn into meshcat.

    ``world``: a ``dartpy.simulation.World``, a skeleton or a list of skeletons.
    ``style``: optional :data:`Style` giving colour overrides per body.
    Attributes: ``bodies`` (list of :class:`BodyVisual`, in skeleton/body order) and ``skipped``
    (one line per shape that could not be drawn, e.g. an unsupported mesh format).
    """

    def __init__(self, world, *, root: str = "hiro", style: Style | None = None):
        self.root = root.strip("/")
        self.bodies: list[BodyVisual] = []
        self.skipped: list[str] = []
        self._index: dict[tuple[str, str], BodyVisual] = {}
        for skel in skeletons_of(world):
            sname = skel.getName()
            for i in range(skel.getNumBodyNodes()):
                bn = skel.getBodyNode(i)
                entry = BodyVisual(sname, bn.getName(), f"{self.root}/{sname}/{bn.getName()}", bn)
                look = style(sname, bn.getName()) if style else None
                for k in range(bn.getNumShapeNodes()):
                    sn = bn.getShapeNode(k)
                    va = sn.getVisualAspect()
                    if va is None or va.isHidden():
                        continue
                    try:
                        geom, T_shape_geom = meshcat_geometry(sn.getShape())
                    except UnsupportedShapeError as exc:
                        self.skipped.append(f"{sname}/{bn.getName()}/{sn.getName()}: {exc}")
                        continue
                    rgba = np.asarray(va.getRGBA(), float)
                    color, opacity = (look.color, look.opacity) if look else (rgba_to_hex(rgba), float(rgba[3]))
                    T = np.asarray(sn.getRelativeTransform().matrix()) @ T_shape_geom
                    entry.shapes.append(ShapeVisual(geom, T, color, opacity))
                if entry.shapes:
                    self.bodies.append(entry)
                    self._index[(sname, bn.getName())] = entry

    def body(self, skeleton: str, name: str) -> BodyVisual:
        """The entry of body ``name`` of ``skeleton``; KeyError when it has no drawable shape."""
        return self._index[(skeleton, name)]

    @property
    def paths(self) -> list[str]:
        """meshcat paths of the body groups, in :attr:`bodies` order."""
        return [b.path for b in self.bodies]

    def draw(self, vis) -> None:
        """Create every shape object under ``vis`` (a ``meshcat.Visualizer``) and place the bodies."""
        for b in self.bodies:
            for k, s in enumerate(b.shapes):
                mat = g.MeshPhongMaterial(color=s.color, opacity=s.opacity)
                node = vis[b.path][str(k)]
                node.set_object(s.geometry, mat)
                node.set_transform(s.T_body_geom)
        self.update(vis)

    def update(self, vis) -> None:
        """Send the current world transform of every body (static scene; see playback for motion)."""
        for b in self.bodies:
            vis[b.path].set_transform(b.world_transform())

    def world_transforms(self) -> np.ndarray:
        """(n_bodies, 4, 4) current world transforms of :attr:`bodies` [m]."""
        return np.array([b.world_transform() for b in self.bodies])


def count_bodies(world, names: Iterable[str] | None = None) -> int:
    """How many body nodes of ``world`` have a visible visual shape (what a scene draws)."""
    n = 0
    for skel in skeletons_of(world):
        for i in range(skel.getNumBodyNodes()):
            bn = skel.getBodyNode(i)
            if names is not None and bn.getName() not in names:
                continue
            if any(bn.getShapeNode(k).getVisualAspect() is not None
                   and not bn.getShapeNode(k).getVisualAspect().isHidden()
                   for k in range(bn.getNumShapeNodes())):
                n += 1
    return n
