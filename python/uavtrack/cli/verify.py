"""``uavtrack verify``: check a solved policy (and its binary) independently of the solver."""

from __future__ import annotations

import argparse
import sys

from uavtrack.cli._args import PROG, add_seed_argument, int_in

HELP = "check a solved policy (and its binary) independently of the solver"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "policy", metavar="POLICY", help="a policy file or a wind library (.npz) to check"
    )
    parser.add_argument(
        "--bin",
        metavar="FILE",
        default=None,
        help="also check this exported binary against the policy",
    )
    parser.add_argument(
        "--states",
        metavar="N",
        type=int_in(1, None, ">= 1"),
        default=1000,
        help="grid states to re-check (default: 1000)",
    )
    add_seed_argument(parser, 20240607, "seed of the check's own samples")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args: argparse.Namespace) -> int:
    from uavtrack.exceptions import PolicyFileError
    from uavtrack.verify import verify

    try:
        report = verify(args.policy, bin=args.bin, states=args.states, seed=args.seed)
    except (PolicyFileError, OSError) as exc:
        print(f"{PROG}: error: unusable input: {exc}", file=sys.stderr)
        return 2
    print(report.to_json() if args.json else report.table())
    return 0 if report.passed else 1
