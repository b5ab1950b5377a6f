"""The ``encoder_offset`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import MAX_Q_ERROR, _QSensor, _onecol


class EncoderOffset(_QSensor):
    name, param_names = "encoder_offset", ("delta",)
    range_limits = (True, True)

    def g(self, tau):
        return np.ones(len(tau))

    def plausible(self, p, ctx, where):
        return abs(p["delta"]) <= MAX_Q_ERROR  # beyond that it is not an offset but a wrong model

    def bounds(self, ctx, cand):
        return np.full(1, -MAX_Q_ERROR), np.full(1, MAX_Q_ERROR)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.q_terms.append(lambda q, tau: _onecol(q.shape, j, np.full(len(q), p["delta"])))
