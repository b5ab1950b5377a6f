"""The ``friction_asymmetry`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _col_term, _local, smooth_sign


class Asymmetry(EffectType):
    name, param_names = "friction_asymmetry", ("f_pos", "f_neg")

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        for j in range(len(ctx.replay.joints)):
            s = smooth_sign(d.dq[:, j])
            out.append(_local(ctx, self.name, j, [np.maximum(s, 0), np.minimum(s, 0)]))
        return out

    def plausible(self, p, ctx, where):
        a, b = p["f_pos"], p["f_neg"]
        return a > 0 and b > 0 and abs(a - b) > 0.2 * max(a, b)

    def bounds(self, ctx, cand):
        return np.zeros(2), np.full(2, np.inf)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: (
            p["f_pos"] * np.maximum(smooth_sign(d.dq[:, j]), 0) + p["f_neg"] * np.minimum(smooth_sign(d.dq[:, j]), 0))))
