"""hiro import bam and the diagnosis of the real BAM XL330 free swings (the two drop logs carried in
hiro/analyses/data/bam-xl330, Apache-2.0, from github.com/Rhoban/bam)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hiro.analyses.bam import import_bam
from hiro.cli import main
from hiro.logfile import read_log

def _drops():
    """The two lift-and-drop logs carried with the project (hiro/analyses/data/bam-xl330)."""
    from hiro.analyses.bam import drop_logs

    out = drop_logs()
    assert all(f.is_file() for f in out), out
    for f in out:
        assert json.loads(f.read_text())["trajectory"] == "lift_and_drop"
    return out


def test_import_bam_writes_the_log_format(tmp_path):
    src = _drops()[0]
    before = src.read_bytes()
    out = tmp_path / "drop.csv"
    assert main(["import", "bam", str(src), "--out", str(out)]) == 0
    assert src.read_bytes() == before
    log = read_log(out)
    assert log.joints == ["servo"] and log.sidecar["model"] == "bam-xl330"
    seg = log.sidecar["segments"][0]
    free = (log.t >= seg["t0"]) & (log.t <= seg["t1"])
    assert np.all(log.tau["servo"][free] == 0)
    assert np.all(np.isnan(log.tau["servo"][log.t < 1.9]))  # motor on: torque unknown
    assert 3.5 < seg["t1"] - seg["t0"] < 4.1
    assert main(["import", "bam", str(src), "--out", str(out)]) == 2  # no overwrite without --force


def test_import_bam_bad_file(tmp_path, capsys):
    p = tmp_path / "x.json"
    p.write_text(json.dumps({"entries": [{"position": 0.0}]}))
    assert main(["import", "bam", str(p), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert "entries[0]" in err and "timestamp" in err and "\n" not in err.strip()


def test_bam_free_swing_diagnosis(tmp_path):
    """The rigid pendulum is far off on the free swings; the diagnosis names friction and rotor
    inertia and the extended model cuts the held-out error (the other drop log) by >= 80 %."""
    from hiro.analyses.diagnosis.core import diagnose

    a, b = (import_bam(f) for f in _drops())
    for fit, held in ((a, b), (b, a)):
        d = diagnose(fit, heldout=held, keep_series=False)
        names = {c.effect for c in d.causes}
        assert "armature" in names, names
        assert names & {"coulomb_friction", "viscous_friction", "stribeck_friction"}, names
        assert d.gain["signal"] == "q_forward"
        assert np.degrees(d.nominal["q_forward"]["servo"]["all"]) > 8.0  # the rigid model is far off
        assert d.gain["reduction"] >= 0.8, d.gain
        arm = next(c.params["I_a"] for c in d.causes if c.effect == "armature")
        assert 0.5 * 1.81e-3 < arm < 2 * 1.81e-3  # beside the published M1 value


def test_fitted_values_in_params_agree_with_a_fresh_diagnosis():
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.params import load_params, params_dir, value

    P = load_params(params_dir() / "bam_xl330.toml")
    a, b = (import_bam(f) for f in _drops())
    for fit, held, sec in ((a, b, "fitted_kp100"), (b, a, "fitted_kp400")):
        d = diagnose(fit, heldout=held, keep_series=False)
        got = {c.effect: next(iter(c.params.values())) for c in d.causes}
        for key in [k.split(".", 1)[1] for k in P if k.startswith(sec + ".") and k != sec + ".heldout_reduction"]:
            assert key in got, (sec, key, got)
            assert got[key] == pytest.approx(value(P, f"{sec}.{key}"), rel=0.02), (sec, key)
        assert d.gain["reduction"] == pytest.approx(value(P, f"{sec}.heldout_reduction"), abs=0.005)
