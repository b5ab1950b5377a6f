"""The ``sensor_bias`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import Candidate, EffectType, _cols_nonzero


class SensorBias(EffectType):
    name, param_names, scope, expensive = "sensor_bias", ("b_x", "b_y", "b_z"), "sensor", True

    def candidates(self, ctx):
        out = []
        d = ctx.rows
        for s in sorted(ctx.screen_sensors):
            cols_phi = []
            for a in range(3):
                F = {k: v.copy() for k, v in d.F.items()}
                F[s][:, a] -= 1.0
                cols_phi.append(ctx.id_forces(F) - ctx.tau_id)
            phi = np.stack(cols_phi, axis=-1)
            cols = _cols_nonzero(phi)
            out.append(Candidate(self.name, s, cols, phi[:, cols, :], 3))
        return out

    def apply(self, corr, where, p, data):
        corr.f_bias[where] = corr.f_bias.get(where, np.zeros(3)) + np.array([p["b_x"], p["b_y"], p["b_z"]])
