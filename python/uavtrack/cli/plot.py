"""``uavtrack plot``: the paper's figures from a policy, a run or a config (PNG, SVG, PDF)."""

from __future__ import annotations

import argparse
from pathlib import Path

from uavtrack.cli._args import (
    add_config_arguments,
    add_seed_argument,
    float_in,
    float_list,
    int_in,
    load_from_args,
)

HELP = "draw a figure of the paper from a policy, a run or a config (PNG, SVG, PDF)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="figure", metavar="FIGURE", required=True)

    def add(name: str, help: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help, description=help)
        p.add_argument(
            "-o",
            "--output",
            metavar="FILE",
            default=f"{name}.png",
            help=f"image to write, .png, .svg or .pdf (default: {name}.png)",
        )
        return p

    p = add("surface", "the control surface of a policy on the (ζ1, ζ2) plane (Figures 4, 10)")
    p.add_argument("policy", metavar="POLICY", help="a solved policy (.npz)")
    p.add_argument(
        "--slice",
        metavar="ZETA3_DEG,ZETA4_DEG,ZETA5",
        type=float_list,
        default=[0.0, 0.0, 8.0],
        help="heading (deg), roll (deg), target speed (m/s) of the slice, snapped "
        "to the grid (default: 0,0,8)",
    )
    p.add_argument(
        "--stage",
        metavar="K",
        type=int_in(0, None, ">= 0"),
        default=0,
        help="the stage k of μ_k / γ_k (default: 0)",
    )
    p = add("trajectory", "UAV and target paths of a run (Figures 13, 16)")
    p.add_argument("run", metavar="RUN.csv", help="a run written by uavtrack simulate")
    p = add("geometry", "azimuth with the pan limits, and distance, against time (Figures 14, 17)")
    p.add_argument("run", metavar="RUN.csv", help="a run written by uavtrack simulate")
    add_config_arguments(p)
    p = add("roll", "the roll-command sequence of a run (Figures 15, 18)")
    p.add_argument("run", metavar="RUN.csv", help="a run written by uavtrack simulate")
    p = add(
        "track",
        "the target's estimate against the truth, the geolocation error and the detections "
        "over time, of a run flown on a camera (simulate --sensor camera)",
    )
    p.add_argument("run", metavar="RUN.csv", help="a run written by uavtrack simulate --sensor")
    p = add("target-samples", "target positions after one hold from two speeds (Figure 9)")
    add_config_arguments(p)
    p.add_argument(
        "--speeds",
        metavar="LIST",
        type=float_list,
        default=[8.0, 16.0],
        help="initial speeds, m/s, comma-separated (default: 8,16)",
    )
    p.add_argument(
        "--samples",
        metavar="N",
        type=int_in(1, None, ">= 1"),
        default=1000,
        help="samples per speed (default: 1000)",
    )
    add_seed_argument(p, None, "random seed (default: the config's seed)")
    p = add("turn-rate-window", "the turn-rate window h(ν) of the target model (Figure 8)")
    add_config_arguments(p)
    p = add("cost", "the azimuth penalty g1(ϑ) with the pan limits (Figure 3)")
    add_config_arguments(p)
    p = add(
        "target-fit",
        "how well the Section 3.3 model fitted to tracks predicts their "
        "held-out holds (as uavtrack fit-target fits it)",
    )
    p.add_argument(
        "tracks",
        nargs="+",
        metavar="TRACK.csv",
        help="recorded target tracks, CSV with the header t,x,y (s, m, m)",
    )
    p.add_argument(
        "--period",
        metavar="T",
        type=float_in(0, "> 0 (s)", strict=True),
        default=2.0,
        help="hold period T, s (default: 2)",
    )
    p.add_argument(
        "--bootstrap",
        metavar="N",
        type=int_in(0, None, ">= 0"),
        default=0,
        help="bootstrap replicates for the intervals listed in the figure "
        "(default: 0, the estimates only)",
    )
    add_seed_argument(p, 0, "seed of the model samples (and of the bootstrap) (default: 0)")


def run(args: argparse.Namespace) -> int:
    from uavtrack import plots

    out = Path(args.output)
    if out.suffix.lower() not in plots.FORMATS:
        raise ValueError(
            f"--output {out}: unknown image suffix {out.suffix!r}; expected one "
            f"of {', '.join(plots.FORMATS)}"
        )
    if args.figure == "surface":
        from uavtrack.policy import load_policy

        if len(args.slice) != 3:
            raise ValueError(
                f"--slice {','.join(f'{v:g}' for v in args.slice)}: expected "
                "three numbers ZETA3_DEG,ZETA4_DEG,ZETA5"
            )
        fig = plots.surface(load_policy(args.policy), args.slice, stage=args.stage)
    elif args.figure == "trajectory":
        fig = plots.trajectory(args.run)
    elif args.figure == "geometry":
        fig = plots.geometry(args.run, load_from_args(args))
    elif args.figure == "roll":
        fig = plots.roll(args.run)
    elif args.figure == "track":
        fig = plots.track(args.run)
    elif args.figure == "target-samples":
        fig = plots.target_samples(
            load_from_args(args), speeds=args.speeds, n=args.samples, seed=args.seed
        )
    elif args.figure == "turn-rate-window":
        fig = plots.turn_rate_window(load_from_args(args))
    elif args.figure == "target-fit":
        from uavtrack.identify import fit_target

        fig = plots.target_fit(
            fit_target(args.tracks, period=args.period, bootstrap=args.bootstrap, seed=args.seed)
        )
    else:
        fig = plots.cost(load_from_args(args))
    plots.save(fig, out)
    print(f"wrote {out}")
    return 0
