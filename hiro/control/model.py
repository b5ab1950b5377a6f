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
* ``v_tool`` (6+k,) from the finger velocities, v_tool = D_tool⁺ J_CF q̇_F (closure, eq. 12),
  formed when first read in a tick;
* the sensor-to-Σ_b rotations and seat weights that turn readings into fingertip forces;
* ``pull_dirs`` (n×3, Σ_b): −x of each seat, the direction along which a force on the ball pulls
  it out of the magnet's cup (the cup opens along the distal link, +x of ``<finger>_seat``).

The reads are the fewest DART calls that give these (``hiro bench control`` times them): the
robot's positions only (no velocities: nothing read depends on them), per seat one world
transform and one world Jacobian over the nine dofs the seat depends on (Jw, Zw, JA are views of
it), the hand base's transform, the gravity torques; the tool's pose through its free joint, its
root Jacobian, one point Jacobian per contact (on the body the contact is welded to), its gravity.
"""

from __future__ import annotations

import math

import dartpy as dart
import numpy as np

from hiro.assembly import assemble
from hiro.fastsolve import inv, solve
from hiro.kinematics import kabsch, tool_forward_kinematics
from hiro.params import load_params, value
from hiro.robot import ARM_JOINTS, FINGERS

WORLD = dart.dynamics.Frame.World()
_FREE_POS = dart.dynamics.FreeJoint.convertToPositions
_ISO = dart.math.Isometry3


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
        self.JA_flat = np.zeros((3 * n, 6))                     # JA stacked contiguously (3n, 6)
        self._JA_flat3 = self.JA_flat.reshape(n, 3, 6)          # a view of it
        self.dqF = np.zeros((n, 3))
        self.pull_dirs = np.zeros((n, 3))
        self._Ms = np.zeros((n, 4, 4))                          # seat world transforms
        self.seat_w = self._Ms[:, :3, 3]                        # views into them
        # each seat's world Jacobian over the dofs it depends on (rows [ω; v]); when those are the
        # arm's six then the finger's three (this URDF), Zw, Jw and JA are views into it: one DART
        # read per seat, no gather
        dep = [[s.getDependentGenCoordIndex(k) for k in range(s.getNumDependentGenCoords())]
               for s in (self.hand.seat[f] for f in self.fingers)]
        self._dep9 = all(d == list(self.arm) + list(fd) for d, fd in zip(dep, self.fdofs))
        if self._dep9:
            self._J9 = np.zeros((n, 6, 9))
            self.Zw, self.Jw, self.JA = self._J9[:, 0:3, 6:9], self._J9[:, 3:6, 6:9], self._J9[:, 3:6, 0:6]
        else:  # pragma: no cover - another robot description: the full Jacobian, gathered
            self._Jall = np.zeros((n, 6, self.ndof))
            self._gi = np.arange(n)[:, None, None]
            self._gv = np.arange(3, 6)[None, :, None]
            self._gw = np.arange(0, 3)[None, :, None]
            self._gc = self.fidx[:, None, :]
        self._zero3 = np.zeros(3)
        self.q = self.q0.copy()                                 # the joint angles of the last update
        self.D_tool = np.zeros((3 * n, self.n_tool))
        self._D3 = self.D_tool.reshape(n, 3, self.n_tool)      # a view: D_tool's blocks
        self._Jt = np.zeros((n, 3, self.n_tool))              # the contacts' world linear Jacobians
        self.Q_grav = np.zeros(self.n_tool)
        self._A = np.zeros((6, 6))
        self._Sb = np.eye(self.n_tool)       # S: the joint block stays the identity
        self._v_tool = np.zeros(self.n_tool)
        self._v_stale = False
        self._T_root = None                  # ᵂT of the tool root when the tick computed it (rigid tools)
        self._root_joint = self.tool.root.getParentJoint()
        J0 = self.tool.root.getWorldJacobian(np.zeros(3))
        self._root_orthogonal = J0.shape == (6, 6) and bool(np.abs(J0.T @ J0 - np.eye(6)).max() < 1e-12)
        self.g = np.zeros(self.ndof)
        self.gram_inv = None                 # (D_toolᵀ D_tool)⁻¹ of the last update (None: singular)
        self.R_wb = np.eye(3)
        self.p_wb = np.zeros(3)
        self.fk_residual = 0.0
        self._points: dict = {}
        # rigid tool: the sphere centres in the tool frame, for a closed-form (Kabsch) registration
        self.rigid = self.k == 0
        self.P_tool = np.array([tool_c for tool_c in (self.tool.contact_in_tool(c) for c in self.contacts)])
        self.seat_bodies = [self.hand.seat[f] for f in self.fingers]
        self.contact_bodies = [self.tool.bodies[c] for c in self.contacts]
        # each contact's point as (the nearest ancestor not welded to it, the point in that body's
        # frame): DART's Jacobian of the same point, without computing the welded bodies' frames
        self._contact_pts = [_unweld(b) for b in self.contact_bodies]
        # seat frame → sensor frame: the fixed joint's rotation (the identity in this URDF)
        R_ss = [self.hand.seat[f].getTransform(self.hand.sensor[f]).rotation() for f in self.fingers]
        self.R_sensor_seat = np.array(R_ss)                   # seat frame → sensor frame (fixed)
        self._Rs = self._Ms[:, :3, :3]
        self._Rx = self._Ms[:, :3, 0]                         # each seat's x axis (world), a view
        self._ss_identity = bool(np.array_equal(self.R_sensor_seat, np.broadcast_to(np.eye(3), self.R_sensor_seat.shape)))
        # each held sensor's rotation in the world: the seat's own when the two frames coincide (a view)
        self.R_ws_held = self._Rs if self._ss_identity else np.zeros((self.n, 3, 3))
        self._R_seat_sensor = np.ascontiguousarray(np.swapaxes(self.R_sensor_seat, 1, 2))
        self._F_tool_inv = _frame(self.P_tool).T if self.n == 3 else None
        self._P_tool_mean = self.P_tool.mean(0)
        self.sensor_rows = np.array([FINGERS.index(f) for f in self.fingers])
        self.seat_m = np.array([self.seat_mass[f] for f in self.fingers])
        self._seat_weight = self.seat_m[:, None] * self.gw     # (n, 3) [N], world

    # -- per tick
    def update(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Set the model to the measured joint angles and read everything the tick needs.

        Only the positions are set: nothing the tick reads from the model depends on its joint
        velocities (Jacobians, transforms, gravity), so q̇ enters through ``v_tool`` and the
        controller's own products; setting them too would only invalidate DART's caches again."""
        sk, hand, tool = self.robot, self.hand, self.tool
        sk.setPositions(q)
        self.q[:] = q
        Rs, Ms = self._Rs, self._Ms
        if self._dep9:
            J9, z = self._J9, self._zero3
            for i, seat in enumerate(self.seat_bodies):     # two DART reads per seat, views afterwards
                Ms[i] = seat.getTransform().matrix()       # world transform (getTransform's default frame)
                J9[i] = seat.getWorldJacobian(z)           # 6×9, rows [ω; v], columns arm then finger
        else:  # pragma: no cover
            Jall = self._Jall
            for i, seat in enumerate(self.seat_bodies):
                Ms[i] = seat.getTransform().matrix()
                Jall[i] = sk.getJacobian(seat, WORLD)
            self.Jw[:] = Jall[self._gi, self._gv, self._gc]
            self.Zw[:] = Jall[self._gi, self._gw, self._gc]
            self.JA[:] = Jall[:, 3:, self.arm_slice]
        Tb = hand.base.getTransform().matrix()
        hand.T_wb, hand.R_wb, hand.p_wb = Tb, Tb[:3, :3], Tb[:3, 3]     # what Hand.refresh_base does
        R_wb = self.R_wb = hand.R_wb
        self.p_wb = hand.p_wb
        self._JA_flat3[:] = self.JA
        if not self._ss_identity:
            np.matmul(Rs, self._R_seat_sensor, out=self.R_ws_held)
        np.negative(self._Rx @ R_wb, out=self.pull_dirs)
        np.matmul(R_wb.T, self.Jw, out=self.Jc)
        if self.rigid and self.n == 3:
            T_wt = triad(self.P_tool, self.seat_w, self._F_tool_inv, self._P_tool_mean)
            self._root_joint.setTransform(_ISO(T_wt))     # = setPositions(convertToPositions(T)), one call
            self._T_wt = self._T_root = T_wt
        elif self.rigid and self.n > 3:
            T_wt = kabsch(self.P_tool, self.seat_w)
            tool.skel.setPositions(_FREE_POS(_ISO(T_wt)))
            self._T_root = T_wt
            self.fk_residual = float(np.max(np.linalg.norm(self.P_tool @ T_wt[:3, :3].T + T_wt[:3, 3] - self.seat_w, axis=1)))
        else:
            fk = tool_forward_kinematics(hand, tool, self.pairs, tol=1e-9, max_iter=8)
            self.fk_residual = fk.residual
        # S as ToolKinematics._S computes it, in preallocated arrays
        A, S = self._A, self._Sb
        A[0:3, 3:6] = R_wb
        A[3:6, 0:3] = R_wb
        J_root = self._root_jacobian()
        # J_root⁻¹ A: the free joint's world Jacobian is orthogonal (checked at construction), so its
        # inverse is its transpose
        S[:6, :6] = J_root.T @ A if self._root_orthogonal else solve(J_root, A)
        Jt, tsk = self._Jt, tool.skel
        for i, (body, off) in enumerate(self._contact_pts):
            Jt[i] = tsk.getLinearJacobian(body, off, WORLD)
        np.matmul(np.matmul(R_wb.T, Jt), S, out=self._D3)     # D_i = ᵂR_bᵀ J_i S, stacked
        self.g[:] = sk.getGravityForces()
        np.negative(S.T @ tsk.getGravityForces(), out=self.Q_grav)
        self.dqF = dq[self.fidx]                                # (n, 3) the held fingers' joint velocities
        D = self.D_tool
        try:                                                    # (D_toolᵀ D_tool)⁻¹: v_tool and the distribution
            self.gram_inv = inv(D.T @ D)
        except np.linalg.LinAlgError:
            self.gram_inv = None
        self._v_stale = True                                    # v_tool: formed when first asked for
        self._S = S

    @property
    def v_tool(self) -> np.ndarray:
        """v_tool (6+k,) = D_tool⁺ J_CF q̇_F (closure, eq. 12) at the last update, formed on first use
        in a tick (the environment needs it only in contact)."""
        if self._v_stale:
            Jcf_qd = np.matmul(self.Jc, self.dqF[..., None]).ravel()
            D = self.D_tool
            DT = D.T
            Gi = self.gram_inv
            self._v_tool[:] = Gi @ (DT @ Jcf_qd) if Gi is not None else solve(DT @ D, DT @ Jcf_qd)
            self._v_stale = False
        return self._v_tool

    def _root_jacobian(self) -> np.ndarray:
        """The tool root's world Jacobian over its free joint (6×6, rows [ω; v]): the root depends
        on the free joint's six dofs only (the same numbers as the skeleton's Jacobian's first six
        columns)."""
        return self.tool.root.getWorldJacobian(self._zero3)

    def sensor_forces_base(self, readings: np.ndarray) -> np.ndarray:
        """Fingertip forces of the held fingers in Σ_b (n×3) from the sensor readings (5×3, sensor
        frames, FINGERS order): rotated, and the seat's weight that the sensor carries removed."""
        fw = np.matmul(self.R_ws_held, readings[self.sensor_rows][..., None])[..., 0] + self._seat_weight
        return fw @ self.R_wb

    # -- points of the tool (for the virtual environment)
    def point_world(self, link: str, offset) -> np.ndarray:
        body = self.tool.skel.getBodyNode(link)
        T = body.getWorldTransform()
        return T.rotation() @ np.asarray(offset, float) + T.translation()

    def point_world_and_map(self, link: str, offset) -> tuple[np.ndarray, np.ndarray]:
        """(point_world, point_map) in one read (body handles cached)."""
        off = np.asarray(offset, float)
        key = (link, off.tobytes())
        got = self._points.get(key)
        if got is None:
            got = self._points[key] = self.tool_point(link, off)
        return got.world_and_map()

    def tool_point(self, link: str, offset) -> "ToolPoint":
        """A handle on a point of a tool link (the body looked up once) for per-tick reads."""
        return ToolPoint(self, self.tool.skel.getBodyNode(link), np.array(offset, float))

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


def _unweld(body) -> tuple:
    """(ancestor, offset): ``body``'s origin as a point of the nearest ancestor it is not welded to."""
    T = np.eye(4)
    while True:
        j = body.getParentJoint()
        parent = body.getParentBodyNode()
        if parent is None or j.getType() != "WeldJoint":
            return body, T[:3, 3].copy()
        # ᵖT_body = ᵖT_joint · ʲT_body (a weld has no motion)
        T = j.getTransformFromParentBodyNode().matrix() @ np.linalg.inv(j.getTransformFromChildBodyNode().matrix()) @ T
        body = parent


class ToolPoint:
    """A point of a tool link: its world position and its map D_p (3×(6+k), world rows,
    ᵂṗ = D_p v_tool) at the model's current state, in two DART reads."""

    __slots__ = ("model", "body", "offset", "_skel", "_off_h", "_root")

    def __init__(self, model: ControlModel, body, offset: np.ndarray):
        self.model, self.body, self.offset, self._skel = model, body, offset, model.tool.skel
        self._off_h = np.append(offset, 1.0)       # homogeneous: p = (ᵂT_link [o; 1])[:3]
        self._root = body.getName() == model.tool.root.getName()

    def world_and_map(self) -> tuple[np.ndarray, np.ndarray]:
        m = self.model
        # on the root of a rigid tool, the pose this tick set (DART's own transform of it, to round-off)
        T = m._T_root if (self._root and m._T_root is not None) else self.body.getTransform().matrix()
        p = (T @ self._off_h)[:3]
        return p, self._skel.getLinearJacobian(self.body, self.offset, WORLD) @ m._S


def _frame(P: np.ndarray) -> np.ndarray:
    """An orthonormal frame (3×3, columns) from three points: x along p₂ − p₁, z normal to the plane.

    In Python floats (a handful of numpy calls on 3-vectors cost more than the arithmetic)."""
    return np.array(_frame_axes(P.tolist()))


def _frame_axes(P: list) -> tuple:
    """:func:`_frame`'s three rows as Python floats, from the three points as nested lists."""
    (p0x, p0y, p0z), (p1x, p1y, p1z), (p2x, p2y, p2z) = P
    ax, ay, az = p1x - p0x, p1y - p0y, p1z - p0z
    bx, by, bz = p2x - p0x, p2y - p0y, p2z - p0z
    na = math.sqrt(ax * ax + ay * ay + az * az)
    xx, xy, xz = ax / na, ay / na, az / na
    zx, zy, zz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    nz = math.sqrt(zx * zx + zy * zy + zz * zz)
    zx, zy, zz = zx / nz, zy / nz, zz / nz
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    return (xx, yx, zx), (xy, yy, zy), (xz, yz, zz)


def triad(P_tool: np.ndarray, P_world: np.ndarray, F_tool_inv: np.ndarray, P_tool_mean: np.ndarray | None = None) -> np.ndarray:
    """ᵂT_tool (4×4) of a rigid tool from its three sphere centres: R = F_w F_toolᵀ (the frames the
    three points span in each), t from the centroids. Exact when the loops are closed (the seats on
    the spheres); a cheap closed form for three contacts (:func:`hiro.kinematics.kabsch` otherwise).
    ``P_tool_mean``: P_tool's centroid if the caller keeps it (it is constant).

    In Python floats throughout (three 3×3 products and a 4×4 built once: a numpy call per step
    would cost more than the arithmetic)."""
    Pw = P_world.tolist()
    (p0x, p0y, p0z), (p1x, p1y, p1z), (p2x, p2y, p2z) = Pw
    (xx, yx, zx), (xy, yy, zy), (xz, yz, zz) = _frame_axes(Pw)
    # R = F_w @ F_tool_inv, F_w = [[xx, yx, zx], [xy, yy, zy], [xz, yz, zz]]
    (g00, g01, g02), (g10, g11, g12), (g20, g21, g22) = F_tool_inv.tolist()
    r00, r01, r02 = xx * g00 + yx * g10 + zx * g20, xx * g01 + yx * g11 + zx * g21, xx * g02 + yx * g12 + zx * g22
    r10, r11, r12 = xy * g00 + yy * g10 + zy * g20, xy * g01 + yy * g11 + zy * g21, xy * g02 + yy * g12 + zy * g22
    r20, r21, r22 = xz * g00 + yz * g10 + zz * g20, xz * g01 + yz * g11 + zz * g21, xz * g02 + yz * g12 + zz * g22
    cx, cy, cz = (P_tool.mean(0) if P_tool_mean is None else P_tool_mean).tolist()
    tx = (p0x + p1x + p2x) / 3.0 - (r00 * cx + r01 * cy + r02 * cz)
    ty = (p0y + p1y + p2y) / 3.0 - (r10 * cx + r11 * cy + r12 * cz)
    tz = (p0z + p1z + p2z) / 3.0 - (r20 * cx + r21 * cy + r22 * cz)
    return np.array([[r00, r01, r02, tx], [r10, r11, r12, ty], [r20, r21, r22, tz], [0.0, 0.0, 0.0, 1.0]])


_EYE4 = np.eye(4)
