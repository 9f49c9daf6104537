"""Closed-loop simulation: a controller flies the UAV after a ground target (Section 4.1).

The package, bottom up: each module imports only modules listed before it, none imports
another of its own group, and none imports this ``__init__`` (``tests/test_layers.py`` checks
it, lazy imports included):

1. what needs nothing else of the simulator:

- :mod:`._checks`: the argument checks the modules share (durations, runs, wind, seed, grids);
- :mod:`.streams`: the seeded random streams of a run (:func:`run_streams`);
- :mod:`.aircraft`: the interface of a truth model (:class:`Truth`) and of the aircraft it
  makes for a batch of runs (:class:`Aircraft`), which the loop flies whichever it is;
- :mod:`.metrics`: the closed-loop statistics (Table 7 and additions) of one trajectory;
- :mod:`.gimbal`: the pan-tilt gimbal and the camera's field of view (:class:`Gimbal`);
- :mod:`.jsbsim`: the JSBSim truth model (:class:`JSBSimTruth`, its :class:`Autopilot`;
  :func:`fly_commands` flies one aircraft alone), and the line of sight with the attitude;
- :mod:`.tracker`: the target tracker fed by detections (:class:`Tracker`: nearly constant
  velocity, gating, M-of-N initiation, deletion) and the heading and speed a controller gets
  of a track (:func:`kinematics`);

2. on those:

- :mod:`.truth`: the simulated aircraft (:class:`TruthModel`; :func:`fly` flies it alone);
- :mod:`.trajectory`: a simulated run (:class:`Trajectory`, its run CSV) and a recorded target
  track (:class:`Track`, its CSV file);
- :mod:`.controllers`: the controller interface, policies flown in receding horizon
  (:class:`PolicyController`, from a solved policy; :class:`BinaryPolicyController`, from its
  exported compact binary) and the baselines (:class:`LGVF`, :class:`ConstantBank`);
- :mod:`.sensor`: the onboard camera on the gimbal (:class:`Camera`: field of view, detection
  probability, false detections, geolocation and its propagated covariance);
- :mod:`._stonesoup`: the tracker's rules built from Stone Soup's components
  (:class:`StoneSoupTracker`, the reference of the vectorized tracker; the ``vision`` extra);

3. then, one group each:

- :mod:`.targets`: the target models, one module each, and what the controller sees of them
  (:class:`Observation`, and the :class:`TargetObserver` it makes for a batch);
- :mod:`.vision`: the camera and the tracker in the loop (:class:`CameraObserver`, the observer
  of a ``[sensor]`` camera, with its per-sample hook and the controllers' fallback);
- :mod:`._parallel`: JSBSim batches spread over processes;
- :mod:`.run`: the loop itself (:class:`Scenario`, :func:`simulate`, :func:`simulate_batch`),
  and what is decided once for it: the world (:func:`world_config`), a flight's duration
  (:func:`flight_scenario`), the decision period (:func:`check_decision_period`) and a steady
  wind (:func:`wind_vector`);
- :mod:`.baselines`: the baselines with the LGVF standoff sweep (:func:`standoff_sweep`).

Every public name of those modules is importable from here.
"""

from uavtrack.exceptions import TrackFileError
from uavtrack.sim import baselines, metrics, targets
from uavtrack.sim._stonesoup import StoneSoupTracker
from uavtrack.sim.aircraft import Aircraft, Truth
from uavtrack.sim.baselines import DEFAULT_RADII, SWEEP_SEED, SweepResult, standoff_sweep
from uavtrack.sim.controllers import (
    DEFAULT_STANDOFF,
    LGVF,
    ROLL_STATES,
    BinaryLibraryController,
    BinaryPolicyController,
    ConstantBank,
    Controller,
    ControllerInput,
    LibraryController,
    PolicyController,
    apparent_rows,
    as_controller,
    wind_zeta,
)
from uavtrack.sim.gimbal import CAMERA_HALF_FOV_DEG, TILT_LIMITS_DEG, Gimbal
from uavtrack.sim.jsbsim import (
    DEFAULT_AIRCRAFT,
    WING_AUTOPILOT,
    Autopilot,
    FlownTrim,
    JSBSimTruth,
    aircraft_file,
    attitude_cost,
    attitude_line_of_sight,
    default_autopilot,
    flown_trim,
    fly_commands,
    packaged_aircraft,
    shipped_aircraft,
)
from uavtrack.sim.metrics import (
    STATISTICS,
    TRACK_STATISTICS,
    Metrics,
    Statistic,
    aggregate,
    compute_metrics,
    default_commands_deg,
    roll_share_key,
    track_metrics,
)
from uavtrack.sim.run import (
    DEFAULT_LOG_DT,
    DEFAULT_WARMUP,
    Scenario,
    check_decision_period,
    flight_scenario,
    simulate,
    simulate_batch,
    wind_vector,
    world_config,
)
from uavtrack.sim.sensor import Camera, Detections, Pose
from uavtrack.sim.streams import STREAMS, run_streams
from uavtrack.sim.targets import (
    STOPPED_SPEED,
    VELOCITY_ESTIMATES,
    EvasiveTarget,
    Observation,
    ReplayTarget,
    RoadNetwork,
    RoadTarget,
    StochasticTarget,
    SumoOptions,
    SumoTarget,
    TargetBatch,
    TargetModel,
    TargetObserver,
    drive_route,
    generate_road_network,
    zoh_states,
)
from uavtrack.sim.tracker import Tracker, kinematics
from uavtrack.sim.trajectory import (
    ATTITUDE_CSV_COLUMNS,
    RUN_CSV_COLUMNS,
    TRACK_CSV_COLUMNS,
    Track,
    Trajectory,
    read_track_csv,
    write_track_csv,
)
from uavtrack.sim.truth import DEFAULT_DT, ROLL_MODELS, KinematicAircraft, TruthModel, fly
from uavtrack.sim.vision import CameraObserver

__all__ = [
    "ATTITUDE_CSV_COLUMNS",
    "CAMERA_HALF_FOV_DEG",
    "DEFAULT_AIRCRAFT",
    "DEFAULT_DT",
    "DEFAULT_LOG_DT",
    "DEFAULT_RADII",
    "DEFAULT_STANDOFF",
    "DEFAULT_WARMUP",
    "LGVF",
    "ROLL_MODELS",
    "ROLL_STATES",
    "RUN_CSV_COLUMNS",
    "STATISTICS",
    "STOPPED_SPEED",
    "STREAMS",
    "SWEEP_SEED",
    "TILT_LIMITS_DEG",
    "TRACK_CSV_COLUMNS",
    "TRACK_STATISTICS",
    "VELOCITY_ESTIMATES",
    "WING_AUTOPILOT",
    "Aircraft",
    "Autopilot",
    "BinaryLibraryController",
    "BinaryPolicyController",
    "Camera",
    "CameraObserver",
    "ConstantBank",
    "Controller",
    "ControllerInput",
    "Detections",
    "EvasiveTarget",
    "FlownTrim",
    "Gimbal",
    "JSBSimTruth",
    "KinematicAircraft",
    "LibraryController",
    "Metrics",
    "Observation",
    "PolicyController",
    "Pose",
    "ReplayTarget",
    "RoadNetwork",
    "RoadTarget",
    "Scenario",
    "Statistic",
    "StochasticTarget",
    "StoneSoupTracker",
    "SumoOptions",
    "SumoTarget",
    "SweepResult",
    "TargetBatch",
    "TargetModel",
    "TargetObserver",
    "Track",
    "TrackFileError",
    "Tracker",
    "Trajectory",
    "Truth",
    "TruthModel",
    "aggregate",
    "aircraft_file",
    "apparent_rows",
    "as_controller",
    "attitude_cost",
    "attitude_line_of_sight",
    "baselines",
    "check_decision_period",
    "compute_metrics",
    "default_autopilot",
    "default_commands_deg",
    "drive_route",
    "flight_scenario",
    "flown_trim",
    "fly",
    "fly_commands",
    "generate_road_network",
    "kinematics",
    "metrics",
    "packaged_aircraft",
    "read_track_csv",
    "roll_share_key",
    "run_streams",
    "shipped_aircraft",
    "simulate",
    "simulate_batch",
    "standoff_sweep",
    "targets",
    "track_metrics",
    "wind_vector",
    "wind_zeta",
    "world_config",
    "write_track_csv",
    "zoh_states",
]
