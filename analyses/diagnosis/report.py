"""The diagnosis report: text summary, PNG plots (matplotlib, Agg) and the JSON, written atomically.

A report folder holds::

    summary.txt          what is wrong (per-signal RMS and structure), the causes, the gain
    diagnosis.json       the hiro-diagnosis/1 document
    residuals.png        held-out torque residual over time, nominal vs extended (worst joints)
    structure.png        residual against velocity and position for the worst joints
    spectrum.png         amplitude spectrum of the residual of the worst joints
    forward.png          forward-simulation error (held-out), nominal vs extended
    gain.png             held-out RMS per signal, before and after
    sensors.png          model-implied minus measured sensor forces (when the log has sensors)

The folder follows the one report rule of :mod:`hiro.report_folder` (written beside, put in
place with a marker listing its files; only a previous report is replaced, with ``force=True``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from hiro.atomic import write_atomic
from hiro.errors import OutputExistsError
from hiro.report_folder import check_report_folder as _check
from hiro.report_folder import write_report_folder

N_WORST = 4


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, (np.bool_,)):
        return bool(o)
    return str(o)


def _clean(o):
    """NaN/inf -> None so that the JSON is standard."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (float, np.floating)) and not math.isfinite(float(o)):
        return None
    return o


def diagnosis_json(diag) -> str:
    return json.dumps(_clean(json.loads(json.dumps(diag.to_json(), default=_json_default))), indent=2) + "\n"


def write_json(path: str | Path, diag, *, force: bool = False) -> Path:
    """Write the JSON document atomically; refuses to overwrite without ``force``."""
    path = Path(path)
    if path.exists() and not force:
        raise OutputExistsError(f"{path}: exists already (use --force to overwrite)")
    write_atomic(path, diagnosis_json(diag))
    return path


def summary_text(diag) -> str:
    """The human-readable summary (also printed by ``hiro diagnose``)."""
    info = diag.info
    lines = [f"hiro diagnose: {diag.log}", f"model: {diag.model}   rows: {info['rows_fit']} fit, "
             f"{info['rows_heldout']} held out ("
             + (f"split at t = {info['t_split']:.3f} s)" if math.isfinite(info['t_split'])
                else "alternating 0.5 s blocks)")
             + (f", held-out log {info['heldout_log']}" if info.get("heldout_log") else "")]
    if "rows_analysable" in info:
        used = info["rows_fit"] + info["rows_heldout"]
        lines.append(f"rows used: {used} of {info['rows_log']} in the log ({info['rows_analysable']} moving rows with "
                     f"every torque known"
                     + (f", evenly thinned to at most {info['max_rows_per_part']} per part)"
                        if used < info["rows_analysable"] else ")"))
    if info.get("split"):
        lines.append(f"split: {info['split']}")
    if info.get("split_warning"):
        lines.append(f"WARNING: {info['split_warning']}")
    lines += [f"filter: {info['filter']}", "", "What the nominal model gets wrong (inverse dynamics, held-out RMS):"]
    tau = diag.nominal["tau"]
    ranked = sorted(tau, key=lambda j: -(tau[j]["heldout"] / tau[j]["noise"] if tau[j]["noise"] else 0))
    lines.append(f"  {'joint':<14} {'RMS [N m]':>11} {'noise':>10} {'ratio':>6}  strongest structure")
    for j in ranked[: max(6, len(diag.causes) * 2)]:
        v = tau[j]
        st = v.get("structure", {})
        best = max(st.items(), key=lambda kv: abs(kv[1]), default=("-", 0.0))
        lines.append(f"  {j:<14} {v['heldout']:11.4g} {v['noise']:10.3g} {v['heldout'] / v['noise']:6.2f}  "
                     f"corr with {best[0]} {best[1]:+.2f}, main frequency {v.get('main_frequency_hz', float('nan')):.2f} Hz")
    fwd = diag.nominal["q_forward"]
    if fwd:
        worst = sorted(fwd, key=lambda j: -(fwd[j]["heldout"] or 0))[:3]
        lines.append("Forward simulation, held-out RMS position error: " + ", ".join(
            f"{j} {fwd[j]['heldout']:.4g} rad ({math.degrees(fwd[j]['heldout'] or 0):.2f} deg)" for j in worst)
            + ("" if not diag.info.get("passive") else
               "; whole swing from its start: " + ", ".join(f"{j} {math.degrees(fwd[j].get('all') or 0):.2f} deg" for j in worst)))
    if diag.nominal["force"]:
        lines.append("Sensors, model-implied minus measured force, held-out RMS: " + ", ".join(
            f"{s} {v['heldout']:.3g} N" for s, v in diag.nominal["force"].items()))
    lines.append("")
    if not diag.causes:
        lines.append("Causes: no significant effect (every candidate failed the BIC / held-out test).")
    else:
        lines.append("Causes (± one standard error: how closely these data fix each parameter, given the named model):")
        for c in diag.causes:
            ps = ", ".join(_with_unit(c.effect, k, v, c.std_error.get(k)) for k, v in c.params.items())
            ev = c.evidence
            g = c.gain
            lines.append(f"  {c.effect} at {c.where}: {ps}")
            lines.append(f"      evidence: ΔBIC {ev.get('delta_bic', float('nan')):.1f}, held-out reduction "
                         f"{100 * ev.get('heldout_reduction', float('nan')):.1f} %"
                         + (f", size {ev['snr']:.1f} x noise" if "snr" in ev else "")
                         + (f" ({ev['criterion']})" if "criterion" in ev else ""))
            if "simplified_from" in ev:
                w = ev.get("nested_wald", {})
                lines.append(f"      law: {c.effect}, not {ev['simplified_from']}: the richer law's extra parameters are "
                             f"within the noise (Wald {w.get('W', float('nan')):.2f} < χ²({w.get('q', '?')}) "
                             f"{100 * (1 - w.get('alpha', 0.05)):.0f} % {w.get('critical', float('nan')):.2f})")
            if g:
                lines.append(f"      gain: held-out {g['signal']} RMS {g['heldout_rms_before']:.4g} -> {g['heldout_rms_after']:.4g} "
                             f"({100 * g['reduction']:.1f} %)")
    left = diag.info.get("left_out_by_cap") or []
    if left:
        lines.append("  cause cap (--max-causes) reached; also eligible but left out: "
                     + ", ".join(f"{x['effect']} at {x['where']}" for x in left))
    for u in getattr(diag, "unexplained", []):
        lines.append(f"Unexplained at {u['where']}: held-out RMS {u['heldout_rms']:.4g} {u['unit']} = {u['ratio']:.1f} x noise, "
                     f"structured against {u['strongest']} (held-out R² {u['heldout_r2']:.2f}), main frequency "
                     f"{u['main_frequency_hz']:.2f} Hz: no candidate effect explains it")
    for a in getattr(diag, "ambiguous", []):
        k = " + ".join(f"{c['effect']}" for c in a["kept"])
        o = " + ".join(f"{c['effect']}" for c in a["alternative"])
        lines.append(f"Ambiguous: {k} or {o} fit these data alike; to separate them: {a['separating_experiment']}")
    g = diag.gain
    lines += ["", f"Verdict: {', '.join(getattr(diag, 'verdicts', []) or ['-'])}",
              f"Gain (held-out {g['signal']} RMS [{g['unit']}]): {g['heldout_rms_before']:.4g} -> "
              f"{g['heldout_rms_after']:.4g}, reduction {100 * g['reduction']:.1f} %",
              f"time: {diag.info['seconds']:.1f} s"]
    b = diag.info.get("baseline")
    if b:
        lines.insert(-1, f"Baseline {b['params']} in the DART model (held-out {b['signal']} RMS [{b['unit']}]): "
                         f"{b['heldout_rms_before']:.4g} -> {b['heldout_rms_after']:.4g}, reduction "
                         f"{100 * b['reduction']:.1f} %")
    for name, v in (g.get("per_log") or {}).items():
        lines.insert(-1, f"  {name}: held-out RMS {v['heldout_rms_before']:.4g} -> {v['heldout_rms_after']:.4g} {v['unit']}"
                         + (f" (baseline {b['per_log'][name]['heldout_rms_after']:.4g})"
                            if b and name in (b.get("per_log") or {}) else ""))
    return "\n".join(lines) + "\n"


def _with_unit(effect: str, name: str, value, std_error: float | None = None) -> str:
    """``name = value ± std_error unit`` (the standard error when the diagnosis has one)."""
    from hiro.analyses.diagnosis.effects import param_unit

    u = param_unit(effect, name)
    v = f"{value:.4g}" if isinstance(value, float) else f"{value}"
    if std_error is not None and isinstance(value, float) and math.isfinite(std_error):
        v += f" ± {std_error:.2g}"
    return f"{name} = {v}" + (f" {u}" if u and u != "1" else "")


def _worst(diag, n=N_WORST) -> list[int]:
    tau = diag.nominal["tau"]
    names = diag.joints
    order = sorted(range(len(names)), key=lambda i: -(tau[names[i]]["fit"] / tau[names[i]]["noise"]))
    return order[:n]


def plots(diag, folder: Path) -> list[str]:
    """Write the PNGs into ``folder``; returns their names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    S = diag.series
    out = []
    if not S:
        return out
    names = diag.joints
    nf = S["nf"]
    worst = _worst(diag)
    t = S["t"]
    # residuals over time (held-out rows)
    fig, axes = plt.subplots(len(worst), 1, figsize=(9, 2.2 * len(worst)), sharex=True, squeeze=False)
    for ax, i in zip(axes[:, 0], worst):
        ax.plot(t[nf:], S["r"][nf:, i], ".", ms=2, label="nominal")
        ax.plot(t[nf:], S["r_ext"][nf:, i], ".", ms=2, label="extended")
        ax.set_ylabel(f"{names[i]}\nτ res. [N m]")
    axes[0, 0].legend(loc="upper right")
    axes[-1, 0].set_xlabel("t [s] (held-out part)")
    fig.suptitle("Inverse-dynamics residual τ_meas − τ_model")
    fig.tight_layout(); fig.savefig(folder / "residuals.png", dpi=90); plt.close(fig); out.append("residuals.png")
    # structure: residual vs velocity and vs position
    fig, axes = plt.subplots(len(worst), 2, figsize=(9, 2.2 * len(worst)), squeeze=False)
    for row, i in zip(axes, worst):
        row[0].plot(S["dq"][:nf, i], S["r"][:nf, i], ".", ms=1.5)
        row[0].set_xlabel(f"q̇ {names[i]} [rad/s]"); row[0].set_ylabel("τ res. [N m]")
        row[1].plot(S["q"][:nf, i], S["r"][:nf, i], ".", ms=1.5)
        row[1].set_xlabel(f"q {names[i]} [rad]")
    fig.suptitle("Residual structure (fit part, nominal model)")
    fig.tight_layout(); fig.savefig(folder / "structure.png", dpi=90); plt.close(fig); out.append("structure.png")
    # spectrum
    fig, ax = plt.subplots(figsize=(8, 3))
    dt = float(np.median(np.diff(t[:nf]))) if nf > 2 else 1.0
    for i in worst:
        x = S["r"][:nf, i] - S["r"][:nf, i].mean()
        f = np.fft.rfftfreq(len(x), dt)
        ax.semilogy(f[1:], np.abs(np.fft.rfft(x))[1:] / len(x), label=names[i])
    ax.set_xlabel("frequency [Hz] (rows as sampled)"); ax.set_ylabel("|R(f)| [N m]"); ax.legend()
    ax.set_title("Amplitude spectrum of the inverse-dynamics residual (fit part, nominal model, worst joints)")
    fig.tight_layout(); fig.savefig(folder / "spectrum.png", dpi=90); plt.close(fig); out.append("spectrum.png")
    # forward: error, and for a passive swing the trajectories themselves
    tn, en = S["f_nom"]; te, ee = S["f_ext"]
    if len(en):
        rows = 2 if S.get("passive") else 1
        fig, axes = plt.subplots(rows, 1, figsize=(9, 3.2 * rows), sharex=True, squeeze=False)
        ax = axes[0, 0]
        j = int(np.argmax(np.sqrt(np.mean(en ** 2, axis=0))))
        ax.plot(tn, np.degrees(en[:, j]), ".", ms=2, label=f"nominal ({names[j]})")
        if len(ee):
            ax.plot(te, np.degrees(ee[:, j]), ".", ms=2, label="extended")
        ax.set_ylabel("q_sim − q_meas [deg]"); ax.legend()
        ax.set_title("Forward simulation from the measured state, measured inputs (held-out part)")
        if rows == 2:
            qm = np.interp(tn, S["full_t"], S["full_q"][:, j])
            axes[1, 0].plot(tn, np.degrees(qm), "k-", lw=1, label="measured")
            axes[1, 0].plot(tn, np.degrees(qm + en[:, j]), "-", lw=1, label="nominal model")
            if len(ee):
                axes[1, 0].plot(te, np.degrees(np.interp(te, S["full_t"], S["full_q"][:, j]) + ee[:, j]), "-",
                                lw=1, label="extended model")
            axes[1, 0].set_ylabel(f"q {names[j]} [deg]"); axes[1, 0].legend()
        axes[-1, 0].set_xlabel("t [s] (a held-out log is appended after the fit log)")
        fig.tight_layout(); fig.savefig(folder / "forward.png", dpi=90); plt.close(fig); out.append("forward.png")
    # gain: the bars are the headline signal per joint, in its unit, as the title says
    g = diag.gain
    sig_name = g["signal"]
    block = {"q_forward": "q_forward", "tau": "tau"}[sig_name]
    nom_s, ext_s = diag.nominal[block], diag.extended.get(block, {})
    js = [j for j in (g.get("joints") or list(nom_s)) if j in nom_s and nom_s[j].get("heldout") is not None]
    before = [nom_s[j]["heldout"] for j in js]
    after = [(ext_s.get(j) or {}).get("heldout") or 0.0 for j in js]
    fig, ax = plt.subplots(figsize=(8, 3.2))
    x = np.arange(len(js))
    ax.bar(x - 0.2, before, 0.4, label="nominal"); ax.bar(x + 0.2, after, 0.4, label="extended")
    ax.set_xticks(x); ax.set_xticklabels(js, rotation=60 if len(js) > 4 else 0, fontsize=7)
    what = "forward-simulated position error" if sig_name == "q_forward" else "inverse-dynamics torque residual"
    ax.set_ylabel(f"held-out RMS [{g['unit']}]"); ax.legend()
    ax.set_title(f"Gain, held-out {what} RMS [{g['unit']}]: {g['heldout_rms_before']:.3g} → "
                 f"{g['heldout_rms_after']:.3g} ({100 * g['reduction']:.0f} %)", fontsize=9)
    fig.tight_layout(); fig.savefig(folder / "gain.png", dpi=90); plt.close(fig); out.append("gain.png")
    if S["s_nom"]:
        sens = list(S["s_nom"])
        fig, axes = plt.subplots(len(sens), 1, figsize=(9, 1.8 + 1.6 * len(sens)), sharex=True, squeeze=False)
        for ax, s in zip(axes[:, 0], sens):
            ax.plot(t, np.linalg.norm(S["s_nom"][s], axis=1), ".", ms=1, label="nominal")
            if s in S["s_ext"]:
                ax.plot(t, np.linalg.norm(S["s_ext"][s], axis=1), ".", ms=1, label="extended")
            ax.set_ylabel(f"{s}\n[N]", fontsize=8)
        axes[0, 0].legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("t [s]")
        fig.suptitle("Sensors: |F_implied − F_meas| per sensor (model-implied minus measured force)")
        fig.tight_layout(); fig.savefig(folder / "sensors.png", dpi=90); plt.close(fig); out.append("sensors.png")
    return out


def check_report_folder(folder: str | Path, *, force: bool = False, inputs=()) -> Path:
    """The one report-folder rule (:mod:`hiro.report_folder`), checked before any work: refuses
    ``.`` and its parents, a folder holding an input, a file, a missing parent, a folder with
    anything but a previous report; a previous report needs ``force``."""
    return _check(folder, force=force, inputs=inputs)


def write_report(folder: str | Path, diag, *, force: bool = False, inputs=()) -> Path:
    """Write the report folder (module docstring) through :func:`hiro.report_folder.write_report_folder`:
    only a previous report is replaced (with ``force``), an empty folder is filled in place."""
    return write_report_folder(folder, lambda tmp: _fill(tmp, diag), command="hiro diagnose", force=force,
                               inputs=inputs)


def _fill(folder: Path, diag) -> None:
    write_atomic(folder / "summary.txt", summary_text(diag))
    write_atomic(folder / "diagnosis.json", diagnosis_json(diag))
    plots(diag, folder)
