"""knife-press (issue 8 done criteria): force tracking, loop closure, force limits, PI with and
without the arm QP; the log plays back; bad input exits 2 and writes nothing."""

import numpy as np
import pytest

from hiro.analyses.knife_press import knife_press
from hiro.logfile import read_log, write_log

DURATION = 5.0  # >= 5 s: slow instabilities show after 2-5 s (shared/notes/control.md)


@pytest.fixture(scope="module")
def runs():
    return {qp: knife_press(DURATION, seed=3, arm_qp=qp) for qp in (True, False)}


def test_force_tracking_loop_closure_and_limits(runs):
    for qp, r in runs.items():
        m = r.metrics
        print(f"arm QP {qp}: RMS error {m['force_rms_error_N']:.4f} N of peak {m['force_peak_N']:.3f} N "
              f"({100 * m['force_rms_ratio']:.2f} %), loop {m['loop_error_max_mm']:.2e} mm, "
              f"max fingertip {m['fingertip_force_max_N']:.2f} N")
        assert m["force_peak_N"] > 0.3            # the knife really pressed into the surface
        assert m["force_rms_ratio"] < 0.05
        assert m["loop_error_max_mm"] < 0.1
        assert m["fingertip_force_max_N"] <= m["fingertip_force_limit_N"]
        assert m["infeasible_share"] == 0.0
        assert not r.events


def test_pi_rises_with_the_arm_qp_and_falls_without(runs):
    on, off = runs[True].metrics, runs[False].metrics
    print(f"PI with arm QP {on['pi_start']:.4f} -> {on['pi_end']:.4f}; "
          f"without {off['pi_start']:.4f} -> {off['pi_end']:.4f}")
    assert on["pi_start"] == pytest.approx(off["pi_start"], abs=1e-9)
    assert on["pi_end"] >= on["pi_start"]
    assert off["pi_end"] < off["pi_start"]
    assert on["w_a_end"] > off["w_a_end"]


def test_log_reads_back_and_plays(runs, tmp_path):
    from hiro.viewer import load_log, log_animation

    r = runs[True]
    path = write_log(tmp_path / "press.csv", r.log)
    log = read_log(path)
    assert {"pi", "F_env:z", "F_felt:z", "loop_error_mm"} <= set(log.extra)
    assert set(log.fd) == {f"{f}_sensor" for f in r.metrics["fingers"]}
    assert set(log.qd) >= {f"arm_j{i}" for i in range(1, 7)}
    assert log.sidecar["model"] == "hiro3+knife" and "events" in log.sidecar
    lg, model = load_log(path)
    pb = log_animation(lg, model, fps=10)
    assert pb.info["frames"] >= 10 * DURATION - 1


def test_same_seed_same_log():
    a = knife_press(1.0, seed=5, fingers=["thumb", "index", "ring"])
    b = knife_press(1.0, seed=5, fingers=["thumb", "index", "ring"])
    c = knife_press(1.0, seed=6, fingers=["thumb", "index", "ring"])
    assert np.array_equal(a.log.f["thumb_sensor"], b.log.f["thumb_sensor"])
    assert np.array_equal(a.log.q["index_j2"], b.log.q["index_j2"])
    assert not np.array_equal(a.log.f["thumb_sensor"], c.log.f["thumb_sensor"])


@pytest.mark.parametrize("args, word", [
    (["knife-press", "--stiffness", "-5"], "--stiffness"),
    (["knife-press", "--solver", "gurobi"], "--solver"),
    (["knife-press", "--duration", "500"], "--duration"),
    (["knife-press", "--fingers", "little,ring"], "unreachable"),
    (["knife-dance"], "invalid choice"),
])
def test_bad_input_exit_2_nothing_written(tmp_path, hiro_cli, args, word):
    out = tmp_path / "x.csv"
    r = hiro_cli("simulate", *args, "--out", out, "--quiet")
    assert r.returncode == 2, r.stderr
    assert word in r.stderr
    if word != "invalid choice":
        assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists() and not out.with_suffix(".json").exists()


def test_report_pngs(runs, tmp_path):
    from hiro.analyses.control_report import write_report

    out = write_report(tmp_path / "rep", runs[True], "knife-press")
    for name in ("forces.png", "pi.png", "tracking.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and (out / name).stat().st_size > 5000
    import json
    assert json.loads((out / "metrics.json").read_text())["metrics"]["force_peak_N"] == runs[True].metrics["force_peak_N"]
    from hiro.errors import OutputExistsError
    with pytest.raises(OutputExistsError):
        write_report(tmp_path / "rep", runs[True], "knife-press")


def test_osqp_gives_the_same_run_as_daqp():
    fs = ["thumb", "index", "ring"]
    a = knife_press(1.0, seed=4, fingers=fs, solver="daqp")
    b = knife_press(1.0, seed=4, fingers=fs, solver="osqp")
    for s in a.log.fd:
        assert np.max(np.abs(a.log.fd[s] - b.log.fd[s])) < 2e-3


def test_long_slide_needs_the_arm_qp_and_limits_switch_to_position_control():
    """A 30 mm slide (three times the default, ten times the connection analysis's working box):
    with the arm QP the fingers stay well conditioned and the force is tracked; with the arm held
    the flexion joints reach their limits and switch to position control (spec §5.1)."""
    fs = ["thumb", "index", "ring"]
    on = knife_press(5.0, 0, arm_qp=True, slide=0.03, fingers=fs)
    off = knife_press(5.0, 0, arm_qp=False, slide=0.03, fingers=fs)
    print(f"30 mm slide: arm QP {100 * on.metrics['force_rms_ratio']:.1f} % (PI min {on.metrics['pi_min']:.3f}), "
          f"held arm {100 * off.metrics['force_rms_ratio']:.1f} % (PI min {off.metrics['pi_min']:.3f}, "
          f"{off.metrics['position_mode_ticks']} ticks with a joint in position control)")
    assert on.metrics["force_rms_ratio"] < 0.15 and on.metrics["pi_min"] > 0.55
    assert on.metrics["position_mode_ticks"] == 0
    assert off.metrics["position_mode_ticks"] > 100 and off.metrics["pi_min"] < 0.0
    qd = off.log.qd  # a joint in position control logs its hold target, empty otherwise
    j3 = [f"{f}_j3" for f in fs if f"{f}_j3" in qd]
    assert j3
    for j in j3:
        got = np.isfinite(qd[j])
        assert got.any() and not got[0]           # commanded only once at the limit
        assert np.all(qd[j][got] >= 0.0)          # the hold target is inside the range (j3 lower limit 0)
