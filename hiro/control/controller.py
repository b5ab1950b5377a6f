"""The manipulability-optimised force controller of HIRO III (spec §5.1): composes the pieces.

Each tick (:meth:`Controller.tick`, readings in, :class:`hiro.interface.Command` out):

1. **model reads** (:class:`~hiro.control.model.ControlModel.update`): the model skeleton set to
   the measured q, q̇; tool pose by closed-chain FK; D_tool, Jacobians, gravity; fingertip forces
   from the sensor readings (rotated into Σ_b, seat weight removed);
2. **the force to display**: the virtual environment's generalised force F_env (6+k,) on the model,
   minus the tool's own gravity Q_grav and its joint springs Q_spring (the operator feels only
   the environment): F_d = F_env − Q_grav − Q_spring;
3. **distribution** (:class:`~hiro.control.distribution.ForceDistribution`): f_d (3n,) with
   D_toolᵀ f_d = F_d within the finger and magnet limits, over the contacts still held;
4. **fingers** (eq. 25, :class:`~hiro.control.finger_force.FingerForceControl`), unused fingers
   hold their posture;
5. **arm** (eqs. 26-27): PI and its analytic gradient (:mod:`~hiro.control.tasks`), the arm QP
   (:class:`~hiro.control.arm_qp.ArmQP`) gives q̇_Ad, q_Ad += q̇_Ad Δt (off with ``use_arm_qp =
   False``: q_Ad stays), τ_A = K4(q_Ad − q_A) + K5(q̇_Ad − q̇_A) + g_A + Σ J_i,Aᵀ f_di. The PI, its
   gradient and the QP run every ``qp_every``-th tick (10: 100 Hz; the arm moves slowly, its limits
   are checked over the whole interval); q_Ad is integrated every tick; the force loop is 1 kHz;
6. **limit switching** (:class:`~hiro.control.limits.LimitSwitch`) on every finger and arm joint;
7. **friction compensation** (optional, :class:`~hiro.control.friction.FrictionCompensation`).

A lost ball is detected from the readings alone: a held finger that reads less than
``contact_loss_force`` while commanding more than 0.1 N for 30 ticks, none of its joints at a limit; its contact is dropped
from the distribution (a distribution over the remaining contacts is set up) and the finger
holds its posture. The tick never touches the plant.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from hiro.control.arm_qp import ArmQP
from hiro.control.distribution import DistributionLimits, ForceDistribution
from hiro.control.finger_force import FingerForceControl, FingerGains
from hiro.control.friction import FrictionCompensation
from hiro.control.limits import LimitSwitch, hold_gains, hold_torque
from hiro.control.qp import DEFAULT_SOLVER, check_solver
from hiro.control.tasks import pi_gradient
from hiro.fastsolve import solve
from hiro.interface import POSITION, TORQUE, Command, Readings
from hiro.params import load_params, params_dir, value
from hiro.robot import FINGERS


def load_control_params(path=None) -> dict:
    return load_params(path if path is not None else params_dir() / "control.toml")


@dataclass
class ControllerConfig:
    finger: FingerGains
    hold_hz: float
    finger_margin: float          # [rad]
    loss_force: float             # [N]
    arm_hz: float
    arm_zeta: float
    qp_gamma: float
    v_max: float
    arm_margin: float             # [rad]
    alpha: float
    beta: float
    gamma: float
    qp_every: int = 10            # the arm QP runs every qp_every-th tick (it moves the arm slowly)
    damping_highpass_hz: float = 0.0   # K3 acts on q̇ minus its low-pass at this cut-off (0: on q̇)
    use_arm_qp: bool = True
    solver: str = DEFAULT_SOLVER

    @classmethod
    def from_params(cls, P: dict | None = None, C: dict | None = None, **over) -> "ControllerConfig":
        P = P if P is not None else load_params()
        C = C if C is not None else load_control_params()
        def v(k):
            return float(value(C, k))
        cfg = cls(FingerGains(v("finger.K1"), v("finger.K2"), v("finger.K3"), v("finger.integral_limit")),
                  v("finger.hold_bandwidth"), np.radians(v("finger.limit_margin_deg")), v("finger.contact_loss_force"),
                  v("arm.bandwidth"), v("arm.damping_ratio"), v("arm.qp_gamma"), v("arm.v_max"),
                  np.radians(v("arm.limit_margin_deg")), float(value(P, "performance_index.alpha")),
                  float(value(P, "performance_index.beta")), float(value(P, "performance_index.gamma")),
                  int(v("arm.qp_every")), v("finger.damping_highpass_hz"))
        for k, val in over.items():
            setattr(cfg, k, val)
        check_solver(cfg.solver)
        return cfg


@dataclass
class TickRecord:
    """What the last tick computed (for logs and tests; not an input of anything)."""

    F_env: np.ndarray = None
    F_d: np.ndarray = None
    f_d: np.ndarray = None          # (n,3) Σ_b desired fingertip forces
    f_meas: np.ndarray = None       # (n,3) Σ_b measured
    feasible: bool = True
    pi: float = np.nan
    w_a: float = np.nan
    w_q: float = np.nan
    q_Ad: np.ndarray = None
    held: np.ndarray = None          # joints in position mode
    split_ns: dict = field(default_factory=dict)


class Controller:
    def __init__(self, model, scene, config: ControllerConfig, dt: float, params: dict | None = None,
                 friction: FrictionCompensation | None = None):
        P = params if params is not None else model.params
        self.m, self.scene, self.cfg, self.dt = model, scene, config, dt
        n = model.n
        self.limits = DistributionLimits(np.full(n, float(value(P, "finger.max_fingertip_force"))),
                                         np.full(n, float(value(P, "magnet.pull_off_force"))))
        self._dist: dict[tuple, ForceDistribution] = {}
        self.active = np.ones(n, bool)
        self.distribution = self._distribution_for(self.active)
        lam = min(np.linalg.eigvalsh(model.robot.getMassMatrix()[np.ix_(idx, idx)]).min() for idx in model.fdofs)
        self.fingers = FingerForceControl(n, config.finger, dt, inertia_min=lam)
        I = model.inertia0
        w_arm = 2 * np.pi * config.arm_hz
        self.K4, self.K5 = hold_gains(I[model.arm], w_arm, config.arm_zeta)
        self.Kh, self.Ch = hold_gains(I, 2 * np.pi * config.hold_hz)
        self.arm_qp = ArmQP(np.eye(6) * config.qp_gamma, model.lower[model.arm], model.upper[model.arm],
                            np.full(6, config.v_max), dt, config.arm_margin, config.solver)
        self.q_Ad = model.q0[model.arm].copy()
        self.v_Ad = np.zeros(6)
        self.q_posture = model.q0.copy()
        self.switch = LimitSwitch(model.lower, model.upper, config.finger_margin)
        self.friction = friction
        self.free_idx = np.concatenate([model.hand.dofs[f] for f in model.free]) if model.free else np.zeros(0, int)
        self.held_idx = np.concatenate(model.fdofs)
        self._loss = np.zeros(n, int)
        self._ticks = 0
        self._all_active = True
        fc = config.damping_highpass_hz
        self.damp_hp = None if not fc else 1.0 - np.exp(-2 * np.pi * fc * dt)
        self._dq_lp = np.zeros((n, 3))
        self._pis = None
        self.events: list[dict] = []
        self.rec = TickRecord()
        self.revolute = [j.kind == "revolute" for j in model.spec.joints]
        sk = model.tool.skel
        self.tool_k = np.array([sk.getDof(6 + j).getSpringStiffness() for j in range(model.k)])
        self.tool_rest = np.array([sk.getDof(6 + j).getRestPosition() for j in range(model.k)])
        self._sidx = np.array([FINGERS.index(f) for f in model.fingers])
        self._mode0 = np.full(model.ndof, TORQUE, np.int8)
        self._loss_any = False
        self._loss2 = config.loss_force ** 2
        # eqs. (26) and the posture hold as one PD over all joints, τ = K (q_ref − q) + C (q̇_ref − q̇) + g:
        # the arm's K4, K5 towards (q_Ad, q̇_Ad), an unused finger's hold gains towards its posture,
        # zero on the held fingers (their law, eq. 25, is added on top)
        nd = model.ndof
        self._Kv, self._Cv = np.zeros(nd), np.zeros(nd)
        self._qref, self._vref = np.zeros(nd), np.zeros(nd)
        self._Kv[model.arm], self._Cv[model.arm] = self.K4, self.K5
        self._qref[model.arm] = self.q_Ad
        self._set_free(self.free_idx)
        self._zero_tool = np.zeros(model.n_tool)
        self._zero_tool.flags.writeable = False
        self._zero6 = np.zeros(6)

    def _set_free(self, idx: np.ndarray) -> None:
        """Joints ``idx`` hold their posture (an unused finger, or one whose contact was lost)."""
        if idx.size:
            self._Kv[idx], self._Cv[idx] = self.Kh[idx], self.Ch[idx]
            self._qref[idx], self._vref[idx] = self.q_posture[idx], 0.0
            self.switch.ignore(idx)       # their limits are not switched: they are position-held already
        self._mode_free = self._mode0.copy()
        self._mode_free[self.free_idx] = POSITION

    def _distribution_for(self, active: np.ndarray) -> ForceDistribution:
        key = tuple(bool(a) for a in active)
        if key not in self._dist:
            na = int(sum(key))
            lim = DistributionLimits(self.limits.max_force[active], self.limits.pull_off[active])
            self._dist[key] = ForceDistribution(max(na, 1), self.m.n_tool, lim, solver=self.cfg.solver)
        return self._dist[key]

    def tick(self, r: Readings) -> Command:
        m, cfg, rec = self.m, self.cfg, self.rec
        t0 = time.perf_counter_ns()
        q, dq = r.q, r.dq
        m.update(q, dq)
        f_meas = m.sensor_forces_base(r.forces)
        t1 = time.perf_counter_ns()
        # 2. the force to display
        F_env = self.scene.generalized_force(m, r.t) if self.scene is not None else self._zero_tool
        F_d = F_env - m.Q_grav
        if m.k:
            th = m.tool.skel.getPositions()[6:]
            F_d[6:] += self.tool_k * (th - self.tool_rest)   # cancel the opening spring
        # 3. distribution over the held contacts
        act = self.active
        if self._all_active:
            res = self.distribution.solve(m.D_tool, F_d, m.pull_dirs, m.gram_inv)
            f_d = res.f_C.reshape(m.n, 3)
        else:
            f_d = np.zeros((m.n, 3))
            rows = np.repeat(act, 3)
            res = self._distribution_for(act).solve(m.D_tool[rows], F_d, m.pull_dirs[act]) if act.any() else None
            if res is not None:
                f_d[act] = res.f_C.reshape(-1, 3)
        t2 = time.perf_counter_ns()
        # 4. fingers, eq. (25)
        # damp the contacts' motion in the world, not the fingers' motion relative to a moving hand:
        # q̇_F + J_i⁻¹ J_i,A q̇_A (zero when the arm alone moves and the contact stays put)
        dqA = dq[m.arm_slice]          # a view when the arm's dofs are contiguous
        dqF = m.dqF + solve(m.Jw, (m.JA_flat @ dqA).reshape(m.n, 3))
        if self.damp_hp is not None:
            # damp the fast part only: q̇ − low-pass(q̇) (first order, cut-off ``damping_highpass_hz``);
            # the operator's slow motion is not resisted (near a finger singularity K3 q̇ maps to a
            # Cartesian damping K3/σ² of hundreds of N s/m)
            lp = self._dq_lp
            lp += self.damp_hp * (dqF - lp)
            dqF -= lp
        tauF = self.fingers.torques(m.Jc, f_d, f_meas, dqF, None, None if self._all_active else act)
        if not self._all_active:
            tauF[~act] = 0.0          # a finger whose contact was lost holds its posture (the PD below)
        # 5. arm, eqs. (26)-(27)
        t3 = time.perf_counter_ns()
        if self._ticks % cfg.qp_every == 0 or self._pis is None:
            self._pis = pis = pi_gradient(m, cfg.alpha, cfg.beta, cfg.gamma, self.revolute)
            if cfg.use_arm_qp:
                # one QP step covers the qp_every ticks until the next one
                self.v_Ad = self.arm_qp.solve(self.q_Ad, pis.grad, horizon=cfg.qp_every)
                self._vref[m.arm] = self.v_Ad
        pis = self._pis
        self._ticks += 1
        if cfg.use_arm_qp:
            self.q_Ad = self.q_Ad + self.v_Ad * self.dt
            self._qref[m.arm_slice] = self.q_Ad
        else:
            self.v_Ad = self._zero6
        t4 = time.perf_counter_ns()
        # eq. (26) and the unused fingers' posture: one PD over all joints (zero gains on the held
        # fingers), then each held finger's eq. (25) and the arm's reaction Σ J_i,Aᵀ f_di on top
        tau = self._Kv * (self._qref - q) + self._Cv * (self._vref - dq) + m.g
        tau[self.held_idx] += tauF.ravel()
        tau[m.arm_slice] += (f_d @ m.R_wb.T).ravel() @ m.JA_flat
        # 6. limit switching on the held fingers and the arm (the unused fingers are ignored by it)
        held = self.switch.update(q, tau)
        mode = self._mode_free.copy()          # torque mode, the unused fingers in position mode
        if self.switch.any_held:
            h = np.flatnonzero(held)
            tau[h] = hold_torque(q[h], dq[h], self.switch.q_hold[h], self.Kh[h], self.Ch[h], m.g[h])
            mode[h] = POSITION
        # 7. friction compensation
        if self.friction is not None:
            tau += self.friction.torque(q, dq, m.ndof) * (mode == TORQUE)
        # contact loss, from the readings only
        self._check_loss(r.t, f_meas, f_d, held)
        t5 = time.perf_counter_ns()
        rec.F_env, rec.F_d, rec.f_d, rec.f_meas = F_env, F_d, f_d, f_meas
        rec.feasible = True if res is None else res.feasible
        rec.pi, rec.w_a, rec.w_q = pis.pi, pis.w_a_bar, pis.w_q
        rec.q_Ad, rec.held = self.q_Ad, held
        rec.split_ns = {"model": t1 - t0, "distribution": t2 - t1, "arm_qp": t4 - t3, "rest": (t3 - t2) + (t5 - t4)}
        return Command(tau, mode)

    def _check_loss(self, t, f_meas, f_d, held):
        """Count, per held finger, the ticks it reads < ``loss_force`` while commanding > 0.1 N,
        none of its joints held at a limit; 30 in a row: the contact is lost (Python floats over
        the 3-5 fingers: cheaper than a dozen numpy calls)."""
        thr2 = self._loss2
        fm = f_meas.tolist()
        if not self._loss_any:
            for x, y, z in fm:      # every finger reads a force: nothing lost, no count running
                if x * x + y * y + z * z < thr2:
                    break
            else:
                return
        fd = f_d.tolist()
        held_any = self.switch.any_held
        loss, active = self._loss, self.active
        for i, ((x, y, z), (a, b, c)) in enumerate(zip(fm, fd)):
            low = x * x + y * y + z * z < thr2
            at_limit = held_any and bool(held[self.m.fidx[i]].any())
            lost = bool(active[i]) and not at_limit and a * a + b * b + c * c > 0.01 and low
            loss[i] = loss[i] + 1 if lost else 0
        for i in np.flatnonzero(loss >= 30):
            self.active[i] = False
            self._all_active = False
            self.fingers.reset(i)
            f = self.m.fingers[i]
            self.events.append({"t": round(float(t), 6), "kind": "contact_lost_detected", "finger": f,
                                "contact": self.m.contacts[i]})
            # the finger holds where it is
            idx = self.m.fdofs[i]
            self.q_posture[idx] = self.m.q[idx]
            self.free_idx = np.concatenate([self.free_idx, idx]).astype(int)
            self._set_free(idx)
            loss[i] = 0
        self._loss_any = bool(loss.any())
