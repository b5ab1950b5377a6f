"""The ``stribeck_friction`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, STRIBECK_VS, _col_term, _local, smooth_sign


class Stribeck(EffectType):
    name, param_names = "stribeck_friction", ("f_c", "f_s", "v_s")

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        for j in range(len(ctx.replay.joints)):
            s = smooth_sign(d.dq[:, j])
            for vs in STRIBECK_VS:
                out.append(_local(ctx, self.name, j, [s, s * np.exp(-(d.dq[:, j] / vs) ** 2)], 3, {"v_s": vs}))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"f_c": float(theta[0]), "f_s": float(theta[0] + theta[1]), "v_s": hyper["v_s"]}

    def plausible(self, p, ctx, where):
        return p["f_c"] >= 0 and p["f_s"] > p["f_c"]

    def bounds(self, ctx, cand):
        return np.zeros(2), np.full(2, np.inf)  # f_c >= 0, static hump f_s - f_c >= 0

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.coulomb[j] += p["f_c"]
        hump, vs = p["f_s"] - p["f_c"], p["v_s"]
        corr.extra_terms.append(_col_term(j, len(corr.joints),
                                            lambda d: hump * np.exp(-(d.dq[:, j] / vs) ** 2) * smooth_sign(d.dq[:, j])))
