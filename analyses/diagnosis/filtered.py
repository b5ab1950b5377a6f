"""A regressor seen through the acceleration filter: how an effect faster than the filter shows in ``r``.

The residual ``r = τ_meas − τ_ID(q̂, q̂̇, q̂̈)`` uses the Savitzky-Golay acceleration ``q̂̈ = h₂ * q``
(:func:`hiro.analyses.diagnosis.replay._sg`, window ``w`` samples). ``h₂`` annihilates constants
and ramps, so ``h₂ * q = g * q̈`` with ``g`` the filter's *acceleration kernel* (a smoothing
kernel of unit sum over the window). With the plant ``M q̈ = τ − h − F`` and ``M`` nearly constant
over one window (50 ms)::

    r = τ − M (g * q̈) − h = g * F + (1 − g) * (τ − h)   ≈   g * F                         (1)

since the controller's torque is smooth over a window. An extra torque ``F`` that changes on the
time scale of the window (a Stribeck hump crossed in a few milliseconds at a velocity reversal:
``Δt ≈ 2 v_s / |q̈|``, 5-20 ms on the pendulum at ``v_s`` = 0.05-0.2 rad/s) appears in ``r`` as
``g * F``, spread over the window, not as ``F``; a regressor compared with ``r`` must go through
the same filter. On the adversarial pendulum (seed 276555, ``v_s`` = 0.2 rad/s) the drawn law
evaluated on the true velocity explains 5 % of ``r``'s variance unfiltered (corr 0.71) and 91 %
through ``g`` (corr 0.95). For an effect slow against the window ``g * F ≈ F``.

:func:`through_filter` computes ``g * F`` at the rows of a :class:`~hiro.analyses.diagnosis.replay.Data`
by applying the *same* filter to the double integral of ``F`` on the full-rate series (per run of
consecutive samples, as the data were filtered), which is ``g * F`` exactly up to the filter's
edge handling (the half windows at run edges are not analysed rows).

The same holds for the fastest velocity law of all, Coulomb friction's flip of sign at a reversal
(:func:`sign_seen`): the Coulomb column is ``g * s(q̇)``, and every law nested on it (the Stribeck
friction's Coulomb part) uses that same column, so that a richer law is never credited with the
filter's spreading of a plain Coulomb flip.
"""

from __future__ import annotations

from typing import Callable

import numpy as np


def acceleration_kernel(x: np.ndarray, dt: float) -> np.ndarray:
    """``g * x`` along axis 0 for one run of uniform samples ``x`` (n,) or (n, m) [any unit]: the
    Savitzky-Golay second derivative (the diagnosis' own filter) of ``x`` integrated twice."""
    from hiro.analyses.diagnosis.replay import _sg

    x = np.asarray(x, float)
    mean = x.mean(axis=0)
    # integrate twice (the constant part separately: its double integral is a parabola, exact for
    # the cubic filter, and keeping it out of the sums keeps them small)
    X = np.cumsum(np.cumsum(x - mean, axis=0), axis=0) * dt * dt
    return _sg(X, dt, 2) + mean


def _runs(t: np.ndarray, dt: float) -> list[tuple[int, int]]:
    """Runs ``[a, b)`` of consecutive samples of the full series (a gap: a step above 1.5 dt)."""
    cut = np.flatnonzero(np.diff(t) > 1.5 * dt) + 1
    edges = np.concatenate([[0], cut, [len(t)]])
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def through_filter(d, fn: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """``g * F`` at the rows of ``d`` (eq. 1), ``F = fn(q, q̇)`` evaluated on the full-rate filtered
    series ``d.full_q, d.full_dq`` (n_full, n_dof) and returning (n_full,) or (n_full, m); returns
    (len(d.t),) or (len(d.t), m). A one-row ``d`` (the state of a forward simulation, where the
    law acts as it is) gets ``fn`` itself."""
    if len(d.t) <= 1 or d.full_t is None or len(d.full_t) < 2:
        return fn(d.q, d.dq)
    full = np.asarray(fn(d.full_q, d.full_dq), float)
    out = np.empty_like(full)
    for a, b in _runs(d.full_t, d.dt):
        if b - a > 4:
            out[a:b] = acceleration_kernel(full[a:b], d.dt)
        else:
            out[a:b] = full[a:b]
    pos = np.clip(np.searchsorted(d.full_t, d.t - 0.25 * d.dt), 0, len(d.full_t) - 1)
    return out[pos]


#: Regularisation of the sign inside :func:`sign_seen` [rad/s]. A friction flips with the sign of
#: the true velocity (DART's joint Coulomb friction, the forward model, has no regularisation);
#: :data:`hiro.analyses.diagnosis.effects.base.EPS_V` (0.02 rad/s) keeps an unfiltered regressor
#: from following the noise of the velocity estimate near a reversal, but through the kernel ``g``
#: (which spreads the flip over 50 ms anyway) a sharper sign suffices: a few times the noise of the
#: filtered velocity of a 12-16 bit encoder (≈ 1-4 mrad/s at 1 kHz). With 0.02 rad/s the
#: regularised flip lags a real one at every slow reversal, and a Stribeck hump at low speed is
#: credited with that lag.
EPS_SEEN = 0.005


def sign_seen(d) -> np.ndarray:
    """``g * tanh(q̇/ε)``, ``ε`` = :data:`EPS_SEEN`, at the rows of ``d``, (len(d.t), n_dof): the
    Coulomb friction's regressor as the inverse-dynamics residual sees it (eq. 1). Remembered on
    ``d`` for its current series (the Coulomb and Stribeck candidates and every extended model's
    torque ask for it on the same rows); read-only."""
    from hiro.analyses.diagnosis.effects.base import smooth_sign

    memo = getattr(d, "_sign_seen_memo", None)
    if memo is not None and memo[0] is d.t and memo[1] is d.dq and memo[2] is d.full_dq:
        return memo[3]
    out = through_filter(d, lambda q, dq: smooth_sign(dq, EPS_SEEN))
    out.flags.writeable = False
    d._sign_seen_memo = (d.t, d.dq, d.full_dq, out)
    return out
