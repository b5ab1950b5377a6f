"""The ``position_dependent_torque`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _col_term, _local


class Spring(EffectType):
    name, param_names = "position_dependent_torque", ("k", "q_0")

    def candidates(self, ctx):
        d = ctx.rows
        n = len(d.t)
        return [_local(ctx, self.name, j, [d.q[:, j], np.ones(n)]) for j in range(len(ctx.replay.joints))]

    def params(self, theta, hyper, ctx, where):
        k = float(theta[0])
        return {"k": k, "q_0": float(-theta[1] / k) if k != 0 else 0.0}

    def plausible(self, p, ctx, where):
        # either sign: a spring or an elastic preload stiffens (k > 0), a gas spring past its
        # dead point, a counterweight or a cable over a cam can soften (k < 0)
        return p["k"] != 0

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: p["k"] * (d.q[:, j] - p["q_0"])))
