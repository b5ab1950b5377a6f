"""Free swings of a servo pendulum with a two-mass transmission, re-simulated by DART (the plant of
the dynamic backlash and compliance tests; issue 9 item 5).

The plant is not the diagnosis model: the BAM XL330 pendulum (``params/bam_xl330_pendulum.urdf``,
mass and inertia perturbed by up to ±0.2 %, arm length by ±0.1 %) with an **extra body and joint**:
``base → rotor`` (revolute ``rotor``, the gearbox and motor inertia ``J`` [kg·m²], with the Coulomb
friction ``f_c`` [N·m] and viscous damping ``c`` [N·m·s/rad] of the gearbox, DART joint friction)
``→ link`` (the URDF's revolute ``servo``, now relative to the rotor: the transmission's deflection
``φ``). The transmission is

* rigid (no effect): ``φ`` stays 0 (the rotor's inertia is an armature on ``servo`` instead);
* ``transmission_compliance``: a DART joint spring ``k`` [N·m/rad] on ``φ`` (implicit in DART),
  damped at :data:`PLANT_ZETA` of critical;
* ``backlash``: a dead zone of width ``b`` [rad]: torque ``−k_c dz(φ, b/2) − c_c φ̇`` in contact,
  nothing inside the gap (``k_c`` = :data:`PLANT_CONTACT` — not the replay's contact stiffness).

Optionally (``friction_q2`` = a) the gearbox friction grows with the angle, ``f_c (1 + a q²)``: the
constant part is DART's joint friction, the rest an explicit torque ``−a f_c q² tanh(q̇/ε)``
(ε = :data:`PLANT_EPS_V`) applied at every plant step (a rigid transmission only).

The encoder reads the link, ``q = θ + φ`` (the output shaft, as on the XL330), quantised to
4096 counts per turn; the motor is off (``τ = 0``: a passive log). DART steps at
:data:`PLANT_DT` (the log is written at 200 Hz). Released at rest from 0.6-1.0 rad.
"""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.hidden import Case, Hidden

PLANT_DT = 2.5e-4
RATE = 200.0
#: Gear contact stiffness [N·m/rad] and damping ratio of the plant's backlash.
PLANT_CONTACT = 1000.0
PLANT_ZETA = 0.02
COUNTS = 4096
#: Velocity scale [rad/s] of the smooth sign of the plant's position-dependent friction.
PLANT_EPS_V = 2e-3
#: Drawn ranges: rotor inertia, Coulomb friction, viscous damping, compliance, backlash.
RANGES = {"J": (1.5e-3, 2.2e-3), "f_c": (0.006, 0.014), "c": (0.002, 0.006), "k": (0.4, 1.5), "b": (0.03, 0.08)}


def _skeleton(rng, J: float, f_c: float, c: float, two_mass: bool):
    import dartpy as dart

    from hiro.analyses.diagnosis.effects import scale_body
    from hiro.model import load_skeleton, set_armature
    from hiro.params import params_dir

    sk = load_skeleton(params_dir() / "bam_xl330_pendulum.urdf")
    pend = sk.getBodyNode("pendulum")
    scale_body(pend, 1 + 0.002 * float(rng.uniform(-1, 1)))
    I = pend.getInertia()
    com = np.asarray(I.getLocalCOM()) * (1 + 0.001 * float(rng.uniform(-1, 1)))
    pend.setInertia(type(I)(I.getMass(), com, np.asarray(I.getMoment())))
    if not two_mass:
        set_armature(sk, "servo", J)
        dof = sk.getDof("servo")
        dof.setCoulombFriction(f_c)
        dof.setDampingCoefficient(c)
        return sk
    jp = dart.dynamics.RevoluteJointProperties()
    jp.mName = "rotor"
    jp.mAxis = np.array([0.0, 1.0, 0.0])
    bp = dart.dynamics.BodyNodeProperties(dart.dynamics.BodyNodeAspectProperties("rotor_body"))
    _, rotor = sk.getBodyNode("base").createRevoluteJointAndBodyNodePair(jp, bp)
    rotor.setInertia(dart.dynamics.Inertia(1e-6, np.zeros(3), np.diag([1e-3 * J, J, 1e-3 * J])))
    pend.moveTo(rotor)
    dof = sk.getDof("rotor")
    dof.setCoulombFriction(f_c)
    dof.setDampingCoefficient(c)
    return sk


def draw_swing(seed: int, effect: str | None = None, *, duration: float = 4.0, fix: dict | None = None,
               friction_q2: float = 0.0) -> Case:
    """A passive free swing (module docstring) with ``effect`` (``None``, ``"transmission_compliance"``
    or ``"backlash"``) drawn from ``seed`` (``fix``: values that replace drawn ones, keys of
    :data:`RANGES`; ``friction_q2`` [1/rad²]: the friction's growth with the angle, rigid only); the
    case's ``hidden`` lists every plant effect (armature, Coulomb or position-dependent friction,
    viscous and the transmission's), its ``log`` is what the encoder saw."""
    import dartpy as dart

    from hiro.logfile import Log

    rng = np.random.default_rng(77_000 + seed)
    p = {k: float(rng.uniform(*v)) for k, v in RANGES.items()}
    p.update(fix or {})
    two = effect is not None
    if friction_q2 and two:
        raise ValueError("draw_swing: friction_q2 is for a rigid transmission (effect None)")
    sk = _skeleton(rng, p["J"], p["f_c"], p["c"], two)
    world = dart.simulation.World()
    world.setTimeStep(PLANT_DT)
    world.setGravity(np.array([0.0, 0.0, -9.81]))
    world.addSkeleton(sk)
    q0 = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.6, 1.0))
    if two:
        sk.setPositions([q0, 0.0])
        if effect == "transmission_compliance":
            dof = sk.getDof("servo")
            dof.setSpringStiffness(p["k"])
            dof.setDampingCoefficient(2 * PLANT_ZETA * np.sqrt(p["k"] * p["J"]))
    else:
        sk.setPositions([q0])
    sub = int(round(1.0 / (RATE * PLANT_DT)))
    n = int(round(duration * RATE))
    q = np.empty(n)
    c_c = 2 * PLANT_ZETA * np.sqrt(PLANT_CONTACT * p["J"])
    for i in range(n):
        x = np.asarray(sk.getPositions())
        q[i] = x.sum() if two else x[0]
        for _ in range(sub):
            if effect == "backlash":
                phi, dphi = sk.getPositions()[1], sk.getVelocities()[1]
                h = 0.5 * p["b"]
                f = 0.0 if abs(phi) <= h else -PLANT_CONTACT * (phi - np.copysign(h, phi)) - c_c * dphi
                sk.setForces([0.0, f])
            elif friction_q2:
                qq, vv = sk.getPositions()[0], sk.getVelocities()[0]
                sk.setForces([-friction_q2 * p["f_c"] * qq * qq * np.tanh(vv / PLANT_EPS_V)])
            world.step()
    res = 2 * np.pi / COUNTS
    q = np.round(q / res) * res
    t = np.arange(n) / RATE
    log = Log(t=t, q={"servo": q}, dq={"servo": np.gradient(q, t)}, tau={"servo": np.zeros(n)}, qd={},
              sidecar={"model": "bam-xl330", "source": "hiro.analyses.diagnosis.swing (truth withheld)"})
    friction = (Hidden("position_dependent_friction", "servo", {"f_0": p["f_c"], "f_1": 0.0,
                                                              "f_2": friction_q2 * p["f_c"], "q_mean": 0.0})
                if friction_q2 else Hidden("coulomb_friction", "servo", {"f_c": p["f_c"]}))
    hidden = [Hidden("armature", "servo", {"I_a": p["J"]}), friction, Hidden("viscous_friction", "servo", {"c": p["c"]})]
    if effect == "transmission_compliance":
        hidden.append(Hidden(effect, "servo", {"k": p["k"]}))
    elif effect == "backlash":
        hidden.append(Hidden(effect, "servo", {"b": p["b"]}))
    case = Case(seed, "pendulum", hidden, duration)
    case.log = log
    return case
