"""The simulated plant behind :class:`hiro.interface.Plant`: HIRO III holding a tool in one DART
world (:func:`hiro.assembly.assemble`, every finger actuated), the magnets, the sensors, the
operator's hand and, optionally, effects the controller's model does not have.

Per period (:meth:`SimPlant.apply`): the commanded torques are clipped to the URDF effort limits,
the joints' viscous friction acts as an explicit torque −d q̇ (DART's implicit joint damping would
lose part of any force held through the loops, ``shared/notes/control.md``; the URDF damping is
set to 0 in the world), a joint friction table (:class:`hiro.friction_table.FrictionTable`, scaled
by ``friction_scale``) acts through DART's joint Coulomb friction (stiction in the constraint
solve), the operator's wrench acts on the tool grip (and the pinch torque on the tool joints),
the world steps, then the magnets are checked (:mod:`hiro.sim.magnet`). :meth:`read` gives the
joint state and the sensor readings (:mod:`hiro.sim.sensor`).

Plant effects (:class:`PlantOptions`): ``friction`` (+ ``friction_scale``), ``sensor_bias`` (5×3 N),
``armature_scale`` on the finger rotors is not offered (the URDF's rotor bodies stay nominal).

``substeps`` N (default 1): the world steps N times per period with h = Δt/N, the command held
(zero-order hold), the viscous friction and the operator's wrench re-evaluated every sub-step.
N = 1 integrates the device at the control period itself: DART's semi-implicit Euler step then
injects no sampling energy into a virtual spring and its own limit K < 4m/Δt² − 2c/Δt decides the
displayable stiffness (``analyses/stiffness_theory.py``); ``hiro stiffness`` uses N = 10.
:meth:`set_operator` attaches the operator and adds its fingertips' mass (``fingertip_mass``) to
the tool's grip body (at that body's centre of mass; their weight is carried by the operator).
"""

from __future__ import annotations

from dataclasses import dataclass

import dartpy as dart
import numpy as np

from hiro.assembly import assemble
from hiro.friction_table import FrictionTable
from hiro.interface import Command, Readings
from hiro.params import load_params, value
from hiro.robot import FINGERS
from hiro.sim.magnet import Magnets
from hiro.sim.sensor import SensorModel

_WORLD = dart.dynamics.Frame.World()


@dataclass
class PlantOptions:
    friction: FrictionTable | None = None
    friction_scale: float = 1.0
    sensor_bias: np.ndarray | None = None
    sensor_noise: float | None = None
    seed: int = 0
    pull_off: float | None = None
    substeps: int = 1


class SimPlant:
    def __init__(self, tool, fingers, operator=None, options: PlantOptions | None = None,
                 params: dict | None = None, dt: float | None = None):
        P = params if params is not None else load_params()
        o = options or PlantOptions()
        self.dt = float(value(P, "control.period")) if dt is None else float(dt)
        self.substeps = int(o.substeps)
        if self.substeps < 1:
            raise ValueError(f"PlantOptions.substeps must be >= 1, got {o.substeps}")
        self.h = self.dt / self.substeps
        self.asm = asm = assemble(tool, fingers, lock_unused=False, time_step=self.h, params=P)
        self.world, self.robot = asm.world, asm.robot
        sk = self.robot
        self.ndof = sk.getNumDofs()
        self.damping = np.array([sk.getDof(i).getDampingCoefficient() for i in range(self.ndof)])
        for i in range(self.ndof):
            sk.getDof(i).setDampingCoefficient(0.0)
        self.effort = np.array([sk.getDof(i).getForceUpperLimit() for i in range(self.ndof)])
        self._neg_effort = -self.effort
        self._g_up = -np.asarray(self.world.getGravity(), float)
        self.rng = np.random.default_rng(o.seed)
        self.sensor = SensorModel(P, self.rng, o.sensor_bias, o.sensor_noise)
        self.magnets = Magnets(asm, value(P, "magnet.pull_off_force") if o.pull_off is None else o.pull_off)
        self.friction = None if o.friction is None else o.friction.scaled(o.friction_scale)
        self._fr_idx = []
        if self.friction is not None:
            names = {sk.getDof(i).getName(): i for i in range(self.ndof)}
            self._fr_idx = [(j, names[j]) for j in self.friction.joints if j in names]
        self.tool_skel = asm.tool_skel
        self.grip = asm.tool.root if asm.tool is not None else None
        self.grip_mass = 0.0
        self.operator = None
        if operator is not None:
            self.set_operator(operator)
        self.k = asm.tool.k if asm.tool is not None else 0
        self.t = 0.0
        self.steps = 0
        self.tau_applied = np.zeros(self.ndof)
        h = asm.hand
        self._seats = [h.seat[f] for f in FINGERS]
        self._bf = np.zeros((5, 6))                  # seat body forces [torque; force], seat frames
        self._bf_by_finger = {f: self._bf[j] for j, f in enumerate(FINGERS)}   # views
        self._bf_step = -1
        # seat → sensor rotation: the fixed joint's (constant; exactly the identity in this URDF)
        self._R_ss = np.array([h.seat[f].getTransform(h.sensor[f]).rotation() for f in FINGERS])
        self._ss_identity = bool(np.array_equal(self._R_ss, np.broadcast_to(np.eye(3), self._R_ss.shape)))
        self._zero3 = np.zeros(3)
        self._empty = np.zeros(0)

    # -- the interface
    def read(self) -> Readings:
        sk = self.robot
        # dartpy returns fresh arrays (Eigen vectors by value): no copies needed
        return Readings(self.t, sk.getPositions(), sk.getVelocities(), self.sensor.read(self.true_forces()))

    def apply(self, cmd: Command) -> None:
        sk = self.robot
        dq = sk.getVelocities()
        tau = np.minimum(np.maximum(cmd.tau, self._neg_effort), self.effort)   # np.clip, cheaper
        self.tau_applied = tau
        if self._fr_idx:
            q = sk.getPositions()
            for j, i in self._fr_idx:
                d = 1 if dq[i] >= 0 else -1
                sk.getDof(i).setCoulombFriction(self.friction.stiction(j, q[i], d))
        for i in range(self.substeps):
            if i:
                dq = sk.getVelocities()
            sk.setForces(tau - self.damping * dq)
            if self.operator is not None and self.grip is not None:
                self._apply_operator(self.t + i * self.h, self.h)
            self.world.step()
        self.t += self.dt
        self.steps += 1
        self._read_seats()
        self.magnets.check(self.t, self._bf_by_finger)

    # -- plant-side truth (never given to the controller)
    def _read_seats(self) -> None:
        """Each seat's body force (6,) after this step, read once for the sensors and the magnets."""
        bf = self._bf
        for j, seat in enumerate(self._seats):
            bf[j] = seat.getBodyForce()
        self._bf_step = self.steps

    def true_forces(self) -> np.ndarray:
        """(5×3) force through each sensor onto its seat, in the sensor frame [N]: the seat's body
        force (seat frame) rotated by the fixed seat→sensor rotation (the identity in this URDF)."""
        if self._bf_step != self.steps:
            self._read_seats()
        F = self._bf[:, 3:6]
        return F.copy() if self._ss_identity else np.matmul(self._R_ss, F[..., None])[..., 0]

    def set_operator(self, operator) -> None:
        """Attach the operator; its fingertips' mass (``operator.p.fingertip_mass`` [kg]) moves with
        the grip body from now on."""
        self.operator = operator
        m = float(getattr(operator.p, "fingertip_mass", 0.0))
        if self.grip is not None and m != self.grip_mass:
            self.grip.setMass(self.grip.getMass() - self.grip_mass + m)
            self.grip_mass = m

    def _apply_operator(self, t: float, h: float):
        b = self.grip
        T = b.getTransform().matrix()               # world (getTransform's default frame)
        V = b.getSpatialVelocity(_WORLD, _WORLD)    # [ω; v] of the grip origin, world
        th = self.tool_skel.getPositions()[6:] if self.k else self._empty
        dth = self.tool_skel.getVelocities()[6:] if self.k else self._empty
        F, M, tau = self.operator.wrench(t, T[:3, 3], V[3:], T[:3, :3], V[:3], th, dth, h)
        if self.grip_mass:
            F = F + self.grip_mass * self._g_up     # the operator carries its fingertips' weight
        b.addExtForce(F, self._zero3, False, True)
        b.addExtTorque(M, False)
        if self.k:
            f = np.zeros(self.tool_skel.getNumDofs())
            f[6:] = tau
            self.tool_skel.setForces(f)

    def loop_error(self) -> float:
        errs = [e for f, e in self.asm.contact_errors().items() if self.magnets.attached[f]]
        return max(errs) if errs else 0.0

    @property
    def events(self) -> list[dict]:
        return [e.as_json() for e in self.magnets.events]

