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
        self._lo_l, self._hi_l = self._lo.tolist(), self._hi.tolist()
        self._any_held = False
        self._none = np.zeros(self.lower.shape, bool)
        self._none.flags.writeable = False

    def ignore(self, idx) -> None:
        """Joints ``idx`` are not switched from now on (never held here): an unused finger, which
        is position-controlled at its posture anyway. Their margins become ±inf."""
        idx = np.atleast_1d(np.asarray(idx, int))
        self._lo[idx], self._hi[idx] = -np.inf, np.inf
        self._lo_l, self._hi_l = self._lo.tolist(), self._hi.tolist()
        self.held[idx], self.side[idx] = False, 0
        self._any_held = bool(self.held.any())

    @property
    def any_held(self) -> bool:
        """Some joint was in position mode after the last :meth:`update`."""
        return self._any_held

    def update(self, q: np.ndarray, tau_law: np.ndarray) -> np.ndarray:
        """The joints in position mode this tick (bool), given q and the torque their own law
        would apply. ``q_hold`` holds their targets."""
        lo, hi = self._lo, self._hi
        if not self._any_held and (q >= lo).all() and (q <= hi).all():
            return self._none                 # the common case: nothing near a limit, nothing held (read-only)
        held, side, rel = self.held, self.side, self.release
        # entering (a loop over the few joints outside the margins: cheaper than masks over all 21)
        for i in np.flatnonzero((q < lo) | (q > hi)).tolist():
            if held[i]:
                continue
            held[i] = True
            qi = float(q[i])
            if qi < self._lo_l[i]:
                side[i], self.q_hold[i] = -1, lo[i]
                self.switches += 1
            if qi > self._hi_l[i]:
                side[i], self.q_hold[i] = 1, hi[i]
                self.switches += 1
        # back to the law when it pushes inward, or once well inside (the same comparisons as the
        # vectorised form, in Python floats over the held joints)
        any_held = False
        for i in np.flatnonzero(held).tolist():
            s, t, qi = int(side[i]), float(tau_law[i]), float(q[i])
            if (s < 0 and (t > 0 or qi > self._lo_l[i] + rel)) or (s > 0 and (t < 0 or qi < self._hi_l[i] - rel)):
                held[i] = False
                side[i] = 0
            else:
                any_held = True
        self._any_held = any_held
        return held.copy()
