"""The candidate-effect library: one module per effect on the abstract base
:class:`~hiro.analyses.diagnosis.effects.base.EffectType` (the table of laws, ranges and how each
effect is put into the model is in :mod:`hiro.analyses.diagnosis.effects.base`)."""

from __future__ import annotations

from hiro.analyses.diagnosis.effects.base import *  # noqa: F401,F403
from hiro.analyses.diagnosis.effects.base import (EffectType, Candidate, Context, UNITS, param_unit,  # noqa: F401
                                                  smooth_sign, scale_body)
from hiro.analyses.diagnosis.effects.offset import Offset
from hiro.analyses.diagnosis.effects.viscous import Viscous
from hiro.analyses.diagnosis.effects.coulomb import Coulomb
from hiro.analyses.diagnosis.effects.armature import Armature
from hiro.analyses.diagnosis.effects.mass import MassError
from hiro.analyses.diagnosis.effects.encoder import EncoderOffset
from hiro.analyses.diagnosis.effects.delay import TimeDelay
from hiro.analyses.diagnosis.effects.sensor_bias import SensorBias
from hiro.analyses.diagnosis.effects.sensor_scale import SensorScale
from hiro.analyses.diagnosis.effects.spring import Spring
from hiro.analyses.diagnosis.effects.stribeck import Stribeck
from hiro.analyses.diagnosis.effects.asymmetry import Asymmetry
from hiro.analyses.diagnosis.effects.position_friction import PositionFriction
from hiro.analyses.diagnosis.effects.load_friction import LoadFriction
from hiro.analyses.diagnosis.effects.backlash import Backlash
from hiro.analyses.diagnosis.effects.compliance import Compliance
from hiro.analyses.diagnosis.effects.cogging import Cogging
from hiro.analyses.diagnosis.effects.torque_gain import TorqueGain
from hiro.analyses.diagnosis.effects.actuator import TorqueSaturation

#: The library, in order of preference when two explanations score the same (simplest first).
LIBRARY: list[EffectType] = [
    Offset(), Viscous(), Coulomb(), Armature(), MassError(), EncoderOffset(), TimeDelay(), SensorBias(), SensorScale(), Spring(), Stribeck(), Asymmetry(), PositionFriction(), LoadFriction(), Backlash(), Compliance(), Cogging(), TorqueGain(),
    TorqueSaturation(),
]
BY_NAME = {e.name: e for e in LIBRARY}
