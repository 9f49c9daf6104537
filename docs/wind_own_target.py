"""A wind library and a windless policy flown against the planning model's own stochastic target
(docs/solving.md, "Wind on SUMO traffic"; issue 27).

``uavtrack evaluate --target stochastic`` flies the paper's target (Table 4, the default preset's
model); this flies the target model of the library's own config instead (for a road library:
the speed model fitted to SUMO drives, its hold T), so the planner's target model is exact and
only the wind's treatment differs between a wind library and a policy flown with eqs 28-29. It
prints the Tables 8-9-style and paired tables and writes the evaluation's JSON (pair its
controllers with ``docs/wind_pairs.py``).

Run: ``python docs/wind_own_target.py road-wind.npz road-wind-calm.npz --wind 0,3,6,9
--standoff 80 -o ev-own-target``.
"""

from __future__ import annotations

import argparse

from uavtrack import sim
from uavtrack.evaluate import evaluate
from uavtrack.policy import load_library, load_policy
from uavtrack.sim.targets.stochastic import StochasticTarget


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("library", help="a wind library's .npz (uavtrack solve with [wind] speeds)")
    ap.add_argument("policy", help="a windless policy's .npz, flown with eqs 28-29")
    ap.add_argument("--wind", default="0,3,6,9", help="wind speeds, m/s (default: 0,3,6,9)")
    ap.add_argument("--standoff", type=float, default=80.0, help="LGVF's standoff radius, m")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("-o", "--output", required=True, help="writes OUTPUT.json")
    args = ap.parse_args()
    lib = load_library(args.library)
    windless = load_policy(args.policy)
    winds = [float(w) for w in args.wind.split(",")]
    target = StochasticTarget(lib.members[0].config)
    ctrls = [sim.LibraryController(lib), sim.PolicyController(windless), sim.LGVF(args.standoff)]
    ev = evaluate(ctrls, target, minutes=args.minutes, runs=args.runs, winds=winds, seed=args.seed)
    print(ev.tables())
    for st in ev.paired_statistics:
        print("\n" + ev.paired_table(statistic=st).text())
    print(f"\nwrote {ev.to_json(args.output + '.json')}")


if __name__ == "__main__":
    main()
