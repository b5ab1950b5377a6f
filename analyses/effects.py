"""The candidate-effect library: each effect is a parametric extension of the DART model.

Notation: ``r = τ_meas − τ_ID`` [N·m], shape (n, n_dof), the inverse-dynamics residual of the
nominal model (:mod:`analyses.replay`). Each effect says how it would show in ``r`` to first order,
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
``armature``                   ``I_a`` on the joint's rotor (DART's exact   ``hiro.model.set_armature``
                               effect, incl. parallel upstream axes)
``mass_error``                 link mass and inertia × (1 + σ)             DART body inertia
``encoder_offset``             ``q_meas = q + δ`` → ``−∂τ_ID/∂q_j δ``       position sensor model
``backlash``                   ``q_meas = q + (b/2) tanh(τ_j/τ_ε)``          position sensor model
``transmission_compliance``    ``q_meas = q + τ_j / k``                    position sensor model
``time_delay``                 ``τ_acting(t) = τ_log(t − d)`` → ``d τ̇``     torque timing model
``sensor_bias``                ``F_meas = F + b`` (sensor frame)            force sensor model
``sensor_scale``               ``F_meas = g F``                            force sensor model
=============================  =========================================  =======================

Regressors that involve the model (armature, mass, encoder, sensor) are exact finite differences
of DART's inverse dynamics, never a second hand-written model.
"""

from __future__ import annotations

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
}


def param_unit(effect: str, name: str) -> str:
    """The unit of parameter ``name`` of ``effect`` (:data:`UNITS`; ``""`` when unknown)."""
    return UNITS.get(effect, {}).get(name, "")


class EffectType:
    """Base class: ``name``, ``scope`` (joint / link / sensor), ``param_names``."""

    name = ""
    scope = "joint"
    expensive = False  # needs extra inverse-dynamics passes: only built for screened places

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

    def apply(self, corr, where: str, p: dict, data) -> None:  # pragma: no cover - interface
        raise NotImplementedError


def _local(ctx: Context, name: str, j: int, phi_cols: list[np.ndarray], n_params: int | None = None, hyper=None):
    phi = np.stack(phi_cols, axis=-1)[:, None, :]
    return Candidate(name, ctx.replay.joints[j], np.array([j]), phi, n_params or phi.shape[-1], hyper or {})


class Coulomb(EffectType):
    name, param_names = "coulomb_friction", ("f_c",)

    def candidates(self, ctx):
        d = ctx.rows
        return [_local(ctx, self.name, j, [smooth_sign(d.dq[:, j])]) for j in range(len(ctx.replay.joints))]

    def plausible(self, p, ctx, where):
        return p["f_c"] > 0

    def bounds(self, ctx, cand):
        return np.zeros(1), np.full(1, np.inf)  # friction dissipates: f_c >= 0

    def apply(self, corr, where, p, data):
        corr.coulomb[corr.index(where)] += p["f_c"]


class Viscous(EffectType):
    name, param_names = "viscous_friction", ("c",)

    def candidates(self, ctx):
        d = ctx.rows
        return [_local(ctx, self.name, j, [d.dq[:, j]]) for j in range(len(ctx.replay.joints))]

    def plausible(self, p, ctx, where):
        return p["c"] + ctx.replay.skel.getDof(where).getDampingCoefficient() >= 0

    def bounds(self, ctx, cand):
        # the total damping of the joint stays >= 0
        return np.full(1, -ctx.replay.skel.getDof(cand.where).getDampingCoefficient()), np.full(1, np.inf)

    def apply(self, corr, where, p, data):
        corr.damping[where] = corr.damping.get(where, 0.0) + p["c"]


class Stribeck(EffectType):
    name, param_names = "stribeck_friction", ("f_c", "f_s", "v_s")

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        for j in range(len(ctx.replay.joints)):
            s = smooth_sign(d.dq[:, j])
            for vs in STRIBECK_VS:
                out.append(_local(ctx, self.name, j, [s, s * np.exp(-(d.dq[:, j] / vs) ** 2)], 3, {"v_s": vs}))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"f_c": float(theta[0]), "f_s": float(theta[0] + theta[1]), "v_s": hyper["v_s"]}

    def plausible(self, p, ctx, where):
        return p["f_c"] >= 0 and p["f_s"] > p["f_c"]

    def bounds(self, ctx, cand):
        return np.zeros(2), np.full(2, np.inf)  # f_c >= 0, static hump f_s - f_c >= 0

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.coulomb[j] += p["f_c"]
        hump, vs = p["f_s"] - p["f_c"], p["v_s"]
        corr.extra_terms.append(_col_term(j, len(corr.joints),
                                            lambda d: hump * np.exp(-(d.dq[:, j] / vs) ** 2) * smooth_sign(d.dq[:, j])))


class PositionFriction(EffectType):
    name, param_names = "position_dependent_friction", ("f_0", "f_1", "f_2", "q_mean")

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        for j in range(len(ctx.replay.joints)):
            s = smooth_sign(d.dq[:, j])
            qm = float(np.mean(d.q[:, j]))
            dqp = d.q[:, j] - qm
            out.append(_local(ctx, self.name, j, [s, s * dqp, s * dqp ** 2], 3, {"q_mean": qm}))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"f_0": float(theta[0]), "f_1": float(theta[1]), "f_2": float(theta[2]), "q_mean": hyper["q_mean"]}

    def plausible(self, p, ctx, where):
        j = ctx.index[where]
        q = ctx.rows.q[:, j] - p["q_mean"]
        f = p["f_0"] + p["f_1"] * q + p["f_2"] * q ** 2
        return bool(np.all(f > -0.1 * abs(p["f_0"]))) and p["f_0"] > 0

    def bounds(self, ctx, cand):
        return np.array([0.0, -np.inf, -np.inf]), np.full(3, np.inf)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: (
            p["f_0"] + p["f_1"] * (d.q[:, j] - p["q_mean"]) + p["f_2"] * (d.q[:, j] - p["q_mean"]) ** 2)
            * smooth_sign(d.dq[:, j])))


class LoadFriction(EffectType):
    name, param_names = "load_dependent_friction", ("mu",)

    """``μ |τ_load| s(q̇)`` with ``τ_load`` the *model's* inverse-dynamics torque of the joint
    (never the measured torque: that is the signal the residual is made of, and a friction
    regressed on it fits the residual to itself). ``0 <= μ <=`` :data:`LOAD_MU_MAX`."""

    def candidates(self, ctx):
        d = ctx.rows
        load = np.abs(ctx.tau_id)
        return [_local(ctx, self.name, j, [load[:, j] * smooth_sign(d.dq[:, j])])
                for j in range(len(ctx.replay.joints)) if np.any(load[:, j] > 0)]

    def bounds(self, ctx, cand):
        return np.zeros(1), np.full(1, LOAD_MU_MAX)

    def plausible(self, p, ctx, where):
        return 0 < p["mu"] <= LOAD_MU_MAX

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.load_terms.append((j, p["mu"]))


class Asymmetry(EffectType):
    name, param_names = "friction_asymmetry", ("f_pos", "f_neg")

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        for j in range(len(ctx.replay.joints)):
            s = smooth_sign(d.dq[:, j])
            out.append(_local(ctx, self.name, j, [np.maximum(s, 0), np.minimum(s, 0)]))
        return out

    def plausible(self, p, ctx, where):
        a, b = p["f_pos"], p["f_neg"]
        return a > 0 and b > 0 and abs(a - b) > 0.2 * max(a, b)

    def bounds(self, ctx, cand):
        return np.zeros(2), np.full(2, np.inf)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: (
            p["f_pos"] * np.maximum(smooth_sign(d.dq[:, j]), 0) + p["f_neg"] * np.minimum(smooth_sign(d.dq[:, j]), 0))))


class Offset(EffectType):
    name, param_names = "torque_offset", ("tau_0",)

    def candidates(self, ctx):
        n = len(ctx.rows.t)
        return [_local(ctx, self.name, j, [np.ones(n)]) for j in range(len(ctx.replay.joints))]

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: np.full(len(d.t), p["tau_0"])))


class Spring(EffectType):
    name, param_names = "position_dependent_torque", ("k", "q_0")

    def candidates(self, ctx):
        d = ctx.rows
        n = len(d.t)
        return [_local(ctx, self.name, j, [d.q[:, j], np.ones(n)]) for j in range(len(ctx.replay.joints))]

    def params(self, theta, hyper, ctx, where):
        k = float(theta[0])
        return {"k": k, "q_0": float(-theta[1] / k) if k != 0 else 0.0}

    def plausible(self, p, ctx, where):
        # either sign: a spring or an elastic preload stiffens (k > 0), a gas spring past its
        # dead point, a counterweight or a cable over a cam can soften (k < 0)
        return p["k"] != 0

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: p["k"] * (d.q[:, j] - p["q_0"])))


def _col_term(j: int, n: int, fn: Callable) -> Callable:
    """An extra torque term on column ``j`` only: data -> (n_rows, n_dof)."""
    def term(d):
        out = np.zeros((len(d.t), n))
        out[:, j] = fn(d)
        return out
    return term


class Armature(EffectType):
    name, param_names, expensive = "armature", ("I_a",), True
    DELTA = 1e-3  # relative step of the finite difference (of the joint's own inertia)

    def candidates(self, ctx):
        from hiro.model import get_armature, set_armature

        sk = ctx.replay.skel
        out = []
        for j in sorted(ctx.screen_cols):
            name = ctx.replay.joints[j]
            jt = sk.getJoint(name)
            if jt.getType() not in ("RevoluteJoint",):
                continue
            a0 = get_armature(sk, name)
            sk.setPositions(np.mean(ctx.rows.q, axis=0))
            h = max(1e-6, abs(float(sk.getMassMatrix()[j, j])) * 0.05)
            set_armature(sk, name, a0 + h)
            phi = (ctx.id_pass() - ctx.tau_id) / h
            set_armature(sk, name, a0)
            cols = _cols_nonzero(phi)
            m_jj = abs(float(sk.getMassMatrix()[j, j]))
            out.append(Candidate(self.name, name, cols, phi[:, cols, None], 1,
                                 {"I_max": ARMATURE_MAX_RATIO * m_jj}))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"I_a": float(theta[0])}

    def plausible(self, p, ctx, where):
        return p["I_a"] > 0  # an unmodelled rotor adds inertia; less inertia is a mass error

    def bounds(self, ctx, cand):
        # a rotor's reflected inertia, at most ARMATURE_MAX_RATIO x the joint's own inertia M_jj(q̄)
        return np.zeros(1), np.full(1, cand.hyper.get("I_max", np.inf))

    def apply(self, corr, where, p, data):
        corr.armature[where] = corr.armature.get(where, 0.0) + p["I_a"]


def _child_link(sk, joint_name: str) -> str:
    return sk.getJoint(joint_name).getChildBodyNode().getName()


def scale_body(body, factor: float) -> None:
    """Multiply a body's mass and inertia (about its COM) by ``factor``."""
    I = body.getInertia()
    body.setInertia(type(I)(I.getMass() * factor, np.asarray(I.getLocalCOM()), np.asarray(I.getMoment()) * factor))


class MassError(EffectType):
    name, param_names, scope, expensive = "mass_error", ("scale",), "link", True

    def candidates(self, ctx):
        sk = ctx.replay.skel
        out = []
        if not np.any(ctx.rows.tau):
            # passive data (τ ≡ 0) are homogeneous in the inertial parameters: scaling a mass is
            # indistinguishable from scaling the whole dynamics, so a mass error is not identifiable
            return out
        for j in sorted(ctx.screen_cols):
            link = _child_link(sk, ctx.replay.joints[j])
            body = sk.getBodyNode(link)
            if body.getMass() <= 1e-4:
                continue
            h = 0.05
            scale_body(body, 1 + h)
            phi = (ctx.id_pass() - ctx.tau_id) / h
            scale_body(body, 1 / (1 + h))
            cols = _cols_nonzero(phi)
            out.append(Candidate(self.name, link, cols, phi[:, cols, None], 1))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"scale": float(1 + theta[0]), "mass_nominal": float(ctx.replay.skel.getBodyNode(where).getMass())}

    def plausible(self, p, ctx, where):
        return MASS_SCALE[0] <= p["scale"] <= MASS_SCALE[1]

    def bounds(self, ctx, cand):
        return np.array([MASS_SCALE[0] - 1]), np.array([MASS_SCALE[1] - 1])

    def apply(self, corr, where, p, data):
        corr.mass_scale[where] = corr.mass_scale.get(where, 1.0) * p["scale"]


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


class EncoderOffset(_QSensor):
    name, param_names = "encoder_offset", ("delta",)

    def g(self, tau):
        return np.ones(len(tau))

    def plausible(self, p, ctx, where):
        return abs(p["delta"]) <= MAX_Q_ERROR  # beyond that it is not an offset but a wrong model

    def bounds(self, ctx, cand):
        return np.full(1, -MAX_Q_ERROR), np.full(1, MAX_Q_ERROR)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.q_terms.append(lambda q, tau: _onecol(q.shape, j, np.full(len(q), p["delta"])))


class Backlash(_QSensor):
    name, param_names = "backlash", ("b",)

    def g(self, tau):
        e = 0.05 * np.sqrt(np.mean(tau ** 2))
        return None if e == 0 else 0.5 * np.tanh(tau / e)

    def params(self, theta, hyper, ctx, where):
        return {"b": float(theta[0]), "tau_eps": hyper["tau_eps"]}

    def plausible(self, p, ctx, where):
        return 0 < p["b"] <= MAX_Q_ERROR

    def bounds(self, ctx, cand):
        return np.zeros(1), np.full(1, MAX_Q_ERROR)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.q_terms.append(lambda q, tau: _onecol(q.shape, j, 0.5 * p["b"] * np.tanh(tau[:, j] / p["tau_eps"])))


class Compliance(_QSensor):
    name, param_names = "transmission_compliance", ("k",)

    def g(self, tau):
        return None if not np.any(tau) else tau

    def params(self, theta, hyper, ctx, where):
        return {"k": float(1.0 / theta[0]) if theta[0] != 0 else float("inf")}

    def plausible(self, p, ctx, where):
        if not 0 < p["k"] < float("inf"):
            return False
        tau = ctx.tau_id[:, ctx.index[where]]
        return float(np.max(np.abs(tau))) / p["k"] <= MAX_Q_ERROR

    def bounds(self, ctx, cand):
        return np.zeros(1), np.full(1, np.inf)  # 1/k >= 0

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.q_terms.append(lambda q, tau: _onecol(q.shape, j, tau[:, j] / p["k"]))


def _onecol(shape, j, v):
    out = np.zeros(shape)
    out[:, j] = v
    return out


class TimeDelay(EffectType):
    name, param_names = "time_delay", ("d",)

    def candidates(self, ctx):
        d = ctx.rows
        return [_local(ctx, self.name, j, [d.dtau[:, j]]) for j in range(len(ctx.replay.joints))
                if np.any(d.tau[:, j] != 0)]

    def plausible(self, p, ctx, where):
        return p["d"] != 0 and abs(p["d"]) <= MAX_DELAY  # a delay (d > 0) or a lead (d < 0)

    def bounds(self, ctx, cand):
        return np.full(1, -MAX_DELAY), np.full(1, MAX_DELAY)  # a delay or a lead

    def apply(self, corr, where, p, data):
        corr.tau_delay[corr.index(where)] += p["d"]


class SensorBias(EffectType):
    name, param_names, scope, expensive = "sensor_bias", ("b_x", "b_y", "b_z"), "sensor", True

    def candidates(self, ctx):
        out = []
        d = ctx.rows
        for s in sorted(ctx.screen_sensors):
            cols_phi = []
            for a in range(3):
                F = {k: v.copy() for k, v in d.F.items()}
                F[s][:, a] -= 1.0
                cols_phi.append(ctx.id_forces(F) - ctx.tau_id)
            phi = np.stack(cols_phi, axis=-1)
            cols = _cols_nonzero(phi)
            out.append(Candidate(self.name, s, cols, phi[:, cols, :], 3))
        return out

    def apply(self, corr, where, p, data):
        corr.f_bias[where] = corr.f_bias.get(where, np.zeros(3)) + np.array([p["b_x"], p["b_y"], p["b_z"]])


class SensorScale(EffectType):
    name, param_names, scope, expensive = "sensor_scale", ("scale",), "sensor", True

    def candidates(self, ctx):
        out = []
        d = ctx.rows
        for s in sorted(ctx.screen_sensors):
            if np.sqrt(np.mean(d.F[s] ** 2)) < 1e-3:
                continue
            F = {k: v.copy() for k, v in d.F.items()}
            F[s] = np.zeros_like(F[s])
            phi = (ctx.id_forces(F) - ctx.tau_id)[:, :, None]
            cols = _cols_nonzero(phi)
            out.append(Candidate(self.name, s, cols, phi[:, cols, :], 1))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"scale": float(1.0 / (1.0 - theta[0]))}

    def plausible(self, p, ctx, where):
        return SENSOR_GAIN[0] <= p["scale"] <= SENSOR_GAIN[1]

    def bounds(self, ctx, cand):
        # θ = 1 − 1/g, g in SENSOR_GAIN
        return np.array([1 - 1 / SENSOR_GAIN[0]]), np.array([1 - 1 / SENSOR_GAIN[1]])

    def apply(self, corr, where, p, data):
        corr.f_scale[where] = corr.f_scale.get(where, 1.0) * p["scale"]


#: The library, in order of preference when two explanations score the same (simplest first).
LIBRARY: list[EffectType] = [
    Offset(), Viscous(), Coulomb(), Armature(), MassError(), EncoderOffset(), TimeDelay(), SensorBias(),
    SensorScale(), Spring(), Stribeck(), Asymmetry(), PositionFriction(), LoadFriction(), Backlash(), Compliance(),
]
BY_NAME = {e.name: e for e in LIBRARY}
