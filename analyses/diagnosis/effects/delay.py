"""The ``time_delay`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, MAX_DELAY, _local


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
