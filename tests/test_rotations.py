"""hiro.rotations (on scipy's Rotation) against elementary rotation matrices written out here."""

from __future__ import annotations

import numpy as np

from hiro import rotations


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_rpy_is_the_urdf_convention_and_quaternions_round_trip():
    rng = np.random.default_rng(7)
    for r, p, y in rng.uniform(-3, 3, (20, 3)):
        R = rotations.from_rpy([r, p, y])
        np.testing.assert_allclose(R, _rz(y) @ _ry(p) @ _rx(r), atol=1e-12)
        q = rotations.quat_xyzw(R)
        np.testing.assert_allclose(rotations.from_quat_xyzw(q), R, atol=1e-12)
        np.testing.assert_allclose(rotations.from_quat_wxyz(np.r_[q[3], q[:3]] * 2.5), R, atol=1e-12)


def test_exp_is_rodrigues_and_skew_is_the_cross_product():
    rng = np.random.default_rng(8)
    for w, b in zip(rng.normal(size=(10, 3)), rng.normal(size=(10, 3))):
        np.testing.assert_allclose(rotations.skew(w) @ b, np.cross(w, b), atol=1e-12)
        K, th = rotations.skew(w / np.linalg.norm(w)), np.linalg.norm(w)
        np.testing.assert_allclose(rotations.exp(w), np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K, atol=1e-12)
    np.testing.assert_allclose(rotations.exp([0.0, 0.0, 0.3]), _rz(0.3), atol=1e-12)


def test_y_onto_turns_y_onto_each_direction():
    rng = np.random.default_rng(9)
    d = rng.normal(size=(50, 3))
    d = np.vstack([d / np.linalg.norm(d, axis=1, keepdims=True), [[0, 1, 0], [0, -1, 0], [1e-15, -1, 0]]])
    R = rotations.from_quat_xyzw(rotations.y_onto(d))
    np.testing.assert_allclose(R @ np.array([0.0, 1.0, 0.0]), d, atol=1e-9)
