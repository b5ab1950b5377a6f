"""Joint limits: the arm QP's hard bounds and the position-control switch of spec §5.1.

**Bounds for the arm QP** (:func:`velocity_bounds`): over one period Δt the arm velocity v [rad/s]
must keep q_Ad + v Δt inside [a + m, b − m] (m the margin) and |v| ≤ v_max:

    max(−v_max, (a + m − q_Ad)/Δt) ≤ v ≤ min(v_max, (b − m − q_Ad)/Δt)            (6,)

**Limit switching** (:class:`LimitSwitch`): a finger or arm joint that reaches its range minus
``margin`` switches from its force/impedance law to position control, held at the margin point
inside the range; it switches back once its own law's torque points back into the range (it
would leave the limit by itself), with ``release`` [rad] of hysteresis. Position control is the
inertia-scaled PD of :func:`hold_torque`.
"""

from __future__ import annotations

import numpy as np


def velocity_bounds(q_d: np.ndarray, lower: np.ndarray, upper: np.ndarray, margin: float, v_max: np.ndarray,
                    dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(lb, ub) of the arm QP's velocity box (module docstring). Shapes (6,)."""
    lb = np.maximum(-v_max, (lower + margin - q_d) / dt)
    ub = np.minimum(v_max, (upper - margin - q_d) / dt)
    # a desired position already outside the margin: allow only motion back inside
    lb = np.minimum(lb, np.maximum(ub, 0.0))
    ub = np.maximum(ub, np.minimum(lb, 0.0))
    return lb, ub


def hold_gains(inertia: np.ndarray, omega: float, zeta: float = 0.8) -> tuple[np.ndarray, np.ndarray]:
    """PD gains K = I ω², C = 2 ζ I ω per joint (the same bandwidth on every joint)."""
    return inertia * omega ** 2, 2.0 * zeta * inertia * omega


def hold_torque(q, dq, q_hold, K, C, grav) -> np.ndarray:
    """τ = K (q_hold − q) − C q̇ + g(q) [N·m]."""
    return K * (q_hold - q) - C * dq + grav


class LimitSwitch:
    """Per-joint mode switch (module docstring) over the joints ``idx`` of the robot."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, margin: float = np.radians(1.0),
                 release: float = np.radians(0.5)):
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.margin, self.release = margin, release
        self.held = np.zeros(self.lower.shape, bool)
        self.side = np.zeros(self.lower.shape, np.int8)   # −1 lower, +1 upper
        self.q_hold = np.zeros(self.lower.shape)
        self.switches = 0
        self._lo, self._hi = self.lower + margin, self.upper - margin
        self._any_held = False
        self._none = np.zeros(self.lower.shape, bool)

    def update(self, q: np.ndarray, tau_law: np.ndarray) -> np.ndarray:
        """The joints in position mode this tick (bool), given q and the torque their own law
        would apply. ``q_hold`` holds their targets."""
        lo, hi = self._lo, self._hi
        if not self._any_held and (q >= lo).all() and (q <= hi).all():
            return self._none.copy()          # the common case: nothing near a limit, nothing held
        enter_lo = ~self.held & (q < lo)
        enter_hi = ~self.held & (q > hi)
        self.held |= enter_lo | enter_hi
        self.side[enter_lo], self.side[enter_hi] = -1, 1
        self.q_hold[enter_lo], self.q_hold[enter_hi] = lo[enter_lo], hi[enter_hi]
        self.switches += int(enter_lo.sum() + enter_hi.sum())
        # back to the law when it pushes inward, or once well inside
        inward = ((self.side < 0) & (tau_law > 0)) | ((self.side > 0) & (tau_law < 0))
        inside = ((self.side < 0) & (q > lo + self.release)) | ((self.side > 0) & (q < hi - self.release))
        leave = self.held & (inward | inside)
        self.held &= ~leave
        self.side[leave] = 0
        self._any_held = bool(self.held.any())
        return self.held.copy()
