"""The force controller of HIRO III holding a tool (spec §5.1, eqs. 25-27).

One concept per module: :mod:`~hiro.control.qp` (the one place that calls a QP solver),
:mod:`~hiro.control.distribution` (tool wrench → fingertip forces). The controller never reads
the plant: it owns a model skeleton and sees only readings.
"""

from hiro.control.distribution import DistributionLimits, DistributionResult, ForceDistribution
from hiro.control.qp import DEFAULT_SOLVER, SOLVERS, DenseQP

__all__ = ["DEFAULT_SOLVER", "SOLVERS", "DenseQP", "DistributionLimits", "DistributionResult", "ForceDistribution"]
