"""Mobility of HIRO III + a tool, counted from the DART model (spec §2, T-RO 2013 §III-A).

Grübler-Kutzbach, spatial, eq. (1):

    M = 6 (N − m − 1) + Σ_{i=1}^{m} l_i

N links including the ground (the hand base; the arm is held fixed and unused fingers are held
straight, so both belong to the ground), m joints, l_i the DOF of joint i (revolute 1, passive
spherical contact 3). Requirements: (2) M ≥ F_tool = 6 + k, (3) D ≥ M with D the number of active
joints (3n for n fingers). For n fingers and a tool with k joints, M = k + 6 and (3) gives
k ≤ 3n − 6 (spec §2.4).

Everything is counted from the skeletons: bodies joined by weld joints (rotor, sensor and seat
links, contact spheres) are one rigid link; a locked joint is a weld; the tool's floating root is
not a joint; a loop constraint of dimension c is a joint with l = 6 − c (DART's
``BallJointConstraint`` has c = 3). The joints of a connected finger count as active even when
an assembly has them locked (a hypothetical connection unlocks them).

The formula cannot see geometry. The instantaneous picture comes from the loop-closure constraint
Jacobian A = [J_CF, −D_tool] (3n × (3n + 6 + k)) of φ(q, x) = C_fingers(q) − C_tool(x) = 0:
its null space is the instantaneous mobility; tool motions with q̇ = 0 (the null space of D_tool)
are *idle* motions no finger can drive or feel, e.g. the spin of a tool held by two fingers about
the line through the two spheres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: relative SVD tolerance for ranks: σ_i < RANK_TOL · σ_max counts as zero (dimensionless matrices)
RANK_TOL = 1e-6
BALL_CONSTRAINT_DIM = 3  # checked against DART in the tests (BallJointConstraint.getDimension())


@dataclass
class MobilityCount:
    N: int
    m: int
    sum_l: int
    D: int
    F_tool: int
    links: list[list[str]] = field(default_factory=list)
    joints: list[tuple[str, int]] = field(default_factory=list)

    @property
    def M(self) -> int:
        """Eq. (1)."""
        return 6 * (self.N - self.m - 1) + self.sum_l

    @property
    def requirement_2(self) -> bool:
        return self.M >= self.F_tool

    @property
    def requirement_3(self) -> bool:
        return self.D >= self.M

    def as_dict(self) -> dict:
        return {"N": self.N, "m": self.m, "sum_l": self.sum_l, "M": self.M, "D": self.D, "F_tool": self.F_tool}


def count_mobility(robot, tool_skel, fingers: list[str], loop_dims: list[int] | None = None) -> MobilityCount:
    """Count N, m, Σl and D from the DART skeletons for the given connected ``fingers``.

    The ground is the weld-group of ``hand_base`` together with everything upstream of it (the
    arm) and the fingers that are not connected (held straight). ``loop_dims`` are the constraint
    dimensions of the loop closures (default: one ``BallJointConstraint`` per finger).
    """
    loop_dims = [BALL_CONSTRAINT_DIM] * len(fingers) if loop_dims is None else list(loop_dims)
    connected = set(fingers)
    groups: dict[str, int] = {}

    def finger_of(body_name: str) -> str | None:
        head = body_name.split("_", 1)[0]
        return head if body_name != "hand_base" and head in ("thumb", "index", "middle", "ring", "little") else None

    joints: list[tuple[str, int]] = []
    D = 0
    next_id = [1]  # 0 = ground

    def new_group() -> int:
        next_id[0] += 1
        return next_id[0] - 1

    # robot: walk the tree from the root
    for i in range(robot.getNumBodyNodes()):
        b = robot.getBodyNode(i)
        name = b.getName()
        j = b.getParentJoint()
        parent = b.getParentBodyNode()
        f = finger_of(name)
        if parent is None or f is None or f not in connected:
            groups[name] = 0  # ground: arm (held fixed), hand base, unused fingers
            continue
        if j.getNumDofs() == 0:  # a connected finger's joints count even if an assembly locked them
            groups[name] = groups[parent.getName()]
        else:
            groups[name] = new_group()
            joints.append((j.getName(), int(j.getNumDofs())))
            D += int(j.getNumDofs())
    # tool: the floating root is not a joint
    k = 0
    if tool_skel is not None:
        for i in range(tool_skel.getNumBodyNodes()):
            b = tool_skel.getBodyNode(i)
            j = b.getParentJoint()
            parent = b.getParentBodyNode()
            key = f"{tool_skel.getName()}/{b.getName()}"
            if parent is None:
                groups[key] = new_group()
            elif j.getNumDofs() == 0:
                groups[key] = groups[f"{tool_skel.getName()}/{parent.getName()}"]
            else:
                groups[key] = new_group()
                joints.append((j.getName(), int(j.getNumDofs())))
                k += int(j.getNumDofs())
    for f, c in zip(fingers, loop_dims):
        joints.append((f"{f}_ball", 6 - int(c)))
    ids = sorted(set(groups.values()))
    links = [[n for n, g in groups.items() if g == gid] for gid in ids]
    return MobilityCount(N=len(ids), m=len(joints), sum_l=sum(l for _, l in joints), D=D, F_tool=6 + k,
                         links=links, joints=joints)


def count_assembly(asm) -> MobilityCount:
    """:func:`count_mobility` of an :class:`~hiro.assembly.Assembly`, with the constraint
    dimensions read from its DART loop constraints."""
    return count_mobility(asm.robot, asm.tool_skel, asm.fingers,
                          [asm.constraints[f].getDimension() for f in asm.fingers])


def k_max(n: int) -> int:
    """The largest number of tool joints n fingers can drive: k ≤ 3n − 6 (spec §2.4)."""
    return 3 * n - 6


def min_fingers_for(k: int) -> int:
    """The fewest fingers that satisfy (2) and (3) for a tool with k joints, and rank ≥ 2 fingers."""
    n = 2
    while k_max(n) < k:
        n += 1
    return n


def numerical_rank(A: np.ndarray, tol: float = RANK_TOL) -> int:
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > tol * max(s[0], 1e-300))) if s.size else 0


@dataclass
class Instantaneous:
    rank_D_tool: int
    rank_mobility: int              # nullity of A = [J_CF, −D_tool]
    idle: list[np.ndarray]          # basis of null(D_tool): v_tool with q̇ = 0
    uncontrollable_fingers: list[str]


def instantaneous(D_tool_hat: np.ndarray, J_CF_hat: np.ndarray, fingers: list[str], tol: float = RANK_TOL) -> Instantaneous:
    """Ranks of the (dimensionless) loop-closure maps. ``D_tool_hat`` 3n×(6+k), ``J_CF_hat`` 3n×3n."""
    A = np.hstack([J_CF_hat, -D_tool_hat])
    rank_A = numerical_rank(A, tol)
    U, s, Vt = np.linalg.svd(D_tool_hat)
    r = int(np.sum(s > tol * max(s[0], 1e-300)))
    idle = [Vt[i] for i in range(r, Vt.shape[0])]
    bad = []
    for i, f in enumerate(fingers):
        sf = np.linalg.svd(J_CF_hat[3 * i:3 * i + 3, 3 * i:3 * i + 3], compute_uv=False)
        if sf[-1] < tol * max(sf[0], 1e-300):
            bad.append(f)
    return Instantaneous(r, A.shape[1] - rank_A, idle, bad)


def describe_idle(v: np.ndarray, contacts: list[str], points: np.ndarray, origin: np.ndarray,
                  joint_names: list[str], L: float) -> str:
    """Words for an idle motion v = [ṗ, ω̂, θ̇] (ω̂ = L ω, dimensionless), e.g. "spin about the line
    through contact_1 and contact_3". ``points`` (n×3) are the contact centres in Σ_b."""
    v = np.asarray(v, float)
    pdot, w = v[:3], v[3:6] / L
    parts = []
    if np.linalg.norm(w) * L > 1e-6:
        axis = w / np.linalg.norm(w)
        # a point on the axis: ṗ + ω × (x − origin) = λ ω  →  x = origin + ω × ṗ / |ω|²
        x0 = origin + np.cross(w, pdot) / (w @ w)
        on = [c for c, p in zip(contacts, points) if np.linalg.norm(np.cross(p - x0, axis)) < 1e-6]
        if len(on) >= 2:
            parts.append(f"spin about the line through {' and '.join(on)}")
        else:
            parts.append(f"rotation about the axis {np.round(axis, 3).tolist()} through "
                         f"{np.round(x0 * 1000, 1).tolist()} mm")
    elif np.linalg.norm(pdot) > 1e-9:
        parts.append(f"translation along {np.round(pdot / np.linalg.norm(pdot), 3).tolist()}")
    for name, th in zip(joint_names, v[6:]):
        if abs(th) > 1e-6:
            parts.append(f"free motion of tool joint {name}")
    return ", with ".join(parts) if parts else "an idle motion"
