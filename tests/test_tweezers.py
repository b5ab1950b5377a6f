"""tweezers-grasp (issue 8 done criterion): the hinge torque the operator feels tracks the object's
reaction within 10 % RMS of its peak; loops closed, forces within limits."""

from hiro.analyses.tweezers_grasp import tweezers_grasp


def test_hinge_torque_tracks_the_object():
    r = tweezers_grasp(5.0, seed=1)
    m = r.metrics
    print(f"hinge: RMS error {m['hinge_rms_error_Nm']:.5f} N m of peak {m['hinge_torque_peak_Nm']:.4f} N m "
          f"({100 * m['hinge_rms_ratio']:.2f} %), loop {m['loop_error_max_mm']:.2e} mm, "
          f"PI {m['pi_start']:.3f} -> {m['pi_end']:.3f}")
    assert m["hinge_torque_peak_Nm"] > 0.02       # the tips really squeezed the object
    assert m["hinge_rms_ratio"] < 0.10
    assert m["loop_error_max_mm"] < 0.1
    assert m["fingertip_force_max_N"] <= m["fingertip_force_limit_N"]
    assert m["fingers"][0] == "thumb"           # the connection analysis's choice: thumb on the moving arm
    assert not r.events
    assert set(r.log.extra) >= {"tau_env:hinge", "tau_felt:hinge", "pi"}
