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
from uavtrack.policy import GameTables, Policy, SolveReport

__all__ = ["SIMD_ENV", "SolveReport", "game_solver", "solve", "stochastic_solver"]

SIMD_ENV = "UAVTRACK_SIMD"
"""Environment variable forcing the kernel path: auto (default), avx512, avx2 or scalar."""


def stochastic_solver(config: Config, seed: int | None = None) -> _core.StochasticSolver:
    """The Rust solver of eqs (25)–(27) for ``config`` (a stochastic-model config)."""
    s = config.seed if seed is None else seed
    u = config.uav
    return _core.StochasticSolver(
        config.axes_si(),
        cost=model.cost_params(config),
        uav={"airspeed_mean": u.airspeed, "airspeed_std": u.airspeed_std, "gravity": u.gravity},
        target=model.target_params(config),
        library=model.roll_library(config, seed=s),
        roll_step=u.roll_step,
        period=config.solver.period,
        samples=config.solver.samples,
        seed=s,
    )


def game_solver(config: Config) -> _core.GameSolver:
    """The Rust solver of eqs (15)–(23) for ``config`` (a game-model config)."""
    u, t = config.uav, config.target
    return _core.GameSolver(
        config.axes_si(),
        cost=model.cost_params(config),
        uav={"airspeed": u.airspeed, "gravity": u.gravity, "roll_rate": u.roll_rate},
        target={"max_speed": t.max_speed, "max_accel": t.max_accel,
                "max_turn_rate": t.max_turn_rate},
        roll_step=u.roll_step,
        period=config.solver.period,
    )


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class _Progress:
    """A one-line progress display on stderr: stage k of K, rate, ETA."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled, self.t0 = total, enabled, time.perf_counter()
        self.tty = sys.stderr.isatty()

    def update(self, done: int, work: int, unit: str) -> None:
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        rate = work / el if el > 0 else 0.0
        eta = el / done * (self.total - done) if done else float("nan")
        bar = "#" * int(30 * done / self.total)
        line = (f"stage {done}/{self.total} [{bar:<30}] {rate:.3g} {unit}/s, "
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
    keep_v1: bool = True,
    on_stage: Callable[[int, dict[str, object]], None] | None = None,
) -> Policy:
    """Solves ``config`` by backward value iteration and returns the policy.

    Stochastic model (μ*): eqs (25)–(27), V_K = g, stages K−1 … 0, N_p samples per (state,
    action); ``seed`` (default: the config's) seeds every sample. Game model (γ*): eqs (15)–(23)
    with exact matrix games per state (deterministic; the seed is only recorded). The result is
    bit-identical for any ``threads``. ``simd`` forces the kernel path (default:
    ``$UAVTRACK_SIMD`` or auto). ``all_stages`` keeps every stage; otherwise stage 0 (what the
    receding-horizon controller uses) and, with ``keep_v1`` (default), stage 1 too, which lets
    ``uavtrack verify`` recompute eq. (27) or (16) at stage 0 from the stored V_1.
    ``on_stage(k, stats)`` is called after each stage.
    """
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise ValueError(f"threads = {threads!r}: expected an integer >= 1 or None")
    s = config.seed if seed is None else model._seed(seed)
    path = simd if simd is not None else os.environ.get(SIMD_ENV, "auto")
    t0 = time.perf_counter()
    game = config.model == "game"
    solver = game_solver(config) if game else stochastic_solver(config, s)
    costs = solver.costs(threads)
    v = costs.copy()
    k_max = config.solver.horizon
    bar = _Progress(k_max, progress)
    kept: list[tuple[np.ndarray, np.ndarray, GameTables | None]] = []
    lookups = 0
    used = "scalar"
    last: tuple[np.ndarray, np.ndarray, GameTables | None] | None = None
    max_gap = 0.0
    for done, k in enumerate(reversed(range(k_max)), start=1):
        if game:
            st = solver.stage(costs, v, simd=path, threads=threads)
            v = st["values"]
            tables = GameTables(st["target_pure"], st["mixed_states"], st["uav_mixed"],
                                st["target_mixed"])
            last = (st["uav_pure"], v, tables)
            max_gap = max(max_gap, float(st["max_gap"]))
            stats: dict[str, object] = {"pure_share": tables.pure_share, "simd": st["simd"]}
        else:
            v, mu, stats = solver.stage(k, costs, v, simd=path, threads=threads)
            lookups += int(stats["lookups"])
            last = (mu, v, None)
        used = str(stats["simd"])
        if all_stages or (keep_v1 and k == 1):
            kept.append(last)
        if game:
            bar.update(done, done * config.n_states, "states")
        else:
            bar.update(done, lookups, "state-samples")
        if on_stage is not None:
            on_stage(k, stats)
    assert last is not None
    wall = time.perf_counter() - t0
    if all_stages:
        chosen, stages = kept[::-1], tuple(range(k_max))
    elif keep_v1 and kept:
        chosen, stages = [last, kept[0]], (0, 1)
    else:
        chosen, stages = [last], (0,)
    mus = np.stack([c[0] for c in chosen])
    vals = np.stack([c[1] for c in chosen])
    tables_all = tuple(c[2] for c in chosen) if game else None
    report = SolveReport(wall, lookups, used, _peak_rss_mb())
    meta: dict[str, object] = {"simd": used, "wall_seconds": wall, "lookups": lookups,
                               "package_version": _core.__version__}
    if game:
        meta["max_value_gap"] = max_gap
    return Policy(config=config, seed=s, mu=mus, values=vals, stages=stages, meta=meta,
                  report=report, game=tables_all)  # type: ignore[arg-type]
