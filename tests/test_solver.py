"""The stochastic solver (eqs 25–27) against an independent numpy implementation, and its
determinism across kernel paths, thread counts and seeds."""

from __future__ import annotations

import numpy as np
import pytest

import uavtrack
from uavtrack import _core
from uavtrack.solver import stochastic_solver

TINY = uavtrack.load_preset("quick-stochastic").with_overrides(
    {
        "grid": {
            "position": {"start": -120.0, "stop": 120.0, "step": 30.0},
            "heading": {"start": 0.0, "stop": 300.0, "step": 60.0},
            "speed": {"start": 0.0, "stop": 12.0, "step": 6.0},
        },
        "solver": {"samples": 20, "horizon": 3},
        "roll_response": {"library_size": 8},
    }
)


def numpy_cost(cfg: uavtrack.Config) -> np.ndarray:
    """Eqs (11)–(12) on every grid point (flat order, ζ1 fastest), written independently."""
    ax = [a.values() for a in cfg.axes()]
    _z5, z4, z3, z2, z1 = np.meshgrid(
        ax[4], np.radians(ax[3]), np.radians(ax[2]), ax[1], ax[0], indexing="ij"
    )
    h = cfg.uav.altitude
    dx, dy = -z1, -z2  # target minus UAV, in the target frame
    fwd = dx * np.cos(z3) + dy * np.sin(z3)
    right = dx * np.sin(z3) - dy * np.cos(z3)
    yb = np.cos(z4) * right + np.sin(z4) * h
    zb = -np.sin(z4) * right + np.cos(z4) * h
    az = np.arctan2(yb, fwd)
    az = np.where(az >= np.pi, az - 2 * np.pi, az)
    az = np.where(np.hypot(fwd, yb) <= 1e-12 * h, -np.pi / 2, az)  # straight down: "left"
    el = np.arctan2(zb, np.hypot(fwd, yb))
    c = cfg.cost
    g1 = (
        c.lambda1 * np.maximum.reduce([c.azimuth_lo - az, np.zeros_like(az), az - c.azimuth_hi])
    ) ** 2
    g2 = c.lambda2**2 * (el - c.elevation_ref) ** 2
    g3 = (c.lambda3 * np.hypot(z1, z2)) ** 2
    return (g1 + g2 + g3).ravel()


def numpy_solve(cfg: uavtrack.Config) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (27) by loops over slices, actions and samples, fed the solver's own samples."""
    solver = stochastic_solver(cfg)
    n1, n2, n3, n4, n5 = (a.count for a in cfg.axes())
    p, n_p, frac = n1 * n2, cfg.solver.samples, _core.WARP_FRAC_BITS
    j2, j1 = np.meshgrid(
        np.arange(n2, dtype=np.int64), np.arange(n1, dtype=np.int64), indexing="ij"
    )
    g = numpy_cost(cfg).astype(np.float32)
    v = g.copy()
    mu = np.zeros(g.size, dtype=np.uint8)
    for k in reversed(range(cfg.solver.horizon)):
        vs = v.reshape(-1, p)
        out = np.empty_like(v)
        for s in range(n3 * n4 * n5):
            i3, i4, i5 = s % n3, (s // n3) % n4, s // (n3 * n4)
            gs = g[s * p : (s + 1) * p].astype(np.float64)
            best = np.full(p, np.inf)
            c = cfg.uav.roll_commands
            # Ties: keep the current roll first, then increasing command (a strict < replaces).
            order = sorted(
                (j for j in range(n4) if abs(c[j] - c[i4]) <= cfg.uav.roll_step + 1e-9),
                key=lambda j: (j != i4, j),
            )
            for cmd in order:
                smp = solver.item_samples(k, i3, i4, i5, cmd)
                w = smp["warp"].astype(np.int64)
                total = np.zeros(p)
                for b0 in range(0, n_p, _core.SAMPLE_BLOCK):
                    acc = np.zeros(p, dtype=np.float32)
                    for i in range(b0, min(b0 + _core.SAMPLE_BLOCK, n_p)):
                        a11, a12, b1, a21, a22, b2 = w[i]
                        t1 = np.clip((a11 * j1 + a12 * j2 + b1) >> frac, 0, n1 - 1)
                        t2 = np.clip((a21 * j1 + a22 * j2 + b2) >> frac, 0, n2 - 1)
                        acc += vs[smp["next_slice"][i]][(t2 * n1 + t1).ravel()]
                    total += acc.astype(np.float64)
                q = gs + total * (1.0 / n_p)
                better = q < best
                best[better] = q[better]
                mu[s * p : (s + 1) * p][better] = cmd
            out[s * p : (s + 1) * p] = best.astype(np.float32)
        v = out
    return v, mu


@pytest.fixture(scope="module")
def tiny_policy() -> uavtrack.Policy:
    return uavtrack.solve(TINY, progress=False)


def test_matches_numpy_reference(tiny_policy: uavtrack.Policy) -> None:
    v_ref, mu_ref = numpy_solve(TINY)
    v = tiny_policy.values[0]
    assert np.max(np.abs(v - v_ref) / np.abs(v_ref)) < 1e-5
    assert np.array_equal(tiny_policy.mu[0], mu_ref)


def test_solver_costs_are_eq_11() -> None:
    g = stochastic_solver(TINY).costs(None)
    assert np.allclose(g, numpy_cost(TINY), rtol=1e-6)


def test_samples_are_the_rigid_motion_of_their_transitions() -> None:
    """The fixed-point warps and next slices follow from the raw samples (eq. 9 geometry)."""
    solver = stochastic_solver(TINY)
    ax = TINY.axes_si()
    (x0, h, n1, _), (_, _, n2, _), (_, dpsi_ax, n3, _) = ax[0], ax[1], ax[2]
    for i3, i4, i5, cmd in [(0, 2, 1, 1), (3, 0, 2, 0), (5, 4, 0, 3)]:
        smp = solver.item_samples(1, i3, i4, i5, cmd)
        z3 = i3 * dpsi_ax
        th = smp["target_dpsi"]
        c1 = np.cos(z3) * smp["uav_dx"] - np.sin(z3) * smp["uav_dy"] - smp["target_dx"]
        c2 = np.sin(z3) * smp["uav_dx"] + np.cos(z3) * smp["uav_dy"] - smp["target_dy"]
        for j1, j2 in [(0, 0), (4, 7), (8, 8), (2, 5)]:
            x, y = x0 + h * j1, x0 + h * j2
            xn = np.cos(th) * (x + c1) + np.sin(th) * (y + c2)
            yn = -np.sin(th) * (x + c1) + np.cos(th) * (y + c2)
            w = smp["warp"].astype(np.int64)
            u1 = (w[:, 0] * j1 + w[:, 1] * j2 + w[:, 2]) / 2.0**_core.WARP_FRAC_BITS - 0.5
            u2 = (w[:, 3] * j1 + w[:, 4] * j2 + w[:, 5]) / 2.0**_core.WARP_FRAC_BITS - 0.5
            assert np.allclose(u1, (xn - x0) / h, atol=0.02)
            assert np.allclose(u2, (yn - x0) / h, atol=0.02)
        n4 = len(TINY.uav.roll_commands)
        nxt = smp["next_slice"]
        heading = np.round((z3 + smp["uav_dpsi"] - th) / dpsi_ax).astype(int) % n3
        roll = np.clip(np.floor((smp["uav_roll_end"] - ax[3][0]) / ax[3][1] + 0.5), 0, n4 - 1)
        speed = np.clip(np.floor(smp["target_v_next"] / ax[4][1] + 0.5), 0, ax[4][2] - 1)
        assert np.array_equal(nxt, (speed * n4 + roll) * n3 + heading)
        assert np.all(np.diff(nxt.astype(np.int64)) >= 0)  # ordered by next slice
        assert n1 == n2 == 9


@pytest.mark.parametrize("simd", [p for p in _core.simd_paths() if p != "scalar"])
def test_simd_paths_equal_scalar(simd: str, tiny_policy: uavtrack.Policy) -> None:
    p = uavtrack.solve(TINY, progress=False, simd="scalar")
    q = uavtrack.solve(TINY, progress=False, simd=simd)
    assert np.array_equal(p.values, q.values) and np.array_equal(p.mu, q.mu)
    assert np.array_equal(tiny_policy.values, q.values)


def test_thread_count_does_not_change_results() -> None:
    cfg = uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"horizon": 4}})
    a = uavtrack.solve(cfg, progress=False, threads=1)
    b = uavtrack.solve(cfg, progress=False, threads=2)
    assert np.array_equal(a.values, b.values) and np.array_equal(a.mu, b.mu)


def test_more_samples_make_seeds_agree() -> None:
    base = uavtrack.load_preset("quick-stochastic").with_overrides(
        {
            "grid": {"position": {"start": -240.0, "stop": 240.0, "step": 30.0}},
            "solver": {"horizon": 6},
        }
    )
    agree = []
    for n_p in (4, 32, 256):
        cfg = base.with_overrides({"solver": {"samples": n_p}})
        a = uavtrack.solve(cfg, seed=1, progress=False)
        b = uavtrack.solve(cfg, seed=2, progress=False)
        agree.append(float(np.mean(a.mu[0] == b.mu[0])))
    assert agree[0] < agree[1] < agree[2], agree
    assert agree[2] > 0.85, agree


def test_all_stages_and_value_recursion() -> None:
    p = uavtrack.solve(TINY, progress=False, all_stages=True)
    assert p.stages == (0, 1, 2)
    g = stochastic_solver(TINY).costs(None)
    # V_{K−1} = g + E[g] ≥ g, and the cost-to-go grows with the remaining horizon (on average:
    # each stage draws its own samples, so pointwise monotonicity holds only up to noise).
    assert np.all(p.values[2] >= g - 1e-4)
    assert p.values[0].mean() > p.values[1].mean() > p.values[2].mean() > g.mean()
    assert np.array_equal(p.values[0], uavtrack.solve(TINY, progress=False).values[0])


def test_unknown_simd_path_is_refused() -> None:
    with pytest.raises(ValueError, match="simd"):
        uavtrack.solve(TINY, progress=False, simd="neon")
    if "avx512" not in _core.simd_paths():
        with pytest.raises(ValueError, match="this CPU supports"):
            uavtrack.solve(TINY, progress=False, simd="avx512")


def test_simd_environment_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("UAVTRACK_SIMD", "scalar")
    p = uavtrack.solve(TINY, progress=False)
    assert p.report is not None and p.report.simd == "scalar"
