"""Closed-chain kinematics of HIRO III holding a tool, from DART's Jacobians (spec §3-4).

Notation (T-RO 2013, eqs. 7-24). Σ_b is the hand base; the arm is held fixed, so every quantity
is expressed in Σ_b. For the contact pairs (finger i ↔ sphere C_i), in the order of ``pairs``:

* ``J_Fi`` (6×3): geometric Jacobian col[ᵇṗ_Fi, ᵇω_Fi] of the fingertip frame Σ_Fi (link
  ``<finger>_l3``) with respect to the finger's three joints, eq. (11).
* ``D_Fi = [I₃, −[(ᵇR_Fi ᶠⁱp_Ci)×]]`` (3×6), eq. (10); ``D_Fi J_Fi`` (3×3) is the translational
  Jacobian of the sphere centre.
* ``D_i^tool`` (3×(6+k)): ᵇṗ_Ci = D_i^tool v_tool with v_tool = col[ᵇṗ_tool, ᵇω_tool, θ̇₁..θ̇_k],
  eqs. (8), (19)-(22); read from the tool skeleton's DART Jacobian, not from a formula.
* ``D_tool = col[D_i^tool]`` (3n×(6+k)); ``J_CF = diag[D_Fi J_Fi]`` (3n×3n); closure (12)/(23):
  D_tool v_tool = J_CF q̇.
* Statics (13)/(24): col[F_tool, τ_tool] = D_toolᵀ f_C, f_C = col[f_Ci] the forces the fingers
  apply at the spheres [N]; F_tool = col[force N, moment N·m about the tool origin].

Everything reads the two DART skeletons (robot, tool); there is no second kinematic model.
"""

from __future__ import annotations

from dataclasses import dataclass

import dartpy as dart
import numpy as np
from scipy.linalg import block_diag

from hiro import rotations
from hiro.errors import UnknownFingerError
from hiro.rotations import skew
from hiro.robot import FINGERS, finger_joints

WORLD = dart.dynamics.Frame.World()


def so3_exp(w) -> np.ndarray:
    """Rotation matrix exp([w×]) (Rodrigues), from :func:`hiro.rotations.exp`."""
    return rotations.exp(w)


def iso(T: np.ndarray) -> dart.math.Isometry3:
    return dart.math.Isometry3(np.asarray(T, float))


def check_finger(name: str, arg: str = "--fingers") -> str:
    """``name`` if HIRO III has that finger, else :class:`UnknownFingerError` naming ``arg``."""
    if name not in FINGERS:
        raise UnknownFingerError(f"{arg}: unknown finger {name!r}; HIRO III has {', '.join(FINGERS)}")
    return name


class Hand:
    """Fast access to the five fingers of a HIRO skeleton: dof indices, bodies, Σ_b.

    ``T_wb`` (4×4) is the hand-base pose in the world, read once from DART (the arm is fixed
    while a :class:`Hand` is used; call :meth:`refresh_base` after the arm moves).
    """

    def __init__(self, robot):
        self.robot = robot
        self.dofs = {f: np.array([robot.getDof(j).getIndexInSkeleton() for j in finger_joints(f)]) for f in FINGERS}
        self.dof_lists = {f: [int(i) for i in idx] for f, idx in self.dofs.items()}
        self.tip = {f: robot.getBodyNode(f"{f}_l3") for f in FINGERS}
        self.seat = {f: robot.getBodyNode(f"{f}_seat") for f in FINGERS}
        self.sensor = {f: robot.getBodyNode(f"{f}_sensor") for f in FINGERS}
        self.base = robot.getBodyNode("hand_base")
        self.lower = {f: np.array([robot.getDof(j).getPositionLowerLimit() for j in finger_joints(f)]) for f in FINGERS}
        self.upper = {f: np.array([robot.getDof(j).getPositionUpperLimit() for j in finger_joints(f)]) for f in FINGERS}
        self.refresh_base()

    def refresh_base(self) -> None:
        self.T_wb = self.base.getWorldTransform().matrix().copy()
        self.R_wb = self.T_wb[:3, :3].copy()
        self.p_wb = self.T_wb[:3, 3].copy()

    def to_base(self, p_world) -> np.ndarray:
        return self.R_wb.T @ (np.asarray(p_world) - self.p_wb)

    def to_world(self, p_base) -> np.ndarray:
        return self.R_wb @ np.asarray(p_base) + self.p_wb

    def set_q(self, finger: str, q) -> None:
        self.robot.setPositions(self.dof_lists[finger], np.asarray(q, float))

    def get_q(self, finger: str) -> np.ndarray:
        return self.robot.getPositions()[self.dofs[finger]]

    def seat_world(self, finger: str) -> np.ndarray:
        return self.seat[finger].getWorldTransform().translation()

    def seat_base(self, finger: str) -> np.ndarray:
        """Sphere centre C_i held by ``finger``, in Σ_b [m]."""
        return self.to_base(self.seat_world(finger))

    def contact_jacobian(self, finger: str) -> np.ndarray:
        """D_Fi J_Fi (3×3): ᵇṗ_Ci = (D_Fi J_Fi) q̇_i, from DART's linear Jacobian of the seat."""
        J = self.robot.getLinearJacobian(self.seat[finger], WORLD)
        return self.R_wb.T @ J[:, self.dofs[finger]]

    def finger_jacobian(self, finger: str) -> np.ndarray:
        """J_Fi (6×3) = col[ᵇṗ_Fi, ᵇω_Fi] of the fingertip frame Σ_Fi (eq. 11)."""
        J = self.robot.getJacobian(self.tip[finger], WORLD)[:, self.dofs[finger]]  # [ω; v]
        return np.vstack([self.R_wb.T @ J[3:], self.R_wb.T @ J[:3]])

    def D_F(self, finger: str) -> np.ndarray:
        """D_Fi = [I₃, −[(ᵇR_Fi ᶠⁱp_Ci)×]] (3×6), eq. (10)."""
        r = self.R_wb.T @ (self.seat_world(finger) - self.tip[finger].getWorldTransform().translation())
        return np.hstack([np.eye(3), -skew(r)])


class ToolKinematics:
    """D_i^tool from the tool skeleton's DART Jacobians, and the tool pose in Σ_b."""

    def __init__(self, tool_skel, contacts: list[str], hand: Hand):
        self.skel = tool_skel
        self.hand = hand
        self.root = tool_skel.getRootBodyNode()
        self.bodies = {c: tool_skel.getBodyNode(c) for c in contacts}
        self.n = tool_skel.getNumDofs()  # 6 + k
        self.k = self.n - 6

    # -- state
    def pose_base(self) -> np.ndarray:
        """ᵇT_tool (4×4)."""
        T = np.eye(4)
        T[:3, :3] = self.hand.R_wb.T @ self.root.getWorldTransform().rotation()
        T[:3, 3] = self.hand.to_base(self.root.getWorldTransform().translation())
        return T

    def set_pose_base(self, T_bt: np.ndarray, joints=None) -> None:
        T_wt = self.hand.T_wb @ np.asarray(T_bt, float)
        x = dart.dynamics.FreeJoint.convertToPositions(iso(T_wt))
        if self.k:
            q = self.skel.getPositions().copy()
            q[:6] = x
            if joints is not None:
                q[6:] = joints
            self.skel.setPositions(q)
        else:
            self.skel.setPositions(x)

    def joint_positions(self) -> np.ndarray:
        return self.skel.getPositions()[6:].copy()

    def contact_base(self, contact: str) -> np.ndarray:
        return self.hand.to_base(self.bodies[contact].getWorldTransform().translation())

    def contact_in_tool(self, contact: str) -> np.ndarray:
        """ᵗᵒᵒˡp_Ci at the current tool joint values."""
        return self.bodies[contact].getTransform(self.root).translation()

    # -- Jacobians
    def _S(self) -> np.ndarray:
        """Maps v_tool = [ᵇṗ, ᵇω, θ̇] to DART's generalized velocity of the tool skeleton.

        Read from DART itself: the root body's world Jacobian J_r (6×6 over the FreeJoint dofs,
        rows [ω; v] in world coordinates) gives g = J_r⁻¹ [ᵂR_b ᵇω; ᵂR_b ᵇṗ], so the result does
        not depend on the FreeJoint's velocity convention."""
        Jr = self.skel.getJacobian(self.root, WORLD)[:, :6]
        R = self.hand.R_wb
        A = np.zeros((6, 6))
        A[0:3, 3:6] = R
        A[3:6, 0:3] = R
        S = np.zeros((self.n, self.n))
        S[:6, :6] = np.linalg.solve(Jr, A)
        if self.k:
            S[6:, 6:] = np.eye(self.k)
        return S

    def D_i(self, contact: str, S: np.ndarray | None = None) -> np.ndarray:
        """D_i^tool (3×(6+k)), eqs. (8), (20), (21)."""
        S = self._S() if S is None else S
        J = self.skel.getLinearJacobian(self.bodies[contact], WORLD)
        return self.hand.R_wb.T @ J @ S

    def D_tool(self, contacts: list[str]) -> np.ndarray:
        """D_tool = col[D_i^tool] (3n×(6+k)), eqs. (12), (23)."""
        S = self._S()
        return np.vstack([self.D_i(c, S) for c in contacts])

    def move(self, v_tool, h: float) -> None:
        """Rigid motion of the tool by v_tool over h seconds: p += h ṗ, R ← exp(h ω) R, θ += h θ̇."""
        T = self.pose_base()
        v = np.asarray(v_tool, float)
        T[:3, 3] += h * v[:3]
        T[:3, :3] = so3_exp(h * v[3:6]) @ T[:3, :3]
        joints = self.joint_positions() + h * v[6:] if self.k else None
        self.set_pose_base(T, joints)


def J_CF(hand: Hand, fingers: list[str]) -> np.ndarray:
    """J_CF = diag[D_Fi J_Fi] (3n×3n), eq. (12)."""
    if not fingers:
        return np.zeros((0, 0))
    return block_diag(*(hand.contact_jacobian(f) for f in fingers))


def tool_wrench(D_tool: np.ndarray, f_C) -> np.ndarray:
    """col[F_tool, τ_tool] = D_toolᵀ f_C, eqs. (13) and (24). f_C shape (3n,) [N]."""
    return D_tool.T @ np.asarray(f_C, float)


def min_norm_forces(D_tool: np.ndarray, F_tool) -> np.ndarray:
    """f_C = D_tool (D_toolᵀ D_tool)⁻¹ F_tool: the minimum-norm contact forces that display F_tool."""
    return D_tool @ np.linalg.solve(D_tool.T @ D_tool, np.asarray(F_tool, float))


def kabsch(P_tool: np.ndarray, P_base: np.ndarray) -> np.ndarray:
    """Rigid registration: the ᵇT_tool (4×4) minimising Σ‖R p_i + t − c_i‖², p_i ∈ P_tool (n×3,
    contact centres in Σ_tool), c_i ∈ P_base (n×3, measured in Σ_b). Closed form (Kabsch/Horn)."""
    P, C = np.asarray(P_tool, float), np.asarray(P_base, float)
    mp, mc = P.mean(0), C.mean(0)
    H = (P - mp).T @ (C - mc)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, mc - R @ mp
    return T


@dataclass
class ForwardResult:
    pose: np.ndarray          # ᵇT_tool (4×4)
    joints: np.ndarray        # tool joint values (k,)
    residual: float           # max contact mismatch [m]
    iterations: int


def tool_forward_kinematics(hand: Hand, tool: ToolKinematics, pairs: list[tuple[str, str]],
                            q_fingers: dict[str, np.ndarray] | None = None, *, tol: float = 1e-10,
                            max_iter: int = 50) -> ForwardResult:
    """The tool pose (and joint values) from the finger joint angles.

    The finger angles give the sphere centres ᵇC_i by DART forward kinematics. A rigid tool is
    registered in closed form (:func:`kabsch`); a tool with joints is solved by Gauss-Newton on the
    closure equations (17)-(18), with D_tool as the Jacobian, starting from the Kabsch fit of the
    contacts on the root link (or the tool's current state). Leaves the tool skeleton at the result.
    """
    if q_fingers:
        for f, q in q_fingers.items():
            hand.set_q(f, q)
    fingers = [f for f, _ in pairs]
    contacts = [c for _, c in pairs]
    target = np.array([hand.seat_base(f) for f in fingers])
    on_root = [i for i, c in enumerate(contacts) if tool.bodies[c].getParentBodyNode() is not None
               and tool.bodies[c].getParentBodyNode().getName() == tool.root.getName()]
    if len(on_root) >= 3 or (tool.k == 0 and len(contacts) >= 3):
        idx = on_root if len(on_root) >= 3 else list(range(len(contacts)))
        P = np.array([tool.contact_in_tool(contacts[i]) for i in idx])
        tool.set_pose_base(kabsch(P, target[idx]))
    it = 0
    for it in range(1, max_iter + 1):
        cur = np.array([tool.contact_base(c) for c in contacts])
        r = (cur - target).ravel()
        if np.max(np.abs(r)) < tol:
            break
        D = tool.D_tool(contacts)
        dx = -np.linalg.lstsq(D, r, rcond=None)[0]
        tool.move(dx, 1.0)
        if np.linalg.norm(dx) < 1e-13:
            break
    cur = np.array([tool.contact_base(c) for c in contacts])
    res = float(np.max(np.linalg.norm(cur - target, axis=1)))
    return ForwardResult(tool.pose_base(), tool.joint_positions(), res, it)
