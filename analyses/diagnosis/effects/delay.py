"""The ``time_delay`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model).

A delay is either one joint's (``where`` = the joint) or common to every actuated joint
(``where`` = :data:`ALL`: the actuator bus, the logger's clock against the encoders'): one
parameter ``d`` for all, regressor ``τ̇_j`` on every joint ``j`` that carries a torque. The
selection prefers it to per-joint delays when they are compatible (one parameter instead of
several, the same fit), and a per-joint delay can still be named beside it (a joint that is
later than the rest).
"""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import Candidate, EffectType, MAX_DELAY, _local

#: ``where`` of a delay common to every actuated joint.
ALL = "all"


class TimeDelay(EffectType):
    name, param_names = "time_delay", ("d",)
    range_limits = (True, True)

    def candidates(self, ctx):
        d = ctx.rows
        acting = [j for j in range(len(ctx.replay.joints)) if np.any(d.tau[:, j] != 0)]
        out = [_local(ctx, self.name, j, [d.dtau[:, j]]) for j in acting]
        if len(acting) >= 2:
            cols = np.asarray(acting)
            out.append(Candidate(self.name, ALL, cols, d.dtau[:, cols][:, :, None], 1, {}))
        return out

    def plausible(self, p, ctx, where):
        return p["d"] != 0 and abs(p["d"]) <= MAX_DELAY  # a delay (d > 0) or a lead (d < 0)

    def bounds(self, ctx, cand):
        return np.full(1, -MAX_DELAY), np.full(1, MAX_DELAY)  # a delay or a lead

    def apply(self, corr, where, p, data):
        if where == ALL:
            corr.tau_delay[:] += p["d"]  # a joint without torque has τ̇ = 0: no change there
        else:
            corr.tau_delay[corr.index(where)] += p["d"]
