"""Holds from a track (the module docstring of :mod:`uavtrack.identify`, "Holds from a
track"): a track read and checked (:class:`~uavtrack.exceptions.TrackFileError` names the file,
the line and the reason), resampled onto a uniform grid when its times are not, and cut into
consecutive holds of T seconds with their start and end speeds, heading change and
displacement (:class:`Holds`, :func:`track_holds`)."""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uavtrack._utils.fields import check_arg, number
from uavtrack._utils.format import fmt_g
from uavtrack.exceptions import TrackFileError
from uavtrack.identify.smooth import Smoothed, accel_density, smooth
from uavtrack.sim.trajectory import STOPPED_SPEED, Track, read_track_csv

__all__ = ["GAP_FACTOR", "Holds", "track_holds"]

Array = NDArray[np.float64]

GAP_FACTOR = 2.5
"""A sample interval longer than this many times the track's median interval is a gap."""

_PERIOD = number(gt=0, unit="s")
_STOPPED = number(gt=0, unit="m/s")
_NOISE = number(ge=0, unit="m")


@dataclass(frozen=True, eq=False, repr=False)
class Holds:
    """The holds of T = ``period`` seconds cut from the tracks, one entry per hold: the track's
    number ``track`` (in the order given) and the hold's number ``index`` in it, its start time
    ``t0`` (s), the start and end speeds ``v0``, ``v1`` (m/s, as estimated; not clipped to v̄),
    the heading change ``dpsi`` = ωT (rad), the displacement ``dx`` along and ``dy`` to the left
    of the start heading (m), and whether it was ``heldout`` of the fit."""

    period: float
    track: NDArray[np.int64]
    index: NDArray[np.int64]
    t0: Array
    v0: Array
    v1: Array
    dpsi: Array
    dx: Array
    dy: Array
    heldout: NDArray[np.bool_]

    def __repr__(self) -> str:
        return f"Holds(n={self.n}, period={self.period:g} s, heldout={int(self.heldout.sum())})"

    @property
    def n(self) -> int:
        """The number of holds."""
        return int(self.t0.size)

    @property
    def accel(self) -> Array:
        """(v1 − v0)/T, m/s² (the model's a where the speed does not saturate)."""
        return (self.v1 - self.v0) / self.period

    @property
    def turn_rate(self) -> Array:
        """Δψ/T, rad/s (the model's ω)."""
        return self.dpsi / self.period

    def select(self, mask: NDArray[np.bool_]) -> Holds:
        """The holds where ``mask`` is true."""
        return Holds(
            self.period,
            self.track[mask],
            self.index[mask],
            self.t0[mask],
            self.v0[mask],
            self.v1[mask],
            self.dpsi[mask],
            self.dx[mask],
            self.dy[mask],
            self.heldout[mask],
        )


def _data_lines(path: Path) -> NDArray[np.int64]:
    """The line number of each data row of a track CSV (as read_track_csv counts them)."""
    with path.open(newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        next(reader, None)
        lines = [reader.line_num for rec in reader if rec and any(c.strip() for c in rec)]
    return np.asarray(lines, dtype=np.int64)


class _Where:
    """Names a sample of a track in messages: the file's line, or the sample's index."""

    def __init__(self, name: str, t: Array, lines: NDArray[np.int64] | None) -> None:
        self.name, self.t, self.lines = name, t, lines

    def __call__(self, i: int) -> str:
        if self.lines is not None and 0 <= i < self.lines.size:
            return f"{self.name}: line {int(self.lines[i])}"
        return f"{self.name}: sample {i} (t = {fmt_g(float(self.t[i]))} s)"

    def span(self) -> str:
        if self.lines is not None and self.lines.size:
            return f"{self.name}: lines {int(self.lines[0])}-{int(self.lines[-1])}"
        return f"{self.name}: samples 0-{self.t.size - 1}"


def _load(item: Any) -> tuple[Track, NDArray[np.int64] | None]:
    if isinstance(item, Track):
        return item, None
    if isinstance(item, str | os.PathLike):
        path = Path(item)
        track = read_track_csv(path)
        return track, _data_lines(path)
    raise ValueError(
        f"tracks: {type(item).__name__}; expected paths of track CSVs or uavtrack.sim.Track objects"
    )


def _uniform(
    track: Track, lines: NDArray[np.int64] | None, period: float
) -> tuple[Array, Array, Array, float, int, _Where]:
    """The track's samples on a uniform grid, its interval dt and the samples per hold."""
    t, x, y = (np.asarray(a, dtype=np.float64) for a in (track.t, track.x, track.y))
    where = _Where(track.source, t, lines)
    for name, a in (("t", t), ("x", x), ("y", y)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            i = int(bad[0])
            raise TrackFileError(f"{where(i)}: {name} = {float(a[i])!r}; expected finite values")
    if t.size < 2:
        raise TrackFileError(f"{track.source}: {t.size} sample(s); a track needs at least 2")
    dts = np.diff(t)
    bad = np.flatnonzero(dts <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise TrackFileError(
            f"{where(i)}: t = {fmt_g(t[i])} s is not after the previous time "
            f"{fmt_g(t[i - 1])} s; expected strictly increasing times"
        )
    dt = float(np.median(dts))
    gaps = np.flatnonzero(dts > GAP_FACTOR * dt)
    if gaps.size:
        i = int(gaps[0]) + 1
        raise TrackFileError(
            f"{where(i)}: a gap: t = {fmt_g(t[i])} s comes {fmt_g(dts[i - 1], 4)} s after the "
            f"previous sample, {fmt_g(dts[i - 1] / dt, 3)}× the median interval "
            f"{fmt_g(dt, 6)} s (at most {GAP_FACTOR:g}× is accepted); split the track at the "
            "gap"
        )
    steps = period / dt
    m = round(steps)
    irregular = bool(np.max(np.abs(dts - dt)) > 1e-6 * dt)
    if m < 1 or steps < 1 - 1e-6:
        raise TrackFileError(
            f"{track.source}: the period T = {fmt_g(period)} s is shorter than the track's "
            f"sample interval dt = {fmt_g(dt, 6)} s; choose a period that is a whole multiple "
            f"of dt ({_multiples(dt)})"
        )
    if abs(steps - m) > 1e-6 * steps and not irregular:
        raise TrackFileError(
            f"{track.source}: the period T = {fmt_g(period)} s is not a whole multiple of the "
            f"track's sample interval dt = {fmt_g(dt, 6)} s (T/dt = {fmt_g(steps, 6)}); "
            f"choose a period that is ({_multiples(dt, steps)})"
        )
    if irregular:  # resample onto a uniform grid of T/m, m = T/(median interval) rounded
        dt = period / m
        n = math.floor((t[-1] - t[0]) / dt + 1e-9) + 1
        tu = t[0] + np.arange(n) * dt
        x, y, t = np.interp(tu, t, x), np.interp(tu, t, y), tu
    return t, x, y, dt, m, where


def _multiples(dt: float, near: float | None = None) -> str:
    """Whole multiples of ``dt`` to suggest: the two around ``near`` (T/dt), or the first two."""
    k = 1 if near is None else max(1, math.floor(near))
    return f"e.g. T = {fmt_g(k * dt, 6)} s or {fmt_g((k + 1) * dt, 6)} s"


@dataclass(frozen=True, eq=False)
class _Uniform:
    """A track checked and on its uniform grid: times ``t`` (s), positions ``x``, ``y`` (m),
    the interval ``dt`` (s), ``m`` samples per hold of T, and how messages name its samples."""

    t: Array
    x: Array
    y: Array
    dt: float
    m: int
    where: _Where
    source: str


def _prepare(track: Track, lines: NDArray[np.int64] | None, period: float) -> _Uniform:
    t, x, y, dt, m, where = _uniform(track, lines, period)
    return _Uniform(t, x, y, dt, m, where, track.source)


def track_holds(
    track: Track | str | os.PathLike[str],
    period: float = 2.0,
    *,
    stopped: float = STOPPED_SPEED,
    position_noise: float | None = None,
) -> Holds:
    """The holds of T = ``period`` seconds of one track (a :class:`Track` or the path of a
    track CSV), consecutive from its first sample, with the per-hold quantities of the module's
    docstring (none held out): from the chords of the samples (``position_noise`` None, T at
    least two sample intervals), or from the RTS smoother's states (:mod:`.smooth`) with white
    position noise of ``position_noise`` m (0: exact positions; the smoother then interpolates).
    :class:`~uavtrack.exceptions.TrackFileError` names the file, the line and the reason for a
    track that cannot be used."""
    period = check_arg("period", period, _PERIOD)
    stopped = check_arg("stopped", stopped, _STOPPED)
    tr, lines = _load(track)
    u = _prepare(tr, lines, period)
    if position_noise is None:
        return _chord_holds(u, period, stopped, 0)
    sigma = check_arg("position_noise", position_noise, _NOISE)
    q = accel_density([u.x, u.y], u.dt, sigma)
    return _smoothed_holds(u, period, stopped, 0, sigma_n=sigma, q=q)


def _check_length(u: _Uniform, period: float) -> int:
    n_holds = (u.t.size - 1) // u.m
    if n_holds < 2:
        t = u.t
        raise TrackFileError(
            f"{u.where(t.size - 1)}: the track ends at t = {fmt_g(t[-1])} s after "
            f"{fmt_g(t[-1] - t[0])} s: {n_holds} hold(s) of T = {fmt_g(period)} s; at least "
            f"two holds ({fmt_g(2 * period)} s) are needed"
        )
    return n_holds


def _never_moves(u: _Uniform, stopped: float, how: str) -> TrackFileError:
    return TrackFileError(
        f"{u.where.span()}: the target never moves (every {how}speed below "
        f"{fmt_g(stopped)} m/s); nothing to fit"
    )


def _held_headings(vx: Array, vy: Array, moving: NDArray[np.bool_]) -> Array:
    """Unwrapped headings of the velocities, held from the last moving one (the first moving
    one before it) where not ``moving``."""
    idx = np.where(moving, np.arange(vx.size), -1)
    idx = np.maximum.accumulate(idx)
    idx[idx < 0] = int(np.flatnonzero(moving)[0])
    return np.unwrap(np.arctan2(vy, vx)[idx])


def _make_holds(
    period: float,
    number_: int,
    t0: Array,
    v0: Array,
    v1: Array,
    psi0: Array,
    psi1: Array,
    ex: Array,
    ey: Array,
) -> Holds:
    c, sn = np.cos(psi0), np.sin(psi0)
    n_holds = t0.size
    return Holds(
        period,
        np.full(n_holds, number_, dtype=np.int64),
        np.arange(n_holds, dtype=np.int64),
        t0,
        v0,
        v1,
        psi1 - psi0,
        c * ex + sn * ey,
        -sn * ex + c * ey,
        np.zeros(n_holds, dtype=bool),
    )


def _smoothed_holds(
    u: _Uniform,
    period: float,
    stopped: float,
    number_: int,
    *,
    sigma_n: float,
    q: float,
    smoothed: Smoothed | None = None,
) -> Holds:
    """Holds from the RTS smoother's positions and velocities at the holds' first and last
    samples (any m >= 1; ``smoothed``: the smoother's output if already run); a smoothed speed
    below ``stopped`` counts as 0."""
    sm = smooth(u.x, u.y, u.dt, sigma_n=sigma_n, q=q) if smoothed is None else smoothed
    speed = np.hypot(sm.vx, sm.vy)
    moving = speed >= stopped
    if not moving.any():
        raise _never_moves(u, stopped, "smoothed ")
    n_holds = _check_length(u, period)
    heading = _held_headings(sm.vx, sm.vy, moving)
    start = np.arange(n_holds) * u.m
    end = start + u.m
    v = np.where(moving, speed, 0.0)
    return _make_holds(
        period,
        number_,
        u.t[start],
        v[start],
        v[end],
        heading[start],
        heading[end],
        sm.x[end] - sm.x[start],
        sm.y[end] - sm.y[start],
    )


def _chord_holds(u: _Uniform, period: float, stopped: float, number_: int) -> Holds:
    """Holds from the chords between samples (the module docstring, "Holds from a track"):
    exact positions, m >= 2."""
    if u.m < 2:
        raise TrackFileError(
            f"{u.source}: holds of T = {fmt_g(period)} s are one sample interval "
            f"dt = {fmt_g(u.dt, 6)} s long; the chords' extraction needs at least two per hold: "
            "take the smoothed extraction (a position noise) or T = "
            f"{fmt_g(2 * u.dt, 6)} s"
        )
    t, x, y, dt, m = u.t, u.x, u.y, u.dt, u.m
    dxc, dyc = np.diff(x), np.diff(y)
    speed = np.hypot(dxc, dyc) / dt
    moving = speed >= stopped
    if not moving.any():
        raise _never_moves(u, stopped, "")
    n_holds = _check_length(u, period)
    heading = _held_headings(dxc, dyc, moving)
    k = n_holds * m
    s = speed[:k].reshape(n_holds, m)
    h = heading[:k].reshape(n_holds, m)
    mv = moving[:k].reshape(n_holds, m)
    # A chord of an arc is shorter than the arc by sin(α/2)/(α/2), α the heading change over
    # one interval (the hold's mean, from its first and last chords).
    half = 0.5 * (h[:, -1] - h[:, 0]) / (m - 1)
    safe = np.where(np.abs(half) > 1e-8, half, 1.0)
    s = s * np.where(np.abs(half) > 1e-8, safe / np.sin(safe), 1.0)[:, None]
    v0 = np.maximum(1.5 * s[:, 0] - 0.5 * s[:, 1], 0.0)
    v1 = np.maximum(1.5 * s[:, -1] - 0.5 * s[:, -2], 0.0)
    psi0 = np.where(mv[:, 0] & mv[:, 1], 1.5 * h[:, 0] - 0.5 * h[:, 1], h[:, 0])
    psi1 = np.where(mv[:, -1] & mv[:, -2], 1.5 * h[:, -1] - 0.5 * h[:, -2], h[:, -1])
    start = np.arange(n_holds) * m
    ex, ey = x[start + m] - x[start], y[start + m] - y[start]
    return _make_holds(period, number_, t[start], v0, v1, psi0, psi1, ex, ey)
