"""Target-model identification: the Section 3.3 parameters from recorded tracks.

:func:`fit_target` estimates the stochastic target model of Section 3.3 (σ_a, the turn-rate
window h with σ̄, σ_f, ν1, ν2, the minimum turn radius ϱ and the top speed v̄) from target tracks
(replay CSVs ``t,x,y``, :func:`uavtrack.sim.read_track_csv`, or :class:`~uavtrack.sim.Track`
objects), with 95 % intervals, a goodness-of-fit check on held-out data and a ``[target]`` TOML
section that a config includes with ``target = "FILE"`` (:mod:`uavtrack.config`). The command
line is ``uavtrack fit-target``; the figure is ``uavtrack plot target-fit``
(:func:`uavtrack.plots.target_fit`).

The estimator
-------------

**The model, per hold of T seconds** (``src/model/target.rs``): from speed v, draw
a ~ N(0, σ_a²) and ω̃ ~ N(0, h(v/v̄)²); the end speed is v' = clamp(v + aT, 0, v̄), the turn rate
ω = clamp(ω̃, ±min(v, v')/ϱ), and (ω, a) are held over the hold (eq. 4, exact, the speed
saturating at 0 and v̄). Given the start speed v, one hold's (v', ω) therefore has the likelihood

- speed: φ((v' − v)/(Tσ_a))/(Tσ_a) for 0 < v' < v̄; P(a ≤ −v/T) = Φ(−v/(Tσ_a)) when the
  target stopped (v' = 0, censored below); P(a ≥ (v̄ − v)/T) when it reached v̄ (censored above);
- turn: φ(ω/h)/h for |ω| < b = min(v, v')/ϱ, with h = h(v/v̄); P(ω̃ ≥ b) = Φ(−b/h) when |ω|
  sits at the bound b (censored; the saturated share is what ϱ explains). A hold with b = 0
  (it starts or ends at a standstill) turns by exactly 0 in the model and carries no
  information about h.

Because the model is Markov in the speed, the holds' likelihoods multiply given their start
speeds: this is a conditional likelihood, and it needs no model of where the tracks start.

**Holds from a track.** Each track is cut into consecutive, non-overlapping holds of T seconds
from its first sample (T must be a whole multiple, at least 2, of the track's sample interval
dt; a track whose times are not uniform, within the gap limit below, is first resampled
linearly onto a uniform grid of interval T/m, m the number of median intervals in T, rounded).
The chords between consecutive samples give the speed |Δp|/dt and the heading of the motion at
the chord's midpoint; within a hold the model's speed and heading are linear in time, so the
speeds and headings at the hold's start and end are extrapolated from the two chords next to
each end (1.5·c₀ − 0.5·c₁: exact for a linear profile; each chord's speed is first divided by
sin(α/2)/(α/2), the ratio of chord to arc for a heading change α per interval). A chord slower
than ``stopped`` (0.1 m/s) has no heading: the heading is held from the last moving chord, and
a boundary speed below ``stopped`` counts as 0. Per hold this gives the start speed v, the
end speed v', the heading change Δψ = ωT and the displacement (dx, dy) along and across the
start heading; Δψ, dx and dy are what the goodness-of-fit check compares with the model. On
tracks simulated from the model with the same T, v, v' and ωT are recovered to 1e-6 m/s and
rad (median), 0.05 m/s and 0.005 rad at worst (where the speed saturates inside the chords
next to a hold's end).

**v̄ and ϱ are bounds**, and their maximum-likelihood estimates are extremes (the largest speed
seen; the smallest radius min(v, v')/|ω| seen), which one bad sample or one manoeuvre the model
cannot make (a vehicle pulling away from a stop into a turn has v ≈ 0 and ω ≠ 0) would decide.
We use quantiles instead: v̄ is the 0.999 quantile (``speed_quantile``) of the holds' boundary
speeds v and v', and ϱ the 0.01 quantile (``radius_quantile``) of r = min(v, v')/|ω| over the
moving holds (min(v, v') ≥ ``stopped``; r = ∞ for a hold that does not turn). On data from the
model both are exact as long as the atom at the bound is larger than the quantile's tail: the
model puts mass on v' = v̄ exactly (Table 4 tracks: 0.4 % of the boundary speeds, above 0.1 %)
and on |ω| = b exactly (Table 4: 17 % of the moving holds, above 1 %). Boundary speeds above
the fitted v̄ are clipped to it (and censored above), and holds that turn tighter than ϱ are
censored at the bound, as the model would have them.

**σ_a and the window** are then maximum-likelihood estimates given v̄ and ϱ: σ_a from the
censored normal speed likelihood (a one-dimensional bounded search), and (σ̄, σ_f, ν1, ν2) from
the censored turn likelihood (L-BFGS-B over unconstrained coordinates that keep σ̄ > 0,
0 < σ_f < σ̄ and 0 < ν1 < ν2 < 1; started from seven windows and the best kept). The window
is C¹ in its parameters, so the search is smooth.

**Intervals: a moving-block bootstrap over holds**, percentile 95 % intervals from
``bootstrap`` (200) replicates, seeded (``seed``), so every run gives the same numbers. Each
replicate draws blocks of ``block`` seconds (30 s) of consecutive fitted holds of a track, with
replacement, and repeats the whole estimator (quantiles, censoring, both likelihoods). We chose
the bootstrap over the observed information because two of the seven estimates are quantiles
(no Hessian), and because on real traffic the model is wrong: the information matrix then no
longer measures the uncertainty, and neighbouring holds are dependent (a turn spans holds; a
stop spans holds), which the blocks keep together. On data from the model (Table 4; 12 data
sets of six 21-minute tracks, 2-s holds) the intervals covered the true value 80 times in 84
(95 %; an interval within 0.1 % of the truth counted as covering it, since those of v̄ and ϱ
collapse onto the atom at the bound). A window parameter that the search leaves at a bound of
its coordinates (ν1 or ν2 → 0 or 1, σ_f → 0 or σ̄) is marked "at the search's bound": the data
push the window's shape out of the family there, and its interval is degenerate.

**Held-out holds.** Every fourth hold of each track (hold numbers 3, 7, 11, … counting from 0;
``heldout_every``) is left out of the fit. For those holds, ``predictions`` (20) samples of the
fitted model are drawn per hold from its observed start speed with
:func:`uavtrack.model.sample_target`, and the distributions of dx, dy and Δψ are compared with
the observed ones: :attr:`TargetFit.gof` holds the two-sample Kolmogorov–Smirnov distances, and
:func:`uavtrack.plots.target_fit` draws the quantile–quantile plots. Section 3.3 does not
describe road traffic well — speeds sit at a limit or at 0, turns happen at intersections, at a
few speeds — and the fit says so there: the heading change of a car is mostly exactly 0 with
tails at the intersections, which a normal turn rate cannot reproduce. On six 20-minute drives
of the simulator's road target (``uavtrack target-track --target road --seed S --minutes 20``,
S = 101…106; ``uavtrack fit-target --period 2``) 87 % of the held-out holds keep their heading
within 0.5° against 17 % of the model's samples, and the Kolmogorov–Smirnov distances are 0.07
(dx), 0.44 (dy) and 0.44 (Δψ), against at most 0.04 on tracks of the model itself.

**Limits.** The parameters are per hold of T seconds: use the fit with ``[solver] period = T``
(the written TOML says which). Tracks must be precise compared with the motion in one sample
interval (the simulator's tracks are exact; GPS tracks should be smoothed first, or the noise
inflates σ_a and σ̄). Tracks are refused (:class:`~uavtrack.exceptions.TrackFileError`, naming
the file, the line and the reason) when a value is not finite, the times do not increase, a
sample interval exceeds 2.5 times the median (a gap: split the track there), the track covers
fewer than two holds, or the target never moves.

Example::

    fit = uavtrack.fit_target(["drive1.csv", "drive2.csv"], period=2.0)
    print(fit.table())
    fit.write("target.toml")          # then, in a config: target = "target.toml"
    cfg = fit.apply(uavtrack.load_preset("quick-stochastic"))
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uavtrack import _core, model
from uavtrack._utils.checks import check_seed
from uavtrack._utils.fields import check_arg, integer, number
from uavtrack._utils.format import fmt_g, text_table
from uavtrack._utils.io import write_atomic
from uavtrack.config import DEFAULT_PRESET, Config, load_preset
from uavtrack.exceptions import TrackFileError
from uavtrack.sim.trajectory import STOPPED_SPEED, Track, read_track_csv

__all__ = [
    "GAP_FACTOR",
    "PARAMETERS",
    "PARTS",
    "Estimate",
    "Holds",
    "TargetFit",
    "fit_target",
    "track_holds",
    "window",
]

Array = NDArray[np.float64]

PARAMETERS: tuple[tuple[str, str, str], ...] = (
    ("max_speed", "v̄", "m/s"),
    ("accel_std", "σ_a", "m/s²"),
    ("turn_rate_peak_std", "σ̄", "rad/s"),
    ("turn_rate_final_std", "σ_f", "rad/s"),
    ("window_nu1", "ν1", ""),
    ("window_nu2", "ν2", ""),
    ("min_turn_radius", "ϱ", "m"),
)
"""The fitted ``[target]`` keys, their symbols and units, in the order of tables and files."""

GAP_FACTOR = 2.5
"""A sample interval longer than this many times the track's median interval is a gap."""

_SAT_TOL = 1e-3  # relative: a speed or turn rate this close to its bound counts as saturated
_TOML_DIGITS = 6  # significant digits of the values written (and applied)

PARTS: dict[str, tuple[str, ...]] = {
    "all": ("max_speed", "accel_std", "turn_rate_peak_std", "turn_rate_final_std", "window_nu1",
            "window_nu2", "min_turn_radius"),
    "speed": ("max_speed", "accel_std", "min_turn_radius"),
}
"""Which fitted ``[target]`` keys :meth:`TargetFit.to_toml` writes and :meth:`TargetFit.apply`
applies: ``all`` of Section 3.3, or only the ``speed`` model (v̄, σ_a and the turn-radius bound
ϱ), leaving the turn-rate window to the including config. On intersection traffic the window's
maximum-likelihood fit describes the tracks better but plans worse than a wider window (the
turns it makes rare are the ones that lose the target; docs/evaluation.md, "Against LGVF on
road traffic"), so ``speed`` is the part to take from such tracks."""
_WINDOW_STARTS = ((0.125, 0.5), (0.05, 0.25), (0.25, 0.75), (0.1, 0.9), (0.4, 0.6),
                  (0.02, 0.1), (0.6, 0.95))
_U_BOUND = 12.0  # bound of the logit coordinates of the window search
_PEAK_BOUNDS = (math.log(1e-4), math.log(50.0))  # bounds of log σ̄ in the search (rad/s)

_PERIOD = number(gt=0, unit="s")
_COUNT = integer(ge=0)
_EVERY = integer(ge=2)
_BLOCK = number(gt=0, unit="s")
_QUANTILE = number(gt=0, lt=1)
_STOPPED = number(gt=0, unit="m/s")
_PREDICTIONS = integer(ge=1)


# ------------------------------------------------------------------------------------------------
# Holds


@dataclass(frozen=True, eq=False, repr=False)
class Holds:
    """The holds of T = ``period`` seconds cut from the tracks, one entry per hold: the track's
    number ``track`` (in the order given) and the hold's number ``index`` in it, its start time
    ``t0`` (s), the start and end speeds ``v0``, ``v1`` (m/s, as estimated; not clipped to v̄),
    the heading change ``dpsi`` = ωT (rad), the displacement ``dx`` along and ``dy`` to the left
    of the start heading (m), and whether it was ``heldout`` of the fit."""

    period: float
    track: NDArray[np.int64]
    index: NDArray[np.int64]
    t0: Array
    v0: Array
    v1: Array
    dpsi: Array
    dx: Array
    dy: Array
    heldout: NDArray[np.bool_]

    def __repr__(self) -> str:
        return (f"Holds(n={self.n}, period={self.period:g} s, "
                f"heldout={int(self.heldout.sum())})")

    @property
    def n(self) -> int:
        """The number of holds."""
        return int(self.t0.size)

    @property
    def accel(self) -> Array:
        """(v1 − v0)/T, m/s² (the model's a where the speed does not saturate)."""
        return (self.v1 - self.v0) / self.period

    @property
    def turn_rate(self) -> Array:
        """Δψ/T, rad/s (the model's ω)."""
        return self.dpsi / self.period

    def select(self, mask: NDArray[np.bool_]) -> Holds:
        """The holds where ``mask`` is true."""
        return Holds(self.period, self.track[mask], self.index[mask], self.t0[mask],
                     self.v0[mask], self.v1[mask], self.dpsi[mask], self.dx[mask],
                     self.dy[mask], self.heldout[mask])


def _data_lines(path: Path) -> NDArray[np.int64]:
    """The line number of each data row of a track CSV (as read_track_csv counts them)."""
    with path.open(newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        next(reader, None)
        lines = [reader.line_num for rec in reader if rec and any(c.strip() for c in rec)]
    return np.asarray(lines, dtype=np.int64)


class _Where:
    """Names a sample of a track in messages: the file's line, or the sample's index."""

    def __init__(self, name: str, t: Array, lines: NDArray[np.int64] | None) -> None:
        self.name, self.t, self.lines = name, t, lines

    def __call__(self, i: int) -> str:
        if self.lines is not None and 0 <= i < self.lines.size:
            return f"{self.name}: line {int(self.lines[i])}"
        return f"{self.name}: sample {i} (t = {fmt_g(float(self.t[i]))} s)"

    def span(self) -> str:
        if self.lines is not None and self.lines.size:
            return f"{self.name}: lines {int(self.lines[0])}-{int(self.lines[-1])}"
        return f"{self.name}: samples 0-{self.t.size - 1}"


def _load(item: Any) -> tuple[Track, NDArray[np.int64] | None]:
    if isinstance(item, Track):
        return item, None
    if isinstance(item, str | os.PathLike):
        path = Path(item)
        track = read_track_csv(path)
        return track, _data_lines(path)
    raise ValueError(f"tracks: {type(item).__name__}; expected paths of track CSVs or "
                     "uavtrack.sim.Track objects")


def _uniform(track: Track, lines: NDArray[np.int64] | None,
             period: float) -> tuple[Array, Array, Array, float, int, _Where]:
    """The track's samples on a uniform grid, its interval dt and the samples per hold."""
    t, x, y = (np.asarray(a, dtype=np.float64) for a in (track.t, track.x, track.y))
    where = _Where(track.source, t, lines)
    for name, a in (("t", t), ("x", x), ("y", y)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            i = int(bad[0])
            raise TrackFileError(f"{where(i)}: {name} = {float(a[i])!r}; expected finite values")
    if t.size < 2:
        raise TrackFileError(f"{track.source}: {t.size} sample(s); a track needs at least 2")
    dts = np.diff(t)
    bad = np.flatnonzero(dts <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise TrackFileError(f"{where(i)}: t = {fmt_g(t[i])} s is not after the previous time "
                             f"{fmt_g(t[i - 1])} s; expected strictly increasing times")
    dt = float(np.median(dts))
    gaps = np.flatnonzero(dts > GAP_FACTOR * dt)
    if gaps.size:
        i = int(gaps[0]) + 1
        raise TrackFileError(
            f"{where(i)}: a gap: t = {fmt_g(t[i])} s comes {fmt_g(dts[i - 1], 4)} s after the "
            f"previous sample, {fmt_g(dts[i - 1] / dt, 3)}× the median interval "
            f"{fmt_g(dt, 6)} s (at most {GAP_FACTOR:g}× is accepted); split the track at the "
            "gap")
    steps = period / dt
    m = round(steps)
    irregular = bool(np.max(np.abs(dts - dt)) > 1e-6 * dt)
    if m < 2 or (abs(steps - m) > 1e-6 * steps and not irregular):
        raise TrackFileError(
            f"{track.source}: the period T = {fmt_g(period)} s is not a whole multiple, at "
            f"least 2, of the track's sample interval dt = {fmt_g(dt, 6)} s (T/dt = "
            f"{fmt_g(steps, 6)}); choose a period that is")
    if irregular:  # resample onto a uniform grid of T/m, m = T/(median interval) rounded
        dt = period / m
        n = math.floor((t[-1] - t[0]) / dt + 1e-9) + 1
        tu = t[0] + np.arange(n) * dt
        x, y, t = np.interp(tu, t, x), np.interp(tu, t, y), tu
    return t, x, y, dt, m, where


def track_holds(track: Track | str | os.PathLike[str], period: float = 2.0, *,
                stopped: float = STOPPED_SPEED) -> Holds:
    """The holds of T = ``period`` seconds of one track (a :class:`Track` or the path of a
    track CSV), consecutive from its first sample, with the per-hold quantities of the module's
    docstring (none held out). :class:`~uavtrack.exceptions.TrackFileError` names the file,
    the line and the reason for a track that cannot be used."""
    period = check_arg("period", period, _PERIOD)
    stopped = check_arg("stopped", stopped, _STOPPED)
    tr, lines = _load(track)
    return _holds(tr, lines, period, stopped, 0)


def _holds(track: Track, lines: NDArray[np.int64] | None, period: float, stopped: float,
           number_: int) -> Holds:
    t, x, y, dt, m, where = _uniform(track, lines, period)
    dxc, dyc = np.diff(x), np.diff(y)
    speed = np.hypot(dxc, dyc) / dt
    moving = speed >= stopped
    if not moving.any():
        raise TrackFileError(f"{where.span()}: the target never moves (every speed below "
                             f"{fmt_g(stopped)} m/s); nothing to fit")
    n_holds = (t.size - 1) // m
    if n_holds < 2:
        raise TrackFileError(
            f"{where(t.size - 1)}: the track ends at t = {fmt_g(t[-1])} s after "
            f"{fmt_g(t[-1] - t[0])} s: {n_holds} hold(s) of T = {fmt_g(period)} s; at least "
            f"two holds ({fmt_g(2 * period)} s) are needed")
    # Chord headings: held from the last moving chord (the first moving one before it).
    idx = np.where(moving, np.arange(speed.size), -1)
    idx = np.maximum.accumulate(idx)
    idx[idx < 0] = int(np.flatnonzero(moving)[0])
    heading = np.unwrap(np.arctan2(dyc, dxc)[idx])
    k = n_holds * m
    s = speed[:k].reshape(n_holds, m)
    h = heading[:k].reshape(n_holds, m)
    mv = moving[:k].reshape(n_holds, m)
    # A chord of an arc is shorter than the arc by sin(α/2)/(α/2), α the heading change over
    # one interval (the hold's mean, from its first and last chords).
    half = 0.5 * (h[:, -1] - h[:, 0]) / (m - 1)
    safe = np.where(np.abs(half) > 1e-8, half, 1.0)
    s = s * np.where(np.abs(half) > 1e-8, safe / np.sin(safe), 1.0)[:, None]
    v0 = np.maximum(1.5 * s[:, 0] - 0.5 * s[:, 1], 0.0)
    v1 = np.maximum(1.5 * s[:, -1] - 0.5 * s[:, -2], 0.0)
    psi0 = np.where(mv[:, 0] & mv[:, 1], 1.5 * h[:, 0] - 0.5 * h[:, 1], h[:, 0])
    psi1 = np.where(mv[:, -1] & mv[:, -2], 1.5 * h[:, -1] - 0.5 * h[:, -2], h[:, -1])
    start = np.arange(n_holds) * m
    ex, ey = x[start + m] - x[start], y[start + m] - y[start]
    c, sn = np.cos(psi0), np.sin(psi0)
    index = np.arange(n_holds, dtype=np.int64)
    return Holds(period, np.full(n_holds, number_, dtype=np.int64), index, t[start],
                 v0, v1, psi1 - psi0, c * ex + sn * ey, -sn * ex + c * ey,
                 np.zeros(n_holds, dtype=bool))


# ------------------------------------------------------------------------------------------------
# The estimator


def window(nu: Array, peak: float, final: float, nu1: float, nu2: float) -> Array:
    """h(ν) of Section 3.3 (rad/s), vectorized, with the window's parameters given directly
    (``src/model/target.rs``, ``turn_rate_std``)."""
    nu = np.asarray(nu, dtype=np.float64)
    rise = 0.5 * peak * (1.0 + np.cos(np.pi * (nu - nu1) / nu1))
    fall = 0.5 * (peak - final) * (1.0 + np.cos(np.pi * (nu - nu2) / (1.0 - nu2))) + final
    return np.where(nu <= 0, 0.0, np.where(nu < nu1, rise, np.where(
        nu < nu2, peak, np.where(nu < 1.0, fall, final))))


def _expit(u: float) -> float:
    return 1.0 / (1.0 + math.exp(-u))


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


def _window_params(u: Sequence[float] | Array) -> tuple[float, float, float, float]:
    peak = math.exp(float(u[0]))
    nu1 = _expit(float(u[2]))
    return peak, peak * _expit(float(u[1])), nu1, nu1 + (1.0 - nu1) * _expit(float(u[3]))


def _fit_accel(acc: Array, c_low: Array, c_high: Array) -> float:
    """ML σ_a of a ~ N(0, σ²) from observed ``acc``, a ≤ ``c_low`` and a ≥ ``c_high``."""
    from scipy.optimize import minimize_scalar
    from scipy.special import log_ndtr

    n, ss = acc.size, float(np.sum(acc * acc))

    def nll(ls: float) -> float:
        s = math.exp(ls)
        return float(n * ls + ss / (2 * s * s) - np.sum(log_ndtr(c_low / s))
                     - np.sum(log_ndtr(-c_high / s)))

    res = minimize_scalar(nll, bounds=(math.log(1e-6), math.log(1e3)), method="bounded",
                          options={"xatol": 1e-10})
    return math.exp(float(res.x))


def _window_grad(nu: Array, p: tuple[float, float, float, float]) -> tuple[Array, Array]:
    """h(ν) and its derivatives (∂P, ∂F, ∂ν1, ∂ν2) (4, N) in the window's parameters."""
    peak, final, nu1, nu2 = p
    d = np.zeros((4, nu.size))
    h = np.zeros(nu.size)
    rise = (nu > 0) & (nu < nu1)
    flat = (nu >= nu1) & (nu < nu2)
    fall = (nu >= nu2) & (nu < 1.0)
    top = nu >= 1.0
    x = np.pi * nu[rise] / nu1
    h[rise] = 0.5 * peak * (1.0 - np.cos(x))
    d[0, rise] = 0.5 * (1.0 - np.cos(x))
    d[2, rise] = -0.5 * peak * np.sin(x) * x / nu1
    h[flat] = peak
    d[0, flat] = 1.0
    th = np.pi * (nu[fall] - nu2) / (1.0 - nu2)
    c = 1.0 + np.cos(th)
    h[fall] = 0.5 * (peak - final) * c + final
    d[0, fall] = 0.5 * c
    d[1, fall] = 1.0 - 0.5 * c
    d[3, fall] = -0.5 * (peak - final) * np.sin(th) * np.pi * (nu[fall] - 1.0) / (1.0 - nu2) ** 2
    h[top] = final
    d[1, top] = 1.0
    return h, d


def _fit_turn(nu_u: Array, w_u: Array, nu_s: Array, b_s: Array,
              starts: Sequence[Sequence[float]]) -> tuple[float, ...]:
    """ML window coordinates u from uncensored |ω| ``w_u`` at ``nu_u`` and holds at their
    bound ``b_s`` at ``nu_s``; the best of the searches from ``starts`` (L-BFGS-B with the
    analytic gradient)."""
    from scipy.optimize import minimize
    from scipy.special import log_ndtr

    total = max(nu_u.size + nu_s.size, 1)
    nu = np.concatenate([nu_u, nu_s])
    k = nu_u.size
    log_2pi = 0.5 * math.log(2 * math.pi)

    def nll(u: Array) -> tuple[float, Array]:
        s1, s2, s3 = _expit(u[1]), _expit(u[2]), _expit(u[3])
        p = _window_params(u)
        peak, final, nu1, _ = p
        h, d = _window_grad(nu, p)
        ok = h > 1e-300
        h = np.where(ok, h, 1e-300)
        hu, hs = h[:k], h[k:]
        z = w_u / hu
        zs = -b_s / hs
        log_phi = log_ndtr(zs)
        f = float(np.sum(np.log(hu) + 0.5 * z * z) - np.sum(log_phi))
        # d(nll)/dh per hold, then the chain rule to the window's parameters and to u.
        mills = np.exp(-0.5 * zs * zs - log_2pi - log_phi)
        g = np.concatenate([1.0 / hu - z * z / hu, -mills * b_s / (hs * hs)]) * ok
        gp = d @ g
        grad = np.array([
            gp[0] * peak + gp[1] * final,
            gp[1] * peak * s1 * (1 - s1),
            (gp[2] + gp[3] * (1 - s3)) * s2 * (1 - s2),
            gp[3] * (1 - nu1) * s3 * (1 - s3),
        ])
        return f / total, grad / total

    bounds = [_PEAK_BOUNDS] + [(-_U_BOUND, _U_BOUND)] * 3
    best: tuple[float, tuple[float, ...]] | None = None
    for u0 in starts:
        res = minimize(nll, np.asarray(u0, dtype=np.float64), jac=True, method="L-BFGS-B",
                       bounds=bounds, options={"maxiter": 1000, "ftol": 1e-13, "gtol": 1e-9})
        if best is None or float(res.fun) < best[0]:
            best = (float(res.fun), tuple(float(v) for v in res.x))
    assert best is not None
    return best[1]


def _window_starts(w: Array) -> list[tuple[float, ...]]:
    peak = max(2.0 * float(np.sqrt(np.mean(w * w))) if w.size else 0.1, 1e-3)
    out: list[tuple[float, ...]] = []
    for nu1, nu2 in _WINDOW_STARTS:
        out.append((math.log(peak), _logit(0.2), _logit(nu1), _logit((nu2 - nu1) / (1 - nu1))))
    return out


@dataclass(frozen=True)
class _Settings:
    period: float
    speed_quantile: float
    radius_quantile: float
    stopped: float


def _estimate(v0: Array, v1: Array, dpsi: Array, st: _Settings,
              starts: Sequence[Sequence[float]] | None = None,
              ) -> tuple[dict[str, float], dict[str, int], tuple[float, ...]]:
    """The seven estimates from the holds' (v0, v1, Δψ), the holds each used, and the window's
    search coordinates (the start of the bootstrap's searches)."""
    big_t = st.period
    omega = np.abs(dpsi) / big_t
    vbar = float(np.quantile(np.concatenate([v0, v1]), st.speed_quantile,
                             method="inverted_cdf"))
    if vbar < st.stopped:
        raise ValueError(f"the {st.speed_quantile:g} quantile of the speeds is "
                         f"{fmt_g(vbar, 4)} m/s, below {fmt_g(st.stopped)} m/s: the targets "
                         "hardly move")
    a0 = np.where(v0 < st.stopped, 0.0, np.minimum(v0, vbar))
    a1 = np.where(v1 < st.stopped, 0.0, np.minimum(v1, vbar))
    slow = np.minimum(a0, a1)
    moving = slow > 0
    if not moving.any():
        raise ValueError("no hold moves from start to end; ϱ and the turn-rate window cannot "
                         "be identified")
    with np.errstate(divide="ignore"):
        radii = np.where(omega[moving] > 0, slow[moving] / omega[moving], np.inf)
    rho = float(np.quantile(radii, st.radius_quantile, method="inverted_cdf"))
    if not math.isfinite(rho):
        raise ValueError("almost no hold turns; ϱ and the turn-rate window cannot be "
                         "identified")
    # σ_a: the censored normal likelihood of the end speeds.
    top = vbar * (1.0 - _SAT_TOL)
    stopped_end, at_top = a1 == 0.0, a1 >= top
    low = stopped_end & (a0 > 0)
    high = at_top & (a0 < top)
    free = ~(stopped_end | at_top)
    sigma_a = _fit_accel((a1[free] - a0[free]) / big_t, -a0[low] / big_t,
                         (vbar - a0[high]) / big_t)
    # The window: the censored normal likelihood of the turn rates.
    use = moving  # a0 > 0 and b > 0
    b = slow[use] / rho
    nu = a0[use] / vbar
    w = omega[use]
    sat = w >= b * (1.0 - _SAT_TOL)
    u = _fit_turn(nu[~sat], w[~sat], nu[sat], b[sat],
                  _window_starts(w[~sat]) if starts is None else starts)
    peak, final, nu1, nu2 = _window_params(u)
    values = {"max_speed": vbar, "accel_std": sigma_a, "turn_rate_peak_std": peak,
              "turn_rate_final_std": final, "window_nu1": nu1, "window_nu2": nu2,
              "min_turn_radius": rho}
    n_turn = int(use.sum())
    counts = {"max_speed": int(v0.size), "accel_std": int((free | low | high).sum()),
              "turn_rate_peak_std": n_turn, "turn_rate_final_std": n_turn,
              "window_nu1": n_turn, "window_nu2": n_turn, "min_turn_radius": int(moving.sum())}
    return values, counts, u


_METHODS = {
    "max_speed": "{q} quantile of the boundary speeds",
    "accel_std": "censored ML",
    "turn_rate_peak_std": "censored ML",
    "turn_rate_final_std": "censored ML",
    "window_nu1": "censored ML",
    "window_nu2": "censored ML",
    "min_turn_radius": "{q} quantile of min(v, v')/|ω|",
}


@dataclass(frozen=True)
class Estimate:
    """One fitted parameter: the ``[target]`` key, its symbol and unit, the estimate ``value``,
    the 95 % interval [``low``, ``high``] (NaN without a bootstrap), the number of ``holds``
    it used and ``how`` it was estimated."""

    key: str
    symbol: str
    unit: str
    value: float
    low: float
    high: float
    holds: int
    how: str

    @property
    def interval(self) -> tuple[float, float]:
        """The 95 % interval (low, high)."""
        return (self.low, self.high)


def _ks(a: Array, b: Array) -> float:
    """The two-sample Kolmogorov–Smirnov distance sup |F_a − F_b|."""
    a, b = np.sort(a), np.sort(b)
    grid = np.concatenate([a, b])
    fa = np.searchsorted(a, grid, side="right") / a.size
    fb = np.searchsorted(b, grid, side="right") / b.size
    return float(np.max(np.abs(fa - fb)))


def _round(x: float, digits: int = _TOML_DIGITS) -> float:
    return float(f"{x:.{digits}g}")


# ------------------------------------------------------------------------------------------------
# The result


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
        return (f"TargetFit(T={self.period:g} s, holds={self.n_fit}+{self.n_heldout} held out, "
                f"{vals})")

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
        keys = _parts(parts)
        vals = {k: _round(v) for k, v in self.values.items()}
        exact = self.values
        # Rounding must not break the constraints between keys.
        if not vals["turn_rate_final_std"] <= vals["turn_rate_peak_std"]:
            vals["turn_rate_final_std"] = exact["turn_rate_final_std"]
            vals["turn_rate_peak_std"] = exact["turn_rate_peak_std"]
        if not 0 < vals["window_nu1"] < vals["window_nu2"] < 1:
            vals["window_nu1"], vals["window_nu2"] = exact["window_nu1"], exact["window_nu2"]
        for k in ("max_speed", "min_turn_radius"):
            if not vals[k] > 0:
                vals[k] = exact[k]
        return {"target": {k: v for k, v in vals.items() if k in keys}}

    def speed_axis(self, step: float = 1.0, *, start: float = 0.0,
                   below: float | None = None) -> dict[str, float]:
        """A ``[grid] speed`` axis ``{start, stop, step}`` (m/s) for the fitted v̄: the largest
        stop ``start + k·step`` at or below v̄ (and below ``below``, an airspeed, if given)."""
        step = check_arg("step", step, number(gt=0, unit="m/s"))
        vbar = self.config_overrides()["target"]["max_speed"]
        k = math.floor((vbar - start) / step + 1e-9)
        if below is not None:
            while k > 0 and start + k * step >= below:
                k -= 1
        return {"start": float(start), "stop": float(start + max(k, 0) * step),
                "step": float(step)}

    def apply(self, config: Config, parts: str = "all") -> Config:
        """``config`` with the fitted ``[target]`` values (:meth:`config_overrides`); for a
        stochastic config whose speed axis tops above the fitted v̄, the axis is cut to it
        (same start and step, :meth:`speed_axis`). The config must hold with the fit's period:
        the parameters are per hold of T seconds (ValueError otherwise)."""
        if not math.isclose(config.solver.period, self.period, rel_tol=1e-9):
            raise ValueError(
                f"{config.name}: solver.period = {fmt_g(config.solver.period)} s, but the target "
                f"model was fitted with holds of T = {fmt_g(self.period)} s (its parameters are "
                f"per hold): fit with --period {fmt_g(config.solver.period)} or set [solver] "
                f"period = {fmt_g(self.period)}")
        over: dict[str, Any] = self.config_overrides(parts)
        ax = config.grid.speed
        vbar = over["target"]["max_speed"]
        if config.model == "stochastic" and ax.stop > vbar * (1 + 1e-9):
            over["grid"] = {"speed": self.speed_axis(ax.step, start=ax.start,
                                                     below=config.uav.airspeed)}
        return config.with_overrides(over)

    def model_config(self, base: Config | None = None) -> Config:
        """A config of the fitted model at the fit's period, for sampling it
        (:func:`uavtrack.model.sample_target`): ``base`` (default: the default preset) with the
        fitted ``[target]``, ``[solver] period`` = T, the speed axis cut to v̄ and, where T
        needs it, the roll library's dead time and step fitted into T."""
        base = load_preset(DEFAULT_PRESET) if base is None else base
        over: dict[str, Any] = self.config_overrides()
        over["solver"] = {"period": self.period}
        ax = base.grid.speed
        over["grid"] = {"speed": self.speed_axis(ax.step, start=ax.start,
                                                 below=base.uav.airspeed)}
        rr = base.roll_response
        fix: dict[str, Any] = {}
        if rr.dead_time[1] >= self.period:
            fix["dead_time"] = [0.0, self.period / 2]
        steps = self.period / rr.dt
        if abs(steps - round(steps)) > 1e-9 * steps:
            fix["dt"] = self.period / math.ceil(steps)
        if fix:
            over["uav"] = {"roll_response": fix}
        return base.with_overrides(over)

    # -- goodness of fit -------------------------------------------------------------------------

    def observed(self) -> dict[str, Array]:
        """The held-out holds' ``dx``, ``dy`` (m) and ``dpsi`` (rad)."""
        h = self.holds.select(self.holds.heldout)
        return {"dx": h.dx, "dy": h.dy, "dpsi": h.dpsi}

    def predicted(self, per_hold: int | None = None, *, seed: int | None = None
                  ) -> dict[str, Array]:
        """Samples of the fitted model after one hold from the held-out holds' start speeds
        (clipped to [0, v̄], below 0.1 m/s taken as 0), ``per_hold`` per hold (default: the
        fit's ``predictions``), drawn by :func:`uavtrack.model.sample_target` with ``seed``
        (default: the fit's): ``dx``, ``dy`` (m), ``dpsi`` (rad) and ``v0`` (m/s)."""
        n = int(self.settings["predictions"]) if per_hold is None else \
            check_arg("per_hold", per_hold, _PREDICTIONS)
        seed = self.seed if seed is None else check_seed(seed)
        cfg = self.model_config()
        vbar = cfg.target.max_speed
        v = self.holds.v0[self.holds.heldout]
        v = np.where(v < self.settings["stopped"], 0.0, np.minimum(v, vbar))
        v = np.repeat(v, n)
        if v.size == 0:
            return {k: np.zeros(0) for k in ("dx", "dy", "dpsi", "v0")}
        s = model.sample_target(v, cfg, seed=seed)
        return {"dx": s["dx"], "dy": s["dy"], "dpsi": s["dpsi"], "v0": v}

    # -- output ----------------------------------------------------------------------------------

    def _interval(self, e: Estimate, digits: int = 4) -> str:
        if not (math.isfinite(e.low) and math.isfinite(e.high)):
            return "n/a"
        return f"[{fmt_g(e.low, digits)}, {fmt_g(e.high, digits)}]"

    def _describe_ci(self) -> str:
        if self.bootstrap == 0:
            return "no intervals (bootstrap = 0)"
        failed = f", {self.failed} failed" if self.failed else ""
        return (f"95 % intervals: moving-block bootstrap over holds, {self.bootstrap} "
                f"replicates{failed}, blocks of {self.block} holds, seed {self.seed}")

    def table(self) -> str:
        """The estimates as a text table with their intervals, hold counts and methods, the
        speed range and the goodness of fit."""
        rows = [(e.key, e.symbol, fmt_g(e.value, 4), self._interval(e), e.unit or "-",
                 str(e.holds), e.how) for e in self.estimates.values()]
        head = (f"Section 3.3 target model fitted to {len(self.sources)} track(s), holds of "
                f"T = {fmt_g(self.period)} s: {self.n_fit} fitted, {self.n_heldout} held out "
                f"(every {int(self.settings['heldout_every'])}th)")
        table = text_table(("key", "symbol", "estimate", "95 % interval", "unit", "holds",
                            "how"), rows, left={0, 1, 4, 6})
        return "\n".join([head, self._describe_ci(), table, self._speeds_line(),
                          self._gof_line()])

    def _speeds_line(self) -> str:
        h = self.holds.select(~self.holds.heldout)
        v = np.concatenate([h.v0, h.v1])
        stopped = float(np.mean(v < self.settings["stopped"]))
        return (f"speeds: {fmt_g(float(v.min()), 3)} to {fmt_g(float(v.max()), 4)} m/s, "
                f"mean {fmt_g(float(v.mean()), 3)} m/s, {100 * stopped:.1f} % stopped "
                "(boundary speeds of the fitted holds)")

    def _gof_line(self) -> str:
        if not self.gof:
            return "goodness of fit: no held-out holds"
        g = self.gof
        return (f"goodness of fit on the {self.n_heldout} held-out holds (Kolmogorov-Smirnov "
                f"distance, fitted model vs observed; 0 = same distribution): dx {g['dx']:.3f}, "
                f"dy {g['dy']:.3f}, dpsi {g['dpsi']:.3f}")

    def to_toml(self, parts: str = "all") -> str:
        """A ``[target]`` section with the fitted values of ``parts`` (:data:`PARTS`,
        :meth:`config_overrides`) and comments: each estimate's interval and hold count (those
        not written as comments), the holds fitted and held out, the period to solve with, and
        a ``[grid] speed`` axis for the fitted v̄. A config includes it with
        ``target = "FILE"``."""
        import textwrap

        vals = self.config_overrides("all")["target"]
        written = _parts(parts)
        names = ", ".join(Path(s).name for s in self.sources)
        paragraphs = [
            f"Section 3.3 target model fitted by `uavtrack fit-target` (uavtrack "
            f"{_core.__version__}) to {len(self.sources)} track(s): {names}.",
            f"Holds of T = {fmt_g(self.period)} s: {self.n_fit} fitted, {self.n_heldout} held "
            f"out (every {int(self.settings['heldout_every'])}th hold of each track) for the "
            "goodness of fit. The parameters are per hold: solve with [solver] period = "
            f"{fmt_g(self.period)}.",
            f"{self._describe_ci()}.",
            self._gof_line() + ".",
            self._speeds_line() + ".",
            f"The fitted v̄ is {fmt_g(vals['max_speed'], 6)} m/s: a stochastic config's speed "
            "axis W must stop at or below it (and below the airspeed, 18 m/s in the presets), "
            "e.g. with the step of paper-stochastic or of quick-stochastic:",
        ]
        lines = []
        for k, text in enumerate(paragraphs):
            if k in (2, len(paragraphs) - 1):
                lines.append("#")
            lines += textwrap.wrap(text, 98, initial_indent="# ", subsequent_indent="# ",
                                   break_on_hyphens=False)
        lines.append("#   [grid]")
        for step, who in ((1.0, "paper-stochastic"), (3.0, "quick-stochastic")):
            ax = self.speed_axis(step, below=18.0)
            lines.append(f"#   speed = {{ start = {ax['start']!r}, stop = {ax['stop']!r}, "
                         f"step = {ax['step']!r} }}   # {who}")
        lines += ["", "[target]"]
        width = max(len(f"{k} = {v!r}") for k, v in vals.items())
        if written != PARTS["all"]:
            lines.insert(-1, f"# Written: the {parts} part ({', '.join(written)}); the other "
                             "estimates follow as comments, the including config keeps its own.")
        for key, e in self.estimates.items():
            text = f"{'' if key in written else '# '}{key} = {vals[key]!r}"
            unit = f" ({e.unit})" if e.unit else ""
            ci = self._interval(e, 6)
            lines.append(f"{text.ljust(width)}   # {e.symbol}{unit}, 95 % {ci}, {e.holds} "
                         f"holds, {e.how}")
        lines.append("")
        return "\n".join(lines)

    def write(self, path: str | os.PathLike[str], parts: str = "all") -> Path:
        """Writes :meth:`to_toml` (of ``parts``) to ``path``, atomically; returns the path."""
        dest = Path(path)
        if dest.is_dir():
            raise ValueError(f"{dest}: is a directory; expected a file path")
        return write_atomic(dest, self.to_toml(parts))


def _parts(parts: str) -> tuple[str, ...]:
    if parts not in PARTS:
        raise ValueError(f"parts = {parts!r}: expected one of {', '.join(map(repr, PARTS))}")
    return PARTS[parts]


# ------------------------------------------------------------------------------------------------
# fit_target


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

    allh = Holds(period, cat("track"), cat("index"), cat("t0"), cat("v0"), cat("v1"),
                 cat("dpsi"), cat("dx"), cat("dy"),
                 np.concatenate([p.index % heldout_every == heldout_every - 1 for p in parts]))
    fit = allh.select(~allh.heldout)
    if fit.n < 10:
        raise ValueError(f"{fit.n} holds to fit (after holding out every {heldout_every}th); "
                         f"at least 10 are needed: give longer tracks or a shorter period")
    st = _Settings(period, speed_quantile, radius_quantile, stopped)
    values, counts, u_hat = _estimate(fit.v0, fit.v1, fit.dpsi, st)

    # Moving-block bootstrap over the fitted holds of each track.
    per_block = max(1, round(block / period))
    blocks: list[NDArray[np.int64]] = []
    for k in range(len(parts)):
        idx = np.flatnonzero(fit.track == k)
        blocks += [idx[i:i + per_block] for i in range(0, idx.size, per_block)]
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
        estimates[key] = Estimate(key, symbol, unit, values[key], float(lo[j]), float(hi[j]),
                                  counts[key], how)
    settings = {"speed_quantile": speed_quantile, "radius_quantile": radius_quantile,
                "stopped": stopped, "heldout_every": heldout_every, "predictions": predictions,
                "block_seconds": block}
    result = TargetFit(period, estimates, allh, fit.n, allh.n - fit.n, tuple(sources),
                       bootstrap, seed, per_block, failed, {}, settings)
    if result.n_heldout:
        obs, pred = result.observed(), result.predicted()
        result.gof.update({k: _ks(pred[k], obs[k]) for k in ("dx", "dy", "dpsi")})
    return result
