"""The goodness of fit on the held-out holds (the module docstring of
:mod:`uavtrack.identify`, "Held-out holds"): the observed displacements and heading changes,
samples of the fitted model from the same start speeds, and the Kolmogorov–Smirnov distance
between them. The first two are the bodies of :meth:`TargetFit.observed
<uavtrack.identify.TargetFit.observed>` and :meth:`TargetFit.predicted
<uavtrack.identify.TargetFit.predicted>`."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uavtrack import model
from uavtrack._utils.checks import check_seed
from uavtrack._utils.fields import check_arg, integer
from uavtrack.identify.configs import model_config

if TYPE_CHECKING:
    from uavtrack.identify.fit import TargetFit

Array = NDArray[np.float64]

_PREDICTIONS = integer(ge=1)


def observed(fit: TargetFit) -> dict[str, Array]:
    """:meth:`TargetFit.observed`."""
    h = fit.holds.select(fit.holds.heldout)
    return {"dx": h.dx, "dy": h.dy, "dpsi": h.dpsi}


def predicted(
    fit: TargetFit, per_hold: int | None = None, *, seed: int | None = None
) -> dict[str, Array]:
    """:meth:`TargetFit.predicted`."""
    n = (
        int(fit.settings["predictions"])
        if per_hold is None
        else check_arg("per_hold", per_hold, _PREDICTIONS)
    )
    seed = fit.seed if seed is None else check_seed(seed)
    cfg = model_config(fit)
    vbar = cfg.target.max_speed
    v = fit.holds.v0[fit.holds.heldout]
    v = np.where(v < fit.settings["stopped"], 0.0, np.minimum(v, vbar))
    v = np.repeat(v, n)
    if v.size == 0:
        return {k: np.zeros(0) for k in ("dx", "dy", "dpsi", "v0")}
    s = model.sample_target(v, cfg, seed=seed)
    return {"dx": s["dx"], "dy": s["dy"], "dpsi": s["dpsi"], "v0": v}


def _ks(a: Array, b: Array) -> float:
    """The two-sample Kolmogorov–Smirnov distance sup |F_a − F_b|."""
    a, b = np.sort(a), np.sort(b)
    grid = np.concatenate([a, b])
    fa = np.searchsorted(a, grid, side="right") / a.size
    fb = np.searchsorted(b, grid, side="right") / b.size
    return float(np.max(np.abs(fa - fb)))
