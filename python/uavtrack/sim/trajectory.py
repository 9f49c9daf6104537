"""Recorded runs and tracks, and their CSV files.

- :class:`Trajectory`: one simulated run sampled every ``log_dt``, its statistics
  (:meth:`Trajectory.metrics`) and its run CSV (:meth:`Trajectory.to_csv`, the columns of
  :data:`RUN_CSV_COLUMNS`).
- :class:`Track`: a recorded target track (t, x, y, with heading and speed by finite
  differences), read from and written to a CSV file with the header ``t,x,y``
  (:func:`read_track_csv`, :func:`write_track_csv`; errors are
  :class:`~uavtrack.exceptions.TrackFileError`).

Files are written atomically (:func:`uavtrack._utils.io.write_atomic`).
"""

from __future__ import annotations

import csv
import math
from dataclasses import KW_ONLY, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import model
from uavtrack._utils.angles import wrap_angle
from uavtrack._utils.io import write_atomic
from uavtrack.exceptions import TrackFileError
from uavtrack.sim.metrics import Metrics, compute_metrics, default_commands_deg, track_metrics

if TYPE_CHECKING:
    import os

__all__ = [
    "ATTITUDE_CSV_COLUMNS",
    "RUN_CSV_COLUMNS",
    "STOPPED_SPEED",
    "TRACK_CSV_COLUMNS",
    "Track",
    "TrackFileError",
    "Trajectory",
    "read_track_csv",
    "write_track_csv",
]

Array = NDArray[np.float64]

# ------------------------------------------------------------------------------------------------
# Simulated runs

RUN_CSV_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t", "s"),
    ("uav_x", "m"),
    ("uav_y", "m"),
    ("uav_psi", "rad, air heading, wrapped to [-pi, pi)"),
    ("uav_phi", "rad, actual roll"),
    ("uav_roll_rate", "rad/s"),
    ("target_x", "m"),
    ("target_y", "m"),
    ("target_psi", "rad, wrapped"),
    ("target_v", "m/s"),
    ("azimuth_deg", "deg"),
    ("elevation_deg", "deg"),
    ("rho", "m"),
    ("g", "cost, eq. 11"),
    ("roll_command_deg", "deg, the command held"),
    ("pan_deg", "deg"),
    ("tilt_deg", "deg"),
    ("in_for", "0/1"),
    ("in_fov", "0/1"),
    ("airspeed", "m/s"),
    ("wind_x", "m/s"),
    ("wind_y", "m/s"),
)
"""Columns of a run CSV (:meth:`Trajectory.to_csv`) and their units."""

ATTITUDE_CSV_COLUMNS: tuple[tuple[str, str], ...] = (
    ("pitch_deg", "deg, body pitch"),
    ("sideslip_deg", "deg"),
    ("altitude", "m, height above the target"),
)
"""Columns a run CSV adds after :data:`RUN_CSV_COLUMNS` when the run recorded the attitude
(the JSBSim truth model: :class:`uavtrack.sim.jsbsim.JSBSimTruth`)."""

TRACK_CSV_COLUMNS: tuple[tuple[str, str], ...] = (
    ("est_x", "m, the target position the controller saw"),
    ("est_y", "m"),
    ("est_psi", "rad, wrapped"),
    ("est_v", "m/s"),
    ("est_sd", "m, position sd of the confirmed track (nan without one)"),
    ("geo_error", "m, |estimate - truth| (nan without a confirmed track)"),
    ("nees", "position NEES (nan without a confirmed track)"),
    ("track_status", "0 none, 1 tentative, 2 confirmed"),
    ("detections", "detections of the target in the image taken then"),
    ("false_detections", "false detections in that image"),
)
"""Columns a run CSV adds last when the run flew on a camera (issue 22:
:mod:`uavtrack.sim.vision`); ``pan_deg``, ``tilt_deg`` and ``in_fov`` are then the camera's."""


@dataclass(frozen=True, eq=False, repr=False)
class Trajectory:
    """One simulated run sampled every ``log_dt``: times ``t`` (n,); ``uav`` (n, 4) = (x, y,
    ψ_a unwrapped, φ actual); ``roll_rate``; ``target`` (n, 4) true; ``roll_command`` (rad, the
    command held); ``airspeed``; ``wind`` (n, 2) with gusts; line of sight ``azimuth`` ϑ,
    ``elevation`` φ_el (rad), ``rho`` (m), cost ``g``; gimbal ``pan``, ``tilt`` (rad),
    ``in_for``, ``in_fov``; and, keyword-only, what flew it: ``controller`` and ``target_name``
    (names), ``seed``, ``run``, the ``warmup`` (s), the roll set ``commands_deg`` (C, deg;
    default: the default preset's, :func:`uavtrack.sim.metrics.default_commands_deg`) and the
    controller's ``decision_period`` (s: a policy's replan period, by default its hold T; a
    baseline's own period; 0 when unknown): the controller decided at t = 0,
    ``decision_period``, 2·``decision_period``, … (:meth:`decision_times`). Runs of the
    JSBSim truth model also record the body ``pitch`` and ``sideslip`` (rad) and the
    ``altitude`` (m above the target); None for the kinematic model. Runs flown on a camera
    (:mod:`uavtrack.sim.vision`) record what the controller saw, ``estimate`` (n, 4), the
    confirmed track's position sd ``estimate_sd`` (m) and ``nees`` (NaN without one), the
    ``track_status`` (0 none, 1 tentative, 2 confirmed), and the ``detections`` and
    ``false_detections`` of each image; their ``pan``, ``tilt`` and ``in_fov`` are the
    camera's (it points at the estimate); None otherwise."""

    t: Array
    uav: Array
    roll_rate: Array
    target: Array
    roll_command: Array
    airspeed: Array
    wind: Array
    azimuth: Array
    elevation: Array
    rho: Array
    g: Array
    pan: Array
    tilt: Array
    in_for: NDArray[np.bool_]
    in_fov: NDArray[np.bool_]
    _: KW_ONLY
    controller: str = ""
    target_name: str = ""
    seed: int = 0
    run: int = 0
    warmup: float = 0.0
    commands_deg: tuple[float, ...] = field(default_factory=default_commands_deg)
    decision_period: float = 0.0
    pitch: Array | None = None
    sideslip: Array | None = None
    altitude: Array | None = None
    estimate: Array | None = None
    estimate_sd: Array | None = None
    nees: Array | None = None
    track_status: NDArray[np.int64] | None = None
    detections: NDArray[np.int64] | None = None
    false_detections: NDArray[np.int64] | None = None

    @property
    def tracked(self) -> bool:
        """Whether the run flew on a camera and a tracker (the estimate is recorded)."""
        return self.estimate is not None

    @property
    def csv_columns(self) -> tuple[tuple[str, str], ...]:
        """The run CSV's columns and units: :data:`RUN_CSV_COLUMNS`, plus
        :data:`ATTITUDE_CSV_COLUMNS` when the attitude was recorded and
        :data:`TRACK_CSV_COLUMNS` when the run flew on a camera."""
        return (
            RUN_CSV_COLUMNS
            + (ATTITUDE_CSV_COLUMNS if self.pitch is not None else ())
            + (TRACK_CSV_COLUMNS if self.tracked else ())
        )

    def geo_error(self) -> Array:
        """|estimate − truth| (n,), m, at the samples with a confirmed track (NaN elsewhere;
        all NaN for a run without a camera)."""
        if self.estimate is None or self.track_status is None:
            return np.full(self.t.size, np.nan)
        e = np.hypot(*(self.estimate[:, :2] - self.target[:, :2]).T)
        return np.where(self.track_status == 2, e, np.nan)

    def decision_times(self) -> Array:
        """The times (s) at which the controller decided: every ``decision_period`` from 0
        while the run lasts (a decision at the last sample would act on nothing and is not
        made). Empty when the period is unknown (0)."""
        if self.decision_period <= 0 or self.t.size < 2:
            return np.zeros(0)
        dt = float(self.t[1] - self.t[0])
        every = max(1, round(self.decision_period / dt))
        return self.t[: self.t.size - 1 : every].copy()

    def __repr__(self) -> str:
        n = self.t.size
        span = f"{self.t[0]:g}…{self.t[-1]:g} s" if n else "empty"
        return (
            f"Trajectory(n={n}, t={span}, controller={self.controller!r}, "
            f"target={self.target_name!r})"
        )

    def metrics(self, *, window: tuple[float, float] | None = None) -> Metrics:
        """The statistics (:func:`uavtrack.sim.metrics.compute_metrics`) over ``window``
        (default: from the end of the warm-up to the end of the run)."""
        if window is None:
            window = (self.warmup, float(self.t[-1]))
        m = compute_metrics(
            self.t,
            self.azimuth,
            self.rho,
            self.g,
            self.in_for,
            self.in_fov,
            self.roll_command,
            window=window,
            commands_deg=self.commands_deg,
        )
        if not self.tracked:
            return m
        assert self.estimate is not None and self.track_status is not None
        track = track_metrics(
            self.t,
            self.estimate,
            self.target,
            self.track_status,
            self.nees if self.nees is not None else np.full(self.t.size, np.nan),
            self.detections if self.detections is not None else np.zeros(self.t.size, int),
            self.false_detections
            if self.false_detections is not None
            else np.zeros(self.t.size, int),
            window=window,
        )
        return replace(m, **track)

    def columns(self) -> dict[str, Array]:
        """The run CSV's columns (:attr:`csv_columns`)."""
        return (
            {
                "t": self.t,
                "uav_x": self.uav[:, 0],
                "uav_y": self.uav[:, 1],
                "uav_psi": wrap_angle(self.uav[:, 2]),
                "uav_phi": self.uav[:, 3],
                "uav_roll_rate": self.roll_rate,
                "target_x": self.target[:, 0],
                "target_y": self.target[:, 1],
                "target_psi": wrap_angle(self.target[:, 2]),
                "target_v": self.target[:, 3],
                "azimuth_deg": np.degrees(self.azimuth),
                "elevation_deg": np.degrees(self.elevation),
                "rho": self.rho,
                "g": self.g,
                "roll_command_deg": np.degrees(self.roll_command),
                "pan_deg": np.degrees(self.pan),
                "tilt_deg": np.degrees(self.tilt),
                "in_for": self.in_for.astype(np.float64),
                "in_fov": self.in_fov.astype(np.float64),
                "airspeed": self.airspeed,
                "wind_x": self.wind[:, 0],
                "wind_y": self.wind[:, 1],
            }
            | (
                {}
                if self.pitch is None or self.sideslip is None or self.altitude is None
                else {
                    "pitch_deg": np.degrees(self.pitch),
                    "sideslip_deg": np.degrees(self.sideslip),
                    "altitude": self.altitude,
                }
            )
            | (self._track_columns() if self.tracked else {})
        )

    def _track_columns(self) -> dict[str, Array]:
        assert self.estimate is not None
        n = self.t.size
        zeros = np.zeros(n)
        return {
            "est_x": self.estimate[:, 0],
            "est_y": self.estimate[:, 1],
            "est_psi": wrap_angle(self.estimate[:, 2]),
            "est_v": self.estimate[:, 3],
            "est_sd": self.estimate_sd if self.estimate_sd is not None else zeros + np.nan,
            "geo_error": self.geo_error(),
            "nees": self.nees if self.nees is not None else zeros + np.nan,
            "track_status": (self.track_status if self.track_status is not None else zeros).astype(
                np.float64
            ),
            "detections": (self.detections if self.detections is not None else zeros).astype(
                np.float64
            ),
            "false_detections": (
                self.false_detections if self.false_detections is not None else zeros
            ).astype(np.float64),
        }

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Writes the run as CSV (header :attr:`csv_columns`), atomically."""
        cols = self.columns()
        names = [c for c, _ in self.csv_columns]
        data = np.column_stack([cols[c] for c in names])
        ints = {"in_for", "in_fov", "track_status", "detections", "false_detections"}
        fmts = ["%d" if c in ints else "%.10g" for c in names]
        lines = [",".join(names)]
        fmt = ",".join(fmts)
        lines += [fmt % tuple(row) for row in data]
        return write_atomic(path, "\n".join(lines) + "\n")


# ------------------------------------------------------------------------------------------------
# Recorded target tracks

STOPPED_SPEED = 0.1
"""m/s: below this the heading of a replayed track is held at its last value."""


@dataclass(frozen=True, eq=False, repr=False)
class Track:
    """A recorded target track: times ``t`` (s, strictly increasing), positions ``x``, ``y``
    (m), and the heading ``psi`` (rad, unwrapped) and speed ``v`` (m/s) derived from them by
    finite differences (second-order, ``numpy.gradient``; the heading is held while the
    speed is below :data:`STOPPED_SPEED`)."""

    t: Array
    x: Array
    y: Array
    psi: Array
    v: Array
    source: str = "<array>"

    @property
    def duration(self) -> float:
        """Seconds covered by the track."""
        return float(self.t[-1] - self.t[0])

    def __repr__(self) -> str:
        return f"Track(n={self.t.size}, t={self.t[0]:g}…{self.t[-1]:g} s, source={self.source!r})"

    @classmethod
    def from_positions(
        cls, t: ArrayLike, x: ArrayLike, y: ArrayLike, *, source: str = "<array>"
    ) -> Track:
        """A track from times and positions (validated like the CSV reader)."""
        tt = model.as_vector(t, "t")
        xx = model.as_vector(x, "x", tt.shape[0])
        yy = model.as_vector(y, "y", tt.shape[0])
        if tt.size < 2:
            raise ValueError(f"{source}: {tt.size} sample(s); a track needs at least 2")
        bad = np.flatnonzero(np.diff(tt) <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise ValueError(
                f"{source}: t[{k}] = {tt[k]:g} is not after t[{k - 1}] = "
                f"{tt[k - 1]:g}; expected strictly increasing times"
            )
        vx, vy = np.gradient(xx, tt), np.gradient(yy, tt)
        v = np.hypot(vx, vy)
        moving = v >= STOPPED_SPEED
        raw = np.arctan2(vy, vx)
        if moving.any():
            idx = np.where(moving, np.arange(tt.size), -1)
            idx = np.maximum.accumulate(idx)
            first = int(np.flatnonzero(moving)[0])
            idx[idx < 0] = first
            psi = np.unwrap(raw[idx])
        else:
            psi = np.zeros(tt.size)
        return cls(tt, xx, yy, psi, v, source)


def read_track_csv(path: str | os.PathLike[str]) -> Track:
    """Reads a target track: a CSV file whose header names the columns ``t`` (s), ``x`` and
    ``y`` (m); other columns are ignored. Times must be strictly increasing and every value
    finite; errors (:class:`TrackFileError`) name the file, the line and the column."""
    p = Path(path)
    try:
        f = p.open(newline="", encoding="utf-8")
    except OSError as e:
        raise TrackFileError(f"{p}: cannot open the track file ({e.strerror or e})") from None
    with f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise TrackFileError(f"{p}: empty file; expected a header line 't,x,y'") from None
        except (csv.Error, UnicodeDecodeError) as e:
            raise TrackFileError(f"{p}: line 1: unreadable CSV ({e})") from None
        names = [h.strip() for h in header]
        missing = [c for c in ("t", "x", "y") if c not in names]
        if missing:
            raise TrackFileError(
                f"{p}: line 1: missing column(s) {', '.join(repr(c) for c in missing)}; the "
                f"header is {','.join(names)!r}, expected 't,x,y' (s, m, m)"
            )
        cols = {c: names.index(c) for c in ("t", "x", "y")}
        rows: dict[str, list[float]] = {"t": [], "x": [], "y": []}
        try:
            for rec in reader:
                line = reader.line_num
                if not rec or all(not c.strip() for c in rec):
                    continue
                for c, k in cols.items():
                    if k >= len(rec):
                        raise TrackFileError(
                            f"{p}: line {line}: column {c!r} is missing "
                            f"({len(rec)} fields, header has {len(names)})"
                        )
                    text = rec[k].strip()
                    try:
                        value = float(text)
                    except ValueError:
                        raise TrackFileError(
                            f"{p}: line {line}, column {c!r}: {text!r} is not a number"
                        ) from None
                    if not math.isfinite(value):
                        raise TrackFileError(
                            f"{p}: line {line}, column {c!r}: {text!r}; expected a finite value"
                        )
                    if c == "t" and rows["t"] and value <= rows["t"][-1]:
                        raise TrackFileError(
                            f"{p}: line {line}, column 't': {value:g} is not after the previous "
                            f"time {rows['t'][-1]:g}; expected strictly increasing times"
                        )
                    rows[c].append(value)
        except (csv.Error, UnicodeDecodeError) as e:
            raise TrackFileError(f"{p}: line {reader.line_num}: unreadable CSV ({e})") from None
    if len(rows["t"]) < 2:
        raise TrackFileError(f"{p}: {len(rows['t'])} data row(s); a track needs at least 2")
    return Track.from_positions(rows["t"], rows["x"], rows["y"], source=str(p))


def write_track_csv(path: str | os.PathLike[str], t: ArrayLike, x: ArrayLike, y: ArrayLike) -> Path:
    """Writes a track CSV (``t,x,y``) that :func:`read_track_csv` reads back; atomic."""
    track = Track.from_positions(t, x, y)
    lines = ["t,x,y"] + [
        f"{a!r},{b!r},{c!r}"
        for a, b, c in zip(track.t.tolist(), track.x.tolist(), track.y.tolist(), strict=True)
    ]
    return write_atomic(path, "\n".join(lines) + "\n")
