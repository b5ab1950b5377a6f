"""Generate the fixture tools of the connection-analysis tests (run from the repository root:
``python tests/data/tools/make_fixtures.py``). The outputs are committed; this script documents them.

* ``chain_k{3,4,6,7}``: a serial chain of k revolute joints with generic axes and five contact
  spheres, one at each finger's seat for a fixed comfortable posture (so every finger reaches "its"
  sphere). Requirement (3) k ≤ 3n − 6 makes them need 3, 4, 4 and 5 fingers.
* ``syringe``: a barrel and a prismatic plunger (k = 1), three spheres.
* ``scissors``: two blades and one hinge (k = 1), three spheres.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parents[2]))

from hiro.assembly import load_robot  # noqa: E402
from hiro.kinematics import Hand  # noqa: E402

POSTURES_DEG = {  # finger -> (j1, j2, j3): where its sphere sits
    "thumb": (20, 20, 50), "index": (0, 20, 60), "middle": (0, 40, 45), "ring": (0, 10, 75), "little": (0, 30, 35),
}
# which chain link carries each finger's sphere, per k (links 0..k)
LAYOUT = {
    3: {"thumb": 0, "index": 1, "middle": 2, "ring": 3, "little": 3},
    4: {"thumb": 0, "index": 1, "middle": 2, "ring": 4, "little": 3},
    6: {"thumb": 0, "index": 2, "middle": 4, "ring": 6, "little": 5},
    7: {"thumb": 0, "index": 2, "middle": 3, "ring": 5, "little": 7},
}
ORIGIN = np.array([0.11, 0.0, 0.07])  # tool frame in Σ_b (identity rotation)


def seats() -> dict[str, np.ndarray]:
    h = Hand(load_robot())
    out = {}
    for f, q in POSTURES_DEG.items():
        h.set_q(f, np.radians(q))
        out[f] = h.seat_base(f) - ORIGIN
    return out


def inertial(m=0.005):
    return (f'<inertial><mass value="{m}"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>')


def sphere_link(name):
    return (f'  <link name="{name}">{inertial(0.001)}<visual><geometry><sphere radius="0.004"/></geometry>'
            f'<material name="steel"/></visual></link>\n')


def fmt(v):
    return " ".join(f"{x:.6f}" for x in v)


def chain(k: int) -> tuple[str, str]:
    rng = np.random.default_rng(k)
    S = seats()
    lay = LAYOUT[k]
    # link frames: link i's origin is the joint i point, placed along the path of the spheres
    anchors = [np.zeros(3)]
    for i in range(1, k + 1):
        on = [S[f] for f, l in lay.items() if l == i]
        prev = [S[f] for f, l in lay.items() if l == i - 1] or [anchors[-1]]
        target = np.mean(on, axis=0) if on else None
        a = np.mean(prev, axis=0) if target is None else 0.5 * (np.mean(prev, axis=0) + target)
        anchors.append(a + rng.normal(scale=0.004, size=3))
    out = ['<?xml version="1.0"?>\n', f'<robot name="chain_k{k}">\n',
           '  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>\n']
    for i in range(k + 1):
        out.append(f'  <link name="link{i}">{inertial()}<visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>\n')
    for i in range(1, k + 1):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        out.append(f'  <joint name="j{i}" type="revolute"><parent link="link{i-1}"/><child link="link{i}"/>'
                   f'<origin xyz="{fmt(anchors[i] - anchors[i-1])}"/><axis xyz="{fmt(axis)}"/>'
                   f'<limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>\n')
    for c, (f, l) in enumerate(sorted(lay.items(), key=lambda fl: list(POSTURES_DEG).index(fl[0])), start=1):
        out.append(sphere_link(f"contact_{c}"))
        out.append(f'  <joint name="contact_{c}_fix" type="fixed"><parent link="link{l}"/><child link="contact_{c}"/>'
                   f'<origin xyz="{fmt(S[f] - anchors[l])}"/></joint>\n')
    out.append("</robot>\n")
    toml = (f"# fixture: serial chain with k = {k} revolute joints and five spheres\n[tool]\nname = \"chain_k{k}\"\n"
            f"[pose]\nposition = [{', '.join(f'{x:.4f}' for x in ORIGIN)}]\nrpy_deg = [0, 0, 0]\n"
            "[region]\nbox_half = [0.0, 0.0, 0.0]\ncone_deg = 0.0\nspin_deg = 0.0\njoint_span = 0.0\n")
    toml += "".join(f"[joints.j{i}]\nnominal_deg = 0.0\n" for i in range(1, k + 1))
    return "".join(out), toml


def two_body(name: str, jtype: str) -> tuple[str, str]:
    S = seats()
    pts = {"thumb": S["thumb"], "index": S["index"], "middle": S["middle"]}
    hinge = 0.5 * (pts["thumb"] + pts["index"]) + np.array([-0.02, 0.0, 0.0])
    axis = "1 0 0" if jtype == "prismatic" else "0 0 1"
    lim = 'lower="-0.02" upper="0.02"' if jtype == "prismatic" else 'lower="-0.5" upper="0.5"'
    out = ['<?xml version="1.0"?>\n', f'<robot name="{name}">\n',
           '  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>\n',
           f'  <link name="{name}">{inertial(0.01)}<visual><geometry><box size="0.05 0.01 0.01"/></geometry></visual></link>\n',
           f'  <link name="moving">{inertial(0.005)}<visual><geometry><box size="0.04 0.008 0.008"/></geometry></visual></link>\n',
           f'  <joint name="{"plunger" if jtype == "prismatic" else "hinge"}" type="{jtype}"><parent link="{name}"/>'
           f'<child link="moving"/><origin xyz="{fmt(hinge)}"/><axis xyz="{axis}"/><limit {lim} effort="1" velocity="1"/></joint>\n']
    for c, (f, parent) in enumerate((("thumb", "moving"), ("index", name), ("middle", name)), start=1):
        p = pts[f] - (hinge if parent == "moving" else 0)
        out.append(sphere_link(f"contact_{c}"))
        out.append(f'  <joint name="contact_{c}_fix" type="fixed"><parent link="{parent}"/><child link="contact_{c}"/>'
                   f'<origin xyz="{fmt(p)}"/></joint>\n')
    out.append("</robot>\n")
    toml = (f"[tool]\nname = \"{name}\"\n[pose]\nposition = [{', '.join(f'{x:.4f}' for x in ORIGIN)}]\nrpy_deg = [0, 0, 0]\n"
            "[region]\nbox_half = [0.002, 0.002, 0.002]\ncone_deg = 3.0\nspin_deg = 3.0\njoint_span = 0.05\n")
    return "".join(out), toml


if __name__ == "__main__":
    for k in LAYOUT:
        u, t = chain(k)
        (HERE / f"chain_k{k}.urdf").write_text(u)
        (HERE / f"chain_k{k}.toml").write_text(t)
    for name, jt in (("syringe", "prismatic"), ("scissors", "revolute")):
        u, t = two_body(name, jt)
        (HERE / f"{name}.urdf").write_text(u)
        (HERE / f"{name}.toml").write_text(t)
    print("written to", HERE)
