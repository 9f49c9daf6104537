"""The stochastic solve's sampling schemes (``[solver] sampling``): unbiased against a closed
form, identical across thread counts and SIMD paths, bad names refused, old digests kept."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

import uavtrack
from quick import QUICK
from uavtrack import _core, model
from uavtrack.config import SAMPLINGS, ConfigError
from uavtrack.solver import stochastic_solver

VARIANCE_REDUCED = tuple(s for s in SAMPLINGS if s != "mc")


def test_schemes_are_the_solvers() -> None:
    assert SAMPLINGS == _core.SAMPLINGS == ("mc", "lhs", "sobol", "lattice")
    assert QUICK.solver.sampling == "mc"


def _speed_slice_mean(cfg: uavtrack.Config, seed: int, i5: int) -> float:
    """One stage with V_{k+1}(ζ) = ζ5 (m/s): V_k − g at any state of speed index ``i5`` is the
    sampled mean of q(v'), whatever the UAV does."""
    solver = stochastic_solver(cfg, seed)
    counts = [ax.count for ax in cfg.axes()]
    speeds = np.asarray(cfg.axes()[4].values(), dtype=np.float32)
    v_next = np.broadcast_to(speeds[:, None, None, None, None], counts[::-1]).ravel().copy()
    g = solver.costs(None)
    out = solver.stage(0, g, v_next)
    flat = np.flatnonzero(
        np.broadcast_to(
            (np.arange(counts[4]) == i5)[:, None, None, None, None], counts[::-1]
        ).ravel()
    )
    est = out.values[flat].astype(np.float64) - g[flat]
    # Every state of the slice sees the same samples of v' (the UAV does not change v').
    assert np.ptp(est) < 1e-4
    return float(est.mean())


def _closed_form(cfg: uavtrack.Config, i5: int) -> float:
    """E[q(v')] for v' = clamp(v + aT, 0, v̄), a ~ N(0, σ_a²), q the nearest speed of the grid."""
    w = np.asarray(cfg.axes()[4].values())
    v, sd = w[i5], cfg.target.accel_std * cfg.solver.period
    edges = np.concatenate([[-np.inf], (w[:-1] + w[1:]) / 2, [np.inf]])
    p = np.diff(norm.cdf((edges - v) / sd))
    return float(p @ w)


@pytest.mark.parametrize("sampling", SAMPLINGS)
def test_estimates_are_unbiased_within_their_error(sampling: str) -> None:
    cfg = QUICK.with_overrides({"solver": {"sampling": sampling, "samples": 24}})
    i5, reps = 2, 40
    est = np.array([_speed_slice_mean(cfg, seed, i5) for seed in range(1, reps + 1)])
    want = _closed_form(cfg, i5)
    se = est.std(ddof=1) / math.sqrt(reps)
    assert abs(est.mean() - want) <= 4.0 * se + 1e-5, (est.mean(), want, se)
    if sampling != "mc":
        mc = QUICK.with_overrides({"solver": {"samples": 24}})
        mc_sd = np.std([_speed_slice_mean(mc, s, i5) for s in range(1, reps + 1)], ddof=1)
        # Stratified points integrate this one-dimensional quantity far better (measured:
        # 0.38 of MC's spread for lhs, 0.50 for sobol, 0 for the symmetric baker lattice).
        assert est.std(ddof=1) < 0.6 * mc_sd, (sampling, est.std(ddof=1), mc_sd)


@pytest.mark.parametrize("sampling", VARIANCE_REDUCED)
def test_same_policy_for_any_thread_count_and_simd_path(sampling: str) -> None:
    cfg = QUICK.with_overrides({"solver": {"sampling": sampling}})
    a = uavtrack.solve(cfg, threads=1, simd="scalar")
    b = uavtrack.solve(cfg, threads=2)
    assert np.array_equal(a.values, b.values) and np.array_equal(a.mu, b.mu)
    # A scheme is its own set of samples: a different policy from plain MC's.
    mc = uavtrack.solve(QUICK, threads=2)
    assert not np.array_equal(a.values, mc.values)


def test_unknown_sampling_is_refused_with_the_accepted_values() -> None:
    with pytest.raises(ConfigError) as e:
        QUICK.with_overrides({"solver": {"sampling": "qmc"}})
    assert "solver.sampling" in str(e.value) and "'mc', 'lhs', 'sobol', 'lattice'" in str(e.value)
    game = uavtrack.load_preset("quick-game")
    with pytest.raises(ConfigError, match=r"solver.sampling = 'lhs'.*game"):
        game.with_overrides({"solver": {"sampling": "lhs"}})
    args = dict(
        cost=model.cost_params(QUICK),
        library=model.roll_library(QUICK),
        uav={"airspeed_mean": 18.0, "airspeed_std": 0.8, "gravity": 9.81},
        target=model.target_params(QUICK),
        roll_step=QUICK.uav.roll_step,
        period=QUICK.solver.period,
        samples=10,
        seed=1,
    )
    with pytest.raises(ValueError, match=r'sampling = "qmc".*mc, lhs, sobol, lattice'):
        _core.StochasticSolver(QUICK.axes_si(), sampling="qmc", **args)


def test_files_without_sampling_keep_loading_and_keep_their_digest() -> None:
    # The digest of a config at the default sampling is the one it had before the field existed.
    assert (
        uavtrack.load_preset("quick-stochastic").digest()
        == "e034d9050ba82be8ebf3b25eb3a5128c04c8003c057f2a4af4fe81fd0960300b"
    )
    d = QUICK.to_dict()
    del d["solver"]["sampling"]
    assert uavtrack.Config.from_dict(d) == QUICK
    lhs = QUICK.with_overrides({"solver": {"sampling": "lhs"}})
    assert lhs.digest() != QUICK.digest()
    assert 'sampling = "lhs"' in lhs.to_toml()


@pytest.mark.parametrize("sampling", VARIANCE_REDUCED)
def test_policies_pass_verify_with_fresh_plain_mc_samples(sampling: str) -> None:
    from uavtrack.verify import verify

    policy = uavtrack.solve(QUICK.with_overrides({"solver": {"sampling": sampling}}))
    report = verify(policy, states=300)
    assert report.passed, report
