"""The units of work of a design, each a pure function of its inputs, run on a Ray worker or in
this process: :func:`baseline_unit` (LGVF on one target: the standoff sweep, then every wind on
common random numbers) and :func:`candidate_unit` (solve, export to the binary, fly from the
binary on every target and wind, paired against the baseline's runs).

A unit returns plain data (numbers, strings, the binary's and the policy file's bytes) and
touches no file of the design, so a worker on another machine needs no shared folder: the
driver writes what a unit returns (:mod:`uavtrack.design_search.store`). Its seeds come from its
inputs (the config's seed for the solve, the design's ``[evaluate] seed`` for the runs), never
from where or when it runs, so a unit rerun after a worker died returns the same result.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from uavtrack import _core
from uavtrack._utils.memory import peak_rss
from uavtrack.config import Config
from uavtrack.design_search.space import EvalSpec, TargetSpec
from uavtrack.evaluate import Evaluation, RunRecord, evaluate
from uavtrack.policy.binary import encode, export_policy
from uavtrack.sim import (
    LGVF,
    SWEEP_SEED,
    BinaryPolicyController,
    JSBSimTruth,
    Metrics,
    Scenario,
    TargetModel,
    TruthModel,
    standoff_sweep,
)
from uavtrack.sim.targets import ReplayTarget, RoadTarget, StochasticTarget, SumoTarget
from uavtrack.sim.targets.sumo import sumo_version
from uavtrack.solver import estimate_memory, solve

__all__ = [
    "baseline_key",
    "baseline_unit",
    "candidate_key",
    "candidate_unit",
    "coarsened",
    "drive_cache",
    "paired",
    "with_pairs",
]

BASELINE = "LGVF"
"""The baseline's label in a candidate's paired evaluation."""


def _plan_dict(plan: EvalSpec) -> dict[str, Any]:
    d = dataclasses.asdict(plan)
    d["targets"] = [_target_id(t) for t in plan.targets]
    return d


def _target_id(t: TargetSpec) -> str:
    if t.kind == "sumo":  # the drives are SUMO's: a unit is kept per SUMO version and options
        return f"sumo:{sumo_version()}:{SumoTarget().describe()}"
    if t.kind != "replay":
        return t.kind
    return f"replay:{hashlib.sha256(t.text.encode()).hexdigest()[:16]}"


def drive_cache() -> Path:
    """The SUMO drive cache of the units on this machine (every candidate and LGVF fly the
    same drives): ``$UAVTRACK_CACHE/sumo-drives``, else ``$XDG_CACHE_HOME/uavtrack/sumo-drives``,
    else ``~/.cache/uavtrack/sumo-drives``. A cached drive is keyed by everything it depends
    on (:func:`uavtrack.sim.targets.sumo.drive_key`), so it never changes a figure."""
    root = os.environ.get("UAVTRACK_CACHE")
    if root:
        return Path(root) / "sumo-drives"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "uavtrack" / "sumo-drives"


def _digest(obj: Any) -> str:
    text = json.dumps(obj, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def baseline_key(base: Config, target: TargetSpec, plan: EvalSpec) -> str:
    """The name on disk of a baseline unit: a digest of everything it depends on."""
    return "b-" + _digest(
        {
            "kind": "baseline",
            "world": base.digest(),
            "target": _target_id(target),
            "plan": _plan_dict(dataclasses.replace(plan, targets=(target,))),
            "version": _core.__version__,
        }
    )


def candidate_key(config: Config, replan: float | None, world: Config, plan: EvalSpec) -> str:
    """The name on disk of a candidate unit (at one level of the screen): a digest of its
    config, its re-planning period, the world it is flown in and how it is flown."""
    return "c-" + _digest(
        {
            "kind": "candidate",
            "config": config.digest(),
            "world": world.digest(),
            "replan": replan,
            "plan": _plan_dict(plan),
            "version": _core.__version__,
            # 2: the runs are kept and paired with LGVF by the driver (1: paired in the unit)
            "unit": 2,
        }
    )


def coarsened(config: Config, factor: float) -> Config:
    """``config`` with its position step multiplied by ``factor`` (about factor² fewer
    states), the position axis kept centred on the same span (the cheap grid of the screen);
    ``config`` itself for a factor of 1."""
    if factor == 1:
        return config
    pos = config.grid.position
    step = pos.step * factor
    centre = (pos.start + pos.stop) / 2
    half = math.floor((pos.stop - pos.start) / step / 2 + 1e-9) * step
    if half <= 0:
        half = step
    axis = {"start": centre - half, "stop": centre + half, "step": step}
    return config.with_overrides({"grid": {"position": axis}})


def _target(spec: TargetSpec, world: Config, folder: Path) -> TargetModel:
    if spec.kind == "stochastic":
        return StochasticTarget(world)
    if spec.kind == "road":
        return RoadTarget()
    if spec.kind == "sumo":
        return SumoTarget(cache=drive_cache())
    path = folder / Path(spec.path).name
    path.write_text(spec.text, encoding="utf-8")
    return ReplayTarget(path)


def _scenario(plan: EvalSpec, world: Config) -> Scenario:
    truth: TruthModel | JSBSimTruth
    if plan.truth_model == "jsbsim":
        kw: dict[str, Any] = {}
        if plan.aircraft is not None:
            kw["aircraft"] = plan.aircraft
        if plan.turbulence is not None:
            kw["turbulence_w20"] = plan.turbulence
        truth = JSBSimTruth(workers=1, **kw)
    elif plan.truth_model == "planning":
        truth = TruthModel.planning()
    else:
        truth = TruthModel()
    return Scenario.flight(plan.minutes, warmup=plan.warmup, truth=truth, config=world)


def _flown_in(sc: Scenario) -> dict[str, Any]:
    """What a unit's runs were flown in, for its result.json: the truth model
    (``[evaluate] truth_model``), the JSBSim aircraft (None for the kinematic models) and the
    truth's one-line description."""
    truth = sc.truth
    if isinstance(truth, JSBSimTruth):
        return {"truth_model": "jsbsim", "aircraft": truth.aircraft, "truth": truth.describe()}
    model = "planning" if truth == TruthModel.planning() else "default"
    return {"truth_model": model, "aircraft": None, "truth": truth.describe()}


def _fly(ctrl: Any, tgt: TargetModel, plan: EvalSpec, sc: Scenario) -> Evaluation:
    """``ctrl`` flown on ``plan``'s runs at every wind (seed ``plan.seed``: the same runs for
    every candidate and LGVF)."""
    return evaluate(
        [ctrl],
        tgt,
        minutes=plan.minutes,
        runs=plan.runs,
        winds=plan.winds,
        wind_direction_deg=plan.wind_direction,
        seed=plan.seed,
        scenario=sc,
    )


def _records(ev: Evaluation) -> list[dict[str, Any]]:
    return [
        {"wind": r.wind, "run": r.run, "metrics": dataclasses.asdict(r.metrics)} for r in ev.records
    ]


def baseline_unit(world: Config, target: TargetSpec, plan: EvalSpec) -> dict[str, Any]:
    """LGVF on ``target``: its standoff swept (seed ``plan.seed`` + SWEEP_SEED, not the
    evaluation's runs) unless ``plan.standoff`` gives it, then flown on ``plan.runs`` runs at
    every wind; returns the radius, the sweep and every run's statistics."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="uavtrack-design-") as tmp:
        tgt = _target(target, world, Path(tmp))
        sc = _scenario(plan, world)
        sweep = None
        radius = plan.standoff
        if radius is None:
            sw = standoff_sweep(
                tgt, runs=plan.runs, minutes=plan.minutes, seed=plan.seed + SWEEP_SEED, scenario=sc
            )
            radius = sw.best
            sweep = {"radii": list(sw.radii), "g_mean": list(sw.g_mean), "g_sd": list(sw.g_sd)}
        ev = _fly(LGVF(radius), tgt, plan, sc)
    return {
        "kind": "baseline",
        "target": target.label,
        "standoff_m": radius,
        "sweep": sweep,
        **_flown_in(sc),
        "records": _records(ev),
        "wall_s": time.perf_counter() - t0,
    }


def paired(
    flown: Mapping[str, Any], baseline: Mapping[str, Any], plan: EvalSpec
) -> list[dict[str, Any]]:
    """The candidate's runs on one target (``flown``: an entry of a candidate result's
    ``targets``, its ``records``) paired with the baseline's stored runs on the same target,
    per wind of ``plan``: the means, the difference with its 95 % interval (absolute and
    relative to LGVF's mean) and both controllers' losses of sight."""
    label = f"{BASELINE} {baseline['standoff_m']:g} m"
    policy = "policy"

    def runs(name: str, records: Sequence[Mapping[str, Any]]) -> list[RunRecord]:
        return [
            RunRecord(name, float(r["wind"]), int(r["run"]), Metrics(**r["metrics"]))
            for r in records
        ]

    both = Evaluation(
        controllers=[policy, label],
        descriptions=[policy, f"LGVF standoff {baseline['standoff_m']:g} m"],
        winds=list(plan.winds),
        runs=plan.runs,
        minutes=plan.minutes,
        seed=plan.seed,
        target=str(flown["target"]),
        settings={},
        commands_deg=(),
        records=[*runs(policy, flown["records"]), *runs(label, baseline["records"])],
        roles=["policy", "baseline"],
    )
    out = []
    for w in plan.winds:
        pd = both.paired(policy, label, wind=w)
        lo, hi = pd.ci
        scale = 100.0 / pd.mean_b if pd.mean_b else float("nan")
        out.append(
            {
                "wind": w,
                "n": pd.n,
                "g": pd.mean_a,
                "g_lgvf": pd.mean_b,
                "diff": pd.mean,
                "diff_lo": lo,
                "diff_hi": hi,
                "rel_pct": pd.relative,
                "rel_lo_pct": lo * scale,
                "rel_hi_pct": hi * scale,
                "lost": pd.lost_a,
                "lost_lgvf": pd.lost_b,
            }
        )
    return out


def with_pairs(
    result: Mapping[str, Any], baselines: Mapping[str, Mapping[str, Any]], plan: EvalSpec
) -> dict[str, Any]:
    """A stored candidate result with, on each target, LGVF's radius and the paired figures
    against ``baselines`` (target label → :func:`baseline_unit`'s result) added."""
    targets = []
    for t in result["targets"]:
        base = baselines[t["target"]]
        targets.append(t | {"standoff_m": base["standoff_m"], "paired": paired(t, base, plan)})
    return dict(result) | {"targets": targets}


def _peak_rss_bytes() -> int:
    return peak_rss()


def candidate_unit(
    config: Config,
    replans: Sequence[float | None],
    world: Config,
    plan: EvalSpec,
    *,
    threads: int = 1,
) -> dict[str, Any]:
    """Solves ``config`` once, exports its binary, and flies the binary, re-planning every
    ``replan`` s (None: every T) for each of ``replans``, on every target and wind of
    ``plan`` in ``world`` (the candidates that differ in their re-planning period alone share
    one solve). Returns ``results`` (one per re-planning period, in order: the solve's figures
    and that flight's runs on each target, paired with LGVF later by :func:`with_pairs`, so
    that a candidate does not wait for the baseline) and the binary's and the stage-0 policy
    file's bytes (``bin``, ``npz``). The measured peak is this process's peak resident memory
    (a fresh worker per unit on Ray, so it is the unit's)."""
    if not replans:
        raise ValueError("candidate_unit: no re-planning period to fly")
    est = estimate_memory(config)
    t0, c0 = time.perf_counter(), time.process_time()
    policy = solve(config, threads=threads)
    solve_s, solve_cpu = time.perf_counter() - t0, time.process_time() - c0
    measured = _peak_rss_bytes()
    data, report = encode(policy)
    sc = _scenario(plan, world)
    results = []
    with tempfile.TemporaryDirectory(prefix="uavtrack-design-") as tmp:
        tgts = [(spec, _target(spec, world, Path(tmp))) for spec in plan.targets]
        for replan in replans:
            t1, c1 = time.perf_counter(), time.process_time()
            ctrl = BinaryPolicyController(data, config, replan=replan)
            targets = []
            for spec, tgt in tgts:
                ev = _fly(ctrl, tgt, plan, sc)
                targets.append({"target": spec.label, "records": _records(ev)})
            results.append(
                {
                    "kind": "candidate",
                    "replan": replan,
                    "n_states": config.n_states,
                    "solve_s": solve_s,
                    "eval_s": time.perf_counter() - t1,
                    "solve_cpu_s": solve_cpu,
                    "eval_cpu_s": time.process_time() - c1,
                    "shared_solve": len(replans),
                    "est_peak_bytes": est.peak_bytes,
                    "est_arrays_bytes": est.arrays_bytes,
                    "measured_peak_bytes": measured,
                    "bin_bytes": int(report["bytes"]),
                    **_flown_in(sc),
                    "targets": targets,
                }
            )
        npz_path = Path(tmp) / "policy.npz"
        export_policy(policy, npz_path, format="npz")
        npz = npz_path.read_bytes()
    return {"results": results, "bin": data, "npz": npz}
