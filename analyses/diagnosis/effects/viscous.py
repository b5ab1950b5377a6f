"""The ``viscous_friction`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _local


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
