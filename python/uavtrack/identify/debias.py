"""The estimates of noisy tracks, corrected by simulation (the module docstring of
:mod:`uavtrack.identify`, "Noisy and sparse tracks"): the smoother leaves part of the noise in
the speeds and headings and smooths part of the motion away, so the estimator of
:mod:`.estimate`, applied to smoothed holds, is biased. We correct it by indirect inference:
find the parameters θ whose simulated tracks (the Section 3.3 model, sampled like the data,
with the same white position noise, smoothed and estimated by the same code) give the
estimates the data gave.

The search runs in the coordinates c of the estimates (log v̄, log σ_a, log ϱ and the
window's search coordinates of :mod:`.window`) and iterates c ← c + (ĉ_data − ĉ_sim(c)) from
c = ĉ_data, with common random numbers (the same seeds every iteration), each step at most
log 2 (a factor of two) per coordinate, until the largest |ĉ_data − ĉ_sim(c)| is below
``_TOL`` or after ``_ITERATIONS`` steps."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uavtrack import model
from uavtrack._utils.format import fmt_g
from uavtrack.identify.configs import _model_config
from uavtrack.identify.estimate import PARAMETERS, _estimate, _Settings
from uavtrack.identify.holds import Holds, _smoothed_holds, _Uniform, _Where
from uavtrack.identify.smooth import Smoothed, smooth_coordinates
from uavtrack.identify.window import _U_BOUND, _logit, _window_params
from uavtrack.sim.targets import zoh_states

Array = NDArray[np.float64]

_ITERATIONS = 15
_TOL = 0.02  # largest |ĉ_data − ĉ_sim| in coordinates (about 2 % of a positive parameter)
_STEP = math.log(2.0)  # the largest step per coordinate and iteration
_KEYS = [k for k, _, _ in PARAMETERS]


def to_coords(values: dict[str, float]) -> Array:
    """The coordinates c of a set of estimates (keys of :data:`PARAMETERS`)."""
    peak, final = values["turn_rate_peak_std"], values["turn_rate_final_std"]
    nu1, nu2 = values["window_nu1"], values["window_nu2"]

    def lg(p: float) -> float:
        p = min(max(p, 1e-9), 1 - 1e-9)
        return max(min(_logit(p), _U_BOUND), -_U_BOUND)

    return np.array(
        [
            math.log(values["max_speed"]),
            math.log(values["accel_std"]),
            math.log(peak),
            lg(final / peak),
            lg(nu1),
            lg((nu2 - nu1) / (1 - nu1)),
            math.log(values["min_turn_radius"]),
        ]
    )


def from_coords(c: Array) -> dict[str, float]:
    """The estimates of coordinates ``c`` (the inverse of :func:`to_coords`)."""
    peak, final, nu1, nu2 = _window_params(c[2:6])
    return {
        "max_speed": math.exp(c[0]),
        "accel_std": math.exp(c[1]),
        "turn_rate_peak_std": peak,
        "turn_rate_final_std": final,
        "window_nu1": nu1,
        "window_nu2": nu2,
        "min_turn_radius": math.exp(c[6]),
    }


@dataclass(frozen=True)
class Design:
    """What the simulated data copy of the recorded: the hold ``period`` T and sample interval
    ``dt`` (s), the number of samples and the start speed (m/s) of each simulated track, the
    white position noise ``sigma_n`` (m), the smoother's ``accel_density`` q (m²/s³, the
    data's), the seed, the estimator's settings, and the speed band (m/s) of the increments
    that stand for σ_a (:func:`increment_accel`)."""

    period: float
    dt: float
    samples: tuple[int, ...]
    start_speeds: tuple[float, ...]
    sigma_n: float
    accel_density: float
    seed: int
    settings: _Settings
    band: tuple[float, float]


def simulate(values: dict[str, float], d: Design) -> list[tuple[Array, Array]]:
    """Tracks (x, y) of the Section 3.3 model with ``values``, sampled every ``d.dt`` s from
    the design's start speeds, with the design's white position noise added."""
    cfg = _model_config(values, d.period)
    vbar = cfg.target.max_speed
    m = round(d.period / d.dt)
    n_tracks = len(d.samples)
    n_holds = -(-(max(d.samples) - 1) // m)
    rng = np.random.default_rng(np.random.SeedSequence([d.seed, 0x51AB]))
    state = np.zeros((n_tracks, 4))
    state[:, 2] = rng.uniform(0.0, 2 * math.pi, n_tracks)
    state[:, 3] = np.minimum(np.asarray(d.start_speeds), vbar)
    xy = np.empty((n_tracks, n_holds * m + 1, 2))
    xy[:, 0] = state[:, :2]
    seeds = rng.integers(0, 2**63, n_holds)
    for k in range(n_holds):
        s = model.sample_target(state[:, 3], cfg, seed=int(seeds[k]))
        inner = zoh_states(
            state, s["turn_rate"], s["accel"], period=d.period, max_speed=vbar, n_out=m
        )
        xy[:, k * m + 1 : (k + 1) * m + 1] = inner[:, :, :2]
        state = inner[:, -1]
    xy += rng.normal(0.0, d.sigma_n, xy.shape)
    return [(xy[i, :n, 0], xy[i, :n, 1]) for i, n in enumerate(d.samples)]


def simulated_holds(values: dict[str, float], d: Design) -> Holds:
    """The holds of :func:`simulate`'s tracks, extracted as the data's (the smoother's q
    estimated from them, the design's noise)."""
    tracks = simulate(values, d)
    q = d.accel_density
    m = round(d.period / d.dt)
    parts = []
    for n in sorted({x.size for x, _ in tracks}):  # smoothed together, by length
        ks = [k for k, (x, _) in enumerate(tracks) if x.size == n]
        z = np.concatenate([np.stack(tracks[k]) for k in ks])
        pos, vel, vstd = smooth_coordinates(z, d.dt, sigma_n=d.sigma_n, q=q)
        t = np.arange(n) * d.dt
        for j, k in enumerate(ks):
            x, y = tracks[k]
            u = _Uniform(t, x, y, d.dt, m, _Where("<simulated>", t, None), "<simulated>")
            sm = Smoothed(pos[2 * j], pos[2 * j + 1], vel[2 * j], vel[2 * j + 1], vstd)
            parts.append(
                _smoothed_holds(
                    u, d.period, d.settings.stopped, k, sigma_n=d.sigma_n, q=q, smoothed=sm
                )
            )
    return Holds(
        d.period,
        *(np.concatenate([getattr(p, f) for p in parts]) for f in _HOLD_FIELDS),
    )


_HOLD_FIELDS = ("track", "index", "t0", "v0", "v1", "dpsi", "dx", "dy", "heldout")


ACCEL_LAG = 5.0
"""s: σ_a stands in the search for the speed increments over this lag (:func:`increment_accel`)."""


def increment_accel(h: Holds, band: tuple[float, float]) -> float:
    """√(mean(Δv²)/(k·T²)) (m/s²) over the increments Δv of the holds' start speeds k holds
    apart (k·T about :data:`ACCEL_LAG`) within a track, both ends inside ``band``: σ_a for a
    speed that neither stops nor saturates. Over many holds the speed's random walk outgrows
    the smoother's error, where one hold's change does not, so this is what identifies σ_a
    under noise."""
    k = max(1, round(ACCEL_LAG / h.period))
    lo, hi = band
    total, count = 0.0, 0
    for tr in np.unique(h.track):
        sel = h.track == tr
        v = h.v0[sel][np.argsort(h.index[sel])]
        if v.size <= k:
            continue
        a, b = v[:-k], v[k:]
        ok = (a > lo) & (a < hi) & (b > lo) & (b < hi)
        total += float(np.sum((b[ok] - a[ok]) ** 2))
        count += int(ok.sum())
    if count == 0:
        raise ValueError(
            f"no pair of speeds {fmt_g(k * h.period)} s apart within "
            f"[{fmt_g(lo, 3)}, {fmt_g(hi, 3)}] m/s: σ_a cannot be identified under the noise"
        )
    return math.sqrt(total / (count * k * h.period**2))


def statistics(h: Holds, d: Design, starts: Sequence[Sequence[float]] | None = None) -> Array:
    """The statistics the search matches: the coordinates of the estimator's values, σ_a's
    replaced by :func:`increment_accel`'s."""
    c = to_coords(estimate_values(h, d.settings, starts))
    c[1] = math.log(increment_accel(h, d.band))
    return c


def estimate_values(
    h: Holds, st: _Settings, starts: Sequence[Sequence[float]] | None = None
) -> dict[str, float]:
    """The estimator of :mod:`.estimate` on holds ``h`` (its window search from ``starts``)."""
    values, _, _ = _estimate(h.v0, h.v1, h.dpsi, st, starts)
    return values


@dataclass(frozen=True)
class Correction:
    """The result of :func:`correct`: the corrected estimates ``values``, the shift of the
    coordinates from the data's estimates (``shift``, c − ĉ_data), the ``iterations`` run, the
    largest coordinate ``residual`` |ĉ_data − ĉ_sim(c)| left, whether it ``converged``, and the
    simulated holds at the corrected values (for the goodness of fit)."""

    values: dict[str, float]
    shift: Array
    iterations: int
    residual: float
    converged: bool
    holds: Holds


def correct(observed: dict[str, float], holds: Holds, d: Design) -> Correction:
    """Indirect inference (the module's notes) from the data's estimates ``observed`` and
    their ``holds``."""
    target = statistics(holds, d)
    c = to_coords(observed)
    c[1] = target[1]
    residual, it, h = math.inf, 0, None
    for it in range(1, _ITERATIONS + 1):
        h = simulated_holds(from_coords(c), d)
        gap = target - statistics(h, d, [c[2:6]])
        residual = float(np.max(np.abs(gap)))
        if residual < _TOL or it == _ITERATIONS:
            break
        c = c + np.clip(gap, -_STEP, _STEP)
        c[3:6] = np.clip(c[3:6], -_U_BOUND, _U_BOUND)
    assert h is not None
    return Correction(from_coords(c), c - to_coords(observed), it, residual, residual < _TOL, h)
