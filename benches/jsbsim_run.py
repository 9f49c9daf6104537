"""Wall time of one 15-minute closed-loop run in JSBSim on one core (issue 13: aim ≤ 20 s).

μ* of the ``j3cub-stochastic`` preset (solved here, well under a second) and LGVF (which
decides every 0.2 s, ten times as often as μ*) each fly one run of 60 s warm-up + 15 min after
the stochastic target in JSBSim's J3Cub with the default turbulence, in this process
(``parallel=False``: one core); best of ``--repeat`` runs; then the same for the Zagi wing
(issue 23: the default aircraft, μ* of quick-stochastic at 18 m/s; its runs start with the
airframe-held propeller spin-up of the flown trim). For reference it also times the same run
with the kinematic truth model, and one JSBSim batch of two runs spread over two processes.
Run: ``.venv/bin/python benches/jsbsim_run.py`` (about two minutes).
"""

from __future__ import annotations

import argparse
import time

from uavtrack import sim
from uavtrack.config import load_preset
from uavtrack.solver import solve


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs timed per case (best counts)")
    ap.add_argument("--minutes", type=float, default=15.0, help="metrics window (min)")
    args = ap.parse_args()
    target = sim.StochasticTarget()
    lgvf = sim.LGVF(sim.DEFAULT_STANDOFF)
    for aircraft, preset in (("J3Cub", "j3cub-stochastic"), ("zagi", "quick-stochastic")):
        cfg = load_preset(preset)
        mu = sim.PolicyController(solve(cfg, progress=False))
        jsb = sim.Scenario.flight(
            args.minutes, warmup=60.0, truth=sim.JSBSimTruth(aircraft=aircraft), config=cfg
        )
        kin = jsb.with_(truth=sim.TruthModel())
        flown = jsb.duration / 60.0
        print(
            f"one closed-loop run of {flown:g} simulated minutes (60-s warm-up + "
            f"{args.minutes:g} min), stochastic target, one core, best of {args.repeat}:"
        )
        for label, ctrl, sc in (
            (f"JSBSim {aircraft}, mu*", mu, jsb),
            (f"JSBSim {aircraft}, LGVF", lgvf, jsb),
            (f"kinematic truth ({preset}), mu*", mu, kin),
        ):
            best = float("inf")
            for r in range(args.repeat):
                t0 = time.perf_counter()
                tr = sim.simulate_batch(
                    ctrl, target, scenario=sc, seed=1, runs=[r], parallel=False
                )[0]
                best = min(best, time.perf_counter() - t0)
            m = tr.metrics()
            print(
                f"  {label:36s} {best:6.2f} s wall  ({60 * flown / best:,.0f}x real time; "
                f"avg g {m.g_mean:.2f}, lost {m.lost_count})"
            )
    t0 = time.perf_counter()
    sim.simulate_batch(
        mu, target, scenario=jsb.with_(truth=sim.JSBSimTruth(workers=2)), seed=1, runs=4
    )
    print(
        f"  JSBSim mu*, 4 runs on 2 processes: {time.perf_counter() - t0:.2f} s wall "
        "(process start included)"
    )


if __name__ == "__main__":
    main()
