"""The ``sensor_scale`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import Candidate, EffectType, SENSOR_GAIN, _cols_nonzero


class SensorScale(EffectType):
    name, param_names, scope, expensive = "sensor_scale", ("scale",), "sensor", True
    range_limits = (True, True)

    def candidates(self, ctx):
        out = []
        d = ctx.rows
        for s in sorted(ctx.screen_sensors):
            if np.sqrt(np.mean(d.F[s] ** 2)) < 1e-3:
                continue
            F = {k: v.copy() for k, v in d.F.items()}
            F[s] = np.zeros_like(F[s])
            phi = (ctx.id_forces(F) - ctx.tau_id)[:, :, None]
            cols = _cols_nonzero(phi)
            out.append(Candidate(self.name, s, cols, phi[:, cols, :], 1))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"scale": float(1.0 / (1.0 - theta[0]))}

    def plausible(self, p, ctx, where):
        return SENSOR_GAIN[0] <= p["scale"] <= SENSOR_GAIN[1]

    def bounds(self, ctx, cand):
        # θ = 1 − 1/g, g in SENSOR_GAIN
        return np.array([1 - 1 / SENSOR_GAIN[0]]), np.array([1 - 1 / SENSOR_GAIN[1]])

    def apply(self, corr, where, p, data):
        corr.f_scale[where] = corr.f_scale.get(where, 1.0) * p["scale"]
