"""Argument pieces the subcommands share: ``--preset``/``--config``, typed number options,
seeds (one bound everywhere: 0 <= S < 2**64), and printing a resolved config."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

from uavtrack._utils.checks import SEED_BOUND
from uavtrack._utils.format import fmt_g, text_table
from uavtrack.config import DEFAULT_PRESET, PRESETS, Config, ConfigError, resolve

PROG = "uavtrack"


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the mutually exclusive ``--preset NAME`` / ``--config FILE`` options."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--preset",
        metavar="NAME",
        help=f"a bundled preset: {', '.join(PRESETS)} (default: {DEFAULT_PRESET})",
    )
    group.add_argument(
        "--config",
        metavar="FILE",
        help='a TOML config file (complete, or `preset = "NAME"` plus overrides)',
    )


def load_from_args(args: argparse.Namespace) -> Config:
    """The Config named by ``--preset`` / ``--config`` (the default preset if neither)."""
    try:
        return resolve(preset=args.preset, config=args.config)
    except OSError as exc:
        raise ConfigError(f"{args.config}: {exc}") from exc


def int_in(lo: int, hi: int | None, what: str) -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi) (``hi`` None: no upper bound)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer {what}") from None
        if value < lo or (hi is not None and value >= hi):
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer {what}")
        return value

    return parse


def float_in(lo: float | None, what: str, strict: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number >= lo (> lo when ``strict``; ``lo`` None: any)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected a number {what}") from None
        if not math.isfinite(value) or (lo is not None and (value <= lo if strict else value < lo)):
            raise argparse.ArgumentTypeError(f"{text!r}: expected a number {what}")
        return value

    return parse


def float_list(text: str) -> list[float]:
    """An argparse type: comma-separated finite numbers."""
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected comma-separated numbers, e.g. 0,3,4.5"
        ) from None
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated finite numbers")
    return values


def add_seed_argument(parser: argparse.ArgumentParser, default: int | None, help: str) -> None:
    """``--seed S`` with the one seed range of the package, [0, 2**64)."""
    parser.add_argument(
        "--seed",
        metavar="S",
        type=int_in(0, SEED_BOUND, "with 0 <= S < 2**64"),
        default=default,
        help=help,
    )


def output_file(text: str) -> Path:
    """``--output``: a file path whose folder exists (ValueError naming the option otherwise),
    checked before any work is done."""
    out = Path(text)
    if out.is_dir():
        raise ValueError(f"--output {out}: is a directory; expected a file path")
    if not out.parent.exists():
        raise ValueError(f"--output {out}: folder {out.parent} does not exist")
    return out


_AXIS_LABELS = (
    ("ζ1", "position ahead", "X"),
    ("ζ2", "position left", "X"),
    ("ζ3", "heading", "Ψ"),
    ("ζ4", "roll", "C"),
    ("ζ5", "target speed", "W"),
    ("ζ6", "wind direction", "Θ"),
)
"""Rows of the axis table: the paper's five, and ζ6 where the planning model has a wind."""


def axes_table(config: Config) -> str:
    """A text table of the five grid axes in ζ order (display units)."""
    header = ("ζ", "name", "set", "count", "first", "last", "step", "unit", "periodic")
    rows = [
        (
            zeta,
            name,
            symbol,
            str(ax.count),
            fmt_g(ax.start),
            fmt_g(ax.stop),
            fmt_g(ax.step),
            ax.unit,
            "yes" if ax.periodic else "no",
        )
        for (zeta, name, symbol), ax in zip(_AXIS_LABELS, config.axes(), strict=False)
    ]
    return text_table(header, rows, left={0, 1, 2, 7, 8})


def byte_size(text: str) -> int:
    """An argparse type: a size such as 6G, 500M or a number of bytes."""
    from uavtrack._utils.memory import parse_bytes

    try:
        return parse_bytes(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def print_config(config: Config, out: TextIO) -> None:
    """Print the resolved config as TOML, the grid axes, the state count, the estimated peak
    memory of each way to solve it, and the digest."""
    from uavtrack.solver import estimate_memory, stored_stages

    out.write(f"# resolved config (source: {config.source})\n")
    out.write(config.to_toml())
    out.write("\n")
    if config.wind.is_library:
        # A wind library: one policy per speed; the largest member decides the peak memory
        # (members are solved one after the other), the sum the library file.
        members = [(w, config.with_wind_speed(w)) for w in config.wind.speeds]
        largest = max(members, key=lambda m: m[1].n_states)[1]
        out.write(axes_table(largest) + "\n")
        for w, m in members:
            out.write(f"member W = {w:g} m/s: {m.n_states:,} states\n")
        total = sum(m.n_states for _, m in members)
        out.write(f"states: {total:,} in {len(members)} members\n")
        for label, keep in (
            ("uavtrack solve", {}),
            ("solve --stage0-only", {"keep_v1": False}),
            ("solve --all-stages", {"all_stages": True}),
        ):
            est = estimate_memory(largest, **keep).summary()
            out.write(f"memory ({label}, the largest member): {est}\n")
        stages = stored_stages(config)
        held = total * 5 * stages  # μ (u8) and V (f32) of every stored stage of every member
        out.write(
            f"memory (the library once solved): its members' tables, {total:,} states × 5 "
            f"bytes × {stages} stored stage(s) = {held / 2**20:,.0f} MiB, held while the "
            "last member solves\n"
        )
        out.write(f"digest: {config.digest()}\n")
        return
    out.write(axes_table(config) + "\n")
    out.write(f"states: {config.n_states:,}\n")
    for label, keep in (
        ("uavtrack solve", {}),
        ("solve --stage0-only", {"keep_v1": False}),
        ("solve --all-stages", {"all_stages": True}),
    ):
        out.write(f"memory ({label}): {estimate_memory(config, **keep).summary()}\n")
    out.write(f"digest: {config.digest()}\n")
