"""Checks of command-line values that several commands share: each returns the value or raises
:class:`~hiro.errors.HiroInputError` with one line naming the argument (exit code 2)."""

from __future__ import annotations

import math

import numpy as np

from hiro.errors import HiroInputError


def check_seed(seed, arg: str = "--seed") -> int:
    """``seed`` if it is an integer >= 0 (what numpy's generators take)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise HiroInputError(f"{arg} must be an integer >= 0, got {seed}")
    return int(seed)


def check_positive(value, arg: str, *, maximum: float | None = None, unit: str = "") -> float:
    """``value`` if it is a finite number > 0 (and <= ``maximum`` when given)."""
    u = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not math.isfinite(value) \
            or value <= 0:
        raise HiroInputError(f"{arg} must be a number > 0{u}, got {value}")
    if maximum is not None and value > maximum:
        raise HiroInputError(f"{arg} must be at most {maximum:g}{u}, got {value:g}")
    return float(value)


def parse_finger_list(text: str | None, arg: str = "--fingers") -> list[str] | None:
    """``"thumb, index"`` -> ``["thumb", "index"]``; ``None`` stays None (the default set); an
    empty list (``--fingers ""``) is refused."""
    if text is None:
        return None
    out = [s.strip() for s in str(text).split(",") if s.strip()]
    if not out:
        raise HiroInputError(f"{arg}: no finger given (e.g. thumb,index,middle; leave {arg} out for the default)")
    return out
