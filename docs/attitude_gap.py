"""What the 6-DOF attitude costs the camera (docs/evaluation.md, "The Zagi wing in JSBSim"):
JSBSim runs re-scored as if parts of the aircraft's attitude were not there.

Each controller flies ``--runs`` runs in JSBSim (the default wing; seed, target and starts as
``uavtrack evaluate``); the cost g of eqs (11)–(12) is then recomputed from the recorded flight
with the line of sight of :func:`uavtrack.sim.attitude_line_of_sight`:

- ``as flown``: the body's heading (from the air velocity's, the pitch, roll and sideslip, for a
  level flight path: :func:`body_heading`), pitch θ, roll φ, height (what the evaluation
  scores; the ``recorded`` row is the evaluation's own cost, for comparison);
- ``θ = 0``: the camera's pan-tilt base held level in pitch (the kinematic model's zero pitch);
- ``θ = 0, β = 0``: and the body along the air velocity (no sideslip);
- ``θ = 0, β = 0, h = 170 m``: and the height held exactly (the kinematic model's camera).

The difference between the first and the last rows is what the flown attitude and height add
to the cost, the policy's and the baseline's alike.

Usage: ``python docs/attitude_gap.py [--runs N] [--minutes M] [--standoff R] [--target
stochastic|road] POLICY.npz``
"""

from __future__ import annotations

import argparse

import numpy as np

from uavtrack import load_policy, sim


def body_heading(psi_air: np.ndarray, theta: np.ndarray, phi: np.ndarray, beta: np.ndarray):
    """The body's heading (rad, ours: counter-clockwise from east) from the air velocity's
    heading ``psi_air``, pitch, roll and sideslip, for a level flight path: the angle of attack
    α that makes the air velocity V(cos α cos β, sin β, sin α cos β) level in the body
    attitude (θ, φ), then the horizontal angle between the body x-axis and that velocity."""
    ct, st, cp, sp, cb, sb = (np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi),
                              np.cos(beta), np.sin(beta))  # fmt: skip
    a, b, c = cp * ct * cb, -st * cb, -sp * ct * sb
    alpha = np.arcsin(np.clip(c / np.hypot(a, b), -1, 1)) - np.arctan2(b, a)
    sa, ca = np.sin(alpha), np.cos(alpha)
    north = ct * ca * cb + sp * st * sb + cp * st * sa * cb
    east = cp * sb - sp * sa * cb
    return psi_air + np.arctan2(east, north)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policy")
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--standoff", type=float, default=100.0)
    ap.add_argument("--target", choices=("stochastic", "road"), default="stochastic")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    pol = load_policy(args.policy)
    cfg = pol.config
    sc = sim.Scenario.flight(args.minutes, warmup=60.0, truth=sim.JSBSimTruth(), config=cfg)
    target = sim.StochasticTarget() if args.target == "stochastic" else sim.RoadTarget()
    h = cfg.uav.altitude
    print(
        f"JSBSim {sc.truth.describe()}, {cfg.uav.airspeed:g} m/s, {args.target} target, "
        f"{args.runs} runs x {args.minutes:g} min, seed {args.seed}: mean g\n"
    )
    ctrls = [(f"μ* {cfg.name}", sim.PolicyController(pol)), (f"LGVF {args.standoff:g} m",
             sim.LGVF(args.standoff))]  # fmt: skip
    rows: dict[str, list[float]] = {}
    for name, ctrl in ctrls:
        trs = sim.simulate_batch(ctrl, target, scenario=sc, seed=args.seed, runs=args.runs)
        acc: dict[str, list[float]] = {}
        for tr in trs:
            w = tr.t >= tr.warmup
            xy, tg = tr.uav[w, :2], tr.target[w, :2]
            psi, phi = tr.uav[w, 2], tr.uav[w, 3]
            beta, theta, alt = tr.sideslip[w], tr.pitch[w], tr.altitude[w]
            zero = np.zeros_like(theta)
            body = body_heading(psi, theta, phi, beta)
            cases = {
                "as flown": (body, theta, alt),
                "θ = 0": (body, zero, alt),
                "θ = 0, β = 0": (psi, zero, alt),
                "θ = 0, β = 0, h = 170 m": (psi, zero, np.full_like(alt, h)),
            }
            for case, (head, pitch, height) in cases.items():
                az, el, rho = sim.attitude_line_of_sight(xy, tg, head, pitch, phi, height)
                acc.setdefault(case, []).append(float(sim.attitude_cost(az, el, rho, cfg).mean()))
            acc.setdefault("recorded", []).append(float(tr.g[w].mean()))
        rows[name] = [float(np.mean(v)) for v in acc.values()]
        labels = list(acc)
    print("| line of sight from | " + " | ".join(rows) + " |")
    print("| --- |" + " --- |" * len(rows))
    for i, lab in enumerate(labels):
        print(f"| {lab} | " + " | ".join(f"{v[i]:.2f}" for v in rows.values()) + " |")


if __name__ == "__main__":
    main()
