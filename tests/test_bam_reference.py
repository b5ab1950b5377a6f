"""BAM's own simulator on the blocks ``hiro diagnose`` holds out (analyses/bam_reference.py).

BAM itself is not part of hiro: the comparison runs when ``HIRO_BAM_PATH`` names a checkout of
github.com/Rhoban/bam (``hiro bench bam --bam-simulator PATH`` prints the figures); what does not
need BAM is tested always."""

from __future__ import annotations

import os

import numpy as np
import pytest


def test_the_reference_scores_the_same_blocks_as_the_dart_replay():
    """The windows the reference hands to BAM are the held-out windows the DART replay scores:
    the same number of scored rows, each window starting at a held-out block's first row."""
    from hiro.analyses.bam import drop_logs
    from hiro.analyses.bam_reference import held_out_blocks
    from hiro.analyses.diagnosis.replay import Replay, resolve_model
    from hiro.analyses.bam import import_bam

    logs = drop_logs()
    data, windows, which = held_out_blocks(logs)
    setup = resolve_model(import_bam(logs[0]))
    t, e = Replay(setup, []).forward(data, "held")
    assert sum(b - a - 1 for a, b in windows) == len(t)
    assert sorted(set(which)) == [0, 1]  # held-out blocks on both swings
    starts = np.array([data.full_t[a] for a, _ in windows])
    assert np.all(data.masks["held"][[a for a, _ in windows]]) and np.all(np.diff(starts) > 0)


def test_hiro_causes_map_onto_bam_m1_or_are_refused():
    from hiro.analyses.bam_reference import m1_params_of_causes

    base = {"kt": 0.39, "R": 4.0, "actuator": "xl330"}
    p = m1_params_of_causes([("armature", "servo", {"I_a": 1.8e-3}), ("encoder_offset", "servo", {"delta": -0.03}),
                             ("coulomb_friction", "servo", {"f_c": 0.01})], base)
    assert p["armature"] == pytest.approx(1.8e-3 + 1.96e-5) and p["q_offset"] == pytest.approx(0.03)
    assert p["friction_base"] == 0.01 and p["friction_viscous"] == 0.0
    assert m1_params_of_causes([("position_dependent_torque", "servo", {"k": -0.1, "q_0": 0.0})], base) is None


def test_a_folder_without_bam_is_refused_with_the_reason(tmp_path, capsys):
    from hiro.cli import main

    assert main(["bench", "bam", "--bam-simulator", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path) in err and "bam/simulate.py" in err and "Traceback" not in err


@pytest.mark.skipif(not os.environ.get("HIRO_BAM_PATH"), reason="HIRO_BAM_PATH names no BAM checkout")
def test_bam_m1_in_bams_simulator_and_in_dart_agree_on_the_same_blocks():
    """BAM's published M1 in BAM's integrator and in DART on the same held-out blocks: two
    integrators of one model, so within a factor 1.5 on each swing; and hiro's diagnosis (fitted
    on both swings) is at or below M1 in BAM's simulator overall (issue 9)."""
    from hiro.analyses.bam_reference import reference

    ref = reference(os.environ["HIRO_BAM_PATH"])
    bam, dart = ref["bam_m1_in_bam"], ref["m1_in_dart"]
    for name, v in bam["per_log"].items():
        assert v == pytest.approx(dart["per_log"][name], rel=0.5), (name, v, dart)
    assert ref["hiro_in_dart"]["heldout_rms"] <= bam["heldout_rms"]


@pytest.mark.skipif(not os.environ.get("HIRO_BAM_PATH"), reason="HIRO_BAM_PATH names no BAM checkout")
def test_m1_refitted_in_bams_simulator_fits_each_swing_better_than_published():
    """An output-error refit of M1's four parameters in BAM's simulator lowers each swing's
    whole-swing error below the published parameters' and stays inside its bounds: the refit is
    what the README compares hiro's armature with."""
    from hiro.analyses.bam import drop_logs
    from hiro.analyses.bam_reference import M1_BOUNDS, M1_FREE, import_bam, refit_m1

    bam_model, bam_simulate = import_bam(os.environ["HIRO_BAM_PATH"])
    from hiro.analyses.bam import DATA

    for log in drop_logs():
        f = refit_m1(bam_model, bam_simulate, DATA / "params" / "m1.json", [log])
        assert f["rms_refitted"] < 0.8 * f["rms_published"], (log.name, f)
        for k, lo, hi in zip(M1_FREE, *M1_BOUNDS):
            assert lo <= f["params"][k] <= hi, (k, f)
