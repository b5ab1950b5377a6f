"""hiro diagnose: hidden effects drawn at random from a seed are named, clean logs give no cause,
the command line writes its outputs atomically and refuses bad input in one line."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from hiro.analyses.diagnosis.core import diagnose
from hiro.analyses.diagnosis.hidden import draw, score
from hiro.cli import main
from hiro.logfile import read_log, write_log
from hiro.params import params_dir

# seeds never used while the thresholds were chosen; which effect, where and how large is drawn
# from the seed inside the generator, the diagnosis sees only the log
DRAWS = [("hiro3", 7001), ("hiro3", 7002), ("hiro3+knife", 7003), ("hiro3+knife", 7004),
         ("pendulum", 7005), ("pendulum", 7006)]


def test_hidden_effects_are_named():
    results = []
    for setup, seed in DRAWS:
        case = draw(seed, duration=5.0, setups=(setup,))
        d = diagnose(case.log, keep_series=False)
        sc = score(case, d.names())
        results.append((setup, [(h.effect, h.where) for h in case.hidden], sorted(d.names()), sc["hit"],
                        d.gain["reduction"]))
        if sc["hit"]:
            assert d.gain["reduction"] > 0.3, results[-1]
    hits = sum(r[3] for r in results)
    assert hits >= len(DRAWS) - 1, results


@pytest.mark.parametrize("setup, seed", [("hiro3", 7101), ("hiro3+knife", 7102), ("pendulum", 7103)])
def test_clean_noisy_logs_give_no_cause(setup, seed):
    case = draw(seed, duration=5.0, setups=(setup,), clean=True)
    d = diagnose(case.log, keep_series=False)
    assert d.causes == [], [(c.effect, c.where, c.evidence) for c in d.causes]
    assert d.to_json()["causes"] == []


@pytest.fixture(scope="module")
def pendulum_log(tmp_path_factory):
    case = draw(7201, duration=4.0, setups=("pendulum",), n_effects=1)
    p = tmp_path_factory.mktemp("diag") / "pend.csv"
    write_log(p, case.log)
    return p, case


def test_cli_report_json_and_no_overwrite(pendulum_log, tmp_path, capsys):
    log, case = pendulum_log
    rep, js = tmp_path / "rep", tmp_path / "d.json"
    assert main(["diagnose", str(log), "--report", str(rep), "--json", str(js), "--quiet"]) == 0
    doc = json.loads(js.read_text())
    assert doc["format"] == "hiro-diagnosis/1"
    assert set(doc) >= {"nominal", "causes", "extended", "gain"}
    assert set(doc["gain"]) >= {"heldout_rms_before", "heldout_rms_after", "reduction"}
    for c in doc["causes"]:
        assert set(c) >= {"effect", "where", "params", "evidence", "gain"}
    assert {"summary.txt", "diagnosis.json", "residuals.png", "gain.png"} <= {p.name for p in rep.iterdir()}
    before = (rep / "summary.txt").read_bytes()
    capsys.readouterr()
    assert main(["diagnose", str(log), "--report", str(rep), "--quiet"]) == 2
    assert "exists already" in capsys.readouterr().err
    assert (rep / "summary.txt").read_bytes() == before
    assert main(["diagnose", str(log), "--report", str(rep), "--force", "--quiet"]) == 0


def test_any_urdf_with_model_option(pendulum_log):
    """The engine is not HIRO-specific: the one-joint pendulum given as a plain URDF path."""
    log, case = pendulum_log
    d = diagnose(log, params_dir() / "bam_xl330_pendulum.urdf", keep_series=False)
    assert d.joints == ["servo"]
    assert score(case, d.names())["found"]


@pytest.mark.parametrize("text, words", [
    ("t,q:servo,tau:servo\n0,0,0\n0.001,nan,0\n", ["q:servo", "row 2"]),
    ("t,q:servo,tau:servo\n0,0,0\n0,0,0\n", ["column t", "row 2"]),
    ("t,q:elbow,tau:elbow\n0,0,0\n0.001,0,0\n", ["q:elbow", "unknown joint"]),
    ("t,q:servo\n0,0\n0.001,0\n", ["tau:servo", "missing"]),
])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, text, words):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    (tmp_path / "bad.json").write_text(json.dumps({"model": "bam-xl330"}))
    digest = hashlib.sha256(p.read_bytes()).hexdigest()
    assert main(["diagnose", str(p), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err and str(p) in err
    for w in words:
        assert w in err, err
    assert hashlib.sha256(p.read_bytes()).hexdigest() == digest


def test_log_read_back_is_unchanged_by_diagnosis(pendulum_log):
    log, _ = pendulum_log
    digest = hashlib.sha256(log.read_bytes()).hexdigest()
    diagnose(log, keep_series=False)
    assert hashlib.sha256(log.read_bytes()).hexdigest() == digest
    assert np.isfinite(read_log(log).q["servo"]).all()


def test_knife_report_has_sensor_replay(tmp_path):
    """With the knife the fingertip sensors read contact forces: replay (c) and its plot."""
    from hiro.analyses.diagnosis.report import write_report

    case = draw(7301, duration=4.0, setups=("hiro3+knife",), clean=True)
    d = diagnose(case.log)
    held = [f"{f}_sensor" for f in case.log.sidecar["fingers"]]
    for s in held:
        assert s in d.nominal["force"], d.nominal["force"].keys()
        assert d.nominal["force"][s]["heldout"] < 0.1  # N: the model explains the readings (noise 5 mN, 0.5 mN m)
    write_report(tmp_path / "rep", d)
    assert (tmp_path / "rep" / "sensors.png").is_file()
