"""Where a config's stochastic target model (Section 3.3) expects a car that stands at t = 0
(docs/solving.md, "Wind on SUMO traffic"; issue 27): the mean speed, path length and distance
from the start after 10 s and after the planning horizon K·T, drawn with the solver's own
sampler (:func:`uavtrack.model.sample_target`, one hold after another from v = 0).

The speed model keeps v' = clamp(v + aT, 0, v̄), so from v = 0 the speed is a random walk
reflected at 0: the model predicts a standing car to drive off. Planned in the ground frame (a
wind library), a car standing at a light sits exactly there.

Run: ``python docs/wind_standing_car.py road-wind j3cub-wind [--draws 200000]`` (presets or
TOML files).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import uavtrack
from uavtrack import model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("configs", nargs="+", help="preset names or TOML config files")
    ap.add_argument("--draws", type=int, default=200_000, help="cars drawn (default: 200000)")
    args = ap.parse_args()
    cols = ["config", "σ_a (m/s²)", "T (s)", "after", "mean speed (m/s)", "mean path (m)"]
    print("| " + " | ".join([*cols, "mean distance (m)"]) + " |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name in args.configs:
        cfg = uavtrack.load_config(name) if Path(name).is_file() else uavtrack.load_preset(name)
        period, horizon = cfg.solver.period, cfg.solver.horizon
        v = np.zeros(args.draws)
        x, y, psi, path = (np.zeros(args.draws) for _ in range(4))
        report = {round(10.0 / period), horizon}
        for k in range(1, horizon + 1):
            s = model.sample_target(v, cfg, seed=k)
            c, si = np.cos(psi), np.sin(psi)
            x += c * s["dx"] - si * s["dy"]  # the hold's displacement, rotated to the start frame
            y += si * s["dx"] + c * s["dy"]
            path += np.hypot(s["dx"], s["dy"])  # a lower bound on the hold's arc length
            psi += s["dpsi"]
            v = s["v_next"]
            if k in report:
                print(
                    f"| {cfg.name} | {cfg.target.accel_std:g} | {period:g} | {k * period:g} s | "
                    f"{v.mean():.2f} | {path.mean():.1f} | {np.hypot(x, y).mean():.1f} |"
                )


if __name__ == "__main__":
    main()
