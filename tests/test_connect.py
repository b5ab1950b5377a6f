"""Connection analysis: selection, rejection reasons, any tool, command line (spec §2-4)."""

import json
from pathlib import Path

import numpy as np
import pytest

from hiro.analyses.connect import analyse
from hiro.assembly import load_robot
from hiro.kinematics import Hand
from hiro.tooldesc import tools_dir

FIX = Path(__file__).parent / "data" / "tools"


@pytest.fixture(scope="module")
def knife_result():
    return analyse("knife", poses=30)


def test_knife_chooses_three_fingers_and_reports_the_paper_mobility(knife_result):
    r = knife_result
    assert r.chosen is not None and len(r.chosen.fingers) == 3 and r.min_fingers == 3
    m = r.mobility
    assert (m.N, m.m, m.sum_l, m.M, m.D, m.F_tool) == (11, 12, 18, 6, 9, 6)
    assert r.chosen.rank_mobility == 6
    # the chosen joint angles put the seats on the spheres (the analogue of Table IV)
    assert set(r.chosen.joint_angles_deg) == set(r.chosen.fingers)


def test_every_two_finger_set_on_a_rigid_tool_is_rejected_as_singular(knife_result):
    two = [s for s in knife_result.sets if len(s.fingers) == 2]
    assert len(two) == 10 * 6
    for s in two:
        assert s.M == 6 and s.D == 6 and s.M >= s.F_tool and s.D >= s.M  # the formula passes
        assert s.verdict == "rejected" and s.kind == "singular" and s.rank == 5
        a, b = s.assignment.values()
        assert f"spin about the line through {a} and {b}" in s.reason or \
            f"spin about the line through {b} and {a}" in s.reason


def test_chosen_is_the_argmax_of_the_reported_pi(knife_result):
    r = knife_result
    elig = [s for s in r.sets if s.verdict == "ok" and len(s.fingers) == r.min_fingers]
    assert r.chosen is max(elig, key=lambda s: s.pi)
    js = r.as_json()
    best = max((s for s in js["sets"] if s["verdict"] == "ok" and len(s["fingers"]) == js["min_fingers"]),
               key=lambda s: s["pi"])
    assert best["fingers"] == js["chosen"]["fingers"] and best["pi"] == js["chosen"]["pi"]


def test_tweezers_m7_d9():
    r = analyse("tweezers", poses=10)
    assert r.chosen is not None
    assert (r.mobility.M, r.mobility.D, r.mobility.N, r.mobility.m, r.mobility.sum_l) == (7, 9, 12, 13, 19)
    assert r.chosen.rank == 7
    for s in r.sets:
        if len(s.fingers) == 2:
            assert s.kind == "requirement" and "D = 6 < M = 7" in s.reason


@pytest.mark.parametrize("k,need", [(3, 3), (4, 4), (6, 4), (7, 5)])
def test_fixture_chains_need_the_finger_count_of_the_requirements(k, need):
    r = analyse(FIX / f"chain_k{k}.urdf", poses=1)
    assert r.k == k and r.F_tool == 6 + k
    assert r.min_fingers == need and len(r.chosen.fingers) == need
    assert r.mobility.M == 6 + k and r.mobility.D == 3 * need
    fewer = [s for s in r.sets if len(s.fingers) < need]
    assert fewer and all(s.kind in ("requirement", "singular") for s in fewer)
    assert any(s.kind == "requirement" and "requirement (3) fails" in s.reason for s in fewer)


@pytest.mark.parametrize("name", ["syringe", "scissors"])
def test_prismatic_and_revolute_tools_are_analysed_the_same_way(name):
    r = analyse(FIX / f"{name}.urdf", poses=5)
    assert r.k == 1 and r.mobility.M == 7 and len(r.chosen.fingers) == 3 and r.chosen.rank == 7


# ---- constructed cases: a contact outside every reach, a finger singularity, a joint limit

def _knife_with_contact2_at(tmp_path, p_base, name):
    """A copy of the knife whose contact_2 sphere sits at ``p_base`` (Σ_b), no working region."""
    from hiro.tooldesc import load_tool
    spec = load_tool("knife")
    T = spec.pose
    p_tool = T[:3, :3].T @ (np.asarray(p_base) - T[:3, 3])
    urdf = (tools_dir() / "knife.urdf").read_text()
    old = '<child link="contact_2"/><origin xyz="-0.030 -0.015 0.010"/>'
    assert old in urdf
    urdf = urdf.replace(old, f'<child link="contact_2"/><origin xyz="{p_tool[0]:.12f} {p_tool[1]:.12f} {p_tool[2]:.12f}"/>')
    toml = (tools_dir() / "knife.toml").read_text()
    toml = toml.replace("box_half = [0.003, 0.003, 0.003]", "box_half = [0.0, 0.0, 0.0]")
    f = tmp_path / f"{name}.urdf"
    f.write_text(urdf)
    f.with_suffix(".toml").write_text(toml)
    return f


def _index_seat(q_deg):
    h = Hand(load_robot())
    h.set_q("index", np.radians(q_deg))
    return h.seat_base("index")


def _set(r, assignment):
    return next(s for s in r.sets if s.assignment == assignment)


TIM = {"thumb": "contact_1", "index": "contact_2", "middle": "contact_3"}


def test_contact_outside_every_reach_is_rejected_and_exit_1(tmp_path, hiro_cli):
    f = _knife_with_contact2_at(tmp_path, [0.30, 0.0, 0.25], "farknife")
    r = analyse(f, poses=1)
    assert r.chosen is None
    uses2 = [s for s in r.sets if "contact_2" in s.assignment.values() and s.kind != "singular"]
    assert uses2 and all(s.kind == "unreachable" and "contact_2" in s.reason for s in uses2)
    out = hiro_cli("connect", f, "--poses", "1")
    assert out.returncode == 1 and "no finger set works" in out.stdout and "Traceback" not in out.stderr


def test_finger_singularity_is_named(tmp_path):
    # the index's seat on its own J1 axis (q2 = 60°, q3 ≈ 94.2°, inside the limits): J1 cannot move it
    h = Hand(load_robot())
    axis_point = h.robot.getBodyNode("index_l1").getWorldTransform().translation()  # J1 axis ∥ z_b

    def off_axis(q3):
        h.set_q("index", np.radians([0.0, 60.0, q3]))
        return h.seat_world("index")[0] - axis_point[0]

    lo, hi = 80.0, 100.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if off_axis(mid) > 0 else (lo, mid)
    p = _index_seat([0.0, 60.0, 0.5 * (lo + hi)])
    f = _knife_with_contact2_at(tmp_path, p, "singknife")
    r = analyse(f, poses=1, fingers=["thumb", "index", "middle"])
    s = _set(r, TIM)
    assert s.verdict == "rejected" and s.kind == "singular" and "the index is at a finger singularity" in s.reason
    assert s.w_a.get("E", 0.0) < 1e-6


def test_joint_limit_is_named(tmp_path):
    p = _index_seat([5.0, 30.0, 100.0])  # index_j3 on its upper limit (100°)
    f = _knife_with_contact2_at(tmp_path, p, "limknife")
    r = analyse(f, poses=1, fingers=["thumb", "index", "middle"])
    s = _set(r, TIM)
    assert s.verdict == "rejected" and s.kind == "joint_limit"
    assert "index_j3 is at its upper limit (100.0°)" in s.reason
    # the same tool with the contact moved back inside the range is fine
    ok = _knife_with_contact2_at(tmp_path, _index_seat([5.0, 30.0, 80.0]), "okknife")
    assert _set(analyse(ok, poses=1, fingers=["thumb", "index", "middle"]), TIM).verdict == "ok"


def test_connect_json_schema(hiro_cli):
    out = hiro_cli("connect", "knife", "--poses", "5", "--json")
    assert out.returncode == 0, out.stderr
    js = json.loads(out.stdout)
    assert set(js["mobility"]) >= {"N", "m", "sum_l", "M", "D", "F_tool", "rank_mobility"}
    assert set(js["chosen"]) >= {"fingers", "assignment", "pi", "joint_angles"}
    for s in js["sets"]:
        assert set(s) >= {"fingers", "assignment", "M", "D", "rank", "pi", "reachable_fraction", "verdict", "reason"}
        assert s["verdict"] in ("ok", "rejected")


def test_connect_human_table(hiro_cli):
    out = hiro_cli("connect", "tweezers", "--poses", "3")
    assert out.returncode == 0, out.stderr
    assert "chosen: thumb, index, middle" in out.stdout and "M = 7, D = 9" in out.stdout
    assert "joint angles at the nominal pose" in out.stdout


def test_connect_bad_input_exit_2(tmp_path, hiro_cli):
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='b'><link name='x'>")
    out = hiro_cli("connect", bad)
    assert out.returncode == 2 and "broken.urdf" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    out = hiro_cli("connect", "knife", "--poses", "0")
    assert out.returncode == 2 and "--poses" in out.stderr
    out = hiro_cli("connect", "knife", "--fingers", "thumb,toe")
    assert out.returncode == 2 and "toe" in out.stderr


def test_connect_view_writes_the_chosen_set_as_html(tmp_path, hiro_cli):
    out_html = tmp_path / "chosen.html"
    out = hiro_cli("connect", "tweezers", "--poses", "2", "--view", "--html", out_html)
    assert out.returncode == 0, out.stderr
    text = out_html.read_text()
    assert "<html" in text.lower() and len(text) > 100_000  # meshcat's self-contained static export
    assert f"wrote {out_html}" in out.stdout and "chosen: thumb, index, middle" in out.stdout


def test_no_set_works_quotes_the_nearest_miss(tmp_path, hiro_cli):
    """A tool no set can hold (contact_2 out of every finger's reach): the last line of `hiro
    connect` names the unreachable set whose worst contact is closest, and by how many mm; that
    figure is the smallest of the distances quoted in the sets' own reasons."""
    import re

    f = _knife_with_contact2_at(tmp_path, [0.19, 0.0, 0.12], "nearknife")
    r = analyse(f, poses=1)
    assert r.chosen is None
    quoted = [float(m) for s in r.sets if s.kind == "unreachable" for m in re.findall(r"([\d.]+) mm outside", s.reason)]
    assert len(quoted) >= 2 and len(set(quoted)) >= 2
    out = hiro_cli("connect", f, "--poses", "1")
    assert out.returncode == 1
    last = out.stdout.strip().splitlines()[-1]
    m = re.search(r"nearest miss ([\d.]+) mm: ", last)
    assert m, last
    assert float(m.group(1)) == pytest.approx(min(quoted), abs=0.051)
    assert "e.g." not in last
