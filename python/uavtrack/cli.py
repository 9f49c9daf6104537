"""Command-line interface: ``uavtrack info``, ``run``, ``solve`` and ``verify``.

Each subcommand is a :class:`Command` in :data:`COMMANDS` (help text, an argument builder and a
handler returning the exit status); add a subcommand by adding an entry. Configuration errors
are printed as ``uavtrack: error: ...`` and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from uavtrack.config import DEFAULT_PRESET, PRESETS, Config, ConfigError, resolve

__all__ = ["COMMANDS", "Command", "build_parser", "main", "print_config"]

PROG = "uavtrack"
DEFAULT_SAMPLES = 2000
"""Default number of model samples per summary row of ``uavtrack run``."""


@dataclass(frozen=True)
class Command:
    """One subcommand: its help line, argument builder and handler (returns the exit status)."""

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


# ------------------------------------------------------------------------------------------------
# Shared pieces


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the mutually exclusive ``--preset NAME`` / ``--config FILE`` options."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--preset", metavar="NAME",
        help=f"a bundled preset: {', '.join(PRESETS)} (default: {DEFAULT_PRESET})",
    )
    group.add_argument(
        "--config", metavar="FILE",
        help='a TOML config file (complete, or `preset = "NAME"` plus overrides)',
    )


def load_from_args(args: argparse.Namespace) -> Config:
    """The Config named by ``--preset`` / ``--config`` (the default preset if neither)."""
    try:
        return resolve(preset=args.preset, config=args.config)
    except OSError as exc:
        raise ConfigError(f"{args.config}: {exc}") from exc


def _fmt(x: float) -> str:
    return f"{x:.10g}"


_AXIS_LABELS = (
    ("ζ1", "position ahead", "X"),
    ("ζ2", "position left", "X"),
    ("ζ3", "heading", "Ψ"),
    ("ζ4", "roll", "C"),
    ("ζ5", "target speed", "W"),
)


def axes_table(config: Config) -> str:
    """A text table of the five grid axes in ζ order (display units)."""
    header = ("ζ", "name", "set", "count", "first", "last", "step", "unit", "periodic")
    rows = [header]
    for (zeta, name, symbol), ax in zip(_AXIS_LABELS, config.axes(), strict=True):
        rows.append((zeta, name, symbol, str(ax.count), _fmt(ax.start), _fmt(ax.stop),
                     _fmt(ax.step), ax.unit, "yes" if ax.periodic else "no"))
    right = {3, 4, 5, 6}
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = []
    for r in rows:
        cells = [c.rjust(w) if i in right else c.ljust(w)
                 for i, (c, w) in enumerate(zip(r, widths, strict=True))]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines)


def print_config(config: Config, out: TextIO) -> None:
    """Print the resolved config as TOML, the grid axes, the state count and the digest."""
    out.write(f"# resolved config (source: {config.source})\n")
    out.write(config.to_toml())
    out.write("\n")
    out.write(axes_table(config) + "\n")
    out.write(f"states: {config.n_states:,}\n")
    out.write(f"digest: {config.digest()}\n")


def _int_in(lo: int, hi: int | None, what: str) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer {what}") from None
        if value < lo or (hi is not None and value >= hi):
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer {what}")
        return value

    return parse


# ------------------------------------------------------------------------------------------------
# Subcommands


def _info_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)


def _info(args: argparse.Namespace) -> int:
    print_config(load_from_args(args), sys.stdout)
    return 0


def _run_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument(
        "--samples", metavar="N", type=_int_in(1, None, ">= 1"), default=DEFAULT_SAMPLES,
        help=f"model samples drawn per summary row (default: {DEFAULT_SAMPLES})",
    )
    parser.add_argument(
        "--seed", metavar="S", type=_int_in(0, 2**64, "with 0 <= S < 2**64"), default=None,
        help="random seed (default: the config's seed)",
    )


def _run(args: argparse.Namespace) -> int:
    config = load_from_args(args)
    print_config(config, sys.stdout)
    sys.stdout.flush()
    from uavtrack.job import run_main_job

    seed = config.seed if args.seed is None else args.seed
    run_main_job(config, samples=args.samples, seed=seed, out=sys.stdout)
    return 0


def _solve_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument("-o", "--output", metavar="FILE", required=True,
                        help="where to write the policy (.npz, written atomically)")
    parser.add_argument(
        "--seed", metavar="S", type=_int_in(0, 2**64, "with 0 <= S < 2**64"), default=None,
        help="random seed of the sampling (default: the config's seed)",
    )
    parser.add_argument("--threads", metavar="N", type=_int_in(1, 4096, "with 1 <= N <= 4096"),
                        default=None, help="worker threads (default: all cores)")
    parser.add_argument("--simd", choices=["auto", "avx512", "avx2", "scalar"], default=None,
                        help="force the kernel path (default: $UAVTRACK_SIMD or auto)")
    parser.add_argument("--all-stages", action="store_true",
                        help="keep μ_k and V_k of every stage, not only stage 0")
    parser.add_argument("--no-progress", action="store_true", help="no progress display")


def _solve(args: argparse.Namespace) -> int:
    from uavtrack.solver import solve

    config = load_from_args(args)
    out = Path(args.output)
    if out.is_dir():
        raise ConfigError(f"--output {out}: is a directory; expected a file path")
    if not out.parent.exists():
        raise ConfigError(f"--output {out}: folder {out.parent} does not exist")
    print(f"solving {config.name} ({config.model} model, {config.n_states:,} states, "
          f"K = {config.solver.horizon}, N_p = {config.solver.samples}, "
          f"seed {config.seed if args.seed is None else args.seed})", flush=True)
    policy = solve(config, seed=args.seed, progress=not args.no_progress,
                   threads=args.threads, simd=args.simd, all_stages=args.all_stages)
    policy.save(out)
    r = policy.report
    assert r is not None
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    if policy.is_game:
        print(f"wall time {r.wall_seconds:.1f} s, peak RSS {r.peak_rss_mb:.0f} MB, "
              f"SIMD path {r.simd}; pure saddle point (eq. 21) at "
              f"{100 * policy.pure_share():.2f} % of states (stage 0)")
    else:
        print(f"wall time {r.wall_seconds:.1f} s, {r.lookups:.3e} state-samples, "
              f"{r.lookups_per_second:.3e} state-samples/s, peak RSS {r.peak_rss_mb:.0f} MB, "
              f"SIMD path {r.simd}")
    shares = ", ".join(f"{c}: {100 * f:.1f} %" for c, f in policy.command_shares().items())
    name = "γ_0 (pure) command shares" if policy.is_game else "μ_0 command shares"
    print(f"{name}: {shares}")
    return 0


def _verify_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("policy", metavar="POLICY", help="a policy file (.npz) to check")
    parser.add_argument("--bin", metavar="FILE", default=None,
                        help="also check this exported binary against the policy")
    parser.add_argument("--states", metavar="N", type=_int_in(1, None, ">= 1"), default=1000,
                        help="grid states to re-check (default: 1000)")
    parser.add_argument("--seed", metavar="S", type=_int_in(0, 2**63, "with 0 <= S < 2**63"),
                        default=20240607, help="seed of the check's own samples")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def _verify(args: argparse.Namespace) -> int:
    from uavtrack.policy import PolicyFileError
    from uavtrack.verify import verify

    try:
        report = verify(args.policy, bin=args.bin, states=args.states, seed=args.seed)
    except (PolicyFileError, OSError) as exc:
        print(f"{PROG}: error: unusable input: {exc}", file=sys.stderr)
        return 2
    print(report.to_json() if args.json else report.table())
    return 0 if report.passed else 1


COMMANDS: dict[str, Command] = {
    "info": Command(
        "print the resolved configuration, its grid and its digest", _info_arguments, _info
    ),
    "run": Command("run the main job on the resolved configuration", _run_arguments, _run),
    "solve": Command("solve the configuration's dynamic program and save the policy",
                     _solve_arguments, _solve),
    "verify": Command("check a solved policy (and its binary) independently of the solver",
                      _verify_arguments, _verify),
}
"""The subcommands, in the order ``--help`` lists them."""


# ------------------------------------------------------------------------------------------------
# Entry point


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one sub-parser per entry of :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Optimal roll-command policies for vision-based UAV target tracking "
        "(Quintero & Hespanha).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, cmd in COMMANDS.items():
        p = sub.add_parser(name, help=cmd.help, description=cmd.help)
        cmd.add_arguments(p)
        p.set_defaults(handler=cmd.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default: ``sys.argv[1:]``) and return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed usage and the error (or --help)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        return int(args.handler(args))
    except (ConfigError, ValueError, OSError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
