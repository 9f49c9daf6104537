"""``uavtrack target-track``: write the track of a simulated target as a replay CSV ``t,x,y``
(the track a closed-loop run with the same seed, run and length meets)."""

from __future__ import annotations

import argparse

from uavtrack.cli._args import (
    add_config_arguments,
    add_seed_argument,
    float_in,
    int_in,
    output_file,
)
from uavtrack.cli._sim import add_sumo_arguments, sumo_options, sumo_target

HELP = (
    "write a simulated target's track (road drive, SUMO traffic or stochastic target) as a "
    "CSV t,x,y"
)

TARGETS = ("road", "sumo", "stochastic")
"""The ``--target`` models a track can be written of (the open-loop ones)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--target",
        choices=TARGETS,
        default="road",
        help="road: a casual driver on a generated road network (fast); sumo: a car in "
        "SUMO traffic (the uavtrack[sumo] extra); stochastic: Section 3.3 (default: road)",
    )
    add_sumo_arguments(parser)
    add_seed_argument(parser, 1, "random seed (default: 1, as uavtrack simulate)")
    parser.add_argument(
        "--run",
        metavar="R",
        type=int_in(0, 2**31, ">= 0"),
        default=0,
        help="run index within the seed (default: 0)",
    )
    parser.add_argument(
        "--minutes",
        metavar="M",
        type=float_in(0, "> 0", strict=True),
        default=15.0,
        help="minutes after the warm-up, as uavtrack simulate's --minutes (default: 15)",
    )
    parser.add_argument(
        "--warmup",
        metavar="S",
        type=float_in(0, ">= 0"),
        default=60.0,
        help="seconds before them, as uavtrack simulate's --warmup (default: "
        "60); the track covers warm-up + minutes",
    )
    add_config_arguments(parser)
    parser.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        required=True,
        help="where to write the track (CSV t,x,y, one row per 0.1 s, written atomically)",
    )


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from uavtrack import sim
    from uavtrack.cli._args import load_from_args
    from uavtrack.sim import targets

    out = output_file(args.output)
    sumo_options(args)
    if args.target in ("road", "sumo"):
        if args.preset is not None or args.config is not None:
            raise ValueError(
                "--preset/--config: only used with --target stochastic (its "
                "[target] table and period)"
            )
    if args.target == "road":
        target: sim.TargetModel = targets.RoadTarget()
    elif args.target == "sumo":
        target = sumo_target(args)
    elif args.preset is None and args.config is None:
        target = targets.StochasticTarget()  # what uavtrack simulate flies against
    else:
        target = targets.StochasticTarget(load_from_args(args))
    log_dt = sim.DEFAULT_LOG_DT
    duration = args.warmup + 60.0 * args.minutes
    n = round(duration / log_dt) + 1
    rng = sim.run_streams(args.seed, args.run)["target"]
    track = target.prepare([rng], n, log_dt).track[0]
    t = np.arange(n, dtype=np.float64) * log_dt
    targets.write_track_csv(out, t, track[:, 0], track[:, 1])
    v = track[:, 3]
    print(f"wrote {out} ({n} rows, every {log_dt:g} s, {duration:g} s)")
    print(
        f"{target.describe()}, seed {args.seed} run {args.run}: speed mean {v.mean():.2f} m/s, "
        f"max {v.max():.2f} m/s, stopped {100 * np.mean(v < targets.STOPPED_SPEED):.1f} % "
        "of the time"
    )
    print(
        f"the track a run of uavtrack simulate --target {args.target}{_sumo_args(args)} "
        f"--seed {args.seed} "
        f"--run {args.run} --minutes {args.minutes:g} --warmup {args.warmup:g} meets"
        + (
            ""
            if args.target in ("road", "sumo") or (args.preset is None and args.config is None)
            else " (with the default preset's target; here the config's)"
        )
    )
    return 0


def _sumo_args(args: argparse.Namespace) -> str:
    """The ``--sumo-*`` options given, as a command line would repeat them."""
    return "".join(
        f" --sumo-{k} {v}"
        for k, v in (("network", args.sumo_network), ("traffic", args.sumo_traffic))
        if v is not None
    )
