"""Where a joint is held by static friction (stick): a finding the ``unexplained`` verdict names.

At rest a friction is not a law of q̇ but a constraint force: it holds any torque in
``[−f_s, f_s]`` (Coulomb's law is set-valued at ``q̇ = 0``), so over a dwell the residual
``r_j = τ_j − τ_ID,j`` [N·m] is the holding torque, whatever the other torques leave, and no
regressor of the vocabulary predicts it without being built from ``r_j`` itself (which the
diagnosis does not do). A high Coulomb friction on a lightly driven joint (a wrist joint of the
adversarial generator, f_c = 0.14-0.18 N·m against a command of ~0.2 N·m RMS) holds the joint at
every reversal for 60-110 ms while its controller winds up; the Coulomb law then explains the
sliding rows and not the held ones, and the joint comes back ``unexplained`` (seeds 845122, 845171,
845192: held on 50, 38 and 23 % of the rows). The entry says so
(``held_still``), with the share of the rows held and the largest holding torque:

* a *dwell* (:func:`hiro.analyses.diagnosis.replay._dwells`): the joint is at rest
  (``|q̇| <`` :data:`~hiro.analyses.diagnosis.replay.V_STILL`) for at least
  :data:`~hiro.analyses.diagnosis.replay.DWELL_S`, widened by half a filter window (the filter
  spreads the holding torque over that much); a joint dwells at slow reversals too;
* *held*: the residual's standard deviation over the dwell's rows exceeds :data:`STICK_RATIO` ×
  the joint's noise scale (a dwell of a clean joint leaves ``r_j`` at the noise; a held joint
  carries a holding torque that changes as the command winds up while the joint does not move:
  a constant offset does not count).

Tried and not kept: leaving the held rows out of the fits (of every joint: a row is one instant of
the robot). With the first detector (one encoder count for 30 ms, RMS criterion) 845171 is named
exactly (f_c 0.177 N·m, +6 %) but 845122 and 845192 are not (the wrist joints beside arm_j6 come
back ``unexplained``); with this detector, which also finds the dwells where the encoder dithers by
a count, 845171 and 845122 get the Coulomb friction plus a false torque offset on arm_j6 and
arm_j4 ``unexplained``, and 276539 (exact before) is unchanged. 23-50 % of the rows gone leave the
wrist's slow noise with too few independent samples."""

from __future__ import annotations

import numpy as np

#: A dwell is *held* when the residual's standard deviation over it exceeds this many noise scales.
STICK_RATIO = 4.0
#: Smallest share of a joint's rows held for it to be reported.
MIN_SHARE = 0.05


def held_rows(data, rows_idx: np.ndarray, r: np.ndarray, sigma: np.ndarray) -> dict[str, dict]:
    """The joints held by static friction on the selection rows.

    ``data``: the :class:`~hiro.analyses.diagnosis.replay.Data` (its ``dwell`` mask, (n_data,
    n_dof) bool, ``None`` on a passive log); ``rows_idx`` (n,): the selection rows' indices into
    ``data``; ``r`` (n, n_dof) [N·m]: their nominal residual; ``sigma`` (n_dof,) [N·m]: the noise
    scale. Returns ``{joint: {"rows", "share", "holding_torque_max" [N·m]}}`` for the joints held
    on at least :data:`MIN_SHARE` of the rows."""
    out: dict[str, dict] = {}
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
        share = float(mark.mean())
        if share >= MIN_SHARE:
            out[data.joints[j]] = {"rows": int(mark.sum()), "share": share,
                                   "holding_torque_max": float(np.abs(r[mark, j]).max())}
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
