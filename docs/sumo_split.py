"""Where the SUMO-fitted road μ* gains on LGVF (docs/sumo.md, issue 24): avg g split by the
car's state, stopped (v < 0.5 m/s) or moving, over the 15-min window of 20 runs per held-out
drive, in calm air, LGVF at the standoff its sweep chose for that drive.

Run in the folder of the study: ``python docs/sumo_split.py`` (needs sumo-road.npz and
held201.csv … held203.csv from the commands in docs/sumo.md).
"""

from __future__ import annotations

import numpy as np

import uavtrack
from uavtrack import sim
from uavtrack.sim.targets import ReplayTarget

DRIVES = (("held201.csv", 80.0), ("held202.csv", 100.0), ("held203.csv", 60.0))


def split(ctrl: sim.Controller, target: ReplayTarget) -> tuple[float, float, float]:
    """Mean g while stopped, while moving, and the stopped share of the window."""
    sc = sim.Scenario(duration=960.0, warmup=60.0)
    stopped, moving = [], []
    for tr in sim.simulate_batch(ctrl, target, scenario=sc, seed=1, runs=20):
        w = tr.t >= 60.0
        still = tr.target[w, 3] < 0.5
        stopped.append(tr.g[w][still])
        moving.append(tr.g[w][~still])
    s, m = np.concatenate(stopped), np.concatenate(moving)
    return float(s.mean()), float(m.mean()), s.size / (s.size + m.size)


def main() -> None:
    policy = uavtrack.load_policy("sumo-road.npz")
    for drive, standoff in DRIVES:
        target = ReplayTarget(drive)
        mu = split(sim.PolicyController(policy), target)
        lgvf = split(sim.LGVF(standoff=standoff), target)
        print(
            f"{drive}: stopped {mu[2]:.0%} of the time; g while stopped: mu* {mu[0]:.2f}, "
            f"LGVF {lgvf[0]:.2f}; while moving: mu* {mu[1]:.2f}, LGVF {lgvf[1]:.2f}"
        )


if __name__ == "__main__":
    main()
