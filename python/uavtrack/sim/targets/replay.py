"""Replay of a recorded track (:class:`uavtrack.sim.trajectory.Track`, or a CSV file with the
header ``t,x,y``: seconds, metres, strictly increasing t, finite values; other columns are
ignored), heading and speed by finite differences."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uavtrack.sim._checks import check_grid, rng_list
from uavtrack.sim.targets.base import TargetBatch, TargetModel
from uavtrack.sim.trajectory import Track, read_track_csv

if TYPE_CHECKING:
    import os

__all__ = ["ReplayTarget"]

Array = NDArray[np.float64]


class ReplayTarget(TargetModel):
    """Replays a recorded track (a :class:`Track` or the path of a track CSV) from its first
    sample, shifted to t = 0; positions, heading and speed are interpolated linearly onto the
    sampling grid. Every run replays the same track; the runs differ in the UAV's start and
    the truth model's noise. The run must not be longer than the track."""

    name = "replay"

    def __init__(self, track: Track | str | os.PathLike[str]) -> None:
        self.track = track if isinstance(track, Track) else read_track_csv(track)

    def describe(self) -> str:
        return f"replay of {self.track.source} ({self.track.duration:g} s)"

    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        rngs = rng_list(rngs)
        check_grid(n, log_dt)
        tr = self.track
        need = (n - 1) * log_dt
        if need > tr.duration + 1e-9:
            raise ValueError(
                f"{tr.source}: the track covers {tr.duration:g} s; the run needs "
                f"{need:g} s (warm-up included)"
            )
        times = tr.t[0] + np.arange(n) * log_dt
        one = _resample(tr.t, tr.x, tr.y, tr.psi, tr.v, times)
        return TargetBatch(np.repeat(one[None], len(rngs), axis=0))


def _resample(t: Array, x: Array, y: Array, psi: Array, v: Array, times: Array) -> Array:
    # np.interp needs increasing abscissae; a stop repeats a point at two times (fine), and
    # coincident times (zero-length pieces) are nudged apart.
    tt = np.maximum.accumulate(t + np.arange(t.size) * 1e-12)
    return np.column_stack(
        [
            np.interp(times, tt, x),
            np.interp(times, tt, y),
            np.interp(times, tt, psi),
            np.interp(times, tt, v),
        ]
    )
