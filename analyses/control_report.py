"""PNG report of a force-controller experiment (``--report DIR``): matplotlib, Agg.

    forces.png      fingertip force norms of the held fingers over time, with the limit
                    (the analogue of the paper's Figs. 15 and 19(d))
    pi.png          the performance index PI = α W̄_A + β W_q over time, and its two terms
    tracking.png    what the operator should feel (the environment) against what the hand
                    receives, and the error; for a tool joint the hinge torque as well
    metrics.json    the experiment's figures

The folder follows the one report rule (:mod:`hiro.report_folder`): written to a temporary
sibling and put in place; only a previous report is replaced (with ``force=True``), never a folder
holding anything else, an input or the run's own log.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hiro.report_folder import check_report_folder, write_report_folder


def check_report_dir(folder, force: bool, inputs=()) -> Path:
    """The report-folder rule of :mod:`hiro.report_folder`, checked before any work."""
    return check_report_folder(folder, force=force, inputs=inputs)


def _plots(res, tmp: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log = res.log
    t = log.t
    fig, ax = plt.subplots(figsize=(8, 4))
    for s, fd in log.fd.items():
        ax.plot(t, np.linalg.norm(log.f[s], axis=1), label=f"{s.replace('_sensor', '')} measured")
        ax.plot(t, np.linalg.norm(fd, axis=1), "--", lw=0.8, label=f"{s.replace('_sensor', '')} desired")
    lim = res.metrics.get("fingertip_force_limit_N")
    if lim:
        ax.axhline(lim, color="k", lw=0.8, ls=":", label="limit")
    ax.set_xlabel("t [s]"); ax.set_ylabel("|f| [N]"); ax.set_title(f"{title}: fingertip force norms"); ax.legend(fontsize=7)
    fig.tight_layout(); fig.savefig(tmp / "forces.png", dpi=100); plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, log.extra["pi"], label="PI")
    ax.plot(t, log.extra["w_a"], "--", label="W̄_A")
    ax.plot(t, log.extra["w_q"], ":", label="W_q")
    ax.set_xlabel("t [s]"); ax.set_title(f"{title}: performance index"); ax.legend()
    fig.tight_layout(); fig.savefig(tmp / "pi.png", dpi=100); plt.close(fig)

    hinge = [k for k in log.extra if k.startswith("tau_env:")]
    fig, axs = plt.subplots(2 if hinge else 1, 1, figsize=(8, 6 if hinge else 4), squeeze=False)
    Fe = np.column_stack([log.extra[f"F_env:{a}"] for a in "xyz"])
    Ff = np.column_stack([log.extra[f"F_felt:{a}"] for a in "xyz"])
    a0 = axs[0, 0]
    a0.plot(t, np.linalg.norm(Fe, axis=1), label="|F_env|")
    a0.plot(t, np.linalg.norm(Ff, axis=1), "--", label="|F_felt|")
    a0.plot(t, np.linalg.norm(Ff - Fe, axis=1), ":", label="|F_felt − F_env|")
    a0.set_ylabel("[N]"); a0.legend(); a0.set_title(f"{title}: force tracking")
    if hinge:
        a1 = axs[1, 0]
        for k in hinge:
            nm = k.split(":", 1)[1]
            a1.plot(t, log.extra[k], label=f"τ_env {nm}")
            a1.plot(t, log.extra[f"tau_felt:{nm}"], "--", label=f"τ_felt {nm}")
        a1.set_ylabel("[N m]"); a1.legend()
    axs[-1, 0].set_xlabel("t [s]")
    fig.tight_layout(); fig.savefig(tmp / "tracking.png", dpi=100); plt.close(fig)


def write_report(folder, res, title: str, *, force: bool = False, inputs=()) -> Path:
    """Write the PNGs and ``metrics.json`` (module docstring) through :func:`hiro.report_folder.write_report_folder`."""
    def fill(tmp: Path) -> None:
        _plots(res, tmp, title)
        (tmp / "metrics.json").write_text(json.dumps({"metrics": res.metrics, "events": res.events}, indent=2,
                                                     default=float), encoding="utf-8")

    return write_report_folder(folder, fill, command=f"hiro simulate {title}", force=force, inputs=inputs)
