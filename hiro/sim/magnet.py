"""Magnet detachment: a ball whose loop constraint pulls harder than its magnet holds comes off.

Per held finger i, after each step, the force the finger applies on its ball is read from the
seat (DART's seat body force, which carries the ball constraint's impulse, plus the seat's weight),
in the world; its tensile component along u_i = −x_seat (the ball pulled out of the cup, which
opens along the distal link) is compared with the pull-off force. Above it, the ball's
``BallJointConstraint`` is removed from the world and the event (time, finger, contact, tensile
force) is recorded. The controller is not told: its sensor then reads only the finger's own seat.
Re-attachment is out of scope (a ball that came off stays off).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class DetachEvent:
    t: float
    finger: str
    contact: str
    tensile_force: float   # [N]

    def as_json(self) -> dict:
        return {"t": round(self.t, 6), "kind": "magnet_detached", "finger": self.finger, "contact": self.contact,
                "tensile_force_N": round(self.tensile_force, 4)}


class Magnets:
    def __init__(self, asm, pull_off: float, hold_steps: int = 2):
        self.asm = asm
        self.pull_off = float(pull_off)
        self.attached = {f: True for f in asm.assignment}
        self.events: list[DetachEvent] = []
        self.hold_steps = hold_steps
        self._over = {f: 0 for f in asm.assignment}
        self.g = np.asarray(asm.world.getGravity(), float)

    def tensile(self, finger: str) -> float:
        seat = self.asm.hand.seat[finger]
        T = seat.getWorldTransform()
        R = T.rotation()
        f_w = R @ np.asarray(seat.getBodyForce())[3:6] + seat.getMass() * self.g
        return float(f_w @ (-R[:, 0]))

    def check(self, t: float) -> list[DetachEvent]:
        """Remove the constraints of the balls pulled beyond the limit for ``hold_steps`` steps."""
        new = []
        for f, c in self.asm.assignment.items():
            if not self.attached[f]:
                continue
            ten = self.tensile(f)
            self._over[f] = self._over[f] + 1 if ten > self.pull_off else 0
            if self._over[f] >= self.hold_steps:
                self.asm.world.getConstraintSolver().removeConstraint(self.asm.constraints[f])
                self.attached[f] = False
                ev = DetachEvent(t, f, c, ten)
                self.events.append(ev)
                new.append(ev)
        return new
