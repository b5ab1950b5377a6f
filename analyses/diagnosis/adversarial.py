"""Adversarial hidden-effect generator: a plant that is *not* the diagnosis model.

:mod:`hiro.analyses.diagnosis.hidden` simulates its effects in the very model the diagnosis uses
and adds white noise: a test built on it proves little. Here, from a seed only:

* **the plant differs from the model** within stated tolerances: every link's mass and inertia
  scaled by ``1 + U(−INERTIA_TOL, INERTIA_TOL)`` (:data:`INERTIA_TOL` = 0.2 %), and on the set-ups
  without a held tool every joint's offset from its parent by ``1 + U(−LENGTH_TOL, LENGTH_TOL)``
  (:data:`LENGTH_TOL` = 0.1 %: a tenth of a millimetre on HIRO's links; a 1 % inertia error on the
  arm is a real mass error, and named). The same tolerances are the model's *stated* uncertainty
  (``params/diagnosis.toml``), which the diagnosis may know; the drawn values it never sees;
* **effects are re-simulated in that plant** (DART: joint friction, damping, rotor inertia, link
  inertia, unlogged joint torques ``τ(q, q̇)``, an actuator map for a saturation or a dead band),
  drawn from the whole vocabulary (a cogging / cable torque ``A sin(2π q/P + φ)``, a torque-sensor
  gain and a torque saturation ``clip(u, ±L)`` among them), either sign where physics allows both
  (springs, offsets, delays and leads), or **outside the vocabulary** with probability
  :data:`P_OUTSIDE`; two effects may share a joint;
* **outside the vocabulary** (:data:`OUTSIDE`, chosen from device physics before any result was
  looked at; no law of the vocabulary can draw them, so they must come back ``unexplained``, not
  as a wrong cause):

  - ``periodic_disturbance``: a torque ``A sin(2π f t + φ)`` periodic in **time** at
    ``f ~ U(5, 12) Hz``, unrelated to the motion (the excitation is 0.15-1.6 Hz): a fan, a pump,
    a neighbouring machine's vibration;
  - ``hysteresis_friction``: Dahl's pre-sliding friction ``dF/dq = σ₀ (1 − F sign(q̇)/F_c)`` with
    a long pre-sliding distance ``F_c/σ₀ = U(0.15, 0.3)`` × the joint's range (a cable sheath, a
    harmonic drive's flexspline): after every reversal the friction builds up over that distance,
    which a velocity law ``f(q̇)`` cannot represent;
  - ``detent``: a local detent at one position ``q_d`` (a magnetic latch, a gear tooth defect),
    ``τ = −A (x/w) exp((1 − (x/w)²)/2)``, ``x = q − q_d``, of width ``w`` = 1/60 of the range,
    narrower than the cogging series can draw (its shortest half period is 1/20 of the range);
  - ``actuator_dead_band``: the actuator gives ``sign(u) max(|u| − δ, 0)`` of the command ``u``,
    ``δ`` at most the median ``|u|`` (outside the generator's vocabulary from the start; a law of the
    logged command for it was tried and fits the measured torque to itself, see
    :mod:`hiro.analyses.diagnosis.effects.actuator`); redrawn when the command never changes sign
    nor enters the band (:data:`OFFSET_LIKE`): the actuator then only loses the constant ``δ``, a
    torque offset on that trajectory (draw 276573: a finger joint held against gravity, ``u > δ``
    on every row);

* **noise is coloured and quantised**: torque noise is white noise low-passed by a first-order
  filter of time constant ``U(50, 200) ms`` and rescaled to the same RMS as
  :data:`hiro.analyses.diagnosis.hidden.NOISE`; encoder positions are quantised to
  :data:`ENCODER_BITS` bits per turn (16 on HIRO, 12 on the servo pendulum, the XL330's 4096
  steps); force noise is low-passed likewise.

:func:`score_adversarial` grades an answer: ``exact`` (the named set is the hidden set, an outside
effect counted right when it is reported ``unexplained`` at its joint and nothing is named there),
``family`` (right family and place; every exact answer counts here too), and an inseparable pair counts as right when the answer
lists it as ``ambiguous`` with both.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from hiro.analyses.diagnosis.hidden import (CAPS, NOISE, SNR_RANGE, Case, Hidden, _clean, _places, _same_finger,
                                           _size, tau_noise)
from hiro.logfile import Log
from hiro.simulate import Plant

INERTIA_TOL = 0.002
LENGTH_TOL = 0.001
P_OUTSIDE = 0.2
ENCODER_BITS = {"pendulum": 12, "hiro3": 16, "hiro3+knife": 16}
TAU_C = (0.05, 0.2)
VOCABULARY = ("coulomb_friction", "viscous_friction", "armature", "mass_error", "torque_offset",
              "position_dependent_torque", "encoder_offset", "time_delay", "stribeck_friction", "cogging_torque",
              "torque_sensor_gain", "torque_saturation")
OUTSIDE = ("periodic_disturbance", "hysteresis_friction", "detent", "actuator_dead_band")
SETUPS = ("hiro3", "hiro3+knife", "pendulum")
#: A dead band whose signature ``sign(u) min(|u|, δ)`` departs from its mean by less than this
#: fraction of its RMS (correlation with a constant above 0.999, the rule of a mass error that
#: looks like an armature) is that of a torque offset: redrawn.
OFFSET_LIKE = float(np.sqrt(1 - 0.999 ** 2))


def _perturbation(rng, setup: str):
    """A ``modify(skeleton)`` that perturbs every link's inertia (and lengths without a tool)."""
    from hiro.analyses.diagnosis.effects import scale_body

    draws = rng.uniform(-1, 1, 200)
    ldraws = rng.uniform(-1, 1, 200)

    def modify(sk):
        for i in range(sk.getNumBodyNodes()):
            b = sk.getBodyNode(i)
            if b.getMass() > 1e-5:
                scale_body(b, 1 + INERTIA_TOL * draws[i % len(draws)])
        if setup != "hiro3+knife":
            for i in range(sk.getNumJoints()):
                jt = sk.getJoint(i)
                T = jt.getTransformFromParentBodyNode()
                T.set_translation(np.asarray(T.translation()) * (1 + LENGTH_TOL * ldraws[i % len(ldraws)]))
                jt.setTransformFromParentBodyNode(T)
    return modify


def _size_extra(rng, setup: str, log: Log, eff: str, where: str) -> Hidden | None:
    snr = float(rng.uniform(*SNR_RANGE))
    sigma = tau_noise(where, setup)
    q, dq, tau = log.q[where], log.dq[where], log.tau[where]
    if eff == "stribeck_friction":
        vs = float(rng.choice([0.05, 0.1, 0.2]))
        sig = np.exp(-(dq / vs) ** 2) * np.tanh(dq / 0.02)
        own = float(np.sqrt(np.mean(sig ** 2)))
        if own < 0.05:
            return None  # the joint hardly moves slowly: a Stribeck hump cannot be seen
        return Hidden(eff, where, {"f_c": 0.5 * snr * sigma, "f_s": 0.5 * snr * sigma + snr * sigma / own, "v_s": vs})
    if eff == "cogging_torque":
        span = float(np.ptp(q))
        period = span / float(rng.uniform(2.0, 6.0))
        return Hidden(eff, where, {"A": 1.5 * snr * sigma, "P": period, "phi": float(rng.uniform(0, 2 * np.pi))})
    if eff == "torque_saturation":
        peak = float(np.max(np.abs(tau)))
        # clip so that the clipped part has the drawn size: search the level
        for frac in np.linspace(0.95, 0.4, 23):
            cut = np.abs(tau) - frac * peak
            if np.sqrt(np.mean(np.maximum(cut, 0) ** 2)) >= snr * sigma:
                return Hidden(eff, where, {"limit": float(frac * peak)})
        return None
    if eff == "actuator_dead_band":
        # the actuator gives sign(τ) max(|τ| − δ, 0): the part taken away, min(|τ|, δ), has the drawn
        # size; δ at most the median |τ| (an actuator that drops most of its commands is not controlled)
        top = float(np.median(np.abs(tau)))
        for band in np.linspace(0.02, 1.0, 50) * top:
            sig = np.sign(tau) * np.minimum(np.abs(tau), band)
            if np.sqrt(np.mean(sig ** 2)) >= snr * sigma:
                # a command that never changes sign nor enters the band only loses the constant δ:
                # that is a torque offset, not something a log can call a dead band (redrawn, as a
                # mass error whose signature is an armature's, hidden.py)
                if np.std(sig) < OFFSET_LIKE * np.sqrt(np.mean(sig ** 2)):
                    return None
                return Hidden(eff, where, {"dead_band": float(band)})
        return None
    if eff == "periodic_disturbance":
        return Hidden(eff, where, {"A": float(np.sqrt(2) * snr * sigma), "f": float(rng.uniform(5.0, 12.0)),
                                   "phi": float(rng.uniform(0, 2 * np.pi))})
    if eff == "hysteresis_friction":
        span = float(np.ptp(q))
        return Hidden(eff, where, {"F_c": float(1.5 * snr * sigma), "q_c": float(rng.uniform(0.15, 0.3) * span)})
    if eff == "detent":
        span = float(np.ptp(q))
        w = span / 60.0
        q_d = float(np.quantile(q, rng.uniform(0.2, 0.8)))
        x = (q - q_d) / w
        shape = x * np.exp(0.5 * (1 - x * x))
        own = float(np.sqrt(np.mean(shape ** 2)))
        if own < 1e-3:
            return None
        return Hidden(eff, where, {"A": float(snr * sigma / own), "q_d": q_d, "w": w})
    if eff == "torque_sensor_gain":
        g = 1.0 + float(rng.choice([-1.0, 1.0])) * snr * sigma / max(float(np.sqrt(np.mean(tau ** 2))), 1e-12)
        return Hidden(eff, where, {"gain": g}) if 0.85 <= g <= 1.2 else None
    if eff == "position_dependent_torque":
        k = float(rng.choice([-1.0, 1.0])) * snr * sigma / np.std(q)
        return Hidden(eff, where, {"k": k, "q_0": float(np.mean(q) + rng.uniform(-0.5, 0.5) * np.std(q))})
    if eff == "time_delay":
        dtau = np.gradient(tau, log.t)
        d = snr * sigma / np.sqrt(np.mean(dtau ** 2))
        dt = log.t[1] - log.t[0]
        m = max(3, int(round(d / dt)))
        sign = float(rng.choice([-1.0, 1.0]))  # a delay or a lead
        return None if m * dt > CAPS["time_delay"] else Hidden(eff, where, {"d": sign * m * dt})
    return None


def _plant(rng, setup: str, hidden: list[Hidden], joints: list[str], modify_base, dt: float = 1e-3) -> Plant:
    """The plant of ``hidden``; ``dt`` [s]: the simulation step (a disturbance periodic in time and
    the hysteresis state advance once per call of ``extra_torque``, which the simulation makes once
    per step)."""
    from hiro.analyses.diagnosis.hidden import plant_for

    base = plant_for([h for h in hidden if h.effect in ("coulomb_friction", "viscous_friction", "armature",
                                                         "mass_error", "torque_offset", "position_dependent_torque")],
                     joints)
    extras, limits, bands, stateful = [], {}, {}, []
    for h in hidden:
        j = joints.index(h.where) if h.where in joints else None
        p = h.params
        if h.effect == "stribeck_friction":
            extras.append(lambda q, dq, j=j, p=p: _e(len(joints), j, -(p["f_c"] + (p["f_s"] - p["f_c"])
                                                                      * np.exp(-(dq[j] / p["v_s"]) ** 2)) * np.tanh(dq[j] / 0.02)))
        elif h.effect == "cogging_torque":
            extras.append(lambda q, dq, j=j, p=p: _e(len(joints), j, -p["A"] * np.sin(2 * np.pi * q[j] / p["P"] + p["phi"])))
        elif h.effect == "detent":
            def det(q, dq, j=j, p=p):
                x = (q[j] - p["q_d"]) / p["w"]
                return _e(len(joints), j, -p["A"] * x * np.exp(0.5 * (1 - x * x)))
            extras.append(det)
        elif h.effect == "torque_saturation":
            limits[j] = p["limit"]
        elif h.effect == "actuator_dead_band":
            bands[j] = p["dead_band"]
        elif h.effect in ("periodic_disturbance", "hysteresis_friction"):
            stateful.append((h.effect, j, p))
    state = {"k": 0, "F": {j: 0.0 for e, j, p in stateful if e == "hysteresis_friction"}, "q": {}}

    def modify(sk):
        modify_base(sk)
        if base is not None and base.modify is not None:
            base.modify(sk)

    def extra(q, dq):
        out = np.zeros(len(joints))
        if base is not None and base.extra_torque is not None:
            out += base.extra_torque(q, dq)
        for e in extras:
            out += e(q, dq)
        t = state["k"] * dt
        for eff, j, p in stateful:
            if eff == "periodic_disturbance":
                out[j] += p["A"] * np.sin(2 * np.pi * p["f"] * t + p["phi"])
            else:  # Dahl: dF = σ₀ (1 − F sign(v)/F_c) dq, σ₀ = F_c/q_c, on the position step
                dqj = q[j] - state["q"].get(j, q[j])
                F = state["F"][j]
                F = F + (p["F_c"] / p["q_c"]) * (1 - F * np.sign(dqj) / p["F_c"]) * dqj
                state["F"][j] = float(np.clip(F, -p["F_c"], p["F_c"]))
                state["q"][j] = float(q[j])
                out[j] -= state["F"][j]
        state["k"] += 1
        return out

    def actuator(tau):
        out = np.array(tau, float)
        for j, lim in limits.items():
            out[j] = np.clip(out[j], -lim, lim)
        for j, band in bands.items():
            out[j] = np.sign(out[j]) * max(abs(out[j]) - band, 0.0)
        return out

    return Plant(modify=modify, extra_torque=extra, actuator=actuator if limits or bands else None)


def _e(n, j, v):
    out = np.zeros(n)
    out[j] = v
    return out


def _coloured(rng, n: int, dt: float, rms: float, shape=()) -> np.ndarray:
    tau_c = float(rng.uniform(*TAU_C))
    a = float(np.exp(-dt / tau_c))
    w = rng.normal(size=(n,) + tuple(shape))
    x = lfilter([1.0], [1.0, -a], w, axis=0)
    return rms * x / np.sqrt(np.mean(x * x))


def draw_adversarial(seed: int, *, duration: float = 6.0, setups=SETUPS, clean: bool = False,
                     n_effects: int | None = None, outside: bool | None = None, bus_delay: bool = False) -> Case:
    """Draw a case from ``seed`` (module docstring); ``outside``: force (or forbid) an effect
    outside the vocabulary; ``clean``: the perturbed plant with no effect (false-positive test);
    ``bus_delay``: the one hidden effect is a delay (or lead) of every joint's logged torque by the
    same ``d`` (the whole actuator bus: ``time_delay`` at ``all``), drawn after the others so that
    the other draws of a seed are unchanged."""
    rng = np.random.default_rng(50_000 + seed)
    setup = setups[int(rng.integers(len(setups)))]
    modify = _perturbation(rng, setup)
    base = _clean(setup, duration, seed, Plant(modify=modify))
    case = Case(seed, setup, [], duration)
    if not clean:
        out_of_vocab = (rng.uniform() < P_OUTSIDE) if outside is None else outside
        k = n_effects if n_effects is not None else (2 if rng.uniform() < 0.3 else 1)
        if out_of_vocab:
            k = 1
        case.hidden = _draw(rng, setup, base, k, OUTSIDE if out_of_vocab else VOCABULARY)
    if bus_delay and not clean:
        case.hidden = [_bus_delay(rng, setup, base)]
    plant = _plant(rng, setup, case.hidden, base.joints, modify, float(base.t[1] - base.t[0]))
    log = _clean(setup, duration, seed, plant) if case.hidden else base
    dt = float(log.t[1] - log.t[0])
    for h in case.hidden:
        if h.effect == "encoder_offset":
            log.q[h.where] = log.q[h.where] + h.params["delta"]
        elif h.effect == "torque_sensor_gain":  # the sensor reads g times the torque that acts
            log.tau[h.where] = h.params["gain"] * log.tau[h.where]
        elif h.effect == "time_delay":
            m = int(round(abs(h.params["d"]) / dt))
            for j in (log.joints if h.where == "all" else [h.where]):
                tau = log.tau[j]
                if h.params["d"] > 0:  # logged torque acts d later: τ_log(t) = τ(t + d)
                    log.tau[j] = np.concatenate([tau[m:], np.full(m, tau[-1])])
                else:  # a lead: τ_log(t) = τ(t − |d|)
                    log.tau[j] = np.concatenate([np.full(m, tau[0]), tau[:-m]])
    if any(h.effect == "time_delay" for h in case.hidden):
        m = max(int(round(abs(h.params["d"]) / dt)) for h in case.hidden if h.effect == "time_delay")
        log = log.segment(log.t[m], log.t[-1 - m])
    res = 2 * np.pi / 2 ** ENCODER_BITS[setup]
    n = log.n
    for j in log.joints:
        q = log.q[j] + rng.normal(0, NOISE["q"], n)
        log.q[j] = np.round(q / res) * res
        log.dq[j] = log.dq[j] + rng.normal(0, NOISE["q"] * 50, n)
        log.tau[j] = log.tau[j] + _coloured(rng, n, dt, tau_noise(j, setup))
    for s in log.f:
        log.f[s] = log.f[s] + _coloured(rng, n, dt, NOISE["f"], (3,))
    log.sidecar["source"] = "adversarial hidden-effect generator (hiro.analyses.diagnosis.adversarial), truth withheld"
    case.log = log
    case.info = {"encoder_resolution_rad": res, "inertia_tol": INERTIA_TOL, "length_tol": LENGTH_TOL}
    return case


def _bus_delay(rng, setup: str, base: Log) -> Hidden:
    """A delay (or lead) of every joint's logged torque: ``d`` such that the joint where it shows
    most has the drawn signal-to-noise ratio, at least 3 samples, at most the cap."""
    snr = float(rng.uniform(*SNR_RANGE))
    dt = float(base.t[1] - base.t[0])
    d = min(snr * tau_noise(j, setup) / max(float(np.sqrt(np.mean(np.gradient(base.tau[j], base.t) ** 2))), 1e-12)
            for j in base.joints if np.any(base.tau[j] != 0))
    m = int(np.clip(round(d / dt), 3, int(CAPS["time_delay"] / dt)))
    acting = [j for j in base.joints if np.any(base.tau[j] != 0)]
    where = acting[0] if len(acting) == 1 else "all"  # one actuated joint: "all" is that joint
    return Hidden("time_delay", where, {"d": float(rng.choice([-1.0, 1.0])) * m * dt})


def _draw(rng, setup, base, k, pool) -> list[Hidden]:
    joints = base.joints
    held = [f"{f}_sensor" for f in base.sidecar.get("fingers", {})]
    n = base.n
    rows = np.linspace(int(0.1 * n), n - 2, 300).astype(int)
    out: list[Hidden] = []
    for _ in range(200):
        if len(out) == k:
            break
        eff = pool[int(rng.integers(len(pool)))]
        places = _places(setup, eff, joints, held) if eff in ("mass_error", "sensor_bias", "sensor_scale") else list(joints)
        if not places:
            continue
        where = places[int(rng.integers(len(places)))]
        if any(h.effect == eff and h.where == where for h in out):
            continue
        if any(_same_finger(h.where, where) for h in out if h.where != where):
            continue
        if eff in ("stribeck_friction", "cogging_torque", "torque_saturation", "actuator_dead_band", "torque_sensor_gain",
                   "position_dependent_torque", "time_delay") + OUTSIDE:
            h = _size_extra(rng, setup, base, eff, where)
        else:
            h = _size(rng, setup, base, eff, where, rows)
        if h is not None:
            out.append(h)
    return out


FAMILY = {"coulomb_friction": "friction", "stribeck_friction": "friction", "position_dependent_friction": "friction",
          "friction_asymmetry": "friction", "load_dependent_friction": "friction", "viscous_friction": "friction",
          "torque_offset": "offset", "position_dependent_torque": "offset",
          "encoder_offset": "qsensor", "backlash": "qsensor", "transmission_compliance": "qsensor"}


def _place(h_where: str, effect: str) -> str:
    return h_where.replace("_l", "_j") if effect == "mass_error" and h_where != "pendulum" else (
        "servo" if h_where == "pendulum" else h_where)


def score_adversarial(case: Case, diag) -> dict:
    """Grade ``diag`` (a :class:`hiro.analyses.diagnosis.core.Diagnosis`) against the hidden truth."""
    named = diag.names()
    inside = [h for h in case.hidden if h.effect not in OUTSIDE]
    outside = [h for h in case.hidden if h.effect in OUTSIDE]
    truth = {(h.effect, h.where) for h in inside}
    unexpl = {u["where"] for u in diag.unexplained}
    amb = []
    for a in diag.ambiguous:
        amb.append({(c["effect"], c["where"]) for c in a["kept"]} | {(c["effect"], c["where"]) for c in a["alternative"]})
    exact = named == truth or (bool(amb) and truth <= named | set().union(*amb) and named <= truth | set().union(*amb))
    fam_t = {(FAMILY.get(e, e), _place(w, e)) for e, w in truth}
    fam_n = {(FAMILY.get(e, e), _place(w, e)) for e, w in named}
    family = fam_t == fam_n or exact  # an exact answer (incl. an `ambiguous` pair with both) has the family too
    out_ok = all(h.where in unexpl and not any(_place(w, e) == h.where for e, w in named) for h in outside)
    spurious = sorted(unexpl - {h.where for h in outside})  # an unexplained residual where nothing is hidden
    exact = exact and out_ok and not spurious
    family = family and out_ok and not spurious
    return {"exact": bool(exact), "family": bool(family), "outside": bool(outside), "outside_ok": bool(out_ok),
            "spurious_unexplained": spurious,
            "named": sorted(named), "unexplained": sorted(unexpl),
            "hidden": [(h.effect, h.where) for h in case.hidden]}
