"""The corrections an extended model makes to the nominal DART model: one explicit object that the
replay (:class:`hiro.analyses.diagnosis.replay.Replay`) reads; effects (:mod:`hiro.analyses.diagnosis.effects`) write
only here, never into the replay.

Fields (``n`` = number of model DOFs, in the skeleton's DOF order ``joints``):

=====================  ==================================================================
``armature``           joint -> added rotor inertia [kg·m²] (DART, ``hiro.model.set_armature``)
``damping``            joint -> added viscous damping [N·m·s/rad] (DART joint damping)
``mass_scale``         link -> factor on mass and inertia (DART body inertia)
``coulomb``            (n,) Coulomb friction [N·m]: DART joint friction in forward simulation,
                       ``f tanh(q̇/ε)`` in inverse dynamics
``q_offset``           (n,) encoder offsets [rad]: ``q_meas = q_true + q_offset``
``q_terms``            callables ``(q_meas, τ_model) -> (m, n)``: ``q_meas − q_true`` (backlash,
                       compliance)
``tau_delay``          (n,) torque timing [s]: the logged torque acts ``d`` late (``d < 0``: early)
``tau_gain``           (n,) torque-sensor gains: ``τ_meas = g τ_true`` (1: none)
``tau_limit``,         (n,) actuator saturation level [N·m] (inf: none) and the fraction θ of
``tau_limit_loss``     the command beyond it that is lost (1: a hard limit)
``f_bias``, ``f_scale``  sensor -> bias [N] (3,), gain: ``F_meas = bias + scale F_true``
``extra_terms``        callables ``(Data) -> (m, n)``: extra joint torque the model needs [N·m]
``load_terms``         ``(joint index, μ)``: friction ``μ |τ_model| s(q̇)`` on the model's own load
``rotor``              joint -> ``{"k": N·m/rad, "gap": rad}``: a **two-mass joint** in the forward
                       simulation (:meth:`Replay.forward`): the joint's ``armature`` (rotor inertia
                       ``J``) is not rigidly on the link but coupled through ``τ_c(x)``,
                       ``x = θ_rotor − q``: ``k x`` (transmission compliance, ``gap`` 0) or the dead
                       zone ``k dz(x, gap/2)``, ``dz(x, h) = sign(x) max(|x| − h, 0)`` (backlash; ``k``
                       the contact stiffness); the joint's Coulomb friction and damping act on the
                       rotor (the gearbox). Inverse dynamics keeps the static position-sensor form.
=====================  ==================================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np


@dataclass
class Corrections:
    joints: list[str]
    sensors: list[str] = field(default_factory=list)
    armature: dict = field(default_factory=dict)
    damping: dict = field(default_factory=dict)
    mass_scale: dict = field(default_factory=dict)
    coulomb: np.ndarray | None = None
    q_offset: np.ndarray | None = None
    q_terms: list = field(default_factory=list)
    tau_delay: np.ndarray | None = None
    tau_gain: np.ndarray | None = None
    tau_limit: np.ndarray | None = None
    tau_limit_loss: np.ndarray | None = None
    f_bias: dict = field(default_factory=dict)
    f_scale: dict = field(default_factory=dict)
    extra_terms: list = field(default_factory=list)
    load_terms: list = field(default_factory=list)
    rotor: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.joints)
        self.coulomb = np.zeros(n) if self.coulomb is None else self.coulomb
        self.q_offset = np.zeros(n) if self.q_offset is None else self.q_offset
        self.tau_delay = np.zeros(n) if self.tau_delay is None else self.tau_delay
        self.tau_gain = np.ones(n) if self.tau_gain is None else self.tau_gain
        self.tau_limit = np.full(n, np.inf) if self.tau_limit is None else self.tau_limit
        self.tau_limit_loss = np.zeros(n) if self.tau_limit_loss is None else self.tau_limit_loss
        for s in self.sensors:
            self.f_bias.setdefault(s, np.zeros(3))
            self.f_scale.setdefault(s, 1.0)

    def actuator(self, u: np.ndarray) -> np.ndarray:
        """The torque the actuators deliver for the command ``u`` (m, n) or (n,) [N·m]
        (:mod:`hiro.analyses.diagnosis.effects.actuator`): ``u`` itself without a saturation."""
        finite = np.isfinite(self.tau_limit)
        if not finite.any():
            return u
        from hiro.analyses.diagnosis.effects.actuator import saturation_excess

        lim = np.where(finite, self.tau_limit, 0.0)
        return u - np.where(finite, self.tau_limit_loss, 0.0) * saturation_excess(u, lim) * finite

    def index(self, joint: str) -> int:
        return self.joints.index(joint)

    def two_mass(self, joint: str) -> bool:
        """Is ``joint`` a two-mass joint (a ``rotor`` entry and a rotor inertia to couple)?"""
        return joint in self.rotor and self.armature.get(joint, 0.0) > 0

    def apply_to_skeleton(self, sk) -> None:
        """The corrections that are DART model changes: rotor inertia, damping, link inertia."""
        from hiro.analyses.diagnosis.effects import scale_body
        from hiro.model import get_armature, set_armature

        for j, a in self.armature.items():
            if not self.two_mass(j):  # a two-mass joint's rotor is simulated beside the skeleton
                set_armature(sk, j, get_armature(sk, j) + a)
        for j, c in self.damping.items():
            if self.two_mass(j):
                continue  # on the rotor side
            dof = sk.getDof(j)
            dof.setDampingCoefficient(dof.getDampingCoefficient() + c)
        for link, f in self.mass_scale.items():
            scale_body(sk.getBodyNode(link), f)


@lru_cache(maxsize=32)
def _joints(urdf: str) -> tuple[str, ...]:
    from hiro.model import load_skeleton

    sk = load_skeleton(urdf)
    return tuple(sk.getDof(i).getName() for i in range(sk.getNumDofs()))


def corrections_for(setup, sensors, causes, data=None) -> Corrections:
    """The :class:`Corrections` of ``causes`` (``[(effect, where, params)]`` or objects with
    ``.effect .where .params``) for the model of ``setup``."""
    from hiro.analyses.diagnosis.effects import BY_NAME

    corr = Corrections(list(_joints(str(setup.urdf))), list(sensors))
    for c in causes:
        effect, where, params = (c.effect, c.where, c.params) if hasattr(c, "effect") else c
        BY_NAME[effect].apply(corr, where, params, data)
    return corr
