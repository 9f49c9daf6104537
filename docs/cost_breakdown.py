"""Where the cost goes (docs/evaluation.md, "The Zagi wing in JSBSim"): for each controller, the
mean over runs of the three terms of g = g1 + g2 + g3 (eqs 11–12: azimuth outside its band,
elevation off 45°, range), the mean range ρ, the share of time banked 25° or more and the
losses of sight, flown on the same runs (seed, target, starts) in the world of the first
policy.

Usage: ``python docs/cost_breakdown.py [--truth default|jsbsim] [--aircraft NAME] [--runs N]
[--minutes M] [--target stochastic|road] [--standoff R] POLICY.npz [POLICY.npz ...]``
(LGVF flies with ``--standoff``; the policies with their own hold T).
"""

from __future__ import annotations

import argparse

import numpy as np

from uavtrack import load_policy, sim


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+")
    ap.add_argument("--truth", choices=("default", "jsbsim"), default="default")
    ap.add_argument("--aircraft", default=sim.DEFAULT_AIRCRAFT)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--target", choices=("stochastic", "road"), default="stochastic")
    ap.add_argument("--standoff", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    policies = [load_policy(p) for p in args.policies]
    cfg = policies[0].config
    truth = sim.JSBSimTruth(aircraft=args.aircraft) if args.truth == "jsbsim" else sim.TruthModel()
    sc = sim.Scenario.flight(args.minutes, warmup=60.0, truth=truth, config=cfg)
    target = sim.StochasticTarget() if args.target == "stochastic" else sim.RoadTarget()
    c = cfg.cost
    ctrls = [(f"μ* {p.config.name}", sim.PolicyController(p)) for p in policies]
    ctrls.append((f"LGVF {args.standoff:g} m", sim.LGVF(args.standoff)))
    print(
        f"{args.truth} truth ({truth.describe()}), {cfg.uav.airspeed:g} m/s, {args.target} "
        f"target, {args.runs} runs x {args.minutes:g} min, seed {args.seed}\n"
    )
    print("| controller | avg g | g1 (azimuth) | g2 (elevation) | g3 (range) | avg ρ (m) | "
          "time at ∣φ∣ ≥ 25° | lost sight |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, ctrl in ctrls:
        trs = sim.simulate_batch(ctrl, target, scenario=sc, seed=args.seed, runs=args.runs)
        rows = []
        for tr in trs:
            w = tr.t >= tr.warmup
            g2 = (c.lambda2 * (tr.elevation[w] - c.elevation_ref)) ** 2
            g3 = (c.lambda3 * tr.rho[w]) ** 2
            g = tr.g[w]
            bank = np.abs(np.degrees(tr.uav[w, 3])) >= 25.0
            rows.append(
                [g.mean(), (g - g2 - g3).mean(), g2.mean(), g3.mean(), tr.rho[w].mean(),
                 100 * bank.mean(), tr.metrics().lost_count]
            )  # fmt: skip
        m = np.mean(rows, axis=0)
        print(
            f"| {name} | {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} | {m[3]:.2f} | {m[4]:.1f} | "
            f"{m[5]:.0f} % | {np.sum(np.array(rows)[:, 6]):.0f} |"
        )


if __name__ == "__main__":
    main()
