"""``hiro bench control``: the force controller's tick on this machine (a benchmark, never a test).

The knife held by the connection analysis's fingers, the operator pressing it into the surface
(the knife-press set-up), ``--ticks`` closed-loop periods per QP solver, interleaved in one run.
Per tick the controller's computation is split into the model reads (joint state into the model,
closed-chain FK, D_tool, Jacobians, gravity, sensor forces), the distribution QP, the arm QP
(PI, its analytic gradient, the QP) and the rest (eq. 25, eq. 26, limits, bookkeeping); the
plant's period (its ``read()``: joint state and sensor model, and its ``apply()``: operator, DART world
step, magnets) is timed apart as the step. JSON keys: ``tick_us``
{median, p99} (controller only, the default solver, wall clock), ``tick_cpu_us`` (the same in
process CPU time: what the tick costs when the shared machine preempts it), ``split_us`` {part: {median, p99}},
``step_us`` {median, p99}, ``realtime_factor`` (Δt / (median tick + median step)); the arm QP
runs every 10th tick (``arm.qp_every``), so its split median is ~0 and its p99 is its cost;
``distribution_solver_share``: the share of ticks on which the distribution called its solver (it
does only when the closed-form equality-constrained minimiser violates a limit,
:mod:`hiro.control.distribution`); ``solvers`` {name: {median, p99, distribution_median,
arm_qp_median, distribution_solver_share, solver_every_tick}}, the last the same run with that
shortcut off (the solver on every tick: the solvers' own cost). With the optional extra ``bench`` (``pin-pink``)
installed, Pink's ``solve_ik`` on the same URDF (five fingertip frame tasks + posture, and with three
manipulability tasks on the held seats) is timed too, with its ratio to our tick;
otherwise it is skipped with a message. The machine is shared: figures vary between runs.
"""

from __future__ import annotations

import time

import numpy as np

DESCRIPTION = "controller tick split (model, distribution QP, arm QP, rest), physics step, real-time factor, per QP solver"


def add_arguments(parser) -> None:
    parser.add_argument("--ticks", type=int, default=1500, help="timed ticks per solver (default 1500)")
    parser.add_argument("--warmup", type=int, default=200, help="untimed ticks first (default 200)")
    parser.add_argument("--solvers", default="daqp,osqp,quadprog,proxqp", help="comma list (default all four)")


def _stats(x) -> dict:
    x = np.asarray(x, float)
    return {"median": float(np.median(x)), "p99": float(np.percentile(x, 99))}


def _time_solver(solver: str, ticks: int, warmup: int, shortcut: bool = True) -> dict:
    from hiro.analyses.knife_press import knife_reference
    from hiro.analyses.setup import build
    from hiro.params import value
    from hiro.sim.environment import PenaltySurface

    e = build("knife", None, solver=solver)
    m = e.model
    link, off = m.spec.working_point
    tip0 = m.point_world(link, off)
    e.controller.scene = PenaltySurface(tip0 - np.array([0, 0, 0.002]), float(value(e.control, "knife_press.stiffness")),
                                        float(value(e.control, "knife_press.damping")), link=link, offset=off)
    T = (ticks + warmup) * e.plant.dt
    e.operator.reference = knife_reference(e.p0, e.R0, T, 0.012, 0.01)
    dist = e.controller.distribution
    dist.shortcut = shortcut
    tick, step, cpu = [], [], []
    split = {k: [] for k in ("model", "distribution", "arm_qp", "rest")}
    for k in range(ticks + warmup):
        tr = time.perf_counter_ns()
        r = e.plant.read()
        c0 = time.process_time_ns()
        t0 = time.perf_counter_ns()
        cmd = e.controller.tick(r)
        t1 = time.perf_counter_ns()
        c1 = time.process_time_ns()
        e.plant.apply(cmd)
        t2 = time.perf_counter_ns()
        if k == warmup - 1:
            calls0, solver0 = dist.calls, dist.solver_calls
        if k >= warmup:
            tick.append((t1 - t0) / 1e3)
            cpu.append((c1 - c0) / 1e3)
            step.append(((t2 - t1) + (t0 - tr)) / 1e3)     # the plant's period: its read and its step
            for key, v in e.controller.rec.split_ns.items():
                split[key].append(v / 1e3)
    share = (dist.solver_calls - solver0) / max(1, dist.calls - calls0)
    return {"tick": tick, "step": step, "split": split, "dt": e.plant.dt, "cpu": cpu, "solver_share": share}


def _pink(ticks: int) -> dict | str:
    try:
        import pink  # noqa: F401
        import pinocchio as pin
    except ImportError:
        return "skipped: the optional extra 'bench' (pin-pink) is not installed (pip install 'hiro[bench]')"
    from pink import Configuration, solve_ik
    from pink.tasks import FrameTask, PostureTask

    from hiro.robot import FINGERS, hiro_urdf_path

    model = pin.buildModelFromUrdf(str(hiro_urdf_path()))
    data = model.createData()
    q = pin.neutral(model)
    cfg = Configuration(model, data, q)
    tasks = [FrameTask(f"{f}_seat", position_cost=1.0, orientation_cost=0.0) for f in FINGERS]
    for t in tasks:
        t.set_target_from_configuration(cfg)
    post = PostureTask(cost=1e-3)
    post.set_target(q)
    from pink.tasks import ManipulabilityTask

    manip = [ManipulabilityTask(f"{f}_seat", model, cost=1e-3, mask="position") for f in FINGERS[:3]]
    res = {}
    for name, tl in (("frame_tasks", tasks + [post]), ("with_3_manipulability_tasks", tasks + [post] + manip)):
        out = []
        for _ in range(ticks):
            t0 = time.perf_counter_ns()
            solve_ik(cfg, tl, 1e-3, solver="daqp")
            out.append((time.perf_counter_ns() - t0) / 1e3)
        res[name] = _stats(out)
    return res


def run(args) -> dict:
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()]
    from hiro.control.qp import check_solver, solver_available

    from hiro.control.qp import SOLVERS
    from hiro.errors import HiroInputError

    for s in solvers:
        if s not in SOLVERS:
            raise HiroInputError(f"--solvers: unknown QP solver {s!r}; use a comma list of {', '.join(SOLVERS)}")
    res, every = {}, {}
    for s in solvers:
        check_solver(s)
        if solver_available(s):
            res[s] = _time_solver(s, args.ticks, args.warmup)
            # the same run with the distribution's shortcut off: its solver on every tick
            every[s] = _time_solver(s, args.ticks, args.warmup, shortcut=False)
    main = "daqp" if "daqp" in res else next(iter(res))
    r = res[main]
    tick, step = _stats(r["tick"]), _stats(r["step"])
    out = {"solver": main, "ticks": args.ticks,
           "tick_us": tick, "tick_cpu_us": _stats(r["cpu"]), "split_us": {k: _stats(v) for k, v in r["split"].items()}, "step_us": step,
           "realtime_factor": r["dt"] * 1e6 / (tick["median"] + step["median"]),
           "distribution_solver_share": r["solver_share"],
           "solvers": {s: dict(_stats(v["tick"]), distribution_median=float(np.median(v["split"]["distribution"])),
                               arm_qp_median=float(np.median(v["split"]["arm_qp"])),
                               distribution_solver_share=v["solver_share"],
                               solver_every_tick=dict(_stats(every[s]["tick"]),
                                                      distribution_median=float(np.median(every[s]["split"]["distribution"]))))
                       for s, v in res.items()},
           "targets": {"tick_median_us": 150, "tick_p99_us": 400, "realtime_factor": 3}}
    pk = _pink(min(args.ticks, 500))
    out["pink_solve_ik_us"] = pk
    if isinstance(pk, dict):
        out["pink_ratio_to_tick"] = {k: v["median"] / tick["median"] for k, v in pk.items()}
    return out
