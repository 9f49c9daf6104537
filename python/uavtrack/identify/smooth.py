"""Position noise in a track: its size from the positions' second differences
(:func:`noise_std`) and a Rauch–Tung–Striebel smoother over a constant-velocity motion model
(:func:`smooth`), which gives the positions and velocities the hold extraction of noisy or
sparse tracks starts from (the module docstring of :mod:`uavtrack.identify`, "Noisy and
sparse tracks").

**The noise model.** Each recorded position is the true one plus independent Gaussian errors
N(0, σ_n²) on x and on y (m), independent from sample to sample (white): what a GPS receiver
gives after its own filter is often correlated in time, and a correlated error looks like
motion here.

**Its size**, from the second differences D_k = p_{k+1} − 2p_k + p_{k−1} of each coordinate
on the uniform grid of interval dt: white noise gives them the autocovariances γ0 = 6σ_n²,
γ1 = −4σ_n², γ2 = σ_n² at lags 0, 1, 2, so γ0 − 2γ1 + γ2 = 15σ_n². Motion whose acceleration
is held over whole sample intervals (the Section 3.3 model's holds, T a multiple of dt) adds
a D_k that is the mean of the two intervals' accelerations times dt², whose autocovariances
c0, c1, c2 satisfy c0 − 2c1 + c2 = 0: the estimate σ̂_n² = (γ̂0 − 2γ̂1 + γ̂2)/15 (pooled over
both coordinates and every track) is unbiased for it. Acceleration that varies within a
sample interval adds a small positive bias.

**The smoother.** Each coordinate is smoothed alone with the continuous white-noise
acceleration model (state: position m, velocity m/s; acceleration white with spectral
density q, m²/s³): over one interval, F = [[1, dt], [0, 1]] and Q = q·[[dt³/3, dt²/2],
[dt²/2, dt]]; measurements are positions with variance r = σ_n². q is set from the same
second differences over about five seconds (:func:`accel_density`). The forward pass is a Kalman
filter from a diffuse start, the backward pass the RTS smoother; with r → 0 the smoothed
positions interpolate the samples (a cubic spline) and the velocities are its slopes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Smoothed", "noise_std", "smooth"]

Array = NDArray[np.float64]

_R_FLOOR = 1e-6  # m²: the measurement variance of a track taken as exact (1 mm)
_DIFFUSE_V = 1e4  # m²/s²: prior variance of the first velocity (100 m/s, diffuse for a vehicle)


def _moments(x: Array) -> tuple[float, float, float, int]:
    """Sums of D_k², D_k·D_{k+1} and D_k·D_{k+2} of a coordinate, and the number of terms."""
    if x.size < 5:
        return 0.0, 0.0, 0.0, 0
    d = x[2:] - 2.0 * x[1:-1] + x[:-2]
    n = d.size - 2
    return (
        float(d[:n] @ d[:n]),
        float(d[:n] @ d[1 : n + 1]),
        float(d[:n] @ d[2 : n + 2]),
        n,
    )


def second_difference_moments(coords: Sequence[Array]) -> tuple[float, float, float]:
    """γ̂0, γ̂1, γ̂2 (m²) of the second differences, pooled over ``coords`` (each one
    coordinate of one uniformly sampled track)."""
    s0 = s1 = s2 = 0.0
    n = 0
    for c in coords:
        a, b, e, k = _moments(np.asarray(c, dtype=np.float64))
        s0, s1, s2, n = s0 + a, s1 + b, s2 + e, n + k
    if n == 0:
        return 0.0, 0.0, 0.0
    return s0 / n, s1 / n, s2 / n


def noise_std(coords: Sequence[Array]) -> float:
    """σ̂_n (m): the standard deviation of white position noise estimated from ``coords``
    (each one coordinate, x or y, of one track on a uniform grid) as the module says,
    √(max(γ̂0 − 2γ̂1 + γ̂2, 0)/15)."""
    g0, g1, g2 = second_difference_moments(coords)
    return float(np.sqrt(max(g0 - 2.0 * g1 + g2, 0.0) / 15.0))


ACCEL_LAG = 5.0
"""s: q is measured on second differences over this lag, where motion outweighs the noise."""


def accel_density(coords: Sequence[Array], dt: float, sigma_n: float) -> float:
    """q (m²/s³), the spectral density of the smoother's white acceleration, from the second
    differences over a lag of L samples (L·dt about :data:`ACCEL_LAG`), p_{k+L} − 2p_k +
    p_{k−L}: their motion part is (2/3)·q·(L·dt)³ and their noise part 6σ_n², so q =
    (γ̂0(L) − 6σ_n²)/((2/3)·(L·dt)³), at least 1e-6. At one sample's lag the noise would
    outweigh the motion by far at 1 Hz and a few metres of noise."""
    lag = max(1, round(ACCEL_LAG / dt))
    s, n = 0.0, 0
    for c in coords:
        c = np.asarray(c, dtype=np.float64)
        if c.size > 2 * lag:
            d = c[2 * lag :] - 2.0 * c[lag:-lag] + c[: -2 * lag]
            s, n = s + float(d @ d), n + d.size
    g0 = s / n if n else 0.0
    return max((g0 - 6.0 * sigma_n * sigma_n) / (2.0 / 3.0 * (lag * dt) ** 3), 1e-6)


@dataclass(frozen=True, eq=False, repr=False)
class Smoothed:
    """A smoothed track: positions ``x``, ``y`` (m) and velocities ``vx``, ``vy`` (m/s) at
    every sample, and the standard deviation of each velocity component's error there,
    ``velocity_std`` (m/s, the smoother's posterior, the same for x and y)."""

    x: Array
    y: Array
    vx: Array
    vy: Array
    velocity_std: Array


def smooth(x: Array, y: Array, dt: float, *, sigma_n: float, q: float) -> Smoothed:
    """The RTS smoother of the module's model over a track sampled every ``dt`` seconds:
    measurement noise ``sigma_n`` (m; 0 is taken as 1 mm) and acceleration density ``q``
    (m²/s³). Both coordinates share the covariances, so they are smoothed together."""
    pos, vel, vstd = smooth_coordinates(np.stack([x, y]), dt, sigma_n=sigma_n, q=q)
    return Smoothed(pos[0], pos[1], vel[0], vel[1], vstd)


def smooth_coordinates(
    z: Array, dt: float, *, sigma_n: float, q: float
) -> tuple[Array, Array, Array]:
    """:func:`smooth` of K coordinates at once, ``z`` (K, n), all sampled at the same times
    (they share the covariances): the smoothed positions and velocities (K, n) and the
    velocity error's standard deviation (n,)."""
    z = np.asarray(z, dtype=np.float64)
    n = z.shape[1]
    r = max(sigma_n * sigma_n, _R_FLOOR)
    q00, q01, q11 = q * dt**3 / 3.0, q * dt**2 / 2.0, q * dt
    # The covariances (symmetric 2×2: a = P00, b = P01, c = P11) do not depend on the data:
    # filter them first, for all coordinates, in plain floats.
    fa, fb, fc = [r], [0.0], [_DIFFUSE_V]  # filtered; the first sample fixes the position
    pa, pb, pc = [r], [0.0], [_DIFFUSE_V]  # predicted
    g0, g1 = [0.0], [0.0]  # the Kalman gains
    for _ in range(1, n):
        a0, b0, c0 = fa[-1], fb[-1], fc[-1]
        a = a0 + 2 * dt * b0 + dt * dt * c0 + q00
        b = b0 + dt * c0 + q01
        c = c0 + q11
        pa.append(a)
        pb.append(b)
        pc.append(c)
        # Update with the position (H = [1, 0]), in the form that keeps the small terms:
        # P' = P − P[:, 0]·P[0, :]/(P00 + r).
        den = a + r
        g0.append(a / den)
        g1.append(b / den)
        fa.append(a * r / den)
        fb.append(b * r / den)
        fc.append(c - b * b / den)
    # The RTS gains C_k = P_k|k Fᵀ (P_k+1|k)⁻¹ and the smoothed velocity variance.
    ca, cb, cc, cd = [0.0] * n, [0.0] * n, [0.0] * n, [0.0] * n
    sa, sb, sc = fa[-1], fb[-1], fc[-1]
    var_v = [0.0] * n
    var_v[-1] = sc
    for k in range(n - 2, -1, -1):
        a, b, c = fa[k], fb[k], fc[k]
        m00, m01, m10, m11 = a + dt * b, b, b + dt * c, c  # P_k|k Fᵀ
        pa1, pb1, pc1 = pa[k + 1], pb[k + 1], pc[k + 1]
        det = pa1 * pc1 - pb1 * pb1
        i00, i01, i11 = pc1 / det, -pb1 / det, pa1 / det
        k00, k01 = m00 * i00 + m01 * i01, m00 * i01 + m01 * i11
        k10, k11 = m10 * i00 + m11 * i01, m10 * i01 + m11 * i11
        ca[k], cb[k], cc[k], cd[k] = k00, k01, k10, k11
        # P_k|n = P_k|k + C (P_k+1|n − P_k+1|k) Cᵀ
        da, db, dc = sa - pa1, sb - pb1, sc - pc1
        t00, t01 = k00 * da + k01 * db, k00 * db + k01 * dc
        t10, t11 = k10 * da + k11 * db, k10 * db + k11 * dc
        sa = a + t00 * k00 + t01 * k01
        sb = b + t00 * k10 + t01 * k11
        sc = c + t10 * k10 + t11 * k11
        var_v[k] = sc
    # The states, all coordinates at once.
    xp = np.empty_like(z)
    xv = np.empty_like(z)
    xp[:, 0], xv[:, 0] = z[:, 0], 0.0
    for k in range(1, n):
        pp_ = xp[:, k - 1] + dt * xv[:, k - 1]
        innov = z[:, k] - pp_
        xp[:, k] = pp_ + g0[k] * innov
        xv[:, k] = xv[:, k - 1] + g1[k] * innov
    sp, sv = xp.copy(), xv.copy()
    for k in range(n - 2, -1, -1):
        dp = sp[:, k + 1] - (xp[:, k] + dt * xv[:, k])
        dv = sv[:, k + 1] - xv[:, k]
        sp[:, k] = xp[:, k] + ca[k] * dp + cb[k] * dv
        sv[:, k] = xv[:, k] + cc[k] * dp + cd[k] * dv
    return sp, sv, np.sqrt(np.maximum(np.asarray(var_v), 0.0))


def velocity_error_std(dt: float, *, sigma_n: float, q: float) -> float:
    """The smoother's steady-state standard deviation of a velocity component's error (m/s),
    away from a track's ends."""
    _, _, vstd = smooth_coordinates(np.zeros((1, 401)), dt, sigma_n=sigma_n, q=q)
    return float(vstd[200])
