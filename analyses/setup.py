"""Building a force-controller experiment: the plant, the controller's own model, the operator.

:func:`build` makes the two sides from the same URDFs but separately: the plant's DART world
(:class:`hiro.sim.plant.SimPlant`) and the controller's model (:class:`hiro.control.model.ControlModel`);
they share nothing but the :class:`hiro.interface.Plant` calls. The finger set is the connection
analysis's choice (``hiro connect``, 200 poses, seed 0) unless given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hiro.control.controller import Controller, ControllerConfig, load_control_params
from hiro.control.friction import FrictionCompensation
from hiro.control.model import ControlModel
from hiro.control.qp import check_solver
from hiro.errors import HiroInputError
from hiro.friction_table import load_friction_table
from hiro.params import load_params, value
from hiro.sim.operator import HandParams, Operator, Reference
from hiro.sim.plant import PlantOptions, SimPlant


class NoFingerSetError(HiroInputError):
    """The connection analysis accepts no finger set for the tool."""


@dataclass
class ExperimentResult:
    log: object
    metrics: dict
    split_ns: dict = field(default_factory=dict)
    events: list = field(default_factory=list)


@dataclass
class Setup:
    plant: SimPlant
    model: ControlModel
    controller: Controller
    operator: Operator
    params: dict
    control: dict
    tool: str
    p0: np.ndarray
    R0: np.ndarray

    def sidecar(self, source: str, events: list) -> dict:
        return {"model": f"hiro3+{self.tool}", "fingers": dict(self.plant.asm.assignment), "gravity": [0.0, 0.0, -9.81],
                "source": source, "events": events,
                "controller": {"solver": self.controller.cfg.solver, "arm_qp": self.controller.cfg.use_arm_qp,
                               "K1": self.controller.cfg.finger.K1, "K2": self.controller.cfg.finger.K2,
                               "K3": self.controller.cfg.finger.K3,
                               "friction_comp": None if self.controller.friction is None else str(self.controller.friction.table.path)},
                "notes": "simulated closed loop (hiro.control + hiro.sim); magnet re-attachment is not simulated"}


def hand_params(C: dict) -> HandParams:
    keys = ("mass", "K_arm", "B_arm", "K_grip", "B_grip", "K_rot", "B_rot", "K_pinch", "B_pinch")
    extra = {"fingertip_mass": float(value(C, "operator.fingertip_mass"))} if "operator.fingertip_mass" in C else {}
    return HandParams(**{k: float(value(C, f"operator.{k}")) for k in keys}, **extra)


def smooth_step(t: float, t0: float, t1: float) -> tuple[float, float]:
    """s(t) rising from 0 at t0 to 1 at t1 by a half cosine, and ṡ."""
    if t <= t0:
        return 0.0, 0.0
    if t >= t1:
        return 1.0, 0.0
    w = math.pi / (t1 - t0)
    return 0.5 * (1 - math.cos(w * (t - t0))), 0.5 * w * math.sin(w * (t - t0))


def check_duration(duration: float, max_duration: float) -> None:
    if not (math.isfinite(duration) and duration > 0):
        raise HiroInputError(f"--duration must be > 0 s, got {duration}")
    if duration > max_duration:
        raise HiroInputError(f"--duration {duration:g} s is beyond the maximum of {max_duration:g} s")
    if duration < 1.0:
        raise HiroInputError(f"--duration {duration:g} s is too short: at least 1 s")


def check_environment(K: float, D: float) -> None:
    if not (math.isfinite(K) and K >= 0):
        raise HiroInputError(f"--stiffness must be a finite number >= 0 N/m, got {K}")
    if not (math.isfinite(D) and D >= 0):
        raise HiroInputError(f"--damping must be a finite number >= 0 N s/m, got {D}")


def choose_fingers(tool: str, fingers, params) -> list[str] | dict:
    if fingers not in (None, "auto"):
        return fingers
    from hiro.analyses.connect import analyse

    res = analyse(tool, poses=200, params=params)
    if res.chosen is None:
        raise NoFingerSetError(f"{tool}: the connection analysis accepts no finger set (hiro connect {tool})")
    return dict(res.chosen.assignment)


def build(tool: str, fingers=None, *, seed: int = 0, solver: str = "daqp", arm_qp: bool = True, friction_comp=None,
          plant_options: PlantOptions | None = None, params: dict | None = None, control: dict | None = None) -> Setup:
    check_solver(solver)
    P = params if params is not None else load_params()
    C = control if control is not None else load_control_params()
    fs = choose_fingers(tool, fingers, P)
    opts = plant_options or PlantOptions(seed=seed)
    if plant_options is not None and opts.seed != seed:
        opts.seed = seed
    plant = SimPlant(tool, fs, options=opts, params=P)
    T = plant.grip.getWorldTransform()
    p0, R0 = T.translation().copy(), T.rotation().copy()
    k = plant.k
    th0 = plant.tool_skel.getPositions()[6:].copy() if k else np.zeros(0)
    operator = Operator(hand_params(C), lambda t: Reference(p0, np.zeros(3), R0, th0, np.zeros(k)), p0)
    plant.set_operator(operator)
    model = ControlModel(tool, fs, params=P)
    cfg = ControllerConfig.from_params(P, C, use_arm_qp=arm_qp, solver=solver)
    fc = None
    if friction_comp is not None:
        table = friction_comp if not isinstance(friction_comp, (str,)) and hasattr(friction_comp, "joints") else \
            load_friction_table(friction_comp, set(model.names))
        fc = FrictionCompensation(table, {nm: i for i, nm in enumerate(model.names)}, plant.dt)
    ctl = Controller(model, None, cfg, plant.dt, params=P, friction=fc)
    return Setup(plant, model, ctl, operator, P, C, tool, p0, R0)
