"""The camera and the tracker in the closed loop (issue 22): :class:`CameraObserver`.

It is the :class:`~uavtrack.sim.targets.TargetObserver` of a ``[sensor]`` with
``model = "camera"`` (:class:`uavtrack.config.SensorConfig`): the closed loop
(:mod:`uavtrack.sim.run`) hands it every recorded sample as the aircraft flies
(:meth:`CameraObserver.frames`, the per-sample hook), and asks it at each decision what the
controller sees (:meth:`CameraObserver.observe`). Per frame (every 1/``frame_rate_hz``
seconds), for N runs at once:

1. the gimbal (:class:`~uavtrack.sim.sensor.GimbalServo`) turns towards the track's position
   predicted to now (a tentative or a confirmed track), or, with no track, towards a search
   point: the last confirmed estimate plus a spiral of radius min(``search_speed``·τ,
   ``search_radius_m``) turning once every ``search_period_s`` (τ: time since the track was
   lost);
2. the camera (:class:`~uavtrack.sim.sensor.Camera`) takes its detections of the true target
   from the true pose (the truth model's recorded attitude where it has one) and geolocates
   them with the pose it believes;
3. the detections reach the tracker (:class:`~uavtrack.sim.tracker.Tracker`, or Stone Soup's
   with ``tracker = "stonesoup"``) ``latency_s`` later, stamped with the image's time;
4. the track is predicted to now: that is the estimate.

At the start the tracker holds a *cue*, the target's true start position and velocity plus
N(0, ``cue_sd_m``²) and N(0, ``cue_speed_sd``²) per axis, as a confirmed track (the
hand-over from whoever found the target, which starts a tracking mission); if the camera does
not see the target there, the cue is deleted like any track.

**What the controller sees** (:meth:`observe`): with a confirmed track, its position and the
heading and speed of :func:`uavtrack.sim.tracker.kinematics` (the heading held while the target
is slow or stopped). **Without one** (tentative or none) every controller gets the *fallback*:
a target at rest at the last confirmed estimate, its heading held (a tentative track, which
may be a false detection, moves neither); μ* and γ* then fly their
stopped-target policy around that point and LGVF orbits it at its standoff radius (the orbit
baseline flies its bank as always), while the gimbal searches around it (step 1). The true
target is used for nothing but the camera's image and the statistics.

What it recorded at every sample (:meth:`record`) goes into the run's
:class:`~uavtrack.sim.trajectory.Trajectory`: the estimate, its position standard deviation and
NEES, the track status, the detections and false detections of each image, the gimbal's pan and
tilt and whether the target was in the image.

**Engines** (``[sensor] engine``): ``"python"`` (the default) runs the steps above in numpy,
vectorized across the runs; ``"rust"`` hands the same pre-drawn errors (:func:`draw_errors`),
the cue and the constants of :class:`~uavtrack.sim.sensor.Camera` and
:class:`~uavtrack.sim.tracker.Tracker` to the compiled frame step
(``uavtrack._core.VisionObserver``, ``src/vision/``), which keeps the whole observer state across
frames and runs each recorded chunk in one call: the same arithmetic, equal to roundoff
(``tests/test_vision_rust.py``). Stone Soup's tracker has no compiled engine.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from uavtrack import _core
from uavtrack.config import Config, SensorConfig
from uavtrack.sim._checks import whole_steps
from uavtrack.sim._stonesoup import StoneSoupTracker
from uavtrack.sim.sensor import Camera, Detections, GimbalServo, draw_errors, poses
from uavtrack.sim.tracker import CONFIRMED, NONE, Tracker, kinematics

__all__ = ["CameraObserver"]

Array = NDArray[np.float64]


class CameraObserver:
    """The camera and the tracker of ``sensor`` for a batch of N runs (the module notes) in the
    world of ``config``: ``rngs`` the runs' ``observation`` streams, ``n`` samples ``log_dt``
    seconds apart, the true target start states ``target0`` (N, ≥ 2) (the cue) and the UAV
    start states ``uav0`` (N, 4) (the first held heading)."""

    def __init__(
        self,
        sensor: SensorConfig,
        config: Config,
        rngs: Sequence[np.random.Generator],
        n: int,
        log_dt: float,
        target0: Array,
        uav0: Array,
    ) -> None:
        self.sensor, self.config, self.log_dt = sensor, config, log_dt
        self.every = whole_steps(sensor.frame_period, log_dt, "sensor frame period 1/frame_rate_hz")
        if sensor.engine == "rust" and sensor.tracker == "stonesoup":
            raise ValueError(
                "sensor.engine = 'rust': tracker = 'stonesoup' has no compiled engine "
                "(use engine = 'python' with Stone Soup's tracker)"
            )
        runs = len(rngs)
        self.camera = Camera(sensor, config)
        self.servo = GimbalServo(self.camera, runs)
        self.tracker: Tracker | StoneSoupTracker = (
            StoneSoupTracker(sensor, runs)
            if sensor.tracker == "stonesoup"
            else Tracker(sensor, runs)
        )
        self.errors = draw_errors(sensor, list(rngs), (n - 1) // self.every + 1)
        e = self.errors.cue
        cue = target0[:, :2] + sensor.cue_sd_m * e[:, :2]
        v0 = target0[:, 3:4] * np.column_stack([np.cos(target0[:, 2]), np.sin(target0[:, 2])])
        vel = v0 + sensor.cue_speed_sd * e[:, 2:]
        self.tracker.cue(0.0, cue, vel, sensor.cue_sd_m, sensor.cue_speed_sd)
        self.queue: deque[Detections] = deque()
        self.last_xy = cue.copy()
        self.last_heading = uav0[:, 2].copy()
        self.lost_at = np.zeros(runs)
        self._x, self._t_x = self.tracker.predicted(0.0)[0], 0.0
        self.omega = 2.0 * math.pi / sensor.search_period_s
        shape = (runs, n)
        self.estimate = np.zeros((*shape, 4))
        self.sd = np.full(shape, np.nan)
        self.nees = np.full(shape, np.nan)
        self.status = np.zeros(shape, dtype=np.int64)
        self.detections = np.zeros(shape, dtype=np.int64)
        self.false_detections = np.zeros(shape, dtype=np.int64)
        self.pan = np.zeros(shape)
        self.tilt = np.zeros(shape)
        self.in_image = np.zeros(shape, dtype=bool)
        self._rust: _core.VisionObserver | None = None
        if sensor.engine == "rust":
            assert isinstance(self.tracker, Tracker)
            self._rust = self._compiled(n, cue, vel, self.last_heading)

    def _compiled(self, n: int, cue: Array, vel: Array, heading: Array) -> _core.VisionObserver:
        """The compiled frame step (``engine = "rust"``) with this observer's constants, draws
        and start state."""
        cam, trk, s, e = self.camera, self.tracker, self.sensor, self.errors
        assert isinstance(trk, Tracker)
        params = {
            "half_width": cam.half[0],
            "half_height": cam.half[1],
            "fx": cam.fx,
            "fy": cam.fy,
            "pan_lo": cam.pan_limits[0],
            "pan_hi": cam.pan_limits[1],
            "tilt_lo": cam.tilt_limits[0],
            "tilt_hi": cam.tilt_limits[1],
            "slew_pan": cam.slew[0],
            "slew_tilt": cam.slew[1],
            "area": cam.area,
            "att_var": cam.att_var,
            "gim_var": cam.gim_var,
            "pix_var": cam.pix_var,
            "xy_var": cam.xy_var,
            "h_var": cam.h_var,
            "min_down": cam.min_down,
            "pd_max": s.pd_max,
            "pd_half_px": s.pd_half_px,
            "pd_width_px": s.pd_width_px,
            "accel_psd": trk.predictor.q,
            "gate_threshold": trk.gate.threshold,
            "confirm_hits": trk.initiator.hits,
            "confirm_window": trk.initiator.window,
            "coast_s": trk.deleter.coast,
            "max_trace": trk.deleter.max_trace,
            "init_speed_var": trk.initiator.speed_var,
            "cue_sd": s.cue_sd_m,
            "cue_speed_sd": s.cue_speed_sd,
            "search_speed": s.search_speed,
            "search_radius": s.search_radius_m,
            "omega": self.omega,
            "frame_period": s.frame_period,
            "log_dt": self.log_dt,
            "every": self.every,
            "latency_frames": s.latency_frames,
            "altitude": self.config.uav.altitude,
        }
        return _core.VisionObserver(
            {k: float(v) for k, v in params.items()},
            n,
            np.ascontiguousarray(cue, dtype=np.float64),
            np.ascontiguousarray(vel, dtype=np.float64),
            np.ascontiguousarray(heading, dtype=np.float64),
            detect=e.detect,
            pixel=e.pixel,
            turn=e.turn,
            gimbal=e.gimbal,
            position=e.position,
            false_count=e.false_count.astype(np.int64),
            false_pixel=e.false_pixel,
        )

    def _aim(self, t: float) -> Array:
        """Where the gimbal looks at time ``t``: the track predicted to ``t`` (from its state
        at the last sample, ``t_x``, on its velocity: what :meth:`Tracker.predicted
        <uavtrack.sim.tracker.Tracker.predicted>` gives, without its covariance), else the
        search point."""
        x = self._x[:, [0, 2]] + (t - self._t_x) * self._x[:, [1, 3]]
        tau = t - self.lost_at
        r = np.minimum(self.sensor.search_speed * tau, self.sensor.search_radius_m)
        search = self.last_xy + r[:, None] * np.column_stack(
            [np.cos(self.omega * tau), np.sin(self.omega * tau)]
        )
        live = (self.tracker.status > NONE)[:, None]
        return np.where(live, x, search)

    def frames(self, i0: int, fields: Mapping[str, Array], track: Array) -> None:
        """The samples ``i0``, ``i0`` + 1, … of the recorded ``fields`` (N, m, ...) of the
        aircraft (:mod:`uavtrack.sim.aircraft`), the true targets ``track`` (N, n, 4) filled
        at least that far: a frame at each frame time, the estimate at every sample."""
        if self._rust is not None:
            att = fields.get("attitude")
            self._rust.frames(
                i0,
                fields["uav"],
                att,
                None if att is None else fields["altitude"],
                track,
            )
            return
        m = fields["uav"].shape[1]
        dt = self.sensor.frame_period
        at = [j for j in range(m) if (i0 + j) % self.every == 0]
        slot = {j: k for k, j in enumerate(at)}
        pose_all = poses({k: v[:, at] for k, v in fields.items()}, self.config) if at else None
        for j in range(m):
            s = i0 + j
            t = s * self.log_dt
            if s % self.every == 0:
                assert pose_all is not None
                pose = pose_all.at(slot[j])
                pan, tilt = self.servo.point(pose, self._aim(t), dt)
                det = self.camera.frame(
                    t, pose, pan, tilt, track[:, s, :2], self.errors, s // self.every
                )
                self.detections[:, s] = det.true_count
                self.false_detections[:, s] = det.false_count
                self.in_image[:, s] = det.in_image
                self.queue.append(det)
                if len(self.queue) > self.sensor.latency_frames:
                    d = self.queue.popleft()
                    before = self.tracker.status > NONE
                    self.tracker.step(d.t, d.xy, d.cov, d.valid, d.centre)
                    lost = before & (self.tracker.status == NONE)
                    self.lost_at = np.where(lost, t, self.lost_at)
            else:
                self.in_image[:, s] = self.in_image[:, s - 1]
            self.pan[:, s], self.tilt[:, s] = self.servo.pan, self.servo.tilt
            self._estimate(s, t, track)

    def _estimate(self, s: int, t: float, track: Array) -> None:
        x, p = self.tracker.predicted(t)
        self._x, self._t_x = x, t
        status = self.tracker.status
        conf = status == CONFIRMED
        self.last_xy = np.where(conf[:, None], x[:, [0, 2]], self.last_xy)
        heading, speed = kinematics(x, p, self.last_heading)
        self.last_heading = np.where(conf, heading, self.last_heading)
        est = self.estimate[:, s]
        est[:, 0:2] = np.where(conf[:, None], x[:, [0, 2]], self.last_xy)
        est[:, 2] = self.last_heading
        est[:, 3] = np.where(conf, speed, 0.0)
        ppos = p[:, [0, 2]][:, :, [0, 2]]
        self.sd[:, s] = np.where(conf, np.sqrt(0.5 * (ppos[:, 0, 0] + ppos[:, 1, 1])), np.nan)
        e = x[:, [0, 2]] - track[:, s, :2]
        a, b, d = ppos[:, 0, 0], ppos[:, 0, 1], ppos[:, 1, 1]
        nees = (d * e[:, 0] ** 2 - 2 * b * e[:, 0] * e[:, 1] + a * e[:, 1] ** 2) / (a * d - b * b)
        self.nees[:, s] = np.where(conf, nees, np.nan)
        self.status[:, s] = status

    def observe(self, i: int, track: Array, uav: Array) -> Array:
        """The target states (N, 4) the controller sees at sample ``i`` (the module notes):
        the confirmed track, else the fallback."""
        if self._rust is not None:
            return self._rust.estimate(i)
        return self.estimate[:, i].copy()

    def record(self) -> dict[str, Array]:
        """What was recorded at every sample (N, n): ``estimate`` (N, n, 4) (what the
        controller saw), ``estimate_sd`` (m, NaN without a confirmed track), ``nees``
        (likewise), ``track_status`` (0 none, 1 tentative, 2 confirmed), ``detections`` and
        ``false_detections`` (per image, at the image's time), ``pan``, ``tilt`` (rad) and
        ``in_fov`` (the target in the image)."""
        if self._rust is not None:
            return self._rust.record()
        return {
            "estimate": self.estimate,
            "estimate_sd": self.sd,
            "nees": self.nees,
            "track_status": self.status,
            "detections": self.detections,
            "false_detections": self.false_detections,
            "pan": self.pan,
            "tilt": self.tilt,
            "in_fov": self.in_image,
        }
