"""μ*: eq. (27) recomputed at stratified states with fresh samples (checks ``bellman`` and
``value``), V_1 read at each sampled successor as the config's ``solver.successor`` says (the
nearest point q of eq. 19, or the bilinear interpolation of ``verify.grid._read``, written
independently of the solver's kernel)."""

from __future__ import annotations

import math

import numpy as np

from uavtrack import model
from uavtrack._utils.checks import SEED_BOUND
from uavtrack.policy import Policy
from uavtrack.verify.grid import _actions, _flat, _point, _read, _stratified_states, _successors
from uavtrack.verify.report import Check
from uavtrack.verify.values import _v1


def _check_stochastic(
    policy: Policy, states: int, seed: int, z: float, resolve_samples: int
) -> list[Check]:
    cfg = policy.config
    rng = np.random.default_rng(seed)
    v1, source = _v1(policy, resolve_samples, (seed + 1) % SEED_BOUND)
    stored = source == "stored V_1"
    # A re-solved V_1 carries Monte Carlo error of its own that the standard errors below do not
    # include, so its shares are held to a looser bound.
    share_tol = 0.95 if stored else 0.90
    z_value = z + 1.0  # V_0 is a minimum of noisy estimates: heavier tails than one mean
    idx = _stratified_states(cfg, states, rng)
    zeta = _point(cfg, idx)
    g = model.cost(zeta[:, :5], cfg)
    lib = model.roll_library(cfg)
    n_p = cfg.solver.samples
    c_deg = np.degrees(cfg.uav.roll_commands)
    ok_action = np.zeros(states, dtype=bool)
    ok_value = np.zeros(states, dtype=bool)
    resid = np.zeros(states)
    ses = np.zeros(states)
    flat = _flat(cfg, idx)
    for s in range(states):
        i4, v = int(idx[s, 3]), float(zeta[s, 4])
        q_by, se_by = {}, {}
        for k, a in enumerate(_actions(cfg, i4)):
            key = int(rng.integers(0, 2**63))
            u = model.sample_uav(
                float(c_deg[i4]), float(c_deg[a]), cfg, n=n_p, seed=key, library=lib
            )
            t = model.sample_target(np.full(n_p, v), cfg, seed=key ^ (k + 1))
            vals = _read(cfg, v1, _successors(cfg, zeta[s], u, t))
            q_by[a] = g[s] + vals.mean()
            se_by[a] = vals.std(ddof=1) / math.sqrt(n_p) if n_p > 1 else 0.0
        best = min(q_by, key=q_by.get)
        a_star = int(policy.mu[0, flat[s]])
        gap = q_by[a_star] - q_by[best]
        # Both the solver's choice and this recomputation are N_p-sample averages: the gap is
        # judged against the standard error of a difference of two such estimates per action.
        ok_action[s] = gap <= z * math.sqrt(2.0) * math.hypot(se_by[a_star], se_by[best])
        v0 = float(policy.values[0, flat[s]])
        resid[s] = (v0 - q_by[best]) / q_by[best]
        ses[s] = se_by[best]
        ok_value[s] = abs(v0 - q_by[best]) <= z_value * math.sqrt(2) * se_by[best] + 1e-5 * abs(v0)
    share_a, share_v = float(ok_action.mean()), float(ok_value.mean())
    rel_se = float(np.median(ses / np.abs(policy.values[0, flat])))
    return [
        Check(
            "bellman",
            share_a >= share_tol,
            f"stored command optimal or within {z:g}·√2 MC standard errors at "
            f"{100 * share_a:.2f} % of {states} states ({source}; median MC standard error "
            f"{100 * rel_se:.3f} % of V)",
            f"≥ {100 * share_tol:.0f} % of states",
            {
                "share": share_a,
                "states": states,
                "median_relative_se": rel_se,
                "v1_source": source,
                "z": z,
            },
        ),
        Check(
            "value",
            share_v >= share_tol,
            f"V_0 residual: median {100 * float(np.median(np.abs(resid))):.3f} %, "
            f"99th percentile {100 * float(np.quantile(np.abs(resid), 0.99)):.3f} %; within "
            f"{z_value:g}·√2 standard errors at {100 * share_v:.2f} % of states",
            f"≥ {100 * share_tol:.0f} % of states",
            {
                "share": share_v,
                "median_relative_residual": float(np.median(np.abs(resid))),
                "p99_relative_residual": float(np.quantile(np.abs(resid), 0.99)),
            },
        ),
    ]
