"""Angle wrapping."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["wrap_angle"]


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Angles ``a`` (rad) wrapped into [−π, π)."""
    return (np.asarray(a, dtype=np.float64) + math.pi) % (2 * math.pi) - math.pi
