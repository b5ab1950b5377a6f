"""A structure of the residual in the logged **command** ``u`` that no effect of the vocabulary has:
a step where the command changes sign.

An actuator dead band (the actuator gives ``sign(u) max(|u| − δ, 0)``) leaves
``r = sign(u) min(|u|, δ)`` in the inverse-dynamics residual: a step of ``2δ`` where ``u`` crosses
zero. It is outside the vocabulary on purpose (:mod:`hiro.analyses.diagnosis.effects.actuator`: a law
of the logged command of that shape fits the measured torque to itself), so it must come back
``unexplained``. Named causes take parts of it: a torque offset takes ``δ`` when the command is
mostly of one sign, a gain of the model's torque (a mass error, a sensor gain) the part that
follows ``u``; what none of them takes is the step at ``u = 0``: no law of the vocabulary is a
function of the sign of the command (friction jumps where the *velocity* changes sign, an offset
does not jump, a saturation acts at large ``|u|``).

:func:`command_step` tests for it on a joint's residual after the named causes: on the fit rows,
``r ≈ a + c u + f₁ s(q̇) + f₂ sign(q̇)`` (what a named offset, gain or friction may have left) with
and without a column ``sign(u)``; the step is **supported** when, as for a candidate cause
(:func:`hiro.analyses.diagnosis.core._eligible`), it lowers the fit BIC and the held-out
log-likelihood by :data:`hiro.analyses.diagnosis.core.BIC_MARGIN` (with the effective sample sizes
of coloured noise) and the held-out RMS by :data:`STEP_REDUCTION`, the command changing sign on at
least :data:`MIN_SIGN_ROWS` of each part's rows. As for every ``unexplained`` entry
(:data:`hiro.analyses.diagnosis.verdicts.STRUCTURED_RATIO`), the part of the held-out residual the
step predicts must be at least twice the noise scale: a step 20 % of a residual at the noise level
is not a residual "well above noise".
"""

from __future__ import annotations

import math

import numpy as np

#: Held-out RMS reduction the step column must add (a fifth: a clear structure, not a nibble).
STEP_REDUCTION = 0.2
#: Each part needs this many rows of each sign of the command (fewer: a step cannot be tested).
MIN_SIGN_ROWS = 10


def command_step(rows, r: np.ndarray, nf: int, j: int, n_eff: tuple[float, float] | None = None) -> dict | None:
    """The step of residual column ``j`` (n rows, fit rows first) where the command ``rows.tau[:, j]``
    changes sign: ``None`` when the command does not change sign in both parts, else a dict with
    the step ``2b`` [N·m] (``b`` the coefficient of ``sign(u)``), the fit ``delta_bic``, the held-out
    ``heldout_delta_loglik`` and ``heldout_reduction`` and ``supported`` (module docstring).
    ``n_eff``: effective sample sizes (fit, held-out) of the joint (the row counts when None)."""
    from hiro.analyses.diagnosis.core import BIC_MARGIN
    from hiro.analyses.diagnosis.effects import smooth_sign

    u = rows.tau[:, j]
    y = r[:, j]
    parts = (slice(0, nf), slice(nf, None))
    for p in parts:
        if min(int(np.sum(u[p] > 0)), int(np.sum(u[p] < 0))) < MIN_SIGN_ROWS:
            return None
    dq = rows.dq[:, j]
    B = np.column_stack([np.ones(len(y)), u, smooth_sign(dq), np.sign(dq)])
    S = np.column_stack([B, np.sign(u)])
    fit, held = [], []
    coef = None
    for A in (B, S):
        th = np.linalg.lstsq(A[:nf], y[:nf], rcond=None)[0]
        e = y - A @ th
        fit.append(float(e[:nf] @ e[:nf]) + 1e-300)
        held.append(float(e[nf:] @ e[nf:]) + 1e-300)
        coef = th
    n_f, n_h = (float(nf), float(len(y) - nf)) if n_eff is None else (float(n_eff[0]), float(n_eff[1]))
    d_bic = n_f * math.log(fit[1] / fit[0]) + math.log(max(2.0, n_f))
    d_ho = n_h * math.log(held[1] / held[0])
    red = 1.0 - math.sqrt(held[1] / held[0])
    ok = d_bic < -BIC_MARGIN and d_ho < -BIC_MARGIN and red >= STEP_REDUCTION
    return {"step": float(2 * coef[-1]), "delta_bic": d_bic, "heldout_delta_loglik": d_ho,
            "heldout_reduction": red, "supported": bool(ok)}


def command_step_entries(rows, r_ext: np.ndarray, nf: int, sigma: np.ndarray, joints: list[str],
                         skip: set[str], ne=None) -> list[dict]:
    """``unexplained`` entries (the keys of :func:`hiro.analyses.diagnosis.verdicts.unexplained`'s)
    for the joints not in ``skip`` whose residual ``r_ext`` (n, n_dof) [N·m] after the named causes
    has a supported step where the command changes sign (:func:`command_step`); ``sigma`` (n_dof,)
    [N·m]; ``ne``: effective sample sizes (fit (n_dof,), held-out (n_dof,)) or None."""
    from hiro.analyses.diagnosis.core import _main_frequency
    from hiro.analyses.diagnosis.verdicts import STRUCTURED_RATIO

    out = []
    for j, name in enumerate(joints):
        if name in skip or not np.any(rows.tau[:, j] != 0):
            continue
        st = command_step(rows, r_ext, nf, j, None if ne is None else (ne[0][j], ne[1][j]))
        if st is None or not st["supported"]:
            continue
        rh = r_ext[nf:, j]
        size = float(np.sqrt(np.mean(rh ** 2)))
        r2 = 1.0 - (1.0 - st["heldout_reduction"]) ** 2
        if math.sqrt(r2) * size < STRUCTURED_RATIO * float(sigma[j]):
            continue  # the step's part of the held-out residual is not above the noise (verdicts' rule)
        out.append({"where": name, "signal": "tau", "unit": "N m", "heldout_rms": size, "noise": float(sigma[j]),
                    "ratio": size / float(sigma[j]),
                    "ratio_fit_rows": float(np.sqrt(np.mean(r_ext[:nf, j] ** 2))) / float(sigma[j]),
                    "structure": {"sign(tau)": round(r2, 3)}, "correlation": {}, "strongest": "sign(tau)",
                    "heldout_r2": r2, "main_frequency_hz": _main_frequency(rows.t[nf:], rh),
                    "command_step": st,
                    "note": (f"the residual left by the named causes steps by {st['step']:.3g} N m where the "
                             f"command changes sign (held-out RMS {100 * st['heldout_reduction']:.0f} % lower with "
                             f"the step; an actuator dead band?); no candidate effect explains it")})
    return out
