"""Friction compensation (seeds 000 and 001): a feed-forward torque from a position-dependent
look-up table (:class:`hiro.friction_table.FrictionTable`, binary search), per joint and direction.

Per joint, each tick (seed 001's rule):

* **direction**: a motion is detected when |q̇| > ``v_detect``; the direction is sign(q̇). The
  compensation stays on in that direction while the joint keeps still for less than
  ``hold_off`` = 100 ms, and is switched off once it has been still for longer;
* **magnitude**: τ_s(q, direction) from the table, 60 % of it at zero velocity, rising linearly
  with |q̇| to the full value at ``v_full``, constant above:
  τ_ff = direction · τ_s · (0.6 + 0.4 min(1, |q̇|/v_full)).

Off by default; the experiments enable it with ``--friction-comp FILE``.
"""

from __future__ import annotations

import numpy as np

from hiro.friction_table import FrictionTable

ZERO_VELOCITY_SHARE = 0.6
HOLD_OFF = 0.100  # s


class FrictionCompensation:
    def __init__(self, table: FrictionTable, dof_index: dict[str, int], dt: float, *, v_detect: float = 0.01,
                 v_full: float = 0.2, hold_off: float = HOLD_OFF):
        self.table = table
        self.joints = [j for j in table.joints if j in dof_index]
        self.idx = np.array([dof_index[j] for j in self.joints], int)
        self.dt, self.v_detect, self.v_full, self.hold_off = dt, v_detect, v_full, hold_off
        self.direction = np.zeros(len(self.joints), int)
        self.still = np.zeros(len(self.joints))   # time since the last detected motion [s]
        self.out = np.zeros(0)

    def torque(self, q: np.ndarray, dq: np.ndarray, ndof: int) -> np.ndarray:
        """The feed-forward (ndof,) [N m] for this tick."""
        tau = np.zeros(ndof)
        for k, (j, i) in enumerate(zip(self.joints, self.idx)):
            v = dq[i]
            if abs(v) > self.v_detect:
                self.direction[k] = 1 if v > 0 else -1
                self.still[k] = 0.0
            else:
                self.still[k] += self.dt
                if self.still[k] > self.hold_off:
                    self.direction[k] = 0
            d = self.direction[k]
            if d:
                ts = self.table.stiction(j, q[i], d)
                tau[i] = d * ts * (ZERO_VELOCITY_SHARE + (1 - ZERO_VELOCITY_SHARE) * min(1.0, abs(v) / self.v_full))
        return tau
