"""``hiro diagnose``: what the simulation gets wrong, the cause, the extended model, the gain.

Pipeline (one function, :func:`diagnose`, that the CLI, the tests and the benchmark call):

1. **Load** the log (validated against the model, :mod:`hiro.logfile`) and the model
   (:func:`analyses.diagnosis.replay.resolve_model`).
2. **Replay** the nominal model (:mod:`analyses.diagnosis.replay`): inverse-dynamics residual
   ``r = τ_meas − τ_ID`` (n, n_dof) [N·m] on the fit and held-out rows, forward simulation error
   [rad], model-implied sensor forces [N].
3. **Noise and screening.** Per joint a noise scale ``σ_j`` from first differences of the fit
   residual (``σ = 1.4826 MAD(Δr) / √2``, robust to the few jumps of friction), at least
   :data:`RESOLUTION` (0.3 %) of the joint's model torque RMS (the replay's own resolution) and
   :data:`EFFORT_RESOLUTION` (0.05 %) of its effort limit (a torque measurement's resolution); a joint is
   *screened* (gets the expensive candidates) when its residual RMS exceeds
   :data:`SCREEN_RATIO` σ_j; a sensor when one of its own joints is screened.
4. **Name the cause.** Greedy forward selection over the candidates of :mod:`analyses.diagnosis.effects`.
   A candidate ``r[:, cols] ≈ Φ θ`` is fitted by weighted least squares (weights ``1/σ_j``) on the
   fit rows, on the residual left by the causes already chosen. Its score is the BIC change of the
   per-joint Gaussian likelihood on the fit rows::

       ΔBIC = Σ_{j ∈ cols} n_fit ln(RSS_j,new / RSS_j,old) + k ln n_fit

   It is eligible when ``ΔBIC < −BIC_MARGIN``, the same likelihood change on the **held-out** rows
   is below ``−BIC_MARGIN`` too, the held-out weighted RMS of its joints drops by at least
   :data:`MIN_REDUCTION`, its contribution reaches :data:`MIN_SNR` (1.5) times the noise on
   at least one joint, and its parameters are physically plausible. The eligible candidate with
   the best **held-out** score ``Σ_j n_ho ln(RSS_j,new/RSS_j,old) + k ln n_ho`` is taken; all chosen causes are then re-fitted jointly; at most one effect of
   each family (friction law, torque offset/spring, position sensor) per place, a better member
   of the family replaces a worse, and a simpler member wins when its held-out RMS is within
   :data:`SIMPLER_TOLERANCE` (10 %) of the best one's (parsimony); replacing a chosen law by a
   richer one of its family needs :data:`UPGRADE_REDUCTION` (10 %) more held-out reduction. The loop stops when nothing is eligible: "no significant
   effect" is a valid answer. A final backward pass drops a cause whose removal does not worsen
   the fit BIC.
5. **Extend the model**: each cause is applied to a fresh DART skeleton (damping, Coulomb friction,
   armature, link inertia, extra torque terms, position/force/timing sensor models) and the log is
   replayed again (inverse dynamics and forward simulation).
6. **Gain**: held-out RMS before/after. The headline signal is the forward-simulated position
   [rad] when every analysed torque is zero (a passive free swing), else the joint torque [N·m] on
   the joints where a cause shows (its contribution reaches the joint's noise; all joints when
   there is no cause).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hiro.analyses.diagnosis.effects import BY_NAME, LIBRARY, Candidate, Context
from hiro.analyses.diagnosis.effects.base import pinned
from hiro.analyses.diagnosis.replay import MAX_ROWS, Data, Replay, prepare, progress, resolve_model, rms, sg_window
from hiro.analyses.diagnosis.stick import held_masks, held_rows, mask_held, stick_notes, stick_residual
from hiro.errors import HiroInputError
from hiro.logfile import Log, check_against_model, read_log

FORMAT = "hiro-diagnosis/1"
BIC_MARGIN = 10.0
MIN_REDUCTION = 0.05
SCREEN_RATIO = 1.4
RESOLUTION = 0.003
EFFORT_RESOLUTION = 5e-4
MAX_CAUSES = 4
SIMPLER_TOLERANCE = 0.10
MIN_SNR = 1.5
UPGRADE_REDUCTION = 0.10
FAMILIES = {
    "friction": {"coulomb_friction", "stribeck_friction", "position_dependent_friction", "friction_asymmetry",
                 "load_dependent_friction"},
    "offset": {"torque_offset", "position_dependent_torque"},
    "qsensor": {"encoder_offset", "backlash", "transmission_compliance"},
}


def _family(effect: str) -> str:
    for fam, members in FAMILIES.items():
        if effect in members:
            return fam
    return effect


@dataclass
class Cause:
    """A named cause: the JSON fields plus what the fit needs (``cand``, ``theta``)."""

    effect: str
    where: str
    params: dict
    evidence: dict
    gain: dict = field(default_factory=dict)
    cand: Candidate | None = None
    theta: np.ndarray | None = None
    visible: np.ndarray | None = None
    std_error: dict = field(default_factory=dict)  # per parameter [its unit] (hiro.analyses.diagnosis.uncertainty)

    def to_json(self) -> dict:
        from hiro.analyses.diagnosis.effects import param_unit

        return {"effect": self.effect, "where": self.where, "params": self.params,
                "units": {k: param_unit(self.effect, k) for k in self.params}, "std_error": self.std_error,
                "evidence": self.evidence, "gain": self.gain}


@dataclass
class Diagnosis:
    """The result of :func:`diagnose` (``to_json()`` is the ``hiro-diagnosis/1`` document)."""

    log: str
    model: str
    joints: list[str]
    nominal: dict
    causes: list[Cause]
    extended: dict
    gain: dict
    info: dict
    series: dict = field(default_factory=dict)  # arrays for the plots (not in the JSON)
    verdicts: list = field(default_factory=list)  # of "causes", "unexplained", "ambiguous" / "no significant effect"
    unexplained: list = field(default_factory=list)  # hiro.analyses.diagnosis.verdicts.unexplained
    ambiguous: list = field(default_factory=list)  # hiro.analyses.diagnosis.verdicts.ambiguous_*

    def to_json(self) -> dict:
        return {"format": FORMAT, "log": self.log, "model": self.model, "verdicts": self.verdicts,
                "nominal": self.nominal, "causes": [c.to_json() for c in self.causes],
                "unexplained": self.unexplained, "ambiguous": self.ambiguous,
                "extended": self.extended, "gain": self.gain, "info": self.info}

    def names(self) -> set[tuple[str, str]]:
        return {(c.effect, c.where) for c in self.causes}


def noise_scale(r: np.ndarray, tau_model: np.ndarray | None = None, effort: np.ndarray | None = None) -> np.ndarray:
    """Per-column noise scale of a residual (n, m) [N·m]: ``1.4826 MAD(Δr)/√2``, floored at the
    replay's own resolution, :data:`RESOLUTION` × RMS of the model torque (filtering and time
    discretisation leave residuals of that order even on noise-free simulated data), and at a
    torque resolution of :data:`EFFORT_RESOLUTION` × the joint's effort limit (when finite)."""
    raw, floor = noise_floor(r, tau_model, effort)
    return np.maximum(raw, floor)


def noise_floor(r: np.ndarray, tau_model: np.ndarray | None = None,
                effort: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The two parts of :func:`noise_scale` (m,) [N·m]: the difference-based scale
    ``1.4826 MAD(Δr)/√2`` held at the torque measurement's resolution (:data:`EFFORT_RESOLUTION`
    × the effort limit, a quantum of each sample, like the differences' noise) and at 1e-3 of the
    residual's RMS; and the replay's resolution (:data:`RESOLUTION` × the model torque's RMS,
    0 without ``tau_model``), a level of the residual itself (what filtering and time
    discretisation leave on noise-free data), not a scale of its differences."""
    d = np.diff(r, axis=0)
    mad = np.median(np.abs(d - np.median(d, axis=0)), axis=0)
    s = np.maximum(1.4826 * mad / math.sqrt(2), 1e-9 + 1e-3 * np.sqrt(np.mean(r * r, axis=0)))
    if effort is not None:
        s = np.maximum(s, EFFORT_RESOLUTION * np.where(np.isfinite(effort), effort, 0.0))
    level = np.zeros(r.shape[1])
    if tau_model is not None:
        level = RESOLUTION * np.sqrt(np.mean(tau_model * tau_model, axis=0))
    return s, level


class _Fitter:
    """Weighted least squares of candidates on a residual split into fit (first ``nf`` rows) and held-out."""

    def __init__(self, r: np.ndarray, nf: int, sigma: np.ndarray, ne=None):
        self.r0 = r
        self.nf = nf
        self.sigma = sigma
        self.ne = ne  # (n_eff fit, n_eff held-out) per joint, see effective_sizes

    def solve(self, cands: list[Candidate], r: np.ndarray | None = None,
              at: list[np.ndarray] | None = None, bounded: bool = True) -> list[np.ndarray]:
        """Joint weighted LS of ``cands`` on the fit rows of ``r`` (default the nominal residual),
        within each candidate's physical bounds; ``at``: current parameters, the unknowns are then
        the steps from them (a Gauss-Newton step, bounds shifted by ``−at``)."""
        r = self.r0 if r is None else r
        nf = self.nf
        sizes = [c.phi.shape[2] for c in cands]
        if not cands:
            return []
        # only the joint columns the candidates touch enter the problem
        touched = np.unique(np.concatenate([np.asarray(c.cols, int) for c in cands]))
        pos = {int(j): i for i, j in enumerate(touched)}
        ncol = len(touched)
        X = np.zeros((nf, ncol, sum(sizes)))
        o = 0
        for c, k in zip(cands, sizes):
            X[:, [pos[int(j)] for j in c.cols], o:o + k] += c.phi[:nf]
            o += k
        w = 1.0 / self.sigma[touched]
        Xw = (X * w[None, :, None]).reshape(nf * ncol, -1)
        yw = (r[:nf][:, touched] * w[None, :]).reshape(-1)
        lb = np.concatenate([c.lb if c.lb is not None else np.full(k, -np.inf) for c, k in zip(cands, sizes)])
        ub = np.concatenate([c.ub if c.ub is not None else np.full(k, np.inf) for c, k in zip(cands, sizes)])
        if at is not None:
            shift = np.concatenate([np.asarray(a, float) for a in at])
            lb, ub = lb - shift, ub - shift
        used = np.flatnonzero(np.abs(Xw).sum(axis=0) > 0)
        theta = np.zeros(Xw.shape[1])
        if len(used):
            scale = np.sqrt(np.mean(Xw[:, used] ** 2, axis=0))
            A = Xw[:, used] / scale
            sol = np.linalg.lstsq(A, yw, rcond=None)[0]
            lo, hi = lb[used] * scale, ub[used] * scale
            if bounded and (np.any(sol < lo) or np.any(sol > hi)):
                # the unconstrained optimum leaves the physical range: bounded least squares, on
                # the QR-reduced problem min ||R x − Qᵀy|| (the same minimiser, k rows)
                from scipy.optimize import lsq_linear

                Q, R = np.linalg.qr(A)
                x0 = np.clip(sol, np.where(np.isfinite(lo), lo, -1e300), np.where(np.isfinite(hi), hi, 1e300))
                res = lsq_linear(R, Q.T @ yw, bounds=(lo, hi), method="bvls")
                sol = res.x if res.status >= 0 else x0
            theta[used] = sol / scale
        out, o = [], 0
        for k in sizes:
            out.append(theta[o:o + k]); o += k
        return out

    @staticmethod
    def contribution(c: Candidate, theta: np.ndarray, n_dof: int) -> np.ndarray:
        out = np.zeros((c.phi.shape[0], n_dof))
        out[:, c.cols] = c.phi @ theta
        return out


def _stats(r_old: np.ndarray, r_new: np.ndarray, cols: np.ndarray, nf: int, sigma: np.ndarray, k: int,
           ne: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
    """ΔBIC on the fit rows and the held-out log-likelihood change of the columns ``cols``, with
    the effective sample sizes ``ne = (n_eff fit, n_eff held-out)`` per column (coloured noise,
    :func:`effective_sizes`; the row counts when None), and the weighted held-out RMS reduction."""
    fo, fn_ = r_old[:nf][:, cols], r_new[:nf][:, cols]
    ho, hn = r_old[nf:][:, cols], r_new[nf:][:, cols]
    tiny = 1e-300
    rss = lambda x: np.sum(x * x, axis=0) + tiny  # noqa: E731
    nh = len(ho)
    n_f = np.full(len(cols), float(nf)) if ne is None else ne[0][cols]
    n_h = np.full(len(cols), float(nh)) if ne is None else ne[1][cols]
    d_fit = float(np.sum(n_f * np.log(rss(fn_) / rss(fo))))
    d_ho = float(np.sum(n_h * np.log(rss(hn) / rss(ho))))
    w = 1.0 / sigma[cols] ** 2
    red = 1.0 - math.sqrt(float(np.sum(rss(hn) * w) / np.sum(rss(ho) * w)))
    return {"delta_bic": d_fit + k * math.log(max(2.0, float(np.min(n_f)))), "heldout_delta_loglik": d_ho,
            "heldout_reduction": red}


def noise_model(cands: list[Candidate], r: np.ndarray, nf: int, rows, sigma_white: np.ndarray,
                periodic: bool = True, floor: np.ndarray | None = None, level: bool = False):
    """The noise of each joint's residual when it is not white: ``(σ, (n_eff fit, n_eff held),
    ρ₁)``, each (n_dof,).

    The *noise residual* is what is left once every candidate regressor that reaches the joint
    is fitted to it (:func:`effective_sizes`) and then a piecewise-constant function of the
    joint's own ``q`` (per direction of motion), ``q̇``, ``q̈`` and the model's torque
    (:func:`model_load`; :data:`NOISE_BINS` quantile bins,
    one backfitting pass, each part on itself) and, ``periodic`` (not on a passive log, whose
    free swing is itself periodic in time), the best sinusoid in time above 2 Hz
    (:func:`hiro.analyses.diagnosis.verdicts.best_sinusoid`): an effect (named or not) repeats with the state,
    noise does not. ``noise_model.ne_cross``: the effective sample sizes of the same residual with
    the bins **cross-fitted** (each part's bins learned on the other part: a slowly coloured noise,
    which does not repeat, is kept whole), the chance level of the ``unexplained`` verdict's
    held-out R². Its lag-1 autocorrelation ``ρ₁`` corrects the difference-based scale, which
    assumes white noise (``Var Δr = 2σ²(1 − ρ₁)``): ``σ = σ_white / √(1 − ρ₁)``; its effective
    sample sizes (:mod:`hiro.analyses.diagnosis.noise`) enter every likelihood and information criterion.
    ``floor``: ``(σ_raw, floors)`` of :func:`noise_floor` (:func:`_coloured_scale`: a floor is a
    level, not a difference-based scale, so the colour correction does not multiply it).
    ``level``: ``σ`` is held at least at the cross-validated level of :func:`heldout_noise_level`
    (an actively driven log; on a passive one the residual is the model's own error, not a sensor
    noise). ``noise_model.sigma_fine``, the ``unexplained`` verdict's scale, is not: that verdict
    has its own guard against slow noise (the held-out R² of a structure against its cross-fitted
    chance level), and a structure outside the vocabulary (a detent, a hysteresis) that the level's
    bins do not represent would raise the level and hide itself."""
    from hiro.analyses.diagnosis.noise import autocorrelation, effective_n_columns
    from hiro.analyses.diagnosis.verdicts import best_sinusoid

    sat = saturated_residual(cands, r, nf, sigma_white)
    load = model_load(rows, r)
    cross = sat.copy()
    fine = sat.copy()
    for part in (slice(0, nf), slice(nf, None)):
        for j in range(r.shape[1]):
            x = sat[part, j]
            d = rows.take(np.arange(len(rows.t))[part])
            s = (d.dq[:, j] > 0).astype(int)
            for v, by in ((d.q[:, j], s), (d.dq[:, j], None), (d.ddq[:, j], None), (load[part, j], None)):
                x = x - _bin_means(v, x, by)
            sine = best_sinusoid(d.t, x) if periodic else None  # a disturbance periodic in time is not noise
            if sine is not None:
                x = x - sine(d.t)
            sat[part, j] = x
            if len(x) >= 10 * NOISE_FINE_BINS:  # a ripple of short period in q (cogging, cables)
                x = x - _bin_means(d.q[:, j], x, None, NOISE_FINE_BINS, uniform=True)
            fine[part, j] = x
    parts = (np.arange(nf), np.arange(nf, len(rows.t)))
    ds = [rows.take(ix) for ix in parts]
    for j in range(r.shape[1]):
        # cross-fitted: the bin means of one part are learned on the other part, so that an effect
        # (which repeats with the state) is removed and slowly coloured noise (which does not) is
        # kept; learned in-sample, the bins absorb much of a noise with few independent samples
        xs = [cross[ix, j].copy() for ix in parts]
        for var in ("q", "dq", "ddq", "tau"):
            vs = [load[ix, j] for ix in parts] if var == "tau" else [getattr(d, var)[:, j] for d in ds]
            by = [(d.dq[:, j] > 0).astype(int) for d in ds] if var == "q" else [None, None]
            preds = [_bin_cross(vs[1], xs[1], vs[0], by[1], by[0]), _bin_cross(vs[0], xs[0], vs[1], by[0], by[1])]
            xs = [x - p for x, p in zip(xs, preds)]
        if min(len(x) for x in xs) >= 10 * NOISE_FINE_BINS:  # a local or short-period structure in q
            qs = [d.q[:, j] for d in ds]
            preds = [_bin_cross(qs[1], xs[1], qs[0], None, None, NOISE_FINE_BINS, True),
                     _bin_cross(qs[0], xs[0], qs[1], None, None, NOISE_FINE_BINS, True)]
            xs = [x - p for x, p in zip(xs, preds)]
        sines = [best_sinusoid(d.t, x) if periodic else None for d, x in zip(ds, xs)]
        xs = [xs[0] - (sines[1](ds[0].t) if sines[1] is not None else 0.0),
              xs[1] - (sines[0](ds[1].t) if sines[0] is not None else 0.0)]
        for k, ix in enumerate(parts):
            cross[ix, j] = xs[k]
    noise_model.ne_cross = (effective_n_columns(cross[:nf]), effective_n_columns(cross[nf:]))
    rho1 = np.array([float(np.clip(autocorrelation(sat[:nf, j], 1)[1], 0.0, 0.999)) for j in range(r.shape[1])])
    rho1_fine = np.array([float(np.clip(autocorrelation(fine[:nf, j], 1)[1], 0.0, 0.999)) for j in range(r.shape[1])])
    sigma = _coloured_scale(sigma_white, rho1, floor)
    noise_model.sigma_fine = _coloured_scale(sigma_white, np.minimum(rho1, rho1_fine), floor)
    noise_model.scale = sigma  # before the level (LevelWith)
    noise_model.level_saturation = None
    if level:
        lev, noise_model.level_saturation = _levels(cands, r, rows, periodic)
        sigma = np.maximum(sigma, lev)
    ne = (effective_n_columns(sat[:nf]), effective_n_columns(sat[nf:]))
    return sigma, ne, rho1


NOISE_BINS = 12
NOISE_FINE_BINS = 48
#: Contiguous blocks of rows of the cross-validated noise level (:func:`heldout_noise_level`).
LEVEL_FOLDS = 8


def model_load(rows, r: np.ndarray, j: int | None = None) -> np.ndarray:
    """The model's joint torque ``τ_model = τ_measured − r`` (n, n_dof) [N·m], or joint ``j``'s
    column (n,) when given, ``r`` the residual of that model: the load against which the noise residual and the ``unexplained`` verdict bin their
    residual (never the measured ``τ``, whose sensor noise is the residual's own: bins of it fit the
    noise to itself, out of sample too. A joint whose torque is within its noise: bins of the
    measured torque learned on the fit rows predict 82 % of the held-out noise, bins of the model's
    torque nothing, ``test_a_state_bin_of_the_measured_torque_does_not_fit_its_own_noise``)."""
    return rows.tau - r if j is None else rows.tau[:, j] - r[:, j]


def heldout_noise_level(cands: list[Candidate], r: np.ndarray, rows, periodic: bool = True) -> np.ndarray:
    """Per joint noise level (n_dof,) [N·m] of the residual ``r`` (n, n_dof) that its own fit does not
    absorb: :func:`hiro.analyses.diagnosis.noise.crossvalidated_level` of the joint's column on
    every candidate regressor that reaches it (those of measured signals included), the
    :data:`NOISE_BINS` quantile-bin indicators of its ``q`` (per direction of motion), ``q̇``, ``q̈``
    and the model's torque (:func:`model_load`; the bins of :func:`noise_model`), the
    :data:`NOISE_FINE_BINS` uniform bins of ``q`` (:data:`LEVEL_FINE`), the command's saturation
    regressors where they lower the level by :data:`SAT_LEVEL_GAIN` and, ``periodic``, the best
    sinusoid in time of what those leave (its shape; a disturbance periodic in time is not noise),
    :data:`LEVEL_FOLDS` blocks of rows.

    Why: a torque noise low-passed over 50-200 ms has only 10-40 independent samples in a 4 s log;
    the ~85 in-sample parameters of the saturated residual and its bins absorb half its variance
    (and raise its apparent whiteness: ``1 − ρ₁`` grows), so ``σ_white/√(1 − ρ₁)`` came out at
    0.4-0.6 of the generator's 0.02 N·m on the wrist joints (arm_j4-6), where the model torque is
    small and nothing else floors the scale; a law fitted to the noise (a spring, an offset, a gain)
    then passed :data:`MIN_SNR` at 1.6 "noises". Held-out blocks see the noise whole; the product
    with the in-sample residual cancels what the fit takes (module docstring of
    :mod:`hiro.analyses.diagnosis.noise`)."""
    return _levels(cands, r, rows, periodic)[0]


#: The logged command's saturation regressors stay in a joint's level design only when they lower
#: its cross-validated level by more than this factor (a saturation that dominates the residual:
#: 13 and 24 on the draws 276614 and 276609 that hid themselves without them, 6.7 in
#: test_a_saturated_command_does_not_raise_the_noise_level). Below it they are mostly
#: the noise fitted to itself: the command is logged with the torque noise in it, and its tails are
#: where a saturation regressor lives; on 7 clean logs they lowered arm_j6's level 1.5-3.8 x (to
#: 0.26-0.4 of its noise), a finger's up to 2.2 x, and the clean draw 1155304 named a spring on
#: arm_j6 with them (nothing without). A joint above the factor keeps them (the design before).
SAT_LEVEL_GAIN = 3.0


def _levels(cands: list[Candidate], r: np.ndarray, rows, periodic: bool) -> tuple[np.ndarray, np.ndarray]:
    """:func:`heldout_noise_level` (n_dof,) [N·m] and, per joint, whether the command's saturation
    regressors are in its design (:data:`SAT_LEVEL_GAIN`) (n_dof,) bool."""
    from hiro.analyses.diagnosis.noise import crossvalidated_level
    from hiro.parallel import split_map

    by_col = _regressors_by_column(cands)

    def joint(j: int) -> tuple[float, bool]:
        without = crossvalidated_level(_level_design(by_col, r, rows, j, periodic, saturation=False), r[:, j],
                                       LEVEL_FOLDS)
        with_ = crossvalidated_level(_level_design(by_col, r, rows, j, periodic), r[:, j], LEVEL_FOLDS)
        keep = without > SAT_LEVEL_GAIN * with_ and _saturation_not_self_fitted(rows, r, j)
        return (with_ if keep else without), bool(keep)

    out = split_map(joint, range(r.shape[1]))  # joints are independent: half of them on a second core
    return np.array([o[0] for o in out], float), np.array([o[1] for o in out], bool)


def _saturation_not_self_fitted(rows, r: np.ndarray, j: int) -> bool:
    """Is any saturation column of joint ``j``'s command (:func:`_saturation_columns`) a loss that
    the command's own noise does not explain (:func:`self_fitted_column`, on all rows, beside the
    simpler laws and the model's torque)? Cross-validation cannot see a column fitted to its own
    noise (each held-out row's column carries that row's noise): on the clean log 912017 the
    saturation columns lowered arm_j6's level 3 x, to a third of its noise (0.0067 against
    0.020 N·m), and its residual then read 2.9 "noises" (an ``unexplained`` on a clean log)."""
    from hiro.analyses.diagnosis.effects.actuator import TorqueSaturation, level_basis

    n = len(r)
    u = rows.tau[:, j]
    B = np.column_stack([level_basis(rows, j, n, n), model_load(rows, r, j)])
    sat = TorqueSaturation()
    return any(not self_fitted_column(u, sat.phi(u, lev), r[:, j], B, lev) for lev in sat.grid_levels(u))


def _regressors_by_column(cands: list[Candidate]) -> dict[int, list[np.ndarray]]:
    """Each joint column's candidate regressors (n, k) of ``cands`` (those of the measured signals
    too, a delay's τ̇: what they explain is no noise)."""
    by_col: dict[int, list] = {}
    for c in cands:
        for k, j in enumerate(np.asarray(c.cols, int)):
            by_col.setdefault(int(j), []).append(c.phi[:, k, :])
    return by_col


def _level_design(by_col: dict, r: np.ndarray, rows, j: int, periodic: bool, extra: np.ndarray | None = None,
                  saturation: bool = True) -> np.ndarray:
    """The design (n, p) of joint ``j``'s cross-validated noise level (:func:`heldout_noise_level`):
    its candidate regressors ``by_col[j]``, ``extra`` columns (n, k) when given, the bins of its state,
    ``saturation``, the saturation columns of its command (:data:`SAT_LEVEL_GAIN`) and, ``periodic``,
    the best sinusoid in time of what those leave."""
    from hiro.analyses.diagnosis.verdicts import best_sinusoid

    cols = list(by_col.get(j, []))
    if extra is not None:
        cols.append(extra)
    for v, by in ((rows.q[:, j], (rows.dq[:, j] > 0).astype(int)), (rows.dq[:, j], None),
                  (rows.ddq[:, j], None), (model_load(rows, r, j), None)):
        cols.append(_bin_indicators(v, by))
    if LEVEL_FINE and len(r) >= 10 * NOISE_FINE_BINS:  # a local or short-period structure in q (noise_model's)
        cols.append(_bin_indicators(rows.q[:, j], None, NOISE_FINE_BINS, uniform=True))
    if saturation:
        cols.append(_saturation_columns(rows.tau[:, j]))
    X = np.concatenate(cols, axis=1)
    sine = best_sinusoid(rows.t, _project_out(X, r[:, j])) if periodic else None
    return np.column_stack([X, sine(rows.t)]) if sine is not None else X


class LevelWith:
    """The noise scale of a candidate's joints with the candidate's own regressor in the level's
    design (:func:`heldout_noise_level`): ``σ_c = max(σ_scale, min(level, level_c))`` (n_dof,) [N·m].

    The level's design holds the cheap candidates and bins of each joint's state; a cogging
    candidate (a Fourier series of 2-10 periods over the range) is built after it, and 12 quantile
    bins of ``q`` cannot follow a ripple of several periods (the 48 uniform ones of
    :data:`LEVEL_FINE` follow it in part): a cogging left in the residual raised its own joint's
    level and failed :data:`MIN_SNR` against it (845191: 0.13 N·m on arm_j2, 6 x the noise,
    held-out reduction 61 %, SNR 1.35 against a level of 0.058 N·m, the noise's 0.02).
    Cross-validated, a regressor fitted to the noise does not lower the level (its fit does not
    carry to the held-out blocks); one that describes an effect does. Computed on demand, once per
    candidate (:func:`_try_candidate`, only for a cogging candidate below :data:`MIN_SNR`)."""

    def __init__(self, cands: list[Candidate], r: np.ndarray, rows, periodic: bool, scale: np.ndarray,
                 sigma: np.ndarray, saturation: np.ndarray | None = None):
        self.by_col, self.r, self.rows, self.periodic = _regressors_by_column(cands), r, rows, periodic
        self.scale, self.sigma = scale, sigma
        self.saturation = np.ones(r.shape[1], bool) if saturation is None else saturation  # the level's choice
        self._cache: dict[int, np.ndarray] = {}

    def __call__(self, cand: Candidate) -> np.ndarray:
        from hiro.analyses.diagnosis.noise import crossvalidated_level

        key = id(cand)
        if key not in self._cache:
            out = self.sigma.copy()
            for k, j in enumerate(np.asarray(cand.cols, int)):
                X = _level_design(self.by_col, self.r, self.rows, int(j), self.periodic, cand.phi[:, k, :],
                                  bool(self.saturation[j]))
                lev = crossvalidated_level(X, self.r[:, j], LEVEL_FOLDS)
                out[j] = max(float(self.scale[j]), min(float(self.sigma[j]), lev))
            self._cache[key] = out
        return self._cache[key]


def _saturation_columns(u: np.ndarray) -> np.ndarray:
    """The ``torque_saturation`` regressors of the logged command ``u`` (n,) at the levels of its grid
    (:data:`hiro.analyses.diagnosis.effects.actuator.SAT_FRACTIONS`), (n, levels): a saturation is
    built only for the screened joints, after the noise; left out of the level's design, a
    saturated actuator (a controller wound up beyond the level on most rows) raised its joint's
    noise level and hid itself (276609, 276614)."""
    from hiro.analyses.diagnosis.effects.actuator import TorqueSaturation

    sat = TorqueSaturation()
    out = [sat.phi(u, lev) for lev in sat.grid_levels(u)]
    return np.column_stack(out) if out else np.zeros((len(u), 0))


#: The level's design carries the noise model's :data:`NOISE_FINE_BINS` uniform bins of ``q`` (a local
#: or short-period structure in q): without them a cogging of several periods over the range,
#: which :data:`NOISE_BINS` quantile bins cannot follow, raised its own joint's level (845191: a
#: cogging 6 x the noise on arm_j2 lifted the level to 0.062 N·m, the noise's 0.02, and the joint
#: fell under :data:`SCREEN_RATIO` at 1.38, so no cogging candidate was built).
LEVEL_FINE = True


def _bin_indicators(v: np.ndarray, by=None, n_bins: int = NOISE_BINS, uniform: bool = False) -> np.ndarray:
    """Indicator columns (n, bins) of the quantile bins of ``v`` (those of :func:`_bin_means`), split by ``by``."""
    if np.std(v) == 0:
        return np.zeros((len(v), 0))
    edges = (np.linspace(float(v.min()), float(v.max()), n_bins + 1) if uniform
             else np.unique(np.quantile(v, np.linspace(0, 1, n_bins + 1))))
    nb = max(1, len(edges) - 1)
    b = np.clip(np.searchsorted(edges, v, side="right") - 1, 0, nb - 1)
    if by is not None:
        b, nb = b + nb * by, 2 * nb
    M = np.zeros((len(v), nb))
    M[np.arange(len(v)), b] = 1.0
    return M


def _coloured_scale(sigma_white: np.ndarray, rho1: np.ndarray, floor: tuple | None) -> np.ndarray:
    """The noise scale of a coloured noise, ``σ = σ_white / √(1 − ρ₁)`` (n_dof,) [N·m].

    Only the difference-based part of ``σ_white`` (``1.4826 MAD(Δr)/√2``) measures the noise
    through its differences, which a lag-1 correlation ``ρ₁`` shrinks (``Var Δr = 2σ²(1 − ρ₁)``);
    the replay's resolution floor of :func:`noise_scale` (:data:`RESOLUTION` × the model torque's
    RMS) is a level of the residual itself. ``floor`` = ``(σ_raw, level)`` given
    (:func:`noise_floor`): ``σ = max(σ_raw / √(1 − ρ₁), level)``.
    (Dividing a floor by √(1 − ρ₁) ≈ 0.1-0.3 for a noise low-passed over 50-200 ms at 1 kHz made a
    gravity-loaded arm joint's scale several times its noise and hid a friction 5x the noise.)"""
    if floor is None:
        return sigma_white / np.sqrt(1.0 - rho1)
    raw, fl = floor
    return np.maximum(raw / np.sqrt(1.0 - rho1), fl)


def _bin_cross(v_learn, x_learn, v_apply, by_learn=None, by_apply=None, n_bins: int = NOISE_BINS,
               uniform: bool = False) -> np.ndarray:
    """Piecewise-constant prediction of ``x`` on ``v_apply`` from bin means (quantile bins, or
    equal-width ones) learned on ``(v_learn, x_learn)`` (split by ``by``); 0 in bins with fewer
    than 5 learning rows."""
    if np.std(v_learn) == 0 or len(v_learn) < 4 * n_bins or len(v_apply) == 0:
        return np.zeros(len(v_apply))
    edges = (np.linspace(float(v_learn.min()), float(v_learn.max()), n_bins + 1) if uniform
             else np.unique(np.quantile(v_learn, np.linspace(0, 1, n_bins + 1))))
    nb = max(1, len(edges) - 1)
    bl = np.clip(np.searchsorted(edges, v_learn, side="right") - 1, 0, nb - 1)
    ba = np.clip(np.searchsorted(edges, v_apply, side="right") - 1, 0, nb - 1)
    if by_learn is not None:
        bl, ba, nb = bl + nb * by_learn, ba + nb * by_apply, 2 * nb
    cnt = np.bincount(bl, None, nb)
    mean = np.where(cnt >= 5, np.bincount(bl, x_learn, nb) / np.maximum(cnt, 1), 0.0)
    return mean[ba]


def _bin_means(v: np.ndarray, x: np.ndarray, by=None, n_bins: int = NOISE_BINS, uniform: bool = False) -> np.ndarray:
    """In-sample piecewise-constant fit of ``x`` on quantile (or equal-width) bins of ``v`` (split by ``by``)."""
    if np.std(v) == 0 or len(v) < 4 * n_bins:
        return np.zeros_like(x)
    edges = (np.linspace(float(v.min()), float(v.max()), n_bins + 1) if uniform
             else np.unique(np.quantile(v, np.linspace(0, 1, n_bins + 1))))
    b = np.clip(np.searchsorted(edges, v, side="right") - 1, 0, max(0, len(edges) - 2))
    nb = max(1, len(edges) - 1)
    if by is not None:
        b = b + nb * by
        nb *= 2
    cnt = np.bincount(b, None, nb)
    mean = np.bincount(b, x, nb) / np.maximum(cnt, 1)
    return mean[b]


def saturated_residual(cands: list[Candidate], r: np.ndarray, nf: int, sigma: np.ndarray) -> np.ndarray:
    """The residual left when every candidate regressor reaching a joint is fitted to that joint's
    column (unbounded least squares), each part (fit rows, held-out rows) on itself."""

    by_col: dict[int, list] = {}
    for c in cands:
        if c.effect in MEASURED_REGRESSORS:
            continue
        for k, j in enumerate(np.asarray(c.cols, int)):
            by_col.setdefault(int(j), []).append((c.phi, k))

    def saturated(part: slice) -> np.ndarray:
        rr = r[part]
        out = rr.copy()
        if len(rr) < 10:
            return out
        for j, lst in by_col.items():  # joint by joint: each column on every regressor that reaches it
            out[:, j] = _project_out(np.concatenate([phi[part, k, :] for phi, k in lst], axis=1), rr[:, j])
        return out

    return np.concatenate([saturated(slice(0, nf)), saturated(slice(nf, None))])


def _project_out(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y`` minus its least-squares fit on the columns of ``A`` (n, k) (columns RMS-scaled, zero
    columns dropped): what no regressor can explain. ``y`` itself when no column is left."""
    sc = np.sqrt(np.mean(A * A, axis=0))
    A = A[:, sc > 0] / sc[sc > 0]
    if A.shape[1] == 0:
        return y.copy()
    return y - A @ _normal_solve(A, y)


#: Ridge of :func:`_normal_solve`, relative to the RMS-scaled columns' mean square (``n``): far below
#: any direction the data resolve, far above the round-off of ``AᵀA`` (``~1e-16 n k``).
NORMAL_RIDGE = 1e-10


def _normal_solve(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares coefficients of ``y`` (n,) on the RMS-scaled columns of ``A`` (n, k) through the
    normal equations ``(AᵀA + λ n I) θ = Aᵀy`` (Cholesky, ``λ`` = :data:`NORMAL_RIDGE`). On the
    noise level's designs (4000 × 140, bins that sum to one: exactly collinear) this is ~9x faster
    than ``np.linalg.lstsq``'s SVD, and the fitted values agree to ~1e-10 of ``y``: an exactly
    collinear direction gets a coefficient of round-off size, which ``A`` maps to nothing. Falls
    back to ``lstsq`` when the factorisation fails."""
    from scipy.linalg import LinAlgError, cho_factor, cho_solve

    G = A.T @ A
    G[np.diag_indices_from(G)] += NORMAL_RIDGE * len(y)
    try:
        return cho_solve(cho_factor(G, lower=False, check_finite=False), A.T @ y, check_finite=False)
    except LinAlgError:
        return np.linalg.lstsq(A, y, rcond=None)[0]


#: Candidates whose regressor is built from a measured signal (τ̇_meas, τ_meas): left out of the
#: saturated model of :func:`effective_sizes`, where they would absorb (and colour) the noise.
MEASURED_REGRESSORS = {"time_delay", "torque_saturation"}


def effective_sizes(fitter, cands: list[Candidate], r: np.ndarray, nf: int) -> tuple[np.ndarray, np.ndarray]:
    """Per joint effective sample sizes ``(n_eff fit, n_eff held-out)`` (:mod:`hiro.analyses.diagnosis.noise`)
    of the residual of the *saturated* model: every candidate regressor that reaches a joint
    fitted at once to that joint's column (unbounded least squares) on each part separately, so that what is left is the noise and what no candidate can
    explain, not the effects still to be named. White noise gives ``n_eff ≈ n``; torque noise low-passed over 100 ms at
    1 kHz a few per cent of ``n``."""
    from hiro.analyses.diagnosis.noise import effective_n_columns

    n_dof = r.shape[1]

    def saturated(part: slice) -> np.ndarray:
        rr = r[part]
        out = rr.copy()
        if len(rr) < 10:
            return out
        for j in range(n_dof):  # joint by joint: each column on every regressor that reaches it
            cols = [c.phi[part][:, list(c.cols).index(j), :] for c in cands
                    if c.effect not in MEASURED_REGRESSORS and j in c.cols]
            if not cols:
                continue
            out[:, j] = _project_out(np.concatenate(cols, axis=1), rr[:, j])
        return out

    # each part fitted on itself: this estimates the noise's correlation, it selects nothing
    sat = np.concatenate([saturated(slice(0, nf)), saturated(slice(nf, None))])
    return effective_n_columns(sat[:nf]), effective_n_columns(sat[nf:])


#: Held-out RMS reduction the Fourier columns of a cogging candidate must add to a cubic in q, on
#: each of :data:`PERIODIC_BANDS` quantile bands of the joint's q (a periodic law acts over the whole range).
PERIODIC_SUPPORT = 0.05
PERIODIC_BANDS = 4
#: Bands with fewer held-out rows than this are not tested (the held-out blocks may not reach an end
#: of the fit rows' range); at least :data:`PERIODIC_BANDS_TESTED` bands must be.
PERIODIC_BAND_ROWS = 10
PERIODIC_BANDS_TESTED = 3
POLY_DEGREE = 3


def _q_cubic(q: np.ndarray, nf: int) -> np.ndarray:
    """Powers 0..:data:`POLY_DEGREE` (n, 4) of ``q`` (n,) standardised on its first ``nf`` (fit) rows."""
    qc = (q - q[:nf].mean()) / max(float(np.std(q[:nf])), 1e-12)
    return np.column_stack([qc ** k for k in range(POLY_DEGREE + 1)])


def periodic_supported(cand: Candidate, rows, r: np.ndarray, nf: int, cubic: dict | None = None,
                       tau_id: np.ndarray | None = None, extra: np.ndarray | None = None) -> bool:
    """Is the periodic structure of a ``cogging_torque`` candidate supported by the data?

    A Fourier series of two or more periods over the range also fits a smooth residual (what the
    model's length tolerance leaves on a gravity-loaded joint), and a short series fits a local
    detent in part. On the joint's nominal residual, fitted on the fit rows: a cubic in q alone
    (with ``tau_id`` (n, n_dof) [N·m] given, also the joint's model torque: a mass error or a gain
    leaves a residual in proportion to it that is not a function of q, and beside a large one a
    ripple's reduction is drowned in every band, 880167), and that base plus the candidate's
    Fourier columns; on the held-out rows of **each quarter of
    the range of q** (:data:`PERIODIC_BANDS` quantile bands of the fit rows' q), the Fourier columns
    must lower the RMS by :data:`PERIODIC_SUPPORT`. Smooth residuals gain nothing; a local detent
    gains in one band only; a cogging of two or more periods over the range gains in every band.
    A band that the held-out rows hardly visit (fewer than :data:`PERIODIC_BAND_ROWS`: the held-out
    blocks do not reach one end of the fit rows' range) cannot be tested and is left out; at least
    :data:`PERIODIC_BANDS_TESTED` bands must be tested. (Requiring every band dropped a cogging of
    9 x the noise on a finger, 276534, whose held-out rows miss the lowest quarter of q.)
    ``cubic``: a dict kept by the caller across the candidates of one residual, holding each joint's
    cubic columns and cubic-only held-out residual (the same for every candidate of the joint;
    computed once)."""
    j = int(cand.cols[0])
    q = rows.q[:, j]
    y = r[:, j]
    if cubic is None or j not in cubic:
        P = _q_cubic(q, nf)
        if tau_id is not None:  # a mass error or gain: the model's torque, not a function of q
            P = np.column_stack([P, tau_id[:, j] / max(float(np.std(tau_id[:nf, j])), 1e-12)])
        if extra is not None and extra.size:  # the joint's strongest other law (_strongest_other)
            P = np.column_stack([P, extra / np.maximum(np.std(extra[:nf], axis=0), 1e-12)])
        th = np.linalg.lstsq(P[:nf], y[:nf], rcond=None)[0]
        entry = (P, y[nf:] - P[nf:] @ th)
        if cubic is not None:
            cubic[j] = entry
    else:
        entry = cubic[j]
    P, res_cubic = entry
    F = np.column_stack([P, cand.phi[:, 0, :]])
    # normal equations (the columns are standardised q powers and unit sinusoids: well conditioned)
    Ff = F[:nf]
    th, *_ = np.linalg.lstsq(Ff.T @ Ff, Ff.T @ y[:nf], rcond=None)
    res = [res_cubic, y[nf:] - F[nf:] @ th]
    qh = q[nf:]
    edges = np.quantile(q[:nf], np.linspace(0, 1, PERIODIC_BANDS + 1))
    band = np.clip(np.searchsorted(edges, qh, side="right") - 1, 0, PERIODIC_BANDS - 1)
    tested = 0
    for m in (band == b for b in range(PERIODIC_BANDS)):
        if m.sum() < PERIODIC_BAND_ROWS:
            continue
        tested += 1
        a, b = float(np.sqrt(np.mean(res[0][m] ** 2))), float(np.sqrt(np.mean(res[1][m] ** 2)))
        if a <= 0 or 1 - b / a < PERIODIC_SUPPORT:
            return False
    return tested >= PERIODIC_BANDS_TESTED


def actuator_supported(cand: Candidate, rows, r: np.ndarray, nf: int, tau_id: np.ndarray) -> bool:
    """Is a ``torque_saturation`` (a law of the logged command) supported beyond the simpler laws
    it resembles? Cut at a low level it is a gain; on a command that follows the direction of
    motion it mimics a friction (whose sharp sign the measured command follows better than the
    smooth law ``s(q̇)``). On the joint's nominal residual, fitted on the fit rows:
    ``[1, s(q̇), sign(q̇), q̇, q, τ_ID]`` (offset, smooth and sharp Coulomb, viscous, spring, a
    gain of the model's torque) alone and with the candidate's column; the column must lower the
    held-out RMS by :data:`PERIODIC_SUPPORT` (5 %), and its loss must not come from the command's
    own noise (:func:`self_fitted_column`, on the fit rows)."""
    from hiro.analyses.diagnosis.effects.actuator import level_basis

    j = int(cand.cols[0])
    if not delivered_torque_shown(cand, rows, tau_id):
        return False
    y = r[:, j]
    B = np.column_stack([level_basis(rows, j, nf, len(y)), tau_id[:, j]])
    res = []
    for A in (B, np.column_stack([B, cand.phi[:, 0, :]])):
        th = np.linalg.lstsq(A[:nf], y[:nf], rcond=None)[0]
        res.append(float(np.sqrt(np.mean((y[nf:] - A[nf:] @ th) ** 2))))
    if not (res[0] > 0 and 1 - res[1] / res[0] >= PERIODIC_SUPPORT):
        return False
    return not self_fitted_column(rows.tau[:nf, j], cand.phi[:nf, 0, 0], y[:nf], B[:nf],
                                  float(cand.hyper.get("limit", 0.0)))


#: Largest share of a saturation's fitted loss that the command's own noise may explain
#: (:func:`self_fitted_column`). Measured on the adversarial seeds 820000 and 850000 and the clean logs
#: 912000-039: the named hard saturations 0.5-1.3 % (31 draws), every supported level on a joint
#: without a saturation 19-100 % (238 levels, the clean false positive 912017 among them).
SELF_NOISE_SHARE = 0.1
#: Iterations of the noise variance in :func:`self_noise_corrected_loss` (it settles in 2-3).
SELF_NOISE_ITERATIONS = 5


def self_fitted_column(u: np.ndarray, phi: np.ndarray, y: np.ndarray, B: np.ndarray, limit: float) -> bool:
    """Does the loss of the saturation column ``phi`` (n,) at ``limit`` [N·m] of the logged command
    ``u`` (n,) [N·m], fitted to the residual ``y`` (n,) [N·m] beside ``B`` (n, p; its last column the
    model's torque ``τ_ID``) and beside ``B`` without ``τ_ID``, come from the command's own noise?
    True when, in either basis, the loss corrected for the noise the column shares with ``y``
    (:func:`self_noise_corrected_loss`) falls by more than :data:`SELF_NOISE_SHARE` of the raw
    loss, or below the range's end :data:`~hiro.analyses.diagnosis.effects.actuator.LOSS_RANGE`,
    or when no row is beyond the level.

    Why both bases: with ``τ_ID`` beside it, a column that is nearly the command itself (a level
    below most of the rows) spans ``u − τ_ID = y`` exactly and reads a loss of 1 after any correction;
    without ``τ_ID``, a column that is mostly the model's torque keeps a loss that only the gain
    column takes. A true saturation keeps its loss in both (measured: the constant's docstring)."""
    from hiro.analyses.diagnosis.effects.actuator import LOSS_RANGE

    n_beyond = int(np.sum(np.abs(u) > limit))
    if n_beyond == 0:
        return True
    for basis in (B, B[:, :-1]):
        raw, corrected = self_noise_corrected_loss(np.column_stack([basis, phi]), y, n_beyond)
        if not (raw > 0 and corrected >= LOSS_RANGE[0] and raw - corrected <= SELF_NOISE_SHARE * raw):
            return True
    return False


def self_noise_corrected_loss(A: np.ndarray, y: np.ndarray, n_beyond: int) -> tuple[float, float]:
    """The loss ``θ`` of a saturation column (the last column of ``A`` (n, p), the fit rows), fitted
    to the residual ``y`` (n,) [N·m] beside the other columns: ``(raw, corrected)``, the second
    **corrected for the command's own noise** (errors in variables, issue 9: no regressor built
    from the signal it explains).

    The column ``φ_L(u)`` is made of the logged command ``u = v + n``, and the residual ``y``
    contains the same sensor noise ``n``. For Gaussian ``n`` of variance ``σ²`` independent of the
    true command ``v`` (white or coloured: the identity holds row by row), Stein's lemma gives
    ``E[n φ_L(v + n)] = σ² E[φ_L'(v + n)] = σ² P(|u| > L)``: the normal equations' right-hand side
    ``Aᵀy`` gains ``σ² n_beyond`` on the saturation's row, whatever the true ``θ`` (the corrected
    score: ``θ_c = [(AᵀA)⁻¹ (Aᵀy − σ² n_beyond e_θ)]_θ``). ``σ²`` is the corrected fit's own
    residual variance (an upper bound of the sensor noise's: it holds the model's other misses too,
    so the correction errs towards rejecting), iterated :data:`SELF_NOISE_ITERATIONS` times.

    Measured on the clean log 912017 (arm_j6, a level of 0.052 N·m, half the rows beyond it): a
    loss of 0.75 beside the basis without ``τ_ID``, 0.34 corrected; the same fit with the
    noise-free command gives 0.32 (the coloured noise's chance correlation with the column), with
    the noise-free residual −0.01."""
    Gp = np.linalg.pinv(A.T @ A)
    th_raw = Gp @ (A.T @ y)
    th = th_raw
    for _ in range(SELF_NOISE_ITERATIONS):  # the shift is linear in σ²: θ_c = θ − σ² n_beyond (AᵀA)⁻¹ e_θ
        s2 = float(np.mean((y - A @ th) ** 2))
        th = th_raw - s2 * n_beyond * Gp[:, -1]
    return float(th_raw[-1]), float(th[-1])


#: On the rows whose command exceeds a saturation's level, the RMS of the model's torque τ_ID must
#: reach this fraction of the level (measured: 0.98-1.07 on the drawn saturations, 0.06 on the slow sweep).
DELIVERED_SHOWN = 0.5


def delivered_torque_shown(cand: Candidate, rows, tau_id: np.ndarray) -> bool:
    """Does the motion show the torque a saturated actuator delivers? Beyond the level ``L`` the
    actuator delivers ``(1 − θ) u + θ L sign(u)``, at least ``L`` in size: the motion (the model's
    torque ``τ_ID`` of those rows, (n, n_dof) [N·m]) must need a torque of that order,
    RMS ≥ :data:`DELIVERED_SHOWN` ``L``. Where the motion needs almost no torque (a slow sweep without
    gravity: ``τ_ID`` ≈ 0), any law of the command is what the friction and springs take, and a low
    level beside a Coulomb friction of the same size sums to the command itself (it fits the
    measured torque to itself: on the slow sweep a level of 0.0225 N m beside a Coulomb friction of
    0.0224 N m, in place of the true 0.07 N m Coulomb, spring and cable ripple)."""
    j = int(cand.cols[0])
    lim = float(cand.hyper.get("limit", 0.0))
    beyond = np.abs(rows.tau[:, j]) > lim
    if lim <= 0 or not beyond.any():
        return False
    return float(np.sqrt(np.mean(tau_id[beyond, j] ** 2))) >= DELIVERED_SHOWN * lim


def _snr(contrib: np.ndarray, sigma: np.ndarray) -> float:
    """Largest per-joint RMS of a cause's contribution in units of that joint's noise."""
    return float(np.max(np.sqrt(np.mean(contrib ** 2, axis=0)) / sigma))


def visible_columns(contrib: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Joints where a contribution's RMS reaches the joint's noise (where a cause shows)."""
    v = np.flatnonzero(np.sqrt(np.mean(contrib ** 2, axis=0)) >= sigma)
    return v if len(v) else np.array([int(np.argmax(np.sqrt(np.mean(contrib ** 2, axis=0)) / sigma))])


def _eligible(st: dict, k: int, nh: int) -> bool:
    return (st["delta_bic"] < -BIC_MARGIN and st["heldout_delta_loglik"] < -BIC_MARGIN
            and st["heldout_reduction"] >= MIN_REDUCTION)


def _residual_of(fitter: _Fitter, r: np.ndarray, causes: list[Cause], *, store: bool = False) -> np.ndarray:
    """The residual left by ``causes`` re-fitted jointly on the fit rows.

    ``r``: the nominal residual (n, n_dof) [N·m]; returns ``r − Σ_c Φ_c θ_c`` (n, n_dof) [N·m] with the
    θ of one joint bounded fit (:meth:`_Fitter.solve`); ``r`` itself when ``causes`` is empty. With
    ``store`` each cause's ``theta`` is set to its jointly fitted value."""
    if not causes:
        return r
    thetas = fitter.solve([c.cand for c in causes])
    out = r.copy()
    for c, th in zip(causes, thetas):
        if store:
            c.theta = th
        out -= fitter.contribution(c.cand, th, r.shape[1])
    return out


def _rival_of(cand: Candidate, chosen: list[Cause]) -> int | None:
    """Index in ``chosen`` of the cause of ``cand``'s family (:data:`FAMILIES`) at its place, which
    ``cand`` would replace; None when there is none."""
    fam = _family(cand.effect)
    return next((i for i, c in enumerate(chosen) if c.where == cand.where and _family(c.effect) == fam
                 and fam in FAMILIES), None)


def _try_candidate(fitter: _Fitter, ctx: Context, cand: Candidate, chosen: list[Cause], cur: np.ndarray,
                   r: np.ndarray, nf: int, sigma: np.ndarray):
    """One candidate against the causes chosen so far (one step of the greedy forward selection).

    Fits ``cand`` on the residual ``cur`` (n, n_dof) [N·m] (or, when it replaces a rival of its family,
    on the residual without that rival; or jointly with the chosen causes sharing its joints) and
    measures its evidence (:func:`_stats`: ΔBIC on the fit rows, held-out log-likelihood change and
    RMS reduction, SNR in units of ``sigma`` [N·m]). Returns ``(st, theta, params, rival, k_extra)``
    or None when the candidate is not separable from a chosen cause, its parameters are not finite or
    not plausible, or its SNR is below :data:`MIN_SNR`."""
    n_dof = r.shape[1]
    rival = _rival_of(cand, chosen)
    base = cur if rival is None else _residual_of(fitter, r, [c for i, c in enumerate(chosen) if i != rival])
    k_extra = cand.n_params - (chosen[rival].cand.n_params if rival is not None else 0)
    others = [c for i, c in enumerate(chosen) if i != rival]
    overlap = [c for c in others if len(np.intersect1d(c.cand.cols, cand.cols))]
    etype = BY_NAME[cand.effect]
    if any(_collinear(cand, c.cand, nf) for c in overlap):
        return None  # not separable from a cause already named on this joint
    if overlap:  # re-estimate the causes on the same joints together with the candidate
        ths = fitter.solve([c.cand for c in others] + [cand])
        if not _plausible_all(ctx, [c.cand for c in others], ths[:-1]):
            return None
        theta = ths[-1]
        new = r.copy()
        for c, th in zip(others, ths[:-1]):
            new -= fitter.contribution(c.cand, th, n_dof)
        contrib = fitter.contribution(cand, theta, n_dof)
        new -= contrib
    else:
        theta = fitter.solve([cand], base)[0]
        contrib = fitter.contribution(cand, theta, n_dof)
        new = base - contrib
    if not _plausible_all(ctx, [cand], [theta]):
        return None  # not finite, not plausible, or on a range end (effects.base.pinned)
    params = etype.params(theta, cand.hyper, ctx, cand.where)
    ref = cur if rival is not None else base
    st = _stats(ref, new, cand.cols, nf, sigma, k_extra, fitter.ne)
    st["snr"] = _snr(contrib[:nf], sigma)
    level_with = getattr(ctx, "level_with", None)
    if (st["snr"] < MIN_SNR and cand.effect == "cogging_torque" and level_with is not None
            and _eligible(st, k_extra, len(r) - nf)):
        st["snr"] = _snr(contrib[:nf], level_with(cand))  # LevelWith: the level without the ripple
    if st["snr"] < MIN_SNR:
        return None
    return st, theta, params, rival, k_extra


def _forward_candidates(fitter: _Fitter, ctx: Context, cands: list[Candidate], chosen: list[Cause],
                        banned: set[tuple[str, str]], cur: np.ndarray, r: np.ndarray, nf: int, sigma: np.ndarray):
    """Scan every candidate not yet chosen nor banned (:func:`_try_candidate`) for one forward step.

    Returns ``(best, eligible, fitgood)``: ``eligible`` the ``(st, cand, theta, params, rival)`` that
    pass :func:`_eligible` (and, when they upgrade a rival, :data:`UPGRADE_REDUCTION`), each ``st``
    with its ``heldout_score`` (held-out log-likelihood change plus ``k ln n_ho``, lower is better);
    ``best`` the first eligible of lowest score or None; ``fitgood`` the ``(ΔBIC, cand)`` of new
    candidates that pass the fit-row BIC alone (the pool of :func:`_best_pair`)."""
    best = None
    eligible = []
    fitgood: list = []
    nh = len(r) - nf
    for cand in cands:
        if any(c.effect == cand.effect and c.where == cand.where for c in chosen):
            continue
        if (cand.effect, cand.where) in banned:
            continue
        tried = _try_candidate(fitter, ctx, cand, chosen, cur, r, nf, sigma)
        if tried is None:
            continue
        st, theta, params, rival, k_extra = tried
        if rival is not None and k_extra <= 0 and st["delta_bic"] >= 0:
            continue
        if rival is None and st["delta_bic"] < -BIC_MARGIN:
            fitgood.append((st["delta_bic"], cand))
        if not _eligible(st, k_extra, nh):
            continue
        if rival is not None and k_extra > 0 and st["heldout_reduction"] < UPGRADE_REDUCTION:
            continue  # a richer law of the same family must earn its parameters on held-out data
        st["heldout_score"] = st["heldout_delta_loglik"] + k_extra * math.log(max(2, nh))
        if st["heldout_score"] >= 0:
            continue  # the held-out gain does not pay for the parameters (BIC's penalty, on held-out rows)
        eligible.append((st, cand, theta, params, rival))
        if best is None or st["heldout_score"] < best[0]["heldout_score"]:
            best = eligible[-1]
    return best, eligible, fitgood


def _prefer_simpler(best, eligible):
    """Parsimony: a simpler member (fewer parameters) of ``best``'s family at the same place wins
    when its held-out error ``1 − reduction`` is within :data:`SIMPLER_TOLERANCE` of the best one's.
    ``best`` and ``eligible``: as :func:`_forward_candidates` returns them; returns the entry kept."""
    fam = _family(best[1].effect)
    for e in eligible:
        if (e[1].where == best[1].where and _family(e[1].effect) == fam and e[1].n_params < best[1].n_params
                and (1 - e[0]["heldout_reduction"]) <= (1 + SIMPLER_TOLERANCE) * (1 - best[0]["heldout_reduction"])):
            if e[1].n_params < best[1].n_params:
                best = e
    return best


def _add_pair(fitter: _Fitter, ctx: Context, pair, chosen: list[Cause], r: np.ndarray, verbose: bool) -> np.ndarray:
    """Append the two causes of ``pair`` (from :func:`_best_pair`: ``(cand, theta, st)`` twice, which
    only together pass) to ``chosen``; returns the joint refit's residual (n, n_dof) [N·m]."""
    for cand, theta, st in pair:
        params = BY_NAME[cand.effect].params(theta, cand.hyper, ctx, cand.where)
        chosen.append(Cause(cand.effect, cand.where, params, dict(st), cand=cand, theta=theta))
    cur = _residual_of(fitter, r, chosen, store=True)
    if verbose:
        progress(f"causes {pair[0][0].effect} at {pair[0][0].where} + {pair[1][0].effect} at "
                 f"{pair[1][0].where} (only together)", True)
    return cur


def _accept(fitter: _Fitter, ctx: Context, best, chosen: list[Cause], banned: set[tuple[str, str]],
            r: np.ndarray, verbose: bool) -> np.ndarray:
    """Take the forward step's ``best`` ``(st, cand, theta, params, rival)``: append it to ``chosen``
    (or replace its rival), re-fit all chosen causes jointly, and undo the step (banning the
    candidate for good) when the joint refit leaves any cause implausible. Returns the residual
    (n, n_dof) [N·m] of the causes then chosen."""
    st, cand, theta, params, rival = best
    cause = Cause(cand.effect, cand.where, params, {k: float(v) for k, v in st.items()}, cand=cand, theta=theta)
    old_rival = chosen[rival] if rival is not None else None
    if rival is not None:
        chosen[rival] = cause
    else:
        chosen.append(cause)
    cur = _residual_of(fitter, r, chosen, store=True)
    bad = [c for c in chosen if not BY_NAME[c.effect].plausible(
        BY_NAME[c.effect].params(c.theta, c.cand.hyper, ctx, c.where), ctx, c.where)]
    if bad:  # the joint refit made a cause implausible: undo this step and never retry it
        if rival is not None:
            chosen[rival] = old_rival
        else:
            chosen.pop()
        banned.add((cand.effect, cand.where))
        return _residual_of(fitter, r, chosen, store=True)
    if verbose:
        progress(f"cause {cand.effect} at {cand.where}: ΔBIC {st['delta_bic']:.1f}, "
                 f"held-out reduction {100 * st['heldout_reduction']:.1f} %", True)
    return cur


def _forward_selection(fitter: _Fitter, ctx: Context, cands: list[Candidate], chosen: list[Cause], r: np.ndarray,
                       nf: int, sigma: np.ndarray, max_causes: int, verbose: bool) -> None:
    """Greedy forward selection (module docstring, step 4): at most ``max_causes + 4`` steps, each the
    best eligible candidate (:func:`_forward_candidates`, :func:`_prefer_simpler`, :func:`_accept`)
    or, when none is eligible alone, the best pair that is (:func:`_best_pair`); stops when neither
    is found or ``chosen`` holds ``max_causes``. Fills ``chosen`` in place."""
    n_dof = r.shape[1]
    cur = r
    banned: set[tuple[str, str]] = set()
    for _ in range(max_causes + 4):
        if len(chosen) >= max_causes:
            break
        best, eligible, fitgood = _forward_candidates(fitter, ctx, cands, chosen, banned, cur, r, nf, sigma)
        if best is None:
            pair = _best_pair(fitter, ctx, fitgood, cur, nf, sigma, n_dof)
            if pair is None:
                break
            cur = _add_pair(fitter, ctx, pair, chosen, r, verbose)
            continue
        cur = _accept(fitter, ctx, _prefer_simpler(best, eligible), chosen, banned, r, verbose)


def _backward_pass(fitter: _Fitter, ctx: Context, chosen: list[Cause], r: np.ndarray, cur: np.ndarray, nf: int,
                   sigma: np.ndarray) -> np.ndarray:
    """Drop, one at a time, a cause the others make redundant: its evidence given the others
    (:func:`_stats` of the residual without it against ``cur``, n × n_dof [N·m]) is no longer
    :func:`_eligible`, unless the others need it to stay plausible. Edits ``chosen`` in place;
    returns the residual of the causes kept."""
    changed = True
    while changed and len(chosen) > 1:
        changed = False
        for i, c in enumerate(chosen):
            without = _residual_of(fitter, r, [x for j, x in enumerate(chosen) if j != i])
            st = _stats(without, cur, c.cand.cols, nf, sigma, c.cand.n_params, fitter.ne)
            if not _eligible(st, c.cand.n_params, len(r) - nf):
                rest = [x.cand for j, x in enumerate(chosen) if j != i]
                if not _plausible_all(ctx, rest, fitter.solve(rest)):
                    continue  # the others need it to stay physical: keep it
                chosen.pop(i)
                cur = _residual_of(fitter, r, chosen, store=True)
                changed = True
                break
    return cur


def _final_evidence(fitter: _Fitter, ctx: Context, chosen: list[Cause], r: np.ndarray, nf: int,
                    sigma: np.ndarray) -> None:
    """Final parameters from the joint refit and each cause's evidence given the others: its
    ``params`` (physical units, :func:`param_unit`), :func:`_stats` of the residual without it,
    ``snr`` (contribution RMS / σ on the fit rows) and ``visible`` (the joints where its
    contribution reaches the noise ``sigma`` [N·m]). Edits the causes in place."""
    n_dof = r.shape[1]
    cur = _residual_of(fitter, r, chosen, store=True)
    for i, c in enumerate(chosen):
        c.params = BY_NAME[c.effect].params(c.theta, c.cand.hyper, ctx, c.where)
        without = _residual_of(fitter, r, [x for j, x in enumerate(chosen) if j != i])
        st = _stats(without, cur, c.cand.cols, nf, sigma, c.cand.n_params, fitter.ne)
        c.evidence.update({k: float(v) for k, v in st.items()})
        contrib = fitter.contribution(c.cand, c.theta, n_dof)
        c.evidence["snr"] = _snr(contrib[:nf], sigma)
        c.evidence["carry"], c.evidence["carry_sd"] = _carry(without, cur, contrib, c.cand.cols, nf, sigma,
                                                             None if fitter.ne is None else fitter.ne[1])
        c.visible = visible_columns(contrib[:nf], sigma)


def _carry(without: np.ndarray, cur: np.ndarray, contrib: np.ndarray, cols, nf: int, sigma: np.ndarray,
           n_eff_held: np.ndarray | None = None) -> tuple[float, float]:
    """How much of a cause's contribution ``c = Φθ`` (fitted on the fit rows) the held-out residual
    takes, and the spread of that figure under noise alone:

    .. math::  κ = Σ_j w_j (‖r_{without,j}‖² − ‖r_{with,j}‖²) / Σ_j w_j ‖c_j‖²,
               sd(κ) = 2 \\sqrt{Σ_j w_j ‖c_j‖² n_h / n_{eff,j}} / Σ_j w_j ‖c_j‖²

    on the held-out rows of its joints, ``w_j = 1/σ_j²``. A right cause gives κ ≈ 1
    (``r_without = c + noise``: the excess is ``2 c·noise``, whose variance gives sd(κ), widened by
    ``n_h / n_eff`` for coloured noise); a regressor that fits part of a different effect on the
    fit rows, and less of it on the held-out ones, gives less. Returns ``(κ, sd(κ))``."""
    cols = np.asarray(cols, int)
    w = 1.0 / sigma[cols] ** 2
    ho_w, ho_c, ch = without[nf:][:, cols], cur[nf:][:, cols], contrib[nf:][:, cols]
    e = w * np.sum(ch * ch, axis=0)
    den = float(np.sum(e))
    if den <= 0 or len(ch) == 0:
        return float("nan"), float("nan")
    infl = np.ones(len(cols)) if n_eff_held is None else len(ch) / np.maximum(n_eff_held[cols], 1.0)
    kappa = float(np.sum(w * (np.sum(ho_w * ho_w, axis=0) - np.sum(ho_c * ho_c, axis=0)))) / den
    return kappa, float(2.0 * math.sqrt(float(np.sum(e * infl))) / den)


def select_causes(ctx: Context, cands: list[Candidate], r: np.ndarray, nf: int, sigma: np.ndarray,
                  *, max_causes: int = MAX_CAUSES, verbose: bool = False, ne=None) -> list[Cause]:
    """Greedy forward selection with joint refits, swaps and a final backward pass (module docstring).

    ``r``: nominal residual (n, n_dof) [N·m], fit rows first (``nf`` of them); ``sigma``: noise scale
    (n_dof,) [N·m]; ``ne``: effective sample sizes (:func:`effective_sizes`). Returns the causes, each
    with its jointly fitted parameters and its evidence given the others."""
    fitter = _Fitter(r, nf, sigma, ne)
    n_dof = r.shape[1]
    chosen: list[Cause] = []

    def refit() -> np.ndarray:
        return _residual_of(fitter, r, chosen, store=True)

    _forward_selection(fitter, ctx, cands, chosen, r, nf, sigma, max_causes, verbose)
    cur = _swap_pass(fitter, ctx, cands, chosen, r, nf, sigma, n_dof, refit, verbose)
    cur = _backward_pass(fitter, ctx, chosen, r, cur, nf, sigma)
    if len(chosen) > 1:
        _swap_pass(fitter, ctx, cands, chosen, r, nf, sigma, n_dof, refit, verbose)
    _final_evidence(fitter, ctx, chosen, r, nf, sigma)
    return chosen


PAIR_POOL = 10
GN_STEPS = 2
COLLINEAR = 0.95


def _same_signature(c: Candidate, earlier: Candidate) -> bool:
    """A one-parameter candidate whose regressor is (up to scale) that of an earlier, simpler one
    on the same joints, e.g. the mass error of a link sitting on its joint's axis, which only adds
    inertia about that axis: an armature. The data cannot tell them apart; the earlier name is kept."""
    if c.phi.shape[2] != 1 or earlier.phi.shape[2] != 1 or not np.array_equal(np.sort(c.cols), np.sort(earlier.cols)):
        return False
    x, y = _signature(c), _signature(earlier)
    if x is None or y is None:
        return False
    return abs(float(x @ y)) > 0.999


def _signature(c: Candidate) -> np.ndarray | None:
    """A one-parameter candidate's regressor (columns in joint order) centred and of unit norm, so that
    its correlation with another is one dot product; None for a constant regressor. Remembered on
    the candidate for its current ``phi`` (~1000 candidates are compared with each other)."""
    memo = getattr(c, "_signature_memo", None)
    if memo is not None and memo[0] is c.phi:
        return memo[1]
    x = c.phi[:, np.argsort(c.cols), 0].ravel()
    x = x - x.mean()
    norm = float(np.sqrt(x @ x))
    z = x / norm if norm > 0 else None
    c._signature_memo = (c.phi, z)
    return z


def _twin(c: Candidate, earlier: list[Candidate], twins: list) -> bool:
    """Whether ``c`` has the signature of an earlier candidate (:func:`_same_signature`); a twin of
    another effect is remembered in ``twins`` as ``(earlier, c)``, to be reported ``ambiguous``."""
    if c.phi.shape[2] != 1:
        return False
    n_cols = len(c.cols)  # (a cheap filter first: ~1000 candidates against each other on 21 joints)
    for o in earlier:
        if o.phi.shape[2] == 1 and len(o.cols) == n_cols and _same_signature(c, o):
            if o.effect != c.effect:
                twins.append((o, c))
            return True
    return False


def _twin_ambiguities(causes, twins, ambiguous) -> list[dict]:
    """``ambiguous`` entries for named causes whose regressor another effect shares exactly on this
    data (e.g. a torque-sensor gain and the mass of a one-link pendulum): the data cannot choose."""
    from hiro.analyses.diagnosis.verdicts import separating_experiment

    out, seen = [], {(a["kept"][0]["effect"], a["kept"][0]["where"], a["alternative"][0]["effect"],
                      a["alternative"][0]["where"]) for a in ambiguous if a["kept"] and a["alternative"]}
    for c in causes:
        for kept, dropped in twins:
            key = (c.effect, c.where, dropped.effect, dropped.where)
            if (kept.effect, kept.where) == (c.effect, c.where) and key not in seen:
                seen.add(key)
                out.append({"kept": [{"effect": c.effect, "where": c.where}],
                            "alternative": [{"effect": dropped.effect, "where": dropped.where}],
                            "evidence": {"regressor_correlation_above": 0.999},
                            "separating_experiment": separating_experiment({c.effect}, {dropped.effect})})
    return out


#: Share of a regressor's variance (fit rows) that another set of regressors must reproduce for
#: the two to span the same functions (:func:`_span_ambiguities`): 0.95, as the Coulomb friction's
#: filtered sign and the asymmetry's smooth one differ near reversals (R² 0.977-0.9996 on 731209).
SPAN_R2 = 0.95


def _spans(A: np.ndarray, B: np.ndarray) -> bool:
    """Whether every column of ``A`` (n, k) is, to :data:`SPAN_R2`, a linear combination of the
    columns of ``B`` (n, m) (least squares, no intercept)."""
    coef = np.linalg.lstsq(B, A, rcond=None)[0]
    res = A - B @ coef
    return bool(np.all(np.sum(res * res, axis=0) <= (1 - SPAN_R2) * np.maximum(np.sum(A * A, axis=0), 1e-300)))


def _heldout_rms(X: np.ndarray, y: np.ndarray, nf: int) -> float:
    """Held-out RMS of ``y`` (n,) after its least-squares fit on the columns of ``X`` (n, k) on the
    fit rows (the first ``nf``)."""
    th = np.linalg.lstsq(X[:nf], y[:nf], rcond=None)[0]
    return float(rms(y[nf:] - X[nf:] @ th))


def _span_ambiguities(causes: list[Cause], cands: list[Candidate], r: np.ndarray, nf: int,
                      ambiguous: list[dict]) -> list[dict]:
    """``ambiguous`` entries for a named cause of several parameters on one joint, alone there, whose
    regressors span the same functions as two one-parameter candidates of other effects on that joint
    (each set reproduces the other to :data:`SPAN_R2` on the fit rows) and whose joint fit is as good
    on the held-out rows (RMS within :data:`hiro.analyses.diagnosis.verdicts.AMBIGUOUS_HELDOUT`):
    on these rows the data cannot choose. A friction asymmetry ``f₊ max(s, 0) + f₋ min(s, 0)`` is a
    torque offset plus a Coulomb friction, ``(f₊ − f₋)/2 + (f₊ + f₋)/2 · s`` on moving rows (seed
    731209: an offset of 0.011 N·m and a Coulomb friction of 0.012 N·m named as an asymmetry of
    0.023 / 0.0002 N·m). ``r`` (n, n_dof) [N·m] the residual the causes were selected on."""
    from itertools import combinations

    from hiro.analyses.diagnosis.verdicts import AMBIGUOUS_HELDOUT, separating_experiment

    seen = {(a["kept"][0]["effect"], a["kept"][0]["where"]) for a in ambiguous if a["kept"]}
    out = []
    for c in causes:
        if (c.cand is None or len(c.cand.cols) != 1 or c.cand.phi.shape[2] < 2 or not _alone(c, causes)
                or (c.effect, c.where) in seen):
            continue
        j = int(c.cand.cols[0])
        X = c.cand.phi[:, 0, :]
        singles = [o for o in cands if o.effect != c.effect and len(o.cols) == 1 and int(o.cols[0]) == j
                   and o.phi.shape[2] == 1]
        for a, b in combinations(singles, 2):
            if a.effect == b.effect:
                continue
            Y = np.column_stack([a.phi[:, 0, 0], b.phi[:, 0, 0]])
            if not (_spans(X[:nf], Y[:nf]) and _spans(Y[:nf], X[:nf])):
                continue
            e_c, e_p = _heldout_rms(X, r[:, j], nf), _heldout_rms(Y, r[:, j], nf)
            if e_p <= (1 + AMBIGUOUS_HELDOUT) * e_c:
                out.append({"kept": [{"effect": c.effect, "where": c.where}],
                            "alternative": [{"effect": a.effect, "where": a.where}, {"effect": b.effect, "where": b.where}],
                            "evidence": {"same_span_r2_above": SPAN_R2, "heldout_rms_kept": e_c,
                                         "heldout_rms_alternative": e_p},
                            "separating_experiment": separating_experiment({c.effect}, {a.effect, b.effect})})
                break
    return out


def _collinear(a: Candidate, b: Candidate, nf: int) -> bool:
    """Two one-joint candidates on the same joint whose regressors correlate above
    :data:`COLLINEAR` on the fit rows (e.g. a load-dependent friction when the torque is mostly
    damping): the data cannot tell them apart."""
    if len(a.cols) != 1 or len(b.cols) != 1 or a.cols[0] != b.cols[0]:
        return False
    for i in range(a.phi.shape[2]):
        for j in range(b.phi.shape[2]):
            x, y = a.phi[:nf, 0, i], b.phi[:nf, 0, j]
            if np.std(x) > 0 and np.std(y) > 0 and abs(np.corrcoef(x, y)[0, 1]) > COLLINEAR:
                return True
    return False


def _plausible_all(ctx, cands, thetas) -> bool:
    """Are the fits ``thetas`` of ``cands`` physical: finite parameters, each effect's
    :meth:`~hiro.analyses.diagnosis.effects.base.EffectType.plausible`, and none on a range end
    (:func:`hiro.analyses.diagnosis.effects.base.pinned`)?"""
    for c, th in zip(cands, thetas):
        p = BY_NAME[c.effect].params(th, c.hyper, ctx, c.where)
        if not all(np.isfinite(v) for v in p.values() if isinstance(v, float)):
            return False
        if not BY_NAME[c.effect].plausible(p, ctx, c.where) or pinned(BY_NAME[c.effect], c, th):
            return False
    return True


def _best_pair(fitter, ctx, fitgood, cur, nf, sigma, n_dof):
    """Two causes that pass the tests only together (each alone extrapolates badly to the held-out
    part), among the :data:`PAIR_POOL` best single fits; None when no pair is eligible."""
    pool = [c for _, c in sorted(fitgood, key=lambda x: x[0])[:PAIR_POOL]]
    best = None
    for i in range(len(pool)):
        for j in range(i + 1, len(pool)):
            a, b = pool[i], pool[j]
            if a.where == b.where and (a.effect == b.effect or (_family(a.effect) == _family(b.effect)
                                                                 and _family(a.effect) in FAMILIES)):
                continue
            ths = fitter.solve([a, b], cur)
            if not _plausible_all(ctx, [a, b], ths):
                continue
            ca, cb = fitter.contribution(a, ths[0], n_dof), fitter.contribution(b, ths[1], n_dof)
            if min(_snr(ca[:nf], sigma), _snr(cb[:nf], sigma)) < MIN_SNR:
                continue
            cols = np.union1d(a.cols, b.cols)
            st = _stats(cur, cur - ca - cb, cols, nf, sigma, a.n_params + b.n_params, fitter.ne)
            if not _eligible(st, a.n_params + b.n_params, len(cur) - nf):
                continue
            st["heldout_score"] = st["heldout_delta_loglik"] + (a.n_params + b.n_params) * math.log(max(2, len(cur) - nf))
            if best is None or st["heldout_score"] < best[0]["heldout_score"]:
                best = (st, [(a, ths[0], st), (b, ths[1], st)])
    return None if best is None else best[1]


def _total(r_new: np.ndarray, nf: int, k: int, ne=None) -> tuple[float, float]:
    """(fit BIC, held-out log-likelihood term) of a whole residual, per-joint Gaussian, with the
    effective sample sizes ``ne`` (see :func:`_stats`)."""
    rss_f = np.sum(r_new[:nf] ** 2, axis=0) + 1e-300
    rss_h = np.sum(r_new[nf:] ** 2, axis=0) + 1e-300
    n_f = float(nf) if ne is None else ne[0]
    n_h = float(len(r_new) - nf) if ne is None else ne[1]
    kf = math.log(max(2.0, float(np.min(n_f))))
    return float(np.sum(n_f * np.log(rss_f)) + k * kf), float(np.sum(n_h * np.log(rss_h)))


def _candidates_residual(fitter: _Fitter, r: np.ndarray, cs: list[Candidate]):
    """The residual (n, n_dof) [N·m] left by the candidates ``cs`` fitted jointly on the fit rows of
    ``r``, and their parameter vectors: ``(r − Σ Φ_c θ_c, thetas)``."""
    ths = fitter.solve([c for c in cs])
    out = r.copy()
    for c, th in zip(cs, ths):
        out -= fitter.contribution(c, th, r.shape[1])
    return out, ths


def _best_single_swap(fitter: _Fitter, ctx: Context, cands: list[Candidate], chosen: list[Cause], r: np.ndarray,
                      nf: int, sigma: np.ndarray, k_now: int, bic_now: float, ho_now: float):
    """The best replacement of one chosen cause by a candidate sharing one of its joints: all causes
    re-fitted jointly must stay plausible, the new one reach :data:`MIN_SNR`, not be a richer law of
    the replaced one's family at its place, lower the total fit BIC (:func:`_total`, ``k_now``
    parameters now, ``bic_now``) by 2 and the held-out total ``ho_now`` by :data:`BIC_MARGIN`.
    Returns ``(bic, i, cand)`` of the lowest BIC, or None."""
    best = None
    for i, old in enumerate(chosen):
        for cand in cands:
            if any(c.cand is cand for c in chosen) or not len(np.intersect1d(cand.cols, old.cand.cols)):
                continue
            cs = [c.cand for c in chosen]
            cs[i] = cand
            if len({(c.effect, c.where) for c in cs}) < len(cs):
                continue
            new, ths = _candidates_residual(fitter, r, cs)
            if not _plausible_all(ctx, cs, ths):
                continue
            contrib = fitter.contribution(cand, ths[i], r.shape[1])
            if _snr(contrib[:nf], sigma) < MIN_SNR:
                continue
            if (cand.where == old.where and _family(cand.effect) == _family(old.effect)
                    and cand.n_params > old.cand.n_params):
                continue  # a richer law of the same family: the forward step's parsimony rule decides
            bic, ho = _total(new, nf, k_now - old.cand.n_params + cand.n_params, fitter.ne)
            if bic < bic_now - 2.0 and ho < ho_now - BIC_MARGIN and (best is None or bic < best[0]):
                best = (bic, i, cand)
    return best


def _swap_pass(fitter, ctx, cands, chosen, r, nf, sigma, n_dof, refit, verbose, rounds: int = 3):
    """Replace a chosen cause by another candidate on the same joints when that lowers the fit BIC
    of the whole residual without worsening the held-out part (escapes greedy local optima, e.g.
    a spring + armature standing in for a mass error + offset)."""
    cur = refit()
    if not chosen:
        return cur

    def residual_of(cs):
        return _candidates_residual(fitter, r, cs)

    for _ in range(rounds):
        k_now = sum(c.cand.n_params for c in chosen)
        bic_now, ho_now = _total(cur, nf, k_now, fitter.ne)
        best = _best_single_swap(fitter, ctx, cands, chosen, r, nf, sigma, k_now, bic_now, ho_now)
        if best is None and len(chosen) >= 2:
            best = _pair_swap(fitter, ctx, cands, chosen, r, nf, sigma, n_dof, bic_now, ho_now, residual_of)
            if best is not None:
                _, (i, j), (ca, cb) = best
                if verbose:
                    progress(f"swap {chosen[i].effect}+{chosen[j].effect} -> {ca.effect} at {ca.where} + "
                             f"{cb.effect} at {cb.where}", True)
                chosen[i] = Cause(ca.effect, ca.where, {}, dict(chosen[i].evidence), cand=ca)
                chosen[j] = Cause(cb.effect, cb.where, {}, dict(chosen[j].evidence), cand=cb)
                cur = refit()
                continue
        if best is None:
            split = _split_swap(fitter, ctx, cands, chosen, r, nf, sigma, n_dof, bic_now, ho_now, residual_of)
            if split is not None:
                _, i, (ca, cb) = split
                if verbose:
                    progress(f"split {chosen[i].effect} at {chosen[i].where} -> {ca.effect} at {ca.where} + "
                             f"{cb.effect} at {cb.where}", True)
                ev = dict(chosen[i].evidence)
                chosen[i] = Cause(ca.effect, ca.where, {}, dict(ev), cand=ca)
                chosen.append(Cause(cb.effect, cb.where, {}, dict(ev), cand=cb))
                cur = refit()
                continue
        if best is None:
            break
        _, i, cand = best
        if verbose:
            progress(f"swap {chosen[i].effect} at {chosen[i].where} -> {cand.effect} at {cand.where}", True)
        chosen[i] = Cause(cand.effect, cand.where, {}, dict(chosen[i].evidence), cand=cand)
        cur = refit()
    return cur


PAIR_SWAP_POOL = 24
SPLIT_POOL = 8


def _split_swap(fitter, ctx, cands, chosen, r, nf, sigma, n_dof, bic_now, ho_now, residual_of):
    """Replace one chosen cause by two candidates on its joints (e.g. a softening spring that
    stands in for a lighter link plus a rotor inertia) when the pair lowers the fit BIC and the
    held-out score by :data:`BIC_MARGIN` each; the pool is the :data:`SPLIT_POOL` best single fits."""
    best = None
    k_now = sum(c.cand.n_params for c in chosen)
    for i, old in enumerate(chosen):
        others = [c.cand for j, c in enumerate(chosen) if j != i]
        base, _ = residual_of(others) if others else (r, [])
        pool = [c for c in cands if len(np.intersect1d(c.cols, old.cand.cols)) and c is not old.cand
                and not any(x.cand is c for x in chosen)]
        scored = []
        for c in pool:
            th = fitter.solve([c], base)[0]
            new = base - fitter.contribution(c, th, n_dof)
            scored.append((float(np.sum((new[:nf] / sigma) ** 2)), c))
        pool = [c for _, c in sorted(scored, key=lambda x: x[0])[:SPLIT_POOL]]
        for a in range(len(pool)):
            for b in range(a + 1, len(pool)):
                ca, cb = pool[a], pool[b]
                if ca.where == cb.where and _family(ca.effect) == _family(cb.effect):
                    continue
                cs = others + [ca, cb]
                new, ths = residual_of(cs)
                if not _plausible_all(ctx, cs, ths):
                    continue
                if min(_snr(fitter.contribution(ca, ths[-2], n_dof)[:nf], sigma),
                       _snr(fitter.contribution(cb, ths[-1], n_dof)[:nf], sigma)) < MIN_SNR:
                    continue
                bic, ho = _total(new, nf, k_now - old.cand.n_params + ca.n_params + cb.n_params, fitter.ne)
                if bic < bic_now - BIC_MARGIN and ho < ho_now - BIC_MARGIN and (best is None or bic < best[0]):
                    best = (bic, i, (ca, cb))
    return best


def _pair_swap(fitter, ctx, cands, chosen, r, nf, sigma, n_dof, bic_now, ho_now, residual_of):
    """Replace two chosen causes by two other candidates on their joints (lower fit BIC, held-out
    not worse); only when few candidates touch those joints."""
    best = None
    k_now = sum(c.cand.n_params for c in chosen)
    for i in range(len(chosen)):
        for j in range(i + 1, len(chosen)):
            cols = np.union1d(chosen[i].cand.cols, chosen[j].cand.cols)
            pool = [c for c in cands if len(np.intersect1d(c.cols, cols)) and not any(x.cand is c for x in chosen)]
            if len(pool) > PAIR_SWAP_POOL:
                continue
            for a in range(len(pool)):
                for b in range(a + 1, len(pool)):
                    ca, cb = pool[a], pool[b]
                    if ca.where == cb.where and _family(ca.effect) == _family(cb.effect):
                        continue
                    cs = [c.cand for c in chosen]
                    cs[i], cs[j] = ca, cb
                    new, ths = residual_of(cs)
                    if not _plausible_all(ctx, cs, ths):
                        continue
                    if min(_snr(fitter.contribution(ca, ths[i], n_dof)[:nf], sigma),
                           _snr(fitter.contribution(cb, ths[j], n_dof)[:nf], sigma)) < MIN_SNR:
                        continue
                    k = k_now - chosen[i].cand.n_params - chosen[j].cand.n_params + ca.n_params + cb.n_params
                    bic, ho = _total(new, nf, k, fitter.ne)
                    if bic < bic_now - 2.0 and ho < ho_now - BIC_MARGIN and (best is None or bic < best[0]):
                        best = (bic, (i, j), (ca, cb))
    return best


def _structure(d: Data, r: np.ndarray, j: int, sensors: list[str] = ()) -> dict:
    """Correlation of residual column ``j`` with candidate explanatory signals: sign(q̇), q̇, q, q̈, τ,
    time and ``|F|`` of the sensors on the joint's own chain."""
    from hiro.analyses.diagnosis.effects import smooth_sign

    x = r[:, j]
    out = {}
    sig = {"sign(dq)": smooth_sign(d.dq[:, j]), "dq": d.dq[:, j], "q": d.q[:, j], "ddq": d.ddq[:, j],
           "tau": d.tau[:, j], "t": d.t}
    for s in sensors:
        sig[f"|F {s}|"] = np.linalg.norm(d.F[s], axis=1)
    for name, s in sig.items():
        if np.std(s) > 0 and np.std(x) > 0:
            out[name] = float(np.corrcoef(x, s)[0, 1])
    return out


def _main_frequency(t: np.ndarray, x: np.ndarray) -> float:
    if len(x) < 16:
        return float("nan")
    dt = float(np.median(np.diff(t)))
    spec = np.abs(np.fft.rfft(x - x.mean()))
    f = np.fft.rfftfreq(len(x), dt)
    return float(f[1:][np.argmax(spec[1:])]) if len(f) > 1 else float("nan")


def _signal_rms(replay: Replay, rows: Data, nf: int, r: np.ndarray, fwd: tuple, fwd_all: tuple | None,
                sres: dict) -> dict:
    out: dict[str, Any] = {"tau": {}, "q_forward": {}, "force": {}}
    for i, j in enumerate(replay.joints):
        out["tau"][j] = {"fit": float(rms(r[:nf, i])), "heldout": float(rms(r[nf:, i])), "unit": "N m"}
    t, e = fwd
    for i, j in enumerate(replay.joints):
        out["q_forward"][j] = {"heldout": float(rms(e[:, i])) if len(e) else None, "unit": "rad"}
        if fwd_all is not None and len(fwd_all[1]):
            out["q_forward"][j]["all"] = float(rms(fwd_all[1][:, i]))
    for s, v in sres.items():
        out["force"][s] = {"fit": float(rms(v[:nf])), "heldout": float(rms(v[nf:])), "unit": "N"}
    return out


def _read_logs(log, heldout, progress_on: bool) -> tuple[list[Log], list[Log]]:
    """The fit logs and the held-out logs, read (:func:`hiro.logfile.read_log`) unless already
    :class:`Log` objects. ``log``/``heldout``: one path or log, or a list of them (``heldout`` may be
    None). Returns ``(logs, held_logs)``."""
    def read(x, what):
        if isinstance(x, Log):
            return x
        progress(f"reading {what} {x}", progress_on)
        return read_log(x)

    logs = [read(x, "log") for x in (log if isinstance(log, (list, tuple)) else [log])]
    held_logs = [] if heldout is None else [read(x, "held-out log") for x in
                                            (heldout if isinstance(heldout, (list, tuple)) else [heldout])]
    return logs, held_logs


def _join_logs(logs: list[Log], held_logs: list[Log], setup, nominal: Replay):
    """Check every log against the model (joints, gravity [m/s²]: one model must replay them all,
    else :class:`HiroInputError`) and join them into one log: several fit logs end to end, the
    held-out logs after them. Returns ``(log, split_at, starts)``: the joined log, the time [s] where
    the held-out part begins (None when there is no held-out log) and each log's start time [s]."""
    from hiro.analyses.diagnosis.replay import concat_logs, concat_many, sidecar_gravity

    log = logs[0]
    for lg in logs + held_logs:
        check_against_model(lg, nominal.skel)
        if not np.allclose(sidecar_gravity(lg), setup.gravity):
            raise HiroInputError(f"{lg.path}: gravity {list(sidecar_gravity(lg))} differs from "
                                 f"{log.path}'s {list(setup.gravity)}: one model cannot replay both")
    split_at = None
    starts = []
    if len(logs) > 1:  # several logs of one device: one model, one set of causes
        log, starts = concat_many(logs)
    if held_logs:
        heldout, hstarts = concat_many(held_logs) if len(held_logs) > 1 else (held_logs[0], [0.0])
        log, split_at = concat_logs(log, heldout)
        starts = (starts or [0.0]) + [split_at + x - float(held_logs[0].t[0]) for x in hstarts]
    return log, split_at, starts


def _nominal_residual(nominal: Replay, data: Data, progress_on: bool):
    """The split's rows (fit rows first, then held-out) and the nominal inverse-dynamics residual.

    Returns ``(rows_idx, rows, nf, base, jac, tau_id, r)``: row indices into ``data``, the rows
    themselves, the number ``nf`` of fit rows, the replay's base dynamics and sensor Jacobians,
    ``τ_ID`` (n, n_dof) [N·m] and ``r = τ_meas − τ_ID`` (n, n_dof) [N·m]."""
    rows_idx = np.concatenate([data.fit, data.held])
    rows = data.take(rows_idx)
    nf = len(data.fit)
    progress(f"inverse dynamics on {len(rows_idx)} rows ({nf} fit, {len(rows_idx) - nf} held out)", progress_on)
    base = nominal.base_dynamics(rows.q, rows.dq, rows.ddq)
    jac = nominal.jacobians(rows.q)
    tau_id = nominal.combine(base, jac, rows.F)
    return rows_idx, rows, nf, base, jac, tau_id, rows.tau - tau_id


def _add_candidates(ctx: Context, expensive: bool, into: list[Candidate], twins: list) -> list[Candidate]:
    """Append to ``into`` the candidates of every effect of :data:`LIBRARY` that is (or is not)
    ``expensive``, with their bounds, skipping the empty ones and the twins (the same regressor
    up to scale as one already there, recorded in ``twins`` as ``(kept, dropped)``). Returns ``into``."""
    for etype in LIBRARY:
        if etype.expensive != expensive:
            continue
        for c in etype.candidates(ctx):
            if len(c.cols) and not _twin(c, into, twins):
                c.lb, c.ub = etype.bounds(ctx, c)
                into.append(c)
    return into


def _screen(nominal: Replay, r: np.ndarray, nf: int, sigma: np.ndarray) -> tuple[set[int], set[str]]:
    """Screening (module docstring, step 3): the joints whose fit-row residual RMS exceeds
    :data:`SCREEN_RATIO` σ_j (all joints when there are at most 3) and the sensors with one of their
    own joints screened. ``r`` (n, n_dof) [N·m], ``sigma`` (n_dof,) [N·m]. Returns ``(joints, sensors)``."""
    n_dof = r.shape[1]
    ratio = rms(r[:nf], axis=0) / sigma
    screen = set(range(n_dof)) if n_dof <= 3 else {int(i) for i in np.flatnonzero(ratio > SCREEN_RATIO)}
    own = _own_joints(nominal)
    return screen, {s for s in nominal.sensors if set(own.get(s, [])) & screen}


def _eligible_candidates(cands: list[Candidate], data: Data, rows, r: np.ndarray, nf: int, tau_id: np.ndarray,
                         progress_on: bool) -> list[Candidate]:
    """Eligibility before selection: a cogging candidate needs periodic support
    (:func:`periodic_supported`; not on a passive log, where candidate sets are judged on the forward
    simulation of the held-out blocks and the nominal residual is the free swing's own smooth
    function of q), a torque saturation support beyond the laws it resembles
    (:func:`actuator_supported`). ``r``, ``tau_id`` (n, n_dof) [N·m]. Returns the candidates kept."""
    n_before = len(cands)
    cands = [c for c in cands if c.effect != "torque_saturation" or actuator_supported(c, rows, r, nf, tau_id)]
    cubic: dict = {}
    others: dict = {}

    def strongest(j):
        if j not in others:
            others[j] = _strongest_other(cands, rows, r, nf, j)
        return others[j]

    cands = [c for c in cands if c.effect != "cogging_torque" or data.passive
             or periodic_supported(c, rows, r, nf, cubic, tau_id, strongest(int(c.cols[0])))]
    if len(cands) < n_before:
        progress(f"{n_before - len(cands)} cogging candidates dropped: their periodic structure is not "
                 f"supported beyond a cubic in q on held-out rows", progress_on)
    return cands


#: Effects whose regressors are left out of :func:`_strongest_other`: the periodic law itself and
#: the laws that are functions of q (the cubic of the support test has them already).
NOT_OTHER = {"cogging_torque", "position_dependent_torque", "position_dependent_friction"}


def _strongest_other(cands: list[Candidate], rows, r: np.ndarray, nf: int, j: int) -> np.ndarray | None:
    """The regressor (n, k) on joint ``j`` of the candidate that alone lowers the fit rows' residual
    of ``r[:, j]`` most **beyond the cubic in q** of :func:`periodic_supported` (both projected off
    it: a torque offset is in the cubic already, and its constant column must not re-enter the
    base), among the laws that are not functions of q (:data:`NOT_OTHER` left out): a saturation or
    a friction whose residual is many times a ripple's drowns the ripple in the support test unless
    it is in the test's base (880118)."""
    Q = np.linalg.qr(_q_cubic(rows.q[:nf, j], nf))[0]
    y = r[:nf, j] - Q @ (Q.T @ r[:nf, j])
    best, out = 0.0, None
    for c in cands:
        if c.effect in NOT_OTHER or j not in c.cols:
            continue
        X = c.phi[:nf, list(c.cols).index(j), :]
        Xr = X - Q @ (Q.T @ X)
        if np.linalg.norm(Xr) <= 1e-6 * max(float(np.linalg.norm(X)), 1e-300):
            continue
        th = np.linalg.lstsq(Xr, y, rcond=None)[0]
        gain = float(y @ y - np.sum((y - Xr @ th) ** 2))
        if gain > best:
            best, out = gain, c.phi[:, list(c.cols).index(j), :]
    return out


def _select(setup, nominal: Replay, data: Data, ctx: Context, cands: list[Candidate], rows, r: np.ndarray, nf: int,
            sigma: np.ndarray, ne, screen: set[int], max_causes: int, progress_on: bool):
    """Selection, the exact check and the ambiguous verdicts. On a passive log the candidate sets are
    judged on the forward simulation (:func:`_select_passive`); else the greedy selection on the
    residual ``r`` (n, n_dof) [N·m] (:func:`select_causes`), rerun with 3 more causes when the cap is
    reached to say what it left out, then :func:`exact_prune` on the replay of the extended model.
    Returns ``(causes, ambiguous, left_out)``; ``left_out``: sorted ``(effect, where)``."""
    left_out: list = []
    if data.passive:
        from hiro.analyses.diagnosis.verdicts import ambiguous_sets

        causes, alts = _select_passive(setup, nominal, data, ctx, cands, r, nf, sigma, max_causes, progress_on)
        return causes, ambiguous_sets(causes, alts), left_out
    from hiro.analyses.diagnosis.verdicts import ambiguous_hump, ambiguous_swaps

    n_dof = r.shape[1]
    if ne is not None:
        progress("effective sample size per joint (fit): " + ", ".join(
            f"{nominal.joints[i]} {ne[0][i]:.0f}" for i in range(n_dof) if i in screen) + f" of {nf}", progress_on)
    causes = select_causes(ctx, cands, r, nf, sigma, max_causes=max_causes, verbose=progress_on, ne=ne)
    if len(causes) >= max_causes:
        more = select_causes(ctx, cands, r, nf, sigma, max_causes=max_causes + 3, ne=ne)
        left_out = sorted({(c.effect, c.where) for c in more} - {(c.effect, c.where) for c in causes})
    causes = exact_prune(setup, nominal.sensors, ctx, causes, r, rows, nf, sigma, cands=cands, verbose=progress_on)
    fitter = _Fitter(r, nf, sigma, ne)
    return causes, (ambiguous_swaps(fitter, ctx, cands, causes, r, nf, sigma)
                    + ambiguous_hump(fitter, ctx, cands, causes, r, nf, sigma)), left_out


def _unexplained_verdicts(setup, nominal: Replay, data: Data, causes: list[Cause], rows, nf: int, sigma: np.ndarray,
                          ne, progress_on: bool, held: dict | None = None, r_sel: np.ndarray | None = None):
    """The extended model's residual and the ``unexplained`` verdicts (:func:`verdicts.unexplained`).

    The noise scale ``sigma`` (n_dof,) [N·m] is the one with a short-period ripple in q removed when
    :func:`noise_model` has it, widened on the flagged joints by the model's stated tolerance
    (:func:`tolerance.tolerance_scale`). A cause that only nibbles at a residual it leaves
    unexplained is moved into that residual, and so is one whose fit does not carry to the held-out
    rows (:func:`not_carried`) or that a probe of a structure outside the vocabulary describes
    worse (:func:`_beaten_by_probe`); the probes also flag joints no cause touches
    (:func:`_probe_entries`). None of this on a passive log, where causes are chosen on the
    forward simulation. ``held``: the rows where a joint is held by static friction
    (:func:`stick.held_masks`); there a named friction holds the joint (:func:`stick.stick_residual`).
    Returns ``(causes, extended, r_ext, unexpl)``; ``r_ext`` (n, n_dof) [N·m]."""
    from hiro.analyses.diagnosis.verdicts import partial_causes

    n_dof = len(nominal.joints)
    gone = [] if data.passive else not_carried(causes)
    for c in gone:
        progress(f"{c.effect} at {c.where} moved to an unexplained residual: its fit does not carry to the "
                 f"held-out rows (κ = {c.evidence['carry']:.2f})", progress_on)
    if not data.passive and r_sel is not None:
        group_residual = None
        if _one_joint_groups(causes, gone, min_size=2):
            live = [c for c in causes if c not in gone]
            group_residual = stick_residual(_extended(setup, nominal.sensors, live, rows).residual(rows),
                                            held or {}, live, nominal.joints)
        for c, kind, p in _beaten_by_probe(causes, rows, r_sel, nf, sigma, ne, gone, group_residual):
            c.evidence["beaten_by"] = (kind, p)
            gone.append(c)
            progress(f"{c.effect} at {c.where} moved to an unexplained residual: a structure outside the vocabulary "
                     f"({kind}) describes it better on the held-out rows", progress_on)
    causes = [c for c in causes if c not in gone]
    extended = _extended(setup, nominal.sensors, causes, rows)
    progress("replaying the nominal and the extended model", progress_on)
    r_ext = stick_residual(extended.residual(rows), held or {}, causes, nominal.joints)
    sigma_u = getattr(noise_model, "sigma_fine", sigma)  # also a short-period ripple in q removed
    ne_u = getattr(noise_model, "ne_cross", ne)[1] if ne is not None else None
    # the test without structure (the residual alone is UNEXPLAINED_STRONG x its scale) has only the
    # size as evidence: measured against the larger of the fine scale and the selection's, whose
    # cross-validated level holds a coloured noise that the difference-based fine scale misses
    sigma_s = None if data.passive else np.maximum(sigma_u, sigma)
    unexpl = _unexplained_entries(data, rows, r_ext, nf, sigma_u, nominal.joints, ne, ne_u, sigma_s)
    sigma_tol = np.zeros(n_dof)
    if unexpl:  # the model's stated uncertainty on those joints, added to the noise scale
        from hiro.analyses.diagnosis.tolerance import tolerance_scale

        sigma_tol = tolerance_scale(extended, rows, [nominal.joints.index(u["where"]) for u in unexpl])
        sigma_u = np.sqrt(sigma_u ** 2 + sigma_tol ** 2)
        if sigma_s is not None:
            sigma_s = np.sqrt(sigma_s ** 2 + sigma_tol ** 2)
        unexpl = _unexplained_entries(data, rows, r_ext, nf, sigma_u, nominal.joints, ne, ne_u, sigma_s)
        for u in unexpl:
            u["model_tolerance"] = float(sigma_tol[nominal.joints.index(u["where"])])
    drop = [] if data.passive else partial_causes(causes, unexpl, nominal.joints)
    if drop:
        for c in drop:
            progress(f"{c.effect} at {c.where} moved to the unexplained residual it only partly fits", progress_on)
        causes = [c for c in causes if c not in drop]
        extended = _extended(setup, nominal.sensors, causes, rows)
        r_ext = stick_residual(extended.residual(rows), held or {}, causes, nominal.joints)
        unexpl = _unexplained_entries(data, rows, r_ext, nf, sigma_u, nominal.joints, ne, ne_u, sigma_s)
        for u in unexpl:
            tried = [{"effect": c.effect, "where": c.where, "heldout_reduction": c.evidence.get("heldout_reduction")}
                     for c in drop if c.where == u["where"]]
            if tried:
                u["partly_fitted_by"] = tried
    if gone:
        unexpl = unexpl + _moved_cause_entries(gone, rows, r_ext, nf, sigma_u, nominal.joints, ne_u, unexpl)
    if not data.passive:
        unexpl = unexpl + _probe_entries(rows, r_ext, nf, sigma, ne, sigma_u, ne_u, nominal.joints, unexpl)
    return causes, extended, r_ext, unexpl


def _alone(c: Cause, causes: list[Cause]) -> bool:
    """Whether no other cause acts on a joint column of ``c``."""
    cols = {int(j) for j in c.cand.cols} if c.cand is not None else set()
    return not any(o is not c and o.cand is not None and cols & {int(j) for j in o.cand.cols} for o in causes)


def _one_joint_groups(causes: list[Cause], skip: list[Cause], min_size: int = 1) -> dict[int, list[Cause]]:
    """The joints on which every cause is a one-joint cause, none of them in ``skip``, and which no
    other cause reaches: ``{joint column: [causes]}``, groups of at least ``min_size``."""
    live = [c for c in causes if c.cand is not None]
    out: dict[int, list[Cause]] = {}
    for c in live:
        if len(c.cand.cols) == 1:
            out.setdefault(int(c.cand.cols[0]), []).append(c)
    for c in live:
        if len(c.cand.cols) != 1:
            for j in c.cand.cols:
                out.pop(int(j), None)
    return {j: g for j, g in out.items() if len(g) >= min_size and not any(c in skip for c in g)}


def _probe_words(kind: str, p: dict) -> str:
    """What a probe of :mod:`hiro.analyses.diagnosis.probes` found, in words with its numbers."""
    if kind == "reversal_probe":
        return (f"a friction that remembers its last reversal (from −F to +F over {p['u_c']:.3g} rad of travel, "
                f"F = {p['amplitude']:.3g} N m, a hysteresis)")
    if kind == "slip_probe":
        return (f"a friction with a memory of the motion's history (Maxwell-slip elements, break-away torques "
                f"{', '.join(f'{x:.3g}' for x in p['F'])} N m over {p['deltas'][0]:.3g}-{p['deltas'][-1]:.3g} rad, "
                f"a hysteresis)")
    if kind == "periodic_probe":
        return f"a torque periodic in time ({p['frequency_hz']:.3g} Hz, {p['amplitude']:.3g} N m)"
    if kind == "load_sign_probe":
        return (f"a torque of {p['amplitude']:.3g} N m in the sign of the joint's load (knee {p['width']:.3g} N m: "
                f"an actuator that gives less than its command near zero, a dead band)")
    return (f"a narrow feature at q = {p['q0']:.4g} rad (width {p['width']:.3g} rad, up to {p['amplitude']:.3g} N m: "
            f"a latch, a detent, a tooth)")


#: The probes, in the order they are tried (:func:`_beaten_by_probe`, :func:`_probe_entries`).
PROBE_KINDS = ("reversal_probe", "slip_probe", "periodic_probe", "local_probe", "load_sign_probe")
#: The SNR of a probe's fit that flags a joint no cause explains (:func:`_probe_entries`), below a
#: candidate's :data:`MIN_SNR`: the joint has passed :data:`MIN_SNR` already (its residual on the
#: fit rows), and the probe answers only whether that residual has a structure that carries to the
#: held-out rows (the bar's ΔBIC, held-out log-likelihood and reduction), not whether a law can be
#: named. Measured on 562 adversarial draws and 40 clean logs (seeds 412400, 558300, 640000, 680000
#: (first 62), 700000, 731200; 908000): where nothing outside the vocabulary was hidden, no probe
#: with a held-out reduction above 0.1 had an SNR above 1.08 (the largest reduction, 0.30, at SNR
#: 0.29); the three effects outside it that every probe missed on SNR alone were at 1.40-1.49 with
#: reductions 0.43-0.65 (two detents, 640076/640092; a Dahl friction, 700012). A probe held
#: against a named law (:func:`_beaten_by_probe`) keeps :data:`MIN_SNR`.
PROBE_MIN_SNR = 1.25


def _beaten_by_probe(causes: list[Cause], rows, r: np.ndarray, nf: int, sigma: np.ndarray, ne,
                     skip: list[Cause], group_residual: np.ndarray | None = None) -> list[tuple[Cause, str, dict]]:
    """The one-joint causes on a joint no other cause reaches that a probe of a structure outside
    the vocabulary (:mod:`hiro.analyses.diagnosis.probes`: a friction with memory of its last
    reversal, a torque periodic in time, a narrow feature at one position) beats on the held-out
    rows of the residual ``r`` (n, n_dof) [N·m] without them by more than
    :data:`hiro.analyses.diagnosis.verdicts.AMBIGUOUS_HELDOUT` in RMS: the law named fits a part of
    something it does not describe (a Dahl hysteresis named as a position-dependent torque:
    held-out reduction 0.31 against the reversal probe's 0.45; a torque periodic in time named as a
    time delay; a detent named as a saturation beside a viscous friction). Several causes on one
    joint are held to the probe together: their held-out reduction is that of ``group_residual``
    (n, n_dof), the residual with every cause, against ``r``. Returns ``[(cause, probe kind, probe)]``."""
    from hiro.analyses.diagnosis import probes
    from hiro.analyses.diagnosis.verdicts import AMBIGUOUS_HELDOUT

    out = []
    for j, group in _one_joint_groups(causes, skip).items():
        if len(group) == 1:
            red = group[0].evidence.get("heldout_reduction")
        elif group_residual is not None:
            before = float(np.sum(r[nf:, j] ** 2))
            red = 1.0 - math.sqrt(float(np.sum(group_residual[nf:, j] ** 2)) / before) if before > 0 else None
        else:
            red = None
        if red is None:
            continue
        for kind in PROBE_KINDS:
            p = getattr(probes, kind)(rows, r, nf, j, sigma, ne)
            if p is not None and 1.0 - p["heldout_reduction"] < (1.0 - AMBIGUOUS_HELDOUT) * (1.0 - red):
                out.extend((c, kind, p) for c in group)
                break
    return out


def _probe_entries(rows, r_ext: np.ndarray, nf: int, sigma: np.ndarray, ne, sigma_u: np.ndarray, ne_u,
                   joints: list[str], unexpl: list[dict]) -> list[dict]:
    """``unexplained`` entries where a probe of :mod:`hiro.analyses.diagnosis.probes` explains the
    residual the named causes leave (at the selection's scale ``sigma`` and sizes ``ne``), on the
    joints not already in ``unexpl``: the first of :data:`PROBE_KINDS` that passes (a friction with
    a memory of its last reversal or of its history, a torque periodic in time, a narrow feature at one
    position, a torque in the sign of the load);
    each entry with the probe's fit under its kind."""
    from hiro.analyses.diagnosis import probes
    from hiro.analyses.diagnosis.verdicts import unexplained_entry

    have = {u["where"] for u in unexpl}
    out = []
    for j, name in enumerate(joints):
        if name in have or rms(r_ext[:nf, j]) < MIN_SNR * sigma[j]:
            continue
        for kind in PROBE_KINDS:
            p = getattr(probes, kind)(rows, r_ext, nf, j, sigma, ne, min_snr=PROBE_MIN_SNR)
            if p is not None:
                break
        if p is None:
            continue
        note = (f"{_probe_words(kind, p)} takes {100 * p['heldout_reduction']:.0f} % of the held-out residual; "
                f"no candidate effect describes it")
        e = unexplained_entry(rows, r_ext, nf, sigma_u, j, name, ne_u, note=note)
        if e is not None:
            e[kind] = p
            out.append(e)
    return out


#: A named cause whose held-out residual takes less than this share of its contribution
#: (``carry`` κ, :func:`_carry`) ...
CARRY_MIN = 0.5
#: ... by at least this many of κ's noise spreads below 1, is not named: its law fitted part of
#: something else on the fit rows (see :func:`not_carried`).
CARRY_Z = 3.0


def not_carried(causes: list[Cause]) -> list[Cause]:
    """The causes whose fit does not carry to the held-out rows: ``κ <`` :data:`CARRY_MIN` and
    ``(1 − κ) / sd(κ) ≥`` :data:`CARRY_Z` (:func:`_carry`). A right law's contribution is taken
    whole by the held-out residual (κ ≈ 1; over 100 adversarial draws of seed 412400 every right
    cause had κ ≥ 0.64); a law that fits a part of an effect outside the vocabulary on the fit rows
    (a Dahl hysteresis named as a time delay, κ = 0.20, or as a position-dependent torque, 0.34)
    predicts more on the held-out rows than is there. Such a joint is reported ``unexplained``
    with the law that was tried (``not_carried_by``).

    Only a cause alone on its joints is judged: beside another cause on a joint, the others refitted
    without it take part of its signal, and κ is low for a right law (seed 731263: a mass error
    beside a torque offset on the pendulum, κ = 0.49 at a held-out reduction of 64 %)."""
    out = []
    for c in causes:
        if not _alone(c, causes):
            continue
        k, sd = c.evidence.get("carry"), c.evidence.get("carry_sd")
        if k is None or sd is None or not (math.isfinite(k) and math.isfinite(sd)) or sd <= 0:
            continue
        if k < CARRY_MIN and (1.0 - k) / sd >= CARRY_Z:
            out.append(c)
    return out


def _moved_cause_entries(gone: list[Cause], rows, r_ext: np.ndarray, nf: int, sigma: np.ndarray,
                         joints: list[str], ne_held, unexpl: list[dict]) -> list[dict]:
    """The ``unexplained`` entries of the joints of the causes moved out of the answer, those not
    already in ``unexpl`` (whose entries are annotated in place): a law whose fit did not carry
    (:func:`not_carried`: ``not_carried_by``, with κ) or that a probe describes better
    (:func:`_beaten_by_probe`: ``partly_fitted_by``, with the probe's fit under its kind)."""
    from hiro.analyses.diagnosis.verdicts import unexplained_entry

    have = {u["where"]: u for u in unexpl}
    out: dict[str, dict] = {}
    for c in gone:
        idx = [int(i) for i in (c.visible if c.visible is not None and len(c.visible) else c.cand.cols)]
        kind, probe = c.evidence.get("beaten_by", (None, None))
        red = c.evidence.get("heldout_reduction")
        if probe is None:
            key, tried = "not_carried_by", {"effect": c.effect, "where": c.where, "carry": c.evidence["carry"],
                                            "carry_sd": c.evidence["carry_sd"], "heldout_reduction": red}
            note = (f"{c.effect} fitted here on the fit rows, but the held-out residual takes only "
                    f"{100 * c.evidence['carry']:.0f} % of what it predicts there: a structure that no "
                    f"candidate effect describes")
        else:
            key, tried = "partly_fitted_by", {"effect": c.effect, "where": c.where, "heldout_reduction": red}
            note = (f"{_probe_words(kind, probe)} takes {100 * probe['heldout_reduction']:.0f} % of the held-out "
                    f"residual, {c.effect} {100 * red:.0f} %; no candidate effect describes it")
        for j in idx:
            name = joints[j]
            e = have.get(name) or out.get(name)
            if e is None:
                e = unexplained_entry(rows, r_ext, nf, sigma, j, name, ne_held, note=note)
                if e is None:
                    continue
                out[name] = e
            e.setdefault(key, []).append(tried)
            if probe is not None:
                e.setdefault(kind, probe)
    return list(out.values())


def _still_named(ambiguous: list[dict], causes: list[Cause]) -> list[dict]:
    """The ``ambiguous`` entries whose kept causes are all still named (a cause moved into an
    ``unexplained`` residual takes its ambiguity with it)."""
    named = {(c.effect, c.where) for c in causes}
    return [a for a in ambiguous if all((k["effect"], k["where"]) in named for k in a["kept"])]


def _unexplained_entries(data: Data, rows, r_ext: np.ndarray, nf: int, sigma: np.ndarray, joints: list[str],
                         ne, ne_held, sigma_strong: np.ndarray | None = None) -> list[dict]:
    """The ``unexplained`` entries of the residual ``r_ext`` after the named causes: those of
    :func:`hiro.analyses.diagnosis.verdicts.unexplained` (``ne_held`` its effective held-out sizes)
    and, on the other joints, a step where the command changes sign (:func:`_command_steps`)."""
    from hiro.analyses.diagnosis.verdicts import unexplained

    unexpl = unexplained(rows, r_ext, nf, sigma, joints, ne_held, sigma_strong)
    return unexpl + _command_steps(data, rows, r_ext, nf, sigma, joints, unexpl, ne, ne_held)


def _command_steps(data: Data, rows, r_ext: np.ndarray, nf: int, sigma: np.ndarray, joints: list[str],
                   unexpl: list[dict], ne, ne_held) -> list[dict]:
    """``unexplained`` entries for a step of the residual where the command changes sign (an actuator
    dead band, outside the vocabulary: :mod:`hiro.analyses.diagnosis.command`) on the joints not
    already in ``unexpl``; none on a passive log (no command). ``ne``: the effective sample sizes
    (:func:`noise_model`), ``ne_held`` the cross-fitted held-out ones (the unexplained verdict's)."""
    from hiro.analyses.diagnosis.command import command_step_entries

    if data.passive:
        return []
    sizes = None if ne is None else (ne[0], ne[1] if ne_held is None else ne_held)
    return command_step_entries(rows, r_ext, nf, sigma, joints, {u["where"] for u in unexpl}, sizes)


def _cause_gains(setup, nominal: Replay, data: Data, causes: list[Cause], r: np.ndarray, r_ext: np.ndarray,
                 nf: int) -> None:
    """Each cause's gain given the other causes, set on ``c.gain``: on a passive log the held-out
    RMS [rad] of the forward simulation without and with it (:func:`output_error.forward_error`);
    else the held-out torque RMS [N·m] of its visible joints in ``r`` and ``r_ext`` (n, n_dof)."""
    for c in causes:
        if data.passive:
            from hiro.analyses.diagnosis.output_error import forward_error

            others = [(o.effect, o.where, o.params) for o in causes if o is not c]
            e_wo, n_ho = forward_error(setup, nominal.sensors, data, others, "held")
            e_all, _ = forward_error(setup, nominal.sensors, data, others + [(c.effect, c.where, c.params)], "held")
            b, a = math.sqrt(e_wo / n_ho), math.sqrt(e_all / n_ho)
            c.gain = {"signal": "q_forward", "given": "the other causes", "heldout_rms_before": b,
                      "heldout_rms_after": a, "reduction": (1 - a / b) if b > 0 else 0.0}
            continue
        cols = c.visible
        b, a = float(rms(r[nf:][:, cols])), float(rms(r_ext[nf:][:, cols]))
        c.gain = {"signal": "tau", "unit": "N m", "joints": [nominal.joints[i] for i in cols], "heldout_rms_before": b,
                  "heldout_rms_after": a, "reduction": (1 - a / b) if b > 0 else 0.0}


def _headline_gain(nominal: Replay, data: Data, causes: list[Cause], r: np.ndarray, r_ext: np.ndarray, nf: int,
                   f_nom: tuple, f_ext: tuple) -> dict:
    """The headline gain (module docstring, step 6): held-out RMS before/after and the reduction,
    of the forward-simulated position [rad] on a passive log, else of the joint torque [N·m] on the
    joints where a cause shows (all joints when there is none)."""
    n_dof = len(nominal.joints)
    if data.passive and len(f_nom[1]):
        b, a = float(rms(f_nom[1])), float(rms(f_ext[1]))
        gain = {"signal": "q_forward", "unit": "rad", "joints": list(nominal.joints)}
    else:
        cols = sorted({int(i) for c in causes for i in c.visible}) or list(range(n_dof))
        b, a = float(rms(r[nf:][:, cols])), float(rms(r_ext[nf:][:, cols]))
        gain = {"signal": "tau", "unit": "N m", "joints": [nominal.joints[i] for i in cols]}
    gain.update({"heldout_rms_before": b, "heldout_rms_after": a, "reduction": (1 - a / b) if b > 0 else 0.0})
    return gain


def _nominal_summary(nominal: Replay, rows, nf: int, r: np.ndarray, f_nom: tuple, f_all, s_nom,
                     sigma: np.ndarray) -> dict:
    """The nominal model's residual summary (:func:`_signal_rms`) with, per joint, its noise scale
    σ [N·m], the residual's structure against the state and its main frequency [Hz] on the fit rows."""
    own = _own_joints(nominal)
    nom = _signal_rms(nominal, rows, nf, r, f_nom, f_all, s_nom)
    for i, j in enumerate(nominal.joints):
        nom["tau"][j]["noise"] = float(sigma[i])
        nom["tau"][j]["structure"] = _structure(rows.take(np.arange(nf)), r[:nf], i,
                                                [s for s in own if i in own[s] and s in rows.F])
        nom["tau"][j]["main_frequency_hz"] = _main_frequency(rows.t[:nf], r[:nf, i])
    return nom


def _run_info(log: Log, data: Data, setup, nominal: Replay, rows_idx: np.ndarray, nf: int, max_rows: int,
              screen: set[int], cands: list[Candidate], t0: float) -> dict:
    """The report's ``info`` head: row counts (fit, held-out, log, analysable, cap per part), the
    split time [s], gravity [m/s²], tool pose, passive flag, sample period ``dt`` [s], screened
    joints, number of candidates, seconds so far (from ``t0``, :func:`time.perf_counter`), the
    derivative filter and the selection criteria."""
    return {"rows_fit": int(nf), "rows_heldout": int(len(rows_idx) - nf),
            "rows_log": int(len(log.t)), "rows_analysable": int(data.n_analysable), "max_rows_per_part": int(max_rows),
            "t_split": data.t_split, "gravity": list(setup.gravity), "tool_pose": setup.tool_pose,
            "passive": data.passive, "dt": data.dt, "screened": [nominal.joints[i] for i in sorted(screen)],
            "candidates": len(cands), "seconds": time.perf_counter() - t0,
            "filter": f"Savitzky-Golay cubic, window {sg_window(data.dt)} samples ({sg_window(data.dt) * data.dt:.3g} s)",
            "criteria": {"bic_margin": BIC_MARGIN, "min_heldout_reduction": MIN_REDUCTION}}


def _data_info(logs: list[Log], held_logs: list[Log], data: Data, nominal: Replay, left_out: list, rho1: np.ndarray,
               ne) -> dict:
    """The report's ``info`` tail: the held-out and fit log paths, the candidates the cause cap left
    out, the split (and its warning), the noise's lag-1 correlation per joint and, when known, the
    effective sample sizes per joint on the fit and held-out rows."""
    info: dict = {}
    if held_logs:
        info["heldout_log"] = ", ".join(str(lg.path) for lg in held_logs)
    info["logs"] = [str(lg.path) for lg in logs] + [str(lg.path) for lg in held_logs]
    info["left_out_by_cap"] = [{"effect": e, "where": w} for e, w in left_out]
    info["split"] = data.split
    if data.split_warning:
        info["split_warning"] = data.split_warning
    info["noise_lag1_correlation"] = {j: float(rho1[i]) for i, j in enumerate(nominal.joints)}
    if ne is not None:
        info["effective_samples"] = {"fit": {j: float(ne[0][i]) for i, j in enumerate(nominal.joints)},
                                     "heldout": {j: float(ne[1][i]) for i, j in enumerate(nominal.joints)}}
    return info


def diagnose(log: str | Path | Log, model: str | Path | None = None, *, heldout: str | Path | Log | None = None,
             progress_on: bool = False, max_rows: int = MAX_ROWS, max_causes: int = MAX_CAUSES,
             keep_series: bool = True, baseline: str | Path | None = None) -> Diagnosis:
    """Diagnose one log (see the module docstring). ``heldout``: a second log of the same set-up
    that is the held-out part (instead of the second half of ``log``). Raises
    :class:`hiro.errors.HiroInputError` on bad input.

    Runs with one BLAS thread (:data:`BLAS_THREADS`): its linear algebra is thousands of small
    least-squares problems (4000 × ~100), where OpenBLAS's threads cost more than they give (the
    60 s HIRO III log of ``hiro bench diagnose``: 9.9 s with the default two threads on this
    2-core machine, 6.7 s with one). Independent pieces (the per-joint noise levels, the forward
    replays, a long log's parse) run half on a second core (:mod:`hiro.parallel`, forked, the same
    results; ``HIRO_WORKERS=1`` keeps everything in this process)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
        return _diagnose(log, model, heldout=heldout, progress_on=progress_on, max_rows=max_rows,
                         max_causes=max_causes, keep_series=keep_series, baseline=baseline)


#: BLAS threads while :func:`diagnose` runs (restored after).
BLAS_THREADS = 1


def _diagnose(log, model, *, heldout, progress_on, max_rows, max_causes, keep_series, baseline) -> Diagnosis:
    from hiro.analyses.diagnosis.verdicts import verdicts

    t0 = time.perf_counter()
    logs, held_logs = _read_logs(log, heldout, progress_on)
    log = logs[0]
    log_path = ", ".join(str(lg.path) for lg in logs)
    setup = resolve_model(log, model)
    nominal = Replay(setup, [s for s in log.sensors if s in log.f])
    log, split_at, starts = _join_logs(logs, held_logs, setup, nominal)
    progress(f"model {setup.name}: {len(nominal.joints)} joints, {len(nominal.sensors)} sensors", progress_on)
    # ---- split and nominal residual
    data = prepare(log, nominal.joints, max_rows=max_rows, split_at=split_at)
    rows_idx, rows, nf, base, jac, tau_id, r = _nominal_residual(nominal, data, progress_on)
    effort = np.array([nominal.skel.getDof(i).getForceUpperLimit() for i in range(len(nominal.joints))])
    floor = noise_floor(r[:nf], tau_id[:nf], effort)
    sigma_white = np.maximum(*floor)  # noise_scale, from its two parts (kept for the colour correction)
    ctx = Context(nominal, rows, tau_id, set(), set(), base, jac)
    ctx.nf = nf  # the fit rows, for the hyper-parameters an effect fits (a saturation level)
    # ---- noise that is not white: its lag-1 correlation and effective sample size, from what neither
    # the cheap candidates nor a piecewise-constant function of the joint's state explain
    # a free swing is itself periodic in time: there a sinusoid in time is the motion's, not noise's
    twins: list[tuple[Candidate, Candidate]] = []  # (kept, dropped): the same regressor up to scale
    cheap = _add_candidates(ctx, False, [], twins)
    sigma, ne, rho1 = noise_model(cheap, r, nf, rows, sigma_white, periodic=not data.passive,
                                  floor=floor, level=not data.passive)
    if not data.passive:  # a cogging candidate's SNR against the level with its own regressor
        ctx.level_with = LevelWith(cheap, r, rows, True, noise_model.scale, sigma, noise_model.level_saturation)
    # where a joint is held by static friction (stick): reported, judged on its sliding rows
    held = held_masks(data, rows_idx, r, getattr(noise_model, "sigma_fine", sigma))
    held_still = held_rows(nominal.joints, r, held)
    # ---- screening, candidates, eligibility
    screen, ctx.screen_sensors = _screen(nominal, r, nf, sigma)
    ctx.screen_cols = screen
    progress(f"screened joints: {[nominal.joints[i] for i in sorted(screen)] or 'none'}; building candidates", progress_on)
    cands = _add_candidates(ctx, True, [c for c in cheap if any(int(j) in screen for j in c.cols)], twins)
    # a joint held by static friction: its held rows out of its own column (stick.mask_held)
    r_sel, ne_sel = mask_held(cands, r, held, ne, nf)
    cands = _eligible_candidates(cands, data, rows, r_sel, nf, tau_id, progress_on)
    progress(f"{len(cands)} candidates; selecting", progress_on)
    # ---- selection, exact check, verdicts
    causes, ambiguous, left_out = _select(setup, nominal, data, ctx, cands, rows, r_sel, nf, sigma, ne_sel, screen,
                                          max_causes, progress_on)
    ambiguous = ambiguous + _twin_ambiguities(causes, twins, ambiguous)
    ambiguous = ambiguous + _span_ambiguities(causes, cands, r_sel, nf, ambiguous)
    causes, extended, r_ext, unexpl = _unexplained_verdicts(setup, nominal, data, causes, rows, nf, sigma, ne,
                                                            progress_on, held, r_sel)
    ambiguous = _still_named(ambiguous, causes)
    stick_notes(unexpl, held_still)
    _standard_errors(setup, nominal, data, ctx, causes, nf, sigma, r_ext)
    # ---- replays and gain
    from hiro.parallel import split_map

    runs = [(nominal, "held"), (extended, "held")] + ([(nominal, "all")] if data.passive else [])
    f_nom, f_ext, *f_all = split_map(lambda run: run[0].forward(data, run[1]), runs)  # independent replays
    f_all = f_all[0] if f_all else None
    s_nom = nominal.sensor_residual(rows, r, jac)
    s_ext = extended.sensor_residual(rows, r_ext)
    nom = _nominal_summary(nominal, rows, nf, r, f_nom, f_all, s_nom, sigma)
    ext = _signal_rms(extended, rows, nf, r_ext, f_ext, None, s_ext)
    _cause_gains(setup, nominal, data, causes, r, r_ext, nf)
    gain = _headline_gain(nominal, data, causes, r, r_ext, nf, f_nom, f_ext)
    info = _run_info(log, data, setup, nominal, rows_idx, nf, max_rows, screen, cands, t0)
    series = {}
    if keep_series:
        series = {"t": rows.t, "nf": nf, "r": r, "r_ext": r_ext, "dq": rows.dq, "q": rows.q, "sigma": sigma,
                  "f_nom": f_nom, "f_ext": f_ext, "f_all": f_all, "s_nom": s_nom, "s_ext": s_ext,
                  "full_t": data.full_t, "full_q": data.full_q, "passive": data.passive}
    if baseline is not None:
        info["baseline"] = _baseline(baseline, setup, nominal, data, rows, nf, r, f_nom, starts, info_logs=(
            [str(lg.path) for lg in logs] + [str(lg.path) for lg in held_logs]))
    info.update(_data_info(logs, held_logs, data, nominal, left_out, rho1, ne))
    if held_still:
        info["held_still"] = held_still
    if len(info["logs"]) > 1 and len(f_nom[1]):
        gain["per_log"] = _per_log(f_nom, f_ext, starts or [0.0], info["logs"]) if data.passive else {}
    diag = Diagnosis(log_path, setup.name, list(nominal.joints), nom, causes,
                     {"model": _extended_summary(causes), **ext}, gain, info, series,
                     verdicts=verdicts(causes, unexpl, ambiguous), unexplained=unexpl, ambiguous=ambiguous)
    info["seconds"] = time.perf_counter() - t0
    return diag


def _standard_errors(setup, nominal: Replay, data: Data, ctx: Context, causes: list[Cause], nf: int,
                     sigma: np.ndarray, r_ext: np.ndarray) -> None:
    """Each cause's ``std_error`` (:mod:`hiro.analyses.diagnosis.uncertainty`).

    On a passive log, from the forward-simulation error of the fit part over **every reported free
    parameter** of every cause (the two-mass forms' too: a compliance held fixed would hide its
    correlation with the armature), so no delta method is needed. Otherwise from the torque
    residual of the extended model on the fit rows over each cause's linear parameters θ, mapped to
    the reported parameters by the delta method."""
    from hiro.analyses.diagnosis import uncertainty as unc
    from hiro.analyses.diagnosis.noise import effective_n_columns
    from hiro.analyses.diagnosis.output_error import _free, forward_param_covariance

    if data.passive:
        keys, cov = forward_param_covariance(setup, nominal.sensors, data,
                                             [(c.effect, c.where, c.params) for c in causes])
        if cov is not None:
            for a, (i, k) in enumerate(keys):
                if math.isfinite(cov[a, a]):
                    causes[i].std_error[k] = float(math.sqrt(max(0.0, cov[a, a])))
        return
    from hiro.analyses.diagnosis.tolerance import sensitivities

    slots = [(c, np.asarray(c.theta, float)) for c in causes if c.cand is not None and c.theta is not None
             and len(c.theta) == c.cand.phi.shape[2] and np.isfinite(c.theta).all()]
    if not slots:
        return
    r_fit = r_ext[:nf]
    phis, cols = [c.cand.phi[:nf] for c, _ in slots], [c.cand.cols for c, _ in slots]
    cov = unc.torque_covariance(phis, cols, r_fit, sigma, effective_n_columns(r_fit))
    # the model's stated tolerances, on evenly thinned fit rows (a smooth torque needs few)
    take = np.unique(np.linspace(0, nf - 1, min(unc.MODEL_ROWS, nf)).round().astype(int))
    touched = np.unique(np.concatenate([np.asarray(c, int) for c in cols]))
    cov_m = unc.model_covariance([p[take] for p in phis], cols, sigma,
                                 sensitivities(nominal, ctx.rows.take(take), cols=touched))
    if cov is None or cov_m is None:
        return
    cov = cov + cov_m
    o = 0
    for c, th in slots:
        k = len(th)
        block = cov[o:o + k, o:o + k]
        o += k
        hyper, where, etype = c.cand.hyper, c.where, BY_NAME[c.effect]
        names = [n for n in _free(c.params) if n not in hyper]
        c.std_error = unc.param_errors(lambda x: etype.params(x, hyper, ctx, where), th, block, names)


def _baseline(path, setup, nominal, data, rows, nf, r, f_nom, starts, info_logs) -> dict:
    """The published parameters of ``path`` in the DART model, scored on the same held-out rows
    and blocks (:mod:`hiro.analyses.diagnosis.baseline`)."""
    from hiro.analyses.diagnosis.baseline import load_baseline
    from hiro.analyses.diagnosis.output_error import forward_error

    causes = load_baseline(path, nominal.joints)
    out = {"params": str(path), "applied": [{"effect": e, "where": w, "params": p} for e, w, p in causes]}
    if data.passive:
        E, n, t, e = forward_error(setup, nominal.sensors, data, causes, "held", series=True)
        b = float(rms(f_nom[1])) if len(f_nom[1]) else float("nan")
        a = float(np.sqrt(E / n))
        out.update({"signal": "q_forward", "unit": "rad", "heldout_rms_before": b, "heldout_rms_after": a,
                    "reduction": 1 - a / b if b > 0 else 0.0})
        if len(info_logs) > 1:
            out["per_log"] = _per_log(f_nom, (t, e), starts or [0.0], info_logs)
    else:
        rb = _extended(setup, nominal.sensors, causes, rows).residual(rows)
        b, a = float(rms(r[nf:])), float(rms(rb[nf:]))
        out.update({"signal": "tau", "unit": "N m", "heldout_rms_before": b, "heldout_rms_after": a,
                    "reduction": 1 - a / b if b > 0 else 0.0})
    return out


def _per_log(f_nom, f_ext, starts: list[float], names: list[str]) -> dict:
    """Held-out forward-simulation RMS [rad] per log of a concatenation (``starts``: each log's first time)."""
    out = {}
    edges = list(starts) + [np.inf]
    for i, name in enumerate(names[: len(starts)]):
        mn = (f_nom[0] >= edges[i]) & (f_nom[0] < edges[i + 1])
        me = (f_ext[0] >= edges[i]) & (f_ext[0] < edges[i + 1])
        if mn.any():
            out[name] = {"heldout_rms_before": float(rms(f_nom[1][mn])),
                         "heldout_rms_after": float(rms(f_ext[1][me])) if me.any() else None, "unit": "rad"}
    return out


def _extended_summary(causes: list[Cause]) -> list[dict]:
    how = {"coulomb_friction": "DART joint Coulomb friction", "viscous_friction": "DART joint damping",
           "armature": "rotor inertia body (hiro.model.set_armature)", "mass_error": "link mass and inertia scaled",
           "encoder_offset": "position sensor offset", "backlash": "position sensor backlash",
           "transmission_compliance": "position sensor compliance", "time_delay": "torque applied late",
           "sensor_bias": "force sensor bias", "sensor_scale": "force sensor gain",
           "torque_sensor_gain": "torque sensor gain", "torque_saturation": "actuator saturation of the command"}
    return [{"effect": c.effect, "where": c.where, "applied_as": how.get(c.effect, "extra joint torque term"),
             "params": c.params} for c in causes]


def _own_joints(replay: Replay) -> dict[str, list[int]]:
    from hiro.analyses.diagnosis.replay import _ancestor_dofs

    anc = {s: set(_ancestor_dofs(replay.skel, replay.app[s][0])) for s in replay.sensors}
    out = {}
    for s in replay.sensors:
        others = set().union(*[anc[o] for o in replay.sensors if o != s]) if len(replay.sensors) > 1 else set()
        out[s] = sorted(anc[s] - others)
    return out


def _extended(setup, sensors, causes: list[Cause], rows) -> Replay:
    """A fresh replay of the model extended by ``causes`` (their :class:`~hiro.analyses.diagnosis.corrections.Corrections`)."""
    from hiro.analyses.diagnosis.corrections import corrections_for

    return Replay(setup, sensors, corrections_for(setup, sensors, causes, rows))


def _gauss_newton(setup, sensors, ctx, fitter, cs: list[Cause], rows, nf, sigma, steps: int = GN_STEPS):
    """Refine the causes' parameters on the exact (DART) residual of the extended model: the
    regressors are first order, so a step ``Δθ = LS(Φ, r_exact)`` is a Gauss-Newton step. Returns
    the causes and their exact residual (n, n_dof)."""
    res = _extended(setup, sensors, cs, rows).residual(rows)
    for _ in range(steps):
        deltas = fitter.solve([x.cand for x in cs], res, at=[x.theta for x in cs])
        trial = [Cause(x.effect, x.where, BY_NAME[x.effect].params(x.theta + d, x.cand.hyper, ctx, x.where),
                       x.evidence, x.gain, x.cand, x.theta + d, x.visible) for x, d in zip(cs, deltas)]
        if not _plausible_all(ctx, [x.cand for x in trial], [x.theta for x in trial]):
            break
        res_t = _extended(setup, sensors, trial, rows).residual(rows)
        if np.sum((res_t[:nf] / sigma) ** 2) >= np.sum((res[:nf] / sigma) ** 2):
            break
        cs, res = trial, res_t
    return cs, res


def exact_prune(setup, sensors, ctx, causes: list[Cause], r, rows, nf, sigma, *, cands=(), verbose=False) -> list[Cause]:
    """Check the linear selection against the exact model: with every cause applied to DART, a
    cause whose removal (the others re-fitted) raises the held-out weighted RMS of the joints where
    it shows by less than :data:`MIN_REDUCTION` is dropped (a term the first-order regressors
    needed for a cross effect, e.g. an armature standing in for mass error × encoder offset); the
    survivors' parameters are then refined by Gauss-Newton on the exact residual."""
    if not causes:
        return causes
    fitter = _Fitter(r, nf, sigma)
    n_dof = r.shape[1]

    def refit(cs):
        ths = fitter.solve([c.cand for c in cs])
        out = []
        for c, th in zip(cs, ths):
            p = BY_NAME[c.effect].params(th, c.cand.hyper, ctx, c.where)
            out.append(Cause(c.effect, c.where, p, c.evidence, c.gain, c.cand, th, c.visible))
        return out

    def wrms(res, cols):
        return float(np.sqrt(np.mean((res[nf:][:, cols] / sigma[cols]) ** 2)))

    # simplify: a law of the same family with fewer parameters (a spring -> an offset) that does as
    # well once every cause acts exactly
    for i in range(len(causes)):
        c = causes[i]
        simpler = [x for x in cands if x.where == c.where and _family(x.effect) == _family(c.effect)
                   and _family(c.effect) in FAMILIES and x.n_params < c.cand.n_params]
        if not simpler or len(causes) < 2:
            continue
        full = _extended(setup, sensors, causes, rows).residual(rows)
        cols = np.unique(np.concatenate([x.visible if x.visible is not None else x.cand.cols for x in causes]))
        for x in simpler:
            trial = causes[:i] + [Cause(x.effect, x.where, {}, dict(c.evidence), {}, x, None, c.visible)] + causes[i + 1:]
            trial = refit(trial)
            if not _plausible_all(ctx, [y.cand for y in trial], [y.theta for y in trial]):
                continue
            trial, res = _gauss_newton(setup, sensors, ctx, fitter, trial, rows, nf, sigma)
            if wrms(res, cols) <= (1 + SIMPLER_TOLERANCE / 5) * wrms(full, cols):
                if verbose:
                    progress(f"simplified {c.effect} -> {x.effect} at {c.where}", True)
                causes = trial
                break
    changed = True
    while changed and len(causes) >= 2:
        changed = False
        full = _extended(setup, sensors, causes, rows).residual(rows)
        for i, c in enumerate(causes):
            rest = refit(causes[:i] + causes[i + 1:])
            if not _plausible_all(ctx, [x.cand for x in rest], [x.theta for x in rest]):
                continue
            rest, wo = _gauss_newton(setup, sensors, ctx, fitter, rest, rows, nf, sigma)
            cols = c.visible if c.visible is not None else c.cand.cols
            if 1 - wrms(full, cols) / max(wrms(wo, cols), 1e-300) < MIN_REDUCTION:
                if verbose:
                    progress(f"dropped {c.effect} at {c.where}: not needed once the others act exactly", True)
                causes = rest
                for x in causes:
                    contrib = fitter.contribution(x.cand, x.theta, n_dof)
                    x.visible = visible_columns(contrib[:nf], sigma)
                changed = True
                break
    causes, _ = _gauss_newton(setup, sensors, ctx, fitter, causes, rows, nf, sigma)
    return causes


def _select_passive(setup, nominal, data, ctx, cands, r, nf, sigma, max_causes, verbose) -> list[Cause]:
    """Output-error selection for passive logs (:mod:`hiro.analyses.diagnosis.output_error`)."""
    from hiro.analyses.diagnosis.output_error import select_passive

    fitter = _Fitter(r, nf, sigma)
    n_dof = r.shape[1]

    def id_fit_set(sub, rss: bool = False):
        thetas = fitter.solve(list(sub))
        if rss:
            new = r[:nf] - fitter.contribution(sub[0], thetas[0], n_dof)[:nf]
            return float(np.sum((new / sigma) ** 2))
        out = []
        for cand, th in zip(sub, thetas):
            etype = BY_NAME[cand.effect]
            p = etype.params(th, cand.hyper, ctx, cand.where)
            if not (all(np.isfinite(v) for v in p.values() if isinstance(v, float)) and etype.plausible(p, ctx, cand.where)):
                return None
            out.append(p)
        return out

    found, alts = select_passive(setup, nominal.sensors, data, cands, id_fit_set, ctx, bic_margin=BIC_MARGIN,
                                 min_reduction=MIN_REDUCTION, max_causes=max_causes, families=FAMILIES,
                                 verbose=verbose)
    by_key = {(c.effect, c.where): c for c in cands}
    return [Cause(f["effect"], f["where"], f["params"], f["evidence"], cand=by_key.get((f["effect"], f["where"])))
            for f in found], alts
