"""The target tracker (issue 22): one track per run, fed only by the camera's detections.

Built as Stone Soup builds a tracker, from parts behind small interfaces, each tested alone:

- :class:`NCVPredictor`: the nearly-constant-velocity model, state (x, ẋ, y, ẏ) (Stone Soup's
  ``CombinedLinearGaussianTransitionModel`` of two ``ConstantVelocity``): F = [[1, Δt], [0, 1]]
  and Q = q·[[Δt³/3, Δt²/2], [Δt²/2, Δt]] per axis, q = ``accel_psd`` (m²/s³). Why not the
  Section 3.3 model: it is a speed and turn-rate random walk whose heading is undefined at a
  standstill (its turn-rate window is 0 there) and nonlinear in the state; the tracker must also
  follow road traffic and recorded tracks, which it does not describe. NCV is linear (an exact
  Kalman filter), has no heading to lose at rest, and its white acceleration can cover the
  model's manoeuvres: σ_a = 0.5 m/s² along the track and turns of σ_ω = 0.5 rad/s at
  10 m/s, a lateral acceleration of σ ≈ 5 m/s² held for T = 2 s, hence the default
  q = 10 m²/s³ (q = 1 lags those turns until the target leaves the image; docs/vision.md).
- :class:`PositionUpdater`: the Kalman update by a geolocated point z with its own covariance R
  (:mod:`uavtrack.sim.sensor`), H = [[1, 0, 0, 0], [0, 0, 1, 0]], in Stone Soup's form
  (K = P Hᵀ S⁻¹, P⁺ = P − K S Kᵀ, made symmetric as (P⁺ + P⁺ᵀ)/2: Stone Soup's
  ``force_symmetric_covariance``; without it the roundoff's asymmetry grows over a
  15-minute track until P⁺ is indefinite).
- :class:`MahalanobisGate` and :func:`nearest_neighbour`: the outlier rejection. A detection
  is a candidate when its squared Mahalanobis distance νᵀS⁻¹ν is below the χ²₂ quantile of
  ``gate_probability``; the nearest candidate updates the track, the others are ignored. False
  detections fall anywhere in the image (a footprint of ~10⁴ m²) while the gate spans a few m²
  (√det S of order 10 m² at 0.999), so at 0.02 false detections per frame one enters the gate
  about once in 10⁴ frames, and then must still be nearer than the target's own detection.
- :class:`MOfNInitiator`: with no track, the valid detection nearest the image centre starts a
  tentative track (velocity 0 ± ``init_speed_sd``); it is confirmed after ``confirm_hits``
  associated frames within ``confirm_window`` frames, and dropped as soon as it can no longer
  be.
- :class:`TrackDeleter`: a confirmed track is deleted when it has gone ``coast_s`` seconds
  without an update (Stone Soup's ``UpdateTimeDeleter``) or its position standard deviation
  √(tr P_pos / 2) exceeds ``max_position_sd_m`` (``CovarianceBasedDeleter``); it coasts
  (predicts) until then.

:class:`Tracker` runs them for N runs at once in numpy (one track slot per run: the camera
follows one target); :class:`StoneSoupTracker` (:mod:`uavtrack.sim._stonesoup`) applies the same
rules with Stone Soup's own predictor, updater, hypothesiser, nearest-neighbour associator and
deleters, run by run, and is the reference of ``tests/test_vision.py``. What a controller
gets of a track, heading and speed included, is :func:`kinematics`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from uavtrack.config import SensorConfig

__all__ = [
    "CONFIRMED",
    "NONE",
    "TENTATIVE",
    "MOfNInitiator",
    "MahalanobisGate",
    "NCVPredictor",
    "PositionUpdater",
    "TrackDeleter",
    "Tracker",
    "kinematics",
    "nearest_neighbour",
]

Array = NDArray[np.float64]

NONE, TENTATIVE, CONFIRMED = 0, 1, 2
"""A run's track status: no track, a tentative track, a confirmed track."""

_TIME_EPS = 1e-9
"""Seconds: times that differ by less are equal (frame times are sums of 0.1-s steps)."""

STOPPED_SPEED = 0.5
"""m/s: a velocity estimate below max(this, 2σ of its own error) gives no heading
(:func:`kinematics`)."""


class NCVPredictor:
    """The nearly-constant-velocity prediction (the module notes), q = ``accel_psd``."""

    def __init__(self, accel_psd: float) -> None:
        self.q = float(accel_psd)
        self._cache: dict[float, tuple[Array, Array]] = {}

    def matrices(self, dt: Array) -> tuple[Array, Array]:
        """F and Q (N, 4, 4) for steps ``dt`` (N,), s."""
        n = dt.shape[0]
        f = np.zeros((n, 4, 4))
        q = np.zeros((n, 4, 4))
        for a in (0, 2):
            f[:, a, a] = f[:, a + 1, a + 1] = 1.0
            f[:, a, a + 1] = dt
            q[:, a, a] = self.q * dt**3 / 3.0
            q[:, a, a + 1] = q[:, a + 1, a] = self.q * dt**2 / 2.0
            q[:, a + 1, a + 1] = self.q * dt
        return f, q

    def predict(self, x: Array, p: Array, dt: Array) -> tuple[Array, Array]:
        """The states (N, 4) and covariances (N, 4, 4) ``dt`` (N,) seconds later. Each run's
        result is computed the same way whatever the other runs of the batch (one step for
        all, or one per run, through the same arithmetic), so a run alone and in a batch agree
        to the bit."""
        d0 = float(dt[0])
        if np.all(dt == d0):
            got = self._cache.get(d0)
            if got is None:
                f1, q1 = self.matrices(np.array([d0]))
                got = self._cache[d0] = (f1, q1)
            f = np.repeat(got[0], dt.shape[0], axis=0)  # contiguous, as on the other path
            q = np.repeat(got[1], dt.shape[0], axis=0)
        else:
            f, q = self.matrices(dt)
        return np.einsum("nij,nj->ni", f, x), f @ p @ np.swapaxes(f, 1, 2) + q


class PositionUpdater:
    """The Kalman update by position measurements (the module notes)."""

    @staticmethod
    def innovation(x: Array, p: Array, z: Array, r: Array) -> tuple[Array, Array]:
        """Innovations ν (N, K, 2) and their covariances S = H P Hᵀ + R (N, K, 2, 2) of the
        measurements ``z`` (N, K, 2) with covariances ``r`` (N, K, 2, 2)."""
        hx = x[:, ::2]
        hph = p[:, ::2, ::2]
        return z - hx[:, None, :], hph[:, None] + r

    @staticmethod
    def update(x: Array, p: Array, z: Array, r: Array) -> tuple[Array, Array]:
        """The posterior states (N, 4) and covariances (N, 4, 4) after measurements ``z``
        (N, 2) with covariances ``r`` (N, 2, 2)."""
        ph = p[:, :, ::2]  # P Hᵀ (N, 4, 2)
        s = ph[:, ::2] + r
        a, b, c, d = s[:, 0, 0], s[:, 0, 1], s[:, 1, 0], s[:, 1, 1]
        det = a * d - b * c
        inv = np.empty_like(s)
        inv[:, 0, 0], inv[:, 0, 1] = d / det, -b / det
        inv[:, 1, 0], inv[:, 1, 1] = -c / det, a / det
        k = ph @ inv
        nu = z - x[:, ::2]
        x1 = x + (k @ nu[:, :, None])[:, :, 0]
        p1 = p - k @ s @ np.swapaxes(k, 1, 2)
        return x1, 0.5 * (p1 + np.swapaxes(p1, 1, 2))


class MahalanobisGate:
    """The χ²₂ gate of ``probability``: :attr:`threshold` on νᵀS⁻¹ν."""

    def __init__(self, probability: float) -> None:
        # χ²₂ quantile in closed form: F(x) = 1 − exp(−x/2).
        self.threshold = -2.0 * math.log(1.0 - float(probability))

    @staticmethod
    def distances(nu: Array, s: Array) -> Array:
        """Squared Mahalanobis distances νᵀS⁻¹ν (N, K)."""
        a, b, d = s[..., 0, 0], s[..., 0, 1], s[..., 1, 1]
        det = a * d - b * b
        x, y = nu[..., 0], nu[..., 1]
        return (d * x * x - 2.0 * b * x * y + a * y * y) / det


def nearest_neighbour(d2: Array, valid: NDArray[np.bool_], threshold: float) -> NDArray[np.intp]:
    """Per run, the index of the valid detection of least ``d2`` below ``threshold`` (N,), or
    −1 (a missed detection)."""
    d = np.where(valid & (d2 < threshold), d2, np.inf)
    k = np.argmin(d, axis=1) if d.shape[1] else np.zeros(d.shape[0], dtype=np.intp)
    best = d[np.arange(d.shape[0]), k] if d.shape[1] else np.full(d.shape[0], np.inf)
    return np.where(np.isfinite(best), k, -1)


class MOfNInitiator:
    """Tentative tracks from single detections, confirmed by M of N (the module notes)."""

    def __init__(self, hits: int, window: int, speed_sd: float) -> None:
        self.hits, self.window, self.speed_var = int(hits), int(window), float(speed_sd) ** 2

    def initiate(self, z: Array, r: Array) -> tuple[Array, Array]:
        """States (N, 4) at the points ``z`` (N, 2) at rest, covariances (N, 4, 4) with ``r``
        (N, 2, 2) on the position and ``speed_sd``² on each velocity component."""
        n = z.shape[0]
        x = np.zeros((n, 4))
        x[:, 0], x[:, 2] = z[:, 0], z[:, 1]
        p = np.zeros((n, 4, 4))
        p[:, 0, 0], p[:, 0, 2], p[:, 2, 0], p[:, 2, 2] = (
            r[:, 0, 0],
            r[:, 0, 1],
            r[:, 1, 0],
            r[:, 1, 1],
        )
        p[:, 1, 1] = p[:, 3, 3] = self.speed_var
        return x, p

    def confirmed(self, hits: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Tentative tracks with enough hits."""
        return hits >= self.hits

    def failed(self, hits: NDArray[np.int64], frames: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Tentative tracks that can no longer reach M hits within N frames."""
        return (self.window - frames) < (self.hits - hits)


class TrackDeleter:
    """Deletion of confirmed tracks by time without update and by covariance (the module
    notes)."""

    def __init__(self, coast_s: float, max_position_sd: float) -> None:
        self.coast = float(coast_s)
        self.max_trace = 2.0 * float(max_position_sd) ** 2

    def delete(self, t: float, last_update: Array, p: Array) -> NDArray[np.bool_]:
        """Which tracks to delete at time ``t``, s (last updates ``last_update`` (N,), s)."""
        stale = (t - last_update) > self.coast + _TIME_EPS
        return stale | ((p[:, 0, 0] + p[:, 2, 2]) > self.max_trace)


def kinematics(x: Array, p: Array, last_heading: Array) -> tuple[Array, Array]:
    """What a controller gets of tracks (N, 4), (N, 4, 4): the heading (rad; the one to hold
    from now on) and the speed (m/s), (N,) each.

    The speed is the norm of the estimated velocity less its bias, √max(|v̂|² − tr P_v, 0)
    (|v̂|² overestimates |v|² by tr P_v on average), so a stopped target reads 0 and not
    its noise. The heading is the velocity's direction while |v̂| exceeds
    max(:data:`STOPPED_SPEED`, 2·√(tr P_v / 2)) (the direction is then known to within
    about ±30°); below that, for a slow or stopped target, the last such heading is held
    (the policies' ζ3 stays steady instead of spinning with the noise)."""
    v2 = x[:, 1] ** 2 + x[:, 3] ** 2
    pv = p[:, 1, 1] + p[:, 3, 3]
    speed = np.sqrt(np.maximum(v2 - pv, 0.0))
    moving = np.sqrt(v2) > np.maximum(STOPPED_SPEED, 2.0 * np.sqrt(0.5 * pv))
    heading = np.where(moving, np.arctan2(x[:, 3], x[:, 1]), last_heading)
    return heading, speed


class Tracker:
    """The tracker of ``sensor`` for N runs (one track slot each; the module notes): call
    :meth:`cue` at the start, then :meth:`step` with each frame's detections in time order;
    :meth:`predicted` gives the tracks at any later time without changing them."""

    def __init__(self, sensor: SensorConfig, n: int) -> None:
        self.predictor = NCVPredictor(sensor.accel_psd)
        self.updater = PositionUpdater()
        self.gate = MahalanobisGate(sensor.gate_probability)
        self.initiator = MOfNInitiator(
            sensor.confirm_hits, sensor.confirm_window, sensor.init_speed_sd
        )
        self.deleter = TrackDeleter(sensor.coast_s, sensor.max_position_sd_m)
        self.x = np.zeros((n, 4))
        self.p = np.tile(np.eye(4), (n, 1, 1))
        self.t = np.zeros(n)
        self.status = np.zeros(n, dtype=np.int64)
        self.last_update = np.zeros(n)
        self.hits = np.zeros(n, dtype=np.int64)
        self.frames = np.zeros(n, dtype=np.int64)
        self.used = np.full(n, -1, dtype=np.intp)

    def cue(self, t: float, xy: Array, vel: Array, sd: float, speed_sd: float) -> None:
        """A confirmed track in every run at the cue positions ``xy`` (N, 2) ± ``sd`` (m) and
        velocities ``vel`` (N, 2) ± ``speed_sd`` (m/s), as of time ``t`` (s; it counts as an
        update)."""
        self.x[:, 0], self.x[:, 2] = xy[:, 0], xy[:, 1]
        self.x[:, 1], self.x[:, 3] = vel[:, 0], vel[:, 1]
        self.p[:] = np.diag([sd * sd, speed_sd * speed_sd, sd * sd, speed_sd * speed_sd])
        self.t[:] = t
        self.last_update[:] = t
        self.status[:] = CONFIRMED
        self.hits[:] = 0
        self.frames[:] = 0

    def step(
        self, t: float, xy: Array, cov: Array, valid: NDArray[np.bool_], centre: Array
    ) -> None:
        """One frame at time ``t`` (s): detections ``xy`` (N, K, 2) with covariances ``cov``
        (N, K, 2, 2), ``valid`` (N, K), and their distance from the image centre ``centre``
        (N, K), px (which detection starts a track). Sets :attr:`used`: the detection each run's
        track was updated or started with, −1 for none."""
        n = self.x.shape[0]
        rows = np.arange(n)
        self.used = np.full(n, -1, dtype=np.intp)
        live = self.status > NONE
        if live.any():
            # Every run's state is predicted (one step for all: the fast path), the runs
            # without a track keep theirs.
            x, p = self.predictor.predict(self.x, self.p, t - self.t)
            self.x = np.where(live[:, None], x, self.x)
            self.p = np.where(live[:, None, None], p, self.p)
            if xy.shape[1]:
                nu, s = self.updater.innovation(self.x, self.p, xy, cov)
                k = nearest_neighbour(self.gate.distances(nu, s), valid, self.gate.threshold)
                k = np.where(live, k, -1)
                hit = k >= 0
                if hit.any():
                    kk = np.maximum(k, 0)
                    x1, p1 = self.updater.update(self.x, self.p, xy[rows, kk], cov[rows, kk])
                    self.x = np.where(hit[:, None], x1, self.x)
                    self.p = np.where(hit[:, None, None], p1, self.p)
                    self.last_update = np.where(hit, t, self.last_update)
                    self.used = np.where(hit, k, self.used)
            else:
                hit = np.zeros(n, dtype=bool)
            tent = self.status == TENTATIVE
            self.frames = np.where(tent, self.frames + 1, self.frames)
            self.hits = np.where(tent & hit, self.hits + 1, self.hits)
            confirm = tent & self.initiator.confirmed(self.hits)
            drop = tent & ~confirm & self.initiator.failed(self.hits, self.frames)
            conf = self.status == CONFIRMED
            gone = conf & self.deleter.delete(t, self.last_update, self.p)
            self.status = np.where(confirm, CONFIRMED, self.status)
            self.status = np.where(drop | gone, NONE, self.status)
        self.t = np.full(n, t)
        # Runs without a track before this frame: the detection nearest the image centre.
        free = ~live & valid.any(axis=1)
        if free.any():
            k = np.argmin(np.where(valid, centre, np.inf), axis=1)
            x0, p0 = self.initiator.initiate(xy[rows, k], cov[rows, k])
            self.x = np.where(free[:, None], x0, self.x)
            self.p = np.where(free[:, None, None], p0, self.p)
            self.last_update = np.where(free, t, self.last_update)
            self.hits = np.where(free, 1, self.hits)
            self.frames = np.where(free, 1, self.frames)
            self.used = np.where(free, k, self.used)
            single = self.initiator.confirmed(self.hits)
            self.status = np.where(free, np.where(single, CONFIRMED, TENTATIVE), self.status)

    def predicted(self, t: float) -> tuple[Array, Array]:
        """The tracks' states (N, 4) and covariances (N, 4, 4) predicted to time ``t`` (s),
        without changing them (in runs without a track: their last state, predicted too)."""
        dt = np.maximum(t - self.t, 0.0)
        if not np.any(dt > 0):
            return self.x.copy(), self.p.copy()
        return self.predictor.predict(self.x, self.p, dt)
