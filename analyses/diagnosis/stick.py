"""Where a joint is held by static friction (stick): found, reported, and judged on its sliding rows.

At rest a friction is not a law of q̇ but a constraint force: it holds any torque in
``[−f_s, f_s]`` (Coulomb's law is set-valued at ``q̇ = 0``), so over a dwell the residual
``r_j = τ_j − τ_ID,j`` [N·m] is the holding torque, whatever the other torques leave, and no
regressor of the vocabulary predicts it without being built from ``r_j`` itself (which the
diagnosis does not do). A high Coulomb friction on a lightly driven joint (a wrist joint of the
adversarial generator, f_c = 0.14-0.18 N·m against a command of ~0.2 N·m RMS) holds the joint at
every reversal for 60-110 ms while its controller winds up; the Coulomb law then explains the
sliding rows and not the held ones, and the joint came back ``unexplained`` (seeds 845122, 845171,
845192: held on 50, 38 and 23 % of the rows; a low torque saturation fitted the stuck rows better
than the friction). So:

* a *dwell* (:func:`hiro.analyses.diagnosis.replay._dwells`): the joint is at rest
  (``|q̇| <`` :data:`~hiro.analyses.diagnosis.replay.V_STILL`) for at least
  :data:`~hiro.analyses.diagnosis.replay.DWELL_S`, widened by half a filter window (the filter
  spreads the holding torque over that much); a joint dwells at slow reversals too;
* *held*: the residual's standard deviation over the dwell's rows exceeds :data:`STICK_RATIO` ×
  the joint's noise scale (a dwell of a clean joint leaves ``r_j`` at the noise; a held joint
  carries a holding torque that changes as the command winds up while the joint does not move:
  a constant offset does not count); reported (``held_still``: share of the rows, largest holding
  torque) in the run info and in the joint's ``unexplained`` entry if it has one;
* the selection judges a held joint on its **sliding rows** (:func:`mask_held`: the held rows
  leave that joint's own column only; the other joints keep every row), and a friction named there
  holds the joint at rest up to its static level in the extended model's residual
  (:func:`stick_residual`). 845171 and 845192: the Coulomb friction alone, f_c within 8 %; 845122:
  the friction, with arm_j4 ``unexplained`` as before.

Tried and not kept: leaving the held rows out of every joint's column (a row is one instant of the
robot). 23-50 % of the rows gone left the neighbouring wrist joints' slow noise with too few
independent samples (arm_j4 ``unexplained``, false torque offsets); 276539 was unchanged.
Judging a held joint on its sliding rows alone fits ``f_c`` on the velocity law's own support and
gives the other joints all their rows."""

from __future__ import annotations

import numpy as np

#: A dwell is *held* when the residual's standard deviation over it exceeds this many noise scales.
STICK_RATIO = 4.0
#: Smallest share of a joint's rows held for it to be reported.
MIN_SHARE = 0.05


def held_masks(data, rows_idx: np.ndarray, r: np.ndarray, sigma: np.ndarray) -> dict[int, np.ndarray]:
    """The selection rows at which each joint is held by static friction: ``{column: mask (n,) bool}``
    for the joints held on at least :data:`MIN_SHARE` of the rows.

    ``data``: the :class:`~hiro.analyses.diagnosis.replay.Data` (its ``dwell`` mask, (n_data,
    n_dof) bool, ``None`` on a passive log); ``rows_idx`` (n,): the selection rows' indices into
    ``data``; ``r`` (n, n_dof) [N·m]: their nominal residual; ``sigma`` (n_dof,) [N·m]: the noise scale."""
    out: dict[int, np.ndarray] = {}
    if data.dwell is None or not len(rows_idx):
        return out
    from hiro.analyses.diagnosis.replay import _runs

    order = np.argsort(rows_idx, kind="stable")
    sorted_idx = rows_idx[order]
    for j in np.flatnonzero(data.dwell.any(axis=0)):
        mark = np.zeros(len(rows_idx), bool)
        for a, b in _runs(data.dwell[:, j]):
            lo, hi = np.searchsorted(sorted_idx, [a, b])
            sel = order[lo:hi]
            if len(sel) > 2 and np.std(r[sel, j]) > STICK_RATIO * sigma[j]:
                mark[sel] = True
        if mark.mean() >= MIN_SHARE:
            out[int(j)] = mark
    return out


def held_rows(joints: list[str], r: np.ndarray, masks: dict[int, np.ndarray]) -> dict[str, dict]:
    """The report of the joints held by static friction: ``{joint: {"rows", "share",
    "holding_torque_max" [N·m]}}`` from the masks of :func:`held_masks` (over the selection rows),
    ``r`` (n, n_dof) [N·m] their nominal residual, ``joints`` the column names."""
    return {joints[j]: {"rows": int(m.sum()), "share": float(m.mean()),
                        "holding_torque_max": float(np.abs(r[m, j]).max())}
            for j, m in masks.items()}


def mask_held(cands, r: np.ndarray, masks: dict[int, np.ndarray], ne, nf: int):
    """The selection's view of a joint held by static friction: its held rows left out of its own
    column (a friction law of q̇ is fitted and judged on the sliding rows; the other joints keep
    every row). ``r`` (n, n_dof) [N·m] and each candidate's regressor on that column are set to 0
    on the held rows (the candidates' ``phi`` replaced by masked copies, in place), the effective
    sample sizes ``ne = (fit, held-out)`` (n_dof,) scaled by the share of each part's rows kept.
    Returns ``(r_masked, ne_masked)``."""
    if not masks:
        return r, ne
    r = r.copy()
    ne = None if ne is None else (ne[0].copy(), ne[1].copy())
    for j, m in masks.items():
        r[m, j] = 0.0
        if ne is not None:
            ne[0][j] *= max(1.0 - float(m[:nf].mean()), 0.05)
            ne[1][j] *= max(1.0 - float(m[nf:].mean()), 0.05) if len(m) > nf else 1.0
    for c in cands:
        cols = np.asarray(c.cols, int)
        hit = [k for k, j in enumerate(cols) if int(j) in masks]
        if hit:
            c.phi = c.phi.copy()
            for k in hit:
                c.phi[masks[int(cols[k])], k, :] = 0.0
    return r, ne


#: The static level [N·m] of each friction law, the torque its joint holds at rest.
STATIC_LEVEL = {"coulomb_friction": lambda p: abs(p["f_c"]),
                "stribeck_friction": lambda p: max(abs(p["f_c"]), abs(p["f_s"]))}


def stick_residual(r_ext: np.ndarray, masks: dict[int, np.ndarray], causes, joints: list[str]) -> np.ndarray:
    """The extended model's residual (n, n_dof) [N·m] with a named friction holding its joint at rest.

    On the rows where a joint is held (:func:`held_masks`) a friction is a constraint force: it
    takes whatever torque the rest of the model leaves, up to its static level ``f``
    (:data:`STATIC_LEVEL`: ``f_c`` of a Coulomb law, ``max(f_c, f_s)`` of a Stribeck one); the
    residual there is what exceeds it, ``r − clip(r, −f, f)``. ``f`` was fitted on the sliding rows
    only (:func:`mask_held`); a joint held with no friction named keeps its residual."""
    if not masks:
        return r_ext
    out = r_ext
    for c in causes:
        level = STATIC_LEVEL.get(c.effect)
        if level is None or c.where not in joints:
            continue
        j = joints.index(c.where)
        if j not in masks:
            continue
        if out is r_ext:
            out = r_ext.copy()
        m = masks[j]
        f = level(c.params)
        out[m, j] = out[m, j] - np.clip(out[m, j], -f, f)
    return out


def stick_notes(unexpl: list[dict], held: dict[str, dict]) -> None:
    """Add ``held_still`` (:func:`held_rows`) and a sentence to each ``unexplained`` entry (in
    place) whose joint is held by static friction."""
    for u in unexpl:
        h = held.get(u.get("where"))
        if h is None or u.get("signal") != "tau":
            continue
        u["held_still"] = h
        u["note"] = (u.get("note", "") + f"; the joint is held at rest on {100 * h['share']:.0f} % of the rows "
                     f"while it carries up to {h['holding_torque_max']:.3g} N m: static friction (stick), where "
                     f"a friction is a constraint force, not a law of the velocity; a friction law fitted "
                     f"on the sliding rows alone may explain the rest")
