"""DART shapes as meshcat geometry: the only place that knows both libraries' shape conventions.

:func:`meshcat_geometry` turns one ``dartpy.dynamics.Shape`` into a meshcat geometry plus the fixed
transform ``T_shape_geom`` (4x4, from the DART shape frame to the meshcat geometry frame) that
reconciles the two conventions:

=================  ==========================  ===============================================
DART shape         DART convention             meshcat geometry
=================  ==========================  ===============================================
BoxShape           size (3,) [m], centred      ``Box(size)``
SphereShape        radius [m]                  ``Sphere(r)``
EllipsoidShape     radii (3,) [m]              ``Ellipsoid(radii)``
CylinderShape      radius, height [m], axis z  ``Cylinder(h, r)`` (axis y): rotated +90° about x
ConeShape          radius, height [m], axis z  ``Cylinder(h, 0, r)`` (apex +y): same rotation
CapsuleShape       radius, height [m], axis z  triangle mesh made here (axis z, no rotation)
MeshShape          file (.stl/.obj/.dae), scale ``MeshGeometry`` from the file, scaled
=================  ==========================  ===============================================

Any other shape type raises :class:`UnsupportedShapeError`; the scene lists it as skipped.
"""

from __future__ import annotations

from pathlib import Path

import meshcat.geometry as g
import numpy as np

from hiro.errors import HiroError

#: Rotation that takes meshcat's +y axis (cylinder/cone axis) onto DART's +z axis.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


class UnsupportedShapeError(HiroError):
    """A DART shape type (or mesh file format) that the viewer cannot draw."""


def _capsule_mesh(radius: float, height: float, n: int = 24) -> g.TriangularMeshGeometry:
    """Capsule along z: a cylinder of ``height`` [m] capped by hemispheres of ``radius`` [m]."""
    rings = []  # (z, r) from the bottom pole to the top pole
    m = n // 2
    for k in range(m + 1):  # bottom hemisphere, pole -> equator
        a = -np.pi / 2 + (np.pi / 2) * k / m
        rings.append((-height / 2 + radius * np.sin(a), radius * np.cos(a)))
    for k in range(m + 1):  # top hemisphere, equator -> pole
        a = (np.pi / 2) * k / m
        rings.append((height / 2 + radius * np.sin(a), radius * np.cos(a)))
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    verts = np.array([[r * np.cos(p), r * np.sin(p), z] for z, r in rings for p in phi])
    faces = []
    for i in range(len(rings) - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            c, d = a + n, b + n
            faces += [[a, b, d], [a, d, c]]
    return g.TriangularMeshGeometry(verts, np.array(faces))


def _mesh_geometry(path: str) -> g.MeshGeometry:
    p = Path(path)
    ext = p.suffix.lower()
    if not p.is_file():
        raise UnsupportedShapeError(f"mesh file {path!r} not found")
    if ext == ".stl":
        return g.StlMeshGeometry.from_file(str(p))
    if ext == ".obj":
        return g.ObjMeshGeometry.from_file(str(p))
    if ext == ".dae":
        return g.DaeMeshGeometry.from_file(str(p))
    raise UnsupportedShapeError(f"mesh format {ext!r} of {path!r} (meshcat reads .stl, .obj, .dae)")


def meshcat_geometry(shape) -> tuple[g.Geometry, np.ndarray]:
    """``(geometry, T_shape_geom)`` for one DART shape; see the module docstring.

    ``T_shape_geom`` is a (4, 4) homogeneous transform (it carries a mesh's scale on its diagonal).
    Raises :class:`UnsupportedShapeError` for shape types meshcat has no counterpart for.
    """
    kind = shape.getType()
    eye = np.eye(4)
    if kind == "BoxShape":
        return g.Box([float(x) for x in shape.getSize()]), eye
    if kind == "SphereShape":
        return g.Sphere(float(shape.getRadius())), eye
    if kind == "EllipsoidShape":
        return g.Ellipsoid([float(x) for x in shape.getRadii()]), eye
    if kind == "CylinderShape":
        return g.Cylinder(float(shape.getHeight()), float(shape.getRadius())), _Y_TO_Z.copy()
    if kind == "ConeShape":
        r = float(shape.getRadius())
        return g.Cylinder(float(shape.getHeight()), radiusTop=0.0, radiusBottom=r), _Y_TO_Z.copy()
    if kind == "CapsuleShape":
        return _capsule_mesh(float(shape.getRadius()), float(shape.getHeight())), eye
    if kind == "MeshShape":
        geom = _mesh_geometry(shape.getMeshPath())
        T = np.diag(np.append(np.asarray(shape.getScale(), float), 1.0))
        return geom, T
    raise UnsupportedShapeError(f"shape type {kind}")
