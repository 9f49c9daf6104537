"""Checks of plain arguments (seeds, counts) shared by the config, the solver and the CLI."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SEED_BOUND", "check_seed"]

SEED_BOUND = 2**64
"""Seeds are integers in [0, SEED_BOUND): the Rust core's u64 stream keys."""


def check_seed(seed: Any, name: str = "seed") -> int:
    """``seed`` as an int in [0, 2**64), or a ValueError naming ``name``, the value and the
    range."""
    if (
        isinstance(seed, bool)
        or not isinstance(seed, int | np.integer)
        or not 0 <= seed < SEED_BOUND
    ):
        raise ValueError(f"{name} = {seed!r}: expected an integer in [0, 2**64)")
    return int(seed)
