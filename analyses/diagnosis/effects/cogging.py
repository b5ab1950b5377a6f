"""The ``cogging_torque`` effect: a periodic position-dependent torque (motor cogging, a cable over
a pulley, a gear's tooth ripple), a short Fourier series in the joint angle next to the spring
(see :mod:`hiro.analyses.diagnosis.effects` for the table of laws, ranges and how each is put into
the model).

.. math::  τ_c(q) = Σ_{h=1}^{H} a_h \\sin(2π h q / P) + b_h \\cos(2π h q / P)   [N·m]

``H`` ∈ :data:`COGGING_HARMONICS`; the period ``P`` [rad] is a grid hyper-parameter: the number of
periods over the joint's range of motion ``N = ptp(q)/P`` runs over :data:`COGGING_CYCLES` (steps of
0.1 period over the range: the phase error at the ends of the range is at most 0.05 period). A
period longer than 2/3 of the range is a spring or an offset, not a ripple. Each coefficient is
bounded by :data:`COGGING_MAX_FRACTION` × the joint's effort limit (unbounded when the model gives
none); the amplitude of the fundamental must be above zero.
"""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, _col_term, _local

#: Numbers of harmonics tried.
COGGING_HARMONICS = (1, 2)
#: Periods over the joint's range of motion on the grid.
COGGING_CYCLES = tuple(np.round(np.arange(2.0, 10.0001, 0.1), 2))
#: Largest Fourier coefficient as a fraction of the joint's effort limit.
COGGING_MAX_FRACTION = 0.1


def fourier_columns(q: np.ndarray, period: float, harmonics: int) -> list[np.ndarray]:
    """``[sin(2π q/P), cos(2π q/P), sin(4π q/P), ...]``, each (n,)."""
    out = []
    for h in range(1, harmonics + 1):
        w = 2 * np.pi * h / period
        out += [np.sin(w * q), np.cos(w * q)]
    return out


def cogging(q: np.ndarray, p: dict) -> np.ndarray:
    """``τ_c(q)`` of parameters ``p`` (``P``, ``a_1``, ``b_1``, ...), same shape as ``q``."""
    out = np.zeros_like(np.asarray(q, float))
    h = 1
    while f"a_{h}" in p:
        w = 2 * np.pi * h / p["P"]
        out = out + p[f"a_{h}"] * np.sin(w * q) + p[f"b_{h}"] * np.cos(w * q)
        h += 1
    return out


class Cogging(EffectType):
    name, param_names, expensive = "cogging_torque", ("a_1", "b_1", "a_2", "b_2"), True
    range_limits = (True, True)

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        for j in sorted(ctx.screen_cols):
            q = d.q[:, j]
            span = float(np.ptp(q))
            if span < 1e-3:
                continue
            for n_cyc in COGGING_CYCLES:
                period = span / float(n_cyc)
                for H in COGGING_HARMONICS:
                    out.append(_local(ctx, self.name, j, fourier_columns(q, period, H), 2 * H + 1,
                                      {"P": period, "harmonics": H}))
        return out

    def params(self, theta, hyper, ctx, where):
        p = {"P": float(hyper["P"])}
        for h in range(len(theta) // 2):
            p[f"a_{h + 1}"] = float(theta[2 * h])
            p[f"b_{h + 1}"] = float(theta[2 * h + 1])
        p["amplitude_1"] = float(np.hypot(p["a_1"], p["b_1"]))
        return p

    def plausible(self, p, ctx, where):
        return p["amplitude_1"] > 0

    def bounds(self, ctx, cand):
        k = cand.phi.shape[2]
        j = int(cand.cols[0])
        effort = float(ctx.replay.skel.getDof(j).getForceUpperLimit())
        lim = COGGING_MAX_FRACTION * effort if np.isfinite(effort) and effort > 0 else np.inf
        return np.full(k, -lim), np.full(k, lim)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.extra_terms.append(_col_term(j, len(corr.joints), lambda d: cogging(d.q[:, j], p)))
