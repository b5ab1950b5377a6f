"""Output-error identification for passive logs (every analysed torque zero: a free swing).

On a free swing the inverse-dynamics residual is a poor judge: it needs ``q̈`` from quantised
positions, and friction at rest is undetermined. What the data say best is the *motion*: the
decay, the period, where the swing stops. So for passive logs the causes are chosen and fitted on
the **forward-simulation error** (replay b) instead::

    E(θ) = Σ_{rows of the part} ‖q_sim(t; θ) − q̂(t)‖²          [rad²]

``q_sim`` is DART's ``World.step`` from the measured state at the start of the part, with the
candidate effects applied to the model (:meth:`hiro.analyses.diagnosis.effects.EffectType.apply`).

Selection: effects act together on a swing (inertia sets the period, friction the decay, an
offset where it stops), so one at a time they can each look wrong; hence sets are compared:

1. for every set of at most ``MAX_SUBSET`` candidates (one per family and place; greedy forward
   when there are more than ``MAX_SUBSETS`` sets) the parameters are the joint weighted
   least-squares estimate on the inverse-dynamics residual of the fit rows (cheap, and good when
   the fit part holds a whole swing); the set is scored by the forward-simulation error of the fit
   part, ``ΔBIC = n_fit ln(E/E_nominal) + k ln n_fit``; the lowest wins if below ``−BIC_MARGIN``;
2. *backward on the held-out part*: the cause whose removal (the others re-estimated) raises the
   held-out RMS error least is dropped while that rise is below ``MIN_REDUCTION`` (5 %);
3. no cause at all unless the set lowers the held-out RMS error by ``MIN_REDUCTION``.

(The samples of a simulated trajectory are correlated, so the BIC is a ranking device; the
held-out part decides.)
"""

from __future__ import annotations

import itertools
import math

import numpy as np


from hiro.analyses.diagnosis.replay import Data, Replay, Setup, progress

FIXED_KEYS = {"q_mean", "tau_eps", "mass_nominal", "amplitude_1"}
MAX_SUBSET = 4
MAX_SUBSETS = 400
#: effects that can act in a passive forward simulation (not sensor/timing models of inputs)
PASSIVE_EFFECTS = ("coulomb_friction", "viscous_friction", "armature", "torque_offset", "encoder_offset",
                   "stribeck_friction", "friction_asymmetry", "position_dependent_friction",
                   "position_dependent_torque", "cogging_torque")


def forward_error(setup: Setup, sensors, data: Data, causes: list[tuple[str, str, dict]], part: str,
                  series: bool = False):
    """``(E, n)``: summed squared forward-simulation error [rad²] over ``part`` and its sample count
    (``series``: also the error itself, (n, n_dof), and its time stamps)."""
    from hiro.analyses.diagnosis.corrections import corrections_for

    rp = Replay(setup, sensors, corrections_for(setup, sensors, causes, data))
    t, e = rp.forward(data, part)
    bad = len(e) == 0 or not np.isfinite(e).all()
    E = float("inf") if bad else float(np.sum(e * e))
    return (E, max(1, len(e)), t, e) if series else (E, max(1, len(e)))


def _effective_n_forward(t: np.ndarray, e: np.ndarray, dt: float) -> float:
    """Effective sample size of a forward-simulation error (its runs split at the gaps)."""
    from hiro.analyses.diagnosis.noise import effective_n

    if len(e) < 8:
        return float(max(1, len(e)))
    cuts = np.flatnonzero(np.diff(t) > 1.5 * dt) + 1
    edges = np.r_[0, cuts, len(t)]
    pieces = list(zip(edges[:-1], edges[1:]))
    return min(effective_n(e[:, i], pieces) for i in range(e.shape[1]) if np.any(e[:, i])) if np.any(e) else float(len(e))


#: Sets whose held-out error is within this fraction of the best are not told apart by the data.
EQUIVALENT_HELDOUT = 0.05
#: At most this many fit-equivalent sets are forward-simulated on the held-out part.
MAX_CONTENDERS = 12


def _free(params: dict) -> list[str]:
    return [k for k, v in params.items() if k not in FIXED_KEYS and isinstance(v, float)]


def select_passive(setup: Setup, sensors, data: Data, id_candidates: list, id_fit_set, ctx, *,
                   bic_margin: float, min_reduction: float, max_causes: int, families: dict,
                   verbose: bool = False) -> tuple[list[dict], list[dict]]:
    """Output-error selection (module docstring). ``id_candidates``: the inverse-dynamics candidates;
    ``id_fit_set(cands) -> [params] | None``: their joint least-squares parameters on the fit rows
    (``None`` when one is implausible). Returns ``([{effect, where, params, evidence}], alternatives)``,
    the alternatives being the sets the data do not tell apart from the kept one (:func:`_decide`)."""
    def family(e):
        return next((f for f, m in families.items() if e in m), e)

    def err(cs, part):
        return forward_error(setup, sensors, data, [tuple(c) for c in cs], part)

    err.series = lambda cs: forward_error(setup, sensors, data, [tuple(c) for c in cs], "fit", series=True)

    # one candidate per (effect, place); for a grid hyper-parameter keep the best single ID fit
    pool: dict[tuple[str, str], object] = {}
    for c in id_candidates:
        if c.effect not in PASSIVE_EFFECTS:
            continue
        key = (c.effect, c.where)
        if key not in pool or _id_rss(id_fit_set, c) < _id_rss(id_fit_set, pool[key]):
            pool[key] = c
    pool_l = list(pool.values())
    e0_fit, n_fit = err([], "fit")
    e0_ho, n_ho = err([], "held")
    kmax = min(max_causes, MAX_SUBSET)

    def valid(sub):
        keys = [(family(c.effect), c.where) for c in sub]
        return len(set(keys)) == len(keys)

    def evaluate(sub):
        ps = id_fit_set(list(sub))
        if ps is None:
            return None
        cs = [(c.effect, c.where, p) for c, p in zip(sub, ps)]
        e, _ = err(cs, "fit")
        if not math.isfinite(e):
            return None
        k = sum(len(_free(p)) for p in ps)
        return n_fit * math.log(max(e, 1e-300) / e0_fit) + k * math.log(n_fit), cs, e, k

    n_sub = sum(math.comb(len(pool_l), k) for k in range(1, kmax + 1))
    best = (0.0, [])
    alternatives: list[dict] = []
    if n_sub <= MAX_SUBSETS:
        scored = []
        for k in range(1, kmax + 1):
            for sub in itertools.combinations(pool_l, k):
                if not valid(sub):
                    continue
                res = evaluate(sub)
                if res is not None:
                    scored.append(res)
        best, alternatives = _decide(scored, err, data, n_fit, n_ho, e0_fit, bic_margin, family, verbose)
    else:  # greedy forward with joint least-squares re-estimation
        chosen: list = []
        for _ in range(max_causes):
            step = None
            for c in pool_l:
                if c in chosen or not valid(chosen + [c]):
                    continue
                res = evaluate(chosen + [c])
                if res is not None and res[0] < best[0] - bic_margin and (step is None or res[0] < step[0][0]):
                    step = (res, c)
            if step is None:
                break
            best = step[0][:2]
            chosen.append(step[1])
    chosen_cs = [list(c) for c in best[1]]
    sub_by_key = {(c.effect, c.where): c for c in pool_l}
    if verbose:
        progress(f"  output error: best set on the fit part {[c[0] for c in chosen_cs]} (ΔBIC {best[0]:.1f})", True)

    def refit(cs):
        ps = id_fit_set([sub_by_key[(c[0], c[1])] for c in cs])
        return cs if ps is None else [[c[0], c[1], p] for c, p in zip(cs, ps)]

    # backward, on the held-out part: drop a cause whose removal costs less than min_reduction
    while chosen_cs:
        e_all, _ = err(chosen_cs, "held")
        worst = None
        for i in range(len(chosen_cs)):
            e_wo, _ = err(refit(chosen_cs[:i] + chosen_cs[i + 1:]), "held")
            gain = 1 - math.sqrt(e_all / e_wo) if e_wo > 0 else 0.0
            if worst is None or gain < worst[0]:
                worst = (gain, i)
        if worst[0] >= min_reduction:
            break
        if verbose:
            progress(f"  dropped {chosen_cs[worst[1]][0]} (held-out gain {100 * worst[0]:.1f} %)", True)
        chosen_cs = refit(chosen_cs[:worst[1]] + chosen_cs[worst[1] + 1:])
    e_all, _ = err(chosen_cs, "held")
    if chosen_cs and 1 - math.sqrt(e_all / e0_ho) < min_reduction:
        chosen_cs = []
    out = []
    f_all, _ = err(chosen_cs, "fit")
    for i, c in enumerate(chosen_cs):
        rest = refit(chosen_cs[:i] + chosen_cs[i + 1:])
        e_wo, _ = err(rest, "held")
        f_wo, _ = err(rest, "fit")
        k = len(_free(c[2]))
        ev = {"criterion": "forward-simulation error (output error)",
              "delta_bic": n_fit * math.log(max(f_all, 1e-300) / f_wo) + k * math.log(n_fit),
              "heldout_delta_loglik": n_ho * math.log(max(e_all, 1e-300) / e_wo),
              "heldout_reduction": 1 - math.sqrt(e_all / e_wo)}
        out.append({"effect": c[0], "where": c[1], "params": c[2], "evidence": ev})
    return out, (alternatives if chosen_cs else [])


def _decide(scored, err, data, n_fit, n_ho, e0_fit, bic_margin, family, verbose):
    """The set to keep among the scored ``(ΔBIC, causes, E_fit, k)``: the fit BIC is recomputed
    with the effective sample size of the best set's fit error (:mod:`hiro.analyses.diagnosis.noise`: a
    simulated trajectory's samples are strongly correlated); every set within ``bic_margin`` of
    the best on that scale is a contender, the held-out error decides among the contenders, and
    the contenders whose held-out RMS is within :data:`EQUIVALENT_HELDOUT` of the best are not
    told apart by these data: the best fit among them is kept and the others are returned as
    alternatives (an ``ambiguous`` verdict). Returns ``((ΔBIC, causes), alternatives)``."""
    scored = [s for s in scored if math.isfinite(s[2])]
    if not scored:
        return (0.0, []), []
    scored.sort(key=lambda x: x[0])
    top = scored[0]
    _, _, t, e = err_series(err, top[1])
    n_eff = _effective_n_forward(t, e, data.dt) if len(e) else float(n_fit)
    def bic_eff(x):
        return n_eff * math.log(max(x[2], 1e-300) / e0_fit) + x[3] * math.log(max(2.0, n_eff))
    eff = sorted(((bic_eff(x), x) for x in scored), key=lambda y: y[0])
    if eff[0][0] >= -bic_margin:
        return (0.0, []), []
    contenders = [x for b, x in eff if b <= eff[0][0] + bic_margin][:MAX_CONTENDERS]
    held = [(math.sqrt(err(x[1], "held")[0] / n_ho), x) for x in contenders]
    h_best = min(h for h, _ in held)
    equivalent = [(h, x) for h, x in held if h <= (1 + EQUIVALENT_HELDOUT) * h_best]
    equivalent.sort(key=lambda y: y[1][0])  # best raw fit first
    keep = equivalent[0][1]
    if verbose:
        progress(f"  output error: n_eff {n_eff:.0f} of {n_fit}; {len(contenders)} sets fit alike, "
                 f"{len(equivalent)} alike on the held-out part too", True)
        for h, x in held:
            progress(f"    {[c[0] + '@' + c[1] for c in x[1]]}: held-out RMS {h:.5f} rad", True)
    alts = []
    kept = {(family(c[0]), c[1], c[0]) for c in keep[1]}
    for h, x in equivalent[1:]:
        other = {(family(c[0]), c[1], c[0]) for c in x[1]}
        if other == kept:
            continue
        alts.append({"causes": [{"effect": c[0], "where": c[1], "params": c[2]} for c in x[1]],
                     "heldout_rms": h, "heldout_rms_kept": equivalent[0][0],
                     "differs": sorted({c[2] for c in other ^ kept} | {c[2] for c in kept ^ other}),
                     "delta_bic_eff": bic_eff(x) - bic_eff(keep)})
    return (keep[0], keep[1]), alts[:3]


def err_series(err, cs):
    return err.series(cs) if hasattr(err, "series") else (0.0, 0, np.zeros(0), np.zeros((0, 1)))


def _id_rss(id_fit_set, cand) -> float:
    ps = id_fit_set([cand], rss=True)
    return float("inf") if ps is None else ps
