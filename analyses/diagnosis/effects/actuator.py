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

#: Fractions of the rows whose command lies beyond the saturation level on the grid: 1-50 % on a
#: geometric grid, then up to 90 % (a controller whose integrator winds up while its actuator is
#: saturated spends most of the time beyond the level: 68-84 % of the rows on the adversarial
#: draws 276572 and 276599, where the grid's 50 % level lay far above the drawn one).
SAT_FRACTIONS = tuple(np.round(np.geomspace(0.01, 0.5, 16), 4)) + (0.6, 0.7, 0.8, 0.9)
#: Range of θ (1: a hard limit; below: a soft knee).
LOSS_RANGE = (0.25, 1.0)


def saturation_excess(u: np.ndarray, limit: float) -> np.ndarray:
    """``sign(u) max(|u| − L, 0)``, same shape as ``u``."""
    return np.sign(u) * np.maximum(np.abs(u) - limit, 0.0)


class _Actuator(EffectType):
    expensive = True
    range_limits = (True, False)  # a loss of 1 is the ideal saturation, 0.25 the range end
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
            levels = self.grid_levels(u)
            fine = self.refined_level(ctx, j, levels)
            # the fitted level first: a grid level whose column is its twin (correlation > 0.999,
            # core._twin) is then the one dropped, not the fitted one (700059: a finger limit of
            # 0.0433 N·m refined to 0.0430 was dropped as the twin of the grid's 0.0460, and the
            # 6 % error left a structured rest 2.4 x the noise on a wound-up command)
            if fine is not None and round(fine, 12) not in {round(x, 12) for x in levels}:
                levels = [fine] + levels
            for lev in levels:
                out.append(_local(ctx, self.name, j, [self.phi(u, lev)], 2, {self.level_name: lev}))
        return out

    def grid_levels(self, u: np.ndarray) -> list[float]:
        """The distinct positive levels [N·m] of :attr:`fractions` on the command ``u`` (n,) whose
        column :meth:`phi` is not zero (none when ``u`` is 0)."""
        levels: list[float] = []
        if not np.any(u != 0):
            return levels
        seen = set()
        for frac in self.fractions:
            lev = float(self.level(u, float(frac)))
            if not lev > 0 or round(lev, 12) in seen:
                continue
            seen.add(round(lev, 12))
            if np.any(self.phi(u, lev) != 0):
                levels.append(lev)
        return levels

    def refined_level(self, ctx, j: int, levels: list[float]) -> float | None:
        """The level ``L`` [N·m] fitted on the **fit rows** only (``ctx.nf``; None when the context
        does not know them): the grid level whose column, fitted beside the simpler laws of
        :func:`level_basis`, leaves the least fit-row residual of joint ``j``, then a bounded scalar
        search between its neighbours on the grid. A level is a fitted parameter (it is counted in
        the candidate's two parameters); on the grid alone it is off by up to a grid step, and
        where the command runs far beyond the level (a wound-up controller) a level off by δL
        leaves ``δL sign(u)`` on most rows, many times the noise."""
        from scipy.optimize import minimize_scalar

        nf = getattr(ctx, "nf", None)
        if not nf or len(levels) < 2:
            return None
        d = ctx.rows
        u = d.tau[:nf, j]
        y = u - ctx.tau_id[:nf, j]
        B = level_basis(d, j, nf)

        def rss(lev: float) -> float:
            A = np.column_stack([B, self.phi(u, lev)])
            res = y - A @ np.linalg.lstsq(A, y, rcond=None)[0]
            return float(res @ res)

        levels = sorted(levels)
        k = int(np.argmin([rss(x) for x in levels]))
        lo, hi = levels[max(k - 1, 0)], levels[min(k + 1, len(levels) - 1)]
        if not hi > lo:
            return None
        best = minimize_scalar(rss, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4 * hi})
        return float(best.x) if best.success and best.fun <= rss(levels[k]) else None

    def params(self, theta, hyper, ctx, where):
        return {self.level_name: float(hyper[self.level_name]), "loss": float(theta[0])}

    def plausible(self, p, ctx, where):
        return LOSS_RANGE[0] <= p["loss"] <= LOSS_RANGE[1]

    def bounds(self, ctx, cand):
        return np.array([LOSS_RANGE[0]]), np.array([LOSS_RANGE[1]])


def level_basis(d, j: int, nf: int, n: int | None = None) -> np.ndarray:
    """The simpler laws a saturation column is fitted beside, on the first ``n`` rows of ``d``
    (default ``nf``) (n, 5): offset, smooth and sharp Coulomb, viscous, spring about the mean ``q``
    of the ``nf`` fit rows (the basis of :func:`hiro.analyses.diagnosis.core.actuator_supported`,
    which adds a gain of the model's torque, and of :meth:`_Actuator.refined_level`)."""
    from hiro.analyses.diagnosis.effects.base import smooth_sign

    n = nf if n is None else n
    dq = d.dq[:n, j]
    return np.column_stack([np.ones(n), smooth_sign(dq), np.sign(dq), dq, d.q[:n, j] - d.q[:nf, j].mean()])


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
