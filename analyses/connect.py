"""Connection analysis: which fingers must hold the tool, on which spheres, and how well
(spec §2-4, §6; T-RO 2013 §III).

For a tool (URDF + sidecar) and its working region (:mod:`hiro.analyses.region`):

1. **Finger IK per pose.** For every finger of the pool and every contact sphere, the finger's
   joint angles that put its seat on the sphere, at every pose of the region (DART FK/Jacobians,
   :func:`hiro.ik.solve_finger_ik`, warm-started from the nominal pose).
2. **Every candidate set.** Every subset of 2..5 fingers (at most one finger per sphere) and every
   assignment finger → contact. Per set: the mobility counted from the DART model
   (:mod:`hiro.analyses.mobility`: N, m, Σl, M, D, F_tool), requirements (2) M ≥ F_tool and
   (3) D ≥ M; the instantaneous ranks of D_tool and A = [J_CF, −D_tool]; PI = α W̄_A + β W_q
   (:mod:`hiro.performance`, W̄_A = W_A^(1/d) normalised) at every reachable pose.
3. **Verdict** in this order: requirement fails → unreachable at the nominal pose → reachable at
   fewer than ``min_reach`` of the poses → singular (an idle motion or a finger singularity at
   the nominal pose or anywhere in the region) → a joint on its limit at the nominal pose → ok.
4. **Choice.** The ok sets with the fewest fingers (the paper's "minimal acceptable number";
   the other fingers stay free), and among them the argmax of ``pi``: the worst-case PI over
   the reachable poses of the working region (equal to the nominal PI with one pose).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy.linalg import block_diag

from hiro.analyses.mobility import (RANK_TOL, MobilityCount, count_mobility, describe_idle, instantaneous,
                                    min_fingers_for)
from hiro.performance import (DEFAULT_VARIANT, VARIANTS, conditioning, normalise_w_a, performance_index, scale_vector,
                              w_a_all, w_a_dimension, w_q)
from hiro.analyses.region import Region, sample_region
from hiro.assembly import load_robot
from hiro.errors import HiroInputError
from hiro.ik import solve_finger_ik
from hiro.kinematics import Hand, ToolKinematics, check_finger, iso
from hiro.params import load_params, value
from hiro.robot import FINGERS, finger_joints
from hiro.tooldesc import ToolSpec, load_tool

LIMIT_TOL = 1e-6  # rad: a joint this close to its limit is "on" it


@dataclass
class SetResult:
    fingers: list[str]
    assignment: dict[str, str]
    M: int
    D: int
    F_tool: int
    rank: int                  # rank of D_tool at the nominal pose
    rank_mobility: int         # instantaneous mobility (nullity of A) minus idle motions
    pi: float                  # worst-case PI over the reachable poses (selection score)
    pi_nominal: float
    pi_median: float
    w_a: dict[str, float]      # all variants at the nominal pose
    w_q: float                 # at the nominal pose
    sigma_min: float           # σ_min of D̂_tool at the nominal pose
    sigma_min_finger: float    # smallest finger σ_min (Ĵ_Fi) at the nominal pose
    cond: float                # condition number of B̂ = Ĵ_CF⁻¹ D̂_tool at the nominal pose
    reachable_fraction: float
    worst_pose: int | None
    verdict: str               # "ok" | "rejected"
    reason: str
    kind: str                  # ok | requirement | unreachable | singular | joint_limit
    joint_angles_deg: dict[str, list[float]] = field(default_factory=dict)
    idle_motion: str = ""
    miss_mm: float = float("nan")  # unreachable sets: how far [mm] the worst contact is outside its finger's reach

    def as_json(self) -> dict:
        d = asdict(self)
        for k in ("pi", "pi_nominal", "pi_median", "cond", "sigma_min", "sigma_min_finger", "w_q", "miss_mm"):
            d[k] = _finite(d[k])
        d["w_a"] = {k: _finite(v) for k, v in d["w_a"].items()}
        return d


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else (None if math.isnan(x) else ("inf" if x > 0 else "-inf"))


@dataclass
class ConnectResult:
    tool: str
    urdf: str
    k: int
    F_tool: int
    variant: str
    poses: int
    sets: list[SetResult]
    chosen: SetResult | None
    mobility: MobilityCount | None
    min_fingers: int | None
    region: dict
    weights: dict
    table: object = field(default=None, repr=False)   # the per-pair IK table (not serialised)

    def as_json(self) -> dict:
        mob = None
        if self.mobility is not None:
            mob = dict(self.mobility.as_dict(), rank_mobility=self.chosen.rank_mobility,
                       requirement_2=self.mobility.requirement_2, requirement_3=self.mobility.requirement_3)
        chosen = None
        if self.chosen is not None:
            chosen = {"fingers": self.chosen.fingers, "assignment": self.chosen.assignment,
                      "pi": _finite(self.chosen.pi), "pi_nominal": _finite(self.chosen.pi_nominal),
                      "joint_angles": self.chosen.joint_angles_deg, "joint_angles_unit": "deg"}
        return {"format": "hiro-connect/1", "tool": self.tool, "urdf": self.urdf, "k": self.k,
                "F_tool": self.F_tool, "variant": self.variant, "poses": self.poses,
                "policy": "fewest fingers, then argmax pi (worst-case PI over the working region)",
                "weights": self.weights, "region": self.region, "min_fingers": self.min_fingers,
                "mobility": mob, "chosen": chosen, "sets": [s.as_json() for s in self.sets]}


class _PairTable:
    """IK results for every (finger, contact) at every pose."""

    def __init__(self, P: int, fingers: list[str], contacts: list[str]):
        shp = (P, len(fingers), len(contacts))
        self.q = np.zeros(shp + (3,))
        self.dist = np.full(shp, np.inf)
        self.reached = np.zeros(shp, bool)
        self.at_limit = np.zeros(shp, bool)
        self.J = np.zeros(shp + (3, 3))
        self.wq = np.zeros(shp)


class Evaluator:
    """The connection analysis of one tool, reusable for many candidate tools.

    Holds what is costly to build (the HIRO skeleton, :class:`~hiro.kinematics.Hand`, the tool
    skeleton) so that :meth:`evaluate` can judge a candidate (a nominal pose ᵇT_tool and,
    optionally, moved contact spheres) without reloading anything. :func:`analyse` is one
    :meth:`evaluate` at the sidecar's pose; ``hiro place`` and ``hiro design`` call
    :meth:`evaluate` for every candidate of their searches (:mod:`hiro.analyses.search`).
    """

    def __init__(self, tool: str | Path | ToolSpec, *, fingers: list[str] | None = None,
                 variant: str = DEFAULT_VARIANT, params: dict | None = None):
        if variant not in VARIANTS:
            raise HiroInputError(f"--variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
        self.params = P_ = params if params is not None else load_params()
        self.spec = spec = tool if isinstance(tool, ToolSpec) else load_tool(tool)
        self.pool = pool = list(FINGERS) if fingers is None else [check_finger(f) for f in fingers]
        if not pool:
            raise HiroInputError("--fingers: no finger given (leave out --fingers to use all five)")
        if len(set(pool)) != len(pool):
            raise HiroInputError("--fingers: a finger is named twice")
        self.variant = variant
        self.L = float(value(P_, "finger.l1")) + float(value(P_, "finger.l2"))
        self.gamma = float(value(P_, "performance_index.gamma"))
        self.alpha = float(value(P_, "performance_index.alpha"))
        self.beta = float(value(P_, "performance_index.beta"))
        self.robot = load_robot(P_)
        self.hand = Hand(self.robot)
        self.tskel = spec.skeleton()
        self.tk = ToolKinematics(self.tskel, spec.contacts, self.hand)
        self.scale = scale_vector(self.tk.n, [j.kind == "revolute" for j in spec.joints], self.L)
        self._mob: dict[tuple[str, ...], MobilityCount] = {}
        self._contact_joint = {c: self.tk.bodies[c].getParentJoint() for c in spec.contacts}
        self.nominal_contacts = {c: self._contact_joint[c].getTransformFromParentBodyNode().translation().copy()
                                 for c in spec.contacts}

    def set_contacts(self, positions: dict[str, np.ndarray] | None) -> None:
        """Move contact spheres: ``positions`` maps a contact to its centre [m] in its parent link's
        frame (the URDF fixed joint's origin); the others go back to the URDF's. ``None``: all
        back to the URDF."""
        positions = positions or {}
        for c, jnt in self._contact_joint.items():
            T = np.eye(4)
            T[:3, 3] = positions.get(c, self.nominal_contacts[c])
            jnt.setTransformFromParentBodyNode(iso(T))

    def mobility(self, fnames: list[str]) -> MobilityCount:
        key = tuple(fnames)
        if key not in self._mob:
            self._mob[key] = count_mobility(self.robot, self.tskel, list(fnames))
        return self._mob[key]

    def evaluate(self, region: Region, *, min_reach: float = 0.95, min_size: int = 2, max_size: int = 5,
                 sets: list[tuple[tuple[str, ...], tuple[str, ...]]] | None = None,
                 progress=None) -> ConnectResult:
        """Judge the candidate whose nominal pose is ``region.poses[0]`` (module docstring, steps
        1-4). ``sets`` restricts the evaluation to given (fingers, contacts) assignments."""
        if not 0.0 <= min_reach <= 1.0:
            raise HiroInputError(f"--min-reach must be in [0, 1], got {min_reach}")
        spec, hand, tk, pool = self.spec, self.hand, self.tk, self.pool
        P = region.poses.shape[0]
        contacts = spec.contacts
        nc = len(contacts)
        L = self.L
        if sets is not None:
            for fs, cs in sets:
                for f in fs:
                    if f not in pool:
                        raise HiroInputError(f"--fingers: {f} is not in the finger pool ({', '.join(pool)})")
                for c in cs:
                    if c not in contacts:
                        raise HiroInputError(f"contact {c!r} is not on the tool (it has {', '.join(contacts)})")
            used_f = sorted({pool.index(f) for fs, _ in sets for f in fs})
            used_c = sorted({contacts.index(c) for _, cs in sets for c in cs})
            need = {(pool.index(f), contacts.index(c)) for fs, cs in sets for f, c in zip(fs, cs)}
        else:
            used_f, used_c, need = range(len(pool)), range(nc), None

        # 1. contact positions, D̂_i rows and finger IK at every pose
        Dh = np.zeros((P, nc, 3, tk.n))
        Cb = np.zeros((P, nc, 3))
        table = _PairTable(P, pool, contacts)
        warm = {}
        for p in range(P):
            tk.set_pose_base(region.poses[p], region.joints[p] if spec.k else None)
            S = tk._S()
            for ci, c in enumerate(contacts):
                Cb[p, ci] = tk.contact_base(c)
                Dh[p, ci] = tk.D_i(c, S) * self.scale
            for fi in used_f:
                f = pool[fi]
                lo, hi = hand.lower[f], hand.upper[f]
                for ci in used_c:
                    if need is not None and (fi, ci) not in need:
                        continue
                    c = contacts[ci]
                    if p == 0:
                        r = solve_finger_ik(hand, f, Cb[p, ci])
                        warm[f, c] = r
                    else:
                        w = warm[f, c]
                        if not w.reached:
                            # every set using this pair is rejected at the nominal pose already
                            continue
                        r = solve_finger_ik(hand, f, Cb[p, ci], q0=w.q, seeds=0, max_iter=25)
                        if not r.reached:
                            r = solve_finger_ik(hand, f, Cb[p, ci], q0=w.q, seeds=2)
                    table.q[p, fi, ci] = r.q
                    table.dist[p, fi, ci] = r.distance
                    table.reached[p, fi, ci] = r.reached
                    table.at_limit[p, fi, ci] = bool(np.any(r.q - lo < LIMIT_TOL) or np.any(hi - r.q < LIMIT_TOL))
                    table.J[p, fi, ci] = r.J / L
                    table.wq[p, fi, ci] = w_q(r.q, lo, hi, self.gamma)
            if progress is not None:
                progress(p + 1, P)

        # 2. candidate sets
        results: list[SetResult] = []
        joint_names = [j.name for j in spec.joints]
        origin0 = region.poses[0][:3, 3]
        if sets is None:
            todo = []
            for n in range(max(2, min_size), min(max_size, len(pool), nc) + 1):
                for fs in itertools.combinations(range(len(pool)), n):
                    for cs in itertools.permutations(range(nc), n):
                        todo.append((fs, cs))
        else:
            todo = [(tuple(pool.index(f) for f in fs), tuple(contacts.index(c) for c in cs)) for fs, cs in sets]
        for fs, cs in todo:
            mob = self.mobility([pool[i] for i in fs])
            results.append(_evaluate(fs, cs, pool, contacts, mob, table, Dh, Cb, self.alpha, self.beta,
                                     self.variant, min_reach, origin0, joint_names, L, hand))
        # 3. choose
        ok = [s for s in results if s.verdict == "ok"]
        chosen = None
        min_fingers = None
        if ok:
            min_fingers = min(len(s.fingers) for s in ok)
            chosen = max((s for s in ok if len(s.fingers) == min_fingers), key=lambda s: s.pi)
        return ConnectResult(spec.name, str(spec.urdf), spec.k, spec.f_tool, self.variant, P, results, chosen,
                             self.mobility(chosen.fingers) if chosen else None, min_fingers,
                             dict(spec.region), {"alpha": self.alpha, "beta": self.beta, "gamma": self.gamma, "L": L},
                             table)


def analyse(tool: str | Path | ToolSpec, *, poses: int = 200, fingers: list[str] | None = None,
            variant: str = DEFAULT_VARIANT, seed: int = 0, min_reach: float = 0.95,
            min_size: int = 2, max_size: int = 5, progress=None, params: dict | None = None) -> ConnectResult:
    """Run the connection analysis (module docstring). ``fingers`` restricts the finger pool;
    ``progress(done, total)`` is called while the poses are solved."""
    if variant not in VARIANTS:
        raise HiroInputError(f"--variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    if not 0.0 <= min_reach <= 1.0:
        raise HiroInputError(f"--min-reach must be in [0, 1], got {min_reach}")
    ev = Evaluator(tool, fingers=fingers, variant=variant, params=params)
    region = sample_region(ev.spec, poses, seed)
    return ev.evaluate(region, min_reach=min_reach, min_size=min_size, max_size=max_size, progress=progress)


def _evaluate(fs, cs, pool, contacts, mob, table, Dh, Cb, alpha, beta, variant, min_reach, origin0,
              joint_names, L, hand) -> SetResult:
    n = len(fs)
    fnames = [pool[i] for i in fs]
    cnames = [contacts[i] for i in cs]
    assignment = dict(zip(fnames, cnames))
    fi, ci = np.array(fs), np.array(cs)
    reached = table.reached[:, fi, ci]            # (P, n)
    reach_all = reached.all(axis=1)
    frac = float(reach_all.mean())
    q0 = table.q[0, fi, ci]
    angles = {f: np.degrees(q0[i]).round(3).tolist() for i, f in enumerate(fnames)}
    base = dict(fingers=fnames, assignment=assignment, M=mob.M, D=mob.D, F_tool=mob.F_tool,
                reachable_fraction=frac, joint_angles_deg=angles)
    D_nom = Dh[0, ci].reshape(3 * n, -1)
    J_nom = table.J[0, fi, ci]
    inst = instantaneous(D_nom, block_diag(*J_nom), fnames)
    rank_mob = inst.rank_mobility - len(inst.idle)
    nan = float("nan")

    def result(verdict, kind, reason, pi=nan, pi_nom=nan, pi_med=nan, wa=None, wq0=nan, cond=None, worst=None, idle="",
               miss=nan):
        c = cond or {}
        return SetResult(**base, rank=inst.rank_D_tool, rank_mobility=rank_mob, pi=pi, pi_nominal=pi_nom,
                         pi_median=pi_med, w_a=wa or {}, w_q=wq0,
                         sigma_min=float(c.get("sigma_min_D_tool", [nan])[0]),
                         sigma_min_finger=float(c.get("sigma_min_finger", [nan])[0]),
                         cond=float(c.get("cond", [nan])[0]), worst_pose=worst,
                         verdict=verdict, reason=reason, kind=kind, idle_motion=idle, miss_mm=miss)

    if not mob.requirement_2:
        return result("rejected", "requirement", f"requirement (2) fails: M = {mob.M} < F_tool = {mob.F_tool}")
    if not mob.requirement_3:
        return result("rejected", "requirement",
                      f"requirement (3) fails: D = {mob.D} < M = {mob.M} (k = {mob.F_tool - 6} tool joints need "
                      f"3n - 6 >= k, i.e. at least {min_fingers_for(mob.F_tool - 6)} fingers)")
    if inst.idle:
        # a property of the tool and its contacts (D_tool), whatever the fingers reach
        words = describe_idle(inst.idle[0], cnames, Cb[0, ci], origin0, joint_names, L)
        return result("rejected", "singular",
                      f"singular: rank D_tool = {inst.rank_D_tool} < F_tool = {mob.F_tool}; idle motion: {words}",
                      idle=words)
    if not reach_all[0]:
        i = int(np.argmax(table.dist[0, fi, ci]))
        return result("rejected", "unreachable",
                      f"unreachable: {cnames[i]} is {table.dist[0, fi[i], ci[i]] * 1000:.1f} mm outside the "
                      f"{fnames[i]}'s reach at the nominal pose", miss=float(table.dist[0, fi[i], ci[i]] * 1000))
    idx = np.flatnonzero(reach_all)
    Dp = Dh[idx][:, ci].reshape(len(idx), 3 * n, -1)
    Jp = table.J[idx][:, fi, ci]
    wa = w_a_all(Dp, Jp)
    wq = table.wq[idx][:, fi, ci].sum(axis=1)
    pi_all = performance_index(normalise_w_a(wa[variant], w_a_dimension(variant, Dp.shape[-1], n)), wq, alpha, beta)
    cond = conditioning(Dp, Jp)
    wa0 = {k: float(v[0]) for k, v in wa.items()}
    common = dict(pi_nom=float(pi_all[0]), wa=wa0, wq0=float(wq[0]), cond=cond)
    if frac < min_reach:
        bad = np.flatnonzero(~reach_all)
        p = int(bad[np.argmax(table.dist[bad][:, fi, ci].max(axis=1))])
        i = int(np.argmax(table.dist[p, fi, ci]))
        return result("rejected", "unreachable",
                      f"unreachable over the working region: reachable at {frac:.0%} of {len(reach_all)} poses "
                      f"(worst: pose {p}, {cnames[i]} {table.dist[p, fi[i], ci[i]] * 1000:.1f} mm outside the "
                      f"{fnames[i]}'s reach)", worst=p, miss=float(table.dist[p, fi[i], ci[i]] * 1000), **common)
    if inst.uncontrollable_fingers:
        f = inst.uncontrollable_fingers[0]
        s = np.linalg.svd(J_nom[fnames.index(f)], compute_uv=False)[-1]
        return result("rejected", "singular",
                      f"singular: the {f} is at a finger singularity at the nominal pose (σ_min = {s:.2g})", **common)
    sing = (cond["sigma_min_D_rel"] < RANK_TOL) | (cond["sigma_min_finger"] < RANK_TOL)
    if sing.any():
        p = int(idx[np.argmax(sing)])
        return result("rejected", "singular", f"singular in the working region (pose {p})", worst=p, **common)
    lim = table.at_limit[0, fi, ci]
    if lim.any():
        i = int(np.argmax(lim))
        f = fnames[i]
        q = q0[i]
        lo, hi = hand.lower[f], hand.upper[f]
        j = int(np.argmax(np.minimum(np.abs(q - lo), np.abs(hi - q)) < LIMIT_TOL))
        side = "lower" if abs(q[j] - lo[j]) < LIMIT_TOL else "upper"
        return result("rejected", "joint_limit",
                      f"joint limit: {finger_joints(f)[j]} is at its {side} limit ({math.degrees(q[j]):.1f}°) "
                      f"at the nominal pose", **common)
    worst = int(idx[int(np.argmin(pi_all))])
    return result("ok", "ok", "ok", pi=float(np.min(pi_all)), pi_med=float(np.median(pi_all)), worst=worst, **common)


def format_result(res: ConnectResult, *, all_sets: bool = False) -> str:
    """Human tables: the candidate sets (M, D, rank, PI, reach, verdict), then the chosen set with
    its joint angles (the analogue of the paper's Tables IV and VI)."""
    lines = [f"tool {res.tool}: k = {res.k} tool joints, F_tool = {res.F_tool}; W_A variant {res.variant}; "
             f"{res.poses} poses of the working region"]
    hdr = f"{'fingers':<28} {'assignment':<34} {'M':>2} {'D':>2} {'rank':>4} {'PI':>9} {'reach':>6}  verdict"
    lines.append(hdr)
    lines.append("-" * len(hdr))
    order = sorted(res.sets, key=lambda s: (s.verdict != "ok", len(s.fingers), -(s.pi if math.isfinite(s.pi) else -1e300)))
    shown = order if all_sets else [s for s in order if s.verdict == "ok"][:15] + \
        _one_per_reason([s for s in order if s.verdict != "ok"])
    for s in shown:
        asg = ",".join(f"{f[:2]}>{c.replace('contact_', 'C')}" for f, c in s.assignment.items())
        pi = f"{s.pi:9.4f}" if math.isfinite(s.pi) else f"{'-':>9}"
        verdict = "ok" if s.verdict == "ok" else f"rejected: {s.reason}"
        lines.append(f"{','.join(s.fingers):<28} {asg:<34} {s.M:>2} {s.D:>2} {s.rank:>4} {pi} {s.reachable_fraction:6.0%}  {verdict}")
    n_ok = sum(s.verdict == "ok" for s in res.sets)
    lines.append(f"({len(res.sets)} sets x assignments evaluated, {n_ok} ok; --all lists every one)")
    if res.chosen is None:
        lines.append("no finger set works: " + _why_none(res))
        return "\n".join(lines)
    c, m = res.chosen, res.mobility
    lines.append("")
    lines.append(f"chosen: {', '.join(c.fingers)}  ({', '.join(f'{f} -> {k}' for f, k in c.assignment.items())})")
    lines.append(f"  mobility: N = {m.N}, m = {m.m}, sum l = {m.sum_l}, M = {m.M}, D = {m.D}, F_tool = {m.F_tool}, "
                 f"rank mobility = {c.rank_mobility}; minimum finger count {res.min_fingers}")
    lines.append(f"  PI = {c.pi:.4f} (worst over the region), {c.pi_nominal:.4f} at the nominal pose; "
                 f"W_q = {c.w_q:.4f}; sigma_min(D_tool) = {c.sigma_min:.3g}, cond = {c.cond:.3g}")
    lines.append("  W_A variants at the nominal pose: " + ", ".join(f"{k} = {v:.4g}" for k, v in c.w_a.items()))
    lines.append("  joint angles at the nominal pose [deg]:")
    lines.append(f"    {'finger':<8} {'contact':<10} {'j1':>8} {'j2':>8} {'j3':>8}")
    for f, a in c.joint_angles_deg.items():
        lines.append(f"    {f:<8} {c.assignment[f]:<10} {a[0]:8.2f} {a[1]:8.2f} {a[2]:8.2f}")
    return "\n".join(lines)


def _one_per_reason(rejected: list[SetResult]) -> list[SetResult]:
    seen, out = set(), []
    for s in rejected:
        key = (len(s.fingers), s.kind)
        if key not in seen:
            seen.add(key)
            out.append(s)
    return out


def _why_none(res: ConnectResult) -> str:
    """The counts of rejections by kind, then the nearest miss: the unreachable set whose worst
    contact is closest to its finger's reach (else one example of the commonest other reason)."""
    kinds: dict[str, int] = {}
    for s in res.sets:
        kinds[s.kind] = kinds.get(s.kind, 0) + 1
    parts = [f"{v} {k.replace('_', ' ')}" for k, v in sorted(kinds.items())]
    misses = [s for s in res.sets if math.isfinite(s.miss_mm)]
    if misses:
        near = min(misses, key=lambda s: s.miss_mm)
        asg = ", ".join(f"{f} -> {c}" for f, c in near.assignment.items())
        reason = near.reason.removeprefix("unreachable: ").removeprefix("unreachable over the working region: ")
        return f"{', '.join(parts)}; nearest miss {near.miss_mm:.1f} mm: {','.join(near.fingers)} ({asg}): {reason}"
    sample = next((s.reason for s in res.sets if s.kind != "requirement"), res.sets[0].reason if res.sets else "")
    return f"{', '.join(parts)} (e.g. {sample})"
