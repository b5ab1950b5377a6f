"""Reachable workspace of a mechanism by voxels, from the DART model (seed 000 §2.3).

Each ``[[workspace.chains]]`` entry of the sidecar is a serial chain: a point fixed in a link and
the moving joints on its path from the root, swept over their URDF limits. The forward
kinematics is DART's, evaluated in batches: for every grid value of every joint, DART's
``Joint.getRelativeTransform()`` is read once, and the point is carried through the path's
transforms (the same product DART's ``getWorldTransform`` forms); a run checks it against DART's
own ``getWorldTransform`` at random joint values (:func:`check_against_dart`, tolerance 1e-9 m).

Volume estimate (voxels of edge h): a voxel is *hit* when a sample falls in it; the joint grids
are fine enough that hits saturate (the sample step of joint j is ``spacing · h / lever_j``,
lever_j = max ‖∂p/∂q_j‖ over random samples, from DART's Jacobians). The hit set over-covers a
smooth boundary by half a voxel on average, so *boundary* voxels (hit, with a 6-neighbour not hit)
count one half: V = h³ (n_interior + n_boundary / 2). The convergence check halves h and asks for
a relative change below 2 %.

``kind = "intersection"``: the workspace is the voxels hit by every chain (the two halves of the
7-DOF device, whose U-joint must be reachable from both). A chain of fewer than three joints
sweeps a surface: its figure is the area of the projection on the ``plane`` (default ``xy``,
seed 002's Fig. 4), by pixels with the same estimator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hiro.mechanism import ChainSpec, Mechanism, MechanismError

CONVERGENCE_TOL = 0.02
DEFAULT_SPACING = 0.75


@dataclass
class ChainGrid:
    """One chain's joints with their sample grids, and the path's transforms from DART."""

    chain: ChainSpec
    joints: list[str]
    grids: list[np.ndarray]            # per chain joint: the sampled values [rad or m]
    factors: list                      # path from the root: ("const", T 4×4) or ("joint", k, (n_k,4,4))

    @property
    def samples(self) -> int:
        return int(np.prod([len(g) for g in self.grids]))


def _path(mech: Mechanism, link: str) -> list:
    """The joints from the root to ``link`` (root first)."""
    out = []
    b = mech.body(link)
    while b is not None:
        out.append(b.getParentJoint())
        b = b.getParentBodyNode()
    return out[::-1]


def levers(mech: Mechanism, chain: ChainSpec, n: int = 64, seed: int = 0) -> np.ndarray:
    """max over ``n`` random samples of ‖∂p/∂q_j‖ per chain joint (DART Jacobians) [m/rad or 1]."""
    rng = np.random.default_rng(seed)
    q0 = mech.q()
    idx = [mech.index[j] for j in chain.joints]
    lo = np.array([mech.skel.getDof(i).getPositionLowerLimit() for i in idx])
    hi = np.array([mech.skel.getDof(i).getPositionUpperLimit() for i in idx])
    best = np.zeros(len(idx))
    for _ in range(n):
        q = q0.copy()
        q[idx] = rng.uniform(lo, hi)
        mech.set_q(q)
        J = mech.point_jacobian(chain.link, chain.position)[:, idx]
        best = np.maximum(best, np.linalg.norm(J, axis=0))
    mech.set_q(q0)
    return best


def chain_grid(mech: Mechanism, chain: ChainSpec, h: float, spacing: float = DEFAULT_SPACING) -> ChainGrid:
    """Sample grids for voxel edge ``h`` [m] and the path's transforms, read from DART."""
    q0 = mech.q()
    lev = levers(mech, chain)
    grids = []
    for j, L in zip(chain.joints, lev):
        d = mech.skel.getDof(mech.index[j])
        lo, hi = d.getPositionLowerLimit(), d.getPositionUpperLimit()
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise MechanismError(f"{mech.spec.urdf}: joint {j} has no finite limits; the workspace needs ranges")
        n = max(2, int(math.ceil((hi - lo) * max(L, 1e-9) / (spacing * h))) + 1)
        grids.append(np.linspace(lo, hi, n))
    factors = []
    names = set(chain.joints)
    seen = []
    for jt in _path(mech, chain.link):
        moving = [jt.getDofName(i) for i in range(jt.getNumDofs())]
        if not moving:
            factors.append(("const", np.asarray(jt.getRelativeTransform().matrix())))
            continue
        if len(moving) != 1 or moving[0] not in names:
            raise MechanismError(f"{mech.spec.sidecar}: joint {jt.getName()} lies on the path to {chain.link} but is not in "
                                 f"the chain's joints {chain.joints}: a chain must list every moving joint on its path")
        k = chain.joints.index(moving[0])
        seen.append(moving[0])
        Ts = np.empty((len(grids[k]), 4, 4))
        for i, val in enumerate(grids[k]):
            jt.setPosition(0, float(val))
            Ts[i] = np.asarray(jt.getRelativeTransform().matrix())
        factors.append(("joint", k, Ts))
    mech.set_q(q0)
    extra = names - set(seen)
    if extra:
        raise MechanismError(f"{mech.spec.sidecar}: chain {chain.name!r} lists {sorted(extra)}, not on the path to {chain.link}")
    return ChainGrid(chain, list(chain.joints), grids, factors)


def _points_batches(cg: ChainGrid):
    """Yield (m, 3) world points for every grid combination, batched over the most proximal joint.

    p = F_1 F_2 … F_n · offset with F either constant or the DART transform of a joint's grid value."""
    # distal part: everything after the first joint factor, as a point set
    first = next(i for i, f in enumerate(cg.factors) if f[0] == "joint")
    P = np.asarray(cg.chain.position, float)[None, :]
    for f in reversed(cg.factors[first + 1:]):
        if f[0] == "const":
            T = f[1]
            P = P @ T[:3, :3].T + T[:3, 3]
        else:
            Ts = f[2]
            P = (np.einsum("kij,mj->kmi", Ts[:, :3, :3], P) + Ts[:, None, :3, 3]).reshape(-1, 3)
    pre = np.eye(4)
    for f in cg.factors[:first]:
        pre = pre @ f[1]
    for T in cg.factors[first][2]:
        W = pre @ T
        yield P @ W[:3, :3].T + W[:3, 3]


def check_against_dart(mech: Mechanism, cg: ChainGrid, n: int = 16, seed: int = 1) -> float:
    """Largest distance [m] between the batched product and DART's ``getWorldTransform`` at ``n``
    random grid combinations."""
    rng = np.random.default_rng(seed)
    q0 = mech.q()
    worst = 0.0
    for _ in range(n):
        pick = [int(rng.integers(len(g))) for g in cg.grids]
        P = np.asarray(cg.chain.position, float)
        T = np.eye(4)
        q = q0.copy()
        for f in cg.factors:
            if f[0] == "const":
                T = T @ f[1]
            else:
                T = T @ f[2][pick[f[1]]]
                q[mech.index[cg.joints[f[1]]]] = cg.grids[f[1]][pick[f[1]]]
        mech.set_q(q)
        worst = max(worst, float(np.linalg.norm(T[:3, :3] @ P + T[:3, 3] - mech.point(cg.chain.link, P))))
    mech.set_q(q0)
    return worst


@dataclass
class Lattice:
    """A voxel lattice: voxel (i, j, k) spans origin + h·[i, i+1) × …"""

    origin: np.ndarray
    h: float
    shape: tuple

    def index(self, P: np.ndarray):
        k = np.floor((P - self.origin) / self.h).astype(np.int64)
        ok = np.all((k >= 0) & (k < np.asarray(self.shape)), axis=1)
        return k[ok]


def bounding_box(cg: ChainGrid) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for P in _points_batches(cg):
        lo, hi = np.minimum(lo, P.min(0)), np.maximum(hi, P.max(0))
    return lo, hi


def occupancy(cg: ChainGrid, lat: Lattice, axes=(0, 1, 2)) -> np.ndarray:
    """Boolean occupancy of the chain's samples on ``lat``: voxels, or pixels of the projection
    on two ``axes`` (then ``lat`` is the 2-D lattice of those axes)."""
    occ = np.zeros(lat.shape, bool)
    ax = list(axes)
    for P in _points_batches(cg):
        k = lat.index(P[:, ax])
        occ[tuple(k[:, i] for i in range(len(ax)))] = True
    return occ


def weighted_count(occ: np.ndarray) -> float:
    """n_interior + n_boundary / 2 (boundary: occupied with a face-neighbour that is not)."""
    pad = np.pad(occ, 1)
    inner = occ.copy()
    for ax in range(occ.ndim):
        for s in (-1, 1):
            inner &= np.roll(pad, s, axis=ax)[tuple(slice(1, -1) for _ in range(occ.ndim))]
    n_in = int(inner.sum())
    return n_in + 0.5 * (int(occ.sum()) - n_in)


@dataclass
class Workspace:
    h: float
    volume: float | None              # m³ (3-D) or None
    area: float | None                # m² of the projection (surfaces) or None
    extent: np.ndarray                # (3,) m: span of the occupied voxels' centres
    lo: np.ndarray
    hi: np.ndarray
    samples: dict[str, int]
    dart_check_m: float
    occ: np.ndarray = field(repr=False, default=None)
    lattice: Lattice = field(repr=False, default=None)
    plane: str = "xy"

    def as_dict(self) -> dict:
        return {"voxel_m": self.h, "volume_m3": self.volume, "area_m2": self.area,
                "extent_m": self.extent.tolist(), "lo_m": self.lo.tolist(), "hi_m": self.hi.tolist(),
                "samples": self.samples, "fk_vs_dart_max_m": self.dart_check_m}


PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def workspace(mech: Mechanism, h: float, *, spacing: float = DEFAULT_SPACING, progress=None) -> Workspace:
    """The workspace at voxel edge ``h`` [m] (see the module docstring)."""
    spec = mech.spec
    if not spec.chains:
        raise MechanismError(f"{spec.sidecar}: no [[workspace.chains]]; the workspace needs the chains and their joint ranges")
    if not (h > 0 and math.isfinite(h)):
        raise MechanismError(f"--voxel must be > 0 m, got {h}")
    grids = [chain_grid(mech, c, h, spacing) for c in spec.chains]
    check = max(check_against_dart(mech, g) for g in grids)
    if check > 1e-9:
        raise RuntimeError(f"batched forward kinematics differs from DART by {check:.3g} m")
    samples = {g.chain.name: g.samples for g in grids}
    if sum(samples.values()) > 1e9:
        raise MechanismError(f"--voxel {h}: {sum(samples.values()):.3g} samples; give a larger voxel")
    grids.sort(key=lambda g: g.samples)
    lo, hi = bounding_box(grids[0])
    for g in grids[1:]:
        l2, h2 = bounding_box(g) if spec.workspace_kind == "serial" else (lo, hi)
        lo, hi = (np.maximum(lo, l2), np.minimum(hi, h2))
    if spec.workspace_kind == "serial" and len(grids) > 1:
        raise MechanismError(f"{spec.sidecar}: [workspace] kind = \"serial\" takes one chain")
    dims = 3 if len(grids[0].joints) >= 3 else 2
    plane = str(spec.raw.get("workspace", {}).get("plane", "xy"))
    if plane not in PLANES:
        raise MechanismError(f"{spec.sidecar}: [workspace] plane must be one of {', '.join(PLANES)}")
    origin = np.floor(lo / h) * h - h
    shape = tuple(int(x) for x in np.ceil((hi - origin) / h) + 2)
    if float(np.prod(shape[:dims])) > 4e8:
        raise MechanismError(f"--voxel {h}: {float(np.prod(shape[:dims])):.3g} voxels; give a larger voxel")
    lat = Lattice(origin, h, shape)
    if dims == 2:
        ax = PLANES[plane]
        lat2 = Lattice(origin[list(ax)], h, tuple(shape[a] for a in ax))
        occ = occupancy(grids[0], lat2, ax)
        area = weighted_count(occ) * h * h
        return Workspace(h, None, area, hi - lo, lo, hi, samples, check, occ, lat2, plane)
    occ = np.ones(shape, bool)
    for i, g in enumerate(grids):
        occ &= occupancy(g, lat)
        if progress:
            progress(i + 1, len(grids))
    if not occ.any():
        return Workspace(h, 0.0, None, np.zeros(3), lo, hi, samples, check, occ, lat)
    idx = np.argwhere(occ)
    c_lo = origin + h * (idx.min(0) + 0.5)     # voxel centres: their span estimates the extent
    c_hi = origin + h * (idx.max(0) + 0.5)
    return Workspace(h, weighted_count(occ) * h ** 3, None, c_hi - c_lo, c_lo, c_hi, samples, check, occ, lat)


@dataclass
class Convergence:
    coarse: Workspace
    fine: Workspace
    denser: Workspace | None = None    # same voxel, joint samples 1.5x denser per joint

    @property
    def sampling_change(self) -> float | None:
        """Relative change of the figure with 1.5x denser joint grids at the same voxel (how far
        the hit set is from saturated; it only grows with density)."""
        if self.denser is None:
            return None
        a = self.coarse.volume if self.coarse.volume is not None else self.coarse.area
        b = self.denser.volume if self.denser.volume is not None else self.denser.area
        return (b - a) / max(abs(b), 1e-300)

    @property
    def change(self) -> float:
        a = self.coarse.volume if self.coarse.volume is not None else self.coarse.area
        b = self.fine.volume if self.fine.volume is not None else self.fine.area
        return abs(b - a) / max(abs(b), 1e-300)

    @property
    def converged(self) -> bool:
        return self.change < CONVERGENCE_TOL


def converge(mech: Mechanism, h: float, *, spacing: float = DEFAULT_SPACING, sampling: bool = True, **kw) -> Convergence:
    """The workspace at ``h`` and at ``h / 2``; converged when the figure changes by < 2 %.
    ``sampling``: also at ``h`` with joint grids 1.5x denser (:attr:`Convergence.sampling_change`)."""
    return Convergence(workspace(mech, h, spacing=spacing, **kw), workspace(mech, h / 2, spacing=spacing, **kw),
                       workspace(mech, h, spacing=spacing / 1.5, **kw) if sampling else None)
