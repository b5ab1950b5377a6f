"""The ``position_dependent_friction`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _col_term, _local, smooth_sign


class PositionFriction(EffectType):
    name, param_names = "position_dependent_friction", ("f_0", "f_1", "f_2", "q_mean")

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        for j in range(len(ctx.replay.joints)):
            s = smooth_sign(d.dq[:, j])
            qm = float(np.mean(d.q[:, j]))
            dqp = d.q[:, j] - qm
            out.append(_local(ctx, self.name, j, [s, s * dqp, s * dqp ** 2], 3, {"q_mean": qm}))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"f_0": float(theta[0]), "f_1": float(theta[1]), "f_2": float(theta[2]), "q_mean": hyper["q_mean"]}

    def plausible(self, p, ctx, where):
        j = ctx.index[where]
        q = ctx.rows.q[:, j] - p["q_mean"]
        f = p["f_0"] + p["f_1"] * q + p["f_2"] * q ** 2
        return bool(np.all(f > -0.1 * abs(p["f_0"]))) and p["f_0"] > 0

    def bounds(self, ctx, cand):
        return np.array([0.0, -np.inf, -np.inf]), np.full(3, np.inf)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: (
            p["f_0"] + p["f_1"] * (d.q[:, j] - p["q_mean"]) + p["f_2"] * (d.q[:, j] - p["q_mean"]) ** 2)
            * smooth_sign(d.dq[:, j])))
