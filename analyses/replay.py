"""Moved to :mod:`hiro.analyses.diagnosis.replay` (this name is kept so that existing imports work:
it is the same module object)."""

import sys

from hiro.analyses.diagnosis import replay as _moved

sys.modules[__name__] = _moved
