"""Tool sidecars: every key is read (joint_span), unknown keys are errors naming the nearest valid
key, prismatic joints are in metres."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from hiro.errors import ToolDescriptionError
from hiro.tooldesc import load_tool, tools_dir

DATA = Path(__file__).parent / "data" / "tools"


def _copy_tool(tmp_path, name, edit=lambda s: s, src=None):
    src = Path(src or tools_dir())
    shutil.copy(src / f"{name}.urdf", tmp_path / f"{name}.urdf")
    (tmp_path / f"{name}.toml").write_text(edit((src / f"{name}.toml").read_text()))
    return tmp_path / f"{name}.urdf"


def test_region_joint_span_of_the_sidecar_is_used():
    """The tweezers say joint_span = 0.10: the hinge samples stay within nominal ± 0.10 × range
    and use most of it (the old code always used 0.25)."""
    from hiro.analyses.region import sample_region

    spec = load_tool("tweezers")
    assert spec.region["joint_span"] == pytest.approx(0.10)
    hinge = spec.joints[0]
    dev = np.abs(sample_region(spec, 400, seed=3).joints[:, 0] - hinge.nominal) / (hinge.upper - hinge.lower)
    assert dev.max() <= 0.10 + 1e-12
    assert dev.max() > 0.09


def test_joint_span_outside_0_1_is_refused(tmp_path):
    urdf = _copy_tool(tmp_path, "tweezers", lambda s: s.replace("joint_span = 0.10", "joint_span = 3"))
    with pytest.raises(ToolDescriptionError, match=r"\[region\]: joint_span must be in \[0, 1\]"):
        load_tool(urdf)


@pytest.mark.parametrize("typo, near, table", [
    ("nominal_dge = 10.0", "nominal_deg", "[joints.hinge]"),
    ("stifness = 0.02", "stiffness", "[joints.hinge]"),
])
def test_sidecar_typo_in_a_joint_names_the_nearest_valid_key(tmp_path, typo, near, table):
    bad = typo.split(" = ")[0]
    urdf = _copy_tool(tmp_path, "tweezers", lambda s: s.replace(f"{near} = ", f"{bad} = ", 1))
    with pytest.raises(ToolDescriptionError) as e:
        load_tool(urdf)
    msg = str(e.value)
    assert "tweezers.toml" in msg and table in msg and repr(bad) in msg and f"did you mean {near!r}" in msg


def test_sidecar_unknown_table_and_region_key(tmp_path):
    urdf = _copy_tool(tmp_path, "knife", lambda s: s.replace("[region]", "[regoin]"))
    with pytest.raises(ToolDescriptionError, match=r"unknown key 'regoin'; did you mean 'region'"):
        load_tool(urdf)
    urdf = _copy_tool(tmp_path, "knife", lambda s: s.replace("cone_deg", "cone_dge"))
    with pytest.raises(ToolDescriptionError, match=r"\[region\]: unknown key 'cone_dge'; did you mean 'cone_deg'"):
        load_tool(urdf)


def test_prismatic_keys_and_revolute_keys_are_not_mixed(tmp_path):
    """A prismatic joint takes nominal/rest in metres; nominal_deg is refused for it, and the
    prismatic keys are read (nominal 5 mm)."""
    def add(table):
        return lambda s: s + f"\n[joints.plunger]\n{table}\n"

    urdf = _copy_tool(tmp_path, "syringe", add("nominal_deg = 1.0"), src=DATA)
    with pytest.raises(ToolDescriptionError, match=r"'nominal_deg' is for a revolute joint; plunger is prismatic"):
        load_tool(urdf)
    urdf = _copy_tool(tmp_path, "syringe", add("nominal = 0.005\nrest = 0.01\nstiffness = 50.0\ndamping = 0.5"), src=DATA)
    j = load_tool(urdf).joints[0]
    assert (j.kind, j.nominal, j.rest, j.stiffness, j.damping) == ("prismatic", 0.005, 0.01, 50.0, 0.5)


def test_cli_sidecar_typo_is_one_line_exit_2(tmp_path, hiro_cli):
    urdf = _copy_tool(tmp_path, "tweezers", lambda s: s.replace("nominal_deg", "nominal_dge"))
    before = (tmp_path / "tweezers.toml").read_bytes()
    r = hiro_cli("model", urdf)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and "did you mean 'nominal_deg'" in r.stderr
    assert (tmp_path / "tweezers.toml").read_bytes() == before


def test_model_prints_a_prismatic_joint_in_metres():
    from hiro.summary import format_summary, summarize

    s = summarize(DATA / "syringe.urdf")
    j = next(j for sk in s["skeletons"] for j in sk["joints"] if j["name"] == "plunger")
    assert j["unit"] == "m" and j["lower"] == pytest.approx(-0.02)
    row = next(line for line in format_summary(s).splitlines() if line.split()[:1] == ["plunger"])
    cells = row.split()
    assert cells[2:6] == ["-0.0200", "0.0200", f"{j['position']:.4f}", "m"], row
    arm = next(line for line in format_summary(s).splitlines() if line.split()[:1] == ["arm_j1"]).split()
    assert arm[2:4] == ["-90.0", "90.0"] and arm[5] == "deg"
