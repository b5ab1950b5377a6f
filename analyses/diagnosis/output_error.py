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
   part, ``ΔBIC = n_fit ln(E/E_nominal) + k ln n_fit``; the lowest wins if below ``−BIC_MARGIN``
   (among the contenders within the margin, the best :data:`REFINE_TOP` also with their
   parameters refitted on the fit part's forward-simulation error, :func:`refine`; the held-out
   error decides among all of them);
2. *backward on the held-out part*: the cause whose removal (the others re-estimated) raises the
   held-out RMS error least is dropped while that rise is below ``MIN_REDUCTION`` (5 %);
3. *nested laws* (:func:`simplify_nested`): a richer law of a family (position-dependent,
   Stribeck or asymmetric friction) whose extra parameters are not distinguishable from the
   simpler law's (Coulomb) by a Wald test on the forward error's covariance becomes that law;
4. no cause at all unless the set lowers the held-out RMS error by ``MIN_REDUCTION``.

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
                   "position_dependent_torque", "cogging_torque", "backlash", "transmission_compliance")


def forward_error(setup: Setup, sensors, data: Data, causes: list[tuple[str, str, dict]], part: str,
                  series: bool = False, sim_dt: float | None = None):
    """``(E, n)``: summed squared forward-simulation error [rad²] over ``part`` and its sample count
    (``series``: also the error itself, (n, n_dof), and its time stamps)."""
    from hiro.analyses.diagnosis.corrections import corrections_for

    rp = Replay(setup, sensors, corrections_for(setup, sensors, causes, data))
    t, e = rp.forward(data, part, sim_dt=sim_dt)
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
    the alternatives being the sets the data do not tell apart from the kept one (:func:`_decide`).

    The two-mass forms (:data:`DYNAMIC`: backlash, compliance) have their parameters fitted on the
    forward simulation of the fit part (:func:`_dynamic`), which can fit that part better than any
    rigid set without predicting better: the selection is run without them and with them, and the
    answer with them is kept only when its held-out error is lower by ``min_reduction``."""
    kw = dict(bic_margin=bic_margin, min_reduction=min_reduction, max_causes=max_causes, families=families,
              verbose=verbose)
    rigid = _select(setup, sensors, data, id_candidates, id_fit_set, ctx, with_dynamic=False, **kw)
    if not any(c.effect in DYNAMIC for c in id_candidates):
        return rigid
    dyn = _select(setup, sensors, data, id_candidates, id_fit_set, ctx, with_dynamic=True, **kw)
    if not any(c["effect"] in DYNAMIC for c in dyn[0]):
        return rigid

    def held(res):  # both at the same fine step: the two-mass forms are sub-stepped, which alone helps
        e, n = forward_error(setup, sensors, data, [(c["effect"], c["where"], c["params"]) for c in res[0]], "held",
                             sim_dt=COMPARE_DT)
        return math.sqrt(e / n)

    h_r, h_d = held(rigid), held(dyn)
    if verbose:
        progress(f"  two-mass forms: held-out {h_d:.5f} rad against {h_r:.5f} without them", True)
    return dyn if h_d < (1 - min_reduction) * h_r else rigid


def _select(setup: Setup, sensors, data: Data, id_candidates: list, id_fit_set, ctx, *, with_dynamic: bool,
            bic_margin: float, min_reduction: float, max_causes: int, families: dict,
            verbose: bool = False) -> tuple[list[dict], list[dict]]:
    def family(e):
        return next((f for f, m in families.items() if e in m), e)

    def err(cs, part):
        return forward_error(setup, sensors, data, [tuple(c) for c in cs], part)

    err.series = lambda cs: forward_error(setup, sensors, data, [tuple(c) for c in cs], "fit", series=True)

    # one candidate per (effect, place); for a grid hyper-parameter keep the best single ID fit
    pool: dict[tuple[str, str], object] = {}
    for c in id_candidates:
        if c.effect not in PASSIVE_EFFECTS or (c.effect in DYNAMIC and not with_dynamic):
            continue
        key = (c.effect, c.where)
        if key not in pool or _id_rss(id_fit_set, c) < _id_rss(id_fit_set, pool[key]):
            pool[key] = c
    pool_l = list(pool.values())
    if with_dynamic:
        id_fit_set, pool_l = _dynamic(setup, sensors, data, pool, pool_l, id_fit_set, err, verbose, min_reduction)
    e0_fit, n_fit = err([], "fit")
    e0_ho, n_ho = err([], "held")
    kmax = min(max_causes, MAX_SUBSET)

    def valid(sub):
        keys = [(family(c.effect), c.where) for c in sub]
        # a two-mass joint needs its rotor: backlash / compliance only beside an armature there
        rotors = {c.where for c in sub if c.effect == "armature"}
        return len(set(keys)) == len(keys) and all(c.where in rotors for c in sub if c.effect in DYNAMIC)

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
        sub_of = {(c.effect, c.where): c for c in pool_l}

        def refine_fn(cs):
            return refine(setup, sensors, data, [list(c) for c in cs], sub_of, ctx) if REFINE_OUTPUT_ERROR else cs

        best, alternatives = _decide(scored, err, data, n_fit, n_ho, e0_fit, bic_margin, family, verbose, refine_fn)
    else:  # greedy forward with joint least-squares re-estimation
        chosen: list = []
        by_place = {(c.effect, c.where): c for c in pool_l}

        def bundle(c):
            """``c`` and, for a two-mass candidate, the rotor and friction it was fitted with."""
            if c.effect not in DYNAMIC:
                return [c]
            extra = [by_place[(e, c.where)] for e in ("armature", "coulomb_friction", "viscous_friction")
                     if (e, c.where) in by_place]
            return [x for x in extra if x not in chosen and (family(x.effect), x.where) not in
                    {(family(y.effect), y.where) for y in chosen}] + [c]

        while len(chosen) < max_causes:
            step = None
            for c in pool_l:
                add = bundle(c)
                if c in chosen or len(chosen) + len(add) > max_causes or not valid(chosen + add):
                    continue
                res = evaluate(chosen + add)
                if res is not None and res[0] < best[0] - bic_margin and (step is None or res[0] < step[0][0]):
                    step = (res, add)
            if step is None:
                break
            best = step[0][:2]
            chosen.extend(step[1])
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
    chosen_cs, simpler = simplify_nested(setup, sensors, data, chosen_cs, sub_by_key, refit, ctx, verbose)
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
        if (c[0], c[1]) in simpler:
            ev["simplified_from"], ev["nested_wald"] = simpler[(c[0], c[1])]
        out.append({"effect": c[0], "where": c[1], "params": c[2], "evidence": ev})
    return out, (alternatives if chosen_cs else [])


#: Laws that contain a simpler one of their family: ``effect -> (simpler, constraints)``, each
#: constraint ``{parameter: weight}`` a linear combination of the law's parameters that is 0 on the
#: simpler law (a position-dependent friction with f_1 = f_2 = 0, a Stribeck friction with
#: f_s = f_c, an asymmetric friction with f_pos = f_neg are all a Coulomb friction).
NESTED = {
    "position_dependent_friction": ("coulomb_friction", ({"f_1": 1.0}, {"f_2": 1.0})),
    "stribeck_friction": ("coulomb_friction", ({"f_s": 1.0, "f_c": -1.0},)),
    "friction_asymmetry": ("coulomb_friction", ({"f_pos": 1.0, "f_neg": -1.0},)),
}
#: The simpler law's parameters from the richer law's (its value where the constraints hold).
NESTED_START = {
    "position_dependent_friction": lambda p: {"f_c": max(0.0, p["f_0"])},
    "stribeck_friction": lambda p: {"f_c": max(0.0, p["f_c"])},
    "friction_asymmetry": lambda p: {"f_c": max(0.0, 0.5 * (p["f_pos"] + p["f_neg"]))},
}
#: Level of the Wald test that keeps a richer law (chi-square upper tail).
NESTED_ALPHA = 0.05


def nested_wald(cs: list, keys: list[tuple[int, str]], cov: np.ndarray, i: int) -> tuple[float, int] | None:
    """``(W, q)``: the Wald statistic ``W = gᵀ (G Σ Gᵀ)⁻¹ g`` of the constraints
    (:data:`NESTED`) that make cause ``i`` of ``cs`` its family's simpler law, ``g = G x`` over the
    free parameters ``keys`` (``[(cause index, name)]``) with covariance ``Σ = cov``; ``q`` the
    number of constraints. Under the simpler law W is χ²(q). ``None`` when a parameter is missing
    or the constraints' covariance is singular."""
    eff = cs[i][0]
    if eff not in NESTED:
        return None
    pos = {k: a for a, k in enumerate(keys)}
    G = np.zeros((len(NESTED[eff][1]), len(keys)))
    for r, con in enumerate(NESTED[eff][1]):
        for name, w in con.items():
            if (i, name) not in pos:
                return None
            G[r, pos[(i, name)]] = w
    x = np.array([float(cs[a][2][k]) for a, k in keys])
    g = G @ x
    S = G @ cov @ G.T
    if not np.isfinite(S).all() or np.linalg.cond(S) > 1e12:
        return None
    return float(g @ np.linalg.solve(S, g)), len(g)


def forward_param_covariance(setup: Setup, sensors, data: Data, cs: list) -> tuple[list[tuple[int, str]], np.ndarray | None]:
    """``(keys, Σ)``: every free parameter of the set ``cs`` (``[(effect, where, params)]``) as
    ``(cause index, name)`` and their covariance from the fit part's forward-simulation error
    (:func:`hiro.analyses.diagnosis.uncertainty.forward_covariance`, central differences, the error's
    effective sample size taken at the first replay's time stamps); ``Σ`` is ``None`` when singular
    or when a replay fails."""
    from hiro.analyses.diagnosis import uncertainty as unc

    keys = [(i, k) for i, c in enumerate(cs) for k in _free(c[2])]
    if not keys:
        return keys, None
    stamps = []

    def resid(x):
        out = [[c[0], c[1], dict(c[2])] for c in cs]
        for (i, k), v in zip(keys, x):
            out[i][2][k] = float(v)
        _, _, t, e = forward_error(setup, sensors, data, [tuple(c) for c in out], "fit", series=True)
        if not stamps:
            stamps.append(t)
        return e.ravel()

    x0 = np.array([float(cs[i][2][k]) for i, k in keys])
    return keys, unc.forward_covariance(resid, x0, lambda e: _effective_n_forward(
        stamps[0], e.reshape(len(stamps[0]), -1), data.dt))


def simplify_nested(setup: Setup, sensors, data: Data, cs: list, cands: dict, refit, ctx,
                    verbose: bool = False) -> tuple[list, dict]:
    """Replace each richer law of ``cs`` whose extra freedom the data do not support by the simpler
    law of its family (:data:`NESTED`): the Wald test (:func:`nested_wald`) on the forward-simulation
    error's covariance of every free parameter (:func:`hiro.analyses.diagnosis.uncertainty.forward_covariance`,
    the fit part) keeps the richer law only when ``W`` exceeds the χ²(q) quantile at
    :data:`NESTED_ALPHA`. The simpler set is estimated twice, by the joint inverse-dynamics fit
    (``refit``) and by :func:`refine` from it, and the held-out part chooses, as between contenders.

    Why: a richer law always fits a little better, and on a free swing the forward simulation
    prefers the smooth sign of a richer law's explicit torque to DART's constraint friction at the
    log's step (a position-dependent friction with f_1 and f_2 a fraction of one standard error from
    0 beat the Coulomb friction the plant had on 26 of 53 synthetic swings). Returns the new set
    and ``{(effect, where): (the law it replaced, {W, q, critical, alpha})}``."""
    from scipy.stats import chi2

    todo = [i for i, c in enumerate(cs) if c[0] in NESTED and (NESTED[c[0]][0], c[1]) in cands
            and not any(d[0] == NESTED[c[0]][0] and d[1] == c[1] for d in cs)]
    if not todo:
        return cs, {}
    keys, cov = forward_param_covariance(setup, sensors, data, cs)
    if cov is None:
        return cs, {}
    swap, tests = {}, {}
    for i in todo:
        w = nested_wald(cs, keys, cov, i)
        if w is None or w[0] > chi2.isf(NESTED_ALPHA, w[1]):
            continue
        swap[i] = NESTED[cs[i][0]][0]
        tests[i] = {"W": w[0], "q": w[1], "critical": float(chi2.isf(NESTED_ALPHA, w[1])), "alpha": NESTED_ALPHA}
        if verbose:
            progress(f"  {cs[i][0]} at {cs[i][1]}: its extra parameters are within the noise "
                     f"(Wald {w[0]:.2f}, χ²({w[1]}) {100 * (1 - NESTED_ALPHA):.0f} % {chi2.isf(NESTED_ALPHA, w[1]):.2f}): "
                     f"{swap[i]} instead", True)
    if not swap:
        return cs, {}
    # two estimates of the simpler set, as for the contenders (_decide): the joint inverse-dynamics
    # fit and its refinement on the fit part's motion; the held-out part decides between them
    swapped = [[swap.get(i, c[0]), c[1], c[2]] for i, c in enumerate(cs)]
    fitted = refit(swapped)
    if fitted is swapped:  # the inverse-dynamics fit refused the set: start where the richer law was
        fitted = [[swap[i], c[1], NESTED_START[c[0]](c[2])] if i in swap else [c[0], c[1], dict(c[2])]
                  for i, c in enumerate(cs)]
    ests = [[list(c) for c in fitted]]
    if REFINE_OUTPUT_ERROR:
        ests.append([list(c) for c in refine(setup, sensors, data, [list(c) for c in ests[0]], cands, ctx)])
    held = [forward_error(setup, sensors, data, [tuple(c) for c in e], "held")[0] for e in ests]
    new = ests[int(np.argmin(held))]
    return [list(c) for c in new], {(swap[i], cs[i][1]): (cs[i][0], tests[i]) for i in swap}


#: Simulation step [s] of the held-out comparison with and without the two-mass forms (DART's
#: friction at a servo log's 5 ms misses a free swing by a few mrad over a 0.5 s block; the two-mass
#: forms are sub-stepped, and must not win by that alone).
COMPARE_DT = 1e-3
#: Effects whose passive form is dynamic (a two-mass joint in the forward simulation): their one
#: parameter is found on the forward-simulation error, not by the inverse dynamics' static form.
DYNAMIC = ("backlash", "transmission_compliance")
#: Ranges of the dynamic parameters: backlash gap b [rad], compliance k [N·m/rad] (the upper
#: end is about what the forward simulation's sub-steps resolve against a servo's rotor); starting
#: values of the least-squares fit, and its budget of forward simulations per start.
BACKLASH_RANGE = (1e-3, 0.3)
COMPLIANCE_RANGE = (0.01, 100.0)
DYNAMIC_STARTS = {"k": (1.0,), "b": (0.03,)}
DYNAMIC_NFEV = 8


def _dynamic(setup, sensors, data, pool, pool_l, id_fit_set, err, verbose, min_reduction=0.05):
    """The dynamic candidates' parameters on the forward-simulation error of the fit part: the
    dynamic parameter (backlash gap, compliance) together with the joint's rotor inertia, Coulomb
    and viscous friction (the inverse dynamics' static form cannot see a two-mass joint, and
    biases them), by bounded least squares (``scipy.optimize.least_squares``, log scale for the
    inertia and the dynamic parameter) from the inverse-dynamics values and :data:`DYNAMIC_STARTS`
    starting values of the dynamic parameter. Returns a fitting function that puts these values in
    for every set holding the dynamic candidate (the set's other causes from the inverse dynamics)
    and the pool without the dynamic candidates that have no armature to couple."""
    from scipy.optimize import least_squares

    fixed: dict[tuple[str, str], dict[str, dict]] = {}  # dynamic candidate -> effect -> params
    keep = []
    for c in pool_l:
        if c.effect not in DYNAMIC:
            keep.append(c)
            continue
        base = [pool[(e, c.where)] for e in ("armature", "coulomb_friction", "viscous_friction") if (e, c.where) in pool]
        if not base or base[0].effect != "armature":
            continue
        ps = id_fit_set(base)
        if ps is None:
            continue
        names = [b.effect for b in base]
        tau_eps = float(c.hyper.get("tau_eps", 0.01))
        key = "k" if c.effect == "transmission_compliance" else "b"
        lo_p, hi_p = (COMPLIANCE_RANGE if key == "k" else BACKLASH_RANGE)

        def unpack(x, names=names, key=key, tau_eps=tau_eps):
            out = {"armature": {"I_a": float(math.exp(x[0]))}}
            for i, e in enumerate(names[1:], start=1):
                out[e] = {"f_c": float(x[i])} if e == "coulomb_friction" else {"c": float(x[i])}
            p = float(math.exp(x[-1]))
            out["dyn"] = {"k": p} if key == "k" else {"b": p, "tau_eps": tau_eps}
            return out

        def resid(x, c=c, unpack=unpack):
            u = unpack(x)
            cs = [(e, c.where, p) for e, p in u.items() if e != "dyn"] + [(c.effect, c.where, u["dyn"])]
            _, _, _, e = forward_error(setup, sensors, data, cs, "fit", series=True, sim_dt=COMPARE_DT)
            return e[:, 0] if len(e) and np.isfinite(e).all() else np.full(max(1, len(e)), 1.0)

        J0 = max(ps[0]["I_a"], 1e-9)
        x_id = [math.log(J0)] + [float(list(p.values())[0]) for p in ps[1:]]
        lb = [math.log(J0 / 10)] + [0.0] * (len(ps) - 1) + [math.log(lo_p)]
        ub = [math.log(J0 * 10)] + [np.inf] * (len(ps) - 1) + [math.log(hi_p)]
        best = None
        for p0 in DYNAMIC_STARTS[key]:
            x0 = np.clip(np.array(x_id + [math.log(p0)]), np.array(lb) + 1e-9, np.where(np.isfinite(ub), ub, 1e300) - 1e-9)
            sol = least_squares(resid, x0, bounds=(lb, ub), diff_step=1e-3, max_nfev=DYNAMIC_NFEV)
            if best is None or sol.cost < best.cost:
                best = sol
        u = unpack(best.x)
        # nested test: the same rotor and friction fitted alike but rigid; the two-mass form is a
        # candidate only when it predicts the held-out part better than that by min_reduction
        def resid_rigid(x, c=c, unpack=unpack):
            v = unpack(np.r_[x, 0.0])
            cs = [(e, c.where, p) for e, p in v.items() if e != "dyn"]
            _, _, _, e = forward_error(setup, sensors, data, cs, "fit", series=True, sim_dt=COMPARE_DT)
            return e[:, 0] if len(e) and np.isfinite(e).all() else np.full(max(1, len(e)), 1.0)

        rig = least_squares(resid_rigid, best.x[:-1], bounds=(lb[:-1], ub[:-1]), diff_step=1e-3, max_nfev=DYNAMIC_NFEV)
        v = unpack(np.r_[rig.x, 0.0])
        rigid_cs = [(e, c.where, p) for e, p in v.items() if e != "dyn"]
        dyn_cs = [(e, c.where, p) for e, p in u.items() if e != "dyn"] + [(c.effect, c.where, u["dyn"])]
        h_r, n_r = forward_error(setup, sensors, data, rigid_cs, "held", sim_dt=COMPARE_DT)
        h_d, n_d = forward_error(setup, sensors, data, dyn_cs, "held", sim_dt=COMPARE_DT)
        gain = 1 - math.sqrt(h_d / n_d) / math.sqrt(h_r / n_r) if h_r > 0 else 0.0
        if verbose:
            progress(f"  {c.effect} at {c.where}: forward-simulation fit {u}; held-out gain over the same "
                     f"fit rigid {100 * gain:.1f} %", True)
        if gain < min_reduction:
            continue
        fixed[(c.effect, c.where)] = u
        keep.append(c)

    def fit_set(sub, rss: bool = False):
        dyn = [c for c in sub if (c.effect, c.where) in fixed]
        if not dyn:
            return id_fit_set(sub, rss=True) if rss else id_fit_set(sub)
        if rss:
            return 0.0  # one dynamic candidate per place: nothing to rank
        rest = [c for c in sub if (c.effect, c.where) not in fixed]
        ps = id_fit_set(rest) if rest else []
        if ps is None:
            return None
        it = iter(ps)
        out = [fixed[(c.effect, c.where)]["dyn"] if (c.effect, c.where) in fixed else next(it) for c in sub]
        for d in dyn:  # the joint's rotor and friction as they were fitted with the dynamic form
            u = fixed[(d.effect, d.where)]
            for i, c in enumerate(sub):
                if c.where == d.where and c.effect in u:
                    out[i] = dict(u[c.effect])
        return out

    return fit_set, keep


def _decide(scored, err, data, n_fit, n_ho, e0_fit, bic_margin, family, verbose, refine_fn=None):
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
    if refine_fn is not None:
        # each contender also with its parameters refitted on the motion of the fit part (refine):
        # two estimates from the fit part, and the held-out part decides between them as between sets
        contenders = contenders + [(x[0], [tuple(c) for c in refine_fn(x[1])], *x[2:])
                                   for x in contenders[:REFINE_TOP]]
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


#: Refit the contenders' parameters on the forward-simulation error of the fit part (:func:`refine`).
REFINE_OUTPUT_ERROR = True
#: Budget of one refinement (``least_squares``'s ``max_nfev``), and how many contenders (the best
#: by the fit part's effective BIC) are refined.
REFINE_NFEV = 6
REFINE_TOP = 4


def _theta(effect: str, p: dict, hyper: dict, k: int) -> np.ndarray | None:
    """The linear parameters θ (k,) of a cause whose parameters are ``p`` (the inverse of
    :meth:`EffectType.params`), or ``None`` when ``p`` is not of that form."""
    if effect == "position_dependent_torque":
        th = [p["k"], -p["k"] * p["q_0"]]
    elif effect == "stribeck_friction":
        th = [p["f_c"], p["f_s"] - p["f_c"]]
    elif effect == "cogging_torque":
        th = [p[f"{ab}_{h}"] for h in range(1, k // 2 + 1) for ab in "ab"]
    else:
        from hiro.analyses.diagnosis.effects import BY_NAME

        th = [p[n] for n in BY_NAME[effect].param_names if n in p and n not in hyper]
    return np.asarray(th, float) if len(th) == k else None


def linear_slots(cs: list, cands: dict, ctx) -> list[tuple[int, object, np.ndarray]]:
    """``[(index in cs, candidate, θ)]`` of the causes ``cs`` (``[[effect, where, params]]``) whose
    linear parameters θ are recovered from their parameters (:func:`_theta`, checked by mapping θ
    back through :meth:`EffectType.params`: a compliance's θ is 1/k); the two-mass forms, fitted on
    the forward simulation, are left out."""
    from hiro.analyses.diagnosis.effects import BY_NAME

    slots = []
    for i, (e, w, p) in enumerate(cs):
        c = cands.get((e, w))
        if c is None or e in DYNAMIC:
            continue
        th = _theta(e, p, c.hyper, c.phi.shape[2])
        if th is None or not np.isfinite(th).all():
            continue
        back = BY_NAME[e].params(th, c.hyper, ctx, w)
        if any(abs(float(back[k]) - float(p[k])) > 1e-9 * (1 + abs(float(p[k]))) for k in _free(p) if k in back):
            continue
        slots.append((i, c, th))
    return slots


def refine(setup: Setup, sensors, data: Data, cs: list, cands: dict, ctx, verbose: bool = False) -> list:
    """The parameters of the set ``cs`` (``[[effect, where, params]]``, from the inverse-dynamics
    fit) refitted on what a free swing says best, its motion: bounded nonlinear least squares
    (``scipy.optimize.least_squares``, ``trf``, at most :data:`REFINE_NFEV` evaluations) of the
    forward-simulation error of the **fit** part over the linear parameters θ of every cause,
    within each candidate's physical bounds (:meth:`EffectType.bounds`), from the
    inverse-dynamics values. The held-out part is not looked at; the result is kept only when it
    lowers the fit part's error.

    Why: an inverse-dynamics fit needs ``q̈`` from quantised positions, a regressor with noise in
    it (its coefficient, the inertia, comes out low: errors in variables) beside regressors that
    have almost none (``q`` for a spring): on a free swing of one frequency, where an armature and
    a negative spring are near-collinear, that alone tips the choice towards the spring (seen on
    the synthetic twins of the BAM logs, :mod:`hiro.analyses.bam_twin`). The forward simulation
    needs no derivative. Causes whose θ cannot be recovered from their parameters, and the
    two-mass forms (fitted on the forward simulation already), are held."""
    from scipy.optimize import least_squares

    from hiro.analyses.diagnosis.effects import BY_NAME

    slots = linear_slots(cs, cands, ctx)
    if not slots:
        return cs
    x0 = np.concatenate([s[2] for s in slots])
    lb = np.concatenate([s[1].lb if s[1].lb is not None else np.full(len(s[2]), -np.inf) for s in slots])
    ub = np.concatenate([s[1].ub if s[1].ub is not None else np.full(len(s[2]), np.inf) for s in slots])
    lb, ub = np.minimum(lb, x0), np.maximum(ub, x0)
    span = np.maximum(np.abs(x0), 1e-9)
    pad = 1e-9 * span
    x0 = np.clip(x0, np.where(np.isfinite(lb), lb + pad, -np.inf), np.where(np.isfinite(ub), ub - pad, np.inf))
    lb = np.minimum(lb, x0 - pad)
    ub = np.maximum(ub, x0 + pad)

    def unpack(x):
        out = [list(c) for c in cs]
        o = 0
        for i, c, th in slots:
            p = BY_NAME[c.effect].params(x[o:o + len(th)], c.hyper, ctx, c.where)
            out[i] = [c.effect, c.where, {**cs[i][2], **p}]
            o += len(th)
        return out

    r0 = forward_error(setup, sensors, data, [tuple(c) for c in cs], "fit", series=True)[3].ravel()
    n_res = len(r0)
    if n_res == 0 or not np.isfinite(r0).all():
        return cs
    bad = np.full(n_res, float(np.sqrt(np.mean(r0 * r0))) * 10)

    def resid(x):
        sub = unpack(x)
        if not all(BY_NAME[e].plausible(p, ctx, w) for e, w, p in (sub[i] for i, *_ in slots)):
            return bad
        e = forward_error(setup, sensors, data, [tuple(c) for c in sub], "fit", series=True)[3].ravel()
        return e if len(e) == n_res and np.isfinite(e).all() else bad

    sol = least_squares(resid, x0, bounds=(lb, ub), x_scale=span, diff_step=1e-3, max_nfev=REFINE_NFEV)
    if not (np.isfinite(sol.x).all() and 2 * sol.cost < float(r0 @ r0)):
        return cs
    out = unpack(sol.x)
    if verbose:
        progress(f"  output-error refinement: fit-part RMS {math.sqrt(float(r0 @ r0) / n_res):.5f} -> "
                 f"{math.sqrt(2 * sol.cost / n_res):.5f} rad", True)
    return out


def err_series(err, cs):
    return err.series(cs) if hasattr(err, "series") else (0.0, 0, np.zeros(0), np.zeros((0, 1)))


def _id_rss(id_fit_set, cand) -> float:
    ps = id_fit_set([cand], rss=True)
    return float("inf") if ps is None else ps
