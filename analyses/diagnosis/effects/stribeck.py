"""The ``stribeck_friction`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model).

The hump ``(f_s − f_c) e^{−(q̇/v_s)²} s(q̇)`` lives at ``|q̇| ≲ v_s``, which a joint crosses in
``2 v_s / |q̈|`` (a few milliseconds at a reversal): faster than the acceleration filter, so in the
inverse-dynamics residual it shows through the filter's kernel (:mod:`hiro.analyses.diagnosis.filtered`,
eq. 1). Its regressor column is therefore ``g * (e^{−(q̇/v_s)²} s(q̇))``, in the candidates and in
the extended model's inverse dynamics alike (a forward simulation applies the law as it is). The
Coulomb column ``g * s(q̇)`` is the :mod:`coulomb` effect's own, so that a Coulomb friction is exactly
a Stribeck friction without hump (nested laws: the parsimony rules compare like with like).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from hiro.analyses.diagnosis.effects.base import EffectType, STRIBECK_VS, _col_term, _local, smooth_sign
from hiro.analyses.diagnosis.filtered import sign_seen, through_filter


def hump_shape(dq: np.ndarray, vs: float, sign: np.ndarray | None = None) -> np.ndarray:
    """``e^{−(q̇/v_s)²} s(q̇)`` (same shape as ``dq`` [rad/s]), the unit Stribeck hump; ``sign``:
    ``s(q̇)`` when the caller has it already."""
    return np.exp(-(dq / vs) ** 2) * (smooth_sign(dq) if sign is None else sign)


def _humps(dq: np.ndarray) -> np.ndarray:
    """:func:`hump_shape` at every ``v_s`` of :data:`STRIBECK_VS`, (n, len(STRIBECK_VS)), the sign
    computed once."""
    s = smooth_sign(dq)
    return np.stack([hump_shape(dq, vs, s) for vs in STRIBECK_VS], -1)


@lru_cache(maxsize=1)
def min_coulomb_ratio() -> float:
    """The smallest ``f_c / f_s`` of a plausible Stribeck fit (``params/diagnosis.toml``, assumed)."""
    from hiro.params import load_params, params_dir, value

    return float(value(load_params(params_dir() / "diagnosis.toml"), "stribeck.min_coulomb_ratio"))


class Stribeck(EffectType):
    name, param_names = "stribeck_friction", ("f_c", "f_s", "v_s")

    def candidates(self, ctx):
        d = ctx.rows
        out = []
        seen = sign_seen(d)
        for j in range(len(ctx.replay.joints)):
            s = seen[:, j]
            humps = through_filter(d, lambda q, dq, j=j: _humps(dq[:, j]))
            for i, vs in enumerate(STRIBECK_VS):
                out.append(_local(ctx, self.name, j, [s, humps[:, i]], 3, {"v_s": vs}))
        return out

    def params(self, theta, hyper, ctx, where):
        return {"f_c": float(theta[0]), "f_s": float(theta[0] + theta[1]), "v_s": hyper["v_s"]}

    def plausible(self, p, ctx, where):
        # a friction: the sliding level is a fraction of the static one (params/diagnosis.toml); a
        # hump without Coulomb part (f_c at its bound 0) is a torque at low speed only, what a local
        # structure in q where the joint dwells (a detent that holds it) also gives
        return p["f_c"] >= min_coulomb_ratio() * p["f_s"] and p["f_s"] > p["f_c"]

    def bounds(self, ctx, cand):
        return np.zeros(2), np.full(2, np.inf)  # f_c >= 0, static hump f_s - f_c >= 0

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.coulomb[j] += p["f_c"]
        hump, vs = p["f_s"] - p["f_c"], p["v_s"]
        corr.extra_terms.append(_col_term(j, len(corr.joints),
                                            lambda d: hump * through_filter(d, lambda q, dq: hump_shape(dq[:, j], vs))))
