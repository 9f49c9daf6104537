"""``uavtrack design``: search a space of settings (space.toml) over a base config for the best
flight-ready policy, on a local Ray or a cluster; writes DIR/design.csv, DIR/report.html and
DIR/best/, and resumes an interrupted design from DIR/units/."""

from __future__ import annotations

import argparse
import dataclasses

from uavtrack.cli._args import add_config_arguments, byte_size, int_in, load_from_args

HELP = (
    "search a space of settings for the best flight-ready policy against LGVF, on Ray "
    "(design.csv, report.html, best/)"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument(
        "--space",
        metavar="FILE",
        required=True,
        help="the space.toml naming the settings to search, the targets, the constraints "
        "and the screen (docs: Design search)",
    )
    parser.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        required=True,
        help="the design's folder (created; a design run again into it reuses its finished units)",
    )
    parser.add_argument(
        "--address",
        metavar="ADDR",
        default=None,
        help="join the Ray cluster at ADDR (HOST:PORT or ray://HOST:10001); Ray has no "
        "authentication by default: a cluster belongs on a private network (default: a "
        "local Ray on the loopback address)",
    )
    parser.add_argument(
        "--workers",
        metavar="N",
        type=int_in(1, 4097, "with 1 <= N <= 4096"),
        default=None,
        help="CPUs of the local Ray (default: every core; not with --address)",
    )
    parser.add_argument(
        "--flash-budget",
        metavar="SIZE",
        type=byte_size,
        default=None,
        help="the largest binary the winner may have, e.g. 256K (default: the space's "
        "[constraints] flash_budget, else 1M)",
    )
    parser.add_argument(
        "--node-memory",
        metavar="SIZE",
        type=byte_size,
        default=None,
        help="memory of one node, e.g. 8G: a candidate whose estimated peak solve memory "
        "exceeds it is not solved (default: the space's [constraints] node_memory, else "
        "the memory available here)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress display")


def run(args: argparse.Namespace) -> int:
    from uavtrack.design_search import design, load_space, require_ray

    if args.address is not None and args.workers is not None:
        raise ValueError("--workers: only for the local Ray (the cluster has its own CPUs)")
    try:
        require_ray()
    except ImportError as e:
        raise ValueError(str(e)) from None
    base = load_from_args(args)
    space = load_space(args.space, base)
    over = {}
    if args.flash_budget is not None:
        over["flash_budget"] = args.flash_budget
    if args.node_memory is not None:
        over["node_memory"] = args.node_memory
    if over:
        space = dataclasses.replace(
            space, constraints=dataclasses.replace(space.constraints, **over)
        )
    n = len(space.candidates())
    print(f"design: {n} candidate(s) over {base.name}, {space.screen.rungs} level(s)", flush=True)
    result = design(
        base,
        space,
        args.output,
        address=args.address,
        workers=args.workers,
        progress=not args.no_progress,
        argv=getattr(args, "argv", None),
    )
    print(
        f"units: {len(result.computed)} computed, {len(result.reused)} found on disk "
        f"({result.solves} solve(s) now)"
    )
    out = result.out
    if result.best is None:
        print(f"no candidate meets the constraints; see {out / 'design.csv'}")
        print(f"wrote {out / 'design.csv'} and {out / 'report.html'}")
        return 1
    b = result.best
    print(f"winner: {b.candidate.label} (mean avg g {b.objective:.3f}; unit {b.key})")
    print(f"wrote {out / 'design.csv'}, {out / 'report.html'} and {out / 'best'}/")
    return 0
