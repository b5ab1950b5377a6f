"""Issue 12, diagnosis part: outputs never lose a file the command did not create, the log's
``gravity`` / ``tool_pose`` sidecar keys are read, and the report says what it shows.

Every refusal is one line on stderr, exit code 2, and the input's bytes are checked after."""

from __future__ import annotations

import hashlib
import json
import shutil

import numpy as np
import pytest

from hiro.analyses.diagnosis.core import diagnose
from hiro.analyses.diagnosis.hidden import draw
from hiro.cli import main
from hiro.logfile import read_log, write_log


def _digest(p):
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _tree(folder):
    return sorted((str(p.relative_to(folder)), _digest(p) if p.is_file() else "dir") for p in folder.rglob("*"))


@pytest.fixture(scope="module")
def small_log(tmp_path_factory):
    case = draw(7401, duration=3.0, setups=("pendulum",), n_effects=1)
    p = tmp_path_factory.mktemp("outs") / "pend.csv"
    write_log(p, case.log)
    return p


def _one_line_2(capsys, code, *words):
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert "\n" not in err and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


def test_report_folder_holding_the_log_is_refused(small_log, tmp_path, capsys):
    r = tmp_path / "r"
    r.mkdir()
    shutil.copy(small_log, r / "kp100.csv")
    shutil.copy(small_log.with_suffix(".json"), r / "kp100.json")
    before = _tree(r)
    code = main(["diagnose", str(r / "kp100.csv"), "--report", str(r), "--force", "--quiet"])
    _one_line_2(capsys, code, str(r))
    assert _tree(r) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]  # no temporary folder left behind


def test_report_folder_with_foreign_files_is_refused(small_log, tmp_path, capsys):
    r = tmp_path / "notes"
    r.mkdir()
    (r / "thesis.tex").write_text("precious")
    before = _tree(r)
    code = main(["diagnose", str(small_log), "--report", str(r), "--force", "--quiet"])
    _one_line_2(capsys, code, "not a previous hiro report")
    assert _tree(r) == before


def test_report_on_a_file_is_refused_and_the_file_kept(small_log, tmp_path, capsys):
    f = tmp_path / "file.json"
    f.write_text('{"mine": 1}\n')
    digest = _digest(f)
    code = main(["diagnose", str(small_log), "--report", str(f), "--force", "--quiet"])
    _one_line_2(capsys, code, "not a folder")
    assert f.is_file() and _digest(f) == digest


def test_report_dot_is_refused(small_log, tmp_path, capsys, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(small_log, work / "pend.csv")
    shutil.copy(small_log.with_suffix(".json"), work / "pend.json")
    monkeypatch.chdir(work)
    before = _tree(tmp_path)
    for rep in (".", "./", ".."):
        code = main(["diagnose", "pend.csv", "--report", rep, "--force", "--quiet"])
        _one_line_2(capsys, code, "current folder")
    assert _tree(tmp_path) == before  # nothing moved, no '..old.*' folder


def test_previous_report_is_replaced_with_force_and_empty_folder_filled(small_log, tmp_path, capsys):
    rep = tmp_path / "rep"
    rep.mkdir()  # an empty folder the user made is written into, not replaced
    ino = rep.stat().st_ino
    assert main(["diagnose", str(small_log), "--report", str(rep) + "/", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert f"wrote report {rep}/\n" in out and "//" not in out
    assert rep.stat().st_ino == ino and (rep / "diagnosis.json").is_file()
    (rep / "summary.txt").write_text("old")
    assert main(["diagnose", str(small_log), "--report", str(rep), "--force", "--quiet"]) == 0
    assert (rep / "summary.txt").read_text() != "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_json_output_never_overwrites_an_input(small_log, tmp_path, capsys):
    log = tmp_path / "a.csv"
    shutil.copy(small_log, log)
    shutil.copy(small_log.with_suffix(".json"), tmp_path / "a.json")
    before = _tree(tmp_path)
    code = main(["diagnose", str(log), "--json", str(tmp_path / "a.json"), "--force", "--quiet"])
    _one_line_2(capsys, code, "input file")
    code = main(["diagnose", str(log), "--json", str(tmp_path), "--force", "--quiet"])
    _one_line_2(capsys, code, "is a folder")
    assert _tree(tmp_path) == before


def test_import_bam_sidecar_never_overwrites_the_raw_file(tmp_path, capsys):
    from hiro.analyses.bam import drop_logs

    x = tmp_path / "X.json"
    shutil.copy(drop_logs()[0], x)
    digest = _digest(x)
    for extra in ([], ["--force"]):
        code = main(["import", "bam", str(x), "--out", str(tmp_path / "X.csv")] + extra)
        _one_line_2(capsys, code, str(x))
    code = main(["import", "bam", str(x), "--out", str(x), "--force"])
    _one_line_2(capsys, code, ".csv")
    assert _digest(x) == digest and sorted(p.name for p in tmp_path.iterdir()) == ["X.json"]


def test_sidecar_collision_with_a_foreign_file_is_refused(tmp_path, capsys):
    from hiro.analyses.bam import drop_logs

    notes = tmp_path / "notes.json"
    notes.write_text('{"my": "notes"}\n')
    digest = _digest(notes)
    for cmd in (["simulate", "excitation", "--duration", "0.05", "--quiet"], ["import", "bam", str(drop_logs()[0])]):
        for extra in ([], ["--force"]):
            code = main(cmd + ["--out", str(tmp_path / "notes.csv")] + extra)
            _one_line_2(capsys, code, "notes.json", "not this log's sidecar")
            assert _digest(notes) == digest and not (tmp_path / "notes.csv").exists()
    # the log's own sidecar is replaced with --force (and only then)
    out = tmp_path / "drop.csv"
    assert main(["import", "bam", str(drop_logs()[0]), "--out", str(out)]) == 0
    assert main(["import", "bam", str(drop_logs()[1]), "--out", str(out)]) == 2
    assert main(["import", "bam", str(drop_logs()[1]), "--out", str(out), "--force"]) == 0
    assert drop_logs()[1].name in read_log(out).sidecar["source"]


# ---- the sidecar keys gravity and tool_pose are read ---------------------------------------------

@pytest.fixture(scope="module")
def clean_pendulum():
    return draw(7402, duration=3.0, setups=("pendulum",), clean=True).log


def test_sidecar_gravity_is_what_the_replay_uses(clean_pendulum, tmp_path):
    from hiro.analyses.diagnosis.replay import Replay, resolve_model

    log = clean_pendulum
    d0 = diagnose(log, keep_series=False)
    assert d0.info["gravity"] == [0.0, 0.0, -9.81]
    r0 = d0.nominal["tau"]["servo"]["heldout"]
    # the same motion claimed to be recorded under 20 % more gravity: the model must see it
    side = dict(log.sidecar, gravity=[0.0, 0.0, -9.81 * 1.2])
    moon = type(log)(log.t, log.q, log.dq, log.tau, log.qd, log.f, log.fd, side, log.path)
    d1 = diagnose(moon, keep_series=False)
    assert d1.info["gravity"] == pytest.approx([0.0, 0.0, -11.772])
    assert d1.nominal["tau"]["servo"]["heldout"] > 10 * r0
    # inverse dynamics at rest is exactly m g l sin q: proportional to |g|
    setup = resolve_model(moon)
    q = np.array([[0.7]])
    z = np.zeros_like(q)
    t_moon = Replay(setup, []).base_dynamics(q, z, z)
    t_earth = Replay(resolve_model(log), []).base_dynamics(q, z, z)
    assert t_moon[0, 0] == pytest.approx(1.2 * t_earth[0, 0], rel=1e-9)
    # forward simulation uses it too: with zero gravity a pendulum at rest stays at rest
    zero = resolve_model(type(log)(log.t, log.q, log.dq, log.tau, log.qd, log.f, log.fd,
                                   dict(log.sidecar, gravity=[0.0, 0.0, 0.0]), log.path))
    assert tuple(zero.gravity) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("key, value, words", [
    ("gravity", [0, -9.81], ["gravity", "3 finite numbers"]),
    ("gravity", [0, 0, -981], ["gravity", "m/s^2"]),
    ("tool_pose", {"position": [0, 0, 0], "quaternion_wxyz": [1, 1, 0, 0]}, ["tool_pose.quaternion_wxyz", "norm"]),
    ("tool_pose", {"pos": [0, 0, 0]}, ["tool_pose", "position"]),
])
def test_bad_gravity_or_tool_pose_is_one_line(small_log, tmp_path, capsys, key, value, words):
    log = tmp_path / "g.csv"
    shutil.copy(small_log, log)
    side = json.loads(small_log.with_suffix(".json").read_text())
    side[key] = value
    (tmp_path / "g.json").write_text(json.dumps(side))
    before = _tree(tmp_path)
    code = main(["diagnose", str(log), "--quiet"])
    _one_line_2(capsys, code, "g.json", *words)
    assert _tree(tmp_path) == before


def test_tool_pose_is_read_and_reported(clean_pendulum):
    log = clean_pendulum
    pose = {"position": [0.1, 0.0, 0.2], "quaternion_wxyz": [0.0, 1.0, 0.0, 0.0]}
    side = dict(log.sidecar, tool_pose=pose)
    d = diagnose(type(log)(log.t, log.q, log.dq, log.tau, log.qd, log.f, log.fd, side, log.path), keep_series=False)
    assert d.info["tool_pose"] == pose
    assert d.to_json()["info"]["tool_pose"] == pose


# ---- what the report shows -----------------------------------------------------------------------

def _captured_figures(monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    figs = {}
    real = Figure.savefig

    def save(self, fname, *a, **k):
        figs[str(fname).rsplit("/", 1)[-1]] = self
        return real(self, fname, *a, **k)

    monkeypatch.setattr(Figure, "savefig", save)
    return figs


def _title(fig):
    return " ".join([fig._suptitle.get_text() if fig._suptitle else ""] + [ax.get_title() for ax in fig.axes])


def test_report_plots_say_what_they_show(monkeypatch, tmp_path):
    """gain.png: the bars are the headline signal in the title's unit; sensors.png: one panel per
    sensor; spectrum.png has a title; the summary gives units and the row thinning."""
    from hiro.analyses.diagnosis.report import summary_text, write_report

    case = draw(7403, duration=3.0, setups=("hiro3+knife",), n_effects=1)
    d = diagnose(case.log, max_rows=1000)
    figs = _captured_figures(monkeypatch)
    write_report(tmp_path / "rep", d)
    g = d.gain
    ax = figs["gain.png"].axes[0]
    heights = [p.get_height() for p in ax.patches]
    js = g["joints"]
    assert heights[:len(js)] == pytest.approx([d.nominal[g["signal"]][j]["heldout"] for j in js])
    assert heights[len(js):] == pytest.approx([d.extended[g["signal"]][j]["heldout"] for j in js])
    assert f"[{g['unit']}]" in ax.get_title() and f"[{g['unit']}]" in ax.get_ylabel()
    assert "torque" in ax.get_title()
    sensors = list(d.nominal["force"])
    assert len(sensors) >= 3 and len(figs["sensors.png"].axes) == len(sensors)
    assert [a.get_ylabel().split("\n")[0] for a in figs["sensors.png"].axes] == sensors
    assert "spectrum" in _title(figs["spectrum.png"]).lower()
    text = summary_text(d)
    used = d.info["rows_fit"] + d.info["rows_heldout"]
    assert d.info["rows_analysable"] > used  # 3 s at 1 kHz, thinned to 1000 rows per part
    assert f"rows used: {used} of {len(case.log.t)}" in text and "thinned" in text
    for c in d.causes:
        for k, u in c.to_json()["units"].items():
            assert u, (c.effect, k)
            if u != "1":
                assert f" {u}" in text


def test_passive_gain_plot_is_in_radians(monkeypatch, tmp_path):
    from hiro.analyses.bam import drop_logs, import_bam
    from hiro.analyses.diagnosis.report import write_report

    d = diagnose(import_bam(drop_logs()[1]), max_rows=800)
    assert d.gain["signal"] == "q_forward"
    figs = _captured_figures(monkeypatch)
    write_report(tmp_path / "rep", d)
    ax = figs["gain.png"].axes[0]
    assert "[rad]" in ax.get_title() and "position" in ax.get_title()
    assert ax.patches[0].get_height() == pytest.approx(d.nominal["q_forward"]["servo"]["heldout"])
