"""``hiro place``: search the tool's nominal pose ᵇT_tool for the finger sets that can hold it.

Variables x = (δp, w) ∈ R⁶: ᵇp_tool = p₀ + δp [m], ᵇR_tool = R₀ · exp([w×]) (w a rotation
vector [rad]), around the sidecar's pose (p₀, R₀) when it has one, else around the centroid of
the fingers' mid-range seats with R₀ = I. Bounds: |δp_i| ≤ ``span_m``, |w_i| ≤ ``rot_span_deg``.

Objective (maximised; scipy minimises −score): for each candidate the connection analysis
(:meth:`hiro.analyses.connect.Evaluator.evaluate`, the same evaluation ``hiro connect`` runs)
over ``poses`` poses of the sidecar's working region moved to the candidate (the same seeded
draws, :func:`hiro.analyses.region.sample_region`), with **full reachability** (``min_reach =
1``), over the sets of ≥ 3 fingers (2 fingers never hold a tool, spec §2.3). A candidate's score is

* the worst-case PI of the set ``hiro connect`` would choose (fewest fingers, then argmax PI),
  minus 100 per finger beyond 3, when some set is ok;
* otherwise a penalty below any PI that still ranks candidates, best set first:
  −1000 − 1000·(mean over the poses of the summed IK miss distances [m]) − 10·(unreached
  fraction) for an unreachable set; −500 for a singular set, −400 for one with a joint on its limit.

The search is :func:`hiro.analyses.search.differential_evolution` (seeded, its population
evaluated on Dask). The initial population holds the start pose (when there is one) and the
Kabsch fits (:func:`hiro.kinematics.kabsch`) of the spheres onto the fingers' mid-range seats
for every finger set, best fit per set (a quarter of the population), and, with a start pose,
a local cloud around it (σ = 5 mm, 10°) for the rest of the first half; the other half is a
Latin hypercube over the bounds. **Check:** the best members of the final population,
the start pose and the best pose found per finger set are re-evaluated over ``check_poses``
poses (the region of ``hiro connect --poses check_poses --seed seed``, of which the search's
poses are the first ``poses``); the chosen pose is the best by that check that reaches every
check pose. With the start pose among the checked ones, the answer is never worse than the
sidecar's pose on the check region.
"""

from __future__ import annotations

import itertools
import math
import uuid
from dataclasses import dataclass, field

import numpy as np

from hiro.analyses.connect import ConnectResult, Evaluator, SetResult
from hiro.analyses.mobility import min_fingers_for
from hiro.analyses.region import sample_region
from hiro.analyses.search import Objective, PopulationMap, differential_evolution
from hiro.analyses.toolwrite import finite, pose_json
from hiro.errors import HiroInputError
from hiro.kinematics import kabsch, so3_exp
from hiro.tooldesc import ToolSpec, load_tool

PENALTY = 1000.0


def pose_of(x, p0: np.ndarray, R0: np.ndarray) -> np.ndarray:
    """ᵇT_tool from the search variables x[:6] (module docstring)."""
    T = np.eye(4)
    T[:3, :3] = R0 @ so3_exp(np.asarray(x[3:6], float))
    T[:3, 3] = p0 + np.asarray(x[:3], float)
    return T


def x_of(T: np.ndarray, p0: np.ndarray, R0: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return np.concatenate([T[:3, 3] - p0, Rotation.from_matrix(R0.T @ T[:3, :3]).as_rotvec()])


def set_score(s: SetResult, res: ConnectResult, pool: list[str], contacts: list[str]) -> float:
    """A set's score (module docstring): its worst-case PI when ok, else the ranked penalty."""
    if s.verdict == "ok":
        return float(s.pi) - 100.0 * (len(s.fingers) - 3)
    if s.kind == "unreachable":
        t = res.table
        fi = np.array([pool.index(f) for f in s.fingers])
        ci = np.array([contacts.index(s.assignment[f]) for f in s.fingers])
        d = t.dist[:, fi, ci].copy()             # (P, n); inf for pairs skipped after the nominal pose
        d0 = t.dist[0, fi, ci]
        d = np.where(np.isfinite(d), d, d0[None, :])
        miss = float(np.mean(np.sum(np.where(t.reached[:, fi, ci], 0.0, d), axis=1)))
        return -PENALTY - 1000.0 * miss - 10.0 * (1.0 - s.reachable_fraction)
    if s.kind == "singular":
        return -500.0
    if s.kind == "joint_limit":
        return -400.0
    return -2.0 * PENALTY


def candidate_score(res: ConnectResult, pool, contacts) -> float:
    scores = [set_score(s, res, pool, contacts) for s in res.sets if s.kind != "requirement"]
    return max(scores) if scores else -3.0 * PENALTY


def _per_set(res: ConnectResult) -> dict:
    """finger set → (worst-case PI, assignment) of its best ok assignment."""
    out = {}
    for s in res.sets:
        if s.verdict == "ok":
            k = ",".join(s.fingers)
            if k not in out or s.pi > out[k][0]:
                out[k] = (float(s.pi), dict(s.assignment))
    return out


@dataclass
class PlaceObjective(Objective):
    spec: ToolSpec
    pool: list[str] | None
    variant: str
    poses: int
    seed: int
    p0: np.ndarray
    R0: np.ndarray
    min_size: int
    max_size: int
    min_reach: float = 1.0
    key: str = field(default_factory=lambda: uuid.uuid4().hex)

    def build(self):
        return Evaluator(self.spec, fingers=self.pool, variant=self.variant)

    def evaluate(self, ev: Evaluator, x, poses: int) -> ConnectResult:
        T = pose_of(x, self.p0, self.R0)
        region = sample_region(self.spec, poses, self.seed, pose=T)
        return ev.evaluate(region, min_reach=self.min_reach, min_size=self.min_size, max_size=self.max_size)

    def score(self, ev, x):
        res = self.evaluate(ev, x, self.poses)
        return -candidate_score(res, ev.pool, ev.spec.contacts), _per_set(res)


@dataclass
class CheckObjective(PlaceObjective):
    """The same evaluation over ``poses`` check poses, every set size; detail = a summary."""

    def score(self, ev, x):
        res = self.evaluate(ev, x, self.poses)
        c = res.chosen
        summary = {"chosen": None if c is None else {"fingers": c.fingers, "assignment": c.assignment,
                                                     "pi": float(c.pi), "pi_nominal": float(c.pi_nominal),
                                                     "sigma_min": float(c.sigma_min),
                                                     "reachable_fraction": c.reachable_fraction,
                                                     "joint_angles_deg": c.joint_angles_deg},
                   "per_set": _per_set(res), "min_fingers": res.min_fingers,
                   "reason": None if c else _best_reason(res, ev)}
        return -candidate_score(res, ev.pool, ev.spec.contacts), summary


def _best_reason(res: ConnectResult, ev: Evaluator) -> str:
    """The reason of the set closest to working (highest score)."""
    cands = [s for s in res.sets if s.kind != "requirement"]
    if not cands:
        return "no set meets the requirements"
    return max(cands, key=lambda s: set_score(s, res, ev.pool, ev.spec.contacts)).reason


def mid_seats(ev: Evaluator) -> dict[str, np.ndarray]:
    """Each pool finger's seat at mid-range joint angles, Σ_b [m]."""
    out = {}
    for f in ev.pool:
        ev.hand.set_q(f, 0.5 * (ev.hand.lower[f] + ev.hand.upper[f]))
        out[f] = ev.hand.seat_base(f)
    return out


def kabsch_seeds(ev: Evaluator, n: int) -> list[tuple[float, np.ndarray]]:
    """Per set of ``n`` fingers, the ᵇT_tool that best lays ``n`` spheres on their mid-range
    seats (Kabsch over every assignment); sorted by the fit residual [m]."""
    seats = mid_seats(ev)
    spec = ev.spec
    ev.tk.set_pose_base(np.eye(4))
    P = {c: ev.tk.contact_in_tool(c) for c in spec.contacts}
    out = []
    for fs in itertools.combinations(ev.pool, n):
        best = None
        target = np.array([seats[f] for f in fs])
        for cs in itertools.permutations(spec.contacts, n):
            src = np.array([P[c] for c in cs])
            T = kabsch(src, target)
            r = float(np.sqrt(np.mean(np.sum((src @ T[:3, :3].T + T[:3, 3] - target) ** 2, axis=1))))
            if best is None or r < best[0]:
                best = (r, T)
        out.append(best)
    return sorted(out, key=lambda b: b[0])


@dataclass
class PlaceResult:
    tool: str
    start: dict | None                      # the sidecar's pose and its check, or None
    best: dict                              # chosen pose and its check
    per_set: list[dict]                     # best pose per finger set (check values)
    search: dict                            # settings, evaluations, generations, seconds
    T: np.ndarray = field(repr=False, default=None)

    def as_json(self) -> dict:
        return {"format": "hiro-design/1", "command": "place", "tool": self.tool, "start": self.start,
                "best": self.best, "per_set": self.per_set, "search": self.search}


def _check_json(T, summary, energy) -> dict:
    c = summary["chosen"]
    return {"pose": pose_json(T), "score": finite(-energy),
            "fingers": c["fingers"] if c else None, "assignment": c["assignment"] if c else None,
            "pi": finite(c["pi"]) if c else None, "pi_nominal": finite(c["pi_nominal"]) if c else None,
            "sigma_min": finite(c["sigma_min"]) if c else None,
            "reachable_fraction": c["reachable_fraction"] if c else 0.0,
            "joint_angles_deg": c["joint_angles_deg"] if c else None, "reason": summary["reason"]}


def place(tool, *, client, fingers: list[str] | None = None, variant: str = "E", seed: int = 0,
          poses: int = 12, check_poses: int = 200, popsize: int = 24, iterations: int = 15,
          span_mm: float | None = None, rot_span_deg: float = 180.0, top: int = 6,
          progress=None) -> PlaceResult:
    """Run the pose search (module docstring) on the Dask ``client``."""
    import time

    t0 = time.perf_counter()
    spec = tool if isinstance(tool, ToolSpec) else load_tool(tool, require_pose=False)
    if poses < 1 or check_poses < 1:
        raise HiroInputError("--poses and --check-poses must be >= 1")
    if not 0 < rot_span_deg <= 180:
        raise HiroInputError(f"--rot-span-deg must be in (0, 180], got {rot_span_deg}")
    ev = Evaluator(spec, fingers=fingers, variant=variant)
    nc = len(spec.contacts)
    n_min = max(3, min_fingers_for(spec.k))
    if n_min > min(nc, len(ev.pool)):
        raise HiroInputError(f"{spec.urdf.name}: a tool with k = {spec.k} joints needs {n_min} fingers on "
                             f"{n_min} spheres; it has {nc} spheres and the pool {len(ev.pool)} fingers")
    seeds = kabsch_seeds(ev, n_min)
    if spec.has_pose:
        p0, R0 = spec.pose[:3, 3].copy(), spec.pose[:3, :3].copy()
    else:
        p0, R0 = np.mean(list(mid_seats(ev).values()), axis=0), np.eye(3)
        p0 = seeds[0][1][:3, 3].copy() if seeds else p0
    span = (0.04 if spec.has_pose else 0.08) if span_mm is None else span_mm / 1000.0
    if not span > 0:
        raise HiroInputError(f"--span-mm must be > 0, got {span_mm}")
    rs = math.radians(rot_span_deg)
    bounds = np.array([[-span, span]] * 3 + [[-rs, rs]] * 3)
    kab = [x_of(T, p0, R0) for _, T in seeds]
    if spec.has_pose:
        # the start, a local cloud around it (σ 5 mm, 10°) and the Kabsch fits share half the population
        rng = np.random.default_rng(seed)
        n_local = max(0, popsize // 2 - 1 - min(len(kab), popsize // 4))
        cloud = [np.concatenate([rng.normal(0, 0.005, 3), rng.normal(0, math.radians(10), 3)]) for _ in range(n_local)]
        members = [np.zeros(6)] + cloud + kab[: popsize // 4]
    else:
        members = kab[: max(1, popsize // 2)]
    common = dict(spec=spec, pool=fingers, variant=variant, seed=seed, p0=p0, R0=R0)
    obj = PlaceObjective(poses=poses, min_size=n_min, max_size=min(5, nc), **common)
    out = differential_evolution(obj, bounds, client=client, seed=seed, popsize=popsize, maxiter=iterations,
                                 members=members, progress=progress)

    # check: best of the final population, the start pose, the best pose per finger set
    order = np.argsort(out.energies, kind="stable")
    cands: list[np.ndarray] = []
    for i in order:
        if len(cands) >= top:
            break
        if not any(np.allclose(out.population[i], c) for c in cands):
            cands.append(out.population[i])
    best_per_set: dict[str, tuple[float, np.ndarray]] = {}
    for x, e, per in out.records:
        for k, (pi, _) in per.items():
            if k not in best_per_set or pi > best_per_set[k][0]:
                best_per_set[k] = (pi, x)
    set_keys = sorted(best_per_set)
    xs = ([np.zeros(6)] if spec.has_pose else []) + cands + [best_per_set[k][1] for k in set_keys]
    chk = CheckObjective(poses=check_poses, min_size=2, max_size=5, **common)
    pm = PopulationMap(client, chk, progress, total=len(xs))
    checked = pm.evaluate(xs)
    start = None
    off = 0
    if spec.has_pose:
        start = _check_json(spec.pose, checked[0][1], checked[0][0])
        off = 1
    ranked = list(range(len(xs)))
    full = [i for i in ranked if checked[i][1]["chosen"] and checked[i][1]["chosen"]["reachable_fraction"] >= 1.0]
    pick = min(full or ranked, key=lambda i: (checked[i][0], i))
    T_best = pose_of(xs[pick], p0, R0)
    best = _check_json(T_best, checked[pick][1], checked[pick][0])
    best["origin"] = "start pose" if (spec.has_pose and pick == 0) else (
        "search" if pick < off + len(cands) else f"best for {set_keys[pick - off - len(cands)]}")
    per_set = []
    for j, k in enumerate(set_keys):
        i = off + len(cands) + j
        summ = checked[i][1]
        pi_chk, asg = summ["per_set"].get(k, (float("nan"), None))
        per_set.append({"fingers": k.split(","), "assignment": asg, "pi": finite(pi_chk),
                        "pi_search": finite(best_per_set[k][0]), "pose": pose_json(pose_of(xs[i], p0, R0)),
                        "ok_on_check": k in summ["per_set"]})
    per_set.sort(key=lambda d: (len(d["fingers"]), -(d["pi"] if isinstance(d["pi"], float) else -1e300)))
    search = {"seed": seed, "poses": poses, "check_poses": check_poses, "popsize": popsize,
              "iterations": iterations, "generations": out.generations, "evaluations": out.evaluations + len(xs),
              "span_mm": span * 1000, "rot_span_deg": rot_span_deg, "variant": variant,
              "start": "sidecar [pose]" if spec.has_pose else "Kabsch fit of the spheres on mid-range seats",
              "kabsch_seeds": len(seeds), "workers": len(client.scheduler_info().get("workers", {})),
              "seconds": time.perf_counter() - t0}
    return PlaceResult(spec.name, start, best, per_set, search, T_best)


def format_place(r: PlaceResult) -> str:
    lines = [f"hiro place {r.tool}: {r.search['evaluations']} candidate evaluations on {r.search['workers']} "
             f"Dask workers, {r.search['seconds']:.1f} s (seed {r.search['seed']}; search over "
             f"{r.search['poses']} region poses, check over {r.search['check_poses']})"]

    def row(label, d):
        pi = f"{d['pi']:.4f}" if isinstance(d.get("pi"), float) else "-"
        fs = ",".join(d["fingers"]) if d.get("fingers") else "none"
        reach = f"{d.get('reachable_fraction', 0):.0%}" if "reachable_fraction" in d else ""
        return f"  {label:<14} {fs:<26} PI {pi:>9}  reach {reach:>5}  {_pose_str(d['pose'])}"

    if r.start is not None:
        lines.append(row("sidecar pose", r.start))
        if r.start["fingers"] is None:
            lines.append(f"                 (no set works: {r.start['reason']})")
    lines.append(row("best pose", r.best) + f"  [{r.best['origin']}]")
    if r.best["fingers"] is None:
        lines.append(f"  no pose found where a set holds the tool over the whole region: {r.best['reason']}")
    if r.per_set:
        lines.append("best pose per finger set (PI worst case over the check region):")
        for d in r.per_set:
            pi = f"{d['pi']:.4f}" if isinstance(d["pi"], float) else "-"
            asg = ",".join(f"{f[:2]}>{c.replace('contact_', 'C')}" for f, c in (d["assignment"] or {}).items())
            lines.append(f"  {','.join(d['fingers']):<26} {asg:<22} PI {pi:>9}  {_pose_str(d['pose'])}")
    return "\n".join(lines)


def _pose_str(pj: dict) -> str:
    p = [v * 1000 for v in pj["position"]]
    r = pj["rpy_deg"]
    return f"p = ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) mm, rpy = ({r[0]:.2f}, {r[1]:.2f}, {r[2]:.2f})°"

