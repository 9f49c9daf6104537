"""``uavtrack run``, the main job (:func:`uavtrack.job.run_job`): what a user runs first on a
preset. This module parses the arguments, prints the resolved config and runs the job."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from uavtrack import job
from uavtrack.cli._args import (
    PROG,
    add_config_arguments,
    add_seed_argument,
    int_in,
    load_from_args,
    print_config,
)

HELP = "run the main job on the resolved configuration"


class _DeprecatedAlias(argparse.Action):
    """A hidden old name of an option: stores its value and warns on stderr."""

    def __init__(
        self, option_strings: Sequence[str], dest: str, *, new: str, **kwargs: Any
    ) -> None:
        self.new = new
        super().__init__(option_strings, dest, help=argparse.SUPPRESS, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        print(f"{PROG}: warning: {option_string} is deprecated; use {self.new}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    draws = int_in(1, None, ">= 1")
    parser.add_argument(
        "--model-draws",
        metavar="N",
        type=draws,
        default=job.DEFAULT_MODEL_DRAWS,
        help="draws of the stochastic target and UAV models per summary row (not the "
        f"solver's N_p, [solver] samples; default: {job.DEFAULT_MODEL_DRAWS})",
    )
    parser.add_argument(
        "--samples",
        dest="model_draws",
        type=draws,
        action=_DeprecatedAlias,
        new="--model-draws",
        default=argparse.SUPPRESS,
    )
    add_seed_argument(parser, None, "random seed (default: the config's seed)")
    parser.add_argument(
        "--out",
        metavar="DIR",
        default="out",
        help="folder for the policy, its binary, a run and figures (default: out)",
    )
    parser.add_argument(
        "--no-files", action="store_true", help="only print: no solve outputs, no closed-loop check"
    )


def run(args: argparse.Namespace) -> int:
    config = load_from_args(args)
    print_config(config, sys.stdout)
    sys.stdout.flush()
    job.run_job(
        config,
        model_draws=args.model_draws,
        seed=args.seed,
        stream=sys.stdout,
        folder=None if args.no_files else args.out,
    )
    return 0
