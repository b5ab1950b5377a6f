"""A summary of an assembled set-up (what ``hiro model`` prints)."""

from __future__ import annotations

import numpy as np

from hiro.assembly import Assembly, assemble
from hiro.model import get_armature


def model_summary(asm: Assembly) -> dict:
    """DOFs per skeleton, joints with limits, contacts and which finger holds each, loop error."""
    skels = []
    for sk in [asm.robot] + ([asm.tool_skel] if asm.tool_skel is not None else []):
        joints = []
        for i in range(sk.getNumJoints()):
            j = sk.getJoint(i)
            if j.getNumDofs() == 0:
                continue
            entry = {"name": j.getName(), "type": j.getType(), "dofs": j.getNumDofs(),
                     "unit": "m" if "Prismatic" in j.getType() else "rad"}
            if j.getNumDofs() == 1:
                entry.update(lower=float(j.getPositionLowerLimit(0)), upper=float(j.getPositionUpperLimit(0)),
                             position=float(j.getPosition(0)), damping=float(j.getDampingCoefficient(0)),
                             armature=get_armature(sk, j.getName()),
                             locked=j.getActuatorType() == j.getActuatorType().LOCKED)
            joints.append(entry)
        skels.append({"name": sk.getName(), "dofs": int(sk.getNumDofs()), "bodies": int(sk.getNumBodyNodes()),
                      "joints": joints})
    out = {"skeletons": skels, "tool": asm.tool_spec.name if asm.tool_spec else None}
    if asm.tool_spec is not None:
        holder = {c: f for f, c in asm.assignment.items()}
        out["contacts"] = [{"contact": c, "on_link": asm.tool_spec.contact_parent[c], "finger": holder.get(c),
                            "position_base_mm": (asm.tool.contact_base(c) * 1000).round(3).tolist()}
                           for c in asm.tool_spec.contacts]
        out["loop_closure_error_m"] = asm.loop_error()
        out["D_tool_shape"] = list(asm.D_tool().shape)
        out["J_CF_shape"] = list(asm.J_CF().shape)
        out["rank_D_tool"] = int(np.linalg.matrix_rank(asm.D_tool(), tol=1e-9))
        out["finger_joint_angles_deg"] = {f: np.degrees(r.q).round(3).tolist() for f, r in asm.ik.items()}
    return out


def summarize(tool="knife", fingers=None) -> dict:
    return model_summary(assemble(tool, fingers))


def format_summary(s: dict) -> str:
    lines = []
    for sk in s["skeletons"]:
        lines.append(f"skeleton {sk['name']}: {sk['dofs']} DOF, {sk['bodies']} bodies")
        lines.append(f"  {'joint':<12} {'type':<16} {'lower':>8} {'upper':>8} {'q':>8} {'unit':<4} {'damping':>9} {'armature':>10}")
        for j in sk["joints"]:
            if j["dofs"] == 1:
                lock = "  locked" if j["locked"] else ""
                if j.get("unit") == "m":  # a prismatic joint: metres, damping N s/m, armature kg
                    vals = f"{j['lower']:8.4f} {j['upper']:8.4f} {j['position']:8.4f} {'m':<4}"
                else:  # revolute: degrees (the JSON keeps rad)
                    vals = (f"{np.degrees(j['lower']):8.1f} {np.degrees(j['upper']):8.1f} "
                            f"{np.degrees(j['position']):8.1f} {'deg':<4}")
                lines.append(f"  {j['name']:<12} {j['type']:<16} {vals} {j['damping']:9.3g} {j['armature']:10.3g}{lock}")
            else:
                lines.append(f"  {j['name']:<12} {j['type']:<16} ({j['dofs']} DOF)")
    if s.get("contacts"):
        lines.append(f"tool {s['tool']}: D_tool {s['D_tool_shape'][0]}x{s['D_tool_shape'][1]} (rank {s['rank_D_tool']}), "
                     f"J_CF {s['J_CF_shape'][0]}x{s['J_CF_shape'][1]}")
        lines.append(f"  {'contact':<10} {'on link':<10} {'finger':<8} position in hand base [mm]")
        for c in s["contacts"]:
            lines.append(f"  {c['contact']:<10} {c['on_link']:<10} {c['finger'] or '-':<8} {c['position_base_mm']}")
        lines.append(f"loop-closure error: {s['loop_closure_error_m'] * 1000:.3g} mm")
    return "\n".join(lines)
