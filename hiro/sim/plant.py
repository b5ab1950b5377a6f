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

import numpy as np

from hiro.assembly import assemble
from hiro.friction_table import FrictionTable
from hiro.interface import Command, Readings
from hiro.params import load_params, value
from hiro.robot import FINGERS
from hiro.sim.magnet import Magnets
from hiro.sim.sensor import SensorModel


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

    # -- the interface
    def read(self) -> Readings:
        sk = self.robot
        return Readings(self.t, sk.getPositions().copy(), sk.getVelocities().copy(), self.sensor.read(self.true_forces()))

    def apply(self, cmd: Command) -> None:
        sk = self.robot
        dq = sk.getVelocities()
        tau = np.minimum(np.maximum(cmd.tau, self._neg_effort), self.effort)   # np.clip, cheaper
        self.tau_applied = tau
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
        self.magnets.check(self.t)

    # -- plant-side truth (never given to the controller)
    def true_forces(self) -> np.ndarray:
        """(5×3) force through each sensor onto its seat, in the sensor frame [N]."""
        out = np.empty((5, 3))
        h = self.asm.hand
        for j, f in enumerate(FINGERS):
            seat = h.seat[f]
            R_ss = h.sensor[f].getWorldTransform().rotation().T @ seat.getWorldTransform().rotation()
            out[j] = R_ss @ np.asarray(seat.getBodyForce())[3:6]
        return out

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
        T = b.getWorldTransform()
        x, R = T.translation(), T.rotation()
        w, v = np.asarray(b.getAngularVelocity()), np.asarray(b.getLinearVelocity())  # world
        th = self.tool_skel.getPositions()[6:] if self.k else np.zeros(0)
        dth = self.tool_skel.getVelocities()[6:] if self.k else np.zeros(0)
        F, M, tau = self.operator.wrench(t, x, v, R, w, th, dth, h)
        if self.grip_mass:
            F = F + self.grip_mass * self._g_up     # the operator carries its fingertips' weight
        b.addExtForce(F, np.zeros(3), False, True)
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

