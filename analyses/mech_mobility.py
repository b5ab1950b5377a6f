"""Mobility of a closed-chain mechanism, counted from the DART model and from ranks.

Grübler-Kutzbach:  M = λ (N − m − 1) + Σ l_i   (λ = 6 spatial, 3 planar)

N links including the ground (bodies joined by fixed joints are one link; the root and what is
welded to it are the ground), m joints: every moving URDF joint (l = its DOFs) and every loop
closure of the sidecar (spatial: ball l = 3, weld l = 0; planar: a ball closes a pin, l = 1).

The formula cannot see geometry; the loop-closure Jacobian A = ∂φ/∂q (conditions × DOFs, from
DART, :meth:`hiro.mechanism.Mechanism.loop_jacobian`) can: the instantaneous mobility is
n_dofs − rank A, and conditions − rank A of them are redundant (a planar five-bar closed by a
ball: the out-of-plane condition is identically satisfied, so the spatial count is one short).
Ranks from SVDs with a relative tolerance on σ / σ_max.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hiro.mechanism import Mechanism

RANK_TOL = 1e-9


def rank(A: np.ndarray, tol: float = RANK_TOL) -> int:
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > tol * max(s[0], 1e-300)))


@dataclass
class MobilityResult:
    lam: int
    N: int
    m: int
    sum_l: int
    n_dofs: int
    conditions: int
    rank_A: int
    rank_A_range: tuple[int, int]
    links: list[list[str]] = field(default_factory=list)
    joints: list[tuple[str, int]] = field(default_factory=list)
    variants: dict[str, int] = field(default_factory=dict)

    @property
    def M(self) -> int:
        return self.lam * (self.N - self.m - 1) + self.sum_l

    @property
    def M_rank(self) -> int:
        return self.n_dofs - self.rank_A

    @property
    def redundant(self) -> int:
        return self.conditions - self.rank_A

    def as_dict(self) -> dict:
        return {"lambda": self.lam, "N": self.N, "m": self.m, "sum_l": self.sum_l, "M_grubler": self.M,
                "n_dofs": self.n_dofs, "loop_conditions": self.conditions, "rank_loop_jacobian": self.rank_A,
                "rank_range_random_closed": list(self.rank_A_range), "M_rank": self.M_rank,
                "redundant_conditions": self.redundant, "variants": self.variants,
                "joints": [{"name": n, "l": l} for n, l in self.joints], "links": self.links}


def _groups(mech: Mechanism) -> tuple[dict[str, int], list[tuple[str, int]]]:
    sk = mech.skel
    groups: dict[str, int] = {}
    joints: list[tuple[str, int]] = []
    nxt = 1
    for i in range(sk.getNumBodyNodes()):
        b = sk.getBodyNode(i)
        j, parent = b.getParentJoint(), b.getParentBodyNode()
        if parent is None:
            groups[b.getName()] = 0 if j.getNumDofs() == 0 else nxt
            if j.getNumDofs():
                joints.append((j.getName(), int(j.getNumDofs())))
                nxt += 1
        elif j.getNumDofs() == 0:
            groups[b.getName()] = groups[parent.getName()]
        else:
            groups[b.getName()] = nxt
            nxt += 1
            joints.append((j.getName(), int(j.getNumDofs())))
    return groups, joints


def loop_l(kind: str, lam: int) -> int:
    """DOF of a loop closure as a Grübler joint."""
    if kind == "weld":
        return 0
    return 3 if lam == 6 else 1


def mobility(mech: Mechanism, *, random_configs: int = 5, seed: int = 0) -> MobilityResult:
    """Grübler's count from the model and the rank of the loop-closure Jacobian at the current
    (closed) configuration and at ``random_configs`` random closed configurations near it."""
    spec = mech.spec
    groups, joints = _groups(mech)
    for i, l in enumerate(spec.loops):
        joints.append((f"loop {i + 1} ({l.kind} {l.body_a}-{l.body_b})", loop_l(l.kind, spec.lam)))
    ids = sorted(set(groups.values()))
    links = [[n for n, g in groups.items() if g == gid] for gid in ids]
    A = mech.loop_jacobian()
    r0 = rank(A)
    ranks = [r0]
    rng = np.random.default_rng(seed)
    q0 = mech.q()
    for _ in range(random_configs):
        mech.set_q(q0)
        if mech.close(q0[mech.act] + rng.normal(0, 0.05, len(mech.act))) < 1e-9:
            ranks.append(rank(mech.loop_jacobian()))
    mech.set_q(q0)
    res = MobilityResult(spec.lam, len(ids), len(joints), sum(l for _, l in joints), len(mech.dofs), A.shape[0],
                         r0, (min(ranks), max(ranks)), links, joints)
    if spec.lam == 3:
        spatial = MobilityResult(6, res.N, res.m, res.sum_l - sum(loop_l(l.kind, 3) for l in spec.loops)
                                 + sum(loop_l(l.kind, 6) for l in spec.loops), res.n_dofs, res.conditions, r0, res.rank_A_range)
        res.variants["spatial count (lambda = 6, ball = 3 DOF)"] = spatial.M
    for i, l in enumerate(spec.raw.get("loops", [])):
        if l.get("universal_joint"):
            res.variants[f"loop {i + 1} as a universal joint (l = 2, its rotational condition counted)"] = res.M - 1
    return res
