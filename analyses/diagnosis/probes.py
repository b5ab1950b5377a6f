"""Probes of structures outside the vocabulary for the ``unexplained`` verdict: a friction with a
memory of its last reversal (:func:`reversal_probe`) or of its history (Maxwell-slip elements,
:func:`slip_probe`), a torque periodic in time
(:func:`periodic_probe`), a local feature at one position (:func:`local_probe`) and a torque in
the sign of the joint's load (an actuator dead band, :func:`load_sign_probe`). Each is fitted like a
candidate and held to a candidate's bar; none is ever named as a cause.

**Reversal.**

Dahl's pre-sliding friction (a hysteresis: ``dF/dq = σ₀ (1 − F sign(q̇)/F_c)``) is outside the
vocabulary (:mod:`hiro.analyses.diagnosis.adversarial` draws it outside): after a reversal the
friction goes from ``−F_c`` to ``+F_c`` over a distance ``q_c = F_c/σ₀`` of travel, not at the
sign change of q̇. No law of the vocabulary has that memory; a spring about the last reversal or a
time delay fits a part of it, or nothing is named and the residual, 2.5-3 times the noise on the
pendulum with 10-20 effective held-out samples of coloured noise, is below what a binned structure
can show above chance. The probe is one law with two parameters, fitted like a candidate and held
to the same bar (:func:`hiro.analyses.diagnosis.core._eligible`, SNR ≥ ``MIN_SNR``), whose result
is never named as a cause: it makes the joint ``unexplained`` with that structure.

.. math::  g(u, s) = s \\, (1 − 2 e^{−u/u_c}),   r ≈ θ g,   θ > 0 [N·m]

``u = |q − q_r|`` [rad] the distance since the last reversal ``q_r`` (:func:`since_reversal`),
``s = ±1`` the direction, ``u_c`` on the grid :data:`U_C_FRACTIONS` of the joint's range (the
smallest is near a Coulomb friction, which the vocabulary names: a probe that passes beside a named
Coulomb friction says that its sign change is not sharp).
"""

from __future__ import annotations

import numpy as np

#: The probe's transition distances ``u_c`` as fractions of the joint's range of motion.
U_C_FRACTIONS = (0.02, 0.05, 0.1, 0.2, 0.35)


def held_to_the_bar(y: np.ndarray, contrib: np.ndarray, nf: int, j: int, sigma: np.ndarray, ne, k: int,
                    wave: np.ndarray | None = None, min_snr: float | None = None) -> dict | None:
    """A probe's evidence as a candidate's: :func:`hiro.analyses.diagnosis.core._stats` of joint
    ``j``'s residual ``y`` (n,) [N·m] without and with the probe's ``contrib`` (n,) (``k``
    parameters, ``ne`` the selection's effective sizes or None) and ``snr``, the RMS on the fit rows
    of ``wave`` (``contrib`` when None) over ``sigma[j]``; ``{"snr", "delta_bic",
    "heldout_delta_loglik", "heldout_reduction"}`` when it passes :func:`core._eligible` and
    ``min_snr`` (``core.MIN_SNR`` when None), else None."""
    from hiro.analyses.diagnosis.core import MIN_SNR, _eligible, _stats

    sizes = None if ne is None else (np.asarray(ne[0])[[j]], np.asarray(ne[1])[[j]])
    st = _stats(y[:, None], (y - contrib)[:, None], np.array([0]), nf, np.asarray(sigma)[[j]], k, sizes)
    w = contrib[:nf] if wave is None else wave
    snr = float(np.sqrt(np.mean(w ** 2)) / sigma[j])
    if not (_eligible(st, k, len(y) - nf) and snr >= (MIN_SNR if min_snr is None else min_snr)):
        return None
    return {"snr": snr, **{key: float(v) for key, v in st.items()}}


def best_positive_fit(y: np.ndarray, nf: int, grid) -> tuple[float, float, np.ndarray] | None:
    """Of the ``(value, g)`` pairs of ``grid`` (a hyper-parameter and its regressor (n,)), the one
    whose ``g`` fitted alone to ``y`` (n,) on the first ``nf`` rows with ``θ > 0`` leaves the least
    fit-row residual: ``(value, θ, g)``, or None when no ``θ`` is positive."""
    best = None
    yf = y[:nf]
    for value, g in grid:
        den = float(g[:nf] @ g[:nf])
        if den <= 0:
            continue
        th = float(g[:nf] @ yf) / den
        if th <= 0:
            continue
        rss = float(np.sum((yf - th * g[:nf]) ** 2))
        if best is None or rss < best[0]:
            best = (rss, value, th, g)
    return None if best is None else best[1:]


def since_reversal(full_t: np.ndarray, full_q: np.ndarray, full_dq: np.ndarray, t: np.ndarray,
                   v_still: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """At the times ``t`` (n,) [s]: the distance ``|q − q_r|`` [rad] travelled since the last
    reversal of the motion ``q_r`` and the direction (1 for q̇ > 0), from the whole series
    ``full_t, full_q, full_dq`` (m,). A reversal is a change of the sign of q̇ beyond ``v_still``
    (:data:`hiro.analyses.diagnosis.replay.V_STILL`; below it the last direction holds).

    The structure of a friction with a memory of its last reversal (Dahl's pre-sliding friction,
    a hysteresis, outside the vocabulary): its torque is a function of this distance per direction,
    which neither q nor q̇ per direction gives (held-out R² 0.55-0.74 on three pendulum draws
    whose Dahl friction nothing named, −0.43 to 0.05 for q per direction)."""
    from hiro.analyses.diagnosis.replay import V_STILL

    v = V_STILL if v_still is None else v_still
    m = len(full_t)
    sgn = np.where(full_dq >= v, 1, np.where(full_dq <= -v, -1, 0))
    idx = np.maximum.accumulate(np.where(sgn != 0, np.arange(m), -1))
    first = int(np.argmax(sgn != 0)) if np.any(sgn != 0) else 0
    held = sgn[np.where(idx >= 0, idx, first)]  # the last direction beyond v_still
    start = np.zeros(m, int)
    change = np.flatnonzero(np.diff(held) != 0) + 1
    start[change] = change
    start = np.maximum.accumulate(start)
    k = np.clip(np.searchsorted(full_t, t), 0, m - 1)
    return np.abs(full_q[k] - full_q[start[k]]), (held[k] > 0).astype(int)


def reversal_regressor(u: np.ndarray, up: np.ndarray, u_c: float) -> np.ndarray:
    """``g(u, s)`` of the module docstring (n,): ``u`` [rad], ``up`` 1 for q̇ > 0, ``u_c`` [rad]."""
    return (2.0 * up - 1.0) * (1.0 - 2.0 * np.exp(-u / u_c))


def reversal_probe(rows, r: np.ndarray, nf: int, j: int, sigma: np.ndarray, ne=None,
                   min_snr: float | None = None) -> dict | None:
    """The probe on joint ``j``'s residual ``r`` (n, n_dof) [N·m] (fit rows first, ``nf`` of them):
    ``{"u_c", "amplitude", "snr", "delta_bic", "heldout_delta_loglik", "heldout_reduction"}`` when it
    passes a candidate's bar, else None. ``sigma`` (n_dof,) [N·m] the noise scale, ``ne`` the
    effective sample sizes ``(fit, held)`` (n_dof,) each (the selection's); ``min_snr`` the bar's
    SNR (:func:`held_to_the_bar`; every probe takes it)."""
    if len(rows.full_t) < 2 or len(rows.full_q) != len(rows.full_t):
        return None
    span = float(np.ptp(rows.full_q[:, j]))
    if span <= 0 or nf < 10 or len(r) - nf < 10:
        return None
    u, up = since_reversal(rows.full_t, rows.full_q[:, j], rows.full_dq[:, j], rows.t)
    y = r[:, j]
    # θ > 0: a friction opposes the motion
    best = best_positive_fit(y, nf, ((f * span, reversal_regressor(u, up, f * span)) for f in U_C_FRACTIONS))
    if best is None:
        return None
    u_c, th, g = best
    st = held_to_the_bar(y, th * g, nf, j, sigma, ne, 2, min_snr=min_snr)
    return None if st is None else {"u_c": u_c, "amplitude": th, **st}


def slip_states(q: np.ndarray, deltas) -> np.ndarray:
    """The states of Maxwell-slip elements driven by the position series ``q`` (m,) [rad] in time
    order, each over its own deflection limit ``δ_i`` (``deltas``, [rad]) and normalised by it:
    ``z_i ← clip(z_i + Δq, −δ_i, δ_i)``, returned as ``z_i/δ_i`` (m, len(deltas)), 0 at the start.
    An element follows the motion elastically until it has deflected by ``δ_i`` and then slips; it
    keeps its state through a reversal shorter than ``2δ_i`` (a non-local memory)."""
    q = np.asarray(q, float)
    out = np.zeros((len(q), len(deltas)))
    dq = np.diff(q, prepend=q[:1]).tolist()
    for i, d in enumerate(deltas):
        z, col = 0.0, [0.0] * len(dq)
        for k, step in enumerate(dq):
            z = min(d, max(-d, z + step))
            col[k] = z
        out[:, i] = np.asarray(col) / d
    return out


def slip_probe(rows, r: np.ndarray, nf: int, j: int, sigma: np.ndarray, ne=None,
               min_snr: float | None = None) -> dict | None:
    """A friction with a memory of the motion's history, as a **generalized Maxwell-slip** model
    (Lampaert, Al-Bender and Swevers 2003; Al-Bender, Lampaert and Swevers 2005): elasto-slip
    elements in parallel, element ``i`` of deflection limit ``δ_i`` (:data:`U_C_FRACTIONS` of the
    joint's range) and break-away torque ``F_i ≥ 0``, ``τ = Σ F_i z_i/δ_i`` (:func:`slip_states`).
    Linear in ``F`` (non-negative least squares on the fit rows), five parameters, held to a
    candidate's bar on joint ``j``'s residual ``r`` (n, n_dof) [N·m]. Unlike :func:`reversal_probe`
    an element does not restart at every reversal: a short reversal inside a long stroke leaves
    most of the friction where it was (a Preisach-like memory). ``{"deltas", "F", "amplitude",
    "snr", "delta_bic", "heldout_delta_loglik", "heldout_reduction"}`` or None."""
    from scipy.optimize import nnls

    if len(rows.full_t) < 2 or len(rows.full_q) != len(rows.full_t) or nf < 10 or len(r) - nf < 10:
        return None
    span = float(np.ptp(rows.full_q[:, j]))
    if span <= 0:
        return None
    deltas = [f * span for f in U_C_FRACTIONS]
    k = np.clip(np.searchsorted(rows.full_t, rows.t), 0, len(rows.full_t) - 1)
    X = slip_states(rows.full_q[:, j], deltas)[k]
    y = r[:, j]
    F, _ = nnls(X[:nf], y[:nf])
    if not np.any(F > 0):
        return None
    contrib = X @ F
    st = held_to_the_bar(y, contrib, nf, j, sigma, ne, len(deltas), min_snr=min_snr)
    return None if st is None else {"deltas": deltas, "F": F.tolist(), "amplitude": float(np.sum(F)), **st}


def periodic_probe(rows, r: np.ndarray, nf: int, j: int, sigma: np.ndarray, ne=None,
                   min_snr: float | None = None) -> dict | None:
    """A torque periodic in **time** (a disturbance unrelated to the motion, outside the vocabulary)
    on joint ``j``'s residual ``r`` (n, n_dof) [N·m]: the best sinusoid of
    :func:`hiro.analyses.diagnosis.verdicts.best_sinusoid` (2-50 Hz, above the excitation's
    motion) fitted on the fit rows, held to a candidate's bar like :func:`reversal_probe` (four
    parameters: frequency, two amplitudes, a constant). ``{"frequency_hz", "amplitude", "snr",
    "delta_bic", "heldout_delta_loglik", "heldout_reduction"}`` or None."""
    from hiro.analyses.diagnosis.verdicts import best_sinusoid

    if nf < 20 or len(r) - nf < 20:
        return None
    y = r[:, j]
    pred = best_sinusoid(rows.t[:nf], y[:nf])
    if pred is None:
        return None
    contrib = pred(rows.t)
    wave = contrib[:nf] - float(np.mean(contrib[:nf]))  # the SNR of the sinusoid, not of its constant
    st = held_to_the_bar(y, contrib, nf, j, sigma, ne, 4, wave, min_snr)
    if st is None:
        return None
    return {"frequency_hz": float(pred.frequency), "amplitude": float(np.sqrt(2.0) * np.sqrt(np.mean(wave ** 2))), **st}


#: Widths of the local probe's bump as fractions of the joint's range of motion.
LOCAL_WIDTHS = (0.01, 0.02, 0.04)


def local_columns(q: np.ndarray, q0: float, w: float) -> np.ndarray:
    """The local probe's regressors at ``q0`` [rad] of width ``w`` [rad] (n, 2): a Gaussian bump
    ``e^{−x²/2}`` and its odd partner ``x e^{(1 − x²)/2}``, ``x = (q − q0)/w`` (any narrow feature
    at one position: a latch, a tooth defect, a detent; a generic shape, not a law of the vocabulary
    nor the generator's)."""
    x = (q - q0) / w
    g = np.exp(-0.5 * x * x)
    return np.column_stack([g, x * g * np.exp(0.5)])


def local_probe(rows, r: np.ndarray, nf: int, j: int, sigma: np.ndarray, ne=None,
                min_snr: float | None = None) -> dict | None:
    """A narrow feature at one position on joint ``j``'s residual ``r`` (n, n_dof) [N·m]: the
    position (a grid of half widths over the range the fit rows cover) and the width
    (:data:`LOCAL_WIDTHS` of the range) that fit the fit rows best, then held to a candidate's bar
    on the held-out rows (four parameters). ``{"q0", "width", "amplitude", "snr", "delta_bic",
    "heldout_delta_loglik", "heldout_reduction"}`` or None."""
    if nf < 20 or len(r) - nf < 20:
        return None
    q = rows.q[:, j]
    span = float(np.ptp(q[:nf]))
    if span <= 0:
        return None
    y = r[:, j]
    yf = y[:nf]
    best = None
    for frac in LOCAL_WIDTHS:
        w = frac * span
        for q0 in np.arange(float(q[:nf].min()), float(q[:nf].max()) + 1e-12, 0.5 * w):
            X = local_columns(q[:nf], q0, w)
            G = X.T @ X
            if np.linalg.cond(G) > 1e8:
                continue
            th = np.linalg.solve(G, X.T @ yf)
            gain = float(th @ (X.T @ yf))  # the fit rows' drop of the residual sum of squares
            if best is None or gain > best[0]:
                best = (gain, q0, w, th)
    if best is None:
        return None
    _, q0, w, th = best
    contrib = local_columns(q, q0, w) @ th
    st = held_to_the_bar(y, contrib, nf, j, sigma, ne, 4, min_snr=min_snr)
    return None if st is None else {"q0": float(q0), "width": float(w), "amplitude": float(np.max(np.abs(contrib))), **st}


#: Knee widths of the load-sign probe, as fractions of the RMS of the joint's model torque.
SIGN_WIDTHS = (0.01, 0.03, 0.1, 0.3)


def load_sign_probe(rows, r: np.ndarray, nf: int, j: int, sigma: np.ndarray, ne=None,
                    min_snr: float | None = None) -> dict | None:
    """A torque in the **sign of the joint's load** on joint ``j``'s residual ``r`` (n, n_dof) [N·m]:
    ``θ tanh(τ_m/ε)``, ``τ_m`` the model's torque ``τ_measured − r``
    (:func:`hiro.analyses.diagnosis.core.model_load`, no measured noise in it), ``θ > 0``, ``ε`` the
    best of :data:`SIGN_WIDTHS` × RMS(τ_m) on the fit rows (two parameters), held to a candidate's
    bar. An actuator that delivers ``sign(u) max(|u| − δ, 0)`` of its command (a dead band, outside
    the vocabulary) leaves ``δ sign(τ)`` wherever the load is beyond the band; a law of the command
    itself fits the measured torque to itself (:mod:`hiro.analyses.diagnosis.effects.actuator`),
    a function of the model's torque does not, and is a probe, never named. Only on an actuated
    joint (a logged command that is not all zero). ``{"width", "amplitude", "snr", "delta_bic",
    "heldout_delta_loglik", "heldout_reduction"}`` or None."""
    from hiro.analyses.diagnosis.core import model_load

    if nf < 20 or len(r) - nf < 20 or not np.any(rows.tau[:, j] != 0):
        return None
    tm = model_load(rows, r, j)
    scale = float(np.sqrt(np.mean(tm[:nf] ** 2)))
    if not scale > 0:
        return None
    y = r[:, j]
    # θ > 0: the actuator gives less than its command, so the residual has the load's sign
    best = best_positive_fit(y, nf, ((f * scale, np.tanh(tm / (f * scale))) for f in SIGN_WIDTHS))
    if best is None:
        return None
    eps, th, g = best
    st = held_to_the_bar(y, th * g, nf, j, sigma, ne, 2, min_snr=min_snr)
    return None if st is None else {"width": eps, "amplitude": th, **st}
