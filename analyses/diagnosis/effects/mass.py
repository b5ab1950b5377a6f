"""The ``mass_error`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import Candidate, EffectType, MASS_SCALE, _child_link, _cols_nonzero, scale_body


class MassError(EffectType):
    name, param_names, scope, expensive = "mass_error", ("scale",), "link", True
    range_limits = (True, True)

    def candidates(self, ctx):
        sk = ctx.replay.skel
        out = []
        if not np.any(ctx.rows.tau):
            # passive data (τ ≡ 0) are homogeneous in the inertial parameters: scaling a mass is
            # indistinguishable from scaling the whole dynamics, so a mass error is not identifiable
            return out
        for j in sorted(ctx.screen_cols):
            link = _child_link(sk, ctx.replay.joints[j])
            body = sk.getBodyNode(link)
            if body.getMass() <= 1e-4:
                continue
            h = 0.05
            scale_body(body, 1 + h)
            phi = (ctx.id_pass() - ctx.tau_id) / h
            scale_body(body, 1 / (1 + h))
            cols = _cols_nonzero(phi)
            out.append(Candidate(self.name, link, cols, phi[:, cols, None], 1))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"scale": float(1 + theta[0]), "mass_nominal": float(ctx.replay.skel.getBodyNode(where).getMass())}

    def plausible(self, p, ctx, where):
        return MASS_SCALE[0] <= p["scale"] <= MASS_SCALE[1]

    def bounds(self, ctx, cand):
        return np.array([MASS_SCALE[0] - 1]), np.array([MASS_SCALE[1] - 1])

    def apply(self, corr, where, p, data):
        corr.mass_scale[where] = corr.mass_scale.get(where, 1.0) * p["scale"]
