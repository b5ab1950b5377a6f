"""The ``load_dependent_friction`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, LOAD_MU_MAX, _local, smooth_sign


class LoadFriction(EffectType):
    name, param_names = "load_dependent_friction", ("mu",)
    range_limits = (False, True)

    """``μ |τ_load| s(q̇)`` with ``τ_load`` the *model's* inverse-dynamics torque of the joint
    (never the measured torque: that is the signal the residual is made of, and a friction
    regressed on it fits the residual to itself). ``0 <= μ <=`` :data:`LOAD_MU_MAX`."""

    def candidates(self, ctx):
        d = ctx.rows
        load = np.abs(ctx.tau_id)
        return [_local(ctx, self.name, j, [load[:, j] * smooth_sign(d.dq[:, j])])
                for j in range(len(ctx.replay.joints)) if np.any(load[:, j] > 0)]

    def bounds(self, ctx, cand):
        return np.zeros(1), np.full(1, LOAD_MU_MAX)

    def plausible(self, p, ctx, where):
        return 0 < p["mu"] <= LOAD_MU_MAX

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.load_terms.append((j, p["mu"]))
