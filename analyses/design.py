"""``hiro design``: where the contact spheres sit on the tool, jointly with its pose, for force
transmission (spec §3.3-3.4; the paper's redesigned knife, Fig. 15).

**Admissible placements** (the SPEC file, TOML): per contact, in its parent link's frame,

    [contacts.contact_1]
    box_mm = [20, 20, 20]                      # edges of a box centred on the current centre
    # center_mm = [40, -15, 0]                 #   (or on this point)
    [contacts.contact_2]
    lower_mm = [-40, -25, 0]                   # or an explicit box
    upper_mm = [-20, -5, 10]
    [contacts.contact_3]
    segment_mm = [[-10, 25, 0], [10, 25, 0]]   # or a segment

A zero edge keeps that coordinate; contacts not listed stay where they are. An empty box
(negative edge, lower > upper), an unknown contact or key: :class:`~hiro.errors.HiroInputError`.

**Wrenches** to display (``--wrenches FILE``, TOML; default: ±``design.unit_force`` along each
axis of Σ_tool, ±``design.unit_moment`` about each, and the holding wrench against the tool's
weight, ``params/hiro3.toml``):

    frame = "tool"            # or "base" (Σ_b); the weight is always from gravity
    weight = true             # add the holding wrench −m g (about the tool origin)
    [[wrench]]
    name = "cut"
    force = [0.0, 0.0, -2.0]  # N
    moment = [0.0, 0.0, 0.0]  # N m, about the tool origin

**Objective** (minimised). Variables: the pose (as :mod:`hiro.analyses.placement`) and each free
contact's coordinates in its box (or the segment parameter). Per candidate: the connection
evaluation over the working region with full reachability
(:meth:`hiro.analyses.connect.Evaluator.evaluate`, the same code as ``hiro connect``) of the
sets with the baseline's minimum finger count (``hiro connect`` on the tool as given; the pool
restricted by ``--fingers``); the forces are those of the set it chooses (argmax worst-case PI).
No ok set of that size (unreachable, singular, a joint on its limit, or more fingers needed) →
10⁴ − score (:func:`hiro.analyses.placement.candidate_score`). Otherwise, at the nominal pose,
for each wrench w the force-distribution QP of :mod:`hiro.control.distribution` (force limit
``finger.max_fingertip_force``, magnet pull-off ``magnet.pull_off_force`` along the seat's axis)
gives f_C with D_toolᵀ f_C = F_w (eq. 13); the energy is

    max_w max_i ‖f_Ci(w)‖  [N]        (+100 + 10 ‖residual‖ when some wrench is infeasible)

the largest fingertip force needed to display the wrench set. ``--min-pi X`` adds the
constraint worst-case PI ≥ X (5000 + shortfall below it). The baseline is the tool as
given (sidecar pose, URDF spheres), evaluated the same way; the search starts from the start
pose with each sphere at its current place (projected onto its region). The search, its check over
``check_poses`` region poses and the never-worse-than-the-start rule are those of ``hiro place``.
"""

from __future__ import annotations

import math
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hiro.analyses.connect import Evaluator, analyse
from hiro.analyses.mobility import min_fingers_for
from hiro.analyses.placement import candidate_score, pose_of, set_score
from hiro.analyses.region import sample_region
from hiro.analyses.search import Objective, PopulationMap, differential_evolution
from hiro.analyses.toolwrite import finite, pose_json
from hiro.errors import HiroInputError
from hiro.params import load_params, read_toml, value
from hiro.tooldesc import ToolSpec, load_tool

BIG = 1.0e4
AXES = "xyz"


# ---------------------------------------------------------------- SPEC and wrench files

@dataclass
class Placement:
    """Where one contact may go: ``kind`` "box" (lo, hi (3,) m) or "segment" (a, b (3,) m)."""
    contact: str
    kind: str
    a: np.ndarray
    b: np.ndarray

    @property
    def free_axes(self) -> list[int]:
        return [i for i in range(3) if self.b[i] > self.a[i]] if self.kind == "box" else [0]

    def bounds(self) -> list[tuple[float, float]]:
        if self.kind == "box":
            return [(float(self.a[i]), float(self.b[i])) for i in self.free_axes]
        return [(0.0, 1.0)]

    def position(self, base: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.kind == "box":
            p = np.clip(base.copy(), self.a, self.b)
            for k, i in enumerate(self.free_axes):
                p[i] = v[k]
            return p
        return self.a + float(v[0]) * (self.b - self.a)

    def start(self, base: np.ndarray) -> np.ndarray:
        """The variables of the current centre (its projection onto the segment)."""
        if self.kind == "box":
            return np.array([base[i] for i in self.free_axes])
        d = self.b - self.a
        t = float(np.dot(base - self.a, d) / max(np.dot(d, d), 1e-30))
        return np.array([min(max(t, 0.0), 1.0)])


def _mm3(t, key, where):
    v = t[key]
    try:
        a = np.asarray(v, float)
    except (TypeError, ValueError):
        raise HiroInputError(f"{where}: {key} must be 3 numbers [mm], got {v!r}") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise HiroInputError(f"{where}: {key} must be 3 finite numbers [mm], got {v!r}")
    return a / 1000.0


def load_spec(path: str | Path, contacts: list[str], current: dict[str, np.ndarray]) -> list[Placement]:
    """Read the SPEC file (module docstring); every problem is one line naming the file."""
    path = Path(path)
    if not path.is_file():
        raise HiroInputError(f"--contacts {path}: no such file")
    raw = read_toml(path, label=f"--contacts {path}")
    unknown = set(raw) - {"contacts"}
    if unknown:
        raise HiroInputError(f"--contacts {path}: unknown key {sorted(unknown)[0]!r} (only [contacts.<name>] tables)")
    tables = raw.get("contacts")
    if not isinstance(tables, dict) or not tables:
        raise HiroInputError(f"--contacts {path}: no [contacts.<name>] table")
    out = []
    for c, t in tables.items():
        where = f"--contacts {path}: [contacts.{c}]"
        if c not in contacts:
            raise HiroInputError(f"{where}: unknown contact {c!r}; the tool has {', '.join(contacts)}")
        if not isinstance(t, dict):
            raise HiroInputError(f"{where}: must be a table")
        bad = set(t) - {"box_mm", "center_mm", "lower_mm", "upper_mm", "segment_mm", "note"}
        if bad:
            raise HiroInputError(f"{where}: unknown key {sorted(bad)[0]!r} (box_mm [+ center_mm], "
                                 f"lower_mm + upper_mm, or segment_mm)")
        kinds = [k for k in ("box_mm", "lower_mm", "segment_mm") if k in t]
        if len(kinds) != 1:
            raise HiroInputError(f"{where}: give exactly one of box_mm, lower_mm/upper_mm, segment_mm")
        if "box_mm" in t:
            edge = _mm3(t, "box_mm", where)
            if np.any(edge < 0):
                raise HiroInputError(f"{where}: box_mm {np.round(edge * 1000, 3).tolist()} has a negative edge: "
                                     f"the box is empty")
            centre = _mm3(t, "center_mm", where) if "center_mm" in t else current[c]
            lo, hi = centre - edge / 2, centre + edge / 2
            out.append(Placement(c, "box", lo, hi))
        elif "lower_mm" in t:
            if "upper_mm" not in t:
                raise HiroInputError(f"{where}: lower_mm needs upper_mm")
            lo, hi = _mm3(t, "lower_mm", where), _mm3(t, "upper_mm", where)
            if np.any(lo > hi):
                i = int(np.argmax(lo > hi))
                raise HiroInputError(f"{where}: the box is empty: lower_mm {AXES[i]} = {lo[i] * 1000:g} > "
                                     f"upper_mm {AXES[i]} = {hi[i] * 1000:g}")
            out.append(Placement(c, "box", lo, hi))
        else:
            seg = t["segment_mm"]
            try:
                a = np.asarray(seg, float)
            except (TypeError, ValueError):
                a = None
            if a is None or a.shape != (2, 3) or not np.all(np.isfinite(a)):
                raise HiroInputError(f"{where}: segment_mm must be two points [[x, y, z], [x, y, z]] in mm")
            if np.linalg.norm(a[1] - a[0]) == 0:
                raise HiroInputError(f"{where}: segment_mm has zero length: the segment is empty of choice "
                                     f"(use box_mm = [0, 0, 0] with center_mm to fix a sphere)")
            out.append(Placement(c, "segment", a[0] / 1000, a[1] / 1000))
        if "center_mm" in t and "box_mm" not in t:
            raise HiroInputError(f"{where}: center_mm goes with box_mm")
    return out


@dataclass
class Wrench:
    name: str
    force: np.ndarray     # (3,) N
    moment: np.ndarray    # (3,) N m about the tool origin
    frame: str            # "tool" | "base" | "weight"


def default_wrenches(params: dict | None = None) -> list[Wrench]:
    P = params if params is not None else load_params()
    fu, mu = float(value(P, "design.unit_force")), float(value(P, "design.unit_moment"))
    out = []
    for i, a in enumerate(AXES):
        for s in (1, -1):
            e = np.zeros(3)
            e[i] = s
            out.append(Wrench(f"{'+' if s > 0 else '-'}F{a}", fu * e, np.zeros(3), "tool"))
    for i, a in enumerate(AXES):
        for s in (1, -1):
            e = np.zeros(3)
            e[i] = s
            out.append(Wrench(f"{'+' if s > 0 else '-'}M{a}", np.zeros(3), mu * e, "tool"))
    out.append(Wrench("weight", np.zeros(3), np.zeros(3), "weight"))
    return out


def load_wrenches(path: str | Path) -> list[Wrench]:
    path = Path(path)
    if not path.is_file():
        raise HiroInputError(f"--wrenches {path}: no such file")
    raw = read_toml(path, label=f"--wrenches {path}")
    bad = set(raw) - {"frame", "weight", "wrench"}
    if bad:
        raise HiroInputError(f"--wrenches {path}: unknown key {sorted(bad)[0]!r} (frame, weight, [[wrench]])")
    frame = raw.get("frame", "tool")
    if frame not in ("tool", "base"):
        raise HiroInputError(f"--wrenches {path}: frame must be \"tool\" or \"base\", got {frame!r}")
    out = []
    for i, w in enumerate(raw.get("wrench", [])):
        where = f"--wrenches {path}: wrench {i + 1}"
        if not isinstance(w, dict) or set(w) - {"name", "force", "moment"}:
            raise HiroInputError(f"{where}: keys are name, force [N], moment [N m]")
        vec = {}
        for k in ("force", "moment"):
            try:
                vec[k] = np.asarray(w.get(k, [0, 0, 0]), float)
            except (TypeError, ValueError):
                vec[k] = None
            if vec[k] is None or vec[k].shape != (3,) or not np.all(np.isfinite(vec[k])):
                raise HiroInputError(f"{where}: {k} must be 3 finite numbers")
        out.append(Wrench(str(w.get("name", f"w{i + 1}")), vec["force"], vec["moment"], frame))
    if raw.get("weight", False) is True:
        out.append(Wrench("weight", np.zeros(3), np.zeros(3), "weight"))
    if not out:
        raise HiroInputError(f"--wrenches {path}: no wrench given")
    return out


# ---------------------------------------------------------------- evaluation of one candidate

class ForceModel:
    """Fingertip forces needed to display the wrenches through a set, with the distribution QP."""

    def __init__(self, ev: Evaluator, n: int, params: dict | None = None):
        from hiro.control.distribution import DistributionLimits, ForceDistribution

        P = params if params is not None else load_params()
        self.max_force = float(value(P, "finger.max_fingertip_force"))
        self.pull_off = float(value(P, "magnet.pull_off_force"))
        lim = DistributionLimits(max_force=np.full(n, self.max_force), pull_off=np.full(n, self.pull_off))
        self.qp = ForceDistribution(n, ev.tk.n, lim)
        self.ev = ev
        self.gravity = np.array([0.0, 0.0, -9.81])

    def wrench_base(self, w: Wrench, T: np.ndarray) -> np.ndarray:
        """col[force (Σ_b), moment about the tool origin (Σ_b)], padded with 0 for tool joints."""
        ev = self.ev
        out = np.zeros(ev.tk.n)
        R = T[:3, :3]
        if w.frame == "weight":
            sk = ev.tskel
            m = sk.getMass()
            g_b = ev.hand.R_wb.T @ self.gravity
            com_b = ev.hand.to_base(sk.getCOM())
            F = -m * g_b                              # the fingers hold the tool against gravity
            out[:3], out[3:6] = F, np.cross(com_b - T[:3, 3], F)
        elif w.frame == "tool":
            out[:3], out[3:6] = R @ w.force, R @ w.moment
        else:
            out[:3], out[3:6] = w.force, w.moment
        return out

    def forces(self, fingers, contacts, q_nominal, T, joints, wrenches) -> dict:
        """Per wrench the contact-force norms [N] (n,), feasibility and residual norm."""
        ev = self.ev
        ev.tk.set_pose_base(T, joints)
        for f, q in zip(fingers, q_nominal):
            ev.hand.set_q(f, q)
        D = ev.tk.D_tool(list(contacts))
        pull = []
        for f in fingers:
            d = ev.hand.to_base(ev.hand.sensor[f].getWorldTransform().translation()) - ev.hand.seat_base(f)
            pull.append(d / np.linalg.norm(d))
        pull = np.array(pull)
        norms, feas, resid = [], [], []
        for w in wrenches:
            r = self.qp.solve(D, self.wrench_base(w, T), pull)
            norms.append(np.linalg.norm(np.asarray(r.f_C).reshape(-1, 3), axis=1))
            feas.append(bool(r.feasible))
            resid.append(float(np.linalg.norm(r.residual)))
        sD = np.linalg.svd(D, compute_uv=False)
        return {"norms": np.array(norms), "feasible": np.array(feas), "residual": np.array(resid),
                "sigma_min_D_tool": float(sD[-1])}


def force_energy(fr: dict) -> float:
    fmax = float(fr["norms"].max())
    if fr["feasible"].all():
        return fmax
    return 100.0 + fmax + 10.0 * float(fr["residual"].sum())


@dataclass
class DesignObjective(Objective):
    spec: ToolSpec
    pool: list[str] | None
    fingers: tuple[str, ...] | None    # a fixed set (--fingers), else connect's choice per candidate
    contacts: tuple[str, ...] | None
    n_fingers: int                     # the minimum finger count to keep
    min_size: int
    placements: list[Placement]
    wrenches: list[Wrench]
    p0: np.ndarray
    R0: np.ndarray
    current: dict          # contact -> centre as given (parent frame) [m]
    poses: int
    seed: int
    variant: str = "E"
    baseline: bool = False  # evaluate the tool as given (sidecar pose, URDF spheres), whatever x
    min_pi: float | None = None  # worst-case PI floor (--min-pi); below it: 5000 + shortfall
    key: str = field(default_factory=lambda: uuid.uuid4().hex)

    def build(self):
        ev = Evaluator(self.spec, fingers=self.pool, variant=self.variant)
        return ev, ForceModel(ev, self.n_fingers)

    def split(self, x):
        """pose T, contact positions (parent frames) from the variables."""
        if self.baseline:
            return pose_of(np.zeros(6), self.p0, self.R0), dict(self.current)
        T = pose_of(x[:6], self.p0, self.R0)
        pos, k = {}, 6
        for pl in self.placements:
            m = len(pl.bounds())
            pos[pl.contact] = pl.position(self.current[pl.contact], x[k:k + m])
            k += m
        return T, pos

    def run(self, ctx, x, poses):
        """(energy, connect result, chosen set, forces or None) of one candidate."""
        ev, fm = ctx
        T, pos = self.split(x)
        ev.set_contacts(pos)
        region = sample_region(self.spec, poses, self.seed, pose=T)
        if self.fingers:
            res = ev.evaluate(region, min_reach=1.0, sets=[(self.fingers, self.contacts)])
        else:
            res = ev.evaluate(region, min_reach=1.0, min_size=self.min_size, max_size=self.n_fingers)
        c = res.chosen
        if c is None or len(c.fingers) != self.n_fingers:
            return BIG - candidate_score(res, ev.pool, ev.spec.contacts), res, None, None
        fi = [ev.pool.index(f) for f in c.fingers]
        ci = [ev.spec.contacts.index(c.assignment[f]) for f in c.fingers]
        q0 = res.table.q[0, fi, ci]
        fr = fm.forces(c.fingers, [c.assignment[f] for f in c.fingers], q0, T,
                       region.joints[0] if self.spec.k else None, self.wrenches)
        if self.min_pi is not None and c.pi < self.min_pi and not self.baseline:
            return BIG / 2 + (self.min_pi - c.pi), res, c, fr
        return force_energy(fr), res, c, fr

    def score(self, ctx, x):
        e, _, _, _ = self.run(ctx, x, self.poses)
        return e, None


@dataclass
class DesignCheck(DesignObjective):
    def score(self, ctx, x):
        e, res, c, fr = self.run(ctx, x, self.poses)
        if c is None:
            best = max((s for s in res.sets if s.kind != "requirement"),
                       key=lambda s: set_score(s, res, ctx[0].pool, ctx[0].spec.contacts))
            d = {"verdict": "rejected", "reason": best.reason if res.chosen is None else
                 f"needs {len(res.chosen.fingers)} fingers", "pi": float("nan"), "sigma_min_hat": float("nan"),
                 "reachable_fraction": best.reachable_fraction, "fingers": None, "assignment": None}
        else:
            d = {"verdict": "ok", "reason": "ok", "pi": float(c.pi), "sigma_min_hat": float(c.sigma_min),
                 "reachable_fraction": c.reachable_fraction, "fingers": c.fingers, "assignment": c.assignment}
        if fr is not None:
            d.update(norms=fr["norms"].tolist(), feasible=fr["feasible"].tolist(),
                     residual=fr["residual"].tolist(), sigma_min_D_tool=fr["sigma_min_D_tool"])
        return e, d


# ---------------------------------------------------------------- the search

@dataclass
class DesignResult:
    tool: str
    wrenches: list[str]
    baseline: dict
    design: dict
    contacts: dict                  # contact -> {"before", "after"} positions (parent frame, m)
    search: dict
    T: np.ndarray = field(repr=False, default=None)
    positions: dict = field(repr=False, default_factory=dict)

    def as_json(self) -> dict:
        return {"format": "hiro-design/1", "command": "design", "tool": self.tool, "wrenches": self.wrenches, "baseline": self.baseline,
                "design": self.design, "contacts": self.contacts, "search": self.search}


def _summary(T, chk: dict, energy: float, conn) -> dict:
    out = {"fingers": chk.get("fingers"), "assignment": chk.get("assignment"),
           "pose": pose_json(T), "max_fingertip_force": finite(max(map(max, chk["norms"]))) if "norms" in chk else None,
           "energy": finite(energy), "force_norms": chk.get("norms"), "feasible": chk.get("feasible"),
           "sigma_min_D_tool": finite(chk["sigma_min_D_tool"]) if "sigma_min_D_tool" in chk else None,
           "sigma_min_D_hat": finite(chk["sigma_min_hat"]), "pi_set": finite(chk["pi"]),
           "reachable_fraction": chk["reachable_fraction"], "verdict": chk["verdict"], "reason": chk["reason"]}
    if conn is not None:
        c = conn.chosen
        out["connect"] = {"fingers": c.fingers if c else None, "assignment": c.assignment if c else None,
                          "pi": finite(c.pi) if c else None, "min_fingers": conn.min_fingers,
                          "reachable_fraction": c.reachable_fraction if c else None}
    return out


def design(tool, spec_file, *, client, wrenches_file=None, fingers: list[str] | None = None, seed: int = 0,
           poses: int = 12, check_poses: int = 200, popsize: int = 30, iterations: int = 20,
           span_mm: float = 20.0, rot_span_deg: float = 30.0, top: int = 6, variant: str = "E",
           min_pi: float | None = None, progress=None, connect_check=True) -> DesignResult:
    """Run the design search (module docstring) on the Dask ``client``."""
    t0 = time.perf_counter()
    P = load_params()
    spec = tool if isinstance(tool, ToolSpec) else load_tool(tool)
    ev = Evaluator(spec, fingers=fingers)
    current = {c: ev.nominal_contacts[c].copy() for c in spec.contacts}
    placements = load_spec(spec_file, spec.contacts, current)
    wrenches = load_wrenches(wrenches_file) if wrenches_file else default_wrenches()
    if not span_mm >= 0 or not 0 <= rot_span_deg <= 180:
        raise HiroInputError("--span-mm must be >= 0 and --rot-span-deg in [0, 180]")
    base_conn = analyse(spec, poses=check_poses, seed=seed, min_reach=1.0, fingers=fingers)
    if base_conn.chosen is None:
        raise HiroInputError(f"{spec.urdf.name}: no finger set reaches the whole working region at the sidecar's "
                             f"pose (hiro connect --min-reach 1); run `hiro place` first")
    n_fingers = base_conn.min_fingers
    p0, R0 = spec.pose[:3, 3].copy(), spec.pose[:3, :3].copy()
    span, rs = span_mm / 1000.0, math.radians(rot_span_deg)
    bounds = [(-span, span)] * 3 + [(-rs, rs)] * 3
    start = [0.0] * 6
    for pl in placements:
        bounds += pl.bounds()
        start += pl.start(current[pl.contact]).tolist()
    bounds = np.array(bounds, float)
    # a zero-width bound (a fixed pose): keep it out of the optimiser's way with a tiny width
    bounds[:, 1] = np.maximum(bounds[:, 1], bounds[:, 0] + 1e-12)
    x_start = np.array(start)
    common = dict(spec=spec, pool=fingers, fingers=None, contacts=None, n_fingers=n_fingers,
                  min_size=max(3, min_fingers_for(spec.k)), placements=placements, wrenches=wrenches,
                  p0=p0, R0=R0, seed=seed, variant=variant, current=current, min_pi=min_pi)
    obj = DesignObjective(poses=poses, **common)
    out = differential_evolution(obj, bounds, client=client, seed=seed, popsize=popsize, maxiter=iterations,
                                 members=[x_start], progress=progress)
    order = np.argsort(out.energies, kind="stable")
    xs = [x_start]
    for i in order:
        if len(xs) > top:
            break
        if not any(np.allclose(out.population[i], c) for c in xs):
            xs.append(out.population[i])
    chk = DesignCheck(poses=check_poses, **common)
    checked = PopulationMap(client, chk, progress, total=len(xs)).evaluate(xs)
    ok = [i for i in range(len(xs)) if checked[i][1]["verdict"] == "ok"]
    pick = min(ok or [0], key=lambda i: (checked[i][0], i))
    # the baseline: the tool as given (its spheres may lie outside the admissible regions)
    base_chk = PopulationMap(client, DesignCheck(poses=check_poses, baseline=True, **common)).evaluate([x_start])[0]
    T_b = pose_of(np.zeros(6), p0, R0)
    T_d, pos_d = obj.split(xs[pick])
    design_conn = None
    if connect_check:
        ev.set_contacts(pos_d)
        design_conn = ev.evaluate(sample_region(spec, check_poses, seed, pose=T_d), min_reach=1.0)
        ev.set_contacts(None)
    baseline = _summary(T_b, base_chk[1], base_chk[0], base_conn)
    designed = _summary(T_d, checked[pick][1], checked[pick][0], design_conn)
    contacts = {c: {"before": [round(float(v), 7) for v in current[c]],
                    "after": [round(float(v), 7) for v in pos_d.get(c, current[c])],
                    "moved_mm": round(float(np.linalg.norm(pos_d.get(c, current[c]) - current[c]) * 1000), 3),
                    "parent": spec.contact_parent[c]} for c in spec.contacts}
    search = {"seed": seed, "poses": poses, "check_poses": check_poses, "popsize": popsize,
              "iterations": iterations, "generations": out.generations, "evaluations": out.evaluations + len(xs) + 1,
              "span_mm": span_mm, "rot_span_deg": rot_span_deg, "min_pi": min_pi, "picked": "start" if pick == 0 else "search",
              "workers": len(client.scheduler_info().get("workers", {})), "seconds": time.perf_counter() - t0,
              "limits": {"max_force_N": float(value(P, "finger.max_fingertip_force")),
                         "pull_off_N": float(value(P, "magnet.pull_off_force"))}}
    return DesignResult(spec.name, [w.name for w in wrenches], baseline, designed, contacts, search, T_d, pos_d)


def format_design(r: DesignResult) -> str:
    b, d = r.baseline, r.design
    lines = [f"hiro design {r.tool}: {r.search['evaluations']} candidate evaluations on {r.search['workers']} Dask "
             f"workers, {r.search['seconds']:.1f} s (seed {r.search['seed']}; {len(r.wrenches)} wrenches, limits "
             f"{r.search['limits']['max_force_N']:g} N per finger, pull-off {r.search['limits']['pull_off_N']:g} N)"]

    def num(v, f):
        return f.format(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else f"{'-':>12}"

    def sset(x):
        return ", ".join(f"{f}>{c.replace('contact_', 'C')}" for f, c in (x.get("assignment") or {}).items()) or "-"

    lines.append(f"  {'':<28} {'baseline':>12} {'design':>12}")
    lines.append(f"  {'max fingertip force [N]':<28} {num(b['max_fingertip_force'], '{:12.4f}')} "
                 f"{num(d['max_fingertip_force'], '{:12.4f}')}")
    lines.append(f"  {'sigma_min(D_tool) [1, m]':<28} {num(b['sigma_min_D_tool'], '{:12.4g}')} "
                 f"{num(d['sigma_min_D_tool'], '{:12.4g}')}")
    lines.append(f"  {'worst-case PI':<28} {num(b['pi_set'], '{:12.4f}')} {num(d['pi_set'], '{:12.4f}')}")
    bc, dc = b.get("connect") or {}, d.get("connect") or {}
    lines.append(f"  {'fingers needed (connect)':<28} {num(bc.get('min_fingers'), '{:12d}')} "
                 f"{num(dc.get('min_fingers'), '{:12d}')}")
    lines.append(f"  set: baseline {sset(b)}; design {sset(d)}"
                 + ("" if dc.get("fingers") == d.get("fingers") else f" (connect chooses {dc.get('fingers')})"))
    if b.get("force_norms") and d.get("force_norms"):
        lines.append("  fingertip-force norms per wrench [N], per finger of each set (baseline -> design):")
        n = len(b["force_norms"][0])
        lines.append("    " + f"{'wrench':<8}" + "".join(f"{'#' + str(i + 1):>20}" for i in range(n)))
        for k, w in enumerate(r.wrenches):
            cells = "".join(f"{b['force_norms'][k][i]:>10.3f} -> {d['force_norms'][k][i]:<6.3f}" for i in range(n))
            lines.append(f"    {w:<8}{cells}")
    lines.append("  contacts (parent link frame, mm):")
    for c, v in r.contacts.items():
        bb = ", ".join(f"{x * 1000:.1f}" for x in v["before"])
        aa = ", ".join(f"{x * 1000:.1f}" for x in v["after"])
        lines.append(f"    {c:<10} ({bb}) -> ({aa})  moved {v['moved_mm']:.1f} mm")
    lines.append(f"  pose: {_p(b['pose'])} -> {_p(d['pose'])}")
    if d["verdict"] != "ok":
        lines.append(f"  no candidate passed the check: {d['reason']}")
    return "\n".join(lines)


def _p(pj):
    p = [v * 1000 for v in pj["position"]]
    r = pj["rpy_deg"]
    return f"({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) mm / ({r[0]:.1f}, {r[1]:.1f}, {r[2]:.1f})°"


def plot_forces(r: DesignResult, path: str | Path) -> bytes:
    """The analogue of the paper's Fig. 15: fingertip-force norms per wrench, baseline vs design."""
    import io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    b = np.array(r.baseline["force_norms"])
    d = np.array(r.design["force_norms"])
    n = b.shape[1]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    x = np.arange(len(r.wrenches))
    wdt = 0.8 / n
    for ax, data, title, summ in ((axes[0], b, "baseline (tool as given)", r.baseline),
                                  (axes[1], d, "design", r.design)):
        for i, (f, c) in enumerate(summ["assignment"].items()):
            ax.bar(x + (i - (n - 1) / 2) * wdt, data[:, i], wdt, label=f"{f} ({c})")
        ax.legend(fontsize=8)
        ax.axhline(data.max(), color="k", lw=0.8, ls="--")
        ax.set_xticks(x, r.wrenches, rotation=45)
        ax.set_title(f"{title}: max {data.max():.3f} N")
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("fingertip force norm ‖f_Ci‖ [N]")
    fig.suptitle(f"{r.tool}: fingertip forces needed to display each wrench (distribution QP)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()
