"""Moved to :mod:`hiro.analyses.diagnosis.effects` (this name is kept so that existing imports work:
it is the same module object)."""

import sys

from hiro.analyses.diagnosis import effects as _moved

sys.modules[__name__] = _moved
