"""Magnet detachment: a ball whose loop constraint pulls harder than its magnet holds comes off.

Per held finger i, after each step, the force the finger applies on its ball is read from the
seat (DART's seat body force, which carries the ball constraint's impulse, plus the seat's weight),
in the world; its tensile component along u_i = −x_seat (the ball pulled out of the cup, which
opens along the distal link), −F_x − m g·x_seat with F in the seat frame, is compared with the
pull-off force. Above it, the ball's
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
        # per finger: the seat body and its weight [N, world] (constant)
        self._seat = {f: (asm.hand.seat[f], asm.hand.seat[f].getMass() * self.g) for f in asm.hand.seat}
        self._held = [(f, c, self._seat[f][0], self._seat[f][1].tolist()) for f, c in asm.assignment.items()]

    def tensile(self, finger: str, body_force: np.ndarray | None = None) -> float:
        """The tensile force [N] on the ball of ``finger``: f_w · u with f_w = R F + m g (the seat's
        body force F rotated into the world, plus its weight) and u = −x_seat, i.e.
        −F_x − m g · x_seat (RᵀR = I). ``body_force``: the seat's 6-vector if already read."""
        seat, weight = self._seat[finger]
        M = seat.getTransform().matrix()
        F = seat.getBodyForce() if body_force is None else body_force
        wx, wy, wz = weight.tolist()
        return -(float(F[3]) + wx * float(M[0, 0]) + wy * float(M[1, 0]) + wz * float(M[2, 0]))

    def check(self, t: float, body_forces: dict | None = None) -> list[DetachEvent]:
        """Remove the constraints of the balls pulled beyond the limit for ``hold_steps`` steps.
        ``body_forces``: finger → the seat's body force (6,) already read after this step."""
        new = []
        for f, c, seat, (wx, wy, wz) in self._held:
            if not self.attached[f]:
                continue
            M = seat.getTransform().matrix()
            F = seat.getBodyForce() if body_forces is None else body_forces[f]
            x0, x1, x2 = M[:3, 0].tolist()
            ten = -(float(F[3]) + wx * x0 + wy * x1 + wz * x2)
            self._over[f] = self._over[f] + 1 if ten > self.pull_off else 0
            if self._over[f] >= self.hold_steps:
                self.asm.world.getConstraintSolver().removeConstraint(self.asm.constraints[f])
                self.attached[f] = False
                ev = DetachEvent(t, f, c, ten)
                self.events.append(ev)
                new.append(ev)
        return new
