"""``hiro mechanism NAME ANALYSIS``: the analyses of a mechanism as one dict (what ``--json`` prints),
a text summary, and the report files (PNG of the workspace beside the published box).

ANALYSIS is ``mobility`` (:mod:`~hiro.analyses.mech_mobility`), ``workspace``
(:mod:`~hiro.analyses.mech_workspace`; for seven-dof-haptic also the convergence check and the
assumptions table, :mod:`~hiro.analyses.mech_assumptions`) or ``singularities``
(:mod:`~hiro.analyses.mech_singular`, plus :mod:`~hiro.analyses.mech_documents` for the built-ins).
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np

from hiro.errors import HiroInputError
from hiro.mechanism import MechanismError, build, load_mechanism
from hiro.params import load_params, params_dir, value

ANALYSES = ("mobility", "workspace", "singularities")
DEFAULT_VOXEL = 0.008


def _published(spec) -> dict:
    if spec.name != "seven-dof-haptic":
        return {}
    P = load_params(params_dir() / "mechanisms.toml")
    return {"volume_m3": float(value(P, "seven_dof_haptic.published_volume")),
            "extent_m": [float(x) for x in value(P, "seven_dof_haptic.published_extent")],
            "source": "seed 000 section 2.3"}


def run(name: str, analysis: str, *, voxel: float | None = None, convergence: bool = True,
        assumptions: bool = True, samples: int | None = None, progress=None) -> tuple[dict, object]:
    """Run one analysis; returns (the JSON-able result, the workspace object or None)."""
    if analysis not in ANALYSES:
        raise HiroInputError(f"analysis {analysis!r}: use one of {', '.join(ANALYSES)}")
    spec = load_mechanism(name)
    out: dict = {"format": "hiro-mechanism/1", "mechanism": spec.name, "analysis": analysis,
                 "urdf": str(spec.urdf), "description": spec.description}
    if analysis == "mobility":
        from hiro.analyses.mech_mobility import mobility

        m = build(spec)
        out.update(mobility(m).as_dict())
        out["independent"] = list(spec.actuated)
        return out, None
    if analysis == "singularities":
        from hiro.analyses.mech_singular import singularities

        if spec.name == "seven-dof-haptic":
            from hiro.analyses.mech_documents import seven_dof_extras

            out["seven_dof"] = seven_dof_extras(build(spec))
            return out, None
        m = build(spec)
        out.update(singularities(m, samples=samples).as_dict())
        if spec.name == "urological-5dof":
            from hiro.analyses.mech_documents import urological_extras

            out["urological"] = urological_extras(build(spec))
        if spec.name == "two-dof-haptic":
            from hiro.analyses.mech_documents import statics_check

            out["statics_tau_JT_f"] = statics_check(build(spec))
        return out, None
    # workspace
    from hiro.analyses.mech_workspace import converge, workspace

    if not spec.chains:
        raise MechanismError(f"{spec.name}: the sidecar {spec.sidecar.name} has no [workspace] chains "
                             "(seed 003 gives no joint ranges for the five-bar)" if spec.name == "urological-5dof"
                             else f"{spec.sidecar}: no [[workspace.chains]]; the workspace needs chains and joint ranges")
    h = float(voxel if voxel is not None else spec.raw.get("workspace", {}).get("voxel", DEFAULT_VOXEL))
    if not (h > 0 and math.isfinite(h)) or h > 1.0:
        raise HiroInputError(f"--voxel {h}: give a voxel edge in metres, 0 < h <= 1")
    m = build(spec, constraints=False)
    if convergence:
        c = converge(m, h, progress=progress)
        w = c.coarse
        out["convergence"] = {"voxel_m": [c.coarse.h, c.fine.h],
                              "figure": [c.coarse.volume if c.coarse.volume is not None else c.coarse.area,
                                         c.fine.volume if c.fine.volume is not None else c.fine.area],
                              "relative_change": c.change, "tolerance": 0.02, "converged": c.converged,
                              "sampling_change_denser_1_5x": c.sampling_change}
    else:
        w = workspace(m, h, progress=progress)
    out.update(w.as_dict())
    if spec.name == "seven-dof-haptic":
        pub = _published(spec)
        out["published"] = pub
        out["volume_vs_published"] = (w.volume / pub["volume_m3"] - 1.0) if w.volume else -1.0
        out["extent_vs_published"] = [float(a / b - 1.0) for a, b in zip(w.extent, pub["extent_m"])]
        if assumptions:
            from hiro.analyses.mech_assumptions import assumptions_table

            out["assumptions"] = assumptions_table(h)
        else:
            out["assumptions"] = []
    return out, w


def summary(res: dict) -> str:
    """Human-readable lines of a result."""
    L = [f"{res['mechanism']}: {res['analysis']}  ({res['description']})"]
    a = res["analysis"]
    if a == "mobility":
        L.append(f"  Grübler (lambda = {res['lambda']}): N = {res['N']}, m = {res['m']}, sum l = {res['sum_l']}  ->  M = {res['M_grubler']}")
        L.append(f"  loop-closure Jacobian: {res['loop_conditions']} conditions x {res['n_dofs']} DOFs, rank {res['rank_loop_jacobian']} "
                 f"(random closed configurations {res['rank_range_random_closed']})  ->  M = {res['M_rank']}, "
                 f"redundant conditions {res['redundant_conditions']}")
        for k, v in res["variants"].items():
            L.append(f"  variant: {k}: M = {v}")
        L.append(f"  independent coordinates: {', '.join(res['independent'])}")
    elif a == "workspace":
        if res.get("volume_m3") is not None:
            L.append(f"  volume {res['volume_m3']:.5f} m^3 at voxel {res['voxel_m'] * 1000:.3g} mm; extent "
                     + " x ".join(f"{x:.4f}" for x in res["extent_m"]) + " m")
        else:
            L.append(f"  projected area {res['area_m2']:.5f} m^2 at pixel {res['voxel_m'] * 1000:.3g} mm; extent "
                     + " x ".join(f"{x:.4f}" for x in res["extent_m"]) + " m")
        c = res.get("convergence")
        if c:
            L.append(f"  convergence: {c['figure'][0]:.6g} at {c['voxel_m'][0] * 1000:.3g} mm, {c['figure'][1]:.6g} at "
                     f"{c['voxel_m'][1] * 1000:.3g} mm: change {c['relative_change'] * 100:.2f} % "
                     f"({'converged' if c['converged'] else 'NOT converged'}, tolerance 2 %)")
            if c.get("sampling_change_denser_1_5x") is not None:
                L.append(f"  sampling: joint grids 1.5x denser per joint change it by {c['sampling_change_denser_1_5x'] * 100:+.2f} %")
        L.append(f"  samples {res['samples']}; batched FK vs DART max {res['fk_vs_dart_max_m']:.2g} m")
        if res.get("published"):
            p = res["published"]
            L.append(f"  published: {p['volume_m3']} m^3, " + " x ".join(str(x) for x in p["extent_m"])
                     + f" m ({p['source']}); volume {res['volume_vs_published'] * 100:+.0f} %")
        if res.get("assumptions"):
            L.append("  assumptions (one changed at a time):")
            L.append(f"    {'key':<18} {'volume m^3':>11}  {'extent m':<24} assumption")
            for r in res["assumptions"]:
                L.append(f"    {r['key']:<18} {r['volume_m3']:>11.5f}  {' x '.join(f'{x:.3f}' for x in r['extent_m']):<24} {r['assumption']}")
    else:
        if "seven_dof" in res:
            s = res["seven_dof"]
            L.append(f"  eq. 12 (spatial Jacobian in its D-H base) from DART: max error {s['eq12_max_abs_error']:.2g}")
            r = s["ui_dependent_block_sigma_ratio_min_max"]
            L.append(f"  closed chain: the user interface's dependent block A_dep (yaw, prismatic, pitch) has "
                     f"sigma_min/sigma_max in [{r[0]:.3g}, {r[1]:.3g}] over {s['ui_dependent_block_samples']} closed "
                     f"configurations within the joint limits ({s['samples_tried']} drawn): "
                     + ("no singularity met" if r[0] > 1e-6 else f"a singular one at {s['worst_configuration']}") if r else
                     "  closed chain: no closed configuration within the joint limits was drawn")
        else:
            L.append(f"  rows {res['rows']} (translations / {res['length_scale_m']} m); nominal singular values "
                     + ", ".join(f"{x:.4g}" for x in res["nominal_singular_values"]))
            for st in res["sets"]:
                L.append(f"  {st['name']:<48} found {st['found']}/{st['samples']}, max |found - closed form| "
                         f"{st['max_error_deg']:.2g} deg, sigma_min/sigma_max there <= {st['max_sigma_ratio_at_found']:.2g}")
            if "urological" in res:
                c = res["urological"]["condition_sweep"]
                L.append(f"  condition number sweep: minimum {c['best_kappa']:.6g} at arm/l3 = {c['best_arm_over_l3']:.6g}, "
                         f"q2 - q1 = {c['best_q2_minus_q1_deg']:.6g} deg (published: {c['published']})")
                L.append(f"  Table 3 lengths (arm {c['table3_arm_m']} m): minimum {c['table3_min_kappa']:.6g} at "
                         f"q2 - q1 = {c['table3_best_q2_minus_q1_deg']:.6g} deg")
                L.append(f"  J2 (eq. 11, placeholder radii): actuators moved by each joint {res['urological']['actuators_moved_by_each_joint']}")
            if "statics_tau_JT_f" in res:
                s = res["statics_tau_JT_f"]
                L.append(f"  tau = J^T f vs DART: max error {s['max_abs_tau_error_Nm']:.2g} N m over {s['samples']} configurations; "
                         f"J vs eqs. 15-23: {s['max_abs_jacobian_error_m']:.2g} m ({s['note']})")
    return "\n".join(L)


def workspace_png(res: dict, w) -> bytes:
    """Three orthogonal sections through the workspace's centre (3-D) or the projected pixels
    (surfaces), with the published box (dashed) centred on the workspace where there is one."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    pub = res.get("published") or {}
    if w.occ.ndim == 2:
        fig, ax = plt.subplots(figsize=(5, 5))
        ext = [w.lattice.origin[0], w.lattice.origin[0] + w.h * w.occ.shape[0],
               w.lattice.origin[1], w.lattice.origin[1] + w.h * w.occ.shape[1]]
        ax.imshow(w.occ.T, origin="lower", extent=ext, cmap="Blues", interpolation="nearest")
        ax.set_xlabel(f"{w.plane[0]} [m]")
        ax.set_ylabel(f"{w.plane[1]} [m]")
        ax.set_title(f"{res['mechanism']}: projected workspace, {res['area_m2']:.4f} m²")
        ax.set_aspect("equal")
    else:
        fig, axes = plt.subplots(1, 3, figsize=(13, 4.5))
        occ, o, h = w.occ, w.lattice.origin, w.h
        centre = 0.5 * (w.lo + w.hi)
        ci = np.clip(((centre - o) / h).astype(int), 0, np.array(occ.shape) - 1)
        for ax, (a, b, c, name) in zip(axes, [(0, 1, 2, "z"), (0, 2, 1, "y"), (1, 2, 0, "x")]):
            sl = [slice(None)] * 3
            sl[c] = ci[c]
            img = occ[tuple(sl)]
            ext = [o[a], o[a] + h * occ.shape[a], o[b], o[b] + h * occ.shape[b]]
            ax.imshow(img.T, origin="lower", extent=ext, cmap="Blues", interpolation="nearest")
            if pub:
                ea, eb = pub["extent_m"][a], pub["extent_m"][b]
                ax.add_patch(Rectangle((centre[a] - ea / 2, centre[b] - eb / 2), ea, eb, fill=False, ls="--",
                                       color="tab:red", lw=1.5, label="published box"))
                ax.legend(loc="upper right", fontsize=7)
            ax.set_xlabel("xyz"[a] + " [m]")
            ax.set_ylabel("xyz"[b] + " [m]")
            ax.set_title(f"section {name} = {centre[c]:.3f} m")
            ax.set_aspect("equal")
        vol = res.get("volume_m3") or 0.0
        fig.suptitle(f"{res['mechanism']}: reachable workspace {vol:.4f} m³ (voxel {h * 1000:.3g} mm)"
                     + (f"; published {pub['volume_m3']} m³, box " + " × ".join(str(x) for x in pub["extent_m"]) + " m" if pub else ""))
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def report_files(folder: str | Path, analysis: str) -> list[Path]:
    """The files ``--report`` writes for ``analysis``: ``<analysis>.json``, ``.txt`` (and ``workspace.png``)."""
    folder = Path(folder)
    names = [f"{analysis}.json", f"{analysis}.txt"] + (["workspace.png"] if analysis == "workspace" else [])
    return [folder / n for n in names]


def check_report(folder: str | Path, analysis: str, *, force: bool = False) -> None:
    """Before any work: the parent exists, the folder is a folder, and (without ``force``) none of
    the files this analysis writes exists. Other files in the folder are never touched, so several
    analyses can share one report folder."""
    folder = Path(folder)
    if not folder.parent.is_dir():
        raise HiroInputError(f"--report {folder}: the parent folder {folder.parent} does not exist")
    if folder.exists() and not folder.is_dir():
        raise HiroInputError(f"--report {folder}: exists and is not a folder")
    for p in report_files(folder, analysis):
        if p.is_dir() or p.is_symlink():
            raise HiroInputError(f"--report: {p} is a folder or a link; name another report folder")
        if p.exists() and not force:
            raise HiroInputError(f"--report: {p} exists; add --force to replace it")


def write_report(folder: str | Path, res: dict, w, *, force: bool = False) -> list[Path]:
    """``<analysis>.json``, ``<analysis>.txt`` and (workspace) ``workspace.png`` in ``folder``.
    The folder's parent must exist; existing files are replaced only with ``force``."""
    from hiro.atomic import write_atomic

    folder = Path(folder)
    if not folder.parent.is_dir():
        raise HiroInputError(f"--report {folder}: the parent folder {folder.parent} does not exist")
    if folder.exists() and not folder.is_dir():
        raise HiroInputError(f"--report {folder}: exists and is not a folder")
    a = res["analysis"]
    files = {folder / f"{a}.json": json.dumps(res, indent=2, default=_json_default) + "\n",
             folder / f"{a}.txt": summary(res) + "\n"}
    if a == "workspace" and w is not None:
        files[folder / "workspace.png"] = None
    for p in files:
        if p.exists() and not force:
            raise HiroInputError(f"--report: {p} exists; add --force to replace it")
    folder.mkdir(exist_ok=True)
    out = []
    for p, data in files.items():
        out.append(write_atomic(p, workspace_png(res, w) if data is None else data))
    return out


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def dumps(res: dict) -> str:
    def fix(x):
        if isinstance(x, float) and not math.isfinite(x):
            return "inf" if x > 0 else ("-inf" if x < 0 else None)
        if isinstance(x, dict):
            return {k: fix(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [fix(v) for v in x]
        return x
    return json.dumps(fix(res), indent=2, default=_json_default)
