"""The ``torque_saturation`` effect: the actuator does not deliver the torque it is commanded
beyond a level (the logged torque is the command), see :mod:`hiro.analyses.diagnosis.effects`
for the table of laws, ranges and how each is put into the model.

It acts on the **logged command** ``u = τ_log`` [N·m] of the joint, never on the model's torque:
a law of the actuator's input (like the ``time_delay``); the command is what the controller
sent, whatever the dynamics did with it. The acting torque is

.. math::  τ_{act} = u − θ \\, \\mathrm{sign}(u) \\max(|u| − L, 0)

so that the inverse-dynamics residual ``r = τ_log − τ_ID`` gains exactly ``θ φ_L(u)``,
``φ_L = sign(u) max(|u| − L, 0)`` (linear in θ: the first-order regressor *is* the exact law).
``θ = 1`` is a hard limit; ``θ < 1`` a soft knee (a motor whose torque constant drops above a
current, by magnetic saturation). ``L`` is a grid hyper-parameter: the level beyond which
:data:`SAT_FRACTIONS` of the rows' commands lie (1-50 %; cut at a low level a saturation
resembles a gain, :mod:`~hiro.analyses.diagnosis.effects.torque_gain`, which the support test
checks). Range: ``θ`` ∈ :data:`LOSS_RANGE`.

*Why there is no actuator dead band in the vocabulary* (measured, issue 9): a dead band
``sign(u) min(|u|, δ)`` of the logged command equals the command itself on the rows inside the band,
and with a saturation at the same level it sums to ``u``: it fits the measured torque to itself
(on the slow sweep it took the place of the Coulomb friction because the measured command flips
exactly where the true friction does, which the smooth ``s(q̇)`` rounds off). A dead band of the
model's torque would not self-fit, but it is not what the actuator sees; the dead band stays
outside the vocabulary and must come back ``unexplained`` (:mod:`hiro.analyses.diagnosis.adversarial`).

The regressor is made of the logged command, so it is left out of the saturated noise model
(:data:`hiro.analyses.diagnosis.core.MEASURED_REGRESSORS`); beyond ``L`` the command's own noise is
in ``φ_L``: the candidate must reach :data:`hiro.analyses.diagnosis.core.MIN_SNR` times the noise
with its whole contribution, improve the held-out rows, and beat the simpler laws it resembles
(:func:`hiro.analyses.diagnosis.core.actuator_supported`: offset, Coulomb, viscous, spring and a
gain of the model's torque).
"""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _local

#: Fractions of the rows whose command lies beyond the saturation level on the grid.
SAT_FRACTIONS = tuple(np.round(np.geomspace(0.01, 0.5, 16), 4))
#: Range of θ (1: a hard limit; below: a soft knee).
LOSS_RANGE = (0.25, 1.0)


def saturation_excess(u: np.ndarray, limit: float) -> np.ndarray:
    """``sign(u) max(|u| − L, 0)``, same shape as ``u``."""
    return np.sign(u) * np.maximum(np.abs(u) - limit, 0.0)


class _Actuator(EffectType):
    expensive = True
    fractions: tuple = ()
    level_name = ""

    def level(self, u: np.ndarray, frac: float) -> float:  # pragma: no cover - interface
        raise NotImplementedError

    def phi(self, u: np.ndarray, level: float) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        for j in sorted(ctx.screen_cols):
            u = d.tau[:, j]
            if not np.any(u != 0):
                continue
            seen = set()
            for frac in self.fractions:
                lev = self.level(u, float(frac))
                if not lev > 0 or round(lev, 12) in seen:
                    continue
                seen.add(round(lev, 12))
                ph = self.phi(u, lev)
                if not np.any(ph != 0):
                    continue
                out.append(_local(ctx, self.name, j, [ph], 2, {self.level_name: float(lev)}))
        return out

    def params(self, theta, hyper, ctx, where):
        return {self.level_name: float(hyper[self.level_name]), "loss": float(theta[0])}

    def plausible(self, p, ctx, where):
        return LOSS_RANGE[0] <= p["loss"] <= LOSS_RANGE[1]

    def bounds(self, ctx, cand):
        return np.array([LOSS_RANGE[0]]), np.array([LOSS_RANGE[1]])


class TorqueSaturation(_Actuator):
    name, param_names, level_name = "torque_saturation", ("loss",), "limit"
    fractions = SAT_FRACTIONS

    def level(self, u, frac):
        return float(np.quantile(np.abs(u), 1.0 - frac))

    def phi(self, u, level):
        return saturation_excess(u, level)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.tau_limit[j] = p["limit"]
        corr.tau_limit_loss[j] = p["loss"]
