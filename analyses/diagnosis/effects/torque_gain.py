"""The ``torque_sensor_gain`` effect: the joint's torque measurement reads ``g`` times the torque
that acts, ``τ_meas = g τ_true`` (a miscalibrated torque sensor or motor-current constant), see
:mod:`hiro.analyses.diagnosis.effects` for the table of laws, ranges and how each is put into the model.

First order: ``r = τ_meas − τ_ID ≈ (g − 1) τ_ID``, so the regressor is the **model's** torque of
the joint ``τ_ID[:, j]`` (never the measured torque, whose noise is part of the residual), with
``θ = g − 1`` bounded to :data:`TORQUE_GAIN` − 1. In the replay the acting torque is the logged
one divided by ``g`` (inverse dynamics and forward simulation alike).
"""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _local

#: Range of a torque sensor's gain ``g``.
TORQUE_GAIN = (0.8, 1.25)


class TorqueGain(EffectType):
    name, param_names, expensive = "torque_sensor_gain", ("gain",), True
    range_limits = (True, True)

    def candidates(self, ctx):
        return [_local(ctx, self.name, j, [ctx.tau_id[:, j]]) for j in sorted(ctx.screen_cols)
                if np.any(ctx.tau_id[:, j] != 0) and np.any(ctx.rows.tau[:, j] != 0)]

    def params(self, theta, hyper, ctx, where):
        return {"gain": float(1.0 + theta[0])}

    def plausible(self, p, ctx, where):
        return TORQUE_GAIN[0] <= p["gain"] <= TORQUE_GAIN[1] and p["gain"] != 1.0

    def bounds(self, ctx, cand):
        return np.array([TORQUE_GAIN[0] - 1.0]), np.array([TORQUE_GAIN[1] - 1.0])

    def apply(self, corr, where, p, data):
        corr.tau_gain[corr.index(where)] *= p["gain"]
