"""Solving a config into a :class:`~uavtrack.policy.Policy`: Python drives the backward stages,
each one a call into the Rust core with the GIL released.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable

import numpy as np

from uavtrack import _core, model
from uavtrack._utils.checks import check_seed
from uavtrack._utils.memory import (
    MemoryEstimate,
    available_memory,
    format_bytes,
    peak_rss,
    process_rss,
    solve_bytes_per_state,
)
from uavtrack._utils.progress import Progress
from uavtrack.config import Config
from uavtrack.exceptions import MemoryLimitError
from uavtrack.policy import GameTables, Policy, PolicyLibrary, SolveReport

__all__ = [
    "SIMD_ENV",
    "SolveReport",
    "check_memory",
    "estimate_memory",
    "game_solver",
    "solve",
    "solve_library",
    "stochastic_solver",
]

SIMD_ENV = "UAVTRACK_SIMD"
"""Environment variable forcing the kernel path: auto (default), avx512, avx2 or scalar."""


def stochastic_solver(config: Config, seed: int | None = None) -> _core.StochasticSolver:
    """The Rust solver of eqs (25)–(27) for ``config`` (a stochastic-model config)."""
    s = config.seed if seed is None else seed
    u = config.uav
    if config.wind.is_library:
        raise ValueError(
            f"{config.name}: [wind] speeds = {list(config.wind.speeds)} names a policy library; "
            "solve it with uavtrack.solve_library (or one member: config.with_wind_speed(W))"
        )
    return _core.StochasticSolver(
        config.axes_si()[:5],
        cost=model.cost_params(config),
        uav={"airspeed_mean": u.airspeed, "airspeed_std": u.airspeed_std, "gravity": u.gravity},
        target=model.target_params(config),
        library=model.roll_library(config, seed=s),
        roll_step=u.roll_step,
        period=config.solver.period,
        samples=config.solver.samples,
        seed=s,
        sampling=config.solver.sampling,
        successor=config.solver.successor,
        wind=(config.wind.speed, config.wind.n_directions),
    )


def game_solver(config: Config) -> _core.GameSolver:
    """The Rust solver of eqs (15)–(23) for ``config`` (a game-model config)."""
    u, t = config.uav, config.target
    return _core.GameSolver(
        config.axes_si(),
        cost=model.cost_params(config),
        uav={"airspeed": u.airspeed, "gravity": u.gravity, "roll_rate": u.roll_rate},
        target={
            "max_speed": t.max_speed,
            "max_accel": t.max_accel,
            "max_turn_rate": t.max_turn_rate,
        },
        roll_step=u.roll_step,
        period=config.solver.period,
    )


def _peak_rss_mb() -> float:
    return peak_rss() / (1 << 20)


def stored_stages(config: Config, *, all_stages: bool = False, keep_v1: bool = True) -> int:
    """How many stages a solve with these options keeps (see :func:`solve`)."""
    k = config.solver.horizon
    return k if all_stages else (2 if keep_v1 and k >= 2 else 1)


def estimate_memory(
    config: Config, *, all_stages: bool = False, keep_v1: bool = True
) -> MemoryEstimate:
    """The estimated peak memory of :func:`solve` with these options, before anything is
    allocated (``uavtrack._utils.memory``: bytes per state of the stored stages, plus what this
    process holds now)."""
    stages = stored_stages(config, all_stages=all_stages, keep_v1=keep_v1)
    return MemoryEstimate(
        n_states=config.n_states,
        stages=stages,
        bytes_per_state=solve_bytes_per_state(config.model, stages),
        process_bytes=process_rss(),
    )


def _shrink_hint(config: Config, factor: float) -> str:
    """How to shrink the grid by at least ``factor`` in states, in words."""
    pos = config.grid.position
    n = config.axes()[0].count
    side = math.ceil(math.sqrt(factor) * 100) / 100
    step = pos.step * side
    return (
        f"shrink the grid: the positions have {n} × {n} points ({pos.step:g} m apart); a "
        f"position step of {step:.3g} m (or fewer heading or speed points) gives "
        f"{factor:.2g}× fewer states"
    )


def check_memory(
    config: Config,
    *,
    all_stages: bool = False,
    keep_v1: bool = True,
    max_memory: int | None = None,
) -> MemoryEstimate:
    """The memory estimate of a solve, refused with :class:`MemoryLimitError` when it exceeds
    ``max_memory`` bytes (default: the memory available to this process, where it can be
    read). The message names the estimate, the limit and how to shrink the grid."""
    est = estimate_memory(config, all_stages=all_stages, keep_v1=keep_v1)
    limit = max_memory if max_memory is not None else available_memory()
    where = "the limit given" if max_memory is not None else "the memory available"
    if limit is not None and est.peak_bytes > limit:
        room = limit - est.process_bytes
        factor = est.arrays_bytes / room if room > 0 else math.inf
        hint = (
            _shrink_hint(config, factor)
            if math.isfinite(factor)
            else ("the process alone already holds more than the limit")
        )
        raise MemoryLimitError(
            f"{config.source or config.name}: the solve needs an estimated {est.summary()}; "
            f"{where} is "
            f"{format_bytes(limit)}. Refused before allocating: {hint}",
            estimate=est.peak_bytes,
            limit=limit,
        )
    return est


def solve(
    config: Config,
    *,
    seed: int | None = None,
    progress: bool = False,
    threads: int | None = None,
    simd: str | None = None,
    all_stages: bool = False,
    keep_v1: bool = True,
    on_stage: Callable[[int, dict[str, object]], None] | None = None,
    max_memory: int | None = None,
) -> Policy:
    """Solves ``config`` by backward value iteration and returns the policy.

    Stochastic model (μ*): eqs (25)–(27), V_K = g, stages K−1 … 0, N_p samples per (state,
    action); ``seed`` (default: the config's) seeds every sample. Game model (γ*): eqs (15)–(23)
    with exact matrix games per state (deterministic; the seed is only recorded). The result is
    bit-identical for any ``threads``. ``simd`` forces the kernel path (default:
    ``$UAVTRACK_SIMD`` or auto). ``all_stages`` keeps every stage; otherwise stage 0 (what the
    receding-horizon controller uses) and, with ``keep_v1`` (default), stage 1 too, which lets
    ``uavtrack verify`` recompute eq. (27) or (16) at stage 0 from the stored V_1.
    ``on_stage(k, figures)`` is called after each stage with its lookups, items, SIMD path and
    largest value gap. ``progress`` shows a progress line on stderr.

    Before it allocates, the solve's peak memory is estimated (:func:`estimate_memory`) and a
    solve that would not fit ``max_memory`` bytes (default: the memory available) raises
    :class:`~uavtrack.exceptions.MemoryLimitError`; an allocation that still fails raises
    :class:`MemoryError`.
    """
    if threads is not None and (
        isinstance(threads, bool) or not isinstance(threads, int) or threads < 1
    ):
        raise ValueError(f"threads = {threads!r}: expected an integer >= 1 or None")
    s = config.seed if seed is None else check_seed(seed)
    check_memory(config, all_stages=all_stages, keep_v1=keep_v1, max_memory=max_memory)
    path = simd if simd is not None else os.environ.get(SIMD_ENV, "auto")
    t0 = time.perf_counter()
    game = config.model == "game"
    solver = game_solver(config) if game else stochastic_solver(config, s)
    costs = solver.costs(threads)
    v = costs.copy()
    k_max = config.solver.horizon
    # Progress in state-samples for μ*; γ* has no samples, so in states.
    bar = Progress("stage", progress, total=k_max, unit="states" if game else "state-samples")
    kept: list[tuple[np.ndarray, np.ndarray, GameTables | None]] = []
    lookups = 0
    used = "scalar"
    last: tuple[np.ndarray, np.ndarray, GameTables | None] | None = None
    max_gap = 0.0
    for done, k in enumerate(reversed(range(k_max)), start=1):
        st = solver.stage(k, costs, v, simd=path, threads=threads)
        v = st.values
        last = (st.actions, v, GameTables.from_stage(st.tables))
        lookups += st.lookups
        max_gap = max(max_gap, st.max_gap)
        used = st.simd
        if all_stages or (keep_v1 and k == 1):
            kept.append(last)
        bar.update(done, work=lookups or done * config.n_states)
        if on_stage is not None:
            on_stage(
                k,
                {"lookups": st.lookups, "items": st.items, "simd": st.simd, "max_gap": st.max_gap},
            )
    assert last is not None
    wall = time.perf_counter() - t0
    if all_stages:
        chosen, stages = kept[::-1], tuple(range(k_max))
    elif keep_v1 and kept:
        chosen, stages = [last, kept[0]], (0, 1)
    else:
        chosen, stages = [last], (0,)
    tables = tuple(c[2] for c in chosen)
    report = SolveReport(wall, lookups, used, _peak_rss_mb())
    meta: dict[str, object] = {
        "simd": used,
        "wall_seconds": wall,
        "lookups": lookups,
        "package_version": _core.__version__,
    }
    if tables[0] is not None:
        meta["max_value_gap"] = max_gap
    return Policy(
        config=config,
        seed=s,
        mu=np.stack([c[0] for c in chosen]),
        values=np.stack([c[1] for c in chosen]),
        stages=stages,
        meta=meta,
        report=report,
        game=None if tables[0] is None else tables,
    )  # type: ignore[arg-type]


"""The figures of a stage passed to ``on_stage`` (the stage dict without its tables)."""


def solve_library(
    config: Config,
    *,
    seed: int | None = None,
    progress: bool = False,
    threads: int | None = None,
    simd: str | None = None,
    keep_v1: bool = True,
    max_memory: int | None = None,
    on_member: Callable[[float, Policy], None] | None = None,
) -> PolicyLibrary:
    """Solves a wind library (``[wind] speeds``, issue 27): one μ* per speed W, each with
    :func:`solve` on ``config.with_wind_speed(W)`` (the library's ζ6 axis; one point at
    W = 0), the same ``seed`` for every member. ``on_member(W, policy)`` is called after each
    member. Each member's memory is checked before it is solved (they are solved one after
    the other; the library holds them all)."""
    if config.model != "stochastic" or not config.wind.is_library:
        raise ValueError(
            f"{config.name}: solve_library needs a stochastic config with [wind] speeds "
            "(e.g. speeds = [0, 2, 4, 6, 8])"
        )
    members = []
    for w in config.wind.speeds:
        member = config.with_wind_speed(w)
        p = solve(
            member,
            seed=seed,
            progress=progress,
            threads=threads,
            simd=simd,
            keep_v1=keep_v1,
            max_memory=max_memory,
        )
        if on_member is not None:
            on_member(w, p)
        members.append(p)
    return PolicyLibrary(tuple(config.wind.speeds), tuple(members))
