"""Closed-loop tracking statistics (Table 7 of the paper, and what the tables add).

Over a time window of a uniformly sampled trajectory: the minimum, maximum and variance of the
azimuth ϑ (deg, ϑ ∈ [−180°, 180°), target on the left negative), the mean and variance of the
planar distance ρ (m), the mean cost g of eq. (11), the number of times the target left the
field of regard and the total time out of it, the share of time the target was inside the
camera's field of view, and the share of time each roll command was held.

Conventions (the paper does not state them): variances are population variances (divisor n);
each sample stands for one sampling interval Δt, so a window [t0, t1) of n samples lasts n·Δt; a
loss of sight is a sample out of the field of regard whose predecessor was in it, and a window
that begins with the target out of the field of regard counts that as one loss too.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack._utils.fields import check_arg, interval, numbers
from uavtrack.config import DEFAULT_PRESET, load_preset

__all__ = [
    "STATISTICS",
    "TRACK_STATISTICS",
    "Metrics",
    "Statistic",
    "aggregate",
    "compute_metrics",
    "default_commands_deg",
    "roll_share_key",
    "track_metrics",
]

_WINDOW = interval(strict=True, expected="(t0, t1), finite times with t0 < t1 (s)")
_COMMANDS_DEG = numbers(min_length=1, unit="deg")


@functools.cache
def default_commands_deg() -> tuple[float, ...]:
    """The roll set C (deg) of the default preset (:data:`uavtrack.config.DEFAULT_PRESET`): the
    bins of the roll-command histogram where no config is at hand (the paper's C)."""
    return tuple(float(c) for c in load_preset(DEFAULT_PRESET).uav.roll_commands_deg)


@dataclass(frozen=True)
class Statistic:
    """One row of the tables: the :class:`Metrics` field, its label and unit, and the factor
    from the stored value to the displayed one."""

    key: str
    label: str
    unit: str
    scale: float = 1.0


STATISTICS: tuple[Statistic, ...] = (
    Statistic("azimuth_min_deg", "min ϑ", "deg"),
    Statistic("azimuth_max_deg", "max ϑ", "deg"),
    Statistic("azimuth_var_deg2", "var ϑ", "deg²"),
    Statistic("rho_mean", "avg ρ", "m"),
    Statistic("rho_var", "var ρ", "m²"),
    Statistic("g_mean", "avg g(ζ)", "-"),
    Statistic("lost_count", "lost sight (FOR exits)", "count"),
    Statistic("lost_time", "time out of FOR", "s"),
    Statistic("fov_share", "time in FOV", "%", 100.0),
)
"""The Table 7 statistics (the first six) and the additions, in table order."""

TRACK_STATISTICS: tuple[Statistic, ...] = (
    Statistic("geo_rms_m", "geolocation RMS", "m"),
    Statistic("geo_p95_m", "geolocation 95th pct", "m"),
    Statistic("track_share", "time with a track", "%", 100.0),
    Statistic("track_losses", "track losses", "count"),
    Statistic("reacquire_s", "time to reacquire", "s"),
    Statistic("nees", "NEES (ideal 2)", "-"),
    Statistic("detections_per_min", "detections", "1/min"),
    Statistic("false_per_min", "false detections", "1/min"),
)
"""The track-quality statistics of a run flown on a camera (issue 22; :func:`track_metrics`),
in table order."""


def roll_share_key(command_deg: float) -> str:
    """The key of a roll command's share in :attr:`Metrics.roll_shares`, e.g. ``'-15'``."""
    return f"{command_deg:+.0f}" if command_deg != 0 else "0"


@dataclass(frozen=True)
class Metrics:
    """Statistics of one trajectory over the window [t0, t1) (see the module notes)."""

    t0: float
    t1: float
    samples: int
    azimuth_min_deg: float
    azimuth_max_deg: float
    azimuth_var_deg2: float
    rho_mean: float
    rho_var: float
    g_mean: float
    lost_count: int
    lost_time: float
    fov_share: float
    for_share: float
    roll_shares: dict[str, float] = field(default_factory=dict)
    geo_rms_m: float | None = None
    geo_p95_m: float | None = None
    track_share: float | None = None
    track_losses: int | None = None
    reacquire_s: float | None = None
    nees: float | None = None
    detections_per_min: float | None = None
    false_per_min: float | None = None

    @property
    def tracked(self) -> bool:
        """Whether the run was flown on a camera (the track statistics are set)."""
        return self.track_share is not None

    @property
    def duration(self) -> float:
        """Length of the window, s."""
        return self.t1 - self.t0

    def as_dict(self) -> dict[str, Any]:
        """A flat dict: every field, the roll shares as ``roll_share_<cmd>`` keys."""
        d = asdict(self)
        shares = d.pop("roll_shares")
        for st in TRACK_STATISTICS:
            if d[st.key] is None:
                del d[st.key]
        d.update({f"roll_share_{k}": v for k, v in shares.items()})
        return d

    def value(self, key: str) -> float:
        """A statistic by key (a field or ``roll_share_<cmd>``)."""
        if key.startswith("roll_share_"):
            return float(self.roll_shares[key.removeprefix("roll_share_")])
        return float(getattr(self, key))


def _vector(x: ArrayLike, name: str, n: int | None, dtype: Any = np.float64) -> NDArray[Any]:
    try:
        a = np.asarray(x, dtype=dtype)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: cannot be read as an array ({e})") from None
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = "(n,)" if n is None else f"({n},), the length of t"
        raise ValueError(f"{name}: shape {a.shape}; expected {want}")
    if dtype is np.float64 and not np.all(np.isfinite(a)):
        k = int(np.flatnonzero(~np.isfinite(a))[0])
        raise ValueError(f"{name}: sample {k} is {a[k]}; expected finite values")
    return a


def compute_metrics(
    t: ArrayLike,
    azimuth: ArrayLike,
    rho: ArrayLike,
    g: ArrayLike,
    in_for: ArrayLike,
    in_fov: ArrayLike,
    roll_command: ArrayLike,
    *,
    window: tuple[float, float] | None = None,
    commands_deg: Sequence[float] | None = None,
) -> Metrics:
    """The statistics of one trajectory sampled at uniform times ``t`` (s).

    ``azimuth`` ϑ (rad, in [−π, π)), ``rho`` (m), ``g`` (cost), ``in_for`` / ``in_fov``
    (booleans: target in the field of regard / the camera's field of view) and
    ``roll_command`` (rad, the command held at each sample) are arrays of the same length.
    ``window`` = (t0, t1) keeps the samples with t0 ≤ t < t1 (default: all). The roll-command
    histogram bins each command to the nearest of ``commands_deg`` (the roll set C, deg;
    default: the default preset's, :func:`default_commands_deg`).
    """
    tt = _vector(t, "t", None)
    n = tt.shape[0]
    if n < 2:
        raise ValueError(f"t: {n} sample(s); expected at least 2")
    steps = np.diff(tt)
    dt = float(steps.mean())
    if not np.all(steps > 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ValueError(
            f"t: t[{k + 1}] = {tt[k + 1]} is not after t[{k}] = {tt[k]}; "
            "expected strictly increasing times"
        )
    if np.max(np.abs(steps - dt)) > 1e-6 * max(dt, 1e-12) + 1e-9:
        raise ValueError("t: sampling intervals differ; expected uniformly sampled times")
    az = _vector(azimuth, "azimuth", n)
    rr = _vector(rho, "rho", n)
    gg = _vector(g, "g", n)
    fr = _vector(in_for, "in_for", n, dtype=bool)
    fv = _vector(in_fov, "in_fov", n, dtype=bool)
    rc = _vector(roll_command, "roll_command", n)
    if window is None:
        t0, t1 = float(tt[0]), float(tt[-1]) + dt
    else:
        t0, t1 = check_arg("window", window, _WINDOW)
    eps = 1e-9 * max(1.0, abs(t1))
    sel = (tt >= t0 - eps) & (tt < t1 - eps)
    m = int(sel.sum())
    if m == 0:
        raise ValueError(
            f"window = ({t0:g}, {t1:g}) s holds no samples of t in [{tt[0]:g}, {tt[-1]:g}] s"
        )
    first = float(tt[sel][0])
    az_deg = np.degrees(az[sel])
    out = ~fr[sel]
    exits = int(np.count_nonzero(out[1:] & ~out[:-1])) + int(out[0])
    if commands_deg is None:
        commands_deg = default_commands_deg()
    cmds = np.asarray(check_arg("commands_deg", commands_deg, _COMMANDS_DEG))
    nearest = np.argmin(np.abs(np.degrees(rc[sel])[:, None] - cmds[None, :]), axis=1)
    counts = np.bincount(nearest, minlength=cmds.size)
    shares = {roll_share_key(float(c)): float(counts[k] / m) for k, c in enumerate(cmds)}
    return Metrics(
        t0=first,
        t1=first + m * dt,
        samples=m,
        azimuth_min_deg=float(az_deg.min()),
        azimuth_max_deg=float(az_deg.max()),
        azimuth_var_deg2=float(az_deg.var()),
        rho_mean=float(rr[sel].mean()),
        rho_var=float(rr[sel].var()),
        g_mean=float(gg[sel].mean()),
        lost_count=exits,
        lost_time=float(np.count_nonzero(out) * dt),
        fov_share=float(np.count_nonzero(fv[sel]) / m),
        for_share=float(np.count_nonzero(~out) / m),
        roll_shares=shares,
    )


def track_metrics(
    t: ArrayLike,
    estimate: ArrayLike,
    target: ArrayLike,
    status: ArrayLike,
    nees: ArrayLike,
    detections: ArrayLike,
    false_detections: ArrayLike,
    *,
    window: tuple[float, float] | None = None,
) -> dict[str, float]:
    """The track quality of one run sampled at uniform times ``t`` (s) (issue 22): the
    estimated and true target positions ``estimate``, ``target`` (n, ≥ 2), m; the track
    ``status`` (n,) (2: a confirmed track, :mod:`uavtrack.sim.tracker`), the position ``nees``
    (n,), and the ``detections`` and ``false_detections`` of each image (n,).

    Over the samples of ``window`` (default all): ``geo_rms_m`` and ``geo_p95_m``, the RMS and
    95th percentile of the geolocation error |x̂ − x| over the samples with a confirmed track
    (NaN without one); ``track_share``, the share of samples with one; ``track_losses``, the
    number of times it ended (a window that begins without one counts one, as losses of sight
    do); ``reacquire_s``, the mean length of the gaps without one (0 when none; a gap the
    window cuts counts up to its end); ``nees``, the mean position NEES over the tracked
    samples (2 for a consistent filter); ``detections_per_min`` and ``false_per_min``."""
    tt = _vector(t, "t", None)
    n = tt.shape[0]
    if n < 2:
        raise ValueError(f"t: {n} sample(s); expected at least 2")
    dt = float(np.diff(tt).mean())
    est = np.asarray(estimate, dtype=np.float64)[:, :2]
    tgt = np.asarray(target, dtype=np.float64)[:, :2]
    if est.shape != (n, 2) or tgt.shape != (n, 2):
        raise ValueError(f"estimate, target: shapes {est.shape}, {tgt.shape}; expected ({n}, 2)")
    live_all = _vector(status, "status", n, dtype=np.int64) == 2
    ne = np.asarray(nees, dtype=np.float64)
    det = _vector(detections, "detections", n, dtype=np.int64)
    fal = _vector(false_detections, "false_detections", n, dtype=np.int64)
    if window is None:
        t0, t1 = float(tt[0]), float(tt[-1]) + dt
    else:
        t0, t1 = check_arg("window", window, _WINDOW)
    eps = 1e-9 * max(1.0, abs(t1))
    sel = (tt >= t0 - eps) & (tt < t1 - eps)
    m = int(sel.sum())
    if m == 0:
        raise ValueError(f"window = ({t0:g}, {t1:g}) s holds no samples")
    live = live_all[sel]
    err = np.hypot(*(est[sel] - tgt[sel]).T)[live]
    out = ~live
    starts = out & ~np.concatenate([[False], out[:-1]])
    gaps = int(np.count_nonzero(starts))
    minutes = m * dt / 60.0
    return {
        "geo_rms_m": float(np.sqrt(np.mean(err**2))) if err.size else float("nan"),
        "geo_p95_m": float(np.percentile(err, 95)) if err.size else float("nan"),
        "track_share": float(np.count_nonzero(live) / m),
        "track_losses": gaps,
        "reacquire_s": float(np.count_nonzero(out) * dt / gaps) if gaps else 0.0,
        "nees": float(np.mean(ne[sel][live])) if err.size else float("nan"),
        "detections_per_min": float(det[sel].sum() / minutes),
        "false_per_min": float(fal[sel].sum() / minutes),
    }


def aggregate(runs: list[Metrics], key: str) -> tuple[float, float]:
    """Mean and sample standard deviation (divisor n − 1; 0 for one run) of a statistic over
    runs (``key``: a :class:`Metrics` field or ``roll_share_<cmd>``). Runs where it is NaN (a
    geolocation error of a run that never had a track in its window) are left out; NaN when
    every run is."""
    if not runs:
        raise ValueError("aggregate: no runs")
    v = np.array([r.value(key) for r in runs], dtype=np.float64)
    if np.isnan(v).any():
        v = v[~np.isnan(v)]
        if not v.size:
            return float("nan"), float("nan")
    sd = float(v.std(ddof=1)) if v.size > 1 else 0.0
    return float(v.mean()), sd
