"""Closed-chain mechanisms: a URDF (a tree) + a TOML sidecar that closes its loops, built in DART.

The built-in mechanisms are the haptic devices of the source documents (``mechanisms/``:
``seven-dof-haptic`` seed 000, ``two-dof-haptic`` seed 002, ``urological-5dof`` seed 003); any URDF
with a sidecar of the same stem works the same way. Sidecar (every table optional except
``[mechanism]``)::

    [mechanism]
    name = "urological-5dof"
    description = "..."
    space = "planar"          # "spatial" (default) or "planar": Grübler with 6 or 3 (eq. M = λ(N − m − 1) + Σl)
    independent = ["q1", "q2", "q3", "q4", "q5"]   # independent coordinates (default: every moving joint); the others follow from the loops
    end_effector = { link = "endoscope", position = [0, 0, 0] }   # [m] in the link frame

    [[loops]]                 # one per loop closure (URDF cannot say them; DART's parsers never make loops)
    type = "ball"             # "ball": the two points coincide (DART BallJointConstraint, 3 conditions)
                              # "weld": the two bodies keep their relative pose (WeldJointConstraint, 6)
    body_a = "link1"
    point_a = [0.135, 0, 0]   # [m] in body_a's frame
    body_b = "link4"
    point_b = [-0.075, 0, 0]  # [m] in body_b's frame (ball)

    [nominal]                 # joint values [rad or m] from which the closure solver starts
    q1 = 1.047

    [workspace]               # the point whose reachable set is computed, and how (see analyses.mech_workspace)
    kind = "intersection"     # "intersection" of serial chains (seed 000) or "serial" (one chain)
    [[workspace.chains]]
    name = "user interface"; link = "ui_ujoint"; position = [0, 0, 0]
    joints = ["ui_yaw", "ui_prismatic", "ui_pitch", "ui_roll"]

A universal joint is a ``ball`` loop plus its one rotational condition; when the axes are not known
(seed 000) only the ball is closed and the sidecar says so. A revolute closure of a planar
linkage is a ``ball`` with ``space = "planar"`` (the out-of-plane conditions are identically
satisfied; the loop-closure Jacobian's rank shows it).

Everything below asks DART: positions and Jacobians of the bodies of one skeleton. The loop
conditions φ(q) = 0 and their Jacobian A = ∂φ/∂q (rows: conditions, columns: the skeleton's DOFs)
come from ``getLinearJacobian`` / ``getAngularJacobian``; the closed-chain velocity map of a point
is ``J_c = J_act − J_dep A_dep⁺ A_act`` (q̇_dep = −A_dep⁺ A_act q̇_act).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import dartpy as dart
import numpy as np

from hiro.errors import HiroInputError
from hiro.model import load_skeleton, validate_urdf
from hiro.params import read_toml

BUILTIN = {"seven-dof-haptic": "seven_dof_haptic", "two-dof-haptic": "two_dof_haptic",
           "urological-5dof": "urological_5dof"}
LOOP_TYPES = {"ball": 3, "weld": 6}
DEFAULT_ERP = 0.2
CLOSE_STEP = 0.05  # rad or m: the largest step of an independent coordinate between closure solves


class MechanismError(HiroInputError):
    """A mechanism URDF or sidecar that is malformed, or a request it cannot answer."""


def mechanisms_dir() -> Path:
    import hiro.mechanisms

    return Path(hiro.mechanisms.__file__).parent


@dataclass(frozen=True)
class LoopSpec:
    kind: str                 # "ball" | "weld"
    body_a: str
    body_b: str
    point_a: np.ndarray       # (3,) m, body_a frame
    point_b: np.ndarray       # (3,) m, body_b frame

    @property
    def dim(self) -> int:
        return LOOP_TYPES[self.kind]


@dataclass(frozen=True)
class ChainSpec:
    name: str
    link: str
    position: np.ndarray
    joints: list[str]


@dataclass
class MechanismSpec:
    name: str
    urdf: Path
    sidecar: Path
    description: str
    space: str
    actuated: list[str]
    end_effector: tuple[str, np.ndarray] | None
    loops: list[LoopSpec]
    nominal: dict[str, float]
    workspace_kind: str
    chains: list[ChainSpec]
    raw: dict = field(default_factory=dict)

    @property
    def lam(self) -> int:
        """λ of Grübler's formula: 6 spatial, 3 planar."""
        return 3 if self.space == "planar" else 6


def resolve(name: str | Path) -> Path:
    """A built-in name, or a ``.urdf`` / ``.toml`` path: the URDF path."""
    s = str(name)
    if s in BUILTIN:
        return mechanisms_dir() / f"{BUILTIN[s]}.urdf"
    p = Path(s)
    if p.suffix == ".toml":
        p = p.with_suffix(".urdf")
    if p.suffix != ".urdf":
        raise MechanismError(f"{s}: unknown mechanism; give {', '.join(BUILTIN)} or a mechanism .urdf with its .toml sidecar")
    if not p.is_file():
        raise MechanismError(f"{p}: no such mechanism URDF")
    return p


def _vec3(t: dict, key: str, where: str, default=None) -> np.ndarray:
    v = t.get(key, default)
    try:
        a = np.asarray(v, float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise MechanismError(f"{where}: {key} must be three numbers [m], got {v!r}")
    return a


def load_mechanism(name: str | Path) -> MechanismSpec:
    """Read and validate a mechanism (URDF + sidecar); every problem is one line naming the file."""
    urdf = resolve(name)
    root = validate_urdf(urdf)
    side = urdf.with_suffix(".toml")
    if not side.is_file():
        raise MechanismError(f"{side}: missing TOML sidecar for {urdf.name} (its [mechanism] table and [[loops]])")
    raw = read_toml(side, error=MechanismError)
    mt = raw.get("mechanism")
    if not isinstance(mt, dict):
        raise MechanismError(f"{side}: missing [mechanism] table")
    links = {l.get("name") for l in root.findall("link")}
    moving = [j.get("name") for j in root.findall("joint") if j.get("type") in ("revolute", "prismatic", "continuous")]
    space = str(mt.get("space", "spatial"))
    if space not in ("spatial", "planar"):
        raise MechanismError(f"{side}: [mechanism] space must be \"spatial\" or \"planar\", got {space!r}")
    actuated = list(mt.get("independent", moving))
    for j in actuated:
        if j not in moving:
            raise MechanismError(f"{side}: [mechanism] independent names {j!r}, which is not a moving joint of {urdf.name}")
    ee = None
    if "end_effector" in mt:
        t = mt["end_effector"]
        if not isinstance(t, dict) or t.get("link") not in links:
            raise MechanismError(f"{side}: [mechanism] end_effector needs link = <a link of {urdf.name}> and position")
        ee = (str(t["link"]), _vec3(t, "position", f"{side}: end_effector", [0, 0, 0]))
    loops = []
    for i, t in enumerate(raw.get("loops", [])):
        where = f"{side}: [[loops]] #{i + 1}"
        kind = t.get("type")
        if kind not in LOOP_TYPES:
            raise MechanismError(f"{where}: type must be one of {', '.join(LOOP_TYPES)}, got {kind!r}")
        for k in ("body_a", "body_b"):
            if t.get(k) not in links:
                raise MechanismError(f"{where}: {k} {t.get(k)!r} is not a link of {urdf.name}")
        if t["body_a"] == t["body_b"]:
            raise MechanismError(f"{where}: body_a and body_b are the same link")
        loops.append(LoopSpec(kind, t["body_a"], t["body_b"], _vec3(t, "point_a", where, [0, 0, 0]),
                              _vec3(t, "point_b", where, [0, 0, 0])))
    if len(actuated) < len(moving) and not loops:
        raise MechanismError(f"{side}: [mechanism] independent lists {len(actuated)} of the {len(moving)} moving joints of "
                             f"{urdf.name}, but no [[loops]] closes a loop to determine the others; add the loop closure(s)")
    nominal = {}
    for k, val in raw.get("nominal", {}).items():
        if k not in moving:
            raise MechanismError(f"{side}: [nominal] names {k!r}, which is not a moving joint of {urdf.name}")
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
            raise MechanismError(f"{side}: [nominal] {k} must be a number, got {val!r}")
        nominal[k] = float(val)
    wt = raw.get("workspace", {})
    chains = []
    for i, t in enumerate(wt.get("chains", [])):
        where = f"{side}: [[workspace.chains]] #{i + 1}"
        if t.get("link") not in links:
            raise MechanismError(f"{where}: link {t.get('link')!r} is not a link of {urdf.name}")
        js = list(t.get("joints", []))
        for j in js:
            if j not in moving:
                raise MechanismError(f"{where}: joint {j!r} is not a moving joint of {urdf.name}")
        chains.append(ChainSpec(str(t.get("name", f"chain {i + 1}")), t["link"], _vec3(t, "position", where, [0, 0, 0]), js))
    kind = str(wt.get("kind", "serial"))
    if kind not in ("serial", "intersection"):
        raise MechanismError(f"{side}: [workspace] kind must be \"serial\" or \"intersection\", got {kind!r}")
    return MechanismSpec(str(mt.get("name", urdf.stem)), urdf, side, str(mt.get("description", "")), space,
                         actuated, ee, loops, nominal, kind, chains, raw)


class Mechanism:
    """The DART model of a mechanism: one skeleton (root welded to the world) and its loop
    constraints in a world. ``q`` arrays are in the skeleton's DOF order (``dofs``)."""

    def __init__(self, spec: MechanismSpec, *, erp: float = DEFAULT_ERP, gravity=(0.0, 0.0, 0.0)):
        self.spec = spec
        self.skel = load_skeleton(spec.urdf, name=spec.name)
        self.world = dart.simulation.World()
        self.world.setGravity(np.asarray(gravity, float))
        self.world.setTimeStep(1e-3)
        self.dofs = [self.skel.getDof(i).getName() for i in range(self.skel.getNumDofs())]
        self.index = {n: i for i, n in enumerate(self.dofs)}
        self.act = np.array([self.index[j] for j in spec.actuated], int)
        self.dep = np.array([i for i in range(len(self.dofs)) if i not in set(self.act.tolist())], int)
        self.bodies = {l.body_a: self.skel.getBodyNode(l.body_a) for l in spec.loops}
        self.bodies.update({l.body_b: self.skel.getBodyNode(l.body_b) for l in spec.loops})
        q = self.skel.getPositions()
        for k, v in spec.nominal.items():
            q[self.index[k]] = v
        self.skel.setPositions(q)
        self.world.addSkeleton(self.skel)
        self.constraints = []
        self.erp = erp

    # --- DART queries -----------------------------------------------------------------------------
    def body(self, name: str):
        b = self.skel.getBodyNode(name)
        if b is None:
            raise MechanismError(f"{self.spec.urdf}: no link {name!r}")
        return b

    def point(self, link: str, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """World position (3,) [m] of ``offset`` in ``link``'s frame."""
        T = self.body(link).getWorldTransform()
        return np.asarray(T.rotation()) @ np.asarray(offset, float) + np.asarray(T.translation())

    def point_jacobian(self, link: str, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """∂p/∂q (3 × n_dofs) in the world frame, from DART."""
        return np.asarray(self.skel.getLinearJacobian(self.body(link), np.asarray(offset, float)))

    def body_jacobian(self, link: str, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """[ω; v] Jacobian (6 × n_dofs), world frame, from DART."""
        b = self.body(link)
        return np.vstack([np.asarray(self.skel.getAngularJacobian(b)),
                          np.asarray(self.skel.getLinearJacobian(b, np.asarray(offset, float)))])

    def set_q(self, q) -> None:
        self.skel.setPositions(np.asarray(q, float))

    def q(self) -> np.ndarray:
        return np.asarray(self.skel.getPositions(), float).copy()

    # --- loop closures ----------------------------------------------------------------------------
    def loop_residual(self) -> np.ndarray:
        """φ(q): ball p_a − p_b (3) [m]; weld the rotation vector of R_a R_bᵀ (3) [rad] and p_a − p_b."""
        out = []
        for l in self.spec.loops:
            d = self.point(l.body_a, l.point_a) - self.point(l.body_b, l.point_b)
            if l.kind == "weld":
                Ra = np.asarray(self.body(l.body_a).getWorldTransform().rotation())
                Rb = np.asarray(self.body(l.body_b).getWorldTransform().rotation())
                out.append(_rotvec(Ra @ Rb.T))
            out.append(d)
        return np.concatenate(out) if out else np.zeros(0)

    def loop_jacobian(self) -> np.ndarray:
        """A = ∂φ/∂q (n_conditions × n_dofs) from DART's Jacobians (rotation rows: ω_a − ω_b)."""
        rows = []
        for l in self.spec.loops:
            if l.kind == "weld":
                rows.append(np.asarray(self.skel.getAngularJacobian(self.body(l.body_a)))
                            - np.asarray(self.skel.getAngularJacobian(self.body(l.body_b))))
            rows.append(self.point_jacobian(l.body_a, l.point_a) - self.point_jacobian(l.body_b, l.point_b))
        return np.vstack(rows) if rows else np.zeros((0, len(self.dofs)))

    def close(self, q_act=None, *, tol: float = 1e-12, max_iter: int = 60) -> float:
        """Solve the dependent coordinates for the actuated values ``q_act`` (default: current) by
        Gauss-Newton on φ(q) = 0 (least squares in the dependent DOFs, from the current state).
        Returns the final ‖φ‖ [m]; the skeleton is left in the closed configuration."""
        q = self.q()
        if q_act is None or not self.spec.loops:
            if q_act is not None:
                q[self.act] = np.asarray(q_act, float)
            self.set_q(q)
            return self._newton(tol, max_iter) if self.spec.loops else 0.0
        # continuation: large moves of the independent coordinates in steps of <= CLOSE_STEP, so the
        # solver stays on the branch it starts on (e.g. the five-bar's parallelogram)
        target = np.asarray(q_act, float)
        start = q[self.act].copy()
        n = max(1, int(np.ceil(np.abs(target - start).max() / CLOSE_STEP)))
        err = 0.0
        for s in np.linspace(0.0, 1.0, n + 1)[1:]:
            q = self.q()
            q[self.act] = start + s * (target - start)
            self.set_q(q)
            err = self._newton(tol if s == 1.0 else 1e-10, max_iter)
        return err

    def _newton(self, tol: float, max_iter: int) -> float:
        q = self.q()
        r = self.loop_residual()
        for _ in range(max_iter):
            if np.linalg.norm(r) < tol:
                break
            A = self.loop_jacobian()[:, self.dep]
            dq = -np.linalg.lstsq(A, r, rcond=None)[0]
            step = 1.0
            while True:
                q2 = q.copy()
                q2[self.dep] += step * dq
                self.set_q(q2)
                r2 = self.loop_residual()
                if np.linalg.norm(r2) < np.linalg.norm(r) or step < 1e-4:
                    break
                step *= 0.5
            q, r = q2, r2
        return float(np.linalg.norm(r))

    def closed_jacobian(self, J_full: np.ndarray) -> np.ndarray:
        """The closed-chain map of a tree Jacobian ``J_full`` (k × n_dofs) onto the actuated
        coordinates: ``J_act − J_dep A_dep⁺ A_act`` (k × n_act)."""
        if not self.spec.loops:
            return J_full[:, self.act]
        A = self.loop_jacobian()
        G = -np.linalg.pinv(A[:, self.dep], rcond=1e-12) @ A[:, self.act]
        return J_full[:, self.act] + J_full[:, self.dep] @ G

    def add_constraints(self) -> list:
        """Close the loops in the DART world (one constraint per ``[[loops]]`` entry, ERP raised so
        the soft closure does not drift); call after :meth:`close`."""
        solver = self.world.getConstraintSolver()
        for l in self.spec.loops:
            a, b = self.body(l.body_a), self.body(l.body_b)
            if l.kind == "ball":
                c = dart.constraint.BallJointConstraint(a, b, self.point(l.body_a, l.point_a))
            else:
                c = dart.constraint.WeldJointConstraint(a, b)
            c.setErrorReductionParameter(self.erp)
            solver.addConstraint(c)
            self.constraints.append(c)
        return self.constraints


def _rotvec(R: np.ndarray) -> np.ndarray:
    c = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    th = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-9:
        return 0.5 * w
    return th / (2.0 * math.sin(th)) * w


def build(name: str | Path | MechanismSpec, *, close: bool = True, constraints: bool = True) -> Mechanism:
    """Load a mechanism, put it at its nominal configuration with the loops closed (solver), and
    add the DART loop constraints."""
    spec = name if isinstance(name, MechanismSpec) else load_mechanism(name)
    m = Mechanism(spec)
    if close:
        err = m.close()
        if err > 1e-6:
            raise MechanismError(f"{spec.sidecar}: the loops do not close from [nominal] (residual {err * 1e3:.3g} mm); "
                                 "give [nominal] joint values near a closed configuration")
    if constraints:
        m.add_constraints()
    return m
