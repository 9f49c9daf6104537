"""``uavtrack export``: write a policy for the aircraft, compact binary or full-precision npz."""

from __future__ import annotations

import argparse

HELP = "write a policy for the aircraft: compact binary or full-precision npz"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "policy",
        metavar="POLICY",
        help="a policy file (.npz), or a wind library (.npz from `solve` with [wind] speeds)",
    )
    parser.add_argument(
        "--format",
        default="bin",
        metavar="FORMAT",
        help="bin (compact, embedded_export/FORMAT.md) or npz (full precision)",
    )
    parser.add_argument(
        "-o", "--output", metavar="FILE", required=True, help="where to write (atomically)"
    )
    parser.add_argument(
        "--all-stages", action="store_true", help="every stored stage, not only stage 0"
    )
    parser.add_argument(
        "--values", action="store_true", help="bin: also store V_k quantized to 16 bits"
    )


def run(args: argparse.Namespace) -> int:
    from uavtrack.exceptions import ConfigError
    from uavtrack.policy import (
        FORMATS,
        export_library,
        export_policy,
        is_library,
        load_library,
        load_policy,
    )

    if args.format not in FORMATS:
        raise ConfigError(f"--format {args.format!r}: expected one of {', '.join(FORMATS)}")
    if is_library(args.policy):
        library = load_library(args.policy)
        report = export_library(
            library, args.output, format=args.format, all_stages=args.all_stages, values=args.values
        )
        print(report.summary())
        return 0
    policy = load_policy(args.policy)
    report = export_policy(
        policy, args.output, format=args.format, all_stages=args.all_stages, values=args.values
    )
    print(report.summary())
    return 0
