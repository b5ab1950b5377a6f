"""``hiro bench bam``: the BAM free swings on the blocks ``hiro diagnose`` holds out, in DART and in
BAM's own simulator (:mod:`hiro.analyses.bam_reference`).

* hiro's diagnosis fitted on both swings together, held-out RMS [rad] (DART);
* BAM's published M1 in the DART model (``--baseline``), same blocks;
* with ``--bam-simulator PATH`` (a checkout of github.com/Rhoban/bam: the folder that holds the
  ``bam`` package; default ``$HIRO_BAM_PATH``, else an installed ``bam``): every published xl330
  model M1-M6 in BAM's simulator on the same blocks, hiro's causes there when they are M1 terms, and
  M1's four free parameters (armature, Coulomb, viscous, offset) refitted there to each swing alone
  and to both (what these swings say of the armature in BAM's own integrator).
  Without BAM the figures say why it could not run.
"""

from __future__ import annotations

import os

DESCRIPTION = "BAM free swings: hiro's diagnosis vs BAM's published M1-M6, in DART and in BAM's simulator"


def add_arguments(p) -> None:
    p.add_argument("--bam-simulator", metavar="PATH", default=None,
                   help="folder of a BAM checkout holding the bam package (default $HIRO_BAM_PATH or an installed bam)")


def run(args) -> dict:
    from hiro.analyses.bam_reference import BamUnavailable, reference
    from hiro.errors import HiroInputError

    path = getattr(args, "bam_simulator", None) or os.environ.get("HIRO_BAM_PATH")
    try:
        ref = reference(path)
    except BamUnavailable as exc:
        if getattr(args, "bam_simulator", None):
            raise HiroInputError(str(exc)) from None
        return _dart_only(str(exc))
    out = {"blocks": ref["blocks"], "bam_source": ref["bam_source"]}
    for key, v in ref.items():
        if isinstance(v, dict) and "heldout_rms" in v:
            out[f"{key}_heldout_rms_rad"] = v["heldout_rms"]
            for name, x in v.get("per_log", {}).items():
                out[f"{key}_{_kp(name)}_rad"] = x
        elif key == "hiro_in_bam":
            out[key] = v
    for m in ("m1", "m3"):  # what the swings alone say in BAM's own simulator and model
        for names, f in ref.get(f"{m}_refit_in_bam", {}).items():
            label = "+".join(_kp(n) for n in names.split("+"))
            out[f"{m}_refit_in_bam_{label}_armature_vs_published_pct"] = 100.0 * (f["armature_ratio"] - 1.0)
            out[f"{m}_refit_in_bam_{label}"] = ", ".join(f"{k} {x:.4g}" for k, x in f["params"].items()) + (
                f"; whole-swing RMS {f['rms_published']:.4f} rad published, {f['rms_refitted']:.4f} refitted")
    out["hiro_causes"] = ", ".join(ref["hiro_in_dart"]["causes"])
    return out


def _kp(name: str) -> str:
    from hiro.analyses.bam import DROP_LOGS

    return {DROP_LOGS[0]: "kp100", DROP_LOGS[1]: "kp400"}.get(name, name)


def _dart_only(reason: str) -> dict:
    from hiro.analyses.bam import DATA, drop_logs, import_bam
    from hiro.analyses.diagnosis import diagnose

    logs = drop_logs()
    hl = [import_bam(p) for p in logs]
    for lg, p in zip(hl, logs):
        lg.path = p
    d = diagnose(hl, keep_series=False, baseline=DATA / "params" / "m1.json")
    b = d.info["baseline"]
    out = {"hiro_in_dart_heldout_rms_rad": d.gain["heldout_rms_after"], "m1_in_dart_heldout_rms_rad": b["heldout_rms_after"]}
    for key, src in (("hiro_in_dart", d.gain), ("m1_in_dart", b)):
        for name, x in src.get("per_log", {}).items():
            out[f"{key}_{_kp(os.path.basename(name))}_rad"] = x["heldout_rms_after"]
    out["bam_simulator"] = f"not run: {reason}"
    return out
