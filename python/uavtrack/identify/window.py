"""The turn-rate window h(ν) of Section 3.3 (:func:`window`), its derivatives in its four
parameters, and the unconstrained coordinates the estimator searches in (σ̄ > 0,
0 < σ_f < σ̄, 0 < ν1 < ν2 < 1), with the searches' starts."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["window"]

Array = NDArray[np.float64]

_WINDOW_STARTS = (
    (0.125, 0.5),
    (0.05, 0.25),
    (0.25, 0.75),
    (0.1, 0.9),
    (0.4, 0.6),
    (0.02, 0.1),
    (0.6, 0.95),
)
_U_BOUND = 12.0  # bound of the logit coordinates of the window search
_PEAK_BOUNDS = (math.log(1e-4), math.log(50.0))  # bounds of log σ̄ in the search (rad/s)


def window(nu: Array, peak: float, final: float, nu1: float, nu2: float) -> Array:
    """h(ν) of Section 3.3 (rad/s), vectorized, with the window's parameters given directly
    (``src/model/target.rs``, ``turn_rate_std``)."""
    nu = np.asarray(nu, dtype=np.float64)
    rise = 0.5 * peak * (1.0 + np.cos(np.pi * (nu - nu1) / nu1))
    fall = 0.5 * (peak - final) * (1.0 + np.cos(np.pi * (nu - nu2) / (1.0 - nu2))) + final
    return np.where(
        nu <= 0,
        0.0,
        np.where(nu < nu1, rise, np.where(nu < nu2, peak, np.where(nu < 1.0, fall, final))),
    )


def _expit(u: float) -> float:
    return 1.0 / (1.0 + math.exp(-u))


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


def _window_params(u: Sequence[float] | Array) -> tuple[float, float, float, float]:
    peak = math.exp(float(u[0]))
    nu1 = _expit(float(u[2]))
    return peak, peak * _expit(float(u[1])), nu1, nu1 + (1.0 - nu1) * _expit(float(u[3]))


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


def _window_starts(w: Array) -> list[tuple[float, ...]]:
    peak = max(2.0 * float(np.sqrt(np.mean(w * w))) if w.size else 0.1, 1e-3)
    out: list[tuple[float, ...]] = []
    for nu1, nu2 in _WINDOW_STARTS:
        out.append((math.log(peak), _logit(0.2), _logit(nu1), _logit((nu2 - nu1) / (1 - nu1))))
    return out
