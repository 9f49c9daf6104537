"""The fit itself: :func:`fit_target` (holds, estimates, the moving-block bootstrap's
intervals, the goodness of fit) and its result, :class:`TargetFit`, whose methods take it into
configs (:mod:`.configs`), check it on the held-out holds (:mod:`.heldout`) and write it out
(:mod:`.output`)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uavtrack._utils.checks import check_seed
from uavtrack._utils.fields import check_arg, integer, number
from uavtrack._utils.format import fmt_g
from uavtrack.config import Config
from uavtrack.identify import configs, heldout, output
from uavtrack.identify.estimate import _METHODS, PARAMETERS, Estimate, _estimate, _Settings
from uavtrack.identify.heldout import _PREDICTIONS, _ks
from uavtrack.identify.holds import _PERIOD, _STOPPED, Holds, _holds, _load
from uavtrack.identify.window import _PEAK_BOUNDS, _U_BOUND
from uavtrack.sim.trajectory import STOPPED_SPEED, Track

__all__ = ["TargetFit", "fit_target"]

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
) -> TargetFit:
    """Fits the Section 3.3 target model to ``tracks`` (paths of track CSVs ``t,x,y`` or
    :class:`~uavtrack.sim.Track` objects) over holds of ``period`` seconds, as the module's
    docstring describes: v̄ and ϱ as the ``speed_quantile`` and ``radius_quantile`` quantiles,
    σ_a and the window (σ̄, σ_f, ν1, ν2) by censored maximum likelihood, 95 % intervals from
    ``bootstrap`` replicates of a moving-block bootstrap (blocks of ``block`` seconds, seeded
    by ``seed``; 0 replicates: no intervals), every ``heldout_every``-th hold of each track
    held out for the goodness of fit (``predictions`` model samples per held-out hold). Speeds
    below ``stopped`` (m/s) count as a standstill. The result is the same on every run.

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
    items = [tracks] if isinstance(tracks, Track | str | os.PathLike) else list(tracks)
    if not items:
        raise ValueError("tracks: empty; expected at least one track")
    parts, sources = [], []
    for k, item in enumerate(items):
        tr, lines = _load(item)
        parts.append(_holds(tr, lines, period, stopped, k))
        sources.append(tr.source)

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
    st = _Settings(period, speed_quantile, radius_quantile, stopped)
    values, counts, u_hat = _estimate(fit.v0, fit.v1, fit.dpsi, st)

    # Moving-block bootstrap over the fitted holds of each track.
    per_block = max(1, round(block / period))
    blocks: list[NDArray[np.int64]] = []
    for k in range(len(parts)):
        idx = np.flatnonzero(fit.track == k)
        blocks += [idx[i : i + per_block] for i in range(0, idx.size, per_block)]
    keys = [k for k, _, _ in PARAMETERS]
    reps = np.full((bootstrap, len(keys)), np.nan)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    failed = 0
    for r in range(bootstrap):
        pick = rng.integers(0, len(blocks), len(blocks))
        idx = np.concatenate([blocks[int(i)] for i in pick])
        try:
            vals_r, _, _ = _estimate(fit.v0[idx], fit.v1[idx], fit.dpsi[idx], st, [u_hat])
        except ValueError:
            failed += 1
            continue
        reps[r] = [vals_r[k] for k in keys]
    if bootstrap and failed < bootstrap:
        lo, hi = np.nanquantile(reps, [0.025, 0.975], axis=0)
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
    )
    if result.n_heldout:
        obs, pred = result.observed(), result.predicted()
        result.gof.update({k: _ks(pred[k], obs[k]) for k in ("dx", "dy", "dpsi")})
    return result
