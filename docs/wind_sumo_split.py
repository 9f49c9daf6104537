"""Where the road wind library loses to eqs 28-29 on SUMO traffic (docs/solving.md, "Wind on
SUMO traffic"; issue 27): avg g split by the car's state, stopped (v < 0.5 m/s) or moving, over
the 15-min window of the 20 runs of ``uavtrack evaluate --target sumo --seed 1`` in a steady
wind, for the library's member that flies that wind (the nearest speed, the lower on a tie),
its windless W = 0 member and LGVF at 80 m.

Run in the folder of the study: ``python docs/wind_sumo_split.py road-wind.npz 6 --cache drives``
(the library from ``uavtrack solve --preset road-wind``; ``--cache`` the drive cache the
evaluation used, or none to run SUMO again).
"""

from __future__ import annotations

import argparse

import numpy as np

from uavtrack import sim
from uavtrack.policy import load_library
from uavtrack.sim.targets.sumo import SumoTarget


def split(ctrl: sim.Controller, target: SumoTarget, sc: sim.Scenario) -> tuple[float, ...]:
    """Mean g over the window, while stopped, while moving, and the stopped share."""
    stopped, moving = [], []
    for tr in sim.simulate_batch(ctrl, target, scenario=sc, seed=1, runs=20):
        w = tr.t >= sc.warmup
        still = tr.target[w, 3] < 0.5
        stopped.append(tr.g[w][still])
        moving.append(tr.g[w][~still])
    s, m = np.concatenate(stopped), np.concatenate(moving)
    return (
        float(np.concatenate([s, m]).mean()),
        float(s.mean()),
        float(m.mean()),
        s.size / (s.size + m.size),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("library", help="the wind library (.npz)")
    ap.add_argument("wind", type=float, help="the steady wind, m/s (blowing along +x)")
    ap.add_argument("--cache", default=None, help="SUMO drive cache folder")
    args = ap.parse_args()
    lib = load_library(args.library)
    k = int(lib.select(args.wind)[0])  # the member the closed loop flies
    target = SumoTarget(cache=args.cache)
    sc = sim.Scenario(duration=960.0, warmup=60.0, wind=(args.wind, 0.0))
    ctrls = {
        f"member W = {lib.speeds[k]:g} m/s": sim.PolicyController(lib.members[k]),
        "W = 0 member (eqs 28-29)": sim.PolicyController(lib.members[0]),
        "LGVF 80 m": sim.LGVF(standoff=80.0),
    }
    for name, c in ctrls.items():
        g, s, m, share = split(c, target, sc)
        print(f"{name}: g {g:.2f}; stopped ({share:.0%} of the window) {s:.2f}; moving {m:.2f}")


if __name__ == "__main__":
    main()
