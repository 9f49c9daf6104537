"""The stage-1 values the Bellman and saddle checks back up from: stored, or re-solved."""

from __future__ import annotations

import numpy as np

from uavtrack import model
from uavtrack.config import Config
from uavtrack.policy import Policy
from uavtrack.verify.grid import _point, _unflat


def _v1(policy: Policy, resolve_samples: int, seed: int) -> tuple[np.ndarray, str]:
    if 1 in policy.stages:
        return policy.values[policy.stages.index(1)], "stored V_1"
    if policy.config.solver.horizon < 2:
        return policy.values[0] * 0 + _costs(policy.config), "V_1 = V_K = g (K = 1)"
    from uavtrack.solver import solve

    cfg = policy.config.with_overrides({"solver": {"horizon": policy.config.solver.horizon - 1}})
    how = "an exact re-solve"
    if policy.game is None:
        cfg = cfg.with_overrides({"solver": {"samples": resolve_samples}})
        how = f"a re-solve with N_p = {resolve_samples}, seed {seed}"
    # Stages K−1 … 1 of the original are stages K−2 … 0 of the shortened horizon.
    return solve(cfg, seed=seed, progress=False).values[0], f"V_1 from {how}"


def _costs(cfg: Config) -> np.ndarray:
    idx = _unflat(cfg, np.arange(cfg.n_states))
    return model.cost(_point(cfg, idx)[:, :5], cfg).astype(np.float32)
