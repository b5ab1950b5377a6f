"""Rotations: one module, on :class:`scipy.spatial.transform.Rotation`.

Conventions used across the project:

* ``rpy`` (roll, pitch, yaw) [rad] is the URDF convention R = Rz(yaw)·Ry(pitch)·Rx(roll), i.e.
  extrinsic x-y-z (scipy's lower-case ``"xyz"``).
* Quaternions are ``wxyz`` in the tool sidecars (``quaternion_wxyz``) and ``xyzw`` in three.js /
  meshcat tracks (scipy's default order).
* ``exp(w)`` is the rotation by |w| [rad] about w/|w| (Rodrigues), R = exp([w×]).

Arrays: a matrix is (3, 3), a batch (n, 3, 3); vectors (3,) or (n, 3); quaternions (4,) or (n, 4).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["Rotation", "skew", "exp", "from_rpy", "from_quat_wxyz", "quat_xyzw", "from_quat_xyzw",
           "y_onto"]


def skew(a) -> np.ndarray:
    """[a×] (3×3) such that [a×] b = a × b."""
    x, y, z = a
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def exp(w) -> np.ndarray:
    """R = exp([w×]) (3×3), w a rotation vector [rad]; (n, 3) gives (n, 3, 3)."""
    return Rotation.from_rotvec(np.asarray(w, float)).as_matrix()


def from_rpy(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (3×3), the URDF convention; ``rpy`` in rad."""
    return Rotation.from_euler("xyz", np.asarray(rpy, float)).as_matrix()


def from_quat_wxyz(wxyz) -> np.ndarray:
    """R (3×3) of a quaternion w, x, y, z (normalised here; must not be zero)."""
    return Rotation.from_quat(np.asarray(wxyz, float), scalar_first=True).as_matrix()


def from_quat_xyzw(xyzw) -> np.ndarray:
    """R (3×3 or n×3×3) of quaternions x, y, z, w (three.js order)."""
    return Rotation.from_quat(np.asarray(xyzw, float)).as_matrix()


def quat_xyzw(R) -> np.ndarray:
    """Unit quaternions x, y, z, w (three.js order) of rotation matrices (3×3 → (4,), n×3×3 → (n, 4))."""
    return Rotation.from_matrix(np.asarray(R, float)).as_quat()


def y_onto(d) -> np.ndarray:
    """Quaternions (n, 4) x, y, z, w of the shortest rotations taking +y onto the unit vectors
    ``d`` (n, 3); for d = −y a half turn about x."""
    d = np.atleast_2d(np.asarray(d, float))
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(np.broadcast_to(y, d.shape), d)
    s = np.linalg.norm(axis, axis=1)
    angle = np.arctan2(s, d @ y)
    unit = np.where(s[:, None] > 1e-12, axis / np.maximum(s, 1e-300)[:, None], [1.0, 0.0, 0.0])
    return Rotation.from_rotvec(unit * angle[:, None]).as_quat()
