"""The viewer's own colours, chosen to be told apart from the model's and from each other by hue.

Taken already: the HIRO URDF's greys, blue sensors (hue ≈ 218°) and red magnet seats (0°); the
built-in tools' brown handle (30°) and yellow steel spheres (46°); meshcat's background gradient
(light blue ≈ 203° to navy 240°). The overlays sit at free hues so that a screenshot can be checked
by counting pixels of each hue (see :func:`hue_mask`), shading notwithstanding.

Colours are ``0xRRGGBB`` integers, as meshcat materials take them.
"""

from __future__ import annotations

import numpy as np

#: Links of the fingers that hold the tool (and the tool contacts they hold): chartreuse, hue 90°.
CONNECTED = 0x80FF00
#: Every body of a finger that does not hold the tool: light grey, drawn translucent.
UNUSED = 0xB4B4B4
UNUSED_OPACITY = 0.35
#: Fingertip (sensor) force arrows: magenta, hue 300°.
FINGER_FORCE = 0xFF00FF
#: Force part of the tool wrench: spring green, hue 150°.
TOOL_FORCE = 0x00FF80
#: Moment part of the tool wrench: violet, hue 273°.
TOOL_MOMENT = 0x8C00FF
#: Manipulability ellipsoid of the tool: cyan, hue 180°, translucent.
ELLIPSOID = 0x00E0E0
ELLIPSOID_OPACITY = 0.3


def rgba_to_hex(rgba) -> int:
    """``(r, g, b[, a])`` in [0, 1] to ``0xRRGGBB``."""
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in list(rgba)[:3])
    return (r << 16) | (g << 8) | b


def hue_of(color: int) -> float:
    """Hue [deg] of a ``0xRRGGBB`` colour."""
    rgb = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], float)[None, None, :]
    return float(_hsv(rgb)[0][0, 0])


def _hsv(img: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue [deg], saturation [0, 1] and value [0, 1] of an (h, w, 3) RGB image in 0..255."""
    x = img.astype(float) / 255.0
    r, g, b = x[..., 0], x[..., 1], x[..., 2]
    mx, mn = x.max(-1), x.min(-1)
    d = mx - mn
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where(mx == r, (g - b) / d % 6, np.where(mx == g, (b - r) / d + 2, (r - g) / d + 4)) * 60.0
        s = np.where(mx > 0, d / mx, 0.0)
    h = np.where(d > 0, h, 0.0)
    return h, s, mx


def hue_mask(img: np.ndarray, color: int, *, tol_deg: float = 10.0, min_sat: float = 0.5,
             min_val: float = 0.25) -> np.ndarray:
    """Boolean (h, w) mask of the pixels of an RGB image (h, w, 3+) whose hue is within ``tol_deg``
    of ``color``'s and that are saturated and bright enough to be that overlay, not a grey."""
    h, s, v = _hsv(np.asarray(img)[..., :3])
    dh = np.abs((h - hue_of(color) + 180.0) % 360.0 - 180.0)
    return (dh <= tol_deg) & (s >= min_sat) & (v >= min_val)
