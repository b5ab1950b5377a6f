"""The operator: a hand impedance holding the tool's grip and following a reference motion.

Translational (world frame), a hand mass m_h between the operator's arm and the grip::

    m_h ẍ_h = K_a (x_r − x_h) + B_a (ẋ_r − ẋ_h) − F_g
    F_g     = K_g (x_h − x_t) + B_g (ẋ_h − ẋ_t)          the hand's force on the tool grip [N]

x_r the reference (the motion the operator means to make), x_h the hand, x_t the grip (the tool
frame origin). Rotational, a spring-damper to the reference orientation (no hand inertia)::

    M_g = K_r rotvec(R_r R_tᵀ) − B_r ω_t                                               [N·m]

and, for a tool with joints (the tweezers' hinge), a pinch impedance on each joint value θ::

    τ_g = K_p (θ_r − θ) + B_p (θ̇_r − θ̇)                                                [N·m]

The operator's fingertips (``fingertip_mass`` [kg]) move with the grip: the plant adds their mass
to the tool's grip body (:meth:`hiro.sim.plant.SimPlant.set_operator`); K_g, B_g are then the
fingertips' pad-and-finger impedance to the hand (Hajian & Howe 1997 measured a fingertip as a
4-9 g mass with 1-4 N·s/m and 60-550 N/m to the hand, rising with grip force [recollection]).
The force the operator **feels** is the tool's force on the hand, −F_g (and −τ_g on the pinch).
The hand mass is integrated semi-implicitly with the plant's step. The parameters are
placeholders (``params/control.toml`` ``[operator]``, ``assumed``): the order of magnitude of
a relaxed human grip (hand ≈ 0.3 kg, grip stiffness ≈ 1-3 kN/m), not measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class HandParams:
    mass: float       # [kg]
    K_arm: float      # [N/m]
    B_arm: float      # [N s/m]
    K_grip: float     # [N/m]
    B_grip: float     # [N s/m]
    K_rot: float      # [N m/rad]
    B_rot: float      # [N m s/rad]
    K_pinch: float    # [N m/rad]
    B_pinch: float    # [N m s/rad]
    fingertip_mass: float = 0.0   # [kg] the fingertips holding the grip, moving rigidly with it


@dataclass
class Reference:
    p: np.ndarray           # (3,) [m] world
    v: np.ndarray           # (3,) [m/s]
    R: np.ndarray           # (3,3)
    theta: np.ndarray       # (k,) [rad]
    dtheta: np.ndarray      # (k,) [rad/s]


class Operator:
    def __init__(self, params: HandParams, reference: Callable[[float], Reference], x0: np.ndarray):
        self.p = params
        self.reference = reference
        self.x_h = np.asarray(x0, float).copy()
        self.v_h = np.zeros(3)
        self.F_grip = np.zeros(3)
        self.M_grip = np.zeros(3)
        self.tau_pinch = np.zeros(0)

    def wrench(self, t: float, x_t, v_t, R_t, w_t, theta, dtheta, dt: float):
        """(F_g, M_g, τ_g) the hand applies on the tool this step, and the hand's own state advanced."""
        P, r = self.p, self.reference(t)
        F_g = P.K_grip * (self.x_h - x_t) + P.B_grip * (self.v_h - v_t)
        F_a = P.K_arm * (r.p - self.x_h) + P.B_arm * (r.v - self.v_h)
        self.v_h = self.v_h + dt * (F_a - F_g) / P.mass
        self.x_h = self.x_h + dt * self.v_h
        rot = rotvec(r.R @ np.asarray(R_t).T)
        M_g = P.K_rot * rot - P.B_rot * np.asarray(w_t)
        tau = P.K_pinch * (r.theta - theta) + P.B_pinch * (r.dtheta - dtheta)
        self.F_grip, self.M_grip, self.tau_pinch = F_g, M_g, np.atleast_1d(tau)
        return F_g, M_g, self.tau_pinch

    @property
    def felt_force(self) -> np.ndarray:
        """The tool's force on the hand [N], world."""
        return -self.F_grip

    @property
    def felt_pinch(self) -> np.ndarray:
        return -self.tau_pinch


def rotvec(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis × angle) of a rotation matrix (log map), for angles below π.
    (Python floats: nine numbers, cheaper than numpy calls.)"""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    c = max(-1.0, min(1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    th = math.acos(c)
    k = 0.5 if th < 1e-6 else th / (2.0 * math.sin(th))
    return np.array([k * (r21 - r12), k * (r02 - r20), k * (r10 - r01)])
