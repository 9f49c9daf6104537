"""The estimator (the module docstring of :mod:`uavtrack.identify`, "v̄ and ϱ are bounds"
and "σ_a and the window"): the seven estimates from the holds' start and end speeds and
heading changes, v̄ and ϱ as quantiles, σ_a and the window by censored maximum likelihood
(:func:`_estimate`), and one fitted parameter with its interval (:class:`Estimate`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uavtrack._utils.format import fmt_g
from uavtrack.identify.window import (
    _PEAK_BOUNDS,
    _U_BOUND,
    _expit,
    _window_grad,
    _window_params,
    _window_starts,
)

__all__ = ["PARAMETERS", "Estimate"]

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

_SAT_TOL = 1e-3  # relative: a speed or turn rate this close to its bound counts as saturated


def _fit_accel(acc: Array, c_low: Array, c_high: Array) -> float:
    """ML σ_a of a ~ N(0, σ²) from observed ``acc``, a ≤ ``c_low`` and a ≥ ``c_high``."""
    from scipy.optimize import minimize_scalar
    from scipy.special import log_ndtr

    n, ss = acc.size, float(np.sum(acc * acc))

    def nll(ls: float) -> float:
        s = math.exp(ls)
        return float(
            n * ls + ss / (2 * s * s) - np.sum(log_ndtr(c_low / s)) - np.sum(log_ndtr(-c_high / s))
        )

    res = minimize_scalar(
        nll, bounds=(math.log(1e-6), math.log(1e3)), method="bounded", options={"xatol": 1e-10}
    )
    return math.exp(float(res.x))


def _fit_turn(
    nu_u: Array, w_u: Array, nu_s: Array, b_s: Array, starts: Sequence[Sequence[float]]
) -> tuple[float, ...]:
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
        grad = np.array(
            [
                gp[0] * peak + gp[1] * final,
                gp[1] * peak * s1 * (1 - s1),
                (gp[2] + gp[3] * (1 - s3)) * s2 * (1 - s2),
                gp[3] * (1 - nu1) * s3 * (1 - s3),
            ]
        )
        return f / total, grad / total

    bounds = [_PEAK_BOUNDS] + [(-_U_BOUND, _U_BOUND)] * 3
    best: tuple[float, tuple[float, ...]] | None = None
    for u0 in starts:
        res = minimize(
            nll,
            np.asarray(u0, dtype=np.float64),
            jac=True,
            method="L-BFGS-B",
            bounds=bounds,
            options={"maxiter": 1000, "ftol": 1e-13, "gtol": 1e-9},
        )
        if best is None or float(res.fun) < best[0]:
            best = (float(res.fun), tuple(float(v) for v in res.x))
    assert best is not None
    return best[1]


@dataclass(frozen=True)
class _Settings:
    period: float
    speed_quantile: float
    radius_quantile: float
    stopped: float
    turn_floor: float = 0.0  # m/s: ϱ and the window use holds with min(v, v') at least this


def _estimate(
    v0: Array,
    v1: Array,
    dpsi: Array,
    st: _Settings,
    starts: Sequence[Sequence[float]] | None = None,
) -> tuple[dict[str, float], dict[str, int], tuple[float, ...]]:
    """The seven estimates from the holds' (v0, v1, Δψ), the holds each used, and the window's
    search coordinates (the start of the bootstrap's searches)."""
    big_t = st.period
    omega = np.abs(dpsi) / big_t
    vbar = float(np.quantile(np.concatenate([v0, v1]), st.speed_quantile, method="inverted_cdf"))
    if vbar < st.stopped:
        raise ValueError(
            f"the {st.speed_quantile:g} quantile of the speeds is "
            f"{fmt_g(vbar, 4)} m/s, below {fmt_g(st.stopped)} m/s: the targets "
            "hardly move"
        )
    a0 = np.where(v0 < st.stopped, 0.0, np.minimum(v0, vbar))
    a1 = np.where(v1 < st.stopped, 0.0, np.minimum(v1, vbar))
    slow = np.minimum(a0, a1)
    moving = slow > 0
    if not moving.any():
        raise ValueError(
            "no hold moves from start to end; ϱ and the turn-rate window cannot be identified"
        )
    turning = moving & (slow >= st.turn_floor)
    if not turning.any():
        raise ValueError(
            f"no hold moves at {fmt_g(st.turn_floor, 3)} m/s or faster from start to end (the "
            "speed below which the position noise hides the heading); ϱ and the turn-rate "
            "window cannot be identified"
        )
    moving = turning
    with np.errstate(divide="ignore"):
        radii = np.where(omega[moving] > 0, slow[moving] / omega[moving], np.inf)
    rho = float(np.quantile(radii, st.radius_quantile, method="inverted_cdf"))
    if not math.isfinite(rho):
        raise ValueError("almost no hold turns; ϱ and the turn-rate window cannot be identified")
    # σ_a: the censored normal likelihood of the end speeds.
    top = vbar * (1.0 - _SAT_TOL)
    stopped_end, at_top = a1 == 0.0, a1 >= top
    low = stopped_end & (a0 > 0)
    high = at_top & (a0 < top)
    free = ~(stopped_end | at_top)
    sigma_a = _fit_accel((a1[free] - a0[free]) / big_t, -a0[low] / big_t, (vbar - a0[high]) / big_t)
    # The window: the censored normal likelihood of the turn rates.
    use = moving  # a0 > 0 and b > 0
    b = slow[use] / rho
    nu = a0[use] / vbar
    w = omega[use]
    sat = w >= b * (1.0 - _SAT_TOL)
    u = _fit_turn(
        nu[~sat], w[~sat], nu[sat], b[sat], _window_starts(w[~sat]) if starts is None else starts
    )
    peak, final, nu1, nu2 = _window_params(u)
    values = {
        "max_speed": vbar,
        "accel_std": sigma_a,
        "turn_rate_peak_std": peak,
        "turn_rate_final_std": final,
        "window_nu1": nu1,
        "window_nu2": nu2,
        "min_turn_radius": rho,
    }
    n_turn = int(use.sum())
    counts = {
        "max_speed": int(v0.size),
        "accel_std": int((free | low | high).sum()),
        "turn_rate_peak_std": n_turn,
        "turn_rate_final_std": n_turn,
        "window_nu1": n_turn,
        "window_nu2": n_turn,
        "min_turn_radius": int(moving.sum()),
    }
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
