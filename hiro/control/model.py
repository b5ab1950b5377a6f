"""The controller's own model: a DART skeleton of HIRO III and one of the tool, nominal parameters.

:class:`ControlModel` is built once from the URDFs (through :func:`hiro.assembly.assemble`, whose
world is never stepped) and updated each tick from the readings only (:meth:`update`): joint
angles → the tool pose by closed-chain forward kinematics (for a rigid tool held at three
spheres the frame the three seats span, Kabsch for more, Gauss-Newton on eqs. 17-18 with joints), then, in a fixed order into preallocated arrays, everything the tick
needs:

* ``R_wb`` (3×3), Σ_b in the world; ``D_tool`` (3n×(6+k)) in Σ_b (eqs. 12/23);
* per held finger i: ``Jc[i]`` = D_Fi J_Fi (3×3, Σ_b), the seat's world linear Jacobian over the
  finger's joints ``Jw[i]`` (3×3), its joint axes ``Zw[i]`` (3×3, world) and over the arm
  ``JA[i]`` (3×6, world);
* ``g`` (21,) the robot's gravity torques [N·m] (DART ``getGravityForces``: M q̈ + c + g = τ);
* ``Q_grav`` (6+k,) the tool's gravity as a generalised force on v_tool = [ᵇṗ, ᵇω, θ̇]: Sᵀ(−g_tool);
* ``v_tool`` (6+k,) from the finger velocities, v_tool = D_tool⁺ J_CF q̇_F (closure, eq. 12);
* the sensor-to-Σ_b rotations and seat weights that turn readings into fingertip forces;
* ``pull_dirs`` (n×3, Σ_b): −x of each seat, the direction along which a force on the ball pulls
  it out of the magnet's cup (the cup opens along the distal link, +x of ``<finger>_seat``).
"""

from __future__ import annotations

import dartpy as dart
import numpy as np

from hiro.assembly import assemble
from hiro.kinematics import kabsch, tool_forward_kinematics
from hiro.params import load_params, value
from hiro.robot import ARM_JOINTS, FINGERS

WORLD = dart.dynamics.Frame.World()


class ControlModel:
    """The model skeletons and the per-tick reads (module docstring)."""

    def __init__(self, tool="knife", fingers=None, params: dict | None = None):
        self.params = P = params if params is not None else load_params()
        self.asm = assemble(tool, fingers, lock_unused=False, params=P)
        self.robot, self.hand, self.tool = self.asm.robot, self.asm.hand, self.asm.tool
        self.spec = self.asm.tool_spec
        self.pairs = self.asm.pairs
        self.fingers = [f for f, _ in self.pairs]
        self.contacts = [c for _, c in self.pairs]
        self.n = len(self.fingers)
        self.n_tool = self.tool.n
        self.k = self.tool.k
        sk = self.robot
        self.ndof = sk.getNumDofs()
        self.names = [sk.getDof(i).getName() for i in range(self.ndof)]
        self.arm = np.array([sk.getDof(j).getIndexInSkeleton() for j in ARM_JOINTS])
        self.arm_slice = slice(int(self.arm[0]), int(self.arm[0]) + 6) if np.array_equal(
            self.arm, np.arange(self.arm[0], self.arm[0] + 6)) else self.arm
        self.fdofs = [self.hand.dofs[f] for f in self.fingers]
        self.free = [f for f in FINGERS if f not in self.fingers]
        self.fidx = np.array(self.fdofs)                       # (n, 3) dof indices of the held fingers
        # contiguous dof ranges read as views (the URDF lists each finger's three joints in a row)
        self.fslices = [slice(int(i[0]), int(i[0]) + 3) if np.array_equal(i, np.arange(i[0], i[0] + 3)) else i
                        for i in self.fdofs]
        self.lower = np.array([sk.getDof(i).getPositionLowerLimit() for i in range(self.ndof)])
        self.upper = np.array([sk.getDof(i).getPositionUpperLimit() for i in range(self.ndof)])
        self.effort = np.array([sk.getDof(i).getForceUpperLimit() for i in range(self.ndof)])
        self.vel_limit = np.array([sk.getDof(i).getVelocityUpperLimit() for i in range(self.ndof)])
        self.flo, self.fhi = self.lower[self.fidx], self.upper[self.fidx]
        self.inertia0 = np.diag(sk.getMassMatrix()).copy()
        self.q0 = sk.getPositions().copy()
        self.L = float(value(P, "finger.l1")) + float(value(P, "finger.l2"))
        self.seat_mass = {f: self.hand.seat[f].getMass() for f in FINGERS}
        self.gw = np.array([0.0, 0.0, -9.81])
        self.finger_index = {f: i for i, f in enumerate(FINGERS)}
        # preallocated per-tick quantities
        n = self.n
        self.Jc = np.zeros((n, 3, 3))
        self.Jw = np.zeros((n, 3, 3))
        self.Zw = np.zeros((n, 3, 3))
        self.JA = np.zeros((n, 3, 6))
        self.pull_dirs = np.zeros((n, 3))
        self.seat_w = np.zeros((n, 3))
        self.D_tool = np.zeros((3 * n, self.n_tool))
        self.Q_grav = np.zeros(self.n_tool)
        self.v_tool = np.zeros(self.n_tool)
        self.g = np.zeros(self.ndof)
        self.R_wb = np.eye(3)
        self.p_wb = np.zeros(3)
        self.fk_residual = 0.0
        self._points: dict = {}
        # rigid tool: the sphere centres in the tool frame, for a closed-form (Kabsch) registration
        self.rigid = self.k == 0
        self.P_tool = np.array([tool_c for tool_c in (self.tool.contact_in_tool(c) for c in self.contacts)])
        self.seat_bodies = [self.hand.seat[f] for f in self.fingers]
        self.contact_bodies = [self.tool.bodies[c] for c in self.contacts]
        R_ss = [self.hand.sensor[f].getWorldTransform().rotation().T @ self.hand.seat[f].getWorldTransform().rotation()
                for f in self.fingers]
        self.R_sensor_seat = np.array(R_ss)                   # seat frame → sensor frame (fixed)
        self.R_ws_held = np.zeros((self.n, 3, 3))
        self._Rs = np.zeros((self.n, 3, 3))
        self._R_seat_sensor = np.ascontiguousarray(np.swapaxes(self.R_sensor_seat, 1, 2))
        self._F_tool_inv = _frame(self.P_tool).T if self.n == 3 else None
        self.sensor_rows = np.array([FINGERS.index(f) for f in self.fingers])
        self.seat_m = np.array([self.seat_mass[f] for f in self.fingers])

    # -- per tick
    def update(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Set the model to the measured joint state and read everything the tick needs."""
        sk, hand, tool = self.robot, self.hand, self.tool
        sk.setPositions(q)
        sk.setVelocities(dq)
        Tb = hand.base.getWorldTransform().matrix()
        hand.T_wb, hand.R_wb, hand.p_wb = Tb, Tb[:3, :3], Tb[:3, 3]     # what Hand.refresh_base does
        self.R_wb, self.p_wb = hand.R_wb, hand.p_wb
        Rs = self._Rs
        for i, seat in enumerate(self.seat_bodies):
            M = seat.getWorldTransform().matrix()
            Rs[i] = M[:3, :3]
            self.seat_w[i] = M[:3, 3]
            J = sk.getJacobian(seat, WORLD)          # 6×21, rows [ω; v]
            sl = self.fslices[i]
            self.Jw[i] = J[3:, sl]
            self.Zw[i] = J[:3, sl]
            self.JA[i] = J[3:, self.arm_slice]
        np.matmul(Rs, self._R_seat_sensor, out=self.R_ws_held)
        self.pull_dirs[:] = -(Rs[:, :, 0] @ self.R_wb)
        self.Jc[:] = np.einsum("ji,njk->nik", self.R_wb, self.Jw)
        if self.rigid and self.n == 3:
            T_wt = triad(self.P_tool, self.seat_w, self._F_tool_inv)
            tool.skel.setPositions(dart.dynamics.FreeJoint.convertToPositions(dart.math.Isometry3(T_wt)))
            self._T_wt = T_wt
        elif self.rigid and self.n > 3:
            T_wt = kabsch(self.P_tool, self.seat_w)
            tool.skel.setPositions(dart.dynamics.FreeJoint.convertToPositions(dart.math.Isometry3(T_wt)))
            self.fk_residual = float(np.max(np.linalg.norm(self.P_tool @ T_wt[:3, :3].T + T_wt[:3, 3] - self.seat_w, axis=1)))
        else:
            fk = tool_forward_kinematics(hand, tool, self.pairs, tol=1e-9, max_iter=8)
            self.fk_residual = fk.residual
        S = tool._S()
        RT = self.R_wb.T
        for i, body in enumerate(self.contact_bodies):
            self.D_tool[3 * i:3 * i + 3] = RT @ tool.skel.getLinearJacobian(body, WORLD) @ S
        self.g[:] = sk.getGravityForces()
        self.Q_grav[:] = -(S.T @ np.asarray(tool.skel.getGravityForces()))
        Jcf_qd = np.einsum("nij,nj->ni", self.Jc, dq[self.fidx]).ravel()
        D = self.D_tool
        self.v_tool[:] = np.linalg.solve(D.T @ D, D.T @ Jcf_qd)
        self._S = S

    def sensor_forces_base(self, readings: np.ndarray) -> np.ndarray:
        """Fingertip forces of the held fingers in Σ_b (n×3) from the sensor readings (5×3, sensor
        frames, FINGERS order): rotated, and the seat's weight that the sensor carries removed."""
        fw = np.einsum("nij,nj->ni", self.R_ws_held, readings[self.sensor_rows]) + self.seat_m[:, None] * self.gw
        return fw @ self.R_wb

    # -- points of the tool (for the virtual environment)
    def point_world(self, link: str, offset) -> np.ndarray:
        body = self.tool.skel.getBodyNode(link)
        T = body.getWorldTransform()
        return T.rotation() @ np.asarray(offset, float) + T.translation()

    def point_world_and_map(self, link: str, offset) -> tuple[np.ndarray, np.ndarray]:
        """(point_world, point_map) in one read (body handles cached)."""
        key = (link, tuple(np.asarray(offset, float)))
        got = self._points.get(key)
        if got is None:
            got = self._points[key] = (self.tool.skel.getBodyNode(link), np.asarray(offset, float))
        body, off = got
        T = body.getWorldTransform()
        p = T.rotation() @ off + T.translation()
        return p, self.tool.skel.getLinearJacobian(body, off, WORLD) @ self._S

    def point_map(self, link: str, offset) -> np.ndarray:
        """D_p (3×(6+k), world rows): ᵂṗ = D_p v_tool for a point of a tool link."""
        body = self.tool.skel.getBodyNode(link)
        return self.tool.skel.getLinearJacobian(body, np.asarray(offset, float), WORLD) @ self._S

    def point_velocity(self, link: str, offset) -> np.ndarray:
        return self.point_map(link, offset) @ self.v_tool

    def generalized_force(self, link: str, offset, F_world) -> np.ndarray:
        """The generalised force (6+k,) on v_tool of a world force [N] acting at a tool point."""
        return self.point_map(link, offset).T @ np.asarray(F_world, float)

    def tool_pose_world(self) -> np.ndarray:
        return self.tool.root.getWorldTransform().matrix().copy()


def _frame(P: np.ndarray) -> np.ndarray:
    """An orthonormal frame (3×3, columns) from three points: x along p₂ − p₁, z normal to the plane."""
    a, b = P[1] - P[0], P[2] - P[0]
    x = a / np.sqrt(a @ a)
    z = _cross(a, b)
    z = z / np.sqrt(z @ z)
    return np.column_stack([x, _cross(z, x), z])


def _cross(a, b) -> np.ndarray:
    """a × b for 3-vectors (np.cross costs ~20 µs per call here)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def triad(P_tool: np.ndarray, P_world: np.ndarray, F_tool_inv: np.ndarray) -> np.ndarray:
    """ᵂT_tool (4×4) of a rigid tool from its three sphere centres: R = F_w F_toolᵀ (the frames the
    three points span in each), t from the centroids. Exact when the loops are closed (the seats on
    the spheres); a cheap closed form for three contacts (:func:`hiro.kinematics.kabsch` otherwise)."""
    R = _frame(P_world) @ F_tool_inv
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = P_world.mean(0) - R @ P_tool.mean(0)
    return T
