"""What each table of a configuration holds: the dataclasses of the TOML tables (``[uav]``,
``[uav.roll_response]``, ``[target]``, ``[cost]``, ``[camera]``, ``[grid]`` and its axes
(:class:`Axis`), ``[solver]``), each field's type, range and unit declared once as a
:mod:`uavtrack._utils.fields` spec in its metadata, and the accepted values of the choice
fields. The complete configuration, :class:`~uavtrack.config.Config`, is in :mod:`.schema`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uavtrack import _core
from uavtrack._utils.fields import choice, integer, interval, number, numbers, string

__all__ = [
    "ENGINES",
    "MODELS",
    "ROLL_SOURCES",
    "SAMPLINGS",
    "SENSOR_MODELS",
    "SUCCESSORS",
    "TRACKERS",
    "Axis",
    "CameraConfig",
    "CostConfig",
    "GridConfig",
    "RollResponseConfig",
    "SensorConfig",
    "SolverConfig",
    "TargetConfig",
    "UavConfig",
    "WindConfig",
]

MODELS: tuple[str, ...] = ("stochastic", "game")
"""Accepted values of ``model``."""

SAMPLINGS: tuple[str, ...] = tuple(_core.SAMPLINGS)
"""Accepted values of ``solver.sampling`` (the Rust solver's schemes)."""
SUCCESSORS: tuple[str, ...] = tuple(_core.SUCCESSORS)
"""Accepted values of ``solver.successor``: how V_{k+1} is read at a sampled successor."""

ROLL_SOURCES: tuple[str, ...] = ("generated", "csv")
"""Accepted values of ``uav.roll_response.source``."""

SENSOR_MODELS: tuple[str, ...] = ("truth", "camera")
"""Accepted values of ``sensor.model``: the true target state (the default), or a camera and
a tracker."""
TRACKERS: tuple[str, ...] = ("vectorized", "stonesoup")
"""Accepted values of ``sensor.tracker``: the vectorized filter of :mod:`uavtrack.sim.tracker`,
or the same rules built from Stone Soup's components (needs the ``vision`` extra)."""
ENGINES: tuple[str, ...] = ("python", "rust")
"""Accepted values of ``sensor.engine``: the frame step of the camera and the tracker in numpy
(the default; every published number) or compiled (``uavtrack._core.VisionObserver``, the same
arithmetic, the whole observer state in Rust; not with ``tracker = "stonesoup"``)."""

_REL_TOL = 1e-9
_MAX_DT = 0.02  # s, the finest-step bound of the Section 3.2 reconstruction

_C_FORM = (
    "a strictly increasing, uniformly spaced list of at least 2 roll commands in (-90, 90) deg "
    "that contains 0"
)
_CSV_EXPECTED = (
    "a non-empty path to an existing roll-response CSV file when source = 'csv' (a relative path "
    "is resolved against the config file's folder)"
)
_NU = "a finite number with 0 < window_nu1 < window_nu2 < 1"

_INLINE_TABLES = frozenset({"grid.position", "grid.heading", "grid.speed"})
"""The tables :meth:`Config.to_toml` writes inline: the grid axes."""
_AXIS_PATHS = _INLINE_TABLES
"""The grid axes: an override replaces one whole, it is not merged key by key."""


@dataclass(frozen=True)
class Axis:
    """A uniform grid axis: ``count`` values ``start + k·step`` in ``unit``."""

    name: str
    start: float
    step: float
    count: int
    periodic: bool
    unit: str

    @property
    def stop(self) -> float:
        """The last value, in ``unit``."""
        return self.start + (self.count - 1) * self.step

    def values(self) -> np.ndarray:
        """All grid values, in ``unit``."""
        return self.start + np.arange(self.count, dtype=np.float64) * self.step

    def to_dict(self) -> dict[str, float]:
        """The TOML table form ``{start, stop, step}``."""
        return {"start": self.start, "stop": self.stop, "step": self.step}


@dataclass(frozen=True)
class UavConfig:
    """UAV kinematics (Tables 2 and 5): speeds m/s, gravity m/s², roll rate 1/s, altitude m."""

    airspeed: float = field(metadata=number(gt=0, unit="m/s").meta)
    airspeed_std: float = field(metadata=number(ge=0, unit="m/s").meta)
    gravity: float = field(metadata=number(gt=0, unit="m/s²").meta)
    roll_rate: float = field(metadata=number(gt=0, unit="1/s").meta)
    altitude: float = field(metadata=number(gt=0, unit="m").meta)
    roll_commands_deg: tuple[float, ...] = field(metadata=numbers(expected=_C_FORM).meta)
    roll_step_deg: float = field(metadata=number(gt=0, unit="deg").meta)

    @property
    def roll_commands(self) -> np.ndarray:
        """The roll command set C, rad."""
        return np.radians(np.asarray(self.roll_commands_deg, dtype=np.float64))

    @property
    def roll_step(self) -> float:
        """The roll step Δ, rad."""
        return math.radians(self.roll_step_deg)


@dataclass(frozen=True)
class RollResponseConfig:
    """Roll-response library of the stochastic UAV (Section 3.2 reconstruction); times in s."""

    source: str = field(metadata=choice(ROLL_SOURCES).meta)
    csv_path: str = field(metadata=string(note=f"({_CSV_EXPECTED})").meta)
    library_size: int = field(metadata=integer(ge=1).meta)
    natural_frequency: tuple[float, float] = field(metadata=interval(gt=0, unit="rad/s").meta)
    damping: tuple[float, float] = field(metadata=interval(gt=0).meta)
    dead_time: tuple[float, float] = field(
        metadata=interval(ge=0, note="< solver.period", unit="s").meta
    )
    noise_std_deg: float = field(metadata=number(ge=0, unit="deg").meta)
    noise_tau: float = field(metadata=number(gt=0, unit="s").meta)
    dt: float = field(
        metadata=number(
            gt=0, le=_MAX_DT, chain=True, unit="s", note="and solver.period/dt an integer"
        ).meta
    )

    @property
    def noise_std(self) -> float:
        """Roll noise standard deviation, rad."""
        return math.radians(self.noise_std_deg)

    @property
    def csv_file(self) -> Path | None:
        """The measured roll-response CSV (absolute) when ``source = "csv"``, else None."""
        return Path(self.csv_path) if self.source == "csv" else None


@dataclass(frozen=True)
class TargetConfig:
    """Target motion (Tables 2 and 4): m/s, m/s², deg/s (game) and rad/s (stochastic), m."""

    max_speed: float = field(metadata=number(gt=0, unit="m/s").meta)
    max_accel: float = field(metadata=number(gt=0, unit="m/s²").meta)
    max_turn_rate_deg: float = field(metadata=number(gt=0, unit="deg/s").meta)
    accel_std: float = field(metadata=number(ge=0, unit="m/s²").meta)
    turn_rate_peak_std: float = field(metadata=number(ge=0, unit="rad/s").meta)
    turn_rate_final_std: float = field(
        metadata=number(ge=0, le="turn_rate_peak_std", unit="rad/s").meta
    )
    window_nu1: float = field(metadata=number(gt=0, lt=1, expected=_NU).meta)
    window_nu2: float = field(
        metadata=number(gt="window_nu1", lt=1, expected=_NU + ", i.e. in ({window_nu1}, 1)").meta
    )
    min_turn_radius: float = field(metadata=number(gt=0, unit="m").meta)

    @property
    def max_turn_rate(self) -> float:
        """The game target's maximum turn rate ω̄, rad/s."""
        return math.radians(self.max_turn_rate_deg)


@dataclass(frozen=True)
class CostConfig:
    """Cost weights and references of eqs (11)–(12), Table 1; angles in deg."""

    azimuth_lo_deg: float = field(metadata=number(ge=-180, le=180, unit="deg").meta)
    azimuth_hi_deg: float = field(metadata=number(ge="azimuth_lo_deg", le=180, unit="deg").meta)
    lambda1: float = field(metadata=number(ge=0).meta)
    lambda2: float = field(metadata=number(ge=0).meta)
    lambda3: float = field(metadata=number(ge=0).meta)
    elevation_ref_deg: float = field(metadata=number(ge=0, le=90, unit="deg").meta)

    @property
    def azimuth_lo(self) -> float:
        """Lower end ϑ̲ of the zero-cost azimuth band, rad."""
        return math.radians(self.azimuth_lo_deg)

    @property
    def azimuth_hi(self) -> float:
        """Upper end ϑ̄ of the zero-cost azimuth band, rad."""
        return math.radians(self.azimuth_hi_deg)

    @property
    def elevation_ref(self) -> float:
        """Reference elevation of g2, rad."""
        return math.radians(self.elevation_ref_deg)


@dataclass(frozen=True)
class CameraConfig:
    """Gimbal pan limits and azimuth field of regard (Section 4.1), deg."""

    pan_limits_deg: tuple[float, float] = field(
        metadata=interval(ge=-180, le=180, strict=True, unit="deg").meta
    )
    field_of_regard_deg: tuple[float, float] = field(
        metadata=interval(
            ge=-180,
            le=180,
            strict=True,
            expected="[lo, hi] with -180 <= lo < hi <= 180 (deg) that contains the pan limits "
            "{pan_limits_deg}",
        ).meta
    )

    @property
    def pan_limits(self) -> tuple[float, float]:
        """Pan limits (θ_ℓ, θ_u), rad."""
        return (math.radians(self.pan_limits_deg[0]), math.radians(self.pan_limits_deg[1]))

    @property
    def field_of_regard(self) -> tuple[float, float]:
        """Azimuth field of regard (ϑ_ℓ, ϑ_u), rad."""
        lo, hi = self.field_of_regard_deg
        return (math.radians(lo), math.radians(hi))


@dataclass(frozen=True)
class GridConfig:
    """State-grid axes X (m), Ψ (deg, periodic) and W (m/s); the roll axis is C."""

    position: Axis
    heading: Axis
    speed: Axis


@dataclass(frozen=True)
class SolverConfig:
    """Dynamic programming: horizon K (steps), hold period T (s), samples N_p per pair and how
    they are drawn (``sampling``, one of :data:`SAMPLINGS`; stochastic model only: plain Monte
    Carlo ``"mc"``, Latin hypercube ``"lhs"``, scrambled Sobol' points ``"sobol"`` or a shifted
    rank-1 lattice ``"lattice"``), and how V_{k+1} is read at a sampled successor
    (``successor``, one of :data:`SUCCESSORS`; stochastic model only: the nearest grid point of
    eq. 19, ``"nearest"``, its bilinear interpolation in (ζ1, ζ2), ``"multilinear"``, or its
    trilinear interpolation in (ζ1, ζ2) and the periodic heading ζ3, ``"trilinear"``)."""

    horizon: int = field(metadata=integer(ge=1).meta)
    period: float = field(metadata=number(gt=0, unit="s").meta)
    samples: int = field(metadata=integer(ge=1).meta)
    sampling: str = field(default="mc", metadata=choice(SAMPLINGS).meta)
    successor: str = field(default="nearest", metadata=choice(SUCCESSORS).meta)


@dataclass(frozen=True)
class WindConfig:
    """A steady wind in the planning model (issue 27; stochastic model only): its speed W
    (``speed``, m/s; 0, the default, is the paper's windless problem) and the points of the
    periodic wind-direction axis ζ6 (``directions``: ζ6 = ψ_w − ψ_g, the direction the wind
    blows to relative to the target's heading, from 0 in steps of 360/directions deg; at W = 0
    the axis has one point, whatever ``directions`` says, so the windless grid is the paper's).
    ``speeds`` (m/s, strictly increasing) makes the config a policy library: ``uavtrack solve``
    solves one policy per speed. The table is optional; while it holds its defaults it is left
    out of :meth:`Config.to_dict` (and so of the digest)."""

    speed: float = field(default=0.0, metadata=number(ge=0, unit="m/s").meta)
    directions: int = field(default=12, metadata=integer(ge=4, le=360).meta)
    speeds: tuple[float, ...] = field(default=(), metadata=numbers(ge=0, unit="m/s").meta)

    @property
    def n_directions(self) -> int:
        """Points of the ζ6 axis: ``directions`` in wind, 1 at W = 0."""
        return self.directions if self.speed > 0 else 1

    @property
    def is_library(self) -> bool:
        """Whether the config names a library of wind speeds (``speeds``)."""
        return len(self.speeds) > 0


@dataclass(frozen=True)
class SensorConfig:
    """What the controller sees of the target (issue 22): ``model = "truth"`` (the default,
    perfect knowledge) or ``"camera"``, a camera on the pan-tilt gimbal whose detections feed a
    tracker. Every field has a default (the table may set only ``model``); docs/vision.md gives
    the source of each. Units: px, deg, deg/s, Hz, m, s, m²/s³; rates per frame."""

    model: str = field(default="truth", metadata=choice(SENSOR_MODELS).meta)
    # The camera and its gimbal.
    resolution_px: tuple[float, ...] = field(
        default=(640.0, 480.0), metadata=numbers(length=2, ge=16, unit="px").meta
    )
    fov_deg: tuple[float, ...] = field(
        default=(34.0, 26.0), metadata=numbers(length=2, gt=0, lt=170, unit="deg").meta
    )
    frame_rate_hz: float = field(default=10.0, metadata=number(gt=0, unit="Hz").meta)
    tilt_limits_deg: tuple[float, float] = field(
        default=(0.0, 90.0), metadata=interval(ge=-90, le=90, strict=True, unit="deg").meta
    )
    slew_rate_deg_s: tuple[float, ...] = field(
        default=(90.0, 90.0), metadata=numbers(length=2, gt=0, unit="deg/s").meta
    )
    # Detection.
    target_size_m: tuple[float, ...] = field(
        default=(4.5, 1.8), metadata=numbers(length=2, gt=0, unit="m").meta
    )
    pd_max: float = field(default=0.95, metadata=number(gt=0, le=1).meta)
    pd_half_px: float = field(default=6.0, metadata=number(gt=0, unit="px").meta)
    pd_width_px: float = field(default=1.5, metadata=number(gt=0, unit="px").meta)
    false_alarm_rate: float = field(
        default=0.02, metadata=number(ge=0, le=2, unit="per frame").meta
    )
    latency_s: float = field(default=0.2, metadata=number(ge=0, le=5, unit="s").meta)
    # Measurement errors (standard deviations; first-order Gauss-Markov with error_tau_s).
    pixel_noise_px: float = field(default=1.0, metadata=number(ge=0, unit="px").meta)
    attitude_noise_deg: float = field(default=0.5, metadata=number(ge=0, le=10, unit="deg").meta)
    gimbal_noise_deg: float = field(default=0.2, metadata=number(ge=0, le=10, unit="deg").meta)
    position_noise_m: tuple[float, ...] = field(
        default=(1.5, 3.0),
        metadata=numbers(length=2, ge=0, unit="m", note="(horizontal per axis, height)").meta,
    )
    error_tau_s: float = field(default=0.0, metadata=number(ge=0, unit="s").meta)
    # The tracker.
    tracker: str = field(default="vectorized", metadata=choice(TRACKERS).meta)
    engine: str = field(default="python", metadata=choice(ENGINES).meta)
    accel_psd: float = field(default=10.0, metadata=number(gt=0, unit="m²/s³").meta)
    gate_probability: float = field(default=0.999, metadata=number(gt=0, lt=1).meta)
    confirm_hits: int = field(default=3, metadata=integer(ge=1, unit="frames").meta)
    confirm_window: int = field(default=5, metadata=integer(ge="confirm_hits", unit="frames").meta)
    coast_s: float = field(default=5.0, metadata=number(gt=0, unit="s").meta)
    max_position_sd_m: float = field(default=25.0, metadata=number(gt=0, unit="m").meta)
    init_speed_sd: float = field(default=8.0, metadata=number(gt=0, unit="m/s").meta)
    cue_sd_m: float = field(default=10.0, metadata=number(gt=0, unit="m").meta)
    cue_speed_sd: float = field(default=2.0, metadata=number(gt=0, unit="m/s").meta)
    search_speed: float = field(default=5.0, metadata=number(ge=0, unit="m/s").meta)
    search_radius_m: float = field(default=150.0, metadata=number(ge=0, unit="m").meta)
    search_period_s: float = field(default=6.0, metadata=number(gt=0, unit="s").meta)

    @property
    def camera(self) -> bool:
        """Whether the controller flies on a camera and a tracker (``model = "camera"``)."""
        return self.model == "camera"

    @property
    def frame_period(self) -> float:
        """Seconds between frames, 1/``frame_rate_hz``."""
        return 1.0 / self.frame_rate_hz

    @property
    def latency_frames(self) -> int:
        """The latency in frames (a whole number: the config checks it)."""
        return round(self.latency_s * self.frame_rate_hz)
