"""The simulated plant: HIRO III + tool + ball constraints + operator + environment (issue 8).

One concept per module: :mod:`~hiro.sim.plant` (the DART world behind :class:`hiro.interface.Plant`),
:mod:`~hiro.sim.magnet` (a ball that comes off), :mod:`~hiro.sim.sensor` (range, resolution,
noise), :mod:`~hiro.sim.operator` (the hand impedance), :mod:`~hiro.sim.environment` (the virtual
environments the controller displays).
"""
