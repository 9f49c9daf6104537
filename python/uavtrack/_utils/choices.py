"""Accepted values and defaults that the library owns and the CLI's ``--help`` shows, kept
below every layer so that building the parser imports no simulator (``uavtrack.sim`` loads the
whole loop). The owning modules re-export them: :data:`uavtrack.evaluate.SPREADS`,
:data:`uavtrack.sim.jsbsim.DEFAULT_AIRCRAFT`."""

from __future__ import annotations

__all__ = ["DEFAULT_AIRCRAFT", "SPREADS"]

SPREADS: tuple[str, ...] = ("sd", "se")
"""What the ± of the evaluation's tables shows: the standard deviation over runs (``sd``,
n − 1) or the standard error of the mean (``se`` = sd/√n)."""

DEFAULT_AIRCRAFT = "zagi"
"""The default aircraft of the JSBSim truth model: the Zagi flying wing shipped with uavtrack
(``python/uavtrack/aircraft/zagi``, issue 23), the airframe class of the paper's flight tests
(a Unicorn/Zagi wing at 18 m/s): Beard & McLain's (2012) Zagi figures with elevons, an
electric motor and a pusher propeller. Its presets (``wing-stochastic``, ``wing-road``) fly
it at the paper's 18 m/s and 170 m. JSBSim's Piper J-3 Cub (``J3Cub``, the slowest powered
airplane the jsbsim wheel ships, flown at 22 m/s by the ``j3cub-*`` presets) was the default
before."""
