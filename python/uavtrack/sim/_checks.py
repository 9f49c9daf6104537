"""Argument checks of the simulator, in one place: positive numbers, pairs, whole multiples of
the sampling interval, generator lists and sampling grids. Each raises a ``ValueError`` naming
the argument, its value and what is accepted."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["check_grid", "pair", "positive", "rng_list", "whole_steps"]


def positive(name: str, v: Any, *, zero: bool = False) -> float:
    """``v`` as a float: a finite number > 0 (``zero``: >= 0), never a bool."""
    ok = isinstance(v, int | float | np.floating) and not isinstance(v, bool) and \
        math.isfinite(v) and (v >= 0 if zero else v > 0)
    if not ok:
        raise ValueError(f"{name} = {v!r}: expected a finite number {'>=' if zero else '>'} 0")
    return float(v)


def pair(name: str, v: Any) -> tuple[float, float]:
    """``v`` as two finite floats."""
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {v!r}: expected two finite numbers")
    return (float(a[0]), float(a[1]))


def whole_steps(period: float, log_dt: float, name: str) -> int:
    """``period`` (s) in sampling intervals ``log_dt``: a whole number >= 1."""
    k = round(period / log_dt)
    if k < 1 or abs(k * log_dt - period) > 1e-9 * max(1.0, period):
        raise ValueError(f"{name} = {period:g} s: expected a whole multiple of the sampling "
                         f"interval log_dt = {log_dt:g} s")
    return int(k)


def rng_list(rngs: Sequence[np.random.Generator]) -> list[np.random.Generator]:
    """``rngs`` as a non-empty list of numpy Generators."""
    out = list(rngs)
    if not out or not all(isinstance(r, np.random.Generator) for r in out):
        raise ValueError("rngs: expected a non-empty sequence of numpy Generators")
    return out


def check_grid(n: int, log_dt: float) -> None:
    """A sampling grid: ``n`` >= 2 samples ``log_dt`` > 0 seconds apart."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise ValueError(f"n = {n!r}: expected an integer number of samples >= 2")
    if not (isinstance(log_dt, int | float) and math.isfinite(log_dt) and log_dt > 0):
        raise ValueError(f"log_dt = {log_dt!r}: expected a positive number of seconds")
