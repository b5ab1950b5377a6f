"""hiro.logfile: round trip, validation messages (file, column, row), input never modified."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from hiro.errors import LogFormatError, OutputExistsError
from hiro.logfile import Log, read_log, write_log


def _log(n=50):
    t = np.arange(n) * 1e-3
    return Log(
        t=t,
        q={"a": np.sin(t), "b": np.cos(t)},
        dq={"a": np.cos(t)},
        tau={"a": 0.1 * t, "b": np.where(t > 0.02, np.nan, 0.2)},
        qd={"b": np.cos(t)},
        f={"s": np.column_stack([t, 2 * t, 3 * t])},
        fd={"s": np.ones((n, 3))},
        sidecar={"model": "hiro3", "segments": [{"name": "x", "t0": 0.0, "t1": 0.01}]},
        extra={"temp": np.full(n, 28.0)},
    )


def test_round_trip(tmp_path):
    p = write_log(tmp_path / "run.csv", _log())
    assert (tmp_path / "run.json").is_file()
    log = read_log(p)
    ref = _log()
    assert log.joints == ["a", "b"] and log.sensors == ["s"]
    np.testing.assert_allclose(log.t, ref.t)
    np.testing.assert_allclose(log.q["a"], ref.q["a"], rtol=1e-9)
    assert np.isnan(log.tau["b"][-1]) and log.tau["b"][0] == 0.2
    np.testing.assert_allclose(log.f["s"], ref.f["s"], rtol=1e-9, atol=1e-12)
    assert log.sidecar["format"] == "hiro-log/1" and log.sidecar["model"] == "hiro3"
    assert log.ignored == ["temp"]
    with pytest.raises(OutputExistsError):
        write_log(p, log, force=False)


def test_finite_table_reads_exactly(tmp_path):
    """A table of finite numbers only (the whole-table fast parse) reads the values written."""
    ref = _log()
    ref.tau["b"] = np.full(len(ref.t), 0.2)
    log = read_log(write_log(tmp_path / "run.csv", ref))
    for kind in ("q", "dq", "tau", "qd"):
        for k, v in getattr(ref, kind).items():
            np.testing.assert_allclose(getattr(log, kind)[k], v, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(log.fd["s"], ref.fd["s"])


def _write(tmp_path, text, name="bad.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "text, words",
    [
        ("q:a\n1\n", ["column t", "missing"]),
        ("t,tau:a\n0,1\n", ["q:a", "missing"]),
        ("t,q:a,q:a\n0,1,1\n", ["q:a", "duplicate"]),
        ("t,q:a\n0,1\n0.1,nan\n", ["q:a", "row 2", "NaN"]),
        ("t,q:a\n0,1\n0.1,inf\n", ["q:a", "row 2"]),
        ("t,q:a\n0,1\n0.1,\n", ["q:a", "row 2", "missing value"]),
        ("t,q:a\n0,1\n0.2,1\n0.1,1\n", ["column t", "row 3", "strictly increasing"]),
        ("t,q:a,tau:a\n0,1,0\n0.1,1,1e9\n", ["tau:a", "row 2", "physical"]),
        ("t,q:a,f:s:x,f:s:y\n0,1,0,0\n", ["f:s:z", "missing"]),
        ("t,q:a\n0,1\n0.1,abc\n", ["q:a", "row 2", "not a number"]),
        ("t,q:a\n0,1\n0.1,1,2\n", ["row 2", "fields"]),
        ("t,q:a,q:b\n0,1,2,3\n0.1,1\n", ["row 1", "fields"]),  # the field counts balance over the file
        ("t,q:a\n0,1\n0.1,1.5.3\n", ["q:a", "row 2", "not a number"]),
    ],
)
def test_bad_input_one_line(tmp_path, text, words):
    p = _write(tmp_path, text)
    before = hashlib.sha256(p.read_bytes()).hexdigest()
    with pytest.raises(LogFormatError) as exc:
        read_log(p)
    msg = str(exc.value)
    assert "\n" not in msg and str(p) in msg
    for w in words:
        assert w in msg, (w, msg)
    assert hashlib.sha256(p.read_bytes()).hexdigest() == before


def test_unknown_joint_against_model(tmp_path):
    from hiro.model import load_skeleton
    from hiro.robot import hiro_urdf_path

    skel = load_skeleton(hiro_urdf_path())
    p = _write(tmp_path, "t,q:arm_j1,q:elbow\n0,0,0\n0.1,0,0\n")
    with pytest.raises(LogFormatError, match="unknown joint 'elbow'"):
        read_log(p, skel)
    p = _write(tmp_path, "t,q:arm_j1,f:nose:x,f:nose:y,f:nose:z\n0,0,0,0,0\n", "s.csv")
    with pytest.raises(LogFormatError, match="unknown sensor 'nose'"):
        read_log(p, skel)
    p = _write(tmp_path, "t,q:arm_j1\n0,0\n0.1,7\n", "lim.csv")
    with pytest.raises(LogFormatError, match="outside the joint range"):
        read_log(p, skel)
    ok = _write(tmp_path, "t,q:arm_j1,f:index_sensor:x,f:index_sensor:y,f:index_sensor:z\n0,0,1,2,3\n", "ok.csv")
    assert read_log(ok, skel).f["index_sensor"].tolist() == [[1.0, 2.0, 3.0]]


def test_bad_sidecar(tmp_path):
    p = _write(tmp_path, "t,q:a\n0,1\n", "r.csv")
    (tmp_path / "r.json").write_text("{not json")
    with pytest.raises(LogFormatError, match="r.json"):
        read_log(p)
    (tmp_path / "r.json").write_text(json.dumps({"format": "other/2"}))
    with pytest.raises(LogFormatError, match="format"):
        read_log(p)
