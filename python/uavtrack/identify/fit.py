"""The fit itself: :func:`fit_target` (holds, estimates, the moving-block bootstrap's
intervals, the goodness of fit) and its result, :class:`TargetFit`, whose methods take it into
configs (:mod:`.configs`), check it on the held-out holds (:mod:`.heldout`) and write it out
(:mod:`.output`)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uavtrack._utils.checks import check_seed
from uavtrack._utils.fields import check_arg, integer, number
from uavtrack._utils.format import fmt_g
from uavtrack.config import Config
from uavtrack.identify import configs, debias, heldout, output
from uavtrack.identify.estimate import _METHODS, PARAMETERS, Estimate, _estimate, _Settings
from uavtrack.identify.heldout import _PREDICTIONS, _ks
from uavtrack.identify.holds import (
    _NOISE,
    _PERIOD,
    _STOPPED,
    Holds,
    _chord_holds,
    _load,
    _prepare,
    _smoothed_holds,
)
from uavtrack.identify.smooth import accel_density, noise_std, velocity_error_std
from uavtrack.identify.window import _PEAK_BOUNDS, _U_BOUND
from uavtrack.sim.trajectory import STOPPED_SPEED, Track

__all__ = ["KS_LEVEL", "NEGLIGIBLE_NOISE", "TURN_FLOOR", "TargetFit", "fit_target"]

KS_LEVEL = 0.1
"""A held-out Kolmogorov–Smirnov distance above this (or above the 1 % critical value of the
two-sample test, 1.63·√(1/n + 1/m), where that is larger) says the model does not fit."""

NEGLIGIBLE_NOISE = 0.1
"""m/s: position noise σ_n whose error on the speed of one sample interval's chord, √2·σ_n/dt,
is below this is negligible (against a vehicle's speed changes of about 1 m/s per second);
the tracks are then taken as exact (no correction). Exact tracks estimate a little noise
where the acceleration changes within a sample interval: simulated 10-Hz tracks about 0.001 m
(``--target road``) and 0.002 m (``--target sumo``), 1-Hz tracks of the Section 3.3 model
turning at 0.4 rad/s about 0.05 m (0.07 m/s)."""

TURN_FLOOR = 3.0
"""Under position noise, ϱ and the turn-rate window are fitted to the holds whose start and
end speeds are at least this many times the smoother's velocity error (m/s)."""

_CORRECTED = {"accel_std": "speed increments over 5 s"}  # what σ_a is matched on under noise

_SIM_COPIES = 4  # the noise correction simulates at least this many copies of the data
_SIM_HOLDS = 8000  # and at least this many holds

Array = NDArray[np.float64]

_COUNT = integer(ge=0)
_EVERY = integer(ge=2)
_BLOCK = number(gt=0, unit="s")
_QUANTILE = number(gt=0, lt=1)


@dataclass(frozen=True, eq=False, repr=False)
class TargetFit:
    """The result of :func:`fit_target`: the ``estimates`` (key → :class:`Estimate`, in the
    order of :data:`PARAMETERS`), the hold ``period`` T (s), every hold (``holds``, the
    held-out ones flagged), the numbers fitted and held out, the track ``sources``, the
    bootstrap's replicates (``bootstrap``, ``seed``, ``block`` in holds, ``failed``
    replicates), the goodness of fit ``gof`` (Kolmogorov–Smirnov distance of dx, dy and dpsi,
    fitted model against the held-out holds) and the options it ran with (``settings``)."""

    period: float
    estimates: dict[str, Estimate]
    holds: Holds
    n_fit: int
    n_heldout: int
    sources: tuple[str, ...]
    bootstrap: int
    seed: int
    block: int
    failed: int
    gof: dict[str, float]
    settings: dict[str, float]
    noise: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, float] = field(default_factory=dict)
    gof_level: float = math.nan
    warnings: tuple[str, ...] = ()

    def __repr__(self) -> str:
        vals = ", ".join(f"{k}={fmt_g(e.value, 4)}" for k, e in self.estimates.items())
        return (
            f"TargetFit(T={self.period:g} s, holds={self.n_fit}+{self.n_heldout} held out, {vals})"
        )

    # -- values ----------------------------------------------------------------------------------

    @property
    def values(self) -> dict[str, float]:
        """The estimates, key → value (full precision)."""
        return {k: e.value for k, e in self.estimates.items()}

    def __getitem__(self, key: str) -> float:
        return self.estimates[key].value

    def config_overrides(self, parts: str = "all") -> dict[str, Any]:
        """``{"target": {...}}``: the fitted keys of ``parts`` (:data:`PARTS`), rounded to 6
        significant digits as :meth:`to_toml` writes them (so :meth:`apply` and an include of
        the written file give the same Config)."""
        return configs.config_overrides(self, parts)

    def speed_axis(
        self, step: float = 1.0, *, start: float = 0.0, below: float | None = None
    ) -> dict[str, float]:
        """A ``[grid] speed`` axis ``{start, stop, step}`` (m/s) for the fitted v̄: the largest
        stop ``start + k·step`` at or below v̄ (and below ``below``, an airspeed, if given)."""
        return configs.speed_axis(self, step, start=start, below=below)

    def apply(self, config: Config, parts: str = "all") -> Config:
        """``config`` with the fitted ``[target]`` values (:meth:`config_overrides`); for a
        stochastic config whose speed axis tops above the fitted v̄, the axis is cut to it
        (same start and step, :meth:`speed_axis`). The config must hold with the fit's period:
        the parameters are per hold of T seconds (ValueError otherwise)."""
        return configs.apply(self, config, parts)

    def model_config(self, base: Config | None = None) -> Config:
        """A config of the fitted model at the fit's period, for sampling it
        (:func:`uavtrack.model.sample_target`): ``base`` (default: the default preset) with the
        fitted ``[target]``, ``[solver] period`` = T, the speed axis cut to v̄ and, where T
        needs it, the roll library's dead time and step fitted into T."""
        return configs.model_config(self, base)

    # -- goodness of fit -------------------------------------------------------------------------

    def observed(self) -> dict[str, Array]:
        """The held-out holds' ``dx``, ``dy`` (m) and ``dpsi`` (rad)."""
        return heldout.observed(self)

    def predicted(
        self, per_hold: int | None = None, *, seed: int | None = None
    ) -> dict[str, Array]:
        """Samples of the fitted model after one hold from the held-out holds' start speeds
        (clipped to [0, v̄], below 0.1 m/s taken as 0), ``per_hold`` per hold (default: the
        fit's ``predictions``), drawn by :func:`uavtrack.model.sample_target` with ``seed``
        (default: the fit's): ``dx``, ``dy`` (m), ``dpsi`` (rad) and ``v0`` (m/s)."""
        return heldout.predicted(self, per_hold, seed=seed)

    # -- output ----------------------------------------------------------------------------------

    def table(self) -> str:
        """The estimates as a text table with their intervals, hold counts and methods, the
        speed range and the goodness of fit."""
        return output.table(self)

    def to_toml(self, parts: str = "all") -> str:
        """A ``[target]`` section with the fitted values of ``parts`` (:data:`PARTS`,
        :meth:`config_overrides`) and comments: each estimate's interval and hold count (those
        not written as comments), the holds fitted and held out, the period to solve with, and
        a ``[grid] speed`` axis for the fitted v̄. A config includes it with
        ``target = "FILE"``."""
        return output.to_toml(self, parts)

    def write(self, path: str | os.PathLike[str], parts: str = "all") -> Path:
        """Writes :meth:`to_toml` (of ``parts``) to ``path``, atomically; returns the path."""
        return output.write(self, path, parts)


def fit_target(
    tracks: Track | str | os.PathLike[str] | Sequence[Track | str | os.PathLike[str]],
    *,
    period: float = 2.0,
    bootstrap: int = 200,
    seed: int = 0,
    block: float = 30.0,
    heldout_every: int = 4,
    speed_quantile: float = 0.999,
    radius_quantile: float = 0.01,
    stopped: float = STOPPED_SPEED,
    predictions: int = 20,
    position_noise: float | None = None,
) -> TargetFit:
    """Fits the Section 3.3 target model to ``tracks`` (paths of track CSVs ``t,x,y`` or
    :class:`~uavtrack.sim.Track` objects) over holds of ``period`` seconds, as the module's
    docstring describes: v̄ and ϱ as the ``speed_quantile`` and ``radius_quantile`` quantiles,
    σ_a and the window (σ̄, σ_f, ν1, ν2) by censored maximum likelihood, 95 % intervals from
    ``bootstrap`` replicates of a moving-block bootstrap (blocks of ``block`` seconds, seeded
    by ``seed``; 0 replicates: no intervals), every ``heldout_every``-th hold of each track
    held out for the goodness of fit (``predictions`` model samples per held-out hold). Speeds
    below ``stopped`` (m/s) count as a standstill. ``position_noise`` (m) is the standard
    deviation of white noise on each coordinate (None: estimated from the tracks); unless it
    is negligible (:data:`NEGLIGIBLE_NOISE`), the holds come from the RTS smoother and the
    estimates are corrected by simulation (the module docstring, "Noisy and sparse tracks"),
    and holds of one sample interval (T = dt) always come from the smoother. The result is
    the same on every run.

    Raises :class:`~uavtrack.exceptions.TrackFileError` for a track that cannot be used (the
    file, the line and the reason) and ValueError for bad options or data that identify
    nothing."""
    period = check_arg("period", period, _PERIOD)
    bootstrap = check_arg("bootstrap", bootstrap, _COUNT)
    seed = check_seed(seed, "seed")
    block = check_arg("block", block, _BLOCK)
    heldout_every = check_arg("heldout_every", heldout_every, _EVERY)
    speed_quantile = check_arg("speed_quantile", speed_quantile, _QUANTILE)
    radius_quantile = check_arg("radius_quantile", radius_quantile, _QUANTILE)
    stopped = check_arg("stopped", stopped, _STOPPED)
    predictions = check_arg("predictions", predictions, _PREDICTIONS)
    if position_noise is not None:
        position_noise = check_arg("position_noise", position_noise, _NOISE)
    items = [tracks] if isinstance(tracks, Track | str | os.PathLike) else list(tracks)
    if not items:
        raise ValueError("tracks: empty; expected at least one track")
    uniform = [_prepare(*_load(item), period) for item in items]
    sources = [u.source for u in uniform]
    coords = [c for u in uniform for c in (u.x, u.y)]
    estimated = position_noise is None
    sigma_n = noise_std(coords) if position_noise is None else position_noise
    noisy = math.sqrt(2.0) * sigma_n / min(u.dt for u in uniform) >= NEGLIGIBLE_NOISE
    smoothed = noisy or any(u.m == 1 for u in uniform)
    if smoothed:
        dts = sorted({round(u.dt, 9) for u in uniform})
        if len(dts) > 1:
            a = next(u for u in uniform if round(u.dt, 9) == dts[0])
            b = next(u for u in uniform if round(u.dt, 9) == dts[-1])
            raise ValueError(
                f"{a.source} is sampled every {fmt_g(a.dt, 6)} s, {b.source} every "
                f"{fmt_g(b.dt, 6)} s: the smoothed fit of noisy or sparse tracks (position "
                f"noise {fmt_g(sigma_n, 3)} m) needs one sample interval; fit them apart"
            )
        q_accel = accel_density(coords, uniform[0].dt, sigma_n)
        parts = [
            _smoothed_holds(u, period, stopped, k, sigma_n=sigma_n, q=q_accel)
            for k, u in enumerate(uniform)
        ]
    else:
        q_accel = math.nan
        parts = [_chord_holds(u, period, stopped, k) for k, u in enumerate(uniform)]

    def cat(name: str) -> Any:
        return np.concatenate([getattr(p, name) for p in parts])

    allh = Holds(
        period,
        cat("track"),
        cat("index"),
        cat("t0"),
        cat("v0"),
        cat("v1"),
        cat("dpsi"),
        cat("dx"),
        cat("dy"),
        np.concatenate([p.index % heldout_every == heldout_every - 1 for p in parts]),
    )
    fit = allh.select(~allh.heldout)
    if fit.n < 10:
        raise ValueError(
            f"{fit.n} holds to fit (after holding out every {heldout_every}th); "
            f"at least 10 are needed: give longer tracks or a shorter period"
        )
    # Under noise the heading of a slow hold is mostly noise: ϱ and the window use the holds
    # faster than TURN_FLOOR smoothed velocity errors.
    sigma_v = velocity_error_std(uniform[0].dt, sigma_n=sigma_n, q=q_accel) if noisy else math.nan
    turn_floor = max(stopped, TURN_FLOOR * sigma_v) if noisy else 0.0
    st = _Settings(period, speed_quantile, radius_quantile, stopped, turn_floor)
    raw, counts, u_hat = _estimate(fit.v0, fit.v1, fit.dpsi, st)
    values = dict(raw)
    correction = None
    if noisy:
        reps = max(_SIM_COPIES, math.ceil(_SIM_HOLDS / allh.n))
        design = debias.Design(
            period,
            uniform[0].dt,
            tuple(u.t.size for u in uniform) * reps,
            tuple(float(p.v0[0]) for p in parts) * reps,
            sigma_n,
            q_accel,
            seed,
            st,
            (turn_floor, 0.9 * raw["max_speed"]),
        )
        correction = debias.correct(raw, fit, design)
        values = correction.values

    # Moving-block bootstrap over the fitted holds of each track.
    per_block = max(1, round(block / period))
    blocks: list[NDArray[np.int64]] = []
    for k in range(len(parts)):
        idx = np.flatnonzero(fit.track == k)
        blocks += [idx[i : i + per_block] for i in range(0, idx.size, per_block)]
    keys = [k for k, _, _ in PARAMETERS]
    boot = np.full((bootstrap, len(keys)), np.nan)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    failed = 0
    for r in range(bootstrap if correction is None else 0):
        pick = rng.integers(0, len(blocks), len(blocks))
        idx = np.concatenate([blocks[int(i)] for i in pick])
        try:
            vals_r, _, _ = _estimate(fit.v0[idx], fit.v1[idx], fit.dpsi[idx], st, [u_hat])
        except ValueError:
            failed += 1
            continue
        boot[r] = [vals_r[k] for k in keys]
    if bootstrap and failed < bootstrap and correction is None:
        lo, hi = np.nanquantile(boot, [0.025, 0.975], axis=0)
    else:
        lo = hi = np.full(len(keys), np.nan)
    # Window parameters the search left at a bound of its coordinates (say so in the table).
    lo_peak, hi_peak = _PEAK_BOUNDS
    at_bound = {"turn_rate_peak_std": not lo_peak + 1e-6 < u_hat[0] < hi_peak - 1e-6}
    for i, key in ((1, "turn_rate_final_std"), (2, "window_nu1"), (3, "window_nu2")):
        at_bound[key] = abs(u_hat[i]) > _U_BOUND - 1e-6
    estimates = {}
    for j, (key, symbol, unit) in enumerate(PARAMETERS):
        q = speed_quantile if key == "max_speed" else radius_quantile
        how = _METHODS[key].format(q=fmt_g(q))
        if at_bound.get(key):
            how += ", at the search's bound"
        if correction is not None:
            how = _CORRECTED.get(key, how) + ", matched by simulation"
        estimates[key] = Estimate(
            key, symbol, unit, values[key], float(lo[j]), float(hi[j]), counts[key], how
        )
    settings = {
        "speed_quantile": speed_quantile,
        "radius_quantile": radius_quantile,
        "stopped": stopped,
        "heldout_every": heldout_every,
        "predictions": predictions,
        "block_seconds": block,
    }
    noise = {
        "position_noise": sigma_n,
        "estimated": estimated,
        "smoothed": smoothed,
        "accel_density": q_accel,
        "corrected": correction is not None,
        "iterations": 0 if correction is None else correction.iterations,
        "residual": math.nan if correction is None else correction.residual,
        "velocity_error": sigma_v,
        "turn_floor": turn_floor,
    }
    result = TargetFit(
        period,
        estimates,
        allh,
        fit.n,
        allh.n - fit.n,
        tuple(sources),
        bootstrap,
        seed,
        per_block,
        failed,
        {},
        settings,
        noise,
        {k: float(v) for k, v in raw.items()},
    )
    if result.n_heldout:
        obs = result.observed()
        if correction is None:
            pred = result.predicted()
        else:  # the model's holds through the same noise and smoother
            sim_h = correction.holds
            pred = {"dx": sim_h.dx, "dy": sim_h.dy, "dpsi": sim_h.dpsi}
        result.gof.update({k: _ks(pred[k], obs[k]) for k in ("dx", "dy", "dpsi")})
        level = max(KS_LEVEL, 1.63 * math.sqrt(1 / pred["dx"].size + 1 / result.n_heldout))
        result = replace(result, gof_level=level)
    return replace(result, warnings=tuple(_warnings(result, correction, at_bound)))


def _warnings(
    fit: TargetFit, correction: debias.Correction | None, at_bound: dict[str, bool]
) -> list[str]:
    """What says the fit is not usable as it stands (printed and written with it)."""
    out = []
    bad = {k: v for k, v in fit.gof.items() if v > fit.gof_level}
    if bad:
        dist = ", ".join(f"{k} {v:.3f}" for k, v in bad.items())
        out.append(
            f"the model does not fit these tracks: the held-out Kolmogorov-Smirnov distance "
            f"of {dist} is above {fit.gof_level:.3f} (the larger of {KS_LEVEL:g} and the 1 % "
            "critical value); the model's holds differ from the recorded ones"
        )
    edge = [fit.estimates[k].symbol for k, v in at_bound.items() if v]
    if edge:
        out.append(
            f"{', '.join(edge)} at the search's bound: the turn-rate window's shape is "
            "not identified by these tracks (its intervals are degenerate)"
        )
    if fit.noise.get("smoothed") and not fit.noise.get("corrected"):
        out.append(
            f"holds of one sample interval (T = {fmt_g(fit.period)} s) of exact tracks come from "
            "the smoother's interpolation, which smooths a hold's speed change and turn (σ_a "
            "and σ̄ about 35 % low on tracks of the model): fit with T = 2·dt where you can"
        )
    if correction is not None and not correction.converged:
        out.append(
            f"the correction for the position noise did not converge in "
            f"{correction.iterations} iterations (largest gap {correction.residual:.3f} in "
            "the estimates' coordinates): the simulated model cannot reproduce the "
            "estimates of these tracks"
        )
    return out
