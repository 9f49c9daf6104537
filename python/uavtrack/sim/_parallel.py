"""Batches of JSBSim runs spread over processes (:func:`simulate_parallel`).

The kinematic truth model vectorizes a batch of runs in NumPy; JSBSim integrates one aircraft
at a time in Python's loop, so a batch is split run by run over worker processes instead. Each
worker flies the batch function it is handed (:func:`uavtrack.sim.run.simulate_batch`, which
calls :func:`simulate_parallel` and passes itself, so this module imports nothing of the loop)
on its runs (``parallel=False``), and every run draws only from its own seeded streams, so the
result of a run is the same however the batch is split (and the same as flown alone).

The workers come from a fresh ``forkserver`` process (not forked from this one, whose
extension thread pool may be running: a forked copy of it would deadlock), and receive the
controller, the target model and the scenario pickled once per worker. Objects that cannot
be pickled (a compact-binary controller holds an extension object) are flown in this process,
one batch after another. The batch function is pickled by reference (a module-level
function), so each worker imports it from its module.
"""

from __future__ import annotations

import multiprocessing
import pickle
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from uavtrack.sim.controllers import Controller
    from uavtrack.sim.run import Scenario
    from uavtrack.sim.targets.base import TargetModel
    from uavtrack.sim.trajectory import Trajectory

__all__ = ["simulate_parallel"]

_JOB: dict[str, Any] = {}


def _init(payload: bytes) -> None:
    _JOB.update(pickle.loads(payload))


def _one(k: int) -> tuple[int, Trajectory]:
    j = _JOB
    tr = j["fly"](
        j["ctrl"],
        j["target"],
        scenario=j["scenario"],
        seed=j["seed"],
        runs=[j["runs"][k]],
        winds=j["winds"][k : k + 1],
        parallel=False,
    )[0]
    return k, tr


def simulate_parallel(
    fly: Callable[..., list[Trajectory]],
    ctrl: Controller,
    target: TargetModel,
    *,
    scenario: Scenario,
    seed: int,
    runs: Sequence[int],
    winds: np.ndarray,
    workers: int,
    progress: Callable[[float], None] | None = None,
) -> list[Trajectory]:
    """The runs ``runs`` (with steady winds ``winds``, (len(runs), 2) m/s) flown one per task
    on ``workers`` processes by the batch function ``fly`` (a module-level function, pickled
    by reference); the trajectories in the order of ``runs``."""
    job = dict(
        fly=fly,
        ctrl=ctrl,
        target=target,
        scenario=scenario,
        seed=seed,
        runs=list(runs),
        winds=np.asarray(winds, dtype=np.float64),
    )
    try:
        payload = pickle.dumps(job)
    except (TypeError, pickle.PicklingError, AttributeError):
        return fly(
            ctrl,
            target,
            scenario=scenario,
            seed=seed,
            runs=list(runs),
            winds=winds,
            progress=progress,
            parallel=False,
        )
    out: list[Trajectory | None] = [None] * len(runs)
    ctx = multiprocessing.get_context("forkserver")
    with ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_init, initargs=(payload,)
    ) as pool:
        futures = [pool.submit(_one, k) for k in range(len(runs))]
        done = 0
        for fut in as_completed(futures):
            k, tr = fut.result()
            out[k] = tr
            done += 1
            if progress is not None:
                progress(done / len(runs))
    return [t for t in out if t is not None]
