"""Solving a config into a :class:`~uavtrack.policy.Policy`: Python drives the backward stages,
each one a call into the Rust core with the GIL released.
"""

from __future__ import annotations

import os
import resource
import sys
import time
from collections.abc import Callable

import numpy as np

from uavtrack import _core, model
from uavtrack.config import Config
from uavtrack.policy import Policy, SolveReport

__all__ = ["SIMD_ENV", "SolveReport", "solve", "stochastic_solver"]

SIMD_ENV = "UAVTRACK_SIMD"
"""Environment variable forcing the kernel path: auto (default), avx512, avx2 or scalar."""


def stochastic_solver(config: Config, seed: int | None = None) -> _core.StochasticSolver:
    """The Rust solver of eqs (25)–(27) for ``config`` (a stochastic-model config)."""
    s = config.seed if seed is None else seed
    u = config.uav
    cost = {
        "azimuth_lo": config.cost.azimuth_lo,
        "azimuth_hi": config.cost.azimuth_hi,
        "lambda1": config.cost.lambda1,
        "lambda2": config.cost.lambda2,
        "lambda3": config.cost.lambda3,
        "elevation_ref": config.cost.elevation_ref,
        "altitude": u.altitude,
    }
    return _core.StochasticSolver(
        config.axes_si(),
        cost=cost,
        uav={"airspeed_mean": u.airspeed, "airspeed_std": u.airspeed_std, "gravity": u.gravity},
        target=model.target_params(config),
        library=model.roll_library(config, seed=s),
        roll_step=u.roll_step,
        period=config.solver.period,
        samples=config.solver.samples,
        seed=s,
    )


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class _Progress:
    """A one-line progress display on stderr: stage k of K, rate, ETA."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled, self.t0 = total, enabled, time.perf_counter()
        self.tty = sys.stderr.isatty()

    def update(self, done: int, lookups: int) -> None:
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        rate = lookups / el if el > 0 else 0.0
        eta = el / done * (self.total - done) if done else float("nan")
        bar = "#" * int(30 * done / self.total)
        line = (f"stage {done}/{self.total} [{bar:<30}] {rate:.3g} lookups/s, "
                f"elapsed {el:.1f} s, ETA {eta:.1f} s")
        sys.stderr.write(("\r" + line) if self.tty else (line + "\n"))
        if self.tty and done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def solve(
    config: Config,
    seed: int | None = None,
    progress: bool = True,
    *,
    threads: int | None = None,
    simd: str | None = None,
    all_stages: bool = False,
    on_stage: Callable[[int, dict[str, object]], None] | None = None,
) -> Policy:
    """Solves ``config`` by backward value iteration and returns the policy.

    Stochastic model: eqs (25)–(27), V_K = g, stages K−1 … 0, N_p samples per (state, action).
    ``seed`` defaults to the config's; the result is bit-identical for any ``threads``.
    ``simd`` forces the kernel path (default: ``$UAVTRACK_SIMD`` or auto). ``all_stages`` keeps
    μ_k and V_k for every k, otherwise only stage 0.
    """
    if config.model != "stochastic":
        raise NotImplementedError(
            f"model = {config.model!r}: this version solves the stochastic model only"
        )
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise ValueError(f"threads = {threads!r}: expected an integer >= 1 or None")
    s = config.seed if seed is None else model._seed(seed)
    path = simd if simd is not None else os.environ.get(SIMD_ENV, "auto")
    t0 = time.perf_counter()
    solver = stochastic_solver(config, s)
    costs = solver.costs(threads)
    v = costs.copy()
    k_max = config.solver.horizon
    bar = _Progress(k_max, progress)
    keep_mu: list[np.ndarray] = []
    keep_v: list[np.ndarray] = []
    lookups = 0
    used = "scalar"
    mu = np.zeros(costs.shape, dtype=np.uint8)
    for done, k in enumerate(reversed(range(k_max)), start=1):
        v, mu, stats = solver.stage(k, costs, v, simd=path, threads=threads)
        lookups += int(stats["lookups"])
        used = str(stats["simd"])
        if all_stages:
            keep_mu.append(mu)
            keep_v.append(v)
        bar.update(done, lookups)
        if on_stage is not None:
            on_stage(k, stats)
    wall = time.perf_counter() - t0
    if all_stages:
        mus, vals = np.stack(keep_mu[::-1]), np.stack(keep_v[::-1])
        stages = tuple(range(k_max))
    else:
        mus, vals, stages = mu[None, :], v[None, :], (0,)
    report = SolveReport(wall, lookups, used, _peak_rss_mb())
    meta = {"simd": used, "wall_seconds": wall, "lookups": lookups,
            "package_version": _core.__version__}
    return Policy(config=config, seed=s, mu=mus, values=vals, stages=stages, meta=meta,
                  report=report)
