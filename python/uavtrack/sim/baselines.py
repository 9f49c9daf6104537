"""The baselines the optimal policies are compared with, and the LGVF standoff sweep.

:class:`LGVF` (Lyapunov guidance vector field standoff tracking) and :class:`ConstantBank` (a
constant-bank orbit) are controllers (:mod:`uavtrack.sim.controllers`, re-exported here).
:func:`standoff_sweep` finds the LGVF standoff radius that minimizes the mean cost g (the
metric the policies minimize) over a sweep of radii; :data:`DEFAULT_STANDOFF` is the result of
the sweep documented in docs/evaluation.md.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from uavtrack._utils.fields import check_arg, numbers
from uavtrack.sim._checks import MINUTES, RUNS, SEED
from uavtrack.sim.controllers import DEFAULT_STANDOFF, LGVF, ConstantBank
from uavtrack.sim.metrics import aggregate
from uavtrack.sim.run import Scenario, flight_scenario, simulate_batch
from uavtrack.sim.targets.base import TargetModel
from uavtrack.sim.targets.stochastic import StochasticTarget

__all__ = [
    "DEFAULT_RADII",
    "DEFAULT_STANDOFF",
    "LGVF",
    "SWEEP_SEED",
    "ConstantBank",
    "SweepResult",
    "standoff_sweep",
]

DEFAULT_RADII: tuple[float, ...] = (60.0, 80.0, 100.0, 120.0, 140.0, 160.0, 180.0, 200.0, 240.0)
"""Standoff radii (m) of the default sweep."""
SWEEP_SEED = 7919
"""Seed of the sweep's runs: not the evaluation's default seed, so the radius is not chosen on
the runs it is then scored on."""

_RADII = numbers(gt=0, min_length=1, unit="m")


@dataclass(frozen=True)
class SweepResult:
    """The standoff sweep: per radius (m) the mean and standard deviation over runs of the mean
    cost g, and the chosen radius."""

    radii: tuple[float, ...]
    g_mean: tuple[float, ...]
    g_sd: tuple[float, ...]
    best: float
    runs: int
    minutes: float
    seed: int

    def table(self) -> str:
        """A text table of the sweep."""
        lines = [
            f"LGVF standoff sweep ({self.runs} runs × {self.minutes:g} min, seed "
            f"{self.seed}): mean g per standoff radius",
            f"{'r_d (m)':>8}  {'avg g':>8}  {'sd':>7}",
        ]
        for r, m, s in zip(self.radii, self.g_mean, self.g_sd, strict=True):
            mark = "  ← chosen" if r == self.best else ""
            lines.append(f"{r:8g}  {m:8.3f}  {s:7.3f}{mark}")
        return "\n".join(lines)


def standoff_sweep(
    target: TargetModel | None = None,
    *,
    radii: Sequence[float] = DEFAULT_RADII,
    runs: int = 8,
    minutes: float = 15.0,
    seed: int = SWEEP_SEED,
    scenario: Scenario | None = None,
    progress: Callable[[float], None] | None = None,
) -> SweepResult:
    """Flies :class:`LGVF` with each radius on the same ``runs`` runs of ``seed`` (default: the
    stochastic target, no wind) for ``scenario``'s warm-up (default 60 s) plus ``minutes``, and
    picks the radius with the lowest mean over runs of the mean cost g."""
    rs = list(check_arg("radii", radii, _RADII))
    runs = check_arg("runs", runs, RUNS)
    minutes = check_arg("minutes", minutes, MINUTES)
    seed = check_arg("seed", seed, SEED)
    tgt = StochasticTarget() if target is None else target
    sc = flight_scenario(minutes, scenario)
    means, sds = [], []
    for k, r in enumerate(rs):

        def part(f: float, k: int = k) -> None:
            if progress is not None:
                progress((k + f) / len(rs))

        trajs = simulate_batch(LGVF(r), tgt, scenario=sc, seed=seed, runs=runs, progress=part)
        m, s = aggregate([t.metrics() for t in trajs], "g_mean")
        means.append(m)
        sds.append(s)
    best = rs[int(np.argmin(means))]
    return SweepResult(tuple(rs), tuple(means), tuple(sds), best, runs, sc.minutes, seed)
