"""Benchmark of what a 1 kHz controller reads from the model each tick.

One tick = one ``World.step()`` of the assembled knife set-up (3 ball constraints), then the reads:
the 21×21 mass matrix, Coriolis + gravity, the five seats' linear Jacobians (3×21), the five
fingertip Jacobians (6×21), the hand base's Jacobian for the arm (6×21) and the five sensor forces.
Prints medians in microseconds.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

DESCRIPTION = "model reads per 1 kHz tick (Jacobians, mass matrix, sensor forces) and the step time, in us"


def add_arguments(p) -> None:
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--tool", default="knife")


def run(args) -> dict:
    from hiro.assembly import assemble
    from hiro.kinematics import WORLD
    from hiro.robot import FINGERS

    asm = assemble(args.tool)
    sk, hand = asm.robot, asm.hand
    seats = [hand.seat[f] for f in FINGERS]
    tips = [hand.tip[f] for f in FINGERS]
    base = hand.base
    step_t, read_t = [], []
    for _ in range(args.ticks):
        t0 = time.perf_counter()
        asm.world.step()
        t1 = time.perf_counter()
        M = sk.getMassMatrix()
        h = sk.getCoriolisAndGravityForces()
        Js = [sk.getLinearJacobian(b, WORLD) for b in seats]
        Jt = [sk.getJacobian(b, WORLD) for b in tips]
        Ja = sk.getJacobian(base, WORLD)
        F = [np.asarray(b.getBodyForce())[3:6] for b in seats]
        t2 = time.perf_counter()
        step_t.append(t1 - t0)
        read_t.append(t2 - t1)
    assert M.shape == (21, 21) and len(Js) == len(Jt) == 5 and Ja.shape == (6, 21) and len(F) == 5 and h.shape == (21,)
    us = 1e6
    return {"tool": args.tool, "ticks": args.ticks,
            "reads_median_us": statistics.median(read_t) * us,
            "reads_p99_us": float(np.percentile(read_t, 99)) * us,
            "step_median_us": statistics.median(step_t) * us,
            "step_p99_us": float(np.percentile(step_t, 99)) * us,
            "tick_budget_us": 1000.0}
