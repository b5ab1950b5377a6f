"""Virtual environments: what the operator should feel, computed from the tool's pose.

The controller evaluates them on its own model (the tool pose from the finger angles, eq. 12
for the velocity); they return the generalised force on v_tool = [ᵇṗ, ᵇω, θ̇] (6+k,) that the
environment applies to the tool, the force to display. Both are penalty models:

* :class:`PenaltySurface` (the knife): a plane through ``point`` with upward unit normal n;
  the working point p (the blade tip) at depth δ = (point − p)·n > 0 feels
  F = max(0, K δ − D ṗ·n) n − c_t (ṗ − (ṗ·n) n) (soft tissue: stiffness K [N/m], damping D [N·s/m],
  a tangential viscous drag c_t [N·s/m]); no force out of contact.
* :class:`ElasticObject` (the tweezers): an object of width w between the two tips p₁, p₂; with
  gap s = ‖p₁ − p₂‖ < w it pushes the tips apart with F = max(0, K (w − s) − D ṡ) along
  ±(p₁ − p₂)/s; its generalised force is mainly the hinge torque (the internal force has no net
  force on the tool).

K, D, c_t ≥ 0 are checked at construction (:class:`EnvironmentError`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hiro.errors import HiroInputError


class EnvironmentError(HiroInputError):
    """An impossible environment parameter (negative stiffness or damping...)."""


def _check(name, **vals):
    for k, v in vals.items():
        if not (np.isfinite(v) and v >= 0):
            raise EnvironmentError(f"{name}: {k} must be a finite number >= 0, got {v}")


@dataclass
class PenaltySurface:
    point: np.ndarray        # (3,) [m] world, a point of the plane
    K: float                 # [N/m]
    D: float                 # [N s/m]
    c_t: float = 0.0         # [N s/m] tangential drag
    link: str = "knife"
    offset: np.ndarray = None  # working point in the link frame [m]
    normal: np.ndarray = None

    def __post_init__(self):
        _check("--stiffness/--damping", stiffness=self.K, damping=self.D, drag=self.c_t)
        self.point = np.asarray(self.point, float)
        self.normal = np.array([0.0, 0.0, 1.0]) if self.normal is None else np.asarray(self.normal, float)
        self.offset = np.zeros(3) if self.offset is None else np.asarray(self.offset, float)
        self.F_world = np.zeros(3)
        self.depth = 0.0
        self._pn = float(self.point @ self.normal)
        self._zero = np.zeros(3)
        self._zero.flags.writeable = False
        self._point = None

    def generalized_force(self, model, t: float) -> np.ndarray:
        h = self._point
        if h is None or h.model is not model:     # the working point's handle, looked up once
            h = self._point = model.tool_point(self.link, self.offset)
        p, Dp = h.world_and_map()
        n = self.normal
        self.depth = depth = self._pn - float(p @ n)        # (point − p)·n
        if depth > 0:
            v = Dp @ model.v_tool
            vn = float(v @ n)
            # max(0, Kδ − Dṗ·n) n − c_t (ṗ − (ṗ·n) n), collected on n
            F = (max(0.0, self.K * depth - self.D * vn) + self.c_t * vn) * n - self.c_t * v
        else:
            F = self._zero
        self.F_world = F
        return Dp.T @ F


@dataclass
class ElasticObject:
    width: float             # [m]
    K: float                 # [N/m]
    D: float                 # [N s/m]
    tip_1: tuple = ("arm1", (0.12, 0.0, 0.0))
    tip_2: tuple = ("tweezers", (0.12, 0.0, 0.0))

    def __post_init__(self):
        _check("--stiffness/--damping", stiffness=self.K, damping=self.D, width=self.width)
        self.force = 0.0
        self.gap = np.nan
        self.Q = None

    def generalized_force(self, model, t: float) -> np.ndarray:
        (l1, o1), (l2, o2) = self.tip_1, self.tip_2
        p1, p2 = model.point_world(l1, o1), model.point_world(l2, o2)
        D1, D2 = model.point_map(l1, o1), model.point_map(l2, o2)
        d = p1 - p2
        s = float(np.linalg.norm(d))
        self.gap = s
        u = d / s if s > 1e-9 else np.zeros(3)
        sdot = float(u @ ((D1 - D2) @ model.v_tool))
        F = max(0.0, self.K * (self.width - s) - self.D * sdot) if s < self.width else 0.0
        self.force = F
        Q = D1.T @ (F * u) + D2.T @ (-F * u)
        self.Q = Q
        return Q
