"""URDFs of the source documents' haptic mechanisms, generated from ``params/mechanisms.toml``.

A D-H row ``[θ, α, a, d]`` is ``T = Rz(θ) Tz(d) Tx(a) Rx(α)`` (eq. 1 of seed 000). URDF moves a
joint *after* its fixed origin, so row i becomes a joint whose origin is the previous row's trailing
part times the row's leading constant, with axis z:

* revolute ``R``:  origin ``= T_trail,i-1 · Rz(θ_i)``,          motion ``Rz(q)``, trail ``Tz(d) Tx(a) Rx(α)``
* prismatic ``P``: origin ``= T_trail,i-1 · Rz(θ_i) Tz(d_i)``,  motion ``Tz(q)``, trail ``Tx(a) Rx(α)``
* fixed ``F``:     folded into the trail, ``T_trail · T_i``.

The end link (``<prefix>_ujoint`` / ``tip``) gets the last trail. So DART's forward kinematics of
the generated URDF is the D-H product by construction; tests check it against the D-H closed
forms of the documents at random joints. Run ``python -m hiro.mechanism_urdf`` to rewrite the
shipped files in ``mechanisms/``.

Devices (the sidecars ``mechanisms/<name>.toml`` add the loop closures):

* ``seven_dof_haptic``: root ``base`` (the global frame of eqs. 5-6); the user interface (Table 2)
  behind ``ui_base`` (rotation and offset reconstructed from eq. 5) and the spatial mechanism
  (Table 3) behind ``sp_base`` (rotation from eq. 6, placement per ``sp_placement``); both end in
  ``ui_ujoint`` / ``sp_ujoint``, whose origins are the universal joint's centre.
* ``two_dof_haptic``: Table I, end link ``tip`` (the haptic interaction point).
* ``urological_5dof``: the five-bar in the X-Y plane (q1 drives link 3, q2 link 2; passive ``joint_b``
  at the elbow B, ``joint_a`` at A) and the z-y-x wrist (q3, q4, q5) at E on link 4; ``link1``'s end
  meets link 4 at C (loop closed in the sidecar).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hiro.params import load_params, params_dir, value


def mechanisms_dir() -> Path:
    import hiro.mechanisms

    return Path(hiro.mechanisms.__file__).parent


# --- small transforms ----------------------------------------------------------------------------

def rot_z(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def rot_x(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def trans(x=0.0, y=0.0, z=0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def dh_matrix(theta: float, alpha: float, a: float, d: float) -> np.ndarray:
    """Eq. (1) of seed 000: ``Rz(θ) Tz(d) Tx(a) Rx(α)`` (4×4)."""
    return rot_z(theta) @ trans(z=d) @ trans(x=a) @ rot_x(alpha)


def dh_chain(rows, kinds, q) -> np.ndarray:
    """The D-H product ``T_n^0`` for joint values ``q`` (one per non-fixed row). A closed form used
    by the generator (placement) and by the tests as a check on DART, never by the analyses."""
    T = np.eye(4)
    qi = iter(q)
    for (th, al, a, d), k in zip(rows, kinds):
        th, al = math.radians(th), math.radians(al)
        if k == "R":
            th += next(qi)
        elif k == "P":
            d += next(qi)
        T = T @ dh_matrix(th, al, a, d)
    return T


def rpy_of(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of ``R = Rz(y) Ry(p) Rx(r)``."""
    p = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    if abs(math.cos(p)) > 1e-9:
        r = math.atan2(R[2, 1], R[2, 2])
        y = math.atan2(R[1, 0], R[0, 0])
    else:
        r = math.atan2(-R[1, 2], R[1, 1])
        y = 0.0
    return r, p, y


def _fmt(v) -> str:
    return " ".join(f"{0.0 if abs(float(x)) < 1e-15 else float(x):.12g}" for x in np.atleast_1d(v))


def _origin(T: np.ndarray) -> str:
    return f'<origin xyz="{_fmt(T[:3, 3])}" rpy="{_fmt(rpy_of(T[:3, :3]))}"/>'


# --- URDF writer ---------------------------------------------------------------------------------

class _Urdf:
    def __init__(self, name: str, comment: str):
        self.parts = [f'<?xml version="1.0"?>\n<!-- {comment} -->\n<robot name="{name}">\n']

    def link(self, name: str, mass: float = 0.0, segment=None, color: str = "grey", radius: float = 0.006,
             ball: float = 0.0) -> None:
        """A link; ``segment`` (3,) [m] in the link frame draws a cylinder from the origin to it (the
        way to the next joint), ``ball`` a sphere of that radius at the origin."""
        body = []
        if mass > 0:
            com = np.zeros(3) if segment is None else 0.5 * np.asarray(segment, float)
            i = max(mass * 1e-4, 1e-8)
            body.append(f'    <inertial><origin xyz="{_fmt(com)}" rpy="0 0 0"/><mass value="{mass:.9g}"/>'
                        f'<inertia ixx="{i:.9g}" ixy="0" ixz="0" iyy="{i:.9g}" iyz="0" izz="{i:.9g}"/></inertial>')
        if segment is not None and np.linalg.norm(segment) > 1e-6:
            s = np.asarray(segment, float)
            L = float(np.linalg.norm(s))
            z = s / L
            x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
            x = x / np.linalg.norm(x)
            y = np.cross(z, x)
            T = np.eye(4)
            T[:3, :3] = np.column_stack([x, y, z])
            T[:3, 3] = s / 2
            body.append(f'    <visual>{_origin(T)}<geometry><cylinder radius="{radius:.6g}" length="{L:.9g}"/>'
                        f'</geometry><material name="{color}"/></visual>')
        if ball > 0:
            body.append(f'    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="{ball:.6g}"/>'
                        f'</geometry><material name="{color}"/></visual>')
        self.parts.append(f'  <link name="{name}">\n' + "".join(b + "\n" for b in body) + "  </link>\n")

    def joint(self, name: str, kind: str, parent: str, child: str, T: np.ndarray, axis=(0, 0, 1),
              lower: float = 0.0, upper: float = 0.0, effort: float = 10.0, velocity: float = 10.0) -> None:
        s = f'  <joint name="{name}" type="{kind}">\n    {_origin(T)}\n    <parent link="{parent}"/><child link="{child}"/>\n'
        if kind != "fixed":
            s += f'    <axis xyz="{_fmt(axis)}"/>\n    <limit lower="{lower:.12g}" upper="{upper:.12g}" effort="{effort}" velocity="{velocity}"/>\n'
        self.parts.append(s + "  </joint>\n")

    def materials(self) -> None:
        for n, rgba in (("grey", "0.6 0.6 0.65 1"), ("blue", "0.2 0.4 0.8 1"), ("orange", "0.9 0.5 0.1 1"),
                        ("green", "0.2 0.7 0.3 1"), ("red", "0.8 0.2 0.2 1")):
            self.parts.append(f'  <material name="{n}"><color rgba="{rgba}"/></material>\n')

    def text(self) -> str:
        return "".join(self.parts) + "</robot>\n"


def _dh_branch(u: _Urdf, prefix: str, parent: str, rows, kinds, names, lower, upper, mass: float, color: str,
               end: str) -> None:
    """Append one D-H chain below ``parent`` (see the module docstring)."""
    trail = np.eye(4)
    prev = parent
    ji = 0
    for (th, al, a, d), k in zip(rows, kinds):
        th, al = math.radians(th), math.radians(al)
        if k == "F":
            trail = trail @ dh_matrix(th, al, a, d)
            continue
        origin = trail @ rot_z(th) @ (trans(z=d) if k == "P" else np.eye(4))
        trail = (trans(z=d) @ trans(x=a) @ rot_x(al)) if k == "R" else (trans(x=a) @ rot_x(al))
        child = f"{prefix}_l{ji + 1}"
        u.joint(names[ji], "revolute" if k == "R" else "prismatic", prev, child, origin,
                lower=lower[ji], upper=upper[ji])
        # the link is written by _finish_links once its segment (to its child joint) is known
        u.parts.append(("__LINK__", child, mass, color))
        ji += 1
        prev = child
    u.joint(f"{prefix}_end_fix", "fixed", prev, end, trail)


def _finish_links(u: _Urdf, segments: dict[str, np.ndarray]) -> None:
    out = []
    for p in u.parts:
        if isinstance(p, tuple) and p[0] == "__LINK__":
            _, name, mass, color = p
            tmp = _Urdf("x", "")
            tmp.parts = []
            tmp.link(name, mass, segments.get(name), color, ball=0.012)
            out.extend(tmp.parts)
        else:
            out.append(p)
    u.parts = out


def _segments_from_joints(u: _Urdf) -> dict[str, np.ndarray]:
    """Each link's drawn segment: from its origin to the origin of its (first) child joint."""
    import re

    seg = {}
    for p in u.parts:
        if isinstance(p, str) and p.startswith("  <joint"):
            parent = re.search(r'<parent link="([^"]+)"', p).group(1)
            xyz = re.search(r'<origin xyz="([^"]+)"', p).group(1)
            seg.setdefault(parent, np.array([float(v) for v in xyz.split()]))
    return seg


def seven_dof_urdf(P: dict | None = None) -> str:
    P = P if P is not None else load_params(params_dir() / "mechanisms.toml")
    s = "seven_dof_haptic."
    def v(k):
        return value(P, s + k)
    ui_rows, sp_rows = v("ui_dh"), v("sp_dh")
    ui_lo = [math.radians(v("ui_lower")[0]), v("ui_lower")[1], math.radians(v("ui_lower")[2]), math.radians(v("ui_lower")[3])]
    ui_hi = [math.radians(v("ui_upper")[0]), v("ui_upper")[1], math.radians(v("ui_upper")[2]), math.radians(v("ui_upper")[3])]
    T_ui = np.eye(4)
    T_ui[:3, :3] = np.asarray(v("ui_base_rotation"), float)
    T_ui[:3, 3] = v("ui_base_offset")
    T_sp = sp_base_transform(P, v("sp_placement"))
    mass = float(v("link_mass"))
    u = _Urdf("seven_dof_haptic", "generated by hiro.mechanism_urdf from params/mechanisms.toml [seven_dof_haptic]; do not edit")
    u.materials()
    u.link("base")
    u.link("ui_base", segment=None, ball=0.015, color="grey")
    u.joint("ui_base_fix", "fixed", "base", "ui_base", T_ui)
    _dh_branch(u, "ui", "ui_base", ui_rows, v("ui_kinds"), v("ui_joints"), ui_lo, ui_hi, mass, "blue", "ui_ujoint")
    u.link("ui_ujoint", mass=0.01, ball=0.01, color="red")
    u.link("sp_base", ball=0.015, color="grey")
    u.joint("sp_base_fix", "fixed", "base", "sp_base", T_sp)
    _dh_branch(u, "sp", "sp_base", sp_rows, v("sp_kinds"), v("sp_joints"), v("sp_lower"), v("sp_upper"), mass,
               "orange", "sp_ujoint")
    u.link("sp_ujoint", mass=0.01, ball=0.008, color="red")
    _finish_links(u, _segments_from_joints(u))
    return u.text()


SP_PLACEMENTS = ("centred", "eq6", "z-centred")


def sp_base_transform(P: dict, placement: str) -> np.ndarray:
    """ᴳT of the spatial mechanism's D-H base (seed 000, 4×4, m). The rotation is eq. 6's
    [reconstructed]; the translation depends on ``placement`` (see params ``sp_placement``):

    * ``eq6``: eq. 6 as printed, U-joint = offset + (d̄1, d̄2, d̄3);
    * ``centred``: both halves' U-joints coincide at the middle of the Table 1 ranges;
    * ``z-centred``: eq. 6's x, y, and z as in ``centred``.
    """
    s = "seven_dof_haptic."
    def v(k):
        return value(P, s + k)
    if placement not in SP_PLACEMENTS:
        from hiro.errors import HiroInputError

        raise HiroInputError(f"sp_placement {placement!r}: use one of {', '.join(SP_PLACEMENTS)}")
    R = np.asarray(v("sp_base_rotation"), float)
    p0 = dh_chain(v("sp_dh"), v("sp_kinds"), [0.0, 0.0, 0.0])[:3, 3]      # U-joint at d = 0, D-H base
    t_eq6 = np.asarray(v("sp_offset_eq6"), float) - R @ p0
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t_eq6
    if placement == "eq6":
        return T
    lo, hi = np.asarray(v("ui_lower"), float), np.asarray(v("ui_upper"), float)
    mid = 0.5 * (lo + hi)
    q_mid = [math.radians(mid[0]), mid[1], math.radians(mid[2]), math.radians(mid[3])]
    T_ui = np.eye(4)
    T_ui[:3, :3] = np.asarray(v("ui_base_rotation"), float)
    T_ui[:3, 3] = v("ui_base_offset")
    ui_mid = (T_ui @ dh_chain(v("ui_dh"), v("ui_kinds"), q_mid))[:3, 3]
    sp_mid_d = 0.5 * (np.asarray(v("sp_lower"), float) + np.asarray(v("sp_upper"), float))
    sp_mid = (T @ dh_chain(v("sp_dh"), v("sp_kinds"), sp_mid_d))[:3, 3]
    shift = ui_mid - sp_mid
    if placement == "z-centred":
        shift[:2] = 0.0
    T[:3, 3] += shift
    return T


def two_dof_urdf(P: dict | None = None) -> str:
    P = P if P is not None else load_params(params_dir() / "mechanisms.toml")
    def v(k):
        return value(P, "two_dof_haptic." + k)
    u = _Urdf("two_dof_haptic", "generated by hiro.mechanism_urdf from params/mechanisms.toml [two_dof_haptic]; do not edit")
    u.materials()
    u.link("base", ball=0.015)
    lo = [math.radians(x) for x in v("lower")]
    hi = [math.radians(x) for x in v("upper")]
    _dh_branch(u, "link", "base", v("dh"), v("kinds"), v("joints"), lo, hi, float(v("link_mass")), "blue", "tip")
    u.link("tip", mass=0.005, ball=0.008, color="red")
    _finish_links(u, _segments_from_joints(u))
    return u.text()


def urological_urdf(P: dict | None = None) -> str:
    P = P if P is not None else load_params(params_dir() / "mechanisms.toml")
    def v(k):
        return float(value(P, "urological_5dof." + k))
    l1, l2, l3, be = v("l1"), v("l2"), v("l3"), v("arm_BE")
    m = v("link_mass")
    u = _Urdf("urological_5dof", "generated by hiro.mechanism_urdf from params/mechanisms.toml [urological_5dof]; do not edit")
    u.materials()
    pi = math.pi
    u.link("base", ball=0.015)
    # link 3, driven by q1 (absolute angle), elbow B at its end
    u.link("link3", m, [l3, 0, 0], "blue")
    u.joint("q1", "revolute", "base", "link3", np.eye(4), lower=-2 * pi, upper=2 * pi)
    # link 4 pivots at B; its x axis points from B to the wrist centre E; C lies at -l2 (toward q2)
    u.parts.append(f'  <link name="link4">\n    <inertial><origin xyz="{_fmt([(be - l2) / 2, 0, 0])}" rpy="0 0 0"/><mass value="{m:.9g}"/>'
                   f'<inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>\n'
                   f'    <visual><origin xyz="{_fmt([(be - l2) / 2, 0, 0])}" rpy="0 1.57079632679 0"/><geometry>'
                   f'<cylinder radius="0.006" length="{be + l2:.9g}"/></geometry><material name="blue"/></visual>\n  </link>\n')
    u.joint("joint_b", "revolute", "link3", "link4", trans(x=l3), lower=-2 * pi, upper=2 * pi)
    # link 2, driven by q2 (absolute angle), A at its end; link 1 from A, parallel to link 3
    u.link("link2", m, [l2, 0, 0], "orange")
    u.joint("q2", "revolute", "base", "link2", np.eye(4), lower=-2 * pi, upper=2 * pi)
    u.link("link1", m, [l1, 0, 0], "orange")
    u.joint("joint_a", "revolute", "link2", "link1", trans(x=l2), lower=-2 * pi, upper=2 * pi)
    # z-y-x wrist at E
    u.link("wrist_z", m / 5)
    u.joint("q3", "revolute", "link4", "wrist_z", trans(x=be), axis=(0, 0, 1), lower=-1.5 * pi, upper=1.5 * pi)
    u.link("wrist_y", m / 5)
    u.joint("q4", "revolute", "wrist_z", "wrist_y", np.eye(4), axis=(0, 1, 0), lower=-pi, upper=pi)
    u.link("endoscope", m / 5, [0.12, 0, 0], "green", radius=0.004, ball=0.01)
    u.joint("q5", "revolute", "wrist_y", "endoscope", np.eye(4), axis=(1, 0, 0), lower=-1.5 * pi, upper=1.5 * pi)
    return u.text()


GENERATORS = {"seven_dof_haptic": seven_dof_urdf, "two_dof_haptic": two_dof_urdf, "urological_5dof": urological_urdf}


def write_all(folder: Path | None = None) -> list[Path]:
    from hiro.atomic import write_atomic

    folder = Path(folder) if folder is not None else mechanisms_dir()
    return [write_atomic(folder / f"{name}.urdf", gen()) for name, gen in GENERATORS.items()]


if __name__ == "__main__":  # pragma: no cover
    for p in write_all():
        print(f"wrote {p}")
