"""The ``coulomb_friction`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model).

The regressor is ``g * s(q̇)``: the flip of sign at a reversal as the inverse-dynamics residual sees
it through the acceleration filter (:func:`hiro.analyses.diagnosis.filtered.sign_seen`)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _local
from hiro.analyses.diagnosis.filtered import sign_seen


class Coulomb(EffectType):
    name, param_names = "coulomb_friction", ("f_c",)

    def candidates(self, ctx):
        s = sign_seen(ctx.rows)
        return [_local(ctx, self.name, j, [s[:, j]]) for j in range(len(ctx.replay.joints))]

    def plausible(self, p, ctx, where):
        return p["f_c"] > 0

    def bounds(self, ctx, cand):
        return np.zeros(1), np.full(1, np.inf)  # friction dissipates: f_c >= 0

    def apply(self, corr, where, p, data):
        corr.coulomb[corr.index(where)] += p["f_c"]
