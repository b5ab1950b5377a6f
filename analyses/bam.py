"""Import of BAM servo logs (github.com/Rhoban/bam, ``shared/data/bam-xl330``) into ``hiro-log/1``.

A BAM log is JSON: a header (``mass`` [kg], ``length`` [m], ``kp``, ``vin`` [V], ``motor``,
``trajectory``, ``dt`` [s]) and ``entries[]`` with ``timestamp`` [s], ``position`` [rad],
``speed`` [rad/s], ``goal_position`` [rad], ``torque_enable``, ``load`` (unitless),
``input_volts`` [V], ``temp`` [°C]. Mapping (joint ``servo`` of ``params/bam_xl330_pendulum.urdf``):

==================  ==========================================================================
``t``               ``timestamp`` − first timestamp
``q:servo``         ``position`` (0 = hanging down)
``dq:servo``        ``speed``
``qd:servo``        ``goal_position``
``tau:servo``       ``0`` where ``torque_enable`` is false (the motor is off: only gravity,
                    friction and the rotor act), except the first :data:`SWITCH_OFF_S` = 0.1 s
                    after switch-off (a transient); empty (unknown) where it is on — the
                    servo's ``load`` is not a calibrated torque, so it is carried along, not used
others              ``load``, ``input_volts``, ``temp``, ``torque_enable`` (1/0): ignored columns
==================  ==========================================================================

The sidecar names the built-in model ``bam-xl330``, keeps the header under ``bam``, and marks the
span where the motor is off as the segment ``free-swing``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hiro.errors import HiroInputError
from hiro.logfile import Log

#: The two free-swing logs and the published M1 parameters carried with hiro (Apache-2.0, see
#: ``data/bam-xl330/README.md`` and ``LICENSE`` there): kp 100 and kp 400 lift-and-drop.
DATA = Path(__file__).resolve().parent / "data" / "bam-xl330"
DROP_LOGS = ("2026-01-15_10h28m17.json", "2026-01-15_10h29m21.json")

JOINT = "servo"
#: Time after ``torque_enable`` goes false that is still the servo's switch-off transient [s]
#: (the residual of the first ~0.1 s shows torque still acting); tau is unknown there.
SWITCH_OFF_S = 0.1
_KEYS = ("timestamp", "position", "speed", "goal_position", "torque_enable")


def drop_logs() -> list[Path]:
    """The two lift-and-drop BAM logs carried with hiro (kp 100, kp 400)."""
    return [DATA / "logs" / n for n in DROP_LOGS]


def import_bam(path: str | Path) -> Log:
    """Read a BAM JSON log and return it as a :class:`hiro.logfile.Log` (nothing is written)."""
    path = Path(path)
    if not path.is_file():
        raise HiroInputError(f"{path}: no such BAM log")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise HiroInputError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict) or not isinstance(data.get("entries"), list) or not data["entries"]:
        raise HiroInputError(f"{path}: key entries: missing or empty (a BAM log has a list of entries)")
    rows = {k: [] for k in _KEYS + ("load", "input_volts", "temp")}
    for i, e in enumerate(data["entries"]):
        if not isinstance(e, dict):
            raise HiroInputError(f"{path}: entries[{i}]: not an object")
        for k in _KEYS:
            if k not in e:
                raise HiroInputError(f"{path}: entries[{i}]: key {k} missing")
        for k in rows:
            v = e.get(k, np.nan)
            if k == "torque_enable":
                v = 1.0 if bool(v) else 0.0
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise HiroInputError(f"{path}: entries[{i}].{k}: {v!r} is not a number") from None
            if k in _KEYS and not np.isfinite(v):
                raise HiroInputError(f"{path}: entries[{i}].{k}: {v} is not finite")
            rows[k].append(v)
    a = {k: np.asarray(v, float) for k, v in rows.items()}
    t = a["timestamp"] - a["timestamp"][0]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        raise HiroInputError(f"{path}: entries[{bad[0] + 1}].timestamp: not after the previous one")
    on = a["torque_enable"] > 0.5
    tau = np.where(on, np.nan, 0.0)
    header = {k: v for k, v in data.items() if k != "entries"}
    side = {"model": "bam-xl330", "source": f"BAM servo log {path.name} (github.com/Rhoban/bam), imported by hiro import bam",
            "bam": header, "notes": "tau is 0 where the motor is off and unknown where it is on (load is not a torque)"}
    off = np.flatnonzero(~on)
    if len(off):
        # the servo does not let go at once: leave its switch-off transient out of the free swing
        t_off = float(t[off[0]])
        tau[(t >= t_off) & (t < t_off + SWITCH_OFF_S)] = np.nan
        side["segments"] = [{"name": "free-swing", "t0": t_off + SWITCH_OFF_S, "t1": float(t[off[-1]])}]
        side["switch_off_s"] = SWITCH_OFF_S
    return Log(t=t, q={JOINT: a["position"]}, dq={JOINT: a["speed"]}, tau={JOINT: tau},
               qd={JOINT: a["goal_position"]}, sidecar=side,
               extra={"load": a["load"], "input_volts": a["input_volts"], "temp": a["temp"],
                      "torque_enable": a["torque_enable"]})
