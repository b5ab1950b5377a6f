"""Published parameters as a baseline beside the diagnosis (``hiro diagnose ... --baseline PARAMS``).

A BAM parameter file (``params/m1.json`` of github.com/Rhoban/bam, the Coulomb-viscous model M1)
is put into the DART model of a one-joint set-up as the diagnosis's own effects, and replayed on
the same held-out rows and blocks as the diagnosis:

=====================  ======================================================================
BAM key                applied as
=====================  ======================================================================
``armature``           ``armature`` ``I_a`` [kg·m²] (reflected rotor inertia)
``friction_base``      ``coulomb_friction`` ``f_c`` [N·m]
``friction_viscous``   ``viscous_friction`` ``c`` [N·m·s/rad]
``q_offset``           ``encoder_offset`` with ``δ = −q_offset`` [rad] (BAM adds ``q_offset`` to
                       the read position; hiro's ``q_meas = q + δ``)
=====================  ======================================================================

Only M1 (``"model": "m1"``) is put in exactly; the richer BAM models (M2-M6: Stribeck, load
dependence, quadratic terms) have no one-to-one counterpart here and are refused with a message.
"""

from __future__ import annotations

import json
from pathlib import Path

from hiro.errors import HiroInputError

KEYS = {"armature": ("armature", "I_a", 1.0), "friction_base": ("coulomb_friction", "f_c", 1.0),
        "friction_viscous": ("viscous_friction", "c", 1.0), "q_offset": ("encoder_offset", "delta", -1.0)}


def load_baseline(path: str | Path, joints: list[str]) -> list[tuple[str, str, dict]]:
    """The causes ``[(effect, joint, params)]`` of a BAM M1 parameter file for a one-joint model."""
    path = Path(path)
    if not path.is_file():
        raise HiroInputError(f"--baseline {path}: no such file")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise HiroInputError(f"--baseline {path}: not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise HiroInputError(f"--baseline {path}: expected a JSON object of BAM parameters")
    model = str(doc.get("model", "m1")).lower()
    if model != "m1":
        raise HiroInputError(f"--baseline {path}: BAM model {model!r}: only M1 (Coulomb-viscous) maps onto "
                             f"the DART model; M2-M6 have no one-to-one counterpart")
    if len(joints) != 1:
        raise HiroInputError(f"--baseline {path}: a BAM parameter file describes one actuator; the model has "
                             f"{len(joints)} joints")
    out = []
    for key, (effect, name, sign) in KEYS.items():
        if key in doc:
            try:
                v = float(doc[key])
            except (TypeError, ValueError):
                raise HiroInputError(f"--baseline {path}: key {key}: {doc[key]!r} is not a number") from None
            out.append((effect, joints[0], {name: sign * v}))
    if not out:
        raise HiroInputError(f"--baseline {path}: none of the keys {', '.join(KEYS)}")
    return out
