"""A position-dependent joint friction look-up table (seeds 000 and 001), used by the friction
compensation of the controller and by the simulated plant's friction.

File format (TOML), one table per joint::

    [meta]
    source = "assumed"              # provenance of the whole table
    unit = "N m"
    [joints.index_j2]
    q_deg   = [-40, 0, 45, 90]      # strictly increasing joint positions [deg]
    forward = [0.012, 0.010, ...]   # stiction torque moving in +q [N m], same length
    reverse = [0.011, 0.009, ...]   # stiction torque moving in −q [N m] (a magnitude)

:meth:`FrictionTable.stiction` finds the interval by binary search (``np.searchsorted``) and
interpolates linearly; outside the table the end values hold.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hiro.errors import HiroInputError
from hiro.params import read_toml


class FrictionTableError(HiroInputError):
    """A malformed friction table file."""


@dataclass
class JointFriction:
    q: np.ndarray        # (m,) [rad]
    forward: np.ndarray  # (m,) [N m]
    reverse: np.ndarray  # (m,) [N m]


class FrictionTable:
    def __init__(self, joints: dict[str, JointFriction], source: str = "assumed", path: Path | None = None):
        self.joints = joints
        self.source = source
        self.path = path

    def stiction(self, joint: str, q: float, direction: int) -> float:
        """The stiction torque [N m] of ``joint`` at ``q`` [rad] for a motion in ``direction`` (±1)."""
        jf = self.joints[joint]
        vals = jf.forward if direction >= 0 else jf.reverse
        i = int(np.searchsorted(jf.q, q))
        if i <= 0:
            return float(vals[0])
        if i >= jf.q.size:
            return float(vals[-1])
        w = (q - jf.q[i - 1]) / (jf.q[i] - jf.q[i - 1])
        return float(vals[i - 1] + w * (vals[i] - vals[i - 1]))

    def scaled(self, factor: float) -> "FrictionTable":
        return FrictionTable({j: JointFriction(f.q, f.forward * factor, f.reverse * factor) for j, f in self.joints.items()},
                             self.source, self.path)


def load_friction_table(path: str | Path, known_joints=None) -> FrictionTable:
    path = Path(path)
    data = read_toml(path, error=FrictionTableError, missing="no such friction table")
    tables = data.get("joints")
    if not isinstance(tables, dict) or not tables:
        raise FrictionTableError(f"{path}: needs [joints.<name>] tables with q_deg, forward, reverse")
    out = {}
    for name, t in tables.items():
        if known_joints is not None and name not in known_joints:
            raise FrictionTableError(f"{path}: [joints.{name}]: no such joint in the model")
        try:
            q = np.radians(np.asarray(t["q_deg"], float))
            fw = np.asarray(t["forward"], float)
            rv = np.asarray(t["reverse"], float)
        except (KeyError, TypeError, ValueError) as exc:
            raise FrictionTableError(f"{path}: [joints.{name}] needs numeric q_deg, forward, reverse ({exc})") from None
        if q.ndim != 1 or q.size < 1 or fw.shape != q.shape or rv.shape != q.shape:
            raise FrictionTableError(f"{path}: [joints.{name}]: q_deg, forward, reverse must be lists of one length")
        if np.any(np.diff(q) <= 0):
            raise FrictionTableError(f"{path}: [joints.{name}]: q_deg must be strictly increasing")
        if not (np.all(np.isfinite(fw)) and np.all(np.isfinite(rv)) and np.all(fw >= 0) and np.all(rv >= 0)):
            raise FrictionTableError(f"{path}: [joints.{name}]: friction torques must be finite and >= 0")
        out[name] = JointFriction(q, fw, rv)
    src = str(data.get("meta", {}).get("source", "assumed"))
    return FrictionTable(out, src, path)
