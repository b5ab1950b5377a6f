"""The ``transmission_compliance`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import MAX_Q_ERROR, _QSensor, _onecol


class Compliance(_QSensor):
    name, param_names = "transmission_compliance", ("k",)

    def g(self, tau):
        return None if not np.any(tau) else tau

    def params(self, theta, hyper, ctx, where):
        return {"k": float(1.0 / theta[0]) if theta[0] != 0 else float("inf")}

    def plausible(self, p, ctx, where):
        if not 0 < p["k"] < float("inf"):
            return False
        tau = ctx.tau_id[:, ctx.index[where]]
        return float(np.max(np.abs(tau))) / p["k"] <= MAX_Q_ERROR

    def bounds(self, ctx, cand):
        return np.zeros(1), np.full(1, np.inf)  # 1/k >= 0

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.q_terms.append(lambda q, tau: _onecol(q.shape, j, tau[:, j] / p["k"]))
        # in the forward simulation: a two-mass joint, the rotor (the joint's armature) on a spring k
        corr.rotor[where] = {"k": p["k"], "gap": 0.0}
