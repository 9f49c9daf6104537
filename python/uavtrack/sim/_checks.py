"""Argument specs shared by the simulator, the baselines and the evaluator, and the structural
checks no spec expresses.

The specs (:mod:`uavtrack._utils.fields`) say once what an argument that several functions take
must be: a count of runs, a flight time in minutes, a seed, a steady wind or a time span. Every
other argument's spec is declared at module level beside the function or dataclass that checks
it. What stays code relates values or checks structure: whole multiples of the sampling
interval (:func:`whole_steps`), lists of generators (:func:`rng_list`) and the sampling grid
(:func:`check_grid`). Each raises a ``ValueError`` naming the argument, its value and what is
accepted.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uavtrack._utils.checks import SEED_BOUND
from uavtrack._utils.fields import check_arg, integer, number, numbers

__all__ = ["MINUTES", "RUNS", "SECONDS", "SEED", "WIND", "check_grid", "rng_list", "whole_steps"]

RUNS = integer(ge=1)
"""A number of runs: ``an integer >= 1``."""
MINUTES = number(gt=0, unit="min")
"""A flight time after the warm-up: ``a finite number > 0 (min)``."""
SEED = integer(ge=0, lt=SEED_BOUND)
"""A seed: ``an integer in [0, 2**64)`` (as :func:`uavtrack._utils.checks.check_seed` says)."""
WIND = numbers(length=2, unit="m/s")
"""A wind vector (w1, w2): ``a list of 2 finite numbers (m/s)``."""
SECONDS = number(gt=0, unit="s")
"""A time span (a step ``dt`` or ``log_dt``, a period, a duration): ``a finite number > 0 (s)``."""

_SAMPLES = integer(ge=2, unit="samples")


def whole_steps(period: float, log_dt: float, name: str) -> int:
    """``period`` (s) in sampling intervals ``log_dt``: a whole number >= 1."""
    k = round(period / log_dt)
    if k < 1 or abs(k * log_dt - period) > 1e-9 * max(1.0, period):
        raise ValueError(
            f"{name} = {period:g} s: expected a whole multiple of the sampling "
            f"interval log_dt = {log_dt:g} s"
        )
    return int(k)


def rng_list(rngs: Sequence[np.random.Generator]) -> list[np.random.Generator]:
    """``rngs`` as a non-empty list of numpy Generators."""
    out = list(rngs)
    if not out or not all(isinstance(r, np.random.Generator) for r in out):
        raise ValueError("rngs: expected a non-empty sequence of numpy Generators")
    return out


def check_grid(n: int, log_dt: float) -> None:
    """A sampling grid: ``n`` >= 2 samples ``log_dt`` > 0 seconds apart."""
    check_arg("n", n, _SAMPLES)
    check_arg("log_dt", log_dt, SECONDS)
