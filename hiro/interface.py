"""The one interface between the controller and a plant (simulated or, later, the hardware).

Each period the plant gives :class:`Readings` (what a real HIRO III gives: time, joint angles
and velocities, the 3-axis fingertip sensor readings) and takes a :class:`Command` (joint
torques and a mode per joint). A plant is any object with

* ``dt`` [s]: the control period,
* ``read() -> Readings``,
* ``apply(cmd: Command) -> None``: hold these torques during the next period, then advance.

Nothing else crosses: the controller never sees the plant's skeleton, its events (a ball that
came off its magnet shows only in the readings) or its parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

#: Joint modes of :class:`Command`.
TORQUE, POSITION = 0, 1


@dataclass
class Readings:
    t: float                 # [s]
    q: np.ndarray            # (21,) [rad], the URDF's DOF order (hiro.robot joints)
    dq: np.ndarray           # (21,) [rad/s]
    forces: np.ndarray       # (5, 3) [N], fingertip sensor readings in each <finger>_sensor frame,
    #                          FINGERS order, the force the fingertip applies on what it touches


@dataclass
class Command:
    tau: np.ndarray          # (21,) [N·m] joint torques for the next period
    mode: np.ndarray         # (21,) int8: TORQUE (force/impedance law) or POSITION (held at a limit)


class Plant(Protocol):
    dt: float

    def read(self) -> Readings: ...

    def apply(self, cmd: Command) -> None: ...
