"""``uavtrack solve``: solve the configuration's dynamic program and save the policy."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from uavtrack import _core
from uavtrack.cli._args import (
    add_config_arguments,
    add_seed_argument,
    byte_size,
    int_in,
    load_from_args,
    output_file,
)

if TYPE_CHECKING:
    from uavtrack.config import Config
    from uavtrack.policy import Policy

HELP = "solve the configuration's dynamic program and save the policy"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        required=True,
        help="where to write the policy (.npz, written atomically)",
    )
    add_seed_argument(parser, None, "random seed of the sampling (default: the config's seed)")
    parser.add_argument(
        "--threads",
        metavar="N",
        type=int_in(1, 4097, "with 1 <= N <= 4096"),
        default=None,
        help="worker threads (default: all cores)",
    )
    parser.add_argument(
        "--simd",
        choices=list(_core.SIMD_PATHS),
        default=None,
        help="force the kernel path (default: $UAVTRACK_SIMD or auto)",
    )
    parser.add_argument(
        "--all-stages",
        action="store_true",
        help="keep μ_k and V_k of every stage, not only stages 0 and 1",
    )
    parser.add_argument(
        "--stage0-only",
        action="store_true",
        help="keep only stage 0 (smaller file; verify then re-solves V_1)",
    )
    parser.add_argument(
        "--max-memory",
        metavar="SIZE",
        type=byte_size,
        default=None,
        help="refuse a solve whose estimated peak memory exceeds SIZE (e.g. 6G, 500M; "
        "default: the memory available)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress display")


def run(args: argparse.Namespace) -> int:
    from uavtrack.solver import check_memory, solve

    config = load_from_args(args)
    out = output_file(args.output)
    keep = {"all_stages": args.all_stages, "keep_v1": not args.stage0_only}
    if config.wind.is_library:
        return _run_library(args, config, out)
    est = check_memory(config, max_memory=args.max_memory, **keep)
    print(
        f"solving {config.name} ({config.model} model, {config.n_states:,} states, "
        f"K = {config.solver.horizon}, N_p = {config.solver.samples}, "
        f"seed {config.seed if args.seed is None else args.seed}); memory {est.summary()}",
        flush=True,
    )
    policy = solve(
        config,
        seed=args.seed,
        progress=not args.no_progress,
        threads=args.threads,
        simd=args.simd,
        max_memory=args.max_memory,
        **keep,
    )
    policy.save(out)
    r = policy.report
    assert r is not None
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    if policy.is_game:
        print(
            f"wall time {r.wall_seconds:.1f} s, peak RSS {r.peak_rss_mb:.0f} MB, "
            f"SIMD path {r.simd}; pure saddle point (eq. 21) at "
            f"{100 * policy.pure_share():.2f} % of states (stage 0)"
        )
    else:
        print(
            f"wall time {r.wall_seconds:.1f} s, {r.lookups:.3e} state-samples, "
            f"{r.lookups_per_second:.3e} state-samples/s, peak RSS {r.peak_rss_mb:.0f} MB, "
            f"SIMD path {r.simd}"
        )
    shares = ", ".join(f"{c}: {100 * f:.1f} %" for c, f in policy.command_shares().items())
    name = "γ_0 (pure) command shares" if policy.is_game else "μ_0 command shares"
    print(f"{name}: {shares}")
    return 0


def _run_library(args: argparse.Namespace, config: Config, out: Path) -> int:
    """A wind library (``[wind] speeds``): one policy per speed, written as one library file."""
    from uavtrack.solver import check_memory, solve_library

    if args.all_stages:
        raise SystemExit("uavtrack solve: --all-stages is not available for a wind library")
    speeds = list(config.wind.speeds)
    biggest = config.with_wind_speed(speeds[-1])
    est = check_memory(biggest, max_memory=args.max_memory, keep_v1=not args.stage0_only)
    print(
        f"solving the wind library {config.name}: W = {', '.join(f'{w:g}' for w in speeds)} "
        f"m/s, up to {biggest.n_states:,} states per member ({biggest.wind.directions} wind "
        f"directions); memory per member {est.summary()}",
        flush=True,
    )

    def done(w: float, p: Policy) -> None:
        r = p.report
        assert r is not None
        print(
            f"  W = {w:g} m/s: {p.config.n_states:,} states, wall time {r.wall_seconds:.1f} s, "
            f"{r.lookups_per_second:.3e} state-samples/s",
            flush=True,
        )

    lib = solve_library(
        config,
        seed=args.seed,
        progress=not args.no_progress,
        threads=args.threads,
        simd=args.simd,
        keep_v1=not args.stage0_only,
        max_memory=args.max_memory,
        on_member=done,
    )
    lib.save(out)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, {len(speeds)} policies)")
    return 0
