"""The ``armature`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import ARMATURE_MAX_RATIO, Candidate, EffectType, _cols_nonzero


class Armature(EffectType):
    name, param_names, expensive = "armature", ("I_a",), True
    range_limits = (False, True)
    DELTA = 1e-3  # relative step of the finite difference (of the joint's own inertia)

    def candidates(self, ctx):
        from hiro.model import get_armature, set_armature

        sk = ctx.replay.skel
        out = []
        for j in sorted(ctx.screen_cols):
            name = ctx.replay.joints[j]
            jt = sk.getJoint(name)
            if jt.getType() not in ("RevoluteJoint",):
                continue
            a0 = get_armature(sk, name)
            sk.setPositions(np.mean(ctx.rows.q, axis=0))
            h = max(1e-6, abs(float(sk.getMassMatrix()[j, j])) * 0.05)
            set_armature(sk, name, a0 + h)
            phi = (ctx.id_pass() - ctx.tau_id) / h
            set_armature(sk, name, a0)
            cols = _cols_nonzero(phi)
            m_jj = abs(float(sk.getMassMatrix()[j, j]))
            out.append(Candidate(self.name, name, cols, phi[:, cols, None], 1,
                                 {"I_max": ARMATURE_MAX_RATIO * m_jj}))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"I_a": float(theta[0])}

    def plausible(self, p, ctx, where):
        return p["I_a"] > 0  # an unmodelled rotor adds inertia; less inertia is a mass error

    def bounds(self, ctx, cand):
        # a rotor's reflected inertia, at most ARMATURE_MAX_RATIO x the joint's own inertia M_jj(q̄)
        return np.zeros(1), np.full(1, cand.hyper.get("I_max", np.inf))

    def apply(self, corr, where, p, data):
        corr.armature[where] = corr.armature.get(where, 0.0) + p["I_a"]
