"""The reconstruction assumptions of the 7-DOF device (seed 000) and how the workspace depends on
each (the assumptions table of ``hiro mechanism seven-dof-haptic workspace``).

Each variant changes ONE assumption of the baseline on the DART model itself (a joint's limits,
the spatial base's fixed transform) and the workspace is recomputed; no variant is chosen by its
volume. Baseline (``params/mechanisms.toml``): base rotations and offsets from eqs. 5-6, the
spatial base placed so that both halves meet at mid-range (``sp_placement = "centred"``), Table
1's ranges on the D-H joint variables (yaw on θ1 of Table 2, pitch θ3 in 0..20°, prismatic d2 in
±76.2 mm), the U-joint closed as a ball.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from hiro.mechanism import Mechanism
from hiro.mechanism_urdf import sp_base_transform
from hiro.params import load_params, params_dir


@dataclass(frozen=True)
class Variant:
    key: str
    assumption: str
    apply: Callable[[Mechanism], None]


def _limits(mech: Mechanism, joint: str, lo: float, hi: float) -> None:
    d = mech.skel.getDof(joint)
    d.setPositionLowerLimit(float(lo))
    d.setPositionUpperLimit(float(hi))


def _shift_limits(joint: str, delta: float):
    def f(mech: Mechanism) -> None:
        d = mech.skel.getDof(joint)
        _limits(mech, joint, d.getPositionLowerLimit() + delta, d.getPositionUpperLimit() + delta)
    return f


def _placement(name: str):
    def f(mech: Mechanism) -> None:
        T = sp_base_transform(load_params(params_dir() / "mechanisms.toml"), name)
        iso = mech.skel.getJoint("sp_base_fix").getTransformFromParentBodyNode()
        iso.set_translation(T[:3, 3])
        iso.set_rotation(T[:3, :3])
        mech.skel.getJoint("sp_base_fix").setTransformFromParentBodyNode(iso)
    return f


def _none(mech: Mechanism) -> None:
    return None


VARIANTS = [
    Variant("baseline", "eqs. 5-6 frames, halves meet at mid-range, Table 1 on the D-H variables", _none),
    Variant("sp_eq6", "spatial base exactly as eq. 6 prints it (one shared frame with eq. 5)", _placement("eq6")),
    Variant("sp_z_centred", "eq. 6's x, y kept, z centred on the user interface", _placement("z-centred")),
    Variant("yaw_on_dh_angle", "Table 1's yaw 0..180 deg on the D-H angle theta1 - pi/2 (not theta1)",
            _shift_limits("ui_yaw", math.pi / 2)),
    Variant("pitch_negative", "pitch range -20..0 deg (sign convention of theta3 flipped)",
            lambda m: _limits(m, "ui_pitch", -math.radians(20.0), 0.0)),
    Variant("prismatic_0_152", "prismatic 0..152.4 mm (Table 1's +-76.2 mm about a zero at its end)",
            lambda m: _limits(m, "ui_prismatic", 0.0, 0.1524)),
]


def variant_mechanism(key: str) -> Mechanism:
    """A fresh DART model of the 7-DOF device with the variant ``key`` applied."""
    from hiro.mechanism import build

    m = build("seven-dof-haptic", constraints=False)
    v = {x.key: x for x in VARIANTS}[key]
    v.apply(m)
    return m


def assumptions_table(h: float, progress=None) -> list[dict]:
    """Volume and extent at voxel ``h`` for the baseline and each one-assumption variant."""
    from hiro.analyses.mech_workspace import workspace

    rows = []
    for i, v in enumerate(VARIANTS):
        m = variant_mechanism(v.key)
        w = workspace(m, h)
        rows.append({"key": v.key, "assumption": v.assumption, "volume_m3": w.volume,
                     "extent_m": [float(x) for x in np.round(w.extent, 6)]})
        if progress:
            progress(i + 1, len(VARIANTS))
    return rows
