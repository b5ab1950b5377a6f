"""The 3-axis fingertip force-sensor model of the plant.

reading = sat_range( quantise_resolution( f_true + bias + noise ) )       [N], per axis, sensor frame

f_true: the force transmitted through the sensor to the magnet seat (DART's body force of
``<finger>_seat``, which carries the constraint impulses of the ball joint), expressed in the
``<finger>_sensor`` frame. bias (5×3) is a plant property the controller is not told; noise is
white Gaussian with standard deviation ``noise`` [N]; quantisation rounds to ``resolution`` [N];
saturation clips at ±``range`` [N] per axis. Range, resolution and noise come from
``params/hiro3.toml`` ``[sensor]`` (placeholders, ``assumed``).
"""

from __future__ import annotations

import numpy as np

from hiro.params import value


class SensorModel:
    def __init__(self, params: dict, rng: np.random.Generator, bias: np.ndarray | None = None,
                 noise: float | None = None):
        self.range = np.asarray(value(params, "sensor.range"), float)
        self.resolution = float(value(params, "sensor.resolution"))
        self.noise = float(value(params, "sensor.noise")) if noise is None else float(noise)
        self.bias = np.zeros((5, 3)) if bias is None else np.asarray(bias, float).reshape(5, 3)
        self.rng = rng
        self._neg_range = -self.range
        self._no_bias = not self.bias.any()

    def read(self, f_true: np.ndarray) -> np.ndarray:
        """Readings (5×3) from the true sensor-frame forces (5×3)."""
        if self.noise > 0:
            # (f_true + bias) + noise; a zero bias adds nothing (the noise follows)
            f = (f_true if self._no_bias else f_true + self.bias) + self.rng.normal(0.0, self.noise, f_true.shape)
        else:
            f = f_true + self.bias
        if self.resolution > 0:
            f = np.round(f / self.resolution) * self.resolution
        return np.minimum(np.maximum(f, self._neg_range), self.range)   # np.clip, cheaper
