"""Drawing from discrete distributions by the inverse CDF."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["pick_from_cdf"]


def pick_from_cdf(probs: ArrayLike, u: ArrayLike) -> NDArray[np.int64]:
    """Row-wise inverse-CDF draws: for distributions ``probs`` (N, K) (not necessarily
    normalized) and uniforms ``u`` (N,) in [0, 1), the index k of each row with
    cdf[k−1] ≤ u·cdf[K−1] < cdf[k] (the last index where rounding would run past it)."""
    p = np.asarray(probs, dtype=np.float64)
    cdf = np.cumsum(p, axis=1)
    x = np.asarray(u, dtype=np.float64) * cdf[:, -1]
    return np.minimum((cdf <= x[:, None]).sum(axis=1), p.shape[1] - 1).astype(np.int64)
