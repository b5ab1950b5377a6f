"""Assembly: HIRO III holding a tool, as one DART world with loop closures (spec §1.3, §3).

Steps (:func:`assemble`):

1. load HIRO III (generated URDF) with its base welded to the world, and the arm in its nominal
   pose (``params/hiro3.toml`` ``arm.nominal_deg``);
2. load the tool (URDF + sidecar) with a FreeJoint root at ᵂT_tool = ᵂT_b ᵇT_tool, its joints at
   their nominal values and their springs/dampers from the sidecar;
3. solve each assigned finger's IK so its sphere seat reaches its contact sphere, within the
   joint limits (:class:`~hiro.errors.UnreachableError` says which contact, which finger, and by
   how much it misses); unused fingers are held straight (q = 0, DART actuator LOCKED);
4. set the state once, then close each loop with a ``BallJointConstraint`` at the sphere centre
   (the passive spherical joint; ERP raised to 0.2 so the soft constraint does not drift).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import dartpy as dart
import numpy as np

from hiro.errors import HiroInputError, UnreachableError
from hiro.ik import IKResult, solve_finger_ik
from hiro.kinematics import Hand, ToolKinematics, J_CF, check_finger
from hiro.model import load_skeleton
from hiro.params import load_params, value
from hiro.robot import ARM_JOINTS, FINGERS, hiro_urdf_path
from hiro.tooldesc import ToolSpec, load_tool

DEFAULT_ERP = 0.2


def load_robot(params: dict | None = None, arm_q=None):
    """The HIRO III skeleton with the arm at ``arm_q`` (rad; default: the nominal pose) and the
    fingers straight."""
    P = params if params is not None else load_params()
    sk = load_skeleton(hiro_urdf_path(), name="hiro3")
    q = np.zeros(sk.getNumDofs())
    arm = np.radians(value(P, "arm.nominal_deg")) if arm_q is None else np.asarray(arm_q, float)
    for j, a in zip(ARM_JOINTS, arm):
        q[sk.getDof(j).getIndexInSkeleton()] = a
    sk.setPositions(q)
    return sk


def parse_fingers(fingers, contacts: list[str]) -> dict[str, str]:
    """finger → contact from ``None`` (thumb, index, middle on contact_1..3), a list or comma string of
    fingers (taken in contact order), or a dict."""
    if fingers is None:
        fingers = list(FINGERS[: len(contacts)])
    if isinstance(fingers, str):
        fingers = [s.strip() for s in fingers.split(",") if s.strip()]
    if isinstance(fingers, dict):
        mapping = dict(fingers)
    else:
        fingers = list(fingers)
        if len(fingers) > len(contacts):
            raise HiroInputError(f"--fingers: {len(fingers)} fingers given but the tool has only {len(contacts)} contacts")
        mapping = dict(zip(fingers, contacts))
    if len(set(mapping.values())) != len(mapping):
        raise HiroInputError("--fingers: two fingers assigned to the same contact")
    for f, c in mapping.items():
        check_finger(f)
        if c not in contacts:
            raise HiroInputError(f"--fingers: contact {c!r} is not on the tool (it has {', '.join(contacts)})")
    if len(mapping) < 1:
        raise HiroInputError("--fingers: no finger given")
    return mapping


@dataclass
class Assembly:
    """HIRO III + a tool in one DART world. ``pairs`` is [(finger, contact)] in contact order."""

    world: object
    robot: object
    hand: Hand
    tool_spec: ToolSpec | None
    tool_skel: object | None
    tool: ToolKinematics | None
    assignment: dict[str, str]
    ik: dict[str, IKResult]
    constraints: dict[str, object] = field(default_factory=dict)

    @property
    def pairs(self) -> list[tuple[str, str]]:
        return sorted(self.assignment.items(), key=lambda fc: self.tool_spec.contacts.index(fc[1]))

    @property
    def fingers(self) -> list[str]:
        return [f for f, _ in self.pairs]

    @property
    def contacts(self) -> list[str]:
        return [c for _, c in self.pairs]

    def contact_errors(self) -> dict[str, float]:
        """‖seat − sphere centre‖ per finger [m]."""
        return {f: float(np.linalg.norm(self.hand.seat_world(f) - self.tool.bodies[c].getWorldTransform().translation()))
                for f, c in self.pairs}

    def loop_error(self) -> float:
        """The largest loop-closure error [m]."""
        errs = self.contact_errors()
        return max(errs.values()) if errs else 0.0

    def D_tool(self) -> np.ndarray:
        return self.tool.D_tool(self.contacts)

    def J_CF(self) -> np.ndarray:
        return J_CF(self.hand, self.fingers)

    def sensor_forces(self) -> dict[str, np.ndarray]:
        """Fingertip force-sensor readings, ``<finger>_sensor`` → (3,) [N] in the sensor frame: the
        force transmitted through the sensor to the sphere seat, i.e. the force the finger applies
        on the tool (DART's body force of the seat, which includes the constraint impulses)."""
        return {f"{f}_sensor": np.asarray(self.hand.seat[f].getBodyForce())[3:6].copy() for f in FINGERS}

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.world.step()


def assemble(tool: str | Path | ToolSpec | None = "knife", fingers=None, *, pose: np.ndarray | None = None,
             arm_q=None, tool_joints=None, time_step: float | None = None,
             gravity=(0.0, 0.0, -9.81), erp: float = DEFAULT_ERP, lock_unused: bool = True,
             params: dict | None = None) -> Assembly:
    """Build the assembled world (see the module docstring).

    ``pose``: ᵇT_tool (4×4), default the sidecar's nominal pose. ``tool_joints``: tool joint values
    (default nominal). ``fingers``: see :func:`parse_fingers`. ``tool=None`` gives HIRO alone.
    """
    P = params if params is not None else load_params()
    dt = float(value(P, "control.period")) if time_step is None else float(time_step)
    if not dt > 0:
        raise HiroInputError(f"time step must be > 0, got {dt}")
    robot = load_robot(P, arm_q)
    hand = Hand(robot)
    world = dart.simulation.World()
    world.setGravity(np.asarray(gravity, float))
    world.setTimeStep(dt)
    spec = tool if isinstance(tool, ToolSpec) or tool is None else load_tool(tool)
    assignment: dict[str, str] = {}
    ik: dict[str, IKResult] = {}
    tool_skel = tk = None
    if spec is not None:
        assignment = parse_fingers(fingers, spec.contacts)
        tool_skel = spec.skeleton()
        tk = ToolKinematics(tool_skel, spec.contacts, hand)
        tk.set_pose_base(spec.pose if pose is None else pose, tool_joints)
        for f, c in sorted(assignment.items(), key=lambda fc: spec.contacts.index(fc[1])):
            target = tk.contact_base(c)
            r = solve_finger_ik(hand, f, target)
            if not r.reached:
                raise UnreachableError(
                    f"{spec.urdf.name}: {c} at {np.round(target * 1000, 1).tolist()} mm (hand base) is unreachable "
                    f"by the {f}: the closest the {f} gets within its joint limits is {r.distance * 1000:.1f} mm away",
                    contact=c, finger=f, distance=r.distance)
            ik[f] = r
    for f in FINGERS:
        if f not in assignment:
            hand.set_q(f, np.zeros(3))
            if lock_unused:
                for j in (f"{f}_j1", f"{f}_j2", f"{f}_j3"):
                    robot.getJoint(j).setActuatorType(dart.dynamics.ActuatorType.LOCKED)
    for i in range(robot.getNumJoints()):
        robot.getJoint(i).setLimitEnforcement(True)
    world.addSkeleton(robot)
    constraints = {}
    if spec is not None:
        world.addSkeleton(tool_skel)
        solver = world.getConstraintSolver()
        for f, c in assignment.items():
            con = dart.constraint.BallJointConstraint(hand.seat[f], tk.bodies[c], hand.seat_world(f))
            con.setErrorReductionParameter(erp)
            solver.addConstraint(con)
            constraints[f] = con
    return Assembly(world, robot, hand, spec, tool_skel, tk, assignment, ik, constraints)
