"""``uavtrack simulate``: fly one closed-loop run in simulation and write it as CSV."""

from __future__ import annotations

import argparse

from uavtrack.cli import _sim
from uavtrack.cli._args import output_file

HELP = "fly one closed-loop run in simulation and write it as CSV"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    who = parser.add_mutually_exclusive_group(required=True)
    who.add_argument("--policy", metavar="FILE", help=_sim.POLICY_HELP)
    who.add_argument("--baseline", choices=_sim.BASELINE_CHOICES, help="fly a baseline instead")
    _sim.add_policy_arguments(parser)
    _sim.add_sim_arguments(parser, evaluate=False)
    parser.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        required=True,
        help="where to write the run (CSV, one row per 0.1 s, written atomically)",
    )


def run(args: argparse.Namespace) -> int:
    from uavtrack import sim
    from uavtrack._utils.progress import Progress

    out = output_file(args.output)
    if args.standoff == "auto":
        raise ValueError("--standoff auto: only for evaluate; give a radius (m)")
    if args.replan is not None and not args.policy:
        raise ValueError(
            f"--replan {args.replan:g}: only for a --policy (a baseline keeps its own period)"
        )
    policies, ctrls = _sim.load_controllers(args, [args.policy] if args.policy else [])
    target = _sim.load_target(args, policies)
    scenario = _sim.scenario(args, sim.wind_vector(args.wind, args.wind_direction))
    ctrl = ctrls[0] if ctrls else _sim.baseline(args.baseline, args, _sim.standoff(args.standoff))
    sim.check_decision_period(ctrl, scenario)
    bar = Progress("simulate", not args.no_progress)
    traj = sim.simulate(
        ctrl, target, scenario=scenario, seed=args.seed, run=args.run, progress=bar.update
    )
    bar.finish()
    traj.to_csv(out)
    m = traj.metrics()
    print(f"wrote {out} ({traj.t.size} rows, every {scenario.log_dt:g} s)")
    print(
        f"{traj.controller} vs {target.describe()}, wind {args.wind:g} m/s, seed {args.seed} "
        f"run {args.run}; window {m.t0:g}-{m.t1:g} s:"
    )
    if args.replan is not None or isinstance(ctrl, sim.BinaryPolicyController):
        print(f"  {ctrl.describe()}; decided every {traj.decision_period:g} s")
    print(
        f"  ϑ min/max {m.azimuth_min_deg:.1f}/{m.azimuth_max_deg:.1f} deg, var "
        f"{m.azimuth_var_deg2:.1f} deg²; ρ avg {m.rho_mean:.1f} m, var {m.rho_var:.0f} m²; "
        f"avg g {m.g_mean:.3f}"
    )
    print(
        f"  lost sight {m.lost_count}× ({m.lost_time:.1f} s out of the FOR), in FOV "
        f"{100 * m.fov_share:.1f} %; roll commands: "
        + ", ".join(f"{k}: {100 * v:.1f} %" for k, v in m.roll_shares.items())
    )
    if m.tracked:
        print(
            f"  track: geolocation RMS {m.geo_rms_m:.2f} m, 95th pct {m.geo_p95_m:.2f} m; "
            f"tracked {100 * (m.track_share or 0):.2f} % of the time, {m.track_losses} "
            f"losses, {m.reacquire_s:.1f} s to reacquire (mean gap); NEES {m.nees:.2f}; "
            f"{m.detections_per_min:.0f} detections and {m.false_per_min:.1f} false per min"
        )
    return 0
