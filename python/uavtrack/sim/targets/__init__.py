"""Ground targets for the closed-loop simulator, and what the controller sees of them.

Five target models, each producing target states (x m, y m, ψ_g rad, v m/s) on the simulator's
sampling grid (every ``log_dt`` seconds), one row per run, every run from its own seeded stream,
one module each:

- :class:`StochasticTarget` (:mod:`.stochastic`): the paper's stochastic target (Section 3.3),
  drawn by the solver's own sampler, held over the period with eq. (4) integrated exactly.
- :class:`EvasiveTarget` (:mod:`.evasive`): plays κ*_0 of a solved game policy γ* (eqs 17–18)
  at the relative state it sees, drawing its action from the mixed strategy where the
  equilibrium is mixed; eq. (4) with the game's (ω, a) held T seconds.
- :class:`RoadTarget` (:mod:`.road`): a casual driver on a seeded, generated road network
  (straight roads on a jittered lattice, intersections, filleted turns, stop signs, speed
  limits).
- :class:`SumoTarget` (:mod:`.sumo`): road traffic from the Eclipse SUMO traffic simulator
  (car following, traffic lights, background traffic; networks generated per seed or the
  user's, OpenStreetMap included), the ``sumo`` extra.
- :class:`ReplayTarget` (:mod:`.replay`): a recorded track from a CSV file with the header
  ``t,x,y`` (:func:`read_track_csv`; the :class:`Track` and its file live in
  :mod:`uavtrack.sim.trajectory`).

What they share (:mod:`.base`): the :class:`TargetModel` interface and its
:class:`TargetBatch`, :func:`zoh_states` (eq. 4 with (ω, a) held), and :class:`Observation`,
what the controller sees: the target position with optional Gaussian noise, and its heading
and speed either true or estimated from the observed track (through the
:class:`TargetObserver` it makes for a batch of runs).
"""

from uavtrack.exceptions import TrackFileError
from uavtrack.sim.targets.base import (
    VELOCITY_ESTIMATES,
    Observation,
    TargetBatch,
    TargetModel,
    TargetObserver,
    zoh_states,
)
from uavtrack.sim.targets.evasive import EvasiveTarget
from uavtrack.sim.targets.replay import ReplayTarget
from uavtrack.sim.targets.road import RoadNetwork, RoadTarget, drive_route, generate_road_network
from uavtrack.sim.targets.stochastic import StochasticTarget
from uavtrack.sim.targets.sumo import SumoDrive, SumoOptions, SumoTarget, require_sumo, sumo_drive
from uavtrack.sim.trajectory import STOPPED_SPEED, Track, read_track_csv, write_track_csv

__all__ = [
    "STOPPED_SPEED",
    "VELOCITY_ESTIMATES",
    "EvasiveTarget",
    "Observation",
    "ReplayTarget",
    "RoadNetwork",
    "RoadTarget",
    "StochasticTarget",
    "SumoDrive",
    "SumoOptions",
    "SumoTarget",
    "TargetBatch",
    "TargetModel",
    "TargetObserver",
    "Track",
    "TrackFileError",
    "drive_route",
    "generate_road_network",
    "read_track_csv",
    "require_sumo",
    "sumo_drive",
    "write_track_csv",
    "zoh_states",
]
