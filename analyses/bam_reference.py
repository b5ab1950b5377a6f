"""BAM's own simulator on the blocks that ``hiro diagnose`` holds out (an optional reference).

Issue 9 asks that the diagnosis, fitted on both BAM free swings together, miss the held-out
blocks by no more than BAM's published M1 parameters do *in BAM's simulator*. This module runs
that simulator: it imports BAM (github.com/Rhoban/bam, Apache-2.0; ``bam.model.load_model`` and
``bam.simulate.Simulator``) from a source folder the user names (``--bam-simulator PATH``, the
folder that holds the ``bam`` package) or from an installed ``bam`` package. Nothing of BAM is
copied into hiro; without BAM the functions raise :class:`BamUnavailable` with the reason.

**The same blocks.** The logs are imported (:func:`hiro.analyses.bam.import_bam`), concatenated
and prepared exactly as ``hiro diagnose LOG LOG`` does (:func:`hiro.analyses.diagnosis.replay.prepare`);
the held-out windows are :func:`hiro.analyses.diagnosis.replay.forward_windows` of the held-out part,
the ones the DART replay scores. Each window starts from the measured, Savitzky-Golay-filtered
state ``(q̂, q̇̂)`` at its first row (hiro's start too) and BAM's ``Simulator.step(0, False, dt)``
(motor off: only gravity, friction and the rotor act) runs to its end; the error is
``q_BAM(t_k) − q̂(t_k)`` [rad] on rows ``a+1 .. b−1`` of each window, as in DART.

BAM's state ``q`` is the *reading*; the gravity torque is evaluated at ``q + q_offset``. Its
pendulum is a point mass ``m l²`` (no arm mass: these logs have none), hiro's a sphere of
radius 0.01 m at the same place (``+1.96e-5`` kg·m², 0.4 % of ``m l²``); BAM's gravity
9.80665 m/s², hiro's 9.81.

The integrator (``bam/simulate.py``): the friction budget ``τ_f = f_c + c|q̇|`` clips the torque
that would stop the joint within one step, ``q̇ += (τ_net/I) dt``, ``q += q̇ dt + ½ q̈ dt²``
(explicit, at the log's 5 ms) — a numerical scheme that differs from DART's and for which BAM's
parameters were identified.
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

import numpy as np


class BamUnavailable(RuntimeError):
    """BAM cannot be imported or run here (the message says why)."""


def import_bam(path: str | Path | None = None):
    """``(bam.model, bam.simulate)`` from the source folder ``path`` (holding ``bam/``) or the
    installed package; raises :class:`BamUnavailable` with the reason."""
    if path is not None:
        p = Path(path)
        if (p / "bam" / "simulate.py").is_file():
            root = p
        elif (p / "simulate.py").is_file() and p.name == "bam":
            root = p.parent
        else:
            raise BamUnavailable(f"--bam-simulator {path}: no bam/simulate.py there (give the folder of a "
                                 f"checkout of github.com/Rhoban/bam that holds the bam package)")
        if str(root) not in sys.path:
            sys.path.insert(0, str(root))
        for m in [m for m in sys.modules if m == "bam" or m.startswith("bam.")]:
            del sys.modules[m]  # a previously imported other copy
    try:
        model = importlib.import_module("bam.model")
        simulate = importlib.import_module("bam.simulate")
    except ModuleNotFoundError as exc:
        raise BamUnavailable(f"BAM cannot be imported: {exc} (BAM needs numpy and colorama; "
                             f"pass --bam-simulator PATH to a checkout of github.com/Rhoban/bam)") from None
    except Exception as exc:  # noqa: BLE001 - any failure of third-party code is reported, not raised
        raise BamUnavailable(f"BAM cannot be imported: {type(exc).__name__}: {exc}") from None
    return model, simulate


def published_params(bam_model_module, actuator: str = "xl330") -> dict[str, Path]:
    """The published parameter files ``params/<actuator>/m*.json`` of the imported BAM."""
    folder = Path(bam_model_module.__file__).resolve().parent / "params" / actuator
    return {p.stem: p for p in sorted(folder.glob("m*.json"))}


def _bam_log_header(path: Path) -> dict:
    doc = json.loads(Path(path).read_text(encoding="utf-8"))
    head = {k: v for k, v in doc.items() if k != "entries"}
    head.setdefault("arm_mass", head.pop("arm-mass", 0.0))  # what bam.logs.Logs does
    return head


def held_out_blocks(logs: list[Path]):
    """The prepared :class:`Data` of the BAM logs concatenated as ``hiro diagnose LOG LOG`` does,
    its held-out windows, and each window's log index."""
    from hiro.analyses.bam import import_bam as read_bam
    from hiro.analyses.diagnosis.replay import concat_many, forward_windows, prepare

    hlogs = [read_bam(p) for p in logs]
    log, starts = concat_many(hlogs) if len(hlogs) > 1 else (hlogs[0], [float(hlogs[0].t[0])])
    data = prepare(log, ["servo"])
    windows = forward_windows(data, "held")
    edges = list(starts) + [np.inf]
    which = [int(np.searchsorted(edges, data.full_t[a], side="right") - 1) for a, _ in windows]
    return data, windows, which


def simulate_blocks(bam_model, bam_simulate, params: dict | Path, logs: list[Path], data=None, windows=None,
                    which=None) -> dict:
    """BAM's simulator with ``params`` (a BAM parameter dict or file) on the held-out blocks of
    ``logs``; returns ``{"heldout_rms": rad, "per_log": {name: rad}, "rows": n}``."""
    if isinstance(params, (str, Path)):
        params = json.loads(Path(params).read_text(encoding="utf-8"))
    if data is None:
        data, windows, which = held_out_blocks(logs)
    heads = [_bam_log_header(p) for p in logs]
    errs: list[list[float]] = [[] for _ in logs]
    try:
        model = bam_model.load_model_from_dict(dict(params))
        sim = bam_simulate.Simulator(model)
        for (a, b), i in zip(windows, which):
            model.actuator.load_log(heads[i])
            sim.reset(float(data.full_q[a, 0]), float(data.full_dq[a, 0]))
            for k in range(a + 1, b):
                sim.step(0.0, False, data.dt)
                errs[i].append(float(sim.q) - float(data.full_q[k, 0]))
    except Exception as exc:  # noqa: BLE001
        raise BamUnavailable(f"BAM's simulator failed: {type(exc).__name__}: {exc}") from None
    allv = np.concatenate([np.asarray(e) for e in errs if e])
    return {"heldout_rms": float(np.sqrt(np.mean(allv ** 2))), "rows": int(len(allv)),
            "per_log": {Path(p).name: float(np.sqrt(np.mean(np.square(e)))) for p, e in zip(logs, errs) if e}}


#: The four M1 parameters an output-error refit in BAM's simulator frees (:func:`refit_m1`), with
#: their bounds: ``armature`` [kg·m²], ``friction_base`` [N·m], ``friction_viscous`` [N·m·s/rad],
#: ``q_offset`` [rad]; kt, R and the actuator stay the published ones (they act only when powered).
M1_FREE = ("armature", "friction_base", "friction_viscous", "q_offset")
M1_BOUNDS = ((1e-5, 0.0, 0.0, -0.2), (1e-2, 0.1, 0.05, 0.2))
#: M3 (load-dependent friction ``friction_base + μ |τ_gravity|``) frees M1's four and ``μ``
#: (``load_friction_base``, within BAM's own bound 0-0.5).
M3_FREE = M1_FREE + ("load_friction_base",)
M3_BOUNDS = (M1_BOUNDS[0] + (0.0,), M1_BOUNDS[1] + (0.5,))


def refit_m1(bam_model, bam_simulate, base: dict | Path, logs: list[Path], free=M1_FREE, bounds=M1_BOUNDS) -> dict:
    """BAM's M1 with its four free parameters (:data:`M1_FREE`; or another published model with
    ``free`` and ``bounds``, e.g. :data:`M3_FREE`) refitted, in BAM's own simulator,
    to the free swings of ``logs`` (one log, or several together): the output error
    ``q_BAM(t_k) − q̂(t_k)`` over each log's whole free swing, each started from its measured state
    (the ``"all"`` windows of :func:`hiro.analyses.diagnosis.replay.forward_windows`), minimised by
    ``scipy.optimize.least_squares`` within :data:`M1_BOUNDS` from the published values.

    This asks what the swings alone say in the integrator and model for which BAM's parameters
    were identified (BAM fitted them on many logs of one servo, actuated ones too), and so how far
    any estimator fitted on these swings can come to the published armature. Returns the fitted
    parameters, the armature's ratio to the published one, the RMS [rad] with the published and
    with the refitted parameters, and the rows."""
    from scipy.optimize import least_squares

    from hiro.analyses.bam import import_bam as read_bam
    from hiro.analyses.diagnosis.replay import forward_windows, prepare

    if isinstance(base, (str, Path)):
        base = json.loads(Path(base).read_text(encoding="utf-8"))
    runs = []
    for p in logs:
        d = prepare(read_bam(p), ["servo"])
        runs.append((d, forward_windows(d, "all"), _bam_log_header(p)))

    def error(x: np.ndarray) -> np.ndarray:
        model = bam_model.load_model_from_dict(dict(base, **dict(zip(free, map(float, x)))))
        sim = bam_simulate.Simulator(model)
        out = []
        for d, windows, head in runs:
            model.actuator.load_log(head)
            for a, b in windows:
                sim.reset(float(d.full_q[a, 0]), float(d.full_dq[a, 0]))
                for k in range(a + 1, b):
                    sim.step(0.0, False, d.dt)
                    out.append(float(sim.q) - float(d.full_q[k, 0]))
        return np.asarray(out)

    x0 = np.array([float(base[k]) for k in free])
    try:
        e0 = error(x0)
        fit = least_squares(error, x0, bounds=bounds, diff_step=1e-3)
    except Exception as exc:  # noqa: BLE001
        raise BamUnavailable(f"BAM's simulator failed: {type(exc).__name__}: {exc}") from None
    return {"params": dict(zip(free, map(float, fit.x))), "armature_ratio": float(fit.x[0] / x0[0]),
            "rms_published": float(np.sqrt(np.mean(e0 ** 2))), "rms_refitted": float(np.sqrt(np.mean(fit.fun ** 2))),
            "rows": int(len(fit.fun))}


def m1_params_of_causes(causes, base: dict) -> dict | None:
    """hiro's causes as a BAM M1 parameter dict (``base``: kt, R, actuator), or ``None`` when a
    cause has no M1 counterpart (a spring, a torque offset, ...). Armature: hiro's added rotor
    inertia plus the sphere's own inertia that BAM's point-mass pendulum lacks."""
    out = {"model": "m1", "actuator": base.get("actuator", "xl330"), "kt": base["kt"], "R": base["R"],
           "armature": 1.96e-5, "friction_base": 0.0, "friction_viscous": 0.0, "q_offset": 0.0}
    for c in causes:
        e, p = (c.effect, c.params) if hasattr(c, "effect") else (c[0], c[2])
        if e == "armature":
            out["armature"] += p["I_a"]
        elif e == "coulomb_friction":
            out["friction_base"] = p["f_c"]
        elif e == "viscous_friction":
            out["friction_viscous"] = p["c"]
        elif e == "encoder_offset":
            out["q_offset"] = -p["delta"]
        else:
            return None
    return out


def reference(bam_path: str | Path | None = None, logs: list[Path] | None = None) -> dict:
    """Every published xl330 model of BAM (M1-M6) in BAM's simulator on the held-out blocks of
    ``hiro diagnose`` on both BAM free swings, beside hiro's own diagnosis (DART) and BAM's M1 in
    the DART model (``--baseline``) on the same blocks; hiro's causes in BAM's simulator when
    they are all M1 terms; and M1's four free parameters (and M3's five) refitted in BAM's
    simulator to each swing and to both (:func:`refit_m1`)."""
    from hiro.analyses.bam import DATA, drop_logs, import_bam as read_bam
    from hiro.analyses.diagnosis import diagnose

    bam_model, bam_simulate = import_bam(bam_path)
    logs = [Path(p) for p in (logs or drop_logs())]
    data, windows, which = held_out_blocks(logs)
    out: dict = {"blocks": len(windows), "bam_source": str(Path(bam_model.__file__).resolve().parent)}
    pub = published_params(bam_model)
    for name, path in pub.items():
        out[f"bam_{name}_in_bam"] = simulate_blocks(bam_model, bam_simulate, path, logs, data, windows, which)
    ours = DATA / "params" / "m1.json"
    out["carried_m1_in_bam"] = simulate_blocks(bam_model, bam_simulate, ours, logs, data, windows, which)
    hlogs = [read_bam(p) for p in logs]
    for lg, p in zip(hlogs, logs):
        lg.path = p  # the per-log figures are keyed by the log's name
    d = diagnose(hlogs, keep_series=False, baseline=ours)
    out["hiro_in_dart"] = {"heldout_rms": d.gain["heldout_rms_after"],
                           "per_log": {Path(k).name: v["heldout_rms_after"] for k, v in d.gain.get("per_log", {}).items()},
                           "causes": sorted(f"{e}@{w}" for e, w in d.names())}
    b = d.info["baseline"]
    out["m1_in_dart"] = {"heldout_rms": b["heldout_rms_after"],
                         "per_log": {Path(k).name: v["heldout_rms_after"] for k, v in b.get("per_log", {}).items()}}
    m1 = json.loads(ours.read_text(encoding="utf-8"))
    p = m1_params_of_causes(d.causes, m1)
    out["hiro_in_bam"] = (simulate_blocks(bam_model, bam_simulate, p, logs, data, windows, which) if p is not None
                          else "not an M1 set of causes: " + ", ".join(out["hiro_in_dart"]["causes"]))
    sets = [[q] for q in logs] + ([logs] if len(logs) > 1 else [])
    out["m1_refit_in_bam"] = {"+".join(q.name for q in ls): refit_m1(bam_model, bam_simulate, m1, ls) for ls in sets}
    if "m3" in pub:  # the load-dependent model: does its load term move the armature of these swings?
        m3 = json.loads(Path(pub["m3"]).read_text(encoding="utf-8"))
        out["m3_refit_in_bam"] = {"+".join(q.name for q in ls): refit_m1(bam_model, bam_simulate, m3, ls, M3_FREE,
                                                                         M3_BOUNDS) for ls in sets}
    return out
