"""``uavtrack fit-target``: fit the Section 3.3 target model to recorded tracks and write its
``[target]`` section (:func:`uavtrack.identify.fit_target`)."""

from __future__ import annotations

import argparse

from uavtrack.cli._args import add_seed_argument, float_in, int_in, output_file

HELP = (
    "fit the Section 3.3 target model to recorded tracks (CSV t,x,y) and write its [target] section"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "tracks",
        nargs="+",
        metavar="TRACK.csv",
        help="recorded target tracks, CSV with the header t,x,y (s, m, m), e.g. "
        "from uavtrack target-track",
    )
    parser.add_argument(
        "--period",
        metavar="T",
        type=float_in(0, "> 0 (s)", strict=True),
        default=2.0,
        help="hold period T, s: a whole multiple (1, 2, ...) of the tracks' "
        "sample interval; solve with the same [solver] "
        "period (default: 2)",
    )
    parser.add_argument(
        "--position-noise",
        metavar="M",
        type=_noise,
        default=None,
        help="standard deviation of the white noise on each recorded coordinate, m "
        "(GPS-like), or 'auto' to estimate it from the tracks; unless negligible, the "
        "holds come from an RTS smoother and the estimates are corrected by simulation "
        "(0: the positions are exact) (default: auto)",
    )
    parser.add_argument(
        "--bootstrap",
        metavar="N",
        type=int_in(0, None, ">= 0"),
        default=200,
        help="block-bootstrap replicates for the 95 %% intervals, 0 for none (default: 200)",
    )
    add_seed_argument(
        parser,
        0,
        "seed of the bootstrap and of the model samples of the goodness of fit (default: 0)",
    )
    parser.add_argument(
        "--parts",
        choices=("all", "speed"),
        default="all",
        help="what the [target] section sets: all of Section 3.3, or only the "
        "speed model (v̄, σ_a, ϱ), keeping the including config's turn-rate "
        "window (what plans best on intersection traffic; see "
        "docs/evaluation.md) (default: all)",
    )
    parser.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        default=None,
        help="write the [target] section here (TOML, atomically); include it "
        'in a config with target = "FILE"',
    )


def _noise(text: str) -> float | None:
    if text == "auto":
        return None
    return float_in(0, ">= 0 (m) or 'auto'")(text)


def run(args: argparse.Namespace) -> int:
    from uavtrack.identify import fit_target

    out = None if args.output is None else output_file(args.output)
    fit = fit_target(
        args.tracks,
        period=args.period,
        bootstrap=args.bootstrap,
        seed=args.seed,
        position_noise=args.position_noise,
    )
    print(fit.table())
    if out is not None:
        fit.write(out, args.parts)
        print(
            f"wrote {out} (include it in a config with target = {str(out.name)!r}, and solve "
            f"with [solver] period = {args.period:g})"
        )
    return 0
