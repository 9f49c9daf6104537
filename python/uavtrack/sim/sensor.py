"""The onboard camera (issue 22): what it sees of the target, and where it says the target is.

A :class:`Camera` is a pinhole camera on the pan-tilt gimbal of Section 4.1, described by the
``[sensor]`` table (:class:`uavtrack.config.SensorConfig`, its defaults and their sources in
docs/vision.md). At every frame, for N runs at once:

1. **Pointing** (:class:`GimbalServo`): the gimbal turns towards an aim point on the ground (the
   tracker's estimate, or a search point), its pan within the config's pan limits
   [θ_ℓ, θ_u] (saturating at the nearer one, as :class:`uavtrack.sim.gimbal.Gimbal` does), its
   tilt within ``tilt_limits_deg``, each at most ``slew_rate_deg_s`` times the frame period
   from where it was.
2. **Imaging** (:meth:`Camera.project`): the true target's line of sight in the camera frame
   of the true pose (position, height above the target's ground, body heading, pitch and roll:
   the JSBSim truth model's recorded attitude, the kinematic model's heading and roll at zero
   pitch, :func:`poses`), and its pixel (u, v) = (f_x·y_c/x_c, f_y·z_c/x_c) with
   f = (W/2)/tan(FOV/2) per axis. Outside the image (|u| > W/2, |v| > H/2, or behind the
   camera) there is no detection.
3. **Detection** (:meth:`Camera.p_detect`): with probability
   P_D = pd_max / (1 + exp(−(n − n½)/w)), n = f̄·√(L·W·sin ε)/r the target's characteristic
   size in pixels at slant range r and depression ε (f̄ = √(f_x f_y), L × W its footprint), a
   logistic fall-off in the size (Johnson's criteria: detection needs a few pixels across the
   target). The detection's pixel is the true one plus N(0, σ_px²) per axis.
4. **False detections**: Poisson(``false_alarm_rate``) per frame, uniform over the image.
5. **Geolocation** (:meth:`Camera.geolocate`): each detection's ray, built from what the
   aircraft *believes* (the true attitude turned by a small rotation of N(0, σ_att²) about
   each body axis, pan and tilt readings with N(0, σ_g²) errors, GPS position and height with
   N(0, σ_xy²), N(0, σ_h²) errors; all first-order Gauss–Markov with ``error_tau_s``, white
   at 0), meets flat ground at the target's height: G = P + h·d_xy/(−d_z) (world frame x, y,
   z up). Rays less than 2° below the horizon are dropped.
6. **Its covariance** (:meth:`Camera.covariance`), propagated to first order:
   R = A·Σ_d·Aᵀ + σ_xy²·I + σ_h²·g gᵀ with A = ∂G/∂d = [h/(−d_z)·I₂, h·d_xy/d_z²],
   g = d_xy/(−d_z), and Σ_d the direction's covariance: a rotation δθ of the ray gives
   δd = −[d]ₓ δθ, with Σ_θ = σ_att²·I (attitude) + σ_g²·(a_p a_pᵀ + a_t a_tᵀ) (pan about the
   body z axis a_p, tilt about the camera's right axis a_t), plus the pixel noise through
   ∂d/∂(u, v). The error grows with range and at grazing angles (1/(−d_z)).

Detections reach the tracker ``latency_s`` after the image (:mod:`uavtrack.sim.vision`). The
module's parts meet through plain records (:class:`Pose`, :class:`Detections`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uavtrack._utils.angles import wrap_angle
from uavtrack.config import Config, SensorConfig

__all__ = [
    "MIN_DEPRESSION_DEG",
    "Camera",
    "Detections",
    "FrameErrors",
    "GimbalServo",
    "Pose",
    "body_to_world",
    "draw_errors",
    "poses",
]

Array = NDArray[np.float64]

MIN_DEPRESSION_DEG = 2.0
"""Rays less than this far below the horizon (deg) are not geolocated (flat-ground
intersection too far and too ill-conditioned)."""

MAX_FALSE = 8
"""At most this many false detections in one frame (Poisson draws are clipped)."""


@dataclass(frozen=True)
class Pose:
    """The poses of N UAVs at one frame (or at m samples each: a leading (N, m)): ``xy``
    (N, 2) m, ``height`` (N,) m above the target's ground, the body ``heading`` ψ
    (counter-clockwise from +x), ``pitch`` θ and ``roll`` φ (N,), rad, and ``b`` (N, 3, 3),
    their body-to-world rotations (:func:`body_to_world`)."""

    xy: Array
    height: Array
    heading: Array
    pitch: Array
    roll: Array
    b: Array

    @classmethod
    def of(cls, xy: Array, height: Array, heading: Array, pitch: Array, roll: Array) -> Pose:
        """The pose with its rotation computed."""
        return cls(xy, height, heading, pitch, roll, body_to_world(heading, pitch, roll))

    def at(self, j: int) -> Pose:
        """Sample ``j`` of a pose of m samples per run."""
        return Pose(
            self.xy[:, j],
            self.height[:, j],
            self.heading[:, j],
            self.pitch[:, j],
            self.roll[:, j],
            self.b[:, j],
        )


@dataclass(frozen=True)
class Detections:
    """The detections of one frame of N runs, padded to K per run: geolocated ground points
    ``xy`` (N, K, 2) m, their covariances ``cov`` (N, K, 2, 2) m², ``valid`` (N, K); slot 0
    holds the target's own detection (``valid[:, 0]`` when it was detected), slots 1… the false
    ones; ``centre`` (N, K): each detection's distance from the image centre, px; ``in_image``
    (N,): whether the target was inside the image; ``t`` the image's time (s)."""

    t: float
    xy: Array
    cov: Array
    valid: NDArray[np.bool_]
    centre: Array
    in_image: NDArray[np.bool_]

    @property
    def true_count(self) -> NDArray[np.int64]:
        """Detections of the target per run (0 or 1)."""
        return self.valid[:, 0].astype(np.int64)

    @property
    def false_count(self) -> NDArray[np.int64]:
        """False detections per run."""
        return self.valid[:, 1:].sum(axis=1).astype(np.int64)


def body_to_world(heading: Array, pitch: Array, roll: Array) -> Array:
    """The rotations B (N, 3, 3) with v_world = B·v_body: world x, y (the plane) and z up; body
    x forward, y right, z down; the aerospace 3-2-1 angles (body = R_x(φ)·R_y(θ)·L·world with
    L the level frame of heading ψ, PAPER_NOTES.md "Frames and signs")."""
    cp, sp = np.cos(heading), np.sin(heading)
    ct, st = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    n = np.broadcast(cp, ct, cr).shape
    w2b = np.empty((*n, 3, 3))
    # Rows of L: forward (cos ψ, sin ψ, 0), right (sin ψ, −cos ψ, 0), down (0, 0, −1).
    # R_y(θ)·L: x' = cos θ·f − sin θ·d, y' = r, z' = sin θ·f + cos θ·d.
    fx, fy, fz = cp, sp, np.zeros(n)
    rx, ry, rz = sp, -cp, np.zeros(n)
    dx, dy, dz = np.zeros(n), np.zeros(n), -np.ones(n)
    x1 = (ct * fx - st * dx, ct * fy - st * dy, ct * fz - st * dz)
    z1 = (st * fx + ct * dx, st * fy + ct * dy, st * fz + ct * dz)
    # R_x(φ): y'' = cos φ·y' + sin φ·z', z'' = −sin φ·y' + cos φ·z'.
    for k in range(3):
        w2b[..., 0, k] = x1[k]
        w2b[..., 1, k] = cr * (rx, ry, rz)[k] + sr * z1[k]
        w2b[..., 2, k] = -sr * (rx, ry, rz)[k] + cr * z1[k]
    return np.swapaxes(w2b, -1, -2)


def _camera_axes(pan: Array, tilt: Array) -> Array:
    """The camera-to-body rotations (N, 3, 3): columns boresight, right, down (the gimbal of
    :class:`uavtrack.sim.gimbal.Gimbal`: pan about the body z axis, tilt down from it)."""
    cp, sp, ct, st = np.cos(pan), np.sin(pan), np.cos(tilt), np.sin(tilt)
    g = np.empty((*np.shape(pan), 3, 3))
    g[..., 0, 0], g[..., 1, 0], g[..., 2, 0] = ct * cp, ct * sp, st
    g[..., 0, 1], g[..., 1, 1], g[..., 2, 1] = -sp, cp, 0.0
    g[..., 0, 2], g[..., 1, 2], g[..., 2, 2] = -st * cp, -st * sp, ct
    return g


def _rotation(v: Array) -> Array:
    """exp([v]ₓ) (..., 3, 3) of rotation vectors v (..., 3) (Rodrigues)."""
    th = np.linalg.norm(v, axis=-1)
    safe = np.where(th > 1e-12, th, 1.0)
    k = v / safe[..., None]
    kx = np.zeros((*v.shape[:-1], 3, 3))
    kx[..., 0, 1], kx[..., 0, 2] = -k[..., 2], k[..., 1]
    kx[..., 1, 0], kx[..., 1, 2] = k[..., 2], -k[..., 0]
    kx[..., 2, 0], kx[..., 2, 1] = -k[..., 1], k[..., 0]
    s, c = np.sin(th)[..., None, None], (1.0 - np.cos(th))[..., None, None]
    return np.eye(3) + s * kx + c * (kx @ kx)


def poses(fields: Mapping[str, Array], config: Config) -> Pose:
    """The true poses at every sample of the recorded fields (N, m, ...) of a truth model
    (:mod:`uavtrack.sim.aircraft`), each (N, m, ...): with a recorded ``"attitude"`` (ψ body,
    θ, β) and ``"altitude"`` (JSBSim) the real attitude and height; else the kinematic
    aircraft's air heading and roll at zero pitch, at the config's altitude."""
    uav = fields["uav"]
    if "attitude" in fields:
        att = fields["attitude"]
        return Pose.of(uav[..., :2], fields["altitude"], att[..., 0], att[..., 1], uav[..., 3])
    zero = np.zeros(uav.shape[:-1])
    return Pose.of(uav[..., :2], zero + config.uav.altitude, uav[..., 2], zero, uav[..., 3])


@dataclass(frozen=True)
class FrameErrors:
    """The random draws of every frame of N runs (pre-drawn per run from its ``observation``
    stream, so a run is the same alone or in a batch): ``detect`` uniforms (N, F), ``pixel``
    (N, F, 2) px, ``attitude`` (N, F, 3) rad, ``gimbal`` (N, F, 2) rad, ``position``
    (N, F, 3) m (x, y, height), ``false_count`` (N, F) and ``false_pixel`` (N, F, MAX_FALSE, 2)
    uniforms on [0, 1), and ``cue`` (N, 4) standard normals (the start's cue: position,
    velocity); ``turn``
    (N, F, 3, 3) the attitude errors as rotations (:func:`_rotation`)."""

    detect: Array
    pixel: Array
    attitude: Array
    turn: Array
    gimbal: Array
    position: Array
    false_count: NDArray[np.int64]
    false_pixel: Array
    cue: Array


def _gauss_markov(z: Array, sigma: Array, a: float) -> Array:
    """e_0 = σ z_0, e_k = a·e_{k−1} + √(1 − a²)·σ z_k along axis 0 (a = 0: white)."""
    if a == 0.0:
        return z * sigma
    from scipy.signal import lfilter

    e0 = z[0] * sigma
    b = math.sqrt(1.0 - a * a)
    rest = lfilter([b], [1.0, -a], z[1:] * sigma, axis=0, zi=(a * e0)[None, ...])[0]
    return np.concatenate([e0[None], rest], axis=0)


def draw_errors(sensor: SensorConfig, rngs: list[np.random.Generator], frames: int) -> FrameErrors:
    """The draws of ``frames`` frames of each run, from its generator (:class:`FrameErrors`)."""
    dt = sensor.frame_period
    a = math.exp(-dt / sensor.error_tau_s) if sensor.error_tau_s > 0 else 0.0
    att = math.radians(sensor.attitude_noise_deg)
    gim = math.radians(sensor.gimbal_noise_deg)
    sxy, sh = sensor.position_noise_m
    parts: dict[str, list[Array]] = {k: [] for k in FrameErrors.__dataclass_fields__ if k != "turn"}
    for rng in rngs:
        parts["cue"].append(rng.standard_normal(4))
        parts["detect"].append(rng.random(frames))
        parts["pixel"].append(rng.standard_normal((frames, 2)) * sensor.pixel_noise_px)
        parts["attitude"].append(_gauss_markov(rng.standard_normal((frames, 3)), att, a))
        parts["gimbal"].append(_gauss_markov(rng.standard_normal((frames, 2)), gim, a))
        sig = np.array([sxy, sxy, sh])
        parts["position"].append(_gauss_markov(rng.standard_normal((frames, 3)), sig, a))
        k = np.minimum(rng.poisson(sensor.false_alarm_rate, frames), MAX_FALSE)
        parts["false_count"].append(k)
        parts["false_pixel"].append(rng.random((frames, MAX_FALSE, 2)))
    out = {k: np.stack(v) for k, v in parts.items()}
    return FrameErrors(turn=_rotation(out["attitude"]), **out)


class GimbalServo:
    """The gimbal's pan and tilt (N,), rad, turned towards an aim point each frame within the
    pan limits, the tilt limits and the slew rates (the module notes, step 1)."""

    def __init__(self, camera: Camera, n: int) -> None:
        self.camera = camera
        self.pan = np.full(n, 0.5 * sum(camera.pan_limits))
        self.tilt = np.full(n, 0.5 * sum(camera.tilt_limits))
        self.initialized = False

    def point(self, pose: Pose, aim_xy: Array, dt: float) -> tuple[Array, Array]:
        """Turns towards the ground points ``aim_xy`` (N, 2) for ``dt`` seconds (the first
        call points straight at them: the gimbal starts on its cue); returns (pan, tilt)."""
        want_p, want_t = self.camera.aim(pose, aim_xy)
        if not self.initialized:
            self.pan, self.tilt, self.initialized = want_p, want_t, True
        else:
            mp, mt = self.camera.slew[0] * dt, self.camera.slew[1] * dt
            self.pan = self.pan + np.clip(want_p - self.pan, -mp, mp)
            self.tilt = self.tilt + np.clip(want_t - self.tilt, -mt, mt)
        return self.pan, self.tilt


class Camera:
    """The camera of ``sensor`` on the gimbal of ``config.camera`` (the module notes)."""

    def __init__(self, sensor: SensorConfig, config: Config) -> None:
        self.sensor = sensor
        w, h = sensor.resolution_px
        self.half = (0.5 * w, 0.5 * h)
        hf, vf = (math.radians(a) for a in sensor.fov_deg)
        self.fx = self.half[0] / math.tan(0.5 * hf)
        self.fy = self.half[1] / math.tan(0.5 * vf)
        self.pan_limits = config.camera.pan_limits
        self.tilt_limits = tuple(math.radians(a) for a in sensor.tilt_limits_deg)
        self.slew = tuple(math.radians(a) for a in sensor.slew_rate_deg_s)
        self.area = sensor.target_size_m[0] * sensor.target_size_m[1]
        self.att_var = math.radians(sensor.attitude_noise_deg) ** 2
        self.gim_var = math.radians(sensor.gimbal_noise_deg) ** 2
        self.pix_var = sensor.pixel_noise_px**2
        self.xy_var = sensor.position_noise_m[0] ** 2
        self.h_var = sensor.position_noise_m[1] ** 2
        self.min_down = math.sin(math.radians(MIN_DEPRESSION_DEG))

    # -- geometry ------------------------------------------------------------------------------

    def _pan_of(self, az: Array) -> Array:
        lo, hi = self.pan_limits
        inside = (az >= lo) & (az <= hi)
        d_lo, d_hi = np.abs(wrap_angle(az - lo)), np.abs(wrap_angle(az - hi))
        return np.where(inside, az, np.where(d_lo <= d_hi, lo, hi))

    def aim(self, pose: Pose, aim_xy: Array) -> tuple[Array, Array]:
        """The pan and tilt (N,), rad, that point the boresight at the ground points
        ``aim_xy`` (N, 2), within the limits."""
        rel = np.column_stack([aim_xy - pose.xy, -pose.height])
        los = np.einsum("nji,nj->ni", pose.b, rel)  # world to body: Bᵀ·rel
        az = np.arctan2(los[:, 1], los[:, 0])
        el = np.arctan2(los[:, 2], np.hypot(los[:, 0], los[:, 1]))
        return self._pan_of(az), np.clip(el, *self.tilt_limits)

    def project(
        self, pose: Pose, pan: Array, tilt: Array, xy: Array
    ) -> tuple[Array, Array, NDArray[np.bool_], Array]:
        """The pixels (u, v) (N,) of ground points ``xy`` (N, 2) (at the target's height) seen
        from the true ``pose`` with the gimbal at (``pan``, ``tilt``), whether they are in the
        image (in front of the camera, |u| ≤ W/2, |v| ≤ H/2), and their slant range (m)."""
        c = pose.b @ _camera_axes(pan, tilt)  # camera to world
        rel = np.column_stack([xy - pose.xy, -pose.height])
        cam = np.einsum("nji,nj->ni", c, rel)
        depth = cam[:, 0]
        safe = np.where(depth > 1e-9, depth, 1.0)
        u, v = self.fx * cam[:, 1] / safe, self.fy * cam[:, 2] / safe
        inside = (depth > 1e-9) & (np.abs(u) <= self.half[0]) & (np.abs(v) <= self.half[1])
        return u, v, inside, np.linalg.norm(rel, axis=1)

    def p_detect(self, slant: Array, height: Array) -> Array:
        """P_D of the target at slant range ``slant`` (m) from ``height`` (m) above it (the
        module notes, step 3)."""
        s = self.sensor
        sin_dep = np.clip(height / np.maximum(slant, 1e-9), 0.0, 1.0)
        size = math.sqrt(self.fx * self.fy) * np.sqrt(self.area * sin_dep) / np.maximum(slant, 1e-9)
        return s.pd_max / (1.0 + np.exp(-(size - s.pd_half_px) / s.pd_width_px))

    def rays(self, c: Array, pix: Array) -> tuple[Array, Array]:
        """World directions d (N, K, 3) (unit) of pixels ``pix`` (N, K, 2) through a camera of
        camera-to-world rotations ``c`` (N, 3, 3), and |n| of the unnormalized camera-frame rays
        n = (1, u/f_x, v/f_y) (N, K)."""
        n = np.stack(
            [np.ones_like(pix[..., 0]), pix[..., 0] / self.fx, pix[..., 1] / self.fy], axis=-1
        )
        norm = np.linalg.norm(n, axis=-1)
        return np.einsum("nij,nkj->nki", c, n) / norm[..., None], norm

    def geolocate(self, xy: Array, height: Array, d: Array) -> tuple[Array, NDArray[np.bool_]]:
        """Ground points (N, K, 2) where rays d (N, K, 3) from ``xy`` (N, 2) meet flat ground
        ``height`` (N,) below, and whether each is at least :data:`MIN_DEPRESSION_DEG` below
        the horizon."""
        down = -d[..., 2]
        ok = down >= self.min_down
        s = height[:, None] / np.where(ok, down, 1.0)
        return xy[:, None, :] + s[..., None] * d[..., :2], ok

    def covariance(self, height: Array, b: Array, c: Array, d: Array, norm: Array) -> Array:
        """The first-order covariances R (N, K, 2, 2), m², of the ground points of rays d
        (N, K, 3) (|n| ``norm``, :meth:`rays`) from ``height`` (N,) m above the ground, with
        the body-to-world rotations ``b`` and the camera-to-world rotations ``c`` (N, 3, 3)
        (the module notes, step 6).

        Computed as R = σ_att²·M Mᵀ + σ_g²·(m_p m_pᵀ + m_t m_tᵀ) + σ_px²·(g_u g_uᵀ + g_v g_vᵀ)
        + σ_xy²·I + σ_h²·g gᵀ with M = −A[d]ₓ (2 × 3), m_p = M a_p, m_t = M a_t and
        g_u = A ∂d/∂u, g_v = A ∂d/∂v: the same R as A·Σ_d·Aᵀ, in 2-vectors."""
        dx_, dy_, dz_ = d[..., 0], d[..., 1], d[..., 2]
        down = np.maximum(-dz_, self.min_down)
        h = height[:, None]
        a0 = h / down  # A = [[a0, 0, a0·dx/down], [0, a0, a0·dy/down]]
        ax2, ay2 = a0 * dx_ / down, a0 * dy_ / down

        def apply_a(v: Array) -> tuple[Array, Array]:
            """A v for vectors v (..., 3) → its two components."""
            return a0 * v[..., 0] + ax2 * v[..., 2], a0 * v[..., 1] + ay2 * v[..., 2]

        # Rows of M = −A[d]ₓ: −A applied to the columns of [d]ₓ (e_k × d = −d × e_k).
        # [d]ₓ columns: (0, dz, −dy), (−dz, 0, dx), (dy, −dx, 0).
        zero = np.zeros_like(dx_)
        cols = [
            np.stack([zero, dz_, -dy_], axis=-1),
            np.stack([-dz_, zero, dx_], axis=-1),
            np.stack([dy_, -dx_, zero], axis=-1),
        ]
        m = [apply_a(col) for col in cols]  # M's columns (negated: the sign squares away)
        mx = np.stack([m[0][0], m[1][0], m[2][0]], axis=-1)  # M row x (N, K, 3)
        my = np.stack([m[0][1], m[1][1], m[2][1]], axis=-1)
        a_p = b[:, None, :, 2]  # the pan axis: body z, in the world frame (N, 1, 3)
        a_t = c[:, None, :, 1]  # the tilt axis: the camera's right axis
        rxx = self.att_var * (mx * mx).sum(-1)
        rxy = self.att_var * (mx * my).sum(-1)
        ryy = self.att_var * (my * my).sum(-1)
        for axis in (a_p, a_t):
            px, py = (mx * axis).sum(-1), (my * axis).sum(-1)
            rxx, rxy, ryy = (
                rxx + self.gim_var * px * px,
                rxy + self.gim_var * px * py,
                ryy + self.gim_var * py * py,
            )
        for k, f in ((1, self.fx), (2, self.fy)):
            e = c[:, None, :, k]  # camera right (u) or down (v) axis, world frame
            j = (e - (e * d).sum(-1, keepdims=True) * d) / (f * norm[..., None])  # ∂d/∂u, ∂d/∂v
            gx, gy = apply_a(j)
            rxx, rxy, ryy = (
                rxx + self.pix_var * gx * gx,
                rxy + self.pix_var * gx * gy,
                ryy + self.pix_var * gy * gy,
            )
        gx, gy = dx_ / down, dy_ / down
        r = np.empty((*d.shape[:-1], 2, 2))
        r[..., 0, 0] = rxx + self.xy_var + self.h_var * gx * gx
        r[..., 1, 1] = ryy + self.xy_var + self.h_var * gy * gy
        r[..., 0, 1] = r[..., 1, 0] = rxy + self.h_var * gx * gy
        return r

    # -- one frame ----------------------------------------------------------------------------

    def frame(
        self,
        t: float,
        pose: Pose,
        pan: Array,
        tilt: Array,
        target_xy: Array,
        errors: FrameErrors,
        f: int,
    ) -> Detections:
        """The detections of frame ``f`` (time ``t``, s) of N runs: the target at
        ``target_xy`` (N, 2) seen from the true ``pose`` with the gimbal at (``pan``,
        ``tilt``), with frame ``f`` of ``errors`` (the module notes, steps 2–6)."""
        u, v, inside, slant = self.project(pose, pan, tilt, target_xy)
        hit = inside & (errors.detect[:, f] < self.p_detect(slant, pose.height))
        k_false = errors.false_count[:, f]
        kmax = int(k_false.max()) if k_false.size else 0
        pix = np.empty((u.shape[0], 1 + kmax, 2))
        pix[:, 0, 0] = u + errors.pixel[:, f, 0]
        pix[:, 0, 1] = v + errors.pixel[:, f, 1]
        if kmax:
            w, h = self.half
            fp = errors.false_pixel[:, f, :kmax]
            pix[:, 1:, 0] = (2.0 * fp[..., 0] - 1.0) * w
            pix[:, 1:, 1] = (2.0 * fp[..., 1] - 1.0) * h
        valid = np.concatenate([hit[:, None], np.arange(kmax)[None, :] < k_false[:, None]], axis=1)
        # What the aircraft believes: attitude, gimbal readings and position with their errors.
        e_gim, e_pos = errors.gimbal[:, f], errors.position[:, f]
        b_est = pose.b @ errors.turn[:, f]
        pan_e, tilt_e = pan + e_gim[:, 0], tilt + e_gim[:, 1]
        xy_e, h_e = pose.xy + e_pos[:, :2], pose.height + e_pos[:, 2]
        c = b_est @ _camera_axes(pan_e, tilt_e)
        d, norm = self.rays(c, pix)
        xy, ok = self.geolocate(xy_e, h_e, d)
        valid &= ok
        cov = self.covariance(h_e, b_est, c, d, norm)
        centre = np.hypot(pix[..., 0], pix[..., 1])
        return Detections(t, xy, cov, valid, centre, inside)
