"""Accepted values and defaults that the library owns and the CLI's ``--help`` shows, kept
below every layer so that building the parser imports no simulator (``uavtrack.sim`` loads the
whole loop). The owning modules re-export them: :data:`uavtrack.evaluate.SPREADS`,
:data:`uavtrack.sim.jsbsim.DEFAULT_AIRCRAFT`."""

from __future__ import annotations

__all__ = ["DEFAULT_AIRCRAFT", "SPREADS"]

SPREADS: tuple[str, ...] = ("sd", "se")
"""What the ± of the evaluation's tables shows: the standard deviation over runs (``sd``,
n − 1) or the standard error of the mean (``se`` = sd/√n)."""

DEFAULT_AIRCRAFT = "J3Cub"
"""The default aircraft of the JSBSim truth model: the Piper J-3 Cub of the jsbsim package. It
is the slowest powered fixed-wing aircraft the wheel ships (no small UAV is shipped): it trims
in level flight from 18 m/s at our altitude, close to the paper's 18 m/s UAV, where a c172p
needs 25 m/s. Its preset (``j3cub-stochastic``) flies it at 22 m/s: at 20 m/s its elevator
saturates in a sustained 30° bank (the turn's pitch rate and load factor need more than the
tail gives at low power) and it sinks, at 22 m/s the autopilot holds such a turn within 1 m."""
