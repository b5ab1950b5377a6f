"""The one log format end to end: a closed-loop `hiro simulate knife-press` log (plant = model)
is read by `hiro diagnose`, which names no cause and implies no force at the sensors of the
fingers that hold nothing (they are straight: a singular finger must not amplify round-off)."""

from __future__ import annotations

import numpy as np


def test_knife_press_log_diagnoses_clean(tmp_path):
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.analyses.knife_press import knife_press
    from hiro.logfile import read_log, write_log

    res = knife_press(1.5, 3)
    write_log(tmp_path / "kp.csv", res.log)
    log = read_log(tmp_path / "kp.csv")
    d = diagnose(log, keep_series=False)
    assert not d.causes, d.names()
    j = d.to_json()
    force = j["nominal"]["force"]
    assert set(force) >= {"middle_sensor", "little_sensor"} - set(log.sidecar["fingers"]), force
    for s, v in force.items():
        assert np.isfinite(v["heldout"]) and v["heldout"] < 0.05, (s, v)
