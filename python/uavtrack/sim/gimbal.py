"""The pan-tilt gimbal of Section 4.1 (Figure 1) and the camera's field of view."""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack._utils.angles import wrap_angle
from uavtrack._utils.fields import check_fields, interval, numbers
from uavtrack.config import Config

__all__ = ["CAMERA_HALF_FOV_DEG", "TILT_LIMITS_DEG", "Gimbal"]

Array = NDArray[np.float64]

CAMERA_HALF_FOV_DEG: tuple[float, float] = (17.0, 13.0)
"""Assumed half-angles of the camera's field of view (horizontal, vertical), deg. The paper
gives no optics; the horizontal 17° is what its numbers imply (the field of regard
[−152°, 32°] is the pan range [−135°, 15°] widened by 17° on each side), the vertical one is a
4:3 sensor's (atan(0.75·tan 17°) ≈ 12.9°)."""

TILT_LIMITS_DEG: tuple[float, float] = (0.0, 90.0)
"""Assumed tilt range of the gimbal, deg below the body's x–y plane: from level to straight
down (the paper: the tilt limits leave no blind spot looking down)."""

_ANGLES = interval(unit="rad")
_HALF_FOV = numbers(
    length=2,
    gt=0,
    lt=math.pi / 2,
    expected="two half-angles (horizontal, vertical) in (0, π/2) (rad)",
)


@dataclass(frozen=True)
class Gimbal:
    """The pan-tilt gimbal (Section 4.1, Figure 1): the pan follows the azimuth ϑ within the
    pan limits [θ_ℓ, θ_u] and saturates at the nearer limit outside them; the tilt follows the
    elevation within :data:`TILT_LIMITS_DEG`. The target is in the field of regard when ϑ lies
    in [ϑ_ℓ, ϑ_u], and in the field of view when its line of sight falls inside the camera's
    rectangular field (:data:`CAMERA_HALF_FOV_DEG`) around where the gimbal points. Radians."""

    pan_limits: tuple[float, float] = field(metadata=_ANGLES.meta)
    field_of_regard: tuple[float, float] = field(metadata=_ANGLES.meta)
    _: KW_ONLY
    tilt_limits: tuple[float, float] = field(
        default=(math.radians(TILT_LIMITS_DEG[0]), math.radians(TILT_LIMITS_DEG[1])),
        metadata=_ANGLES.meta,
    )
    half_fov: tuple[float, float] = field(
        default=(math.radians(CAMERA_HALF_FOV_DEG[0]), math.radians(CAMERA_HALF_FOV_DEG[1])),
        metadata=_HALF_FOV.meta,
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_config(cls, config: Config) -> Gimbal:
        """The gimbal of ``config.camera`` with the module's tilt and field-of-view constants."""
        return cls(config.camera.pan_limits, config.camera.field_of_regard)

    def pan(self, azimuth: ArrayLike) -> Array:
        """Pan angles (rad) for azimuths ϑ (rad)."""
        a = np.asarray(azimuth, dtype=np.float64)
        lo, hi = self.pan_limits
        inside = (a >= lo) & (a <= hi)
        d_lo = np.abs(wrap_angle(a - lo))
        d_hi = np.abs(wrap_angle(a - hi))
        return np.where(inside, a, np.where(d_lo <= d_hi, lo, hi))

    def tilt(self, elevation: ArrayLike) -> Array:
        """Tilt angles (rad) for elevations φ_el (rad)."""
        return np.clip(np.asarray(elevation, dtype=np.float64), *self.tilt_limits)

    def in_field_of_regard(self, azimuth: ArrayLike) -> NDArray[np.bool_]:
        """ϑ ∈ [ϑ_ℓ, ϑ_u]."""
        a = np.asarray(azimuth, dtype=np.float64)
        return (a >= self.field_of_regard[0]) & (a <= self.field_of_regard[1])

    def in_field_of_view(self, azimuth: ArrayLike, elevation: ArrayLike) -> NDArray[np.bool_]:
        """Whether the line of sight (ϑ, φ_el) falls in the camera's field of view with the
        gimbal at (pan(ϑ), tilt(φ_el)) (pinhole camera, rectangular sensor)."""
        az = np.asarray(azimuth, dtype=np.float64)
        el = np.asarray(elevation, dtype=np.float64)
        p, t = self.pan(az), self.tilt(el)
        los = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        bore = np.stack([np.cos(t) * np.cos(p), np.cos(t) * np.sin(p), np.sin(t)])
        right = np.stack([-np.sin(p), np.cos(p), np.zeros_like(p)])
        down = np.stack([-np.sin(t) * np.cos(p), -np.sin(t) * np.sin(p), np.cos(t)])
        depth = (los * bore).sum(axis=0)
        u = (los * right).sum(axis=0)
        v = (los * down).sum(axis=0)
        th, tv = math.tan(self.half_fov[0]), math.tan(self.half_fov[1])
        return (depth > 0) & (np.abs(u) <= th * depth) & (np.abs(v) <= tv * depth)
