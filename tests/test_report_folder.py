"""The one report-folder rule (hiro.report_folder): a report never deletes or overwrites a file the
command did not write; `hiro simulate ... --report` and `hiro stiffness --report` follow it."""

from __future__ import annotations

import pytest

from hiro.cli import main
from hiro.errors import HiroInputError, OutputExistsError
from hiro.report_folder import MARKER, check_report_folder, is_previous_report, write_report_folder


def _fill(text):
    def fill(tmp):
        (tmp / "a.txt").write_text(text)
        (tmp / "b.png").write_bytes(b"\x89PNG" + text.encode())
    return fill


def test_new_report_then_force_replaces_only_its_own_files(tmp_path):
    r = tmp_path / "rep"
    write_report_folder(r, _fill("one"), command="test")
    assert sorted(p.name for p in r.iterdir()) == sorted(["a.txt", "b.png", MARKER])
    assert is_previous_report(r)
    with pytest.raises(OutputExistsError):
        write_report_folder(r, _fill("two"), command="test")
    assert (r / "a.txt").read_text() == "one"

    def fill_fewer(tmp):
        (tmp / "a.txt").write_text("two")

    write_report_folder(r, fill_fewer, command="test", force=True)
    assert (r / "a.txt").read_text() == "two" and not (r / "b.png").exists()   # the old report's own file
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "no temporary folder left behind"


def test_a_folder_with_a_users_file_is_never_replaced(tmp_path):
    r = tmp_path / "rep"
    write_report_folder(r, _fill("one"), command="test")
    (r / "my_log.csv").write_bytes(b"t,q:x\n0,1\n")            # the user puts data in the report folder
    for force in (False, True):
        with pytest.raises(HiroInputError, match="not a previous hiro report"):
            write_report_folder(r, _fill("two"), command="test", force=force)
    assert (r / "my_log.csv").read_bytes() == b"t,q:x\n0,1\n" and (r / "a.txt").read_text() == "one"
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "notes.txt").write_text("mine")
    with pytest.raises(HiroInputError):
        check_report_folder(plain, force=True)
    assert (plain / "notes.txt").read_text() == "mine"


def test_an_empty_folder_is_filled_in_place_and_bad_paths_are_refused(tmp_path, monkeypatch):
    e = tmp_path / "empty"
    e.mkdir()
    ino = e.stat().st_ino
    write_report_folder(e, _fill("x"), command="test")
    assert e.stat().st_ino == ino and (e / "a.txt").read_text() == "x"
    f = tmp_path / "file.json"
    f.write_text("{}")
    with pytest.raises(HiroInputError, match="not a folder"):
        check_report_folder(f, force=True)
    assert f.read_text() == "{}"
    with pytest.raises(HiroInputError, match="does not exist"):
        check_report_folder(tmp_path / "missing" / "rep")
    monkeypatch.chdir(e)
    for bad in (".", "..", str(e), str(tmp_path)):
        with pytest.raises(HiroInputError):
            check_report_folder(bad, force=True)
    monkeypatch.chdir(tmp_path.parent)
    with pytest.raises(HiroInputError, match="holds the input"):
        check_report_folder(e, force=True, inputs=[e / "a.txt"])


def test_marker_without_its_files_listed_is_not_a_previous_report(tmp_path):
    r = tmp_path / "rep"
    r.mkdir()
    (r / MARKER).write_text('{"format": "hiro-report/1", "command": "x", "files": ["a.txt"]}')
    (r / "a.txt").write_text("1")
    assert is_previous_report(r)
    (r / "data.csv").write_text("1")
    assert not is_previous_report(r)


@pytest.fixture
def no_run(monkeypatch):
    import hiro.analyses.knife_press
    import hiro.analyses.stiffness

    def boom(*a, **k):
        raise AssertionError("the experiment ran before the report folder was refused")

    monkeypatch.setattr(hiro.analyses.knife_press, "knife_press", boom)
    monkeypatch.setattr(hiro.analyses.stiffness, "sweep", boom)


def test_simulate_report_next_to_its_own_log_or_a_users_folder_is_refused(tmp_path, capsys, no_run):
    r = tmp_path / "r"
    r.mkdir()
    (r / "notes.txt").write_text("keep me")
    code = main(["simulate", "knife-press", "--duration", "0.1", "--out", str(r / "run.csv"),
                 "--report", str(r), "--force"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--report" in err, err
    code = main(["simulate", "knife-press", "--duration", "0.1", "--out", str(tmp_path / "run.csv"),
                 "--report", str(r), "--force"])
    err = capsys.readouterr().err
    assert code == 2 and "not a previous hiro report" in err, err
    code = main(["stiffness", "--report", str(r), "--force", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "not a previous hiro report" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]
    assert [p.name for p in r.iterdir()] == ["notes.txt"] and (r / "notes.txt").read_text() == "keep me"


def test_mechanism_report_is_checked_before_the_analysis_runs(tmp_path, capsys, monkeypatch):
    import hiro.analyses.mech_run

    def boom(*a, **k):
        raise AssertionError("the analysis ran before the report folder was checked")

    monkeypatch.setattr(hiro.analyses.mech_run, "run", boom)
    r = tmp_path / "rep"
    r.mkdir()
    (r / "workspace.json").write_text("mine")
    (r / "other.txt").write_text("mine too")
    code = main(["mechanism", "seven-dof-haptic", "workspace", "--report", str(r)])
    err = capsys.readouterr().err
    assert code == 2 and "--force" in err and err.count("\n") == 1, err
    code = main(["mechanism", "seven-dof-haptic", "workspace", "--report", str(tmp_path / "no" / "rep")])
    assert code == 2 and "does not exist" in capsys.readouterr().err
    assert (r / "workspace.json").read_text() == "mine" and (r / "other.txt").read_text() == "mine too"
