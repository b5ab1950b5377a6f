"""Writing a tool description found by a search: the sidecar with a new ``[pose]``, the URDF with
moved contact spheres. Text in, text out (the caller writes atomically, :mod:`hiro.atomic`).

The input files are never modified; comments and the other tables of the sidecar are kept.
"""

from __future__ import annotations

import math
import re
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from hiro.errors import HiroInputError, OutputExistsError
from hiro.outputs import check_output as _check_output

_HEADER = re.compile(r"^\s*\[")
_POSE = re.compile(r"^\s*\[\s*pose\s*\]\s*(#.*)?$")


def rpy_deg(R: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) [deg] with R = Rz(yaw) Ry(pitch) Rx(roll), the URDF / sidecar convention."""
    from scipy.spatial.transform import Rotation

    y, p, r = Rotation.from_matrix(np.asarray(R, float)).as_euler("ZYX")
    return np.degrees([r, p, y])


def sidecar_with_pose(text: str, T: np.ndarray, note: str) -> str:
    """The sidecar ``text`` with its ``[pose]`` table replaced by ᵇT_tool = ``T`` (position m,
    rpy_deg; the comment lines just above the next table stay with it)."""
    lines = text.splitlines()
    start = next((i for i, l in enumerate(lines) if _POSE.match(l)), None)
    pos, rpy = T[:3, 3], rpy_deg(T[:3, :3])
    block = ["[pose]", f"# {note}",
             f"position = [{pos[0]:.6f}, {pos[1]:.6f}, {pos[2]:.6f}]   # m, tool frame in the hand base",
             f"rpy_deg = [{rpy[0]:.4f}, {rpy[1]:.4f}, {rpy[2]:.4f}]   # roll, pitch, yaw (R = Rz Ry Rx)",
             'source = "derived"']
    if start is None:
        out = lines + ([""] if lines and lines[-1].strip() else []) + block
    else:
        end = next((i for i in range(start + 1, len(lines)) if _HEADER.match(lines[i])), len(lines))
        keep_from = end
        while keep_from - 1 > start and lines[keep_from - 1].lstrip().startswith("#"):
            keep_from -= 1
        out = lines[:start] + block + ([""] if keep_from < len(lines) else []) + lines[keep_from:]
    new = "\n".join(out) + "\n"
    tomllib.loads(new)  # a bug here must not write a broken sidecar
    return new


def urdf_with_contacts(text: str, positions: dict[str, np.ndarray], note: str) -> str:
    """The URDF ``text`` with the fixed joint of each contact in ``positions`` moved to that
    origin [m] in its parent link's frame (rpy kept); comments are kept."""
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.fromstring(text, parser=parser)
    found = set()
    for j in root.findall("joint"):
        child = j.find("child")
        c = child.get("link") if child is not None else None
        if c in positions:
            o = j.find("origin")
            if o is None:
                o = ET.SubElement(j, "origin")
            p = positions[c]
            o.set("xyz", f"{p[0]:.6f} {p[1]:.6f} {p[2]:.6f}")
            found.add(c)
    missing = set(positions) - found
    if missing:
        raise HiroInputError(f"the URDF has no fixed joint for {', '.join(sorted(missing))}")
    comment = ET.Comment(f" {note} ")
    comment.tail = "\n  "
    root.insert(0, comment)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def check_output(path: str | Path, force: bool, arg: str, inputs: list[Path] = (),
                 suffixes: tuple[str, ...] = ()) -> Path:
    """:func:`hiro.outputs.check_output` (the one rule for output paths), and its message says so
    when the existing output is one of the input tool's own files."""
    try:
        return _check_output(path, arg, force=force, suffixes=suffixes)
    except OutputExistsError as exc:
        if any(_same(Path(path), q) for q in inputs):
            raise OutputExistsError(f"{exc} (it is the input tool's own file)") from None
        raise


def fmt_pose(T: np.ndarray) -> str:
    p, r = T[:3, 3] * 1000, rpy_deg(T[:3, :3])
    return (f"p = ({p[0]:6.1f}, {p[1]:6.1f}, {p[2]:6.1f}) mm, rpy = ({r[0]:7.2f}, {r[1]:7.2f}, {r[2]:7.2f})°")


def pose_json(T: np.ndarray) -> dict:
    return {"position": [round(float(v), 7) for v in T[:3, 3]],
            "rpy_deg": [round(float(v), 5) for v in rpy_deg(T[:3, :3])], "position_unit": "m"}


def finite(x):
    x = float(x)
    return x if math.isfinite(x) else (None if math.isnan(x) else ("inf" if x > 0 else "-inf"))


def _same(a: Path, b: Path) -> bool:
    try:
        return Path(a).resolve() == Path(b).resolve()
    except OSError:
        return False
