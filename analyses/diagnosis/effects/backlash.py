"""The ``backlash`` effect (see :mod:`hiro.analyses.diagnosis.effects` for the table of laws,
ranges and how each is put into the model)."""

from __future__ import annotations

import numpy as np

from hiro.analyses.diagnosis.effects.base import MAX_Q_ERROR, _QSensor, _onecol


#: Stiffness of the gear contact beyond a backlash gap in the forward simulation [N·m/rad]
#: (assumed: stiff against the link's gravity stiffness; the replay sub-steps to resolve it).
CONTACT_STIFFNESS = 100.0


class Backlash(_QSensor):
    name, param_names = "backlash", ("b",)
    range_limits = (False, True)

    def g(self, tau):
        e = 0.05 * np.sqrt(np.mean(tau ** 2))
        return None if e == 0 else 0.5 * np.tanh(tau / e)

    def params(self, theta, hyper, ctx, where):
        return {"b": float(theta[0]), "tau_eps": hyper["tau_eps"]}

    def plausible(self, p, ctx, where):
        return 0 < p["b"] <= MAX_Q_ERROR

    def bounds(self, ctx, cand):
        return np.zeros(1), np.full(1, MAX_Q_ERROR)

    def apply(self, corr, where, p, data):
        j = corr.index(where)
        corr.q_terms.append(lambda q, tau: _onecol(q.shape, j, 0.5 * p["b"] * np.tanh(tau[:, j] / p["tau_eps"])))
        # in the forward simulation: a dead zone of width b between the rotor (the joint's armature)
        # and the link, with a stiff contact beyond it
        corr.rotor[where] = {"k": CONTACT_STIFFNESS, "gap": p["b"]}
