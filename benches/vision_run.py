"""Wall time of a 15-minute closed-loop run with the camera and the tracker (issue 22: aim ≤ 3 s
on one core), the same run on the true target state measured beside it.

μ* of the ``quick-stochastic`` preset (solved here, in seconds) and LGVF (which decides every
0.2 s, ten times as often as μ*) fly 60 s warm-up + 15 min after the stochastic target with
the kinematic truth model, ``--sensor camera`` (:mod:`uavtrack.sim.vision`: a frame, a
geolocation and a tracker step every 0.1 s) on each frame-step engine (``camera``: the numpy
one, ``engine = "python"``; ``camera-rust``: the compiled one, ``engine = "rust"``) and
``--sensor truth`` (the baseline), all measured in the same process: one run
alone, and per run of a batch of ``--batch`` runs flown together as ``uavtrack evaluate``
flies them (vectorized across runs). Pinned to one core (``os.sched_setaffinity``), BLAS
single-threaded; best of ``--repeat``. Run: ``.venv/bin/python benches/vision_run.py`` (a few
minutes).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import dataclasses
import time

from uavtrack import sim
from uavtrack.config import load_preset, load_sensor
from uavtrack.solver import solve


def _best(ctrl: object, sc: sim.Scenario, runs: list[int], repeat: int) -> tuple[float, float]:
    """Best wall time and best CPU time of this process (s): on a shared machine the CPU time
    is what one free core would take."""
    wall = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        sim.simulate_batch(ctrl, sim.StochasticTarget(), scenario=sc, seed=1, runs=runs)
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="timings per case (best counts)")
    ap.add_argument("--minutes", type=float, default=15.0, help="metrics window (min)")
    ap.add_argument("--batch", type=int, default=20, help="runs per batch")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    mu = sim.PolicyController(solve(load_preset("quick-stochastic"), progress=False))
    lgvf = sim.LGVF(sim.DEFAULT_STANDOFF)
    camera = sim.Scenario.flight(args.minutes, sensor=load_sensor("camera"))
    truth = camera.with_(sensor=None)
    rust = camera.with_(sensor=dataclasses.replace(load_sensor("camera"), engine="rust"))
    flown = camera.duration / 60.0
    print(
        f"a closed-loop run of {flown:g} simulated minutes (60-s warm-up + {args.minutes:g} "
        f"min), stochastic target, kinematic truth model, one core, best of {args.repeat}:"
    )
    head = f"per run of {args.batch}"
    print(f"  {'':5s} {'':11s} {'alone: CPU':>11s} {'wall':>8s} {head + ': CPU':>20s} {'wall':>8s}")
    for label, ctrl in (("mu*", mu), ("LGVF", lgvf)):
        for name, sc in (("truth", truth), ("camera", camera), ("camera-rust", rust)):
            w1, c1 = _best(ctrl, sc, [0], args.repeat)
            wn, cn = _best(ctrl, sc, list(range(args.batch)), args.repeat)
            n = args.batch
            print(
                f"  {label:5s} {name:11s} {c1:9.2f} s {w1:6.2f} s {cn / n:18.2f} s {wn / n:6.2f} s"
            )
    print("target: at most 3 s per 15-minute run with the camera and the tracker")


if __name__ == "__main__":
    main()
