"""``uavtrack info``: the resolved configuration, its grid and its digest."""

from __future__ import annotations

import argparse
import sys

from uavtrack.cli._args import add_config_arguments, load_from_args, print_config

HELP = "print the resolved configuration, its grid and its digest"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)


def run(args: argparse.Namespace) -> int:
    print_config(load_from_args(args), sys.stdout)
    return 0
