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
``[region]``         working region: ``box_half`` [m] (Σ_b), ``cone_deg`` (tilt), ``spin_deg``

A user adds a tool by adding these two files; no code.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hiro.errors import ToolDescriptionError
from hiro.model import load_skeleton, validate_urdf

BUILTIN_TOOLS = ("knife", "tweezers")
CONTACT_RE = re.compile(r"^contact_(\d+)$")

#: |ᵇR_tool| of the tweezers as printed in the paper (spec §4) [seed]; the signs were lost.
PUBLISHED_TWEEZERS_R_ABS = np.array([[0.086, 0.888, 0.453], [0.286, 0.457, 0.842], [0.954, 0.057, 0.293]])

DEFAULT_REGION = {"box_half": [0.01, 0.01, 0.01], "cone_deg": 15.0, "spin_deg": 15.0}


def tools_dir() -> Path:
    import hiro.tools

    return Path(hiro.tools.__file__).parent


def rpy_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention. ``rpy`` in rad."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def quat_matrix(wxyz) -> np.ndarray:
    w, x, y, z = np.asarray(wxyz, float) / np.linalg.norm(wxyz)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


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
    try:
        raw = tomllib.loads(sidecar.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ToolDescriptionError(f"{sidecar}: not valid TOML ({exc})") from None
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
        R = quat_matrix(q)
    else:
        R = rpy_matrix(np.radians(_vec(pt, "rpy_deg", 3, where, default=[0, 0, 0])))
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
    return ToolSpec(name, urdf, sidecar, contacts, contact_parent, joints, pose, wp, tips, reg,
                    str(raw.get("tool", {}).get("description", "")), raw)
