"""The seeded random streams of a simulated run.

Run ``r`` of seed ``s`` draws from its own streams, one per name in :data:`STREAMS`, so a run
is the same whether simulated alone or in a batch, and the same (seed, run) gives every
controller the same target track, start and disturbances (common random numbers).
"""

from __future__ import annotations

import numpy as np

from uavtrack._utils.checks import check_seed

__all__ = ["STREAMS", "run_streams"]

STREAMS: tuple[str, ...] = ("target", "start", "truth", "observation", "controller", "wind")
"""The named random streams of a run (see :func:`run_streams`)."""


def run_streams(seed: int, run: int) -> dict[str, np.random.Generator]:
    """The random generators of run ``run`` of seed ``seed``, one per name in :data:`STREAMS`
    (``SeedSequence(seed, spawn_key=(run, k))``); both are integers in [0, 2**64)."""
    s, r = check_seed(seed, "seed"), check_seed(run, "run")
    return {
        name: np.random.default_rng(np.random.SeedSequence(s, spawn_key=(r, k)))
        for k, name in enumerate(STREAMS)
    }
