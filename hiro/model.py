"""Loading any URDF into DART, and the joint dynamics that stay adjustable after loading.

DART is the one model: everything that needs kinematics or dynamics asks a
``dartpy.dynamics.Skeleton`` made here. The helpers below work for any URDF that DART loads (HIRO
III, a tool, a one-joint pendulum), which is what the diagnosis engine needs.

Armature (reflected rotor inertia ``I_a = J_rotor N²``, kg·m²) has no setter in dartpy 6, so it is
modelled explicitly: a massless rotor body ``<child>_rotor`` fixed to the joint's child body at the
joint origin, with inertia ``I_a a aᵀ`` about the joint axis ``a``. :func:`set_armature` creates or
updates that body; the generated HIRO URDF ships one per joint.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import dartpy as dart
import numpy as np

from hiro.errors import HiroInputError

_ROTOR_MASS = 1e-6


def validate_urdf(path: Path) -> ET.Element:
    """Check that ``path`` is a well-formed URDF tree; raise :class:`HiroInputError` naming it."""
    path = Path(path)
    if not path.is_file():
        raise HiroInputError(f"{path}: no such URDF file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise HiroInputError(f"{path}: not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise HiroInputError(f"{path}: root element is <{root.tag}>, a URDF needs <robot>")
    links = [l.get("name") for l in root.findall("link")]
    if not links:
        raise HiroInputError(f"{path}: has no <link>")
    if len(set(links)) != len(links):
        dup = sorted({n for n in links if links.count(n) > 1})
        raise HiroInputError(f"{path}: duplicate link name(s) {', '.join(dup)}")
    children = set()
    for j in root.findall("joint"):
        name = j.get("name")
        jtype = j.get("type")
        p, c = j.find("parent"), j.find("child")
        if p is None or c is None:
            raise HiroInputError(f"{path}: joint {name!r} needs <parent> and <child>")
        for end, el in (("parent", p), ("child", c)):
            if el.get("link") not in links:
                raise HiroInputError(f"{path}: joint {name!r} names {end} link {el.get('link')!r}, which is not defined")
        if jtype not in ("revolute", "continuous", "prismatic", "fixed", "floating", "planar"):
            raise HiroInputError(f"{path}: joint {name!r} has unknown type {jtype!r}")
        if jtype in ("revolute", "prismatic"):
            lim = j.find("limit")
            if lim is None or lim.get("lower") is None or lim.get("upper") is None:
                raise HiroInputError(f"{path}: {jtype} joint {name!r} needs <limit lower=.. upper=..>")
            if float(lim.get("lower")) >= float(lim.get("upper")):
                raise HiroInputError(f"{path}: joint {name!r} has lower limit >= upper limit")
        if c.get("link") in children:
            raise HiroInputError(f"{path}: link {c.get('link')!r} is the child of two joints (URDF is a tree; close loops in the sidecar)")
        children.add(c.get("link"))
    roots = [l for l in links if l not in children]
    if len(roots) != 1:
        raise HiroInputError(f"{path}: needs exactly one root link, found {roots}")
    for l in root.findall("link"):
        inertial = l.find("inertial")
        if inertial is not None:
            m = inertial.find("mass")
            if m is not None and not float(m.get("value", "0")) >= 0:
                raise HiroInputError(f"{path}: link {l.get('name')!r} has a negative mass")
    return root


def load_skeleton(path: str | Path, *, floating: bool = False, name: str | None = None) -> dart.dynamics.Skeleton:
    """Load a URDF as a DART skeleton.

    ``floating``: the root link gets a FreeJoint (a tool); otherwise it is welded to the world.
    Raises :class:`HiroInputError` with the file name when the URDF is malformed.
    """
    path = Path(path).resolve()
    validate_urdf(path)
    loader = dart.utils.DartLoader()
    opts = loader.getOptions()
    opts.mDefaultRootJointType = (
        dart.utils.DartLoader.RootJointType.FLOATING if floating else dart.utils.DartLoader.RootJointType.FIXED
    )
    loader.setOptions(opts)
    skel = loader.parseSkeleton(str(path))
    if skel is None:
        raise HiroInputError(f"{path}: DART could not parse this URDF")
    if name:
        skel.setName(name)
    return skel


def dof_names(skel) -> list[str]:
    """Names of the skeleton's degrees of freedom, in DART's order (a joint's name for 1-DOF joints)."""
    return [skel.getDof(i).getName() for i in range(skel.getNumDofs())]


def joint(skel, name: str):
    j = skel.getJoint(name)
    if j is None:
        raise HiroInputError(f"model {skel.getName()!r} has no joint {name!r}")
    return j


def dof_index(skel, name: str) -> int:
    dof = skel.getDof(name)
    if dof is None:
        raise HiroInputError(f"model {skel.getName()!r} has no degree of freedom {name!r}")
    return dof.getIndexInSkeleton()


def set_damping(skel, name: str, c: float) -> None:
    """Viscous joint damping c [N·m·s/rad], integrated implicitly by DART."""
    joint(skel, name).setDampingCoefficient(0, float(c))


def set_coulomb_friction(skel, name: str, f: float) -> None:
    """Coulomb joint friction f [N·m], a DART joint constraint."""
    joint(skel, name).setCoulombFriction(0, float(f))


def _axis_in_child(j) -> np.ndarray:
    a = np.asarray(j.getAxis(), float)
    # the axis is given in the joint frame, which DART places at the child body frame
    R = j.getTransformFromChildBodyNode().rotation()
    return R @ a


def set_armature(skel, name: str, armature: float) -> None:
    """Set the reflected rotor inertia I_a [kg·m²] of a revolute joint (see the module docstring)."""
    if armature < 0:
        raise HiroInputError(f"armature of {name!r} must be >= 0, got {armature}")
    j = joint(skel, name)
    child = j.getChildBodyNode()
    a = _axis_in_child(j)
    a = a / np.linalg.norm(a)
    origin = j.getTransformFromChildBodyNode().translation()
    inertia = armature * np.outer(a, a) + 1e-3 * armature * (np.eye(3) - np.outer(a, a)) + np.eye(3) * 1e-12
    rotor = skel.getBodyNode(f"{child.getName()}_rotor")
    if rotor is None:
        weld, rotor = skel.createWeldJointAndBodyNodePair(child)
        weld.setName(f"{child.getName()}_rotor_fix")
        rotor.setName(f"{child.getName()}_rotor")
        T = dart.math.Isometry3()
        T.set_translation(origin)
        weld.setTransformFromParentBodyNode(T)
    rotor.setInertia(dart.dynamics.Inertia(_ROTOR_MASS, np.zeros(3), inertia))


def get_armature(skel, name: str) -> float:
    """The reflected rotor inertia I_a [kg·m²] of a joint (0 when it has no rotor body)."""
    j = joint(skel, name)
    child = j.getChildBodyNode()
    rotor = skel.getBodyNode(f"{child.getName()}_rotor")
    if rotor is None:
        return 0.0
    a = _axis_in_child(j)
    a = a / np.linalg.norm(a)
    return float(a @ np.asarray(rotor.getInertia().getMoment()) @ a)
