"""Moved to :mod:`hiro.analyses.diagnosis.output_error` (this name is kept so that existing imports work:
it is the same module object)."""

import sys

from hiro.analyses.diagnosis import output_error as _moved

sys.modules[__name__] = _moved
