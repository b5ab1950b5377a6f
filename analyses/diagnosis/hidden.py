"""Hidden-effect generator: measured-looking logs with one or two effects the diagnosis must find.

:func:`draw` picks, from a seed only, a set-up (HIRO III alone, HIRO III holding the knife, or the
one-joint pendulum of ``params/bam_xl330_pendulum.urdf``), one or two effects, where they act and
how large they are; :func:`make_log` simulates the identification experiment
(:mod:`hiro.simulate`) on the *changed* device and adds noise. The diagnosis is never told what
was drawn; :func:`score` compares its answer with the truth.

Where an effect lives:

* in the plant, simulated by DART: ``coulomb_friction`` (DART joint Coulomb friction),
  ``viscous_friction`` (joint damping), ``armature`` (:func:`hiro.model.set_armature`),
  ``mass_error`` (link mass and inertia scaled), ``torque_offset`` and
  ``position_dependent_torque`` (an unlogged joint torque ``−τ_0`` or ``−k (q − q_0)``);
* in the measurement, applied to the clean log: ``encoder_offset`` (``q + δ``), ``time_delay``
  (the logged torque is applied ``d`` later: ``τ_log(t) = τ(t + d)``), ``sensor_bias``
  (``F + b``), ``sensor_scale`` (``g F``, knife only: it needs contact forces).

**How large** (observability): an effect's size is drawn so that its own signature on its own
joint's torque is ``SNR ~ U(4, 10)`` times that joint's torque noise, measured on the clean run
(the signature of a unit effect is computed with DART on the clean motion). A draw whose unit
signature is too weak for the size cap (e.g. an encoder offset on a joint about the vertical,
which gravity does not see), or a mass error whose signature is that of an armature (a link on
its joint's axis), is redrawn: effects the data cannot show are not asked for. Two effects are
never a force-sensor effect and a joint effect on the same finger: a held finger hardly moves,
so its sensor bias and offsets on its own joints are the same torques.

Noise (white, Gaussian): torque 0.02 N·m on arm joints, 5e-4 N·m on finger joints, 2e-3 N·m on
the pendulum; position 2e-5 rad; force 5e-3 N.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hiro.logfile import Log
from hiro.simulate import Plant, simulate_excitation, simulate_model_excitation

SETUPS = ("hiro3", "hiro3+knife", "pendulum")
PLANT_EFFECTS = ("coulomb_friction", "viscous_friction", "armature", "mass_error", "torque_offset",
                 "position_dependent_torque")
MEASUREMENT_EFFECTS = ("encoder_offset", "time_delay", "sensor_bias", "sensor_scale")
SNR_RANGE = (4.0, 10.0)
#: Pendulum excitation amplitude [rad]: large enough that sin(q) is not q (else a mass error
#: and a spring + rotor inertia look alike)
PENDULUM_AMPLITUDE = 1.2
NOISE = {"arm": 0.02, "finger": 5e-4, "pendulum": 2e-3, "q": 2e-5, "f": 5e-3}
CAPS = {"mass_error": 0.6, "encoder_offset": 0.1, "time_delay": 0.03, "sensor_bias": 1.0, "sensor_scale": 0.5}


@dataclass
class Hidden:
    """One drawn effect: JSON name, place (joint, link or sensor), parameters."""

    effect: str
    where: str
    params: dict


@dataclass
class Case:
    seed: int
    setup: str
    hidden: list[Hidden]
    duration: float
    log: Log | None = None
    info: dict = field(default_factory=dict)


def tau_noise(joint: str, setup: str) -> float:
    if setup == "pendulum":
        return NOISE["pendulum"]
    return NOISE["arm"] if joint.startswith("arm") else NOISE["finger"]


def _clean(setup: str, duration: float, seed: int, plant: Plant | None = None) -> Log:
    if setup == "pendulum":
        from hiro.params import params_dir

        return simulate_model_excitation(params_dir() / "bam_xl330_pendulum.urdf", duration, seed,
                                         model_name="bam-xl330", amplitude=PENDULUM_AMPLITUDE, plant=plant)
    return simulate_excitation(duration, seed, "knife" if setup == "hiro3+knife" else None, plant=plant)


def _skeleton(setup: str):
    from hiro.model import load_skeleton
    from hiro.params import params_dir
    from hiro.robot import hiro_urdf_path

    return load_skeleton(params_dir() / "bam_xl330_pendulum.urdf" if setup == "pendulum" else hiro_urdf_path())


def _unit_signature(setup: str, log: Log, effect: str, where: str, rows: np.ndarray) -> np.ndarray:
    """Signature of a unit effect on every joint torque (n_rows, n_dof) [N·m per unit], via DART."""
    from hiro.analyses.diagnosis.effects import scale_body
    from hiro.model import get_armature, set_armature

    sk = _skeleton(setup)
    names = [sk.getDof(i).getName() for i in range(sk.getNumDofs())]
    Q = np.column_stack([log.q[n] for n in names])[rows]
    V = np.column_stack([log.dq[n] for n in names])[rows]
    dt = log.t[1] - log.t[0]
    Vall = np.column_stack([log.dq[n] for n in names])
    A = np.gradient(Vall, dt, axis=0)[rows]

    def tau(q=None, m=None):
        out = np.empty_like(Q)
        for k in range(len(rows)):
            sk.setPositions(Q[k] if q is None else q[k]); sk.setVelocities(V[k])
            out[k] = np.asarray(sk.getMassMatrix()) @ A[k] + np.asarray(sk.getCoriolisAndGravityForces())
        return out

    base = tau()
    if effect == "mass_error":
        body = sk.getBodyNode(where)
        scale_body(body, 2.0)
        return tau() - base
    if effect == "armature":
        set_armature(sk, where, get_armature(sk, where) + 1.0)
        return tau() - base
    if effect == "encoder_offset":
        j = names.index(where)
        q = Q.copy(); q[:, j] += 1e-3
        return (tau(q=q) - base) / 1e-3
    raise ValueError(effect)


def _jt_force(setup: str, log: Log, sensor: str, rows: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Joint torques (n_rows, n_dof) of a sensor-frame force ``F`` (n_rows, 3) at the sensor's seat."""
    sk = _skeleton(setup)
    names = [sk.getDof(i).getName() for i in range(sk.getNumDofs())]
    Q = np.column_stack([log.q[n] for n in names])[rows]
    seat = sk.getBodyNode(sensor.replace("_sensor", "_seat"))
    sens = sk.getBodyNode(sensor)
    out = np.empty((len(rows), len(names)))
    for k in range(len(rows)):
        sk.setPositions(Q[k])
        J = np.asarray(sk.getLinearJacobian(seat))
        R = np.asarray(sens.getWorldTransform().rotation())
        out[k] = J.T @ (R @ F[k])
    return out


def _places(setup: str, effect: str, joints: list[str], sensors_held: list[str]) -> list[str]:
    if effect in ("sensor_bias",):
        return [f"{f}_sensor" for f in ("thumb", "index", "middle", "ring", "little")] if setup != "pendulum" else []
    if effect == "sensor_scale":
        return list(sensors_held)
    if effect == "mass_error":
        return ["pendulum"] if setup == "pendulum" else [j.replace("_j", "_l") for j in joints]
    return list(joints)


def draw(seed: int, *, duration: float = 6.0, setups=SETUPS, n_effects: int | None = None,
         clean: bool = False) -> Case:
    """Draw a case from ``seed`` (set-up, effects, places, sizes) and make its log (see module doc)."""
    rng = np.random.default_rng(10_000 + seed)
    setup = setups[int(rng.integers(len(setups)))]
    base = _clean(setup, duration, seed)
    case = Case(seed, setup, [], duration)
    if not clean:
        k = n_effects if n_effects is not None else (2 if rng.uniform() < 0.3 else 1)
        case.hidden = _draw_effects(rng, setup, base, k)
    case.log = make_log(case, base, rng)
    return case


def _draw_effects(rng, setup: str, base: Log, k: int) -> list[Hidden]:
    joints = base.joints
    held = [f"{f}_sensor" for f in base.sidecar.get("fingers", {})]
    effects = list(PLANT_EFFECTS) + ["encoder_offset", "time_delay"]
    if setup != "pendulum":
        effects.append("sensor_bias")
    if held:
        effects.append("sensor_scale")
    n = base.n
    rows = np.linspace(int(0.1 * n), n - 2, 300).astype(int)
    out: list[Hidden] = []
    for _ in range(200):
        if len(out) == k:
            break
        eff = effects[int(rng.integers(len(effects)))]
        places = _places(setup, eff, joints, held)
        if not places:
            continue
        where = places[int(rng.integers(len(places)))]
        if any(h.where == where or (h.effect == eff and eff.startswith("sensor")) for h in out):
            continue
        if eff in ("sensor_bias", "sensor_scale") and any(h.effect.startswith("sensor") for h in out):
            continue
        if any(_same_finger(h.where, where) and (h.effect.startswith("sensor") != eff.startswith("sensor"))
               for h in out):
            continue  # a sensor effect and a joint effect on the same finger: not separable (see module doc)
        h = _size(rng, setup, base, eff, where, rows)
        if h is not None:
            out.append(h)
    return out


def _same_finger(a: str, b: str) -> bool:
    fa, fb = a.split("_")[0], b.split("_")[0]
    return fa == fb and fa not in ("arm", "servo", "pendulum")


def _size(rng, setup: str, log: Log, eff: str, where: str, rows: np.ndarray) -> Hidden | None:
    """Parameters for ``eff`` at ``where`` with the drawn SNR on its own joint, or None (unobservable)."""
    snr = float(rng.uniform(*SNR_RANGE))
    sign = float(rng.choice([-1.0, 1.0]))
    joint = where
    if eff == "mass_error":
        joint = where.replace("_l", "_j") if setup != "pendulum" else "servo"
    if eff.startswith("sensor"):
        joint = None
    if joint is not None:
        sigma = tau_noise(joint, setup)
        q, dq = log.q[joint], log.dq[joint]
    if eff == "coulomb_friction":
        return Hidden(eff, where, {"f_c": snr * sigma})
    if eff == "viscous_friction":
        return Hidden(eff, where, {"c": snr * sigma / np.sqrt(np.mean(dq ** 2))})
    if eff == "torque_offset":
        return Hidden(eff, where, {"tau_0": sign * snr * sigma})
    if eff == "position_dependent_torque":
        k = snr * sigma / np.std(q)
        return Hidden(eff, where, {"k": k, "q_0": float(np.mean(q) + rng.uniform(-0.5, 0.5) * np.std(q))})
    if eff == "time_delay":
        dtau = np.gradient(log.tau[joint], log.t)
        d = snr * sigma / np.sqrt(np.mean(dtau ** 2))
        dt = log.t[1] - log.t[0]
        m = max(3, int(round(d / dt)))
        return None if m * dt > CAPS["time_delay"] else Hidden(eff, where, {"d": m * dt})
    if eff in ("armature", "mass_error", "encoder_offset"):
        sig = _unit_signature(setup, log, eff, where, rows)
        names = log.joints
        own = float(np.sqrt(np.mean(sig[:, names.index(joint)] ** 2)))
        if own <= 0:
            return None
        size = snr * sigma / own
        if eff == "armature":
            return Hidden(eff, where, {"I_a": size})
        if size > CAPS[eff]:
            return None
        if eff == "mass_error":
            # a link on its joint's axis only adds inertia about it: that is an armature, not
            # something a log can call a mass error
            arm = _unit_signature(setup, log, "armature", joint, rows)
            if abs(np.corrcoef(sig.ravel(), arm.ravel())[0, 1]) > 0.999:
                return None
            return Hidden(eff, where, {"scale": 1.0 + sign * size})
        return Hidden(eff, where, {"delta": sign * size})
    if eff == "sensor_bias":
        u = rng.normal(size=3); u /= np.linalg.norm(u)
        finger = where.replace("_sensor", "")
        tq = _jt_force(setup, log, where, rows, np.tile(u, (len(rows), 1)))
        own = max(float(np.sqrt(np.mean(tq[:, log.joints.index(f"{finger}_j{i}")] ** 2)))
                  / tau_noise(f"{finger}_j{i}", setup) for i in (1, 2, 3))
        size = snr / own if own > 0 else np.inf
        return None if size > CAPS[eff] else Hidden(eff, where, {"b": (size * u).tolist()})
    if eff == "sensor_scale":
        finger = where.replace("_sensor", "")
        tq = _jt_force(setup, log, where, rows, log.f[where][rows])
        own = max(float(np.sqrt(np.mean(tq[:, log.joints.index(f"{finger}_j{i}")] ** 2)))
                  / tau_noise(f"{finger}_j{i}", setup) for i in (1, 2, 3))
        g = snr / own if own > 0 else np.inf
        return None if g > CAPS[eff] else Hidden(eff, where, {"scale": 1.0 + sign * g})
    raise ValueError(eff)


def plant_for(hidden: list[Hidden], joints: list[str]) -> Plant | None:
    """The DART plant changes of the plant-side effects (:class:`hiro.simulate.Plant`)."""
    from hiro.analyses.diagnosis.effects import scale_body
    from hiro.model import get_armature, set_armature

    mods, extras = [], []
    for h in hidden:
        p = h.params
        if h.effect == "coulomb_friction":
            mods.append(lambda sk, h=h: sk.getDof(h.where).setCoulombFriction(h.params["f_c"]))
        elif h.effect == "viscous_friction":
            mods.append(lambda sk, h=h: sk.getDof(h.where).setDampingCoefficient(
                sk.getDof(h.where).getDampingCoefficient() + h.params["c"]))
        elif h.effect == "armature":
            mods.append(lambda sk, h=h: set_armature(sk, h.where, get_armature(sk, h.where) + h.params["I_a"]))
        elif h.effect == "mass_error":
            mods.append(lambda sk, h=h: scale_body(sk.getBodyNode(h.where), h.params["scale"]))
        elif h.effect == "torque_offset":
            j = joints.index(h.where)
            extras.append(lambda q, dq, j=j, p=p: _e(len(joints), j, -p["tau_0"]))
        elif h.effect == "position_dependent_torque":
            j = joints.index(h.where)
            extras.append(lambda q, dq, j=j, p=p: _e(len(joints), j, -p["k"] * (q[j] - p["q_0"])))
    if not mods and not extras:
        return None
    return Plant(modify=(lambda sk: [m(sk) for m in mods]) if mods else None,
                 extra_torque=(lambda q, dq: sum(e(q, dq) for e in extras)) if extras else None)


def _e(n, j, v):
    out = np.zeros(n)
    out[j] = v
    return out


def make_log(case: Case, base: Log, rng) -> Log:
    """Simulate the changed plant, apply the measurement effects, add noise."""
    plant = plant_for(case.hidden, base.joints)
    log = base if plant is None else _clean(case.setup, case.duration, case.seed, plant)
    for h in case.hidden:
        if h.effect == "encoder_offset":
            log.q[h.where] = log.q[h.where] + h.params["delta"]
        elif h.effect == "time_delay":
            m = int(round(h.params["d"] / (log.t[1] - log.t[0])))
            tau = log.tau[h.where]
            log.tau[h.where] = np.concatenate([tau[m:], np.full(m, tau[-1])])
        elif h.effect == "sensor_bias":
            log.f[h.where] = log.f[h.where] + np.asarray(h.params["b"])
        elif h.effect == "sensor_scale":
            log.f[h.where] = log.f[h.where] * h.params["scale"]
    if any(h.effect == "time_delay" for h in case.hidden):  # the last rows have no delayed torque
        m = max(int(round(h.params["d"] / (log.t[1] - log.t[0]))) for h in case.hidden if h.effect == "time_delay")
        log = log.segment(log.t[0], log.t[-1 - m])
    for j in log.joints:
        log.q[j] = log.q[j] + rng.normal(0, NOISE["q"], log.n)
        log.dq[j] = log.dq[j] + rng.normal(0, NOISE["q"] * 50, log.n)
        log.tau[j] = log.tau[j] + rng.normal(0, tau_noise(j, case.setup), log.n)
    for s in log.f:
        log.f[s] = log.f[s] + rng.normal(0, NOISE["f"], log.f[s].shape)
    log.sidecar["source"] = "hidden-effect generator (hiro.analyses.diagnosis.hidden), truth withheld"
    return log


def score(case: Case, named: set[tuple[str, str]]) -> dict:
    """``hit``: every hidden (effect, where) named and nothing else; ``found``: every hidden named;
    ``extra``: named but not hidden."""
    truth = {(h.effect, h.where) for h in case.hidden}
    return {"hit": named == truth, "found": truth <= named, "extra": sorted(named - truth),
            "missed": sorted(truth - named)}
