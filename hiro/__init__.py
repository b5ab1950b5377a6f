"""hiro: HIRO III, the five-fingered haptic interface robot, and its tool-type devices.

One DART model (:mod:`hiro.model`, :mod:`hiro.assembly`) carries everything: the closed-chain
kinematics (:mod:`hiro.kinematics`), the connection analysis (:mod:`hiro.analyses.connect`), the
viewer (:mod:`hiro.viewer`) and the diagnosis of measured data (:mod:`hiro.analyses.diagnosis.core`).
"""

__version__ = "0.1.0"
