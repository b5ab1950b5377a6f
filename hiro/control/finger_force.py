"""Finger force control, eq. (25) of the spec (§5.1), per held finger i (3 joints):

    τ_Fi = J_Fiᵀ [ f_di + K1 e_i + K2 ∫ e_i dt ] − K3 q̇_Fi + g_Fi(q),   e_i = f_di − f_i     [N·m], (3,)

J_Fi = D_Fi J_Fi (3×3, Σ_b) the translational Jacobian of the sphere centre, f_di the desired
fingertip force from the distribution [N, Σ_b], f_i the measured one (the sensor reading rotated into
Σ_b, the seat's weight removed), g_Fi the finger's gravity torques from the model (an addition to
eq. 25: the model knows them, the integral does not have to learn them).

Stability bounds measured with the loops closed (``shared/notes/control.md``), checked at
construction: K1 < 1 (through rigid ball joints the sensor sees the commanded force one tick later,
so the force error is multiplied by −K1 each tick), K3 < 2 λ_min(finger inertia)/Δt (explicit
damping; ``k3_bound``). The integral is clamped at ±``i_limit`` [N] per component (anti-windup);
it is reset when a contact is lost. The controller passes as q̇ the contact's motion in the world
(q̇_F + J⁻¹J_A q̇_A) minus its 2 Hz low-pass (``finger.damping_highpass_hz``): K3 then damps the
fast motions the explicit-damping bound is about and not the operator's slow motion, which near
a finger singularity K3 q̇ would resist with a Cartesian damping K3/σ².
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hiro.errors import HiroInputError


class GainError(HiroInputError):
    """A controller gain outside its stability bound or sign."""


@dataclass(frozen=True)
class FingerGains:
    K1: float       # [-] proportional force gain, < 1
    K2: float       # [1/s] integral force gain
    K3: float       # [N·m·s/rad] joint damping, < 2 λ_min / Δt
    i_limit: float  # [N] clamp of K2 ∫e per component


def k3_bound(inertia_min: float, dt: float) -> float:
    """The explicit-damping bound 2 λ_min / Δt [N·m·s/rad]."""
    return 2.0 * inertia_min / dt


class FingerForceControl:
    """Eq. (25) for ``n`` held fingers; state: the force-error integrals (n×3)."""

    def __init__(self, n: int, gains: FingerGains, dt: float, inertia_min: float | None = None):
        if not (0.0 <= gains.K1 < 1.0):
            raise GainError(f"finger K1 = {gains.K1}: must be in [0, 1) (force loop through rigid ball joints)")
        if gains.K2 < 0 or gains.K3 < 0 or gains.i_limit < 0:
            raise GainError(f"finger gains must be >= 0, got K2 = {gains.K2}, K3 = {gains.K3}, i_limit = {gains.i_limit}")
        if inertia_min is not None and gains.K3 >= k3_bound(inertia_min, dt):
            raise GainError(f"finger K3 = {gains.K3} N m s/rad: must be < 2 λ_min/Δt = {k3_bound(inertia_min, dt):.3g}")
        self.n, self.g, self.dt = n, gains, dt
        self.integral = np.zeros((n, 3))   # K2 ∫ e dt [N]
        self._k2dt = gains.K2 * dt
        self.error = np.zeros((n, 3))

    def reset(self, i: int | None = None) -> None:
        if i is None:
            self.integral[:] = 0.0
        else:
            self.integral[i] = 0.0

    def torques(self, Jc: np.ndarray, f_d: np.ndarray, f_meas: np.ndarray, dq: np.ndarray, grav: np.ndarray,
                active: np.ndarray | None = None) -> np.ndarray:
        """τ_F (n×3) [N·m]. Jc (n,3,3), f_d, f_meas (n,3) [N, Σ_b], dq (n,3) [rad/s], grav (n,3) [N·m].
        ``active`` (n,) bool: fingers whose contact is held (others get no force term). ``grav``
        None: the gravity term is left out (the caller adds it)."""
        G = self.g
        e = np.subtract(f_d, f_meas, out=self.error)
        if active is not None:
            e = e * active[:, None]
        I = self.integral
        I += self._k2dt * e
        np.minimum(np.maximum(I, -G.i_limit, out=I), G.i_limit, out=I)   # np.clip, cheaper
        F = f_d + G.K1 * e + I
        if active is not None:
            F = F * active[:, None]
        tau = np.matmul(F[:, None, :], Jc)[:, 0] - G.K3 * dq     # J_Fiᵀ F_i per finger
        return tau if grav is None else tau + grav
