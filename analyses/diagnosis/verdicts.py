"""The three verdicts of a diagnosis besides "no significant effect".

* **causes**: the effects named (:mod:`hiro.analyses.diagnosis.core`).
* **unexplained** (:func:`unexplained`): after the named causes, the held-out residual of a joint
  is still well above its noise plus the model's stated uncertainty (the caller passes
  ``√(σ² + σ_tol²)``, :mod:`hiro.analyses.diagnosis.tolerance`) *and* has structure: a
  piecewise-constant function of one state variable (``q``, ``q̇``, ``q̈``, ``τ``, ``q`` per
  direction of motion, ``q`` in narrow equal-width bins), or a sinusoid in time
  (:func:`periodic_in_time_r2`), learned on the fit rows, predicts a significant part of the
  held-out residual (R² above :data:`UNEXPLAINED_R2` and above chance for the effective sample size;
  the residual :data:`UNEXPLAINED_RATIO` x the scale, or its predicted part :data:`STRUCTURED_RATIO`
  x). Coloured noise of the same size has no such structure (it does not repeat with the state or
  in time), an effect outside the vocabulary has. The entry says where, how large (RMS, ratio to
  the noise), against which variable the structure is (held-out R² per variable) and the main
  frequency. A named cause that acts only on such a joint and explains less than
  :data:`PARTIAL_REDUCTION` of it is moved into the entry (:func:`partial_causes`, ``partly_fitted_by``).
* **ambiguous** (:func:`ambiguous_swaps`, and the output-error sets of
  :mod:`hiro.analyses.diagnosis.output_error`): a different explanation fits the data as well (fit BIC within
  :data:`AMBIGUOUS_BIC`, held-out RMS within :data:`AMBIGUOUS_HELDOUT`); both are listed with their
  evidence and the experiment that would separate them (:func:`separating_experiment`).
"""

from __future__ import annotations

import math

import numpy as np

#: A joint's held-out residual RMS above this multiple of its noise scale may be unexplained.
UNEXPLAINED_RATIO = 3.0
#: Held-out R² of the best one-variable structure for an ``unexplained`` verdict (and at least
#: :data:`R2_CHANCE` x bins / n_eff, what chance gives).
UNEXPLAINED_R2 = 0.2
R2_CHANCE = 4.0
#: ... or, below UNEXPLAINED_RATIO, when the part that the structure predicts on held-out rows
#: (``√R²`` x the residual's RMS) is at least this multiple of the noise.
STRUCTURED_RATIO = 2.0
N_BINS = 12
#: Above this multiple of the noise the held-out residual is unexplained whatever its structure
#: (the noise scale already accounts for coloured noise, :func:`hiro.analyses.diagnosis.core.noise_model`;
#: the caller may give a larger scale for this test alone, ``sigma_strong`` of :func:`unexplained_entry`).
UNEXPLAINED_STRONG = 4.0
#: Fine position bins (a cogging or cable ripple of short period).
N_FINE_BINS = 48
AMBIGUOUS_BIC = 10.0
AMBIGUOUS_HELDOUT = 0.05

#: What each effect depends on, used to say which experiment separates two explanations.
DEPENDS = {
    "coulomb_friction": "the direction of motion", "viscous_friction": "the speed",
    "stribeck_friction": "the speed at low speed", "position_dependent_friction": "the position and direction",
    "load_dependent_friction": "the load torque and direction", "friction_asymmetry": "the direction of motion",
    "torque_offset": "nothing (a constant)", "position_dependent_torque": "the position",
    "armature": "the acceleration", "mass_error": "gravity and acceleration through the posture",
    "encoder_offset": "gravity through the posture", "backlash": "the sign of the load",
    "transmission_compliance": "the load torque", "time_delay": "the rate of change of the torque",
    "sensor_bias": "nothing in the sensor frame", "sensor_scale": "the contact force",
    "cogging_torque": "the position, periodically",
    "torque_sensor_gain": "the whole torque the joint transmits",
    "torque_saturation": "the size of the commanded torque (beyond a level)",
}
_PAIRS = {
    frozenset({"armature", "position_dependent_torque"}):
        "excite at two or more frequencies (or swings of clearly different amplitude): an inertia "
        "scales with ω², a spring does not",
    frozenset({"armature", "mass_error"}):
        "move the joint in postures where gravity loads the link differently (or against a known payload)",
    frozenset({"torque_offset", "encoder_offset"}):
        "hold or swing the joint about postures where gravity's gradient differs (an encoder offset "
        "scales with it, a torque offset does not)",
    frozenset({"mass_error", "torque_sensor_gain"}):
        "check the torque sensor against a calibrated reference, or add a known payload: a gain "
        "scales every torque of the joint, a mass error only the link's inertia and weight",
    frozenset({"coulomb_friction", "torque_offset"}):
        "move in both directions over the same range of q",
    frozenset({"coulomb_friction", "viscous_friction"}):
        "move at several constant speeds in both directions",
    frozenset({"torque_saturation", "torque_sensor_gain"}):
        "command torques of clearly different sizes: a saturation only cuts the large ones, a gain scales all",
    frozenset({"position_dependent_torque", "torque_offset"}):
        "cover a wider range of q",
    frozenset({"friction_asymmetry", "torque_offset"}):
        "hold the joint at rest under a known command (an offset acts at rest, a friction does not)",
}


def separating_experiment(a: set[str], b: set[str]) -> str:
    """A sentence: what experiment would tell the causes ``a`` from the causes ``b`` apart."""
    da, db = sorted(a - b), sorted(b - a)
    for x in da:
        for y in db:
            s = _PAIRS.get(frozenset({x, y}))
            if s:
                return s
    if da and db:
        return (f"an experiment where {', '.join(DEPENDS.get(x, x) for x in da)} ({', '.join(da)}) and "
                f"{', '.join(DEPENDS.get(y, y) for y in db)} ({', '.join(db)}) vary independently")
    return "a longer or richer excitation of the joints involved"


def _bins(x: np.ndarray, n: int, uniform: bool = False) -> np.ndarray:
    """Bin edges: quantiles of ``x`` (equal counts) or, ``uniform``, equal widths over its range
    (a local effect in q, a detent, falls in narrow bins wherever the joint passes it fast)."""
    if uniform:
        return np.linspace(float(np.min(x)), float(np.max(x)), n + 1)
    edges = np.unique(np.quantile(x, np.linspace(0, 1, n + 1)))
    return edges


def _binned_r2(xf, rf, xh, rh, n_bins=N_BINS, by=None, uniform: bool = False) -> tuple[float, int]:
    """Held-out R² of a piecewise-constant prediction of ``r`` from ``x`` (bin means on the fit
    rows); ``by`` (fit, held) splits the bins further (direction of motion). Returns (R², bins)."""
    if np.std(xf) == 0:
        return 0.0, 1
    edges = _bins(xf, n_bins, uniform)
    if len(edges) < 3:
        return 0.0, 1
    bf = np.clip(np.searchsorted(edges, xf, side="right") - 1, 0, len(edges) - 2)
    bh = np.clip(np.searchsorted(edges, xh, side="right") - 1, 0, len(edges) - 2)
    nb = len(edges) - 1
    if by is not None:
        bf = bf + nb * by[0]
        bh = bh + nb * by[1]
        nb *= 2
    sums = np.bincount(bf, rf, nb)
    cnt = np.bincount(bf, None, nb)
    mean = np.where(cnt >= 5, sums / np.maximum(cnt, 1), 0.0)
    # only held-out rows inside the range the fit rows cover, in a bin they populate
    inside = (xh >= xf.min()) & (xh <= xf.max()) & (cnt[bh] >= 5)
    if inside.sum() < max(20, 0.2 * len(xh)):
        return 0.0, nb
    pred = mean[bh][inside]
    y = rh[inside]
    den = float(np.sum(y * y))
    if den <= 0:
        return 0.0, nb
    return 1.0 - float(np.sum((y - pred) ** 2)) / den, nb


def structure_r2(rows, r: np.ndarray, nf: int, j: int) -> dict:
    """Held-out R² of the residual column ``j`` against ``q, dq, ddq, tau`` and ``q`` per direction;
    ``tau`` is the model's torque ``τ_measured − r`` (:func:`hiro.analyses.diagnosis.core.model_load`),
    not the measured one, whose noise is the residual's own."""
    from hiro.analyses.diagnosis.core import model_load

    d = rows
    rf, rh = r[:nf, j], r[nf:, j]
    out = {}
    load = model_load(d, r, j)  # the model's torque, not the measured one
    for name, x in (("q", d.q[:, j]), ("dq", d.dq[:, j]), ("ddq", d.ddq[:, j]), ("tau", load)):
        out[name] = _binned_r2(x[:nf], rf, x[nf:], rh)
    if nf >= 10 * N_FINE_BINS:
        out["q (fine bins)"] = _binned_r2(d.q[:nf, j], rf, d.q[nf:, j], rh, n_bins=N_FINE_BINS, uniform=True)
    s = (d.dq[:, j] > 0).astype(int)
    out["q per direction"] = _binned_r2(d.q[:nf, j], rf, d.q[nf:, j], rh, by=(s[:nf], s[nf:]))
    full_t = getattr(d, "full_t", None)  # (the whole series: a Data; a bare table of rows has none)
    if full_t is not None and len(full_t) == len(d.full_q) and len(full_t) > 1:
        from hiro.analyses.diagnosis.probes import since_reversal

        u, up = since_reversal(d.full_t, d.full_q[:, j], d.full_dq[:, j], d.t)
        out["q since reversal"] = _binned_r2(u[:nf], rf, u[nf:], rh, by=(up[:nf], up[nf:]))
    out["t (periodic)"] = periodic_in_time_r2(d.t[:nf], rf, d.t[nf:], rh)
    return out


#: Frequencies [Hz] searched for a residual periodic in time: from :data:`F_TIME_MIN` (below it
#: live the excitation's motion and the slow drift of a coloured noise, which a split into blocks
#: would let a sinusoid interpolate) to a quarter of the sampling rate, at most :data:`F_TIME_MAX`.
F_TIME_MIN, F_TIME_MAX = 2.0, 50.0
#: Above this many frequencies on the grid (a long log) the search starts from the periodogram's peak.
MAX_FREQ_GRID = 1000


def best_sinusoid(t: np.ndarray, y: np.ndarray):
    """The sinusoid in time ``a sin 2πft + b cos 2πft + c`` that best fits ``y(t)`` (least squares),
    ``f`` on a grid of 1/(4 T) over :data:`F_TIME_MIN`-:data:`F_TIME_MAX` (at most a quarter of the
    sampling rate); a callable ``t -> prediction``, or None when the data are too short."""
    if len(t) < 20:
        return None
    dt = float(np.median(np.diff(np.sort(t))))
    span = float(np.ptp(t))
    if dt <= 0 or span <= 0:
        return None
    f_hi = min(F_TIME_MAX, 0.25 / dt)
    if f_hi <= F_TIME_MIN:
        return None
    freqs = np.arange(F_TIME_MIN, f_hi, 1.0 / (4.0 * span))
    yc0 = y - y.mean()
    if len(freqs) > MAX_FREQ_GRID:
        # a long log: the grid of 1/(4 T) would be large; take the periodogram's peak of the
        # series on a uniform grid (rows placed at their time, gaps left at zero) and fit the
        # sinusoid on the grid of 1/(4 T) around it only
        n = int(min(2 ** 22, np.ceil(span / dt) + 1))
        u = np.zeros(n)
        np.add.at(u, np.clip(np.round((t - t.min()) / dt).astype(int), 0, n - 1), yc0)
        spec = np.abs(np.fft.rfft(u))
        fq = np.fft.rfftfreq(n, dt)
        band = (fq >= F_TIME_MIN) & (fq <= f_hi)
        if not band.any():
            return None
        f0 = float(fq[band][np.argmax(spec[band])])
        step = 1.0 / (4.0 * span)
        freqs = f0 + step * np.arange(-8, 9)
        freqs = freqs[(freqs >= F_TIME_MIN) & (freqs <= f_hi)]
    S, C = np.sin(2 * np.pi * np.outer(freqs, t)), np.cos(2 * np.pi * np.outer(freqs, t))
    S -= S.mean(axis=1, keepdims=True)
    C -= C.mean(axis=1, keepdims=True)
    a, b, c = np.sum(S * S, 1), np.sum(S * C, 1), np.sum(C * C, 1)
    ys, yc = S @ yc0, C @ yc0
    det = a * c - b * b
    ok = det > 1e-12 * np.maximum(a * c, 1e-300)
    xs = np.where(ok, (c * ys - b * yc) / np.where(ok, det, 1), 0.0)
    xc = np.where(ok, (a * yc - b * ys) / np.where(ok, det, 1), 0.0)
    k = int(np.argmax(xs * ys + xc * yc))
    f, A, B = float(freqs[k]), float(xs[k]), float(xc[k])
    c0 = float(np.mean(y - A * np.sin(2 * np.pi * f * t) - B * np.cos(2 * np.pi * f * t)))

    def predict(tt):
        return A * np.sin(2 * np.pi * f * tt) + B * np.cos(2 * np.pi * f * tt) + c0
    predict.frequency = f
    return predict


def periodic_in_time_r2(tf, rf, th, rh) -> tuple[float, int]:
    """Held-out R² of a sinusoid in **time** (:func:`best_sinusoid` on the fit rows, scored on the
    held-out rows: a torque disturbance periodic in time, unrelated to the motion, repeats there;
    noise does not). Returns (R², 3)."""
    if len(th) < 20:
        return 0.0, 3
    pred = best_sinusoid(tf, rf)
    if pred is None:
        return 0.0, 3
    yh = rh - float(np.mean(rf))
    den = float(np.sum(yh * yh))
    if den <= 0:
        return 0.0, 3
    return 1.0 - float(np.sum((rh - pred(th)) ** 2)) / den, 3


def unexplained(rows, r_ext: np.ndarray, nf: int, sigma: np.ndarray, joints: list[str],
                n_eff_held: np.ndarray | None = None, sigma_strong: np.ndarray | None = None) -> list[dict]:
    """The ``unexplained`` entries (module docstring) of the extended model's residual ``r_ext``."""
    out = []
    for j, name in enumerate(joints):
        e = unexplained_entry(rows, r_ext, nf, sigma, j, name, n_eff_held, sigma_strong=sigma_strong)
        if e is not None:
            out.append(e)
    return out


def unexplained_entry(rows, r_ext: np.ndarray, nf: int, sigma: np.ndarray, j: int, name: str,
                      n_eff_held: np.ndarray | None = None, *, note: str | None = None,
                      sigma_strong: np.ndarray | None = None) -> dict | None:
    """Joint ``j``'s ``unexplained`` entry of the residual ``r_ext`` (n, n_dof) [N·m], or None when
    the residual there is noise (module docstring). ``note``: the entry whatever the thresholds,
    with this reason (a named law that did not carry to the held-out rows,
    :func:`hiro.analyses.diagnosis.core.not_carried`). ``sigma_strong`` (n_dof,) [N·m]: the scale
    of the test without structure (:data:`UNEXPLAINED_STRONG`) where it is larger than ``sigma``."""
    from hiro.analyses.diagnosis.core import _main_frequency, model_load

    rh = r_ext[nf:, j]
    if len(rh) < 20:
        return None
    size = float(np.sqrt(np.mean(rh ** 2)))
    ratio = size / float(sigma[j])
    ratio_fit = float(np.sqrt(np.mean(r_ext[:nf, j] ** 2))) / float(sigma[j])
    if note is None and ratio < STRUCTURED_RATIO and ratio_fit < UNEXPLAINED_STRONG:
        return None
    st = structure_r2(rows, r_ext, nf, j)
    n_eff = float(n_eff_held[j]) if n_eff_held is not None else float(len(rh))
    best = max(st, key=lambda k: st[k][0])
    r2, nb = st[best]
    # out of sample, chance gives R² < 0 with a spread of about √(2 bins)/n_eff
    # structured: the held-out R² is well above chance, and either the residual is
    # UNEXPLAINED_RATIO x the noise or its predictable part alone is STRUCTURED_RATIO x the noise
    structured = (r2 >= max(UNEXPLAINED_R2, R2_CHANCE * math.sqrt(2 * nb) / max(n_eff, 1.0))
                  and (ratio >= UNEXPLAINED_RATIO or math.sqrt(max(r2, 0.0)) * ratio >= STRUCTURED_RATIO))
    # without structure the size is the only evidence: against the larger scale when two are given
    strong = max(float(sigma[j]), float(sigma_strong[j])) if sigma_strong is not None else float(sigma[j])
    if note is None and not structured and max(ratio, ratio_fit) * float(sigma[j]) < UNEXPLAINED_STRONG * strong:
        return None
    corr = {}
    load = model_load(rows, r_ext, j)[nf:]  # the model's torque, not the measured one
    for nm, x in (("q", rows.q[nf:, j]), ("dq", rows.dq[nf:, j]), ("ddq", rows.ddq[nf:, j]),
                  ("tau", load), ("|tau|", np.abs(load)), ("t", rows.t[nf:])):
        if np.std(x) > 0 and np.std(rh) > 0:
            corr[nm] = round(float(np.corrcoef(x, rh)[0, 1]), 3)
    if note is None:
        note = (f"the residual left by the named causes is {ratio:.1f} x the noise and a function "
                f"of {best} predicts {100 * r2:.0f} % of it on held-out rows" if structured else
                f"the residual left by the named causes is {max(ratio, ratio_fit):.1f} x the noise on the "
                f"{'held-out' if ratio >= ratio_fit else 'fit'} rows and does not repeat on the "
                f"{'fit' if ratio >= ratio_fit else 'held-out'} rows (it shows where one part goes "
                f"beyond the other)") + "; no candidate effect explains it"
    return {"where": name, "signal": "tau", "unit": "N m", "heldout_rms": size, "noise": float(sigma[j]),
            "ratio": ratio, "ratio_fit_rows": ratio_fit, "structure": {k: round(v[0], 3) for k, v in st.items()},
            "correlation": corr, "strongest": best if structured else
            max(corr, key=lambda k: abs(corr[k]), default="-"), "heldout_r2": r2,
            "main_frequency_hz": _main_frequency(rows.t[nf:], rh), "note": note}


#: A cause on a joint left ``unexplained`` that cuts that joint's held-out residual by less than
#: this is moved into the unexplained entry (it fits a part of something it does not describe);
#: one that removes most of it (a Coulomb friction whose sharp sign the smooth law rounds off)
#: stays named beside the unexplained rest.
PARTIAL_REDUCTION = 0.8


def partial_causes(causes, unexpl: list[dict], joints: list[str]) -> list:
    """The named causes that act only on joints reported ``unexplained`` and explain less than
    :data:`PARTIAL_REDUCTION` of their held-out residual: a cause must leave its joint's residual
    unstructured (at the noise and the model's tolerance) or remove most of it; one that leaves a
    structured residual it explains only in part fits something it does not describe."""
    bad = {u["where"] for u in unexpl}
    out = []
    for c in causes:
        vis = [joints[i] for i in (c.visible if c.visible is not None else [])]
        on = set(vis) or {c.where}
        red = c.evidence.get("heldout_reduction", 1.0)
        if on <= bad and red is not None and red < PARTIAL_REDUCTION:
            out.append(c)
    return out


def _swap_base(fitter, causes, r: np.ndarray, nf: int):
    """What a swap of one named cause is measured against: ``(resid, base_cs, cur, k, bic0)`` with
    ``resid(cs)`` the residual (n, n_dof) [N·m] and θs of the candidates ``cs`` refitted jointly,
    ``base_cs`` the named causes' candidates, ``cur`` their residual, ``k`` their parameter count
    and ``bic0`` the fit rows' BIC."""
    from hiro.analyses.diagnosis.core import _total

    n_dof = r.shape[1]

    def resid(cs):
        ths = fitter.solve(cs)
        out = r.copy()
        for c, th in zip(cs, ths):
            out -= fitter.contribution(c, th, n_dof)
        return out, ths

    base_cs = [c.cand for c in causes]
    cur, _ = resid(base_cs)
    k = sum(c.n_params for c in base_cs)
    bic0, _ = _total(cur, nf, k, fitter.ne)
    return resid, base_cs, cur, k, bic0


def ambiguous_swaps(fitter, ctx, cands, causes, r: np.ndarray, nf: int, sigma: np.ndarray) -> list[dict]:
    """For each named cause, another candidate on its joints that explains the data as well when
    put in its place (joint refit): fit BIC within :data:`AMBIGUOUS_BIC`, held-out weighted RMS
    within :data:`AMBIGUOUS_HELDOUT`. Cheap: linear refits on the first-order regressors."""
    from hiro.analyses.diagnosis.core import _family, _plausible_all, _snr, _total, MIN_SNR

    if not causes or any(c.cand is None for c in causes):
        return []
    n_dof = r.shape[1]
    resid, base_cs, cur, k, bic0 = _swap_base(fitter, causes, r, nf)
    w = 1.0 / sigma
    out = []
    for i, c in enumerate(causes):
        cols = c.cand.cols
        h0 = float(np.sqrt(np.mean((cur[nf:][:, cols] * w[cols]) ** 2)))
        best = None
        for x in cands:
            if x is c.cand or any(x is y for y in base_cs) or not len(np.intersect1d(x.cols, cols)):
                continue
            if x.where == c.where and _family(x.effect) == _family(c.effect):
                continue  # a law of the same family: the parsimony rule decides, not an ambiguity
            cs = list(base_cs)
            cs[i] = x
            new, ths = resid(cs)
            if not _plausible_all(ctx, cs, ths):
                continue
            if _snr(fitter.contribution(x, ths[i], n_dof)[:nf], sigma) < MIN_SNR:
                continue
            bic, _ = _total(new, nf, k - c.cand.n_params + x.n_params, fitter.ne)
            h = float(np.sqrt(np.mean((new[nf:][:, cols] * w[cols]) ** 2)))
            if bic <= bic0 + AMBIGUOUS_BIC and h <= (1 + AMBIGUOUS_HELDOUT) * h0 and (best is None or bic < best[0]):
                best = (bic, x, h)
        if best is not None:
            bic, x, h = best
            out.append({"kept": [{"effect": c.effect, "where": c.where}],
                        "alternative": [{"effect": x.effect, "where": x.where}],
                        "evidence": {"delta_bic": bic - bic0, "heldout_wrms_kept": h0, "heldout_wrms_alternative": h},
                        "separating_experiment": separating_experiment({c.effect}, {x.effect})})
    return out


def ambiguous_hump(fitter, ctx, cands, causes, r: np.ndarray, nf: int, sigma: np.ndarray) -> list[dict]:
    """A named Coulomb friction that a Stribeck friction at its joint explains as well on the
    held-out rows while the fit rows support the hump: ``ambiguous``, with the experiment that
    separates them.

    The hump lives at ``|q̇| ≲ v_s``, which a joint crosses in a few milliseconds at a reversal:
    within one window of the acceleration filter (:mod:`hiro.analyses.diagnosis.filtered`), where
    the filtered velocity is itself uncertain by a few 10 mrad/s. Then the hump can be seen (the
    Stribeck law in the Coulomb law's place lowers the fit BIC by more than :data:`BIC_MARGIN`,
    its hump's contribution reaches the noise ``sigma`` [N·m] on the fit rows) without the held-out
    rows confirming or refuting it (held-out weighted RMS within :data:`AMBIGUOUS_HELDOUT` of the
    Coulomb law's): the data cannot choose, and the parsimony rule alone would silently say Coulomb.
    A slow sweep at constant speeds below ``v_s`` separates them (the friction there is ``f_s``,
    not ``f_c``). ``r`` (n, n_dof) [N·m], fit rows first (``nf``)."""
    from hiro.analyses.diagnosis.core import BIC_MARGIN, _plausible_all, _total

    if not causes or any(c.cand is None for c in causes):
        return []
    n_dof = r.shape[1]
    resid, base_cs, cur, k, bic0 = _swap_base(fitter, causes, r, nf)
    w = 1.0 / sigma
    out = []
    for i, c in enumerate(causes):
        if c.effect != "coulomb_friction":
            continue
        cols = c.cand.cols
        h0 = float(np.sqrt(np.mean((cur[nf:][:, cols] * w[cols]) ** 2)))
        best = None
        for x in cands:
            if x.effect != "stribeck_friction" or x.where != c.where:
                continue
            cs = list(base_cs)
            cs[i] = x
            new, ths = resid(cs)
            if not _plausible_all(ctx, cs, ths):
                continue
            hump = np.zeros((nf, n_dof))
            hump[:, x.cols] = x.phi[:nf, :, 1] * ths[i][1]
            if float(np.max(np.sqrt(np.mean(hump[:, cols] ** 2, axis=0)) / sigma[cols])) < 1.0:
                continue  # the hump does not reach the noise
            bic, _ = _total(new, nf, k - c.cand.n_params + x.n_params, fitter.ne)
            h = float(np.sqrt(np.mean((new[nf:][:, cols] * w[cols]) ** 2)))
            if bic < bic0 - BIC_MARGIN and h <= (1 + AMBIGUOUS_HELDOUT) * h0 and (best is None or bic < best[0]):
                best = (bic, x, h, ths[i])
        if best is not None:
            bic, x, h, th = best
            vs = x.hyper["v_s"]
            out.append({"kept": [{"effect": c.effect, "where": c.where}],
                        "alternative": [{"effect": x.effect, "where": x.where,
                                         "params": {"f_c": float(th[0]), "f_s": float(th[0] + th[1]), "v_s": vs}}],
                        "evidence": {"delta_bic": bic - bic0, "heldout_wrms_kept": h0, "heldout_wrms_alternative": h},
                        "separating_experiment": (
                            f"a slow sweep of {c.where} at several constant speeds below {vs:g} rad/s in both "
                            f"directions: a Stribeck friction rises toward f_s there, a Coulomb friction stays at f_c")})
    return out


def ambiguous_sets(kept: list, alternatives: list[dict]) -> list[dict]:
    """The output-error alternatives (:func:`hiro.analyses.diagnosis.output_error._decide`) as ``ambiguous`` entries."""
    out = []
    ks = {c.effect for c in kept}
    for a in alternatives:
        alt = {c["effect"] for c in a["causes"]}
        out.append({"kept": [{"effect": c.effect, "where": c.where} for c in kept],
                    "alternative": [{"effect": c["effect"], "where": c["where"], "params": c["params"]}
                                    for c in a["causes"]],
                    "evidence": {"heldout_rms_kept": a["heldout_rms_kept"], "heldout_rms_alternative": a["heldout_rms"],
                                 "unit": "rad", "delta_bic_eff": a["delta_bic_eff"]},
                    "separating_experiment": separating_experiment(ks, alt)})
    return out


def verdicts(causes, unexpl, ambig) -> list[str]:
    """Which verdicts apply: any of ``causes``, ``unexplained``, ``ambiguous``; else
    ``["no significant effect"]``."""
    out = [v for v, x in (("causes", causes), ("unexplained", unexpl), ("ambiguous", ambig)) if x]
    return out or ["no significant effect"]
