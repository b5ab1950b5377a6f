"""Bad input on the command line: one line on stderr naming the argument, exit code 2, no
traceback, no hang, nothing written; output paths follow one rule (hiro.outputs.check_output),
checked before any work is done."""

from __future__ import annotations

import pytest

from hiro.cli import main
from hiro.errors import HiroInputError, OutputExistsError
from hiro.outputs import check_output


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _refused(capsys, *argv, needle):
    code, out, err = _run(capsys, *argv)
    assert code == 2, (code, out, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert needle in err, err
    return err


@pytest.fixture
def no_work(monkeypatch):
    """Every long job of the commands fails the test if it is started."""
    import hiro.analyses.connect
    import hiro.assembly
    import hiro.simulate
    import hiro.summary  # noqa: F401  (imported before patching: it binds `assemble` at import)
    import hiro.viewer.show

    def boom(*a, **k):
        raise AssertionError("work was started before the bad argument was refused")

    monkeypatch.setattr(hiro.analyses.connect, "analyse", boom)
    monkeypatch.setattr(hiro.simulate, "simulate_excitation", boom)
    monkeypatch.setattr(hiro.assembly, "assemble", boom)
    monkeypatch.setattr(hiro.viewer.show, "load_log", boom)
    monkeypatch.setattr(hiro.viewer, "load_log", boom)


@pytest.mark.parametrize("argv, needle", [
    (["connect", "knife", "--poses", "100000000000"], "--poses must be in [1, 100000]"),
    (["connect", "knife", "--poses", "0"], "--poses must be in [1, 100000]"),
    (["connect", "knife", "--poses", "3", "--seed", "-1"], "--seed must be an integer >= 0"),
    (["simulate", "excitation", "--duration", "1e9", "--out", "{tmp}/a.csv"], "--duration must be > 0 s and at most 600 s"),
    (["simulate", "excitation", "--duration", "nan", "--out", "{tmp}/a.csv"], "--duration"),
    (["simulate", "excitation", "--duration", "0.01", "--dt", "1e-9", "--out", "{tmp}/a.csv"], "--dt must be in"),
    (["simulate", "excitation", "--duration", "1", "--seed", "-3", "--out", "{tmp}/a.csv"], "--seed must be an integer >= 0"),
    (["place", "knife", "--seed", "-1"], "--seed must be an integer >= 0"),
    (["design", "knife", "--contacts", "{tmp}/none.toml", "--seed", "-2"], "--seed must be an integer >= 0"),
    (["bench", "connect", "--repeat", "0"], "--repeat must be a number > 0"),
    (["bench", "model", "--ticks", "-1"], "--ticks must be a number > 0"),
    (["bench", "view", "--duration", "1e9"], "--duration must be at most 600"),
    (["bench", "diagnose", "--start", "-1"], "--start must be a number >= 0"),
])
def test_absurd_sizes_and_seeds_are_one_line_exit_2(capsys, tmp_path, no_work, argv, needle):
    argv = [a.format(tmp=tmp_path) for a in argv]
    _refused(capsys, *argv, needle=needle)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", [
    ["connect", "knife", "--poses", "2", "--fingers", ""],
    ["connect", "knife", "--poses", "2", "--fingers", " , "],
    ["view", "knife", "--fingers", "", "--html", "{tmp}/v.html"],
    ["model", "knife", "--fingers", ""],
])
def test_empty_finger_list_is_refused(capsys, tmp_path, no_work, argv):
    _refused(capsys, *[a.format(tmp=tmp_path) for a in argv], needle="--fingers: no finger given")


@pytest.mark.parametrize("value", ["-1", "0", "nan"])
def test_force_scale_must_be_positive(capsys, tmp_path, no_work, value):
    _refused(capsys, "view", "knife", "--force-scale", value, "--html", tmp_path / "v.html", needle="--force-scale must be")


def test_view_fps_huge_is_refused_with_its_maximum(capsys, tmp_path, no_work):
    log = tmp_path / "run.csv"
    log.write_text("t,q:arm_j1\n0,0\n1,0\n")
    _refused(capsys, "view", log, "--fps", "1e12", "--html", tmp_path / "p.html", needle="--fps must be at most 240")
    from hiro.viewer.playback import frame_times

    with pytest.raises(HiroInputError, match="at most 100000"):
        frame_times([0.0, 3600.0], fps=1000.0)  # the library itself caps the frame count


@pytest.mark.parametrize("argv, arg", [
    (["simulate", "excitation", "--duration", "0.5", "--out", "{tmp}/missing/run.csv"], "--out"),
    (["connect", "knife", "--view", "--html", "{tmp}/missing/c.html"], "--html"),
    (["view", "knife", "--html", "{tmp}/missing/v.html"], "--html"),
    (["view", "{tmp}/run.csv", "--html", "{tmp}/missing/v.html"], "--html"),
])
def test_missing_output_parent_is_refused_before_any_work(capsys, tmp_path, no_work, argv, arg):
    (tmp_path / "run.csv").write_text("t,q:arm_j1\n0,0\n1,0\n")
    err = _refused(capsys, *[a.format(tmp=tmp_path) for a in argv], needle=f"{arg} ")
    assert "does not exist" in err and "missing" in err
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize("argv", [
    ["simulate", "excitation", "--duration", "0.5", "--out", "{tmp}/out"],
    ["simulate", "excitation", "--duration", "0.5", "--out", "{tmp}/out", "--force"],
    ["connect", "knife", "--view", "--html", "{tmp}/out.html", "--force"],
    ["view", "knife", "--html", "{tmp}/out.html", "--force"],
])
def test_output_naming_a_folder_is_refused(capsys, tmp_path, no_work, argv):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "keep.txt").write_text("mine")
    (tmp_path / "out.html").mkdir()
    _refused(capsys, *[a.format(tmp=tmp_path) for a in argv], needle="is a folder; give a file name")
    assert (tmp_path / "out" / "keep.txt").read_text() == "mine" and (tmp_path / "out.html").is_dir()


@pytest.mark.parametrize("argv", [
    ["view", "knife", "--html", "{tmp}/old.html"],
    ["connect", "knife", "--view", "--html", "{tmp}/old.html"],
    ["simulate", "excitation", "--duration", "0.5", "--out", "{tmp}/old.html"],
])
def test_existing_output_needs_force(capsys, tmp_path, no_work, argv):
    (tmp_path / "old.html").write_bytes(b"precious")
    _refused(capsys, *[a.format(tmp=tmp_path) for a in argv], needle="exists already (use --force to overwrite)")
    assert (tmp_path / "old.html").read_bytes() == b"precious"


def test_html_obeys_force_in_the_library(tmp_path):
    """publish(html=...) refuses an existing page without force (before drawing) and replaces it
    with force."""
    from hiro.viewer.publish import publish

    page = tmp_path / "p.html"
    page.write_bytes(b"precious")
    drawn = []
    with pytest.raises(OutputExistsError):
        publish(drawn.append, html=page)
    assert drawn == [] and page.read_bytes() == b"precious"
    publish(drawn.append, html=page, force=True)
    assert len(drawn) == 1 and b"<html" in page.read_bytes()[:2000].lower()


def test_check_output_rule(tmp_path):
    (tmp_path / "f.csv").write_text("x")
    (tmp_path / "d").mkdir()
    assert check_output(tmp_path / "new.csv", "--out") == tmp_path / "new.csv"
    assert check_output(tmp_path / "f.csv", "--out", force=True) == tmp_path / "f.csv"
    assert check_output(tmp_path / "newdir", "--report", folder=True) == tmp_path / "newdir"
    for kwargs, msg in [
        (dict(path=tmp_path / "f.csv", arg="--out"), "exists already"),
        (dict(path=tmp_path / "d", arg="--out", force=True), "is a folder"),
        (dict(path=tmp_path / "f.csv", arg="--report", folder=True, force=True), "is a file, not a folder"),
        (dict(path=tmp_path / "no" / "x.csv", arg="--json"), "does not exist"),
        (dict(path=tmp_path / "f.csv" / "x.csv", arg="--json"), "is not a folder"),
        (dict(path=tmp_path / "x.txt", arg="--html", suffixes=(".html",)), "ending in .html"),
        (dict(path="", arg="--out"), "empty path"),
    ]:
        with pytest.raises(HiroInputError, match=msg) as e:
            check_output(**kwargs)
        assert str(e.value).startswith(kwargs["arg"])


@pytest.mark.parametrize("argv, needle", [
    (["connect", "knife", "--poses", "abc"], "argument --poses: invalid int value: 'abc'"),
    (["view"], "the following arguments are required: TOOL|LOG"),
    (["simulate", "excitation", "--duration", "1"], "required: --out"),
])
def test_argument_errors_are_one_line_exit_2(capsys, argv, needle):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and needle in err and "usage:" not in err, err


def test_binary_toml_files_are_one_line_naming_the_file(tmp_path):
    """Every TOML reader (parameters, tool and mechanism sidecars, friction tables) answers bytes that
    are not UTF-8 with its own input error naming the file, not a UnicodeDecodeError."""
    import shutil
    from pathlib import Path

    import hiro
    from hiro.errors import ToolDescriptionError
    from hiro.friction_table import FrictionTableError, load_friction_table
    from hiro.mechanism import MechanismError, load_mechanism
    from hiro.params import load_params
    from hiro.tooldesc import load_tool

    junk = b"\x00\xff\xfe[joints]\n"
    (tmp_path / "p.toml").write_bytes(junk)
    with pytest.raises(HiroInputError, match=r"p\.toml: not valid TOML"):
        load_params(tmp_path / "p.toml")
    with pytest.raises(FrictionTableError, match=r"p\.toml: not valid TOML"):
        load_friction_table(tmp_path / "p.toml")
    tools = Path(hiro.__file__).resolve().parent.parent / "tools"
    shutil.copy(tools / "knife.urdf", tmp_path / "knife.urdf")
    (tmp_path / "knife.toml").write_bytes(junk)
    with pytest.raises(ToolDescriptionError, match=r"knife\.toml: not valid TOML"):
        load_tool(tmp_path / "knife.urdf")
    from hiro.mechanism import resolve
    urdf = resolve("two-dof-haptic")
    shutil.copy(urdf, tmp_path / "m.urdf")
    (tmp_path / "m.toml").write_bytes(junk)
    with pytest.raises(MechanismError, match=r"m\.toml: not valid TOML"):
        load_mechanism(tmp_path / "m.urdf")
