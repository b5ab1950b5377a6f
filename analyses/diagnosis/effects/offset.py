"""The ``torque_offset`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _col_term, _local


class Offset(EffectType):
    name, param_names = "torque_offset", ("tau_0",)

    def candidates(self, ctx):
        n = len(ctx.rows.t)
        return [_local(ctx, self.name, j, [np.ones(n)]) for j in range(len(ctx.replay.joints))]

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: np.full(len(d.t), p["tau_0"])))
