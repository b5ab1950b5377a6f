"""Tool-type devices: a URDF plus a TOML sidecar with the same stem (``tools/knife.urdf`` +
``tools/knife.toml``).

A contact sphere is a link named ``contact_<k>`` fixed to a tool link; its origin is the sphere
centre C_k. The URDF's root link is the tool frame Σ_tool; any revolute or prismatic joint is a
tool joint (the tweezers' hinge). The sidecar says what URDF cannot:

``[pose]``           nominal pose of Σ_tool in the hand-base frame Σ_b: ``position`` [m] and
                     ``rpy_deg`` (R = Rz·Ry·Rx) or ``quaternion_wxyz``
``[joints.<name>]``  per tool joint: ``nominal_deg`` (or ``nominal`` in m for prismatic),
                     ``stiffness`` [N·m/rad], ``rest_angle_deg``, ``damping`` [N·m·s/rad]
``[working_point]``  ``link`` and ``position`` [m]: where the virtual environment acts
``[tips]``           named points ``{link, position}`` (the tweezers' tips)
``[region]``         working region: ``box_half`` [m] (Σ_b), ``cone_deg`` (tilt), ``spin_deg``,
                     ``joint_span`` (tool joints: nominal ± joint_span × range, default 0.25)

Prismatic tool joints take ``nominal`` and ``rest`` [m], ``stiffness`` [N/m] and ``damping``
[N·s/m] instead of the ``*_deg`` keys. Every table may carry ``source`` (provenance tag) and
``note``; any other key is an error naming the nearest valid one (:data:`SIDECAR_SCHEMA`).

A user adds a tool by adding these two files; no code.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hiro import rotations
from hiro.errors import ToolDescriptionError
from hiro.model import load_skeleton, validate_urdf
from hiro.params import read_toml

BUILTIN_TOOLS = ("knife", "tweezers")
CONTACT_RE = re.compile(r"^contact_(\d+)$")

#: |ᵇR_tool| of the tweezers as printed in the paper (spec §4) [seed]; the signs were lost.
PUBLISHED_TWEEZERS_R_ABS = np.array([[0.086, 0.888, 0.453], [0.286, 0.457, 0.842], [0.954, 0.057, 0.293]])

DEFAULT_REGION = {"box_half": [0.01, 0.01, 0.01], "cone_deg": 15.0, "spin_deg": 15.0, "joint_span": 0.25}


def tools_dir() -> Path:
    import hiro.tools

    return Path(hiro.tools.__file__).parent


#: The sidecar schema: table -> allowed keys (a ``*`` table holds one sub-table per name, e.g.
#: ``[joints.hinge]``). ``source`` (provenance tag) and ``note`` are allowed in every table. A key
#: outside this schema is an error that names the nearest valid key (:func:`check_schema`).
SIDECAR_SCHEMA: dict[str, dict] = {
    "tool": {"name": "str", "description": "str"},
    "pose": {"position": "3 numbers [m]", "rpy_deg": "3 numbers [deg]", "quaternion_wxyz": "4 numbers"},
    "joints": {"*": {"nominal_deg": "revolute [deg]", "rest_angle_deg": "revolute [deg]",
                     "nominal": "prismatic [m]", "rest": "prismatic [m]",
                     "stiffness": "N m/rad (revolute) or N/m (prismatic)",
                     "damping": "N m s/rad (revolute) or N s/m (prismatic)"}},
    "working_point": {"link": "str", "position": "3 numbers [m]"},
    "tips": {"*": {"link": "str", "position": "3 numbers [m]"}},
    "region": {"box_half": "3 numbers [m]", "cone_deg": "deg", "spin_deg": "deg", "joint_span": "fraction of the range"},
}
COMMON_KEYS = ("source", "note")
#: Keys of a tool joint's table that only one joint type takes.
REVOLUTE_ONLY = ("nominal_deg", "rest_angle_deg")
PRISMATIC_ONLY = ("nominal", "rest")


def _unknown(where: str, key: str, valid) -> ToolDescriptionError:
    import difflib

    near = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.5)
    hint = f"; did you mean {near[0]!r}?" if near else f"; valid keys: {', '.join(sorted(valid))}"
    return ToolDescriptionError(f"{where}: unknown key {key!r}{hint}")


def check_schema(raw: dict, sidecar: Path | str) -> None:
    """Raise :class:`ToolDescriptionError` for the first key of the parsed sidecar ``raw`` that is
    not in :data:`SIDECAR_SCHEMA` (naming the nearest valid key), or a table that is not a table."""
    for top, val in raw.items():
        if top not in SIDECAR_SCHEMA:
            raise _unknown(f"{sidecar}", top, SIDECAR_SCHEMA)
        schema = SIDECAR_SCHEMA[top]
        if not isinstance(val, dict):
            raise ToolDescriptionError(f"{sidecar}: {top} must be a table [{top}], got {val!r}")
        tables = val.items() if "*" in schema else [(None, val)]
        keys = schema.get("*", schema)
        for sub, table in tables:
            where = f"{sidecar}: [{top}]" if sub is None else f"{sidecar}: [{top}.{sub}]"
            if not isinstance(table, dict):
                raise ToolDescriptionError(f"{where} must be a table, got {table!r}")
            for key, v in table.items():
                if key not in keys and key not in COMMON_KEYS:
                    raise _unknown(where, key, list(keys) + list(COMMON_KEYS))
                if keys.get(key) == "str" or key in COMMON_KEYS:
                    if not isinstance(v, str):
                        raise ToolDescriptionError(f"{where}: {key} must be a string, got {v!r}")


@dataclass(frozen=True)
class ToolJointSpec:
    name: str
    kind: str  # "revolute" | "prismatic"
    lower: float
    upper: float
    nominal: float = 0.0
    stiffness: float = 0.0
    rest: float = 0.0
    damping: float = 0.0


@dataclass
class ToolSpec:
    """A validated tool description. ``pose`` is the 4×4 nominal ᵇT_tool."""

    name: str
    urdf: Path
    sidecar: Path
    contacts: list[str]
    contact_parent: dict[str, str]
    joints: list[ToolJointSpec]
    pose: np.ndarray
    working_point: tuple[str, np.ndarray] | None
    tips: dict[str, tuple[str, np.ndarray]]
    region: dict
    description: str = ""
    raw: dict = field(default_factory=dict)

    @property
    def has_pose(self) -> bool:
        """The sidecar gives a ``[pose]`` (see ``load_tool(require_pose=False)``)."""
        return "pose" in self.raw

    @property
    def k(self) -> int:
        """Number of tool joints."""
        return len(self.joints)

    @property
    def f_tool(self) -> int:
        """F_tool = 6 + k, the tool's DOF (spec §2.2)."""
        return 6 + self.k

    def skeleton(self):
        """A fresh DART skeleton of the tool (FreeJoint root), joints at their nominal values."""
        sk = load_skeleton(self.urdf, floating=True, name=self.name)
        for js in self.joints:
            j = sk.getJoint(js.name)
            j.setPosition(0, js.nominal)
            j.setSpringStiffness(0, js.stiffness)
            j.setRestPosition(0, js.rest)
            j.setDampingCoefficient(0, js.damping)
            j.setLimitEnforcement(True)
        return sk


def resolve_tool_path(tool: str | Path) -> Path:
    """A built-in name (``knife``), a ``.urdf`` or ``.toml`` path, or a stem: the URDF path."""
    s = str(tool)
    if s in BUILTIN_TOOLS:
        return tools_dir() / f"{s}.urdf"
    p = Path(s)
    if p.suffix == ".toml":
        p = p.with_suffix(".urdf")
    elif p.suffix != ".urdf":
        if p.with_suffix(".urdf").exists():
            p = p.with_suffix(".urdf")
        else:
            raise ToolDescriptionError(
                f"{s}: unknown tool; give a built-in name ({', '.join(BUILTIN_TOOLS)}) or a path to a tool .urdf")
    if not p.exists():
        raise ToolDescriptionError(f"{p}: no such tool URDF")
    return p


def _vec(table: dict, key: str, n: int, where: str, default=None) -> np.ndarray:
    if key not in table:
        if default is not None:
            return np.asarray(default, float)
        raise ToolDescriptionError(f"{where}: missing key {key!r}")
    v = table[key]
    try:
        arr = np.asarray(v, float)
    except (TypeError, ValueError):
        raise ToolDescriptionError(f"{where}: {key} must be {n} numbers, got {v!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ToolDescriptionError(f"{where}: {key} must be {n} finite numbers, got {v!r}")
    return arr


def _num(table: dict, key: str, where: str, default: float, *, nonneg: bool = False) -> float:
    v = table.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ToolDescriptionError(f"{where}: {key} must be a number, got {v!r}")
    if nonneg and v < 0:
        raise ToolDescriptionError(f"{where}: {key} must be >= 0, got {v}")
    return float(v)


def load_tool(tool: str | Path, *, require_pose: bool = True) -> ToolSpec:
    """Load and validate a tool description; every problem is a one-line
    :class:`ToolDescriptionError` naming the file. ``require_pose=False`` (``hiro place``) accepts
    a sidecar without ``[pose]``: ``pose`` is then the identity and ``has_pose`` False."""
    urdf = resolve_tool_path(tool)
    sidecar = urdf.with_suffix(".toml")
    from hiro.errors import HiroInputError

    try:
        root = validate_urdf(urdf)
    except ToolDescriptionError:
        raise
    except HiroInputError as exc:
        raise ToolDescriptionError(str(exc)) from None
    if not sidecar.exists():
        raise ToolDescriptionError(f"{sidecar}: missing TOML sidecar for {urdf.name} (pose, working region)")
    raw = read_toml(sidecar, error=ToolDescriptionError)
    check_schema(raw, sidecar)
    name = str(raw.get("tool", {}).get("name", urdf.stem))

    links = {l.get("name") for l in root.findall("link")}
    parent_of = {}
    joints: list[ToolJointSpec] = []
    jtables = raw.get("joints", {})
    if not isinstance(jtables, dict):
        raise ToolDescriptionError(f"{sidecar}: [joints] must be a table of tables")
    urdf_joint_names = set()
    for j in root.findall("joint"):
        jn, jt = j.get("name"), j.get("type")
        urdf_joint_names.add(jn)
        child = j.find("child").get("link")
        parent_of[child] = (j.find("parent").get("link"), jt)
        if jt in ("revolute", "prismatic"):
            lim = j.find("limit")
            lo, hi = float(lim.get("lower")), float(lim.get("upper"))
            t = jtables.get(jn, {})
            where = f"{sidecar}: [joints.{jn}]"
            wrong = [k for k in (PRISMATIC_ONLY if jt == "revolute" else REVOLUTE_ONLY) if k in t]
            if wrong:
                right = "nominal_deg, rest_angle_deg [deg]" if jt == "revolute" else "nominal, rest [m]"
                raise ToolDescriptionError(f"{where}: {wrong[0]!r} is for a {'prismatic' if jt == 'revolute' else 'revolute'}"
                                           f" joint; {jn} is {jt}: use {right}")
            if jt == "revolute":
                nominal = math.radians(_num(t, "nominal_deg", where, math.degrees(0.5 * (lo + hi))))
                rest = math.radians(_num(t, "rest_angle_deg", where, math.degrees(nominal)))
            else:
                nominal = _num(t, "nominal", where, 0.5 * (lo + hi))
                rest = _num(t, "rest", where, nominal)
            if not lo <= nominal <= hi:
                raise ToolDescriptionError(f"{where}: nominal value {nominal:.4g} is outside the URDF limits [{lo:.4g}, {hi:.4g}]")
            joints.append(ToolJointSpec(jn, jt, lo, hi, nominal, _num(t, "stiffness", where, 0.0, nonneg=True),
                                        rest, _num(t, "damping", where, 0.0, nonneg=True)))
        elif jt in ("continuous", "floating", "planar"):
            raise ToolDescriptionError(f"{urdf}: tool joint {jn!r} is {jt}; tool joints must be revolute, prismatic or fixed")
    for jn in jtables:
        if jn not in urdf_joint_names:
            raise ToolDescriptionError(f"{sidecar}: [joints.{jn}] names a joint that {urdf.name} does not have")

    contacts = sorted((l for l in links if CONTACT_RE.match(l)), key=lambda s: int(CONTACT_RE.match(s).group(1)))
    if len(contacts) < 2:
        raise ToolDescriptionError(f"{urdf}: a tool needs at least two contact spheres (links named contact_<k>), found {len(contacts)}")
    contact_parent = {}
    for c in contacts:
        if c not in parent_of or parent_of[c][1] != "fixed":
            raise ToolDescriptionError(f"{urdf}: link {c} must be attached to a tool link by a fixed joint")
        contact_parent[c] = parent_of[c][0]

    if "pose" not in raw and require_pose:
        raise ToolDescriptionError(f"{sidecar}: missing [pose] (the tool's nominal pose in the hand-base frame)")
    pt = raw.get("pose", {"position": [0.0, 0.0, 0.0]})
    where = f"{sidecar}: [pose]"
    pos = _vec(pt, "position", 3, where)
    if "quaternion_wxyz" in pt:
        q = _vec(pt, "quaternion_wxyz", 4, where)
        if np.linalg.norm(q) < 1e-9:
            raise ToolDescriptionError(f"{where}: quaternion_wxyz must not be zero")
        R = rotations.from_quat_wxyz(q)
    else:
        R = rotations.from_rpy(np.radians(_vec(pt, "rpy_deg", 3, where, default=[0, 0, 0])))
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = R, pos

    def point(t, where):
        if not isinstance(t, dict) or "link" not in t:
            raise ToolDescriptionError(f"{where}: needs link = \"...\" and position = [x, y, z]")
        if t["link"] not in links:
            raise ToolDescriptionError(f"{where}: link {t['link']!r} is not in {urdf.name}")
        return (str(t["link"]), _vec(t, "position", 3, where))

    wp = point(raw["working_point"], f"{sidecar}: [working_point]") if "working_point" in raw else None
    tips = {k: point(v, f"{sidecar}: [tips.{k}]") for k, v in raw.get("tips", {}).items()}
    reg = dict(DEFAULT_REGION)
    rt = raw.get("region", {})
    where = f"{sidecar}: [region]"
    reg["box_half"] = _vec(rt, "box_half", 3, where, default=DEFAULT_REGION["box_half"]).tolist()
    if min(reg["box_half"]) < 0:
        raise ToolDescriptionError(f"{where}: box_half must be >= 0")
    reg["cone_deg"] = _num(rt, "cone_deg", where, DEFAULT_REGION["cone_deg"], nonneg=True)
    reg["spin_deg"] = _num(rt, "spin_deg", where, DEFAULT_REGION["spin_deg"], nonneg=True)
    reg["joint_span"] = _num(rt, "joint_span", where, DEFAULT_REGION["joint_span"], nonneg=True)
    if reg["joint_span"] > 1:
        raise ToolDescriptionError(f"{where}: joint_span must be in [0, 1] (a fraction of each tool joint's range), "
                                   f"got {reg['joint_span']}")
    return ToolSpec(name, urdf, sidecar, contacts, contact_parent, joints, pose, wp, tips, reg,
                    str(raw.get("tool", {}).get("description", "")), raw)
