"""The base of the candidate-effect library (one module per effect beside this one, collected in
:data:`hiro.analyses.diagnosis.effects.LIBRARY`): each effect is a parametric extension of the DART model.

Notation: ``r = τ_meas − τ_ID`` [N·m], shape (n, n_dof), the inverse-dynamics residual of the
nominal model (:mod:`analyses.diagnosis.replay`). Each effect says how it would show in ``r`` to first order,
``r ≈ Φ θ`` with a regressor ``Φ`` of shape (n, n_cols, k) on the joint columns it touches, and
how it is put into the model (:meth:`EffectType.apply`). ``s(q̇) = tanh(q̇ / ε)``, ``ε`` =
:data:`EPS_V` [rad/s], is the regularised sign of the velocity.

=============================  =========================================  =======================
effect (JSON name)             extra torque the model needs / sensor model  applied to the model as
=============================  =========================================  =======================
``coulomb_friction``           ``f_c s(q̇)``                               DART joint Coulomb friction
``viscous_friction``           ``c q̇``                                    DART joint damping
``stribeck_friction``          ``(f_c + (f_s−f_c) e^{−(q̇/v_s)²}) s(q̇)``  Coulomb + extra term
``position_dependent_friction````(f_0 + f_1 Δq + f_2 Δq²) s(q̇)``, Δq = q − q̄  extra term
``load_dependent_friction``    ``μ |τ| s(q̇)``                             extra term
``friction_asymmetry``         ``f_+ max(s,0) + f_− min(s,0)``             extra term
``torque_offset``              ``τ_0``                                     extra term
``position_dependent_torque``  ``k (q − q_0)`` (a spring, a cable preload)  extra term
``cogging_torque``             ``Σ_h a_h sin(2πhq/P) + b_h cos(2πhq/P)``    extra term
``armature``                   ``I_a`` on the joint's rotor (DART's exact   ``hiro.model.set_armature``
                               effect, incl. parallel upstream axes)
``mass_error``                 link mass and inertia × (1 + σ)             DART body inertia
``encoder_offset``             ``q_meas = q + δ`` → ``−∂τ_ID/∂q_j δ``       position sensor model
``backlash``                   ``q_meas = q + (b/2) tanh(τ_j/τ_ε)``          position sensor model
``transmission_compliance``    ``q_meas = q + τ_j / k``                    position sensor model
``time_delay``                 ``τ_acting(t) = τ_log(t − d)`` → ``d τ̇``     torque timing model
``sensor_bias``                ``F_meas = F + b`` (sensor frame)            force sensor model
``sensor_scale``               ``F_meas = g F``                            force sensor model
``torque_sensor_gain``         ``τ_meas = g τ`` → ``(g − 1) τ_ID``          torque sensor model
``torque_saturation``          ``τ_act = u − θ sign(u) max(|u| − L, 0)``    actuator model (command u)
=============================  =========================================  =======================

Regressors that involve the model (armature, mass, encoder, sensor) are exact finite differences
of DART's inverse dynamics, never a second hand-written model.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

EPS_V = 0.02
#: A sensor whose force RMS is below this [N] is treated as unloaded in posture derivatives.
LOADED_N = 0.05
#: Largest plausible position-sensor error (offset, backlash, deflection) [rad].
MAX_Q_ERROR = 0.3
STRIBECK_VS = (0.05, 0.1, 0.2, 0.4, 0.8, 1.6)
#: Largest armature (reflected rotor inertia) as a multiple of the joint's own inertia M_jj(q̄).
ARMATURE_MAX_RATIO = 10.0
#: Range of a link's mass scale (1 + σ).
MASS_SCALE = (0.5, 2.0)
#: Range of μ of a load-dependent friction (a fraction of the model's load torque).
LOAD_MU_MAX = 0.3
#: Largest delay or lead of the torque [s].
MAX_DELAY = 0.05
#: Range of a force sensor's gain.
SENSOR_GAIN = (0.5, 2.0)


#: Relative distance to a bound (of the range's width, or of the bound) under which θ is on it.
PINNED_TOL = 1e-6


def pinned(effect: "EffectType", cand: "Candidate", theta: np.ndarray) -> bool:
    """Does the bounded fit ``theta`` (k,) of ``cand`` sit on an end of its physical range?

    The bounded least squares (:meth:`EffectType.bounds`) stops a parameter at its range end when
    the unconstrained optimum lies beyond it: the law then explains the residual only by being
    stretched past physics (a mass error of −50 % fitting a friction hump on a pendulum), which is
    evidence against the law, not for it. Only the ends :attr:`EffectType.range_limits` declares
    count; a natural end (no friction, an ideal saturation) does not."""
    if cand.lb is None or cand.ub is None:
        return False
    th = np.asarray(theta, float)
    lb, ub = np.asarray(cand.lb, float), np.asarray(cand.ub, float)
    width = np.where(np.isfinite(lb) & np.isfinite(ub), ub - lb, np.nan)
    for end, use in ((lb, effect.range_limits[0]), (ub, effect.range_limits[1])):
        if not use:
            continue
        fin = np.isfinite(end)
        tol = PINNED_TOL * np.where(np.isfinite(width), width, np.abs(end))
        if np.any(fin & (np.abs(th - np.where(fin, end, 0.0)) <= np.where(fin, tol, -1.0))):
            return True
    return False


def smooth_sign(v, eps: float = EPS_V):
    """``tanh(v/ε)``, the regularised sign of a velocity (same shape as ``v``)."""
    return np.tanh(np.asarray(v) / eps)


@dataclass
class Candidate:
    """One (effect, where) hypothesis: ``r[:, cols] ≈ phi @ θ``.

    ``phi``: (n_rows, len(cols), k_lin) over the selection rows; ``n_params`` counts the linear
    parameters plus any grid hyper-parameter; ``hyper``: fixed non-linear parameters.
    """

    effect: str
    where: str
    cols: np.ndarray
    phi: np.ndarray
    n_params: int
    hyper: dict = field(default_factory=dict)
    lb: np.ndarray | None = None  # bounds of the linear parameters θ (k,), from EffectType.bounds
    ub: np.ndarray | None = None


class Context:
    """What the effect builders need: the nominal replay, the selection rows, caches of ID passes."""

    def __init__(self, replay, rows, tau_id: np.ndarray, screen_cols: set[int], screen_sensors: set[str],
                 base: np.ndarray | None = None, jac: dict | None = None):
        self.replay = replay
        self.rows = rows  # Data of fit+held rows
        self.tau_id = tau_id
        self.screen_cols = screen_cols
        self.screen_sensors = screen_sensors
        self.index = {j: i for i, j in enumerate(replay.joints)}
        self._dq_cache: dict[int, np.ndarray] = {}
        d = rows
        self.base = replay.base_dynamics(d.q, d.dq, d.ddq) if base is None else base
        self.jac = replay.jacobians(d.q) if jac is None else jac

    def id_pass(self, q=None, F=None) -> np.ndarray:
        """τ_ID of the selection rows with changed positions, forces, or (after a model change)
        inertia; the contact Jacobians are recomputed only when ``q`` changes."""
        d = self.rows
        F = d.F if F is None else F
        if q is None:
            return self.replay.combine(self.replay.base_dynamics(d.q, d.dq, d.ddq), self.jac, F)
        # only sensors that carry a force change the torque when the posture changes
        loaded = [s for s, f in d.F.items() if s in self.jac and np.sqrt(np.mean(f ** 2)) > LOADED_N]
        jac = dict(self.jac)
        jac.update(self.replay.jacobians(q, loaded))
        return self.replay.combine(self.replay.base_dynamics(q, d.dq, d.ddq), jac, F)

    def id_forces(self, F) -> np.ndarray:
        """τ_ID of the selection rows with other sensor forces only (no DART call)."""
        return self.replay.combine(self.base, self.jac, F)

    def did_dq(self, j: int) -> np.ndarray:
        """``∂τ_ID/∂q_j`` (n, n_dof), forward finite difference with h = 1e-4 rad."""
        if j not in self._dq_cache:
            h = 1e-4
            qp = self.rows.q.copy()
            qp[:, j] += h
            self._dq_cache[j] = (self.id_pass(q=qp) - self.tau_id) / h
        return self._dq_cache[j]


def _cols_nonzero(phi: np.ndarray, rel: float = 1e-6) -> np.ndarray:
    mag = np.sqrt(np.mean(phi.reshape(phi.shape[0], phi.shape[1], -1) ** 2, axis=(0, 2)))
    return np.flatnonzero(mag > rel * max(mag.max(), 1e-300))


#: Unit of each parameter name, per effect (revolute joints; a prismatic joint reads N for N·m
#: and m for rad). ``1``: dimensionless.
UNITS = {
    "coulomb_friction": {"f_c": "N m"}, "viscous_friction": {"c": "N m s/rad"},
    "stribeck_friction": {"f_c": "N m", "f_s": "N m", "v_s": "rad/s"},
    "position_dependent_friction": {"f_0": "N m", "f_1": "N m/rad", "f_2": "N m/rad^2", "q_mean": "rad"},
    "load_dependent_friction": {"mu": "1"}, "friction_asymmetry": {"f_pos": "N m", "f_neg": "N m"},
    "torque_offset": {"tau_0": "N m"}, "position_dependent_torque": {"k": "N m/rad", "q_0": "rad"},
    "armature": {"I_a": "kg m^2"}, "mass_error": {"scale": "1", "mass_nominal": "kg"},
    "encoder_offset": {"delta": "rad"}, "backlash": {"b": "rad", "tau_eps": "N m"},
    "transmission_compliance": {"k": "N m/rad"}, "time_delay": {"d": "s"},
    "sensor_bias": {"b_x": "N", "b_y": "N", "b_z": "N"}, "sensor_scale": {"scale": "1"},
    "cogging_torque": {"P": "rad", "a_1": "N m", "b_1": "N m", "a_2": "N m", "b_2": "N m", "amplitude_1": "N m"},
    "torque_sensor_gain": {"gain": "1"},
    "torque_saturation": {"limit": "N m", "loss": "1"},
}


def param_unit(effect: str, name: str) -> str:
    """The unit of parameter ``name`` of ``effect`` (:data:`UNITS`; ``""`` when unknown)."""
    return UNITS.get(effect, {}).get(name, "")


class EffectType(abc.ABC):
    """Abstract base of an effect: ``name``, ``scope`` (joint / link / sensor), ``param_names``;
    :meth:`candidates` (the first-order regressors on the data), :meth:`params` (θ -> named
    parameters), :meth:`bounds` (physical range of θ), :meth:`plausible` (non-linear checks) and
    :meth:`apply` (write the effect into a :class:`hiro.analyses.diagnosis.corrections.Corrections`)."""

    name = ""
    scope = "joint"
    expensive = False  # needs extra inverse-dynamics passes: only built for screened places
    #: Which ends of :meth:`bounds` are the ends of a documented physical *range* (lower, upper)
    #: rather than a natural value of the law (a zero friction, a loss of 1 = an ideal
    #: saturation, a total damping of 0): a fit that lands on a range end is refused
    #: (:func:`pinned`).
    range_limits = (False, False)

    @abc.abstractmethod
    def candidates(self, ctx: Context) -> list[Candidate]:  # pragma: no cover - interface
        raise NotImplementedError

    def params(self, theta: np.ndarray, hyper: dict, ctx: Context, where: str) -> dict:
        return {k: float(v) for k, v in zip(self.param_names, theta)}

    def plausible(self, p: dict, ctx: Context, where: str) -> bool:
        return True

    def bounds(self, ctx: Context, cand: Candidate) -> tuple[np.ndarray, np.ndarray]:
        """Physical range of the linear parameters θ of ``cand`` (lower, upper), each (k,): the
        fit is a bounded least-squares problem (``scipy.optimize.lsq_linear``). Default: free."""
        k = cand.phi.shape[2]
        return np.full(k, -np.inf), np.full(k, np.inf)

    @abc.abstractmethod
    def apply(self, corr, where: str, p: dict, data) -> None:  # pragma: no cover - interface
        raise NotImplementedError


def _local(ctx: Context, name: str, j: int, phi_cols: list[np.ndarray], n_params: int | None = None, hyper=None):
    phi = np.stack(phi_cols, axis=-1)[:, None, :]
    return Candidate(name, ctx.replay.joints[j], np.array([j]), phi, n_params or phi.shape[-1], hyper or {})


def _col_term(j: int, n: int, fn: Callable) -> Callable:
    """An extra torque term on column ``j`` only: data -> (n_rows, n_dof)."""
    def term(d):
        out = np.zeros((len(d.t), n))
        out[:, j] = fn(d)
        return out
    return term


def _child_link(sk, joint_name: str) -> str:
    return sk.getJoint(joint_name).getChildBodyNode().getName()


def scale_body(body, factor: float) -> None:
    """Multiply a body's mass and inertia (about its COM) by ``factor``."""
    I = body.getInertia()
    body.setInertia(type(I)(I.getMass() * factor, np.asarray(I.getLocalCOM()), np.asarray(I.getMoment()) * factor))


class _QSensor(EffectType):
    """Position-sensor effects: ``q_meas = q + g(t) δ`` → ``r ≈ −∂τ_ID/∂q_j g(t) δ``; ``g`` is a
    function of the torque the joint transmits according to the *model* (``τ_ID``), never of the
    measured torque (whose noise is part of the residual: a regressor made of it fits the noise)."""

    expensive = True

    def g(self, tau):  # pragma: no cover - interface
        raise NotImplementedError

    def candidates(self, ctx):
        out = []
        for j in sorted(ctx.screen_cols):
            load = ctx.tau_id[:, j]
            g = self.g(load)
            if g is None:
                continue
            phi = -ctx.did_dq(j) * g[:, None]
            cols = _cols_nonzero(phi)
            out.append(Candidate(self.name, ctx.replay.joints[j], cols, phi[:, cols, None], 1,
                                 {"tau_eps": float(0.05 * np.sqrt(np.mean(load ** 2)))}))
        return out


def _onecol(shape, j, v):
    out = np.zeros(shape)
    out[:, j] = v
    return out


