"""hiro place / hiro design: pose and contact-sphere search on Dask (issue 11).

Small populations (the figures of the full searches are in ``hiro bench design``); the local
clusters are threads in this process except where the worker processes themselves are tested.
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from hiro.analyses.connect import Evaluator, analyse
from hiro.analyses.design import default_wrenches, design, load_spec
from hiro.analyses.placement import place
from hiro.analyses.search import open_client
from hiro.analyses.toolwrite import sidecar_with_pose, urdf_with_contacts
from hiro.errors import HiroInputError
from hiro.tooldesc import load_tool, tools_dir

FIX = Path(__file__).parent / "data" / "tools"
BOX20 = FIX / "knife_box20.toml"


@pytest.fixture(scope="module")
def client():
    with open_client(workers=2, processes=False) as c:
        yield c


def _write_tool(tmp: Path, stem: str, spec, T, positions=None) -> Path:
    urdf = spec.urdf.read_text()
    if positions:
        urdf = urdf_with_contacts(urdf, positions, "test")
    (tmp / f"{stem}.urdf").write_text(urdf)
    (tmp / f"{stem}.toml").write_text(sidecar_with_pose(spec.sidecar.read_text(), T, "test"))
    return tmp / f"{stem}.urdf"


# ---- the written files say what the search found

def test_sidecar_and_urdf_round_trip_through_load_tool(tmp_path):
    spec = load_tool("tweezers")
    rng = np.random.default_rng(3)
    from scipy.spatial.transform import Rotation
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    T[:3, 3] = rng.uniform(-0.1, 0.1, 3)
    f = _write_tool(tmp_path, "tw", spec, T, {"contact_2": np.array([0.01, -0.02, 0.003])})
    back = load_tool(f)
    assert np.allclose(back.pose, T, atol=1e-6)
    assert back.raw["joints"] == spec.raw["joints"] and back.raw["tips"] == spec.raw["tips"]
    # the moved sphere: the URDF written as text and Evaluator.set_contacts (DART joint transform) agree
    ev_file, ev_set = Evaluator(back), Evaluator(spec)
    ev_set.set_contacts({"contact_2": np.array([0.01, -0.02, 0.003])})
    for ev in (ev_file, ev_set):
        ev.tk.set_pose_base(T, [j.nominal for j in spec.joints])
    D1, D2 = ev_file.tk.D_tool(spec.contacts), ev_set.tk.D_tool(spec.contacts)
    assert np.allclose(D1, D2, atol=1e-9)
    ev_set.set_contacts(None)
    ev_set.tk.set_pose_base(T, [j.nominal for j in spec.joints])
    assert np.abs(ev_set.tk.D_tool(spec.contacts) - D1).max() > 1e-3  # back to the URDF's spheres


def test_spec_errors_name_the_problem(tmp_path):
    contacts = ["contact_1", "contact_2", "contact_3"]
    cur = {c: np.zeros(3) for c in contacts}
    cases = {
        "[contacts.contact_1]\nlower_mm = [0, 0, 0]\nupper_mm = [10, -1, 10]\n": "the box is empty",
        "[contacts.contact_1]\nbox_mm = [20, -20, 20]\n": "the box is empty",
        "[contacts.contact_9]\nbox_mm = [20, 20, 20]\n": "unknown contact 'contact_9'",
        "[contacts.contact_1]\nbox = [20, 20, 20]\n": "unknown key 'box'",
        "[contacts.contact_1]\nsegment_mm = [[1, 2, 3], [1, 2, 3]]\n": "zero length",
        "[contacts.contact_1]\nbox_mm = [20, 20]\n": "3 finite numbers",
    }
    for text, msg in cases.items():
        f = tmp_path / "s.toml"
        f.write_text(text)
        with pytest.raises(HiroInputError, match=msg):
            load_spec(f, contacts, cur)
    f.write_text("[contacts.contact_2]\nsegment_mm = [[0, 0, 0], [10, 0, 0]]\n[contacts.contact_1]\nbox_mm = [20, 0, 4]\n")
    pl = {p.contact: p for p in load_spec(f, contacts, cur)}
    assert pl["contact_1"].free_axes == [0, 2] and pl["contact_1"].bounds() == [(-0.01, 0.01), (-0.002, 0.002)]
    assert np.allclose(pl["contact_2"].position(np.zeros(3), [0.5]), [0.005, 0, 0])


# ---- hiro place

def test_place_finds_a_pose_for_a_stylus_without_one(tmp_path, hiro_cli):
    """Real worker processes (one), the command line end to end; then hiro connect on what it wrote."""
    src = tmp_path / "src"
    src.mkdir()
    for ext in ("urdf", "toml"):
        shutil.copy(FIX / f"stylus.{ext}", src / f"stylus.{ext}")
    before = (src / "stylus.toml").read_text()
    with pytest.raises(HiroInputError, match="missing \\[pose\\]"):
        analyse(src / "stylus.urdf", poses=1)
    out = hiro_cli("place", src / "stylus.urdf", "--workers", "1", "--popsize", "12", "--iterations", "4",
                   "--check-poses", "30", "--out", tmp_path / "placed.toml", "--json")
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["format"] == "hiro-design/1" and d["command"] == "place" and d["start"] is None
    assert d["best"]["fingers"] and d["best"]["reachable_fraction"] == 1.0
    assert (src / "stylus.toml").read_text() == before  # the input is never modified
    r = analyse(tmp_path / "placed.urdf", poses=30)
    assert r.chosen is not None and r.chosen.reachable_fraction == 1.0
    assert r.chosen.fingers == d["best"]["fingers"] and r.chosen.pi == pytest.approx(d["best"]["pi"], abs=1e-5)
    print(f"stylus: {','.join(r.chosen.fingers)} worst-case PI {r.chosen.pi:.4f}, reach 100 % of 30 poses")
    # the same output again without --force: refused before any work, nothing changed
    again = hiro_cli("place", src / "stylus.urdf", "--out", tmp_path / "placed.toml")
    assert again.returncode == 2 and "--force" in again.stderr and len(again.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("tool", ["knife", "tweezers"])
def test_place_is_at_least_as_good_as_the_shipped_pose(tool, client, tmp_path):
    res = place(tool, client=client, popsize=8, iterations=2, check_poses=30, top=3)
    shipped = analyse(tool, poses=30, min_reach=1.0)
    found = analyse(_write_tool(tmp_path, tool, load_tool(tool), res.T), poses=30, min_reach=1.0)
    print(f"{tool}: worst-case PI shipped {shipped.chosen.pi:.4f} ({','.join(shipped.chosen.fingers)}) -> "
          f"placed {found.chosen.pi:.4f} ({','.join(found.chosen.fingers)})")
    assert res.start["pi"] == pytest.approx(shipped.chosen.pi, abs=1e-9)
    assert found.chosen.reachable_fraction == 1.0
    assert found.chosen.pi >= shipped.chosen.pi - 1e-6
    assert len(found.chosen.fingers) == len(shipped.chosen.fingers)


# ---- hiro design

def _independent_max_force(tool_urdf, assignment) -> float:
    """Largest fingertip force over the default wrenches, from an assembled DART world and the
    minimum-norm distribution (the limits are not active at these sizes), wrenches built here."""
    from hiro.assembly import assemble
    from hiro.kinematics import min_norm_forces
    from hiro.params import load_params, value

    P = load_params()
    fu, mu = value(P, "design.unit_force"), value(P, "design.unit_moment")
    asm = assemble(tool_urdf, assignment)
    D = asm.D_tool()
    T = asm.tool.pose_base()
    R = T[:3, :3]
    W = []
    for v in np.vstack([np.eye(3), -np.eye(3)]):
        W.append(np.concatenate([R @ (fu * v), np.zeros(3)]))
        W.append(np.concatenate([np.zeros(3), R @ (mu * v)]))
    sk = asm.tool_skel
    up = asm.hand.R_wb.T @ np.array([0, 0, 9.81]) * sk.getMass()
    W.append(np.concatenate([up, np.cross(asm.hand.to_base(sk.getCOM()) - T[:3, 3], up)]))
    fmax = 0.0
    for w in W:
        f = min_norm_forces(D, w).reshape(-1, 3)
        assert np.allclose(D.T @ f.ravel(), w, atol=1e-9)
        fmax = max(fmax, float(np.linalg.norm(f, axis=1).max()))
    assert fmax < 0.7 * float(value(P, "finger.max_fingertip_force"))  # inside the inner force polytope
    return fmax


def test_design_knife_lowers_the_largest_fingertip_force(client, tmp_path):
    r = design("knife", BOX20, client=client, seed=0, popsize=10, iterations=3, check_poses=30, top=4)
    b, d = r.baseline, r.design
    print(f"knife design (seed 0, 20 mm boxes): largest fingertip force {b['max_fingertip_force']:.4f} N -> "
          f"{d['max_fingertip_force']:.4f} N; sigma_min(D_tool) {b['sigma_min_D_tool']:.4g} -> "
          f"{d['sigma_min_D_tool']:.4g}; PI {b['pi_set']:.4f} -> {d['pi_set']:.4f}")
    assert d["verdict"] == "ok" and len(r.wrenches) == 13
    assert d["max_fingertip_force"] < 0.98 * b["max_fingertip_force"]
    assert b["connect"]["min_fingers"] == 3 and d["connect"]["min_fingers"] == 3
    for c, v in r.contacts.items():  # every sphere stayed in its 20 mm box
        assert np.all(np.abs(np.subtract(v["after"], v["before"])) <= 0.010 + 1e-12)
    f = _write_tool(tmp_path, "knife_d", load_tool("knife"), r.T, r.positions)
    conn = analyse(f, poses=30, min_reach=1.0)
    assert conn.chosen is not None and len(conn.chosen.fingers) == 3 and conn.chosen.reachable_fraction == 1.0
    assert conn.chosen.assignment == d["assignment"]
    # the figures, recomputed from an assembled world: baseline and design
    assert _independent_max_force("knife", b["assignment"]) == pytest.approx(b["max_fingertip_force"], rel=1e-6)
    assert _independent_max_force(f, d["assignment"]) == pytest.approx(d["max_fingertip_force"], rel=1e-4)


def test_same_seed_same_design_on_one_and_two_workers():
    kw = dict(seed=5, popsize=6, iterations=2, check_poses=10, top=2)
    out = []
    for n in (1, 2):
        with open_client(workers=n, processes=False) as c:
            out.append(design("knife", BOX20, client=c, **kw))
    a, b = out
    assert a.search["workers"] == 1 and b.search["workers"] == 2
    assert np.array_equal(a.T, b.T)
    assert all(np.array_equal(a.positions[k], b.positions[k]) for k in a.positions)
    assert a.design["energy"] == b.design["energy"] and a.design["force_norms"] == b.design["force_norms"]


def test_default_wrenches():
    w = default_wrenches()
    assert [x.name for x in w][:3] == ["+Fx", "-Fx", "+Fy"] and w[-1].frame == "weight" and len(w) == 13


# ---- bad input: one line, exit 2, nothing written

@pytest.mark.parametrize("spec_text,extra,msg", [
    ("[contacts.contact_1]\nlower_mm = [0, 0, 0]\nupper_mm = [-5, 10, 10]\n", [], "the box is empty"),
    ("[contacts.blade]\nbox_mm = [20, 20, 20]\n", [], "unknown contact 'blade'"),
    ("[contacts.contact_1]\nbox_mm = [20, 20, 20]\n", ["--scheduler", "tcp://127.0.0.1:9"], "no Dask scheduler answers"),
])
def test_design_bad_input(tmp_path, hiro_cli, spec_text, extra, msg):
    spec = tmp_path / "spec.toml"
    spec.write_text(spec_text)
    outdir = tmp_path / "out"
    outdir.mkdir()
    out = hiro_cli("design", "knife", "--contacts", spec, "--out", outdir / "new.urdf", *extra)
    assert out.returncode == 2, out.stdout + out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and msg in lines[0] and "Traceback" not in out.stderr
    assert list(outdir.iterdir()) == []
    assert (tools_dir() / "knife.urdf").read_text().count("contact_1_fix") == 1


def test_wrench_file_and_the_qp_limits(tmp_path):
    """A user wrench set: a small force is displayed exactly (the minimum-norm forces), a force
    beyond what three fingers can give is flagged infeasible and stays within each finger's limit."""
    from hiro.analyses.design import ForceModel, force_energy, load_wrenches
    from hiro.analyses.region import sample_region
    from hiro.kinematics import min_norm_forces

    f = tmp_path / "w.toml"
    f.write_text('frame = "base"\nweight = true\n[[wrench]]\nname = "push"\nforce = [0.5, -0.2, 1.0]\n'
                 '[[wrench]]\nname = "huge"\nforce = [0.0, 0.0, 30.0]\n')
    ws = load_wrenches(f)
    assert [w.name for w in ws] == ["push", "huge", "weight"]
    ev = Evaluator("knife")
    res = ev.evaluate(sample_region(ev.spec, 1, 0), sets=[(("thumb", "index", "ring"), ("contact_1", "contact_2", "contact_3"))])
    s = res.sets[0]
    assert s.verdict == "ok"
    fi = [ev.pool.index(x) for x in s.fingers]
    q0 = res.table.q[0, fi, [0, 1, 2]]
    fm = ForceModel(ev, 3)
    fr = fm.forces(s.fingers, list(s.assignment.values()), q0, ev.spec.pose, None, ws)
    ev.tk.set_pose_base(ev.spec.pose)
    D = ev.tk.D_tool(list(s.assignment.values()))
    ref = np.linalg.norm(min_norm_forces(D, [0.5, -0.2, 1.0, 0, 0, 0]).reshape(-1, 3), axis=1)
    assert np.allclose(fr["norms"][0], ref, atol=1e-6) and fr["feasible"][0]
    assert not fr["feasible"][1] and fr["norms"][1].max() <= fm.max_force + 1e-6
    assert force_energy(fr) > 100.0
    bad = tmp_path / "bad.toml"
    bad.write_text('[[wrench]]\nname = "x"\nforce = [1, 2]\n')
    with pytest.raises(HiroInputError, match="force must be 3 finite numbers"):
        load_wrenches(bad)


@pytest.mark.parametrize("extra,msg", [
    (["--scheduler", "tcp://127.0.0.1:9"], "no Dask scheduler answers"),
    (["--fingers", "thumb,pinky"], "unknown finger 'pinky'"),
])
def test_place_bad_input(tmp_path, hiro_cli, extra, msg):
    out = hiro_cli("place", "knife", "--out", tmp_path / "k.toml", *extra)
    assert out.returncode == 2 and msg in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_min_pi_floor_penalises_a_candidate_below_it():
    from hiro.analyses.design import DesignObjective, ForceModel

    spec = load_tool("knife")
    ev = Evaluator(spec)
    cur = {c: v.copy() for c, v in ev.nominal_contacts.items()}
    pl = load_spec(BOX20, spec.contacts, cur)
    x0 = np.concatenate([np.zeros(6)] + [p.start(cur[p.contact]) for p in pl])
    kw = dict(spec=spec, pool=None, fingers=None, contacts=None, n_fingers=3, min_size=3, placements=pl,
              wrenches=default_wrenches(), p0=spec.pose[:3, 3], R0=spec.pose[:3, :3], current=cur, poses=5, seed=0)
    ctx = (ev, ForceModel(ev, 3))
    e_free, res, c, fr = DesignObjective(**kw).run(ctx, x0, 5)
    assert e_free == pytest.approx(fr["norms"].max()) and e_free < 1.0
    e_floor, *_ = DesignObjective(min_pi=c.pi + 0.1, **kw).run(ctx, x0, 5)
    assert e_floor == pytest.approx(5000.0 + 0.1)


def test_place_on_a_running_scheduler(tmp_path, hiro_cli):
    """--scheduler ADDRESS: the command uses a cluster it did not start (here: threads of this
    test process behind a TCP scheduler) and gives the same pose as its own local cluster."""
    from distributed import LocalCluster

    args = ["place", "knife", "--popsize", "6", "--iterations", "1", "--check-poses", "10", "--json"]
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                      dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"}) as cluster:
        remote = hiro_cli(*args, "--scheduler", cluster.scheduler_address)
        ran_there = "run_task" in cluster.scheduler.task_prefixes
    assert remote.returncode == 0, remote.stderr
    local = hiro_cli(*args, "--threads", "--workers", "2")
    a, b = json.loads(remote.stdout), json.loads(local.stdout)
    assert a["search"]["workers"] == 1 and b["search"]["workers"] == 2 and ran_there
    assert a["best"]["pose"] == b["best"]["pose"] and a["best"]["pi"] == b["best"]["pi"]
