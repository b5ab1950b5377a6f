"""The tool's working region: the poses over which a connection is judged (spec §3.4 step 1,
extended from the nominal pose to the motions the tool will make).

Pose 0 is the nominal pose ᵇT_tool from the sidecar. The others are drawn from a seeded generator:

* position: nominal + u, u uniform in the box [−h, h] (``box_half`` [m], in Σ_b);
* orientation: R = R_nom · Rot(a, θ) · Rz(ψ), a a random horizontal axis of the tool frame, θ with
  cos θ uniform in [cos cone, 1] (a uniform cap of half-angle ``cone_deg`` for the tool z axis),
  ψ uniform in [−spin, spin] (``spin_deg``);
* tool joints: nominal ± ``joint_span`` × (upper − lower), clipped to the limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hiro.rotations import exp as so3_exp
from hiro.tooldesc import ToolSpec


@dataclass
class Region:
    poses: np.ndarray   # (P, 4, 4) ᵇT_tool
    joints: np.ndarray  # (P, k) tool joint values


#: At most this many poses per analysis (1000 poses of the knife take ~2 s; 10⁵ take minutes and
#: ~0.2 GB for the IK tables).
MAX_POSES = 100_000


def check_poses(n, arg: str = "--poses") -> int:
    """``n`` if it is a pose count in [1, :data:`MAX_POSES`], else :class:`HiroInputError`."""
    from hiro.errors import HiroInputError

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_POSES:
        raise HiroInputError(f"{arg} must be in [1, {MAX_POSES}], got {n}")
    return int(n)


def sample_region(spec: ToolSpec, n: int, seed: int = 0, joint_span: float | None = None,
                  pose: np.ndarray | None = None) -> Region:
    """``n`` poses of ``spec``'s working region (module docstring), pose 0 nominal; ``seed`` >= 0.
    ``joint_span`` overrides the sidecar's ``[region] joint_span``. ``pose`` replaces the sidecar's
    ᵇT_tool as the centre (``hiro place``/``design`` candidates); the draws do not depend on it:
    the same seed moves a candidate pose by the same offsets."""
    from hiro.checks import check_seed

    check_poses(n)
    check_seed(seed)
    rng = np.random.default_rng(seed)
    reg = spec.region
    box = np.asarray(reg["box_half"], float)
    cone = math.radians(reg["cone_deg"])
    spin = math.radians(reg["spin_deg"])
    span = float(reg["joint_span"] if joint_span is None else joint_span)
    T0 = spec.pose if pose is None else np.asarray(pose, float)
    poses = np.repeat(T0[None], n, axis=0)
    joints = np.array([[j.nominal for j in spec.joints]] * n, float).reshape(n, spec.k)
    R0 = T0[:3, :3]
    for i in range(1, n):
        poses[i, :3, 3] = T0[:3, 3] + rng.uniform(-box, box)
        phi = rng.uniform(0, 2 * math.pi)
        theta = math.acos(rng.uniform(math.cos(cone), 1.0))
        psi = rng.uniform(-spin, spin)
        tilt = so3_exp(theta * np.array([math.cos(phi), math.sin(phi), 0.0]))
        poses[i, :3, :3] = R0 @ tilt @ so3_exp([0.0, 0.0, psi])
        for k, j in enumerate(spec.joints):
            d = span * (j.upper - j.lower)
            joints[i, k] = np.clip(j.nominal + rng.uniform(-d, d), j.lower, j.upper)
    return Region(poses, joints)
