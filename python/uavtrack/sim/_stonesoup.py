"""The tracker of :mod:`uavtrack.sim.tracker` built from Stone Soup's components (issue 22).

:class:`StoneSoupTracker` has :class:`~uavtrack.sim.tracker.Tracker`'s interface and rules,
run by run with Stone Soup objects: the transition model
``CombinedLinearGaussianTransitionModel([ConstantVelocity(q)] * 2)``, a ``KalmanPredictor``,
a ``KalmanUpdater`` with each detection's own ``LinearGaussian`` measurement model (its
geolocation covariance), a ``DistanceHypothesiser`` with the ``Mahalanobis`` measure and the
gate as its missed distance, the ``NearestNeighbour`` associator, and the
``UpdateTimeDeleter`` and ``CovarianceBasedDeleter``. Only the M-of-N initiation (and the
cue) is our own code, the same as the vectorized tracker's. It is slow (Python objects per
run and frame), so the closed loop uses it only with ``sensor.tracker = "stonesoup"``, and
``tests/test_vision.py`` checks the vectorized tracker against it.

Stone Soup is the ``vision`` extra (``pip install 'uavtrack[vision]'``); without it,
:func:`require_stonesoup` refuses with that command.
"""

from __future__ import annotations

import datetime as _dt
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uavtrack.config import SensorConfig
from uavtrack.sim.tracker import CONFIRMED, NONE, TENTATIVE, MOfNInitiator

__all__ = ["EPOCH", "StoneSoupTracker", "require_stonesoup"]

Array = NDArray[np.float64]

EPOCH = _dt.datetime(2000, 1, 1)
"""Time 0 of a run as Stone Soup's timestamps (they are datetimes, to the microsecond)."""


def require_stonesoup(what: str = "sensor.tracker = 'stonesoup'") -> Any:
    """The ``stonesoup`` package, or an ImportError naming the extra that installs it."""
    try:
        import stonesoup
    except ImportError:
        raise ImportError(
            f"{what} needs Stone Soup, which is not installed: pip install 'uavtrack[vision]'"
        ) from None
    return stonesoup


def _stamp(t: float) -> _dt.datetime:
    return EPOCH + _dt.timedelta(microseconds=round(t * 1e6))


class StoneSoupTracker:
    """:class:`~uavtrack.sim.tracker.Tracker`'s rules with Stone Soup's components (the module
    notes), for N runs one after another."""

    def __init__(self, sensor: SensorConfig, n: int) -> None:
        require_stonesoup()
        from stonesoup.dataassociator.neighbour import NearestNeighbour
        from stonesoup.deleter.error import CovarianceBasedDeleter
        from stonesoup.deleter.time import UpdateTimeDeleter
        from stonesoup.hypothesiser.distance import DistanceHypothesiser
        from stonesoup.measures import Mahalanobis
        from stonesoup.models.measurement.linear import LinearGaussian
        from stonesoup.models.transition.linear import (
            CombinedLinearGaussianTransitionModel,
            ConstantVelocity,
        )
        from stonesoup.predictor.kalman import KalmanPredictor
        from stonesoup.updater.kalman import KalmanUpdater

        cv = ConstantVelocity(sensor.accel_psd)
        self._transition = CombinedLinearGaussianTransitionModel([cv, cv])
        self._measurement = LinearGaussian
        self.predictor = KalmanPredictor(self._transition)
        self.updater = KalmanUpdater(measurement_model=None, force_symmetric_covariance=True)
        threshold = -2.0 * math.log(1.0 - sensor.gate_probability)
        self.hypothesiser = DistanceHypothesiser(
            self.predictor,
            self.updater,
            measure=Mahalanobis(),
            missed_distance=math.sqrt(threshold),
        )
        self.associator = NearestNeighbour(self.hypothesiser)
        self.time_deleter = UpdateTimeDeleter(_dt.timedelta(seconds=sensor.coast_s))
        self.covar_deleter = CovarianceBasedDeleter(
            covar_trace_thresh=2.0 * sensor.max_position_sd_m**2, mapping=[0, 2]
        )
        self.initiator = MOfNInitiator(
            sensor.confirm_hits, sensor.confirm_window, sensor.init_speed_sd
        )
        self.tracks: list[Any] = [None] * n
        self.status = np.zeros(n, dtype=np.int64)
        self.hits = np.zeros(n, dtype=np.int64)
        self.frames = np.zeros(n, dtype=np.int64)
        self.used = np.full(n, -1, dtype=np.intp)

    def _track(self, x: Array, p: Array, t: float, xy: Array) -> Any:
        """A new Stone Soup track whose first state counts as an update (by a detection at
        ``xy``)."""
        from stonesoup.types.detection import Detection
        from stonesoup.types.hypothesis import SingleHypothesis
        from stonesoup.types.track import Track
        from stonesoup.types.update import GaussianStateUpdate

        det = Detection(xy.reshape(2, 1), timestamp=_stamp(t))
        hyp = SingleHypothesis(None, det)
        return Track([GaussianStateUpdate(x.reshape(4, 1), p, hyp, timestamp=_stamp(t))])

    def cue(self, t: float, xy: Array, vel: Array, sd: float, speed_sd: float) -> None:
        """As :meth:`uavtrack.sim.tracker.Tracker.cue`."""
        p = np.diag([sd * sd, speed_sd * speed_sd, sd * sd, speed_sd * speed_sd])
        for r in range(xy.shape[0]):
            x = np.array([xy[r, 0], vel[r, 0], xy[r, 1], vel[r, 1]])
            self.tracks[r] = self._track(x, p, t, xy[r])
            self.status[r] = CONFIRMED

    def step(
        self, t: float, xy: Array, cov: Array, valid: NDArray[np.bool_], centre: Array
    ) -> None:
        """As :meth:`uavtrack.sim.tracker.Tracker.step`."""
        from stonesoup.types.detection import Detection

        stamp = _stamp(t)
        self.used[:] = -1
        for r in range(xy.shape[0]):
            idx = np.flatnonzero(valid[r])
            dets = {}
            for k in idx:
                model = self._measurement(4, (0, 2), cov[r, k])
                d = Detection(xy[r, k].reshape(2, 1), timestamp=stamp, measurement_model=model)
                dets[d] = int(k)
            if self.status[r] > NONE:
                track = self.tracks[r]
                hyp = self.associator.associate({track}, set(dets), stamp)[track]
                if hyp:
                    track.append(self.updater.update(hyp))
                    self.used[r] = dets[hyp.measurement]
                else:
                    track.append(hyp.prediction)
                if self.status[r] == TENTATIVE:
                    self.frames[r] += 1
                    self.hits[r] += bool(hyp)
                    if self.initiator.confirmed(self.hits[r : r + 1])[0]:
                        self.status[r] = CONFIRMED
                    elif self.initiator.failed(self.hits[r : r + 1], self.frames[r : r + 1])[0]:
                        self.status[r] = NONE
                elif self.time_deleter.check_for_deletion(
                    track
                ) or self.covar_deleter.check_for_deletion(track):
                    self.status[r] = NONE
            elif dets:
                k = int(idx[np.argmin(centre[r, idx])])
                x0, p0 = self.initiator.initiate(xy[r, k][None], cov[r, k][None])
                self.tracks[r] = self._track(x0[0], p0[0], t, xy[r, k])
                self.hits[r], self.frames[r] = 1, 1
                single = self.initiator.confirmed(self.hits[r : r + 1])[0]
                self.status[r] = CONFIRMED if single else TENTATIVE
                self.used[r] = k

    @property
    def x(self) -> Array:
        """The tracks' states (N, 4) (x, ẋ, y, ẏ)."""
        return np.array([np.asarray(tr.state_vector, dtype=float).ravel() for tr in self.tracks])

    @property
    def p(self) -> Array:
        """The tracks' covariances (N, 4, 4)."""
        return np.array([np.asarray(tr.covar, dtype=float) for tr in self.tracks])

    def predicted(self, t: float) -> tuple[Array, Array]:
        """As :meth:`uavtrack.sim.tracker.Tracker.predicted`."""
        xs, ps = [], []
        for r, tr in enumerate(self.tracks):
            state = tr.state
            if self.status[r] > NONE and _stamp(t) > state.timestamp:
                state = self.predictor.predict(state, timestamp=_stamp(t))
            xs.append(np.asarray(state.state_vector, dtype=float).ravel())
            ps.append(np.asarray(state.covar, dtype=float))
        return np.array(xs), np.array(ps)
