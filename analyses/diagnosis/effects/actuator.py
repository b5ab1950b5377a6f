"""The actuator effects ``torque_saturation`` and ``actuator_dead_band``: the actuator does not
deliver the torque it is commanded (the logged torque is the command), see
:mod:`hiro.analyses.diagnosis.effects` for the table of laws, ranges and how each is put into the model.

Both act on the **logged command** ``u = τ_log`` [N·m] of the joint, never on the model's torque:
they are laws of the actuator's input (like the ``time_delay``), and the command is what the
controller sent, whatever the dynamics did with it. The acting torque is

.. math::
    τ_{act} = u − θ_s \\, \\mathrm{sign}(u) \\max(|u| − L, 0)          (saturation above L)
    τ_{act} = u − θ_d \\, \\mathrm{sign}(u) \\min(|u|, δ)              (dead band of half-width δ)

so that the inverse-dynamics residual ``r = τ_log − τ_ID`` gains exactly ``θ φ(u)`` with the
regressor ``φ_L = sign(u) max(|u| − L, 0)`` or ``φ_δ = sign(u) min(|u|, δ)`` (linear in θ: the
first-order regressor *is* the exact law). ``θ = 1`` is a hard limit (no torque beyond ``L``; none
inside ``±δ``); ``θ < 1`` a soft one (a motor whose torque constant drops above a current, by
magnetic saturation; a gear that passes part of a small torque). ``L`` and ``δ`` are grid
hyper-parameters (quantiles of ``|u|``): ``L`` such that :data:`SAT_FRACTIONS` of the rows are
beyond it, ``δ`` such that :data:`DEAD_FRACTIONS` are inside (an actuator whose dead band holds
more than half of its commands could not be controlled). Ranges: ``θ`` ∈ :data:`LOSS_RANGE`.

*Telling a dead band from Coulomb friction*: a dead band follows the sign of the **command**, a
friction the sign of the **velocity**; they differ wherever gravity or a spring loads the joint
(the command keeps its sign while the joint moves both ways). Where they coincide the two are
reported ``ambiguous`` with the experiment that separates them (hold the joint against a load in
both directions of motion).

The regressors are made of the logged command, so they are left out of the saturated noise model
(:data:`hiro.analyses.diagnosis.core.MEASURED_REGRESSORS`). On the rows beyond ``L`` the command's
own noise is in ``φ_L``; a candidate must still reach :data:`hiro.analyses.diagnosis.core.MIN_SNR`
times the noise with its whole contribution and improve the held-out rows, which noise alone
does not.
"""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _local

#: Fractions of the rows whose command lies beyond the saturation level on the grid.
SAT_FRACTIONS = tuple(np.round(np.geomspace(0.01, 0.5, 16), 4))
#: Fractions of the rows whose command lies inside the dead band on the grid.
DEAD_FRACTIONS = tuple(np.round(np.geomspace(0.02, 0.5, 12), 4))
#: Range of θ (1: a hard limit; below: a soft knee / a reduced gain inside the band).
LOSS_RANGE = (0.25, 1.0)


def saturation_excess(u: np.ndarray, limit: float) -> np.ndarray:
    """``sign(u) max(|u| − L, 0)``, same shape as ``u``."""
    return np.sign(u) * np.maximum(np.abs(u) - limit, 0.0)


def dead_band_part(u: np.ndarray, band: float) -> np.ndarray:
    """``sign(u) min(|u|, δ)``, same shape as ``u``."""
    return np.sign(u) * np.minimum(np.abs(u), band)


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


class DeadBand(_Actuator):
    name, param_names, level_name = "actuator_dead_band", ("loss",), "band"
    fractions = DEAD_FRACTIONS

    def level(self, u, frac):
        return float(np.quantile(np.abs(u), frac))

    def phi(self, u, level):
        return dead_band_part(u, level)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.tau_dead_band[j] = p["band"]
        corr.tau_dead_loss[j] = p["loss"]
