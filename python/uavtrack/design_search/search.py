"""The design search: the successive-halving screen over the candidates of a
:class:`~uavtrack.design_search.space.Space`, its units of work spread over Ray, and the winner.

**Why Ray tasks, not Ray Tune.** Tune's schedulers (ASHA, HyperBand) stop trials that report
an iterative metric; a candidate here is not a training loop that reports as it goes but a
solve whose cost is set by its grid, and the screen's cheap level is a *different solve* (a
coarser grid), not an early stop of the full one. Tune's asynchronous schedulers also decide
on the order in which results arrive, which would make the finalists depend on the number of
workers. So each unit is one Ray task (``max_retries``: a task whose worker or node dies is
run again, and as its seeds come from its inputs it returns the same result), the levels of
the screen are synchronous (every unit of a level finishes before the next is chosen, by the
measured figures, ties broken by the candidate's key), and finished units are kept on disk by
the driver (:mod:`uavtrack.design_search.store`), which resumes an interrupted design without Tune's
experiment folders.

**The screen.** With ``[screen] rungs = L``, level 0 solves every candidate with its position
step × ``coarsen``^(L−1) and flies it on the screen's runs; the best ⌈n/eta⌉ by the winner's
rule go up a level, and so on; the top level is each finalist's own grid and ``[evaluate]``.
Candidates whose estimated peak memory at full scale exceeds a node are never solved.

**One solve per config.** Candidates that differ in their re-planning period alone solve the
same policy, so a level runs one Ray task per distinct config, which solves it once and flies
it at each period (one unit on disk per candidate). LGVF's units run beside them: a
candidate's unit keeps its runs, and the driver pairs them with LGVF's once the level is done.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uavtrack._utils.memory import available_memory, format_bytes
from uavtrack._utils.progress import Progress
from uavtrack.config import Config
from uavtrack.design_search.space import Candidate, EvalSpec, Space
from uavtrack.design_search.store import UnitStore
from uavtrack.design_search.unit import (
    baseline_key,
    baseline_unit,
    candidate_key,
    candidate_unit,
    coarsened,
    with_pairs,
)
from uavtrack.solver import estimate_memory

__all__ = [
    "LOCAL_OBJECT_STORE",
    "CandidateResult",
    "DesignResult",
    "require_ray",
    "run_search",
    "start_ray",
]

LOCAL_OBJECT_STORE = 200 * (1 << 20)
"""Object store of the local Ray (bytes): units return a binary and a stage-0 policy file,
small beside it at the quick scale (Ray spills larger ones to disk)."""


def require_ray(what: str = "uavtrack design") -> Any:
    """The ``ray`` package, or an ImportError naming the extra that installs it."""
    try:
        import ray
    except ImportError:
        raise ImportError(
            f"{what} needs Ray, which is not installed: pip install 'uavtrack[design]'"
        ) from None
    return ray


def start_ray(address: str | None = None, workers: int | None = None) -> Callable[[], None] | None:
    """Connects to Ray: the cluster at ``address``, else a new local Ray of ``workers`` CPUs
    (default: every core) that listens on the loopback address only, with no dashboard and a
    small object store. Returns the function that disconnects (and stops the local Ray), or
    None when a Ray already initialized in this process is used as it is."""
    ray = require_ray()
    if ray.is_initialized():
        return None
    if address is not None:
        if address.rsplit(":", 1)[0] in ("127.0.0.1", "localhost"):
            _keep_loopback(ray)
        ray.init(address=address, log_to_driver=False)
        return ray.shutdown
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ValueError(f"workers = {workers!r}: expected an integer >= 1")
    # ray.init() resolves a node address of 127.0.0.1 to the machine's routable address (so
    # that other machines could join); a head node started as ray.cluster_utils does keeps
    # the loopback address, so the local Ray is reachable from this machine only.
    from ray.cluster_utils import Cluster

    _keep_loopback(ray)
    cluster = Cluster(
        initialize_head=True,
        head_node_args={
            "num_cpus": workers or os.cpu_count() or 1,
            "include_dashboard": False,
            "node_ip_address": "127.0.0.1",
            "object_store_memory": LOCAL_OBJECT_STORE,
        },
    )
    ray.init(address=cluster.address, log_to_driver=False)

    def stop() -> None:
        ray.shutdown()
        cluster.shutdown()

    return stop


def _keep_loopback(ray: Any) -> None:
    """Makes this process's Ray keep a loopback address as it is. On Linux, Ray replaces
    127.0.0.1 in a bootstrap address (and in its own node address) by the machine's routable
    address, so that other machines could join (``ray._private.services.resolve_ip_for_localhost``),
    and a driver then looks for a loopback-only head on an address it does not listen on and
    waits for it for ever. Ray's switch for that replacement is
    ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER`` (read at import into ``ray_constants``); set it off
    for this process and for the processes Ray starts from it (they inherit the
    environment)."""
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    ray._private.ray_constants.ENABLE_RAY_CLUSTER = False


@dataclass
class CandidateResult:
    """One candidate at one level of the screen: its settings, where it stands and, once
    its unit ran, its figures (``result``: what :func:`candidate_unit` measured)."""

    candidate: Candidate
    level: int
    config: Config
    key: str
    result: dict[str, Any] | None = None
    est_full_peak: int = 0
    """Estimated peak memory of the full-scale solve, bytes (checked against a node)."""
    infeasible: list[str] = field(default_factory=list)
    """Why it cannot win (empty: it can)."""
    promoted: bool = False
    chosen: bool = False

    @property
    def objective(self) -> float:
        """The mean over targets and winds of the candidate's mean cost g (NaN if not flown)."""
        if self.result is None:
            return math.nan
        gs = [p["g"] for t in self.result["targets"] for p in t["paired"]]
        return sum(gs) / len(gs)

    def rank_key(self) -> tuple[int, float, str]:
        """Feasible first, then the lower objective, then the key (deterministic)."""
        obj = self.objective
        return (1 if self.infeasible else 0, obj if math.isfinite(obj) else math.inf, self.key)


@dataclass
class DesignResult:
    """What :func:`~uavtrack.design_search.design` did: every candidate at every level it reached,
    the baselines, the winner (None when no candidate meets the constraints), the output
    folder and how many units were computed now rather than found on disk."""

    out: Path
    space: Space
    rows: list[CandidateResult]
    baselines: dict[str, dict[str, Any]]
    best: CandidateResult | None
    levels: int
    computed: list[str] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    node_memory: int | None = None
    solves: int = 0
    """Policies solved by this call (candidates that differ in their re-planning period alone
    share one solve; the units found on disk are not solved again)."""


def _plans(space: Space) -> list[EvalSpec]:
    top = space.evaluate
    scr = space.screen
    low = dataclasses.replace(
        top,
        runs=scr.runs if scr.runs is not None else max(2, top.runs // 2),
        minutes=scr.minutes if scr.minutes is not None else top.minutes,
    )
    return [low] * (scr.rungs - 1) + [top]


def _feasibility(row: CandidateResult, space: Space, node: int | None, top: bool) -> list[str]:
    why = []
    if node is not None and row.est_full_peak > node:
        why.append(
            f"estimated peak memory {format_bytes(row.est_full_peak)} exceeds a node's "
            f"{format_bytes(node)}"
        )
    if row.result is None:
        return why
    if space.constraints.lost_sight == "baseline":
        for t in row.result["targets"]:
            for p in t["paired"]:
                if p["lost"] > p["lost_lgvf"]:
                    why.append(
                        f"lost sight {p['lost']} vs LGVF's {p['lost_lgvf']} times "
                        f"({t['target']}, {p['wind']:g} m/s)"
                    )
    budget = space.constraints.flash_budget
    if top and row.result["bin_bytes"] > budget:
        why.append(f"binary {row.result['bin_bytes']:,} bytes over the flash budget {budget:,}")
    return why


def _on_node(fn: Callable[..., dict[str, Any]]) -> Callable[..., dict[str, Any]]:
    """``fn`` as a Ray task body that also returns the id of the node it ran on and the
    wall-clock time (Unix seconds) it finished (kept in the unit's result.json for people; no
    figure depends on them)."""

    def body(*args: Any, **kw: Any) -> dict[str, Any]:
        import time

        import ray

        out = fn(*args, **kw)
        node, now = ray.get_runtime_context().get_node_id(), time.time()
        for where in out.get("results", [out]):
            where["node"] = node
            where["finished_unix"] = now
        return out

    body.__name__ = fn.__name__
    body.__qualname__ = fn.__qualname__
    return body


class _Runner:
    """Runs units on Ray (or, with ``ray`` None, in this process) and keeps them on disk."""

    def __init__(
        self,
        store: UnitStore,
        space: Space,
        ray: Any,
        progress: bool,
        on_unit: Callable[[str, str], None] | None,
    ) -> None:
        self.store, self.space, self.ray, self.progress = store, space, ray, progress
        self.bar = Progress("design", False)
        self.on_unit = on_unit
        self.computed: list[str] = []
        self.reused: list[str] = []
        self.solves = 0
        if ray is not None:
            opts = {"max_retries": space.ray.max_retries, "retry_exceptions": False}
            # A fresh worker per job (max_calls=1): the measured peak is the job's own.
            self.remote_baseline = ray.remote(max_calls=1, num_cpus=1, **opts)(
                _on_node(baseline_unit)
            )
            self.remote_candidate = ray.remote(
                max_calls=1, num_cpus=space.ray.cpus_per_candidate, **opts
            )(_on_node(candidate_unit))

    def run(
        self, jobs: Sequence[tuple[list[str], str, tuple[Any, ...], dict[str, Any]]], label: str
    ) -> None:
        """Runs every job (keys, kind, args, kwargs) whose units are not yet all on disk; a
        baseline job is one unit, a candidate job one solve flown at several re-planning
        periods, one unit per period (``args[1]``, in the order of ``keys``): only the periods
        not on disk are flown. Each unit is saved as its job finishes."""
        self.bar = Progress(label, self.progress, total=max(sum(len(k) for k, *_ in jobs), 1))
        self.done = 0
        todo = []
        for keys, kind, args, kw in jobs:
            missing = []
            for i, key in enumerate(keys):
                if self.store.load(key) is not None:
                    self.reused.append(key)
                    self._event("reused", key)
                else:
                    missing.append(i)
            if not missing:
                continue
            if kind == "candidate":
                replans = [args[1][i] for i in missing]
                args = (args[0], replans, *args[2:])
            todo.append(([keys[i] for i in missing], kind, args, kw))
        if not todo:
            return
        if self.ray is None:
            for keys, kind, args, kw in todo:
                fn = baseline_unit if kind == "baseline" else candidate_unit
                self._save(keys, kind, fn(*args, **kw))
            self.bar.finish()
            return
        pending = {}
        for keys, kind, args, kw in todo:
            fn = self.remote_baseline if kind == "baseline" else self.remote_candidate
            pending[fn.remote(*args, **kw)] = (keys, kind)
        try:
            while pending:
                done, _ = self.ray.wait(list(pending), num_returns=1)
                for ref in done:
                    keys, kind = pending.pop(ref)
                    self._save(keys, kind, self.ray.get(ref))
        finally:
            for ref in pending:  # interrupted: the units still running are not wanted now
                self.ray.cancel(ref, force=True)
        self.bar.finish()

    def _save(self, keys: list[str], kind: str, out: dict[str, Any]) -> None:
        if kind == "baseline":
            (key,) = keys
            self.store.save(key, out)
            self.computed.append(key)
            self._event("computed", key)
            return
        self.solves += 1
        files = {"policy.bin": out["bin"], "policy.npz": out["npz"]}
        for key, result in zip(keys, out["results"], strict=True):
            self.store.save(key, result, files)
            self.computed.append(key)
            self._event("computed", key)

    def _event(self, what: str, key: str) -> None:
        self.done += 1
        self.bar.update(self.done, f"{what} {key}")
        if self.on_unit is not None:
            self.on_unit(what, key)


def run_search(
    space: Space,
    out: Path,
    *,
    ray: Any,
    progress: bool = False,
    on_unit: Callable[[str, str], None] | None = None,
) -> DesignResult:
    """Runs the screen of ``space`` into ``out`` (``ray``: the initialized ``ray`` module, or
    None to run every unit in this process) and picks the winner."""
    store = UnitStore(out / "units")
    runner = _Runner(store, space, ray, progress, on_unit)
    world = space.base
    node = space.constraints.node_memory
    if node is None:
        node = available_memory()
    plans = _plans(space)
    levels = len(plans)
    cands = space.candidates()
    rows: list[CandidateResult] = []
    baselines: dict[str, dict[str, Any]] = {}
    alive = []
    for c in cands:
        est = estimate_memory(c.config).peak_bytes
        row = CandidateResult(c, 0, c.config, "", est_full_peak=est)
        row.infeasible = _feasibility(row, space, node, False)
        alive.append(row)
    for level, plan in enumerate(plans):
        top = level == levels - 1
        factor = space.screen.coarsen ** (levels - 1 - level)
        bkeys = {t.label: baseline_key(world, t, plan) for t in plan.targets}
        jobs: list[tuple[list[str], str, tuple[Any, ...], dict[str, Any]]] = [
            ([bkeys[t.label]], "baseline", (world, t, plan), {}) for t in plan.targets
        ]
        level_rows = []
        for prev in alive:
            cfg = coarsened(prev.candidate.config, factor)
            key = candidate_key(cfg, prev.candidate.replan, world, plan)
            row = CandidateResult(prev.candidate, level, cfg, key, est_full_peak=prev.est_full_peak)
            level_rows.append(row)
        # One job per distinct config: the candidates that differ in their re-planning period
        # alone share its solve. LGVF's units run beside them (a candidate is paired with LGVF
        # here, once both are on disk).
        groups: dict[str, list[CandidateResult]] = {}
        for r in level_rows:
            if not r.est_full_peak > (node or math.inf):
                groups.setdefault(r.config.digest(), []).append(r)
        for group in groups.values():
            jobs.append(
                (
                    [r.key for r in group],
                    "candidate",
                    (group[0].config, [r.candidate.replan for r in group], world, plan),
                    {"threads": space.ray.cpus_per_candidate},
                )
            )
        runner.run(jobs, f"level {level}")
        base: dict[str, dict[str, Any]] = {}
        for label, k in bkeys.items():
            loaded = store.load(k)
            assert loaded is not None, k
            base[label] = loaded
        for t in plan.targets:
            baselines[f"{level}:{t.label}"] = base[t.label] | {"key": bkeys[t.label]}
        for r in level_rows:
            stored = store.load(r.key)
            r.result = None if stored is None else with_pairs(stored, base, plan)
            r.infeasible = _feasibility(r, space, node, top)
        rows.extend(level_rows)
        if not top:
            ranked = sorted(level_rows, key=CandidateResult.rank_key)
            keep = ranked[: max(1, math.ceil(len(ranked) / space.screen.eta))]
            for r in keep:
                r.promoted = True
            alive = sorted(keep, key=lambda r: cands.index(r.candidate))
    finals = [r for r in rows if r.level == levels - 1 and not r.infeasible and r.result]
    best = min(finals, key=CandidateResult.rank_key) if finals else None
    if best is not None:
        best.chosen = True
    return DesignResult(
        out=out,
        space=space,
        rows=rows,
        baselines=baselines,
        best=best,
        levels=levels,
        computed=runner.computed,
        reused=runner.reused,
        node_memory=node,
        solves=runner.solves,
    )
