"""The source documents' other haptic devices analysed by the same engine (`hiro mechanism`).

Each published figure is checked with a stated tolerance; where the reconstruction cannot reach a
figure (the 7-DOF workspace volume) the tests check what the documents fix unambiguously."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hiro.analyses import mech_documents as D
from hiro.analyses.mech_assumptions import VARIANTS, assumptions_table, variant_mechanism
from hiro.analyses.mech_mobility import mobility
from hiro.analyses.mech_singular import closed_map, singularities
from hiro.analyses.mech_workspace import check_against_dart, chain_grid, converge, workspace
from hiro.mechanism import build, load_mechanism
from hiro.mechanism_urdf import GENERATORS, mechanisms_dir
from hiro.params import load_params, params_dir, value

DATA = Path(__file__).parent / "data" / "mechanisms"
P = load_params(params_dir() / "mechanisms.toml")


def test_shipped_urdfs_are_generated_from_the_parameter_file():
    for name, gen in GENERATORS.items():
        assert (mechanisms_dir() / f"{name}.urdf").read_text() == gen(), f"regenerate: python -m hiro.mechanism_urdf ({name})"


def test_sidecar_loop_points_are_the_parameter_file_lengths():
    spec = load_mechanism("urological-5dof")
    (loop,) = spec.loops
    assert np.allclose(loop.point_a, [value(P, "urological_5dof.l1"), 0, 0])
    assert np.allclose(loop.point_b, [-value(P, "urological_5dof.l2"), 0, 0])


def test_every_number_has_a_provenance_and_reconstructions_are_tagged():
    assert P["seven_dof_haptic.ui_base_rotation"].source == "reconstructed"
    assert P["seven_dof_haptic.sp_placement"].source == "reconstructed"
    assert P["two_dof_haptic.dh"].source == "assumed"          # the document gives no lengths
    assert P["urological_5dof.l3"].source == "seed"


# ---- seed 000: the 7-DOF device -------------------------------------------------------------------

def _eq5_mm(t1, d2, t3, t4):
    """Eq. (5) as reconstructed: the garbled five rows read as rows 1+2 -> x, 3+4 -> y, 5 -> z."""
    a3, a4, d4, a5 = 109.55, 53.772, 192.34, 82.98
    S1, C1, S3, C3, S4, C4 = math.sin(t1), math.cos(t1), math.sin(t3), math.cos(t3), math.sin(t4), math.cos(t4)
    x = -a5 * S1 * S3 * S4 + a5 * C1 * C4 - a4 * S1 * S3 * C4 - a4 * C1 * S4 + d4 * S1 * C3 - a3 * S1 * S3 + S1 * d2 - 177.8
    y = a5 * C1 * S3 * S4 + a5 * S1 * C4 + a4 * C1 * S3 * C4 - a4 * S1 * S4 - d4 * C1 * C3 + a3 * C1 * S3 - C1 * d2 + 228.6
    z = 105.26 + a5 * C3 * S4 + a4 * C3 * C4 + d4 * S3 + a3 * C3
    return np.array([x, y, z])


def test_user_interface_in_dart_is_eq5_and_spatial_is_eq6():
    m = variant_mechanism("sp_eq6")
    rng = np.random.default_rng(4)
    for _ in range(10):
        q = rng.uniform([0, 0, 0, 0, -0.0762, 0, -0.6], [0.223, 0.223, 0.183, math.pi, 0.0762, 0.35, 0.6])
        m.set_q(q)
        qi = [q[m.index[j]] for j in ("ui_yaw", "ui_prismatic", "ui_pitch", "ui_roll")]
        ui = m.point("ui_ujoint") * 1000
        ref = _eq5_mm(qi[0], qi[1] * 1000, qi[2], qi[3])
        # 0.005 mm: eq. 5 prints 105.26 mm for d1 + a2 = 105.258 mm of Table 2
        assert np.abs(ui - ref).max() < 0.005
        sp = m.point("sp_ujoint") * 1000
        d = np.array([q[m.index[j]] for j in ("sp_x", "sp_y", "sp_z")]) * 1000
        # eq. 6 exactly (up to the URDF's 12 printed digits)
        assert np.abs(sp - (np.array([-8.523, 5.622, 1.442]) + d)).max() < 1e-6


def test_eq12_spatial_jacobian_from_dart():
    ex = D.seven_dof_extras(build("seven-dof-haptic"))
    assert ex["eq12_max_abs_error"] < 1e-9     # eq. 12 is exact; 1e-9: the URDF's printed digits


def test_seven_dof_mobility_counted_and_ranked():
    r = mobility(build("seven-dof-haptic"))
    assert r.n_dofs == 7                      # "seven degrees of freedom for positioning" (4 + 3 joints)
    assert (r.N, r.m, r.sum_l, r.M) == (8, 8, 10, 4)
    assert r.M_rank == 4 and r.rank_A_range == (3, 3) and r.redundant == 0
    assert list(r.variants.values()) == [3]   # the U-joint counted as a 2-DOF joint


def test_batched_forward_kinematics_is_dart():
    m = build("seven-dof-haptic", constraints=False)
    for c in m.spec.chains:
        assert check_against_dart(m, chain_grid(m, c, 0.02), n=30, seed=7) < 1e-12


def test_spatial_half_alone_is_table1_box():
    """The spatial mechanism alone sweeps Table 1's box 223 x 223 x 183 mm exactly (the part of the
    workspace the documents fix unambiguously). 2 %: the voxel estimator at 8 mm on a box whose
    faces fall anywhere in a voxel (measured 0.5-1.5 %)."""
    spec = load_mechanism("seven-dof-haptic")
    spec = dataclasses.replace(spec, chains=[c for c in spec.chains if c.joints[0].startswith("sp_")],
                               workspace_kind="serial")
    w = workspace(build(spec, constraints=False), 0.008)
    box = np.array(value(P, "seven_dof_haptic.sp_upper"))
    assert w.volume == pytest.approx(float(np.prod(box)), rel=0.02)
    assert np.allclose(w.extent, box, atol=0.008)


def test_seven_dof_workspace_converges_and_is_compared_with_the_published_figures():
    m = build("seven-dof-haptic", constraints=False)
    c = converge(m, 0.008)
    assert c.converged and c.change < 0.02   # halving the voxel changes the volume by < 2 %
    w = c.coarse
    box = np.array(value(P, "seven_dof_haptic.sp_upper"))
    assert np.all(w.extent <= box + 0.008)   # inside the spatial half's box (Table 1)
    pub_v = float(value(P, "seven_dof_haptic.published_volume"))
    pub_e = np.array(value(P, "seven_dof_haptic.published_extent"))
    # the published volume is its box: 0.1905 x 0.1905 x 0.1143 = 0.00415 m^3 ("about 0.0041", 2 digits)
    assert np.prod(pub_e) == pytest.approx(pub_v, rel=0.02)
    # baseline reconstruction: +31 % volume (base transforms not in the document; README says why);
    # 45 %: the band the baseline must stay in for this comparison to be the one the README states
    assert abs(w.volume / pub_v - 1) < 0.45


def test_assumptions_table_brackets_the_published_volume():
    rows = assumptions_table(0.016)
    assert [r["key"] for r in rows] == [v.key for v in VARIANTS]
    vols = {r["key"]: r["volume_m3"] for r in rows}
    assert vols["sp_eq6"] == 0.0            # eqs. 5 and 6 as printed: the halves never meet
    pub_v = float(value(P, "seven_dof_haptic.published_volume"))
    assert min(vols.values()) < pub_v < max(vols.values())
    assert len({round(v, 5) for v in vols.values()}) == len(vols)   # every assumption matters


def test_voxel_estimator_on_a_box_drawn_at_random():
    """A plant that is not the device: three prismatic axes with ranges drawn from a seed (the
    estimator never sees them); the volume must be the box's to 2 %."""
    rng = np.random.default_rng(2024)
    spec = load_mechanism("seven-dof-haptic")
    spec = dataclasses.replace(spec, chains=[c for c in spec.chains if c.joints[0].startswith("sp_")],
                               workspace_kind="serial")
    m = build(spec, constraints=False)
    ranges = rng.uniform(0.05, 0.2, 3)
    for j, r in zip(("sp_x", "sp_y", "sp_z"), ranges):
        d = m.skel.getDof(j)
        d.setPositionLowerLimit(0.0)
        d.setPositionUpperLimit(float(r))
    w = workspace(m, 0.006)
    assert w.volume == pytest.approx(float(np.prod(ranges)), rel=0.02)


def test_closed_chain_jacobian_against_finite_differences():
    for name in ("seven-dof-haptic", "urological-5dof"):
        m = build(name)
        link, off = m.spec.end_effector
        J = m.closed_jacobian(m.body_jacobian(link, off))
        q0 = m.q()
        eps = 1e-6
        for k in range(len(m.act)):
            pts, rots = [], []
            for s in (1, -1):
                m.set_q(q0)
                qa = q0[m.act].copy()
                qa[k] += s * eps
                assert m.close(qa) < 1e-11
                pts.append(m.point(link, off))
                rots.append(np.asarray(m.body(link).getWorldTransform().rotation()))
            v = (pts[0] - pts[1]) / (2 * eps)
            dR = rots[0] @ rots[1].T
            w = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / 2 / (2 * eps)
            assert np.abs(J[3:, k] - v).max() < 1e-6, (name, k)
            assert np.abs(J[:3, k] - w).max() < 1e-6, (name, k)
        m.set_q(q0)


def test_loops_stay_closed_in_dart_simulation():
    for name in ("seven-dof-haptic", "urological-5dof"):
        m = build(name)
        m.world.setGravity([0, 0, -9.81])
        rng = np.random.default_rng(1)
        for _ in range(300):
            m.skel.setForces(rng.normal(0, 0.02, len(m.dofs)))
            m.world.step()
        assert np.abs(m.loop_residual()).max() < 1e-4, name   # 0.1 mm: soft constraints, ERP 0.2


# ---- seed 002: the 2-DOF device -------------------------------------------------------------------

def test_two_dof_workspace_over_eq29():
    m = build("two-dof-haptic", constraints=False)
    l2 = value(P, "two_dof_haptic.dh")[1][2]
    lo, hi = np.radians(value(P, "two_dof_haptic.lower")), np.radians(value(P, "two_dof_haptic.upper"))
    c = converge(m, 0.002)
    assert c.converged
    w = c.coarse
    # closed form of eqs. 3-5 over eq. 29: the projection on x-y is a sector of radius l2 plus the
    # folded sector of radius -l2 cos(103 deg), both of angle 112 deg
    span = hi[0] - lo[0]
    area = 0.5 * span * (l2 ** 2 + (l2 * math.cos(lo[1])) ** 2)
    assert w.area == pytest.approx(area, rel=0.015)        # pixel estimator at 2 mm (measured 0.7 %)
    ext = [l2 * (1 - math.cos(lo[1])), 2 * l2 * math.sin(hi[0]), l2]
    assert np.allclose(w.extent, ext, atol=0.002)          # sample grid and pixel centres: one pixel


def test_two_dof_singular_configurations_match_closed_form():
    rep = singularities(build("two-dof-haptic"), samples=4)
    by = {s.name: s for s in rep.sets}
    for s in rep.sets:
        assert len(s.found_deg) == s.samples and s.max_error_deg < 1e-6
    # and off the sets the map is regular: det(J^T J) = l2^4 cos^2(theta2) (dimensionless: cos^2)
    m = build("two-dof-haptic")
    for t2 in np.radians([-100, -60, -30, -5]):
        m.close([0.2, t2])
        J = closed_map(m, ["vx", "vy", "vz"], 0.15)
        assert np.linalg.det(J.T @ J) == pytest.approx(math.cos(t2) ** 2, abs=1e-9)
    assert "det J_xy = 0 at theta2 = 0 (the eq. 29 bound)" in by


def test_tau_equals_JT_f_against_dart():
    r = D.statics_check(build("two-dof-haptic"), n=10)
    assert r["max_abs_tau_error_Nm"] < 1e-9 and r["max_abs_jacobian_error_m"] < 1e-9


# ---- seed 003: the urological device --------------------------------------------------------------

def test_urological_jacobian_is_eq1a():
    m = build("urological-5dof")
    rng = np.random.default_rng(5)
    for _ in range(6):
        m.close(m.q()[m.act] + rng.uniform(-0.4, 0.4, 5))
        J = m.closed_jacobian(m.body_jacobian(*m.spec.end_effector))[[3, 4, 0, 1, 2]]
        assert np.abs(J - D.eq1a(m.q()[m.act], 0.135, 0.155)).max() < 1e-9


def test_urological_mobility_planar_and_rank():
    r = mobility(build("urological-5dof"))
    assert r.M == 5 and r.M_rank == 5           # "five active degrees of freedom"
    assert r.redundant == 1                     # the out-of-plane condition of the planar loop
    assert list(r.variants.values()) == [4]     # the spatial count misses it


def test_urological_singular_sets_found_by_svd_machinery():
    rep = singularities(build("urological-5dof"), samples=3)
    names = [s.name for s in rep.sets]
    assert names == ["q1 = q2", "q1 = q2 + pi", "q1 = q2 - pi", "q4 = +pi/2", "q4 = -pi/2"]
    for s in rep.sets:
        assert len(s.found_deg) == 3, s.name
        # 1e-3 deg on the five-bar sets: the closure solve converges only linearly where A_dep is
        # singular (measured 3e-5..2e-4 deg); the wrist sets are exact
        tol = 1e-3 if s.vary == "q2" else 1e-6
        assert s.max_error_deg < tol, s.name
        assert max(s.sigma_ratio_at_found) < 1e-5


def test_condition_number_optimum_by_sweep():
    sw = D.condition_sweep(build("urological-5dof"), ratios=np.linspace(0.6, 1.4, 9), dq_deg=np.linspace(40, 140, 11))
    assert sw.best_ratio == pytest.approx(1.0, abs=1e-4)      # l4 - l2 = l3
    assert sw.best_dq_deg == pytest.approx(90.0, abs=1e-2)    # q2 - q1 = 90 deg
    assert sw.best_kappa == pytest.approx(1.0, abs=1e-8)
    # Table 3's arm 0.155 m against l3 = 0.135 m: kappa = 0.155 / 0.135 at 90 deg
    assert sw.table3_kappa == pytest.approx(0.155 / 0.135, rel=1e-6)


def test_transmission_jacobian_eq11_decouples_the_wrist():
    J2 = D.transmission_jacobian()
    inv = np.linalg.inv(J2)
    for i in (0, 2, 3, 4):   # q1, and each wrist rotation, moves its own actuator only (section IV)
        assert np.count_nonzero(np.abs(inv[:, i]) > 1e-12) == 1
    assert np.count_nonzero(np.abs(inv[:, 1]) > 1e-12) == 4   # q2 needs the idler compensation of eq. 11


# ---- a user's own mechanism, bad input, the command -----------------------------------------------

def test_users_fourbar_mobility():
    r = mobility(build(DATA / "fourbar.urdf"))
    assert r.M == 1 and r.M_rank == 1


def test_bad_input_one_line_exit_2(hiro_cli):
    for args in (["nope", "mobility"], ["two-dof-haptic", "volume"], [DATA / "fourbar_noloop.urdf", "mobility"],
                 ["urological-5dof", "workspace"], [DATA / "missing.urdf", "mobility"],
                 ["two-dof-haptic", "workspace", "--voxel", "-1"]):
        r = hiro_cli("mechanism", *args)
        assert r.returncode == 2, (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert "no [[loops]]" in hiro_cli("mechanism", DATA / "fourbar_noloop.urdf", "mobility").stderr


def test_cli_json_and_report(hiro_cli, tmp_path):
    r = hiro_cli("mechanism", "seven-dof-haptic", "workspace", "--json", "--voxel", "0.016", "--no-convergence",
                 "--report", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"volume_m3", "extent_m", "voxel_m", "assumptions"} <= set(d) and len(d["extent_m"]) == 3
    assert len(d["assumptions"]) == len(VARIANTS)
    assert (tmp_path / "rep" / "workspace.png").read_bytes()[:4] == b"\x89PNG"
    again = hiro_cli("mechanism", "seven-dof-haptic", "workspace", "--voxel", "0.016", "--report", tmp_path / "rep")
    assert again.returncode == 2 and "--force" in again.stderr


def test_view_resolves_mechanisms_and_draws_their_dart_bodies():
    from hiro.commands.view import is_mechanism
    from hiro.viewer import Scene

    assert is_mechanism("seven-dof-haptic") and is_mechanism(str(DATA / "fourbar.urdf"))
    assert not is_mechanism("knife") and not is_mechanism("run.csv")
    m = build("urological-5dof")
    names = {b.name for b in Scene(m.world).bodies}
    assert {"link1", "link2", "link3", "link4", "endoscope"} <= names
