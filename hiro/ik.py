"""Finger inverse kinematics: the joint angles that put a finger's sphere seat on a point.

Each HIRO finger has three joints and the passive spherical joint leaves only the seat position
to match, so the problem is square: find q ∈ [a, b] with C(q) = p (Σ_b, metres). Solved by
damped Gauss-Newton on DART's forward kinematics and seat Jacobian (``Hand.contact_jacobian``),
projected onto the joint box, from a few seeds; the best solution over the seeds is returned
with its remaining distance, so "unreachable by 4.2 mm" can be said.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hiro.kinematics import Hand

#: a contact counts as reached when the seat is within this distance of it [m]
REACH_TOL = 1e-6


_EYE3 = np.eye(3)


def _solve3(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x = A⁻¹ b for a 3×3 A by Cramer's rule in scalars (no LAPACK call on the hot path)."""
    (a, b_, c), (d, e, f), (g, h, i) = A.tolist()
    x, y, z = b.tolist()
    co0, co1, co2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co0 + b_ * co1 + c * co2
    if det == 0.0:
        return np.linalg.lstsq(A, b, rcond=None)[0]
    return np.array([
        co0 * x + (c * h - b_ * i) * y + (b_ * f - c * e) * z,
        co1 * x + (a * i - c * g) * y + (c * d - a * f) * z,
        co2 * x + (b_ * g - a * h) * y + (a * e - b_ * d) * z,
    ]) / det


@dataclass
class IKResult:
    finger: str
    q: np.ndarray          # (3,) rad
    distance: float        # remaining ‖C(q) − p‖ [m]
    reached: bool
    at_limit: bool         # some joint sits on its limit (within 1e-6 rad)
    J: np.ndarray          # D_Fi J_Fi at q (3×3) [m/rad]

    @property
    def sigma_min(self) -> float:
        """σ_min of D_Fi J_Fi at q [m/rad]: distance to a finger singularity."""
        return float(np.linalg.svd(self.J, compute_uv=False)[-1])


def solve_finger_ik(hand: Hand, finger: str, p_base, *, q0=None, tol: float = 1e-11, max_iter: int = 40,
                    seeds: int = 3) -> IKResult:
    """Joint angles of ``finger`` placing its sphere seat at ``p_base`` (Σ_b, m) within the joint
    limits. ``q0`` warm-starts; the other seeds are the mid-range posture and a flexed one.
    Leaves the finger at the returned angles."""
    lo, hi = hand.lower[finger], hand.upper[finger]
    p = np.asarray(p_base, float)
    mid = 0.5 * (lo + hi)
    seed_list = []
    if q0 is not None:
        seed_list.append(np.clip(np.asarray(q0, float), lo, hi))
    seed_list += [mid, lo + 0.25 * (hi - lo), lo + np.array([0.5, 0.7, 0.75]) * (hi - lo)]
    seed_list = seed_list[: seeds + (q0 is not None)]
    best = None
    for q in seed_list:
        q = q.copy()
        lam = 1e-6
        hand.set_q(finger, q)
        e = p - hand.seat_base(finger)
        err = math.sqrt(float(e @ e))
        for _ in range(max_iter):
            if err < tol:
                break
            J = hand.contact_jacobian(finger)
            dq = _solve3(J.T @ J + lam * _EYE3, J.T @ e)
            q_new = np.clip(q + dq, lo, hi)
            hand.set_q(finger, q_new)
            e_new = p - hand.seat_base(finger)
            err_new = math.sqrt(float(e_new @ e_new))
            if err_new < err:
                q, e, err = q_new, e_new, err_new
                lam = max(lam * 0.1, 1e-9)
            else:
                lam *= 10.0
                hand.set_q(finger, q)
                if lam > 1e3:
                    break
        if best is None or err < best[1]:
            best = (q, err)
        if err < tol:
            break
    q, err = best
    hand.set_q(finger, q)
    at_limit = bool(np.any(q - lo < 1e-6) or np.any(hi - q < 1e-6))
    return IKResult(finger, q, err, err < REACH_TOL, at_limit, hand.contact_jacobian(finger))
