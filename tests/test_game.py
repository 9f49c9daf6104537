"""The game policy γ* (eqs 15–23): the exact matrix-game solver against scipy's HiGHS, a
numpy/linprog reference of the value iteration on a tiny grid, and the saddle inequalities."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import uavtrack
from uavtrack import _core, model
from uavtrack.policy import MIXED

TINY = uavtrack.load_preset("quick-game").with_overrides(
    {
        "grid": {
            "position": {"start": -96.0, "stop": 96.0, "step": 48.0},
            "heading": {"start": 0.0, "stop": 300.0, "step": 60.0},
        },
        "solver": {"horizon": 2},
    }
)


def lp_value(g: np.ndarray) -> float:
    """Value of min_α max_β αᵀGβ by one HiGHS linear program."""
    m, n = g.shape
    r = linprog(
        np.r_[np.zeros(m), 1.0],
        A_ub=np.c_[g.T, -np.ones(n)],
        b_ub=np.zeros(n),
        A_eq=np.r_[np.ones(m), 0.0][None],
        b_eq=[1.0],
        bounds=[(0, None)] * m + [(None, None)],
        method="highs",
    )
    assert r.status == 0
    return float(r.x[-1])


def lp_game(g: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Value and optimal strategies of min_α max_β αᵀGβ by two HiGHS linear programs."""
    m, n = g.shape
    # Row player: min v  s.t.  Gᵀα − v ≤ 0, Σα = 1, α ≥ 0.
    r = linprog(
        np.r_[np.zeros(m), 1.0],
        A_ub=np.c_[g.T, -np.ones(n)],
        b_ub=np.zeros(n),
        A_eq=np.r_[np.ones(m), 0.0][None],
        b_eq=[1.0],
        bounds=[(0, None)] * m + [(None, None)],
        method="highs",
    )
    # Column player: max w  s.t.  Gβ − w ≥ 0, Σβ = 1, β ≥ 0.
    c = linprog(
        np.r_[np.zeros(n), -1.0],
        A_ub=np.c_[-g, np.ones(m)],
        b_ub=np.zeros(m),
        A_eq=np.r_[np.ones(n), 0.0][None],
        b_eq=[1.0],
        bounds=[(0, None)] * n + [(None, None)],
        method="highs",
    )
    assert r.status == 0 and c.status == 0
    return float(r.x[-1]), r.x[:m], c.x[:n]


def random_games(rng: np.random.Generator, b: int, m: int, n: int, kind: str) -> np.ndarray:
    if kind == "continuous":
        return rng.normal(50, 20, (b, m, n))
    if kind == "ties":  # few distinct payoffs: many ties, degenerate LPs
        return rng.integers(0, 4, (b, m, n)).astype(float)
    if kind == "dominated":  # a row dominated by another
        g = rng.normal(0, 1, (b, m, n))
        g[:, -1] = g[:, 0] + np.abs(rng.normal(0, 1, (b, n)))
        return g
    return np.full((b, m, n), 7.5)  # all equal


@pytest.mark.parametrize("shape", [(2, 2), (2, 9), (3, 3), (3, 9), (3, 6), (2, 4), (1, 9), (3, 1)])
@pytest.mark.parametrize("kind", ["continuous", "ties", "dominated", "equal"])
def test_matrix_games_match_highs(shape: tuple[int, int], kind: str) -> None:
    m, n = shape
    if kind == "dominated" and m < 2:
        pytest.skip("needs two rows")
    rng = np.random.default_rng(hash((shape, kind)) % 2**32)
    b = 150 if kind != "equal" else 3
    games = random_games(rng, b, m, n, kind)
    value, lower, row, col, pure = _core.matrix_games(games)
    for k in range(b):
        g = games[k]
        v, a_ref, b_ref = lp_game(g)
        assert value[k] == pytest.approx(v, abs=1e-9 * max(1.0, abs(v)))
        assert lower[k] == pytest.approx(v, abs=1e-9 * max(1.0, abs(v)))
        # Our strategies are optimal: each guarantees the value against every pure reply.
        assert np.all(row[k] >= 0) and row[k].sum() == pytest.approx(1.0, abs=1e-12)
        assert np.all(col[k] >= 0) and col[k].sum() == pytest.approx(1.0, abs=1e-12)
        assert np.max(row[k] @ g) <= v + 1e-9 * max(1.0, abs(v))
        assert np.min(g @ col[k]) >= v - 1e-9 * max(1.0, abs(v))
        if kind == "continuous":  # unique optimal strategies: they must coincide
            assert np.allclose(row[k], a_ref, atol=1e-9)
            assert np.allclose(col[k], b_ref, atol=1e-9)
        # Eq. (21): pure exactly when the pure upper and lower values meet.
        assert pure[k] == (g.max(axis=1).min() == g.min(axis=0).max())


def test_matrix_game_input_is_checked() -> None:
    with pytest.raises(ValueError, match=r"m <= 3"):
        _core.matrix_games(np.zeros((2, 4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        _core.matrix_games(np.full((1, 2, 2), np.nan))


def _round(x: float) -> int:
    """Round half away from zero (Rust's f64::round), unlike Python's round half to even."""
    return int(np.sign(x) * np.floor(abs(x) + 0.5))


def successors(cfg: uavtrack.Config) -> dict[tuple[int, int, int], tuple]:
    """For every slice: (UAV commands, target actions, next slices, fixed-point warps) per pair,
    from the model's zero-order-hold steps (Section 2.1) and the documented fixed-point map."""
    (x0, h, _, _), _, (_, dpsi, n3, _), (c0, dc, n4, _), (_, dv, n5, _) = cfg.axes_si()
    one = 2.0**_core.WARP_FRAC_BITS
    out = {}
    c = cfg.uav.roll_commands
    for i3 in range(n3):
        z3 = i3 * dpsi
        for i4 in range(n4):
            ua = [j for j in range(n4) if abs(c[j] - c[i4]) <= cfg.uav.roll_step + 1e-9]
            for i5 in range(n5):
                v = i5 * dv
                ta = model.target_actions(v, cfg)
                nxt, warps = [], []
                for j in ua:
                    u = model.uav_step([0, 0, 0, c[i4]], [c[j]], cfg)[0]
                    for w, a in ta:
                        t = model.target_step([0, 0, 0, v], [w], [a], cfg)[0]
                        c1 = np.cos(z3) * u[0] - np.sin(z3) * u[1] - t[0]
                        c2 = np.sin(z3) * u[0] + np.cos(z3) * u[1] - t[1]
                        st, ct = np.sin(t[2]), np.cos(t[2])
                        b1 = (ct * (x0 + c1) + st * (x0 + c2) - x0) / h
                        b2 = (-st * (x0 + c1) + ct * (x0 + c2) - x0) / h
                        warps.append(
                            [
                                _round(ct * one),
                                _round(st * one),
                                _round((b1 + 0.5) * one),
                                _round(-st * one),
                                _round(ct * one),
                                _round((b2 + 0.5) * one),
                            ]
                        )
                        k3 = int(np.floor((z3 + u[2] - t[2]) / dpsi + 0.5)) % n3
                        k4 = int(np.clip(np.floor((u[3] - c0) / dc + 0.5), 0, n4 - 1))
                        k5 = int(np.clip(np.floor(t[3] / dv + 0.5), 0, n5 - 1))
                        nxt.append((k5 * n4 + k4) * n3 + k3)
                out[(i3, i4, i5)] = (ua, ta, nxt, np.array(warps, dtype=np.int64))
    return out


def matrices(cfg, succ, v_next: np.ndarray, g: np.ndarray, s: int) -> np.ndarray:
    """G (eq. 20) for every state of slice s: (P, m, n)."""
    n1, n2, n3, n4, _ = (a.count for a in cfg.axes())
    p = n1 * n2
    ua, ta, nxt, w = succ[(s % n3, (s // n3) % n4, s // (n3 * n4))]
    j2, j1 = np.meshgrid(np.arange(n2), np.arange(n1), indexing="ij")
    frac = _core.WARP_FRAC_BITS
    vals = []
    for k in range(len(nxt)):
        t1 = np.clip((w[k, 0] * j1 + w[k, 1] * j2 + w[k, 2]) >> frac, 0, n1 - 1)
        t2 = np.clip((w[k, 3] * j1 + w[k, 4] * j2 + w[k, 5]) >> frac, 0, n2 - 1)
        vals.append(v_next.reshape(-1, p)[nxt[k]][(t2 * n1 + t1).ravel()])
    gg = g[s * p : (s + 1) * p].astype(np.float64)[:, None] + np.array(vals, dtype=np.float64).T
    return gg.reshape(p, len(ua), len(ta))


@pytest.fixture(scope="module")
def tiny_game() -> uavtrack.Policy:
    return uavtrack.solve(TINY, progress=False, all_stages=True)


def test_matches_numpy_linprog_reference(tiny_game: uavtrack.Policy) -> None:
    cfg = TINY
    succ = successors(cfg)
    g = uavtrack.solver.game_solver(cfg).costs(None)
    n1, n2, n3, n4, n5 = (a.count for a in cfg.axes())
    p = n1 * n2
    v = g.copy()
    for k in reversed(range(cfg.solver.horizon)):
        out = np.empty_like(v)
        stored = tiny_game.game[k]
        for s in range(n3 * n4 * n5):
            gm = matrices(cfg, succ, v, g, s)
            ua = succ[(s % n3, (s // n3) % n4, s // (n3 * n4))][0]
            upper = gm.max(axis=2).min(axis=1)
            lower = gm.min(axis=1).max(axis=1)
            pure = upper == lower  # eq. (21): pure saddle, strategies of eqs (22)–(23)
            f0 = s * p
            sl = slice(f0, f0 + p)
            assert np.array_equal(
                tiny_game.mu[k, sl][pure], np.asarray(ua)[np.argmin(gm.max(axis=2), axis=1)][pure]
            )
            assert np.array_equal(
                stored.target_pure[sl][pure], np.argmax(gm.min(axis=1), axis=1)[pure]
            )
            out[sl][pure] = upper[pure].astype(np.float32)
            for q in np.flatnonzero(~pure):  # mixed: HiGHS gives the value
                f = f0 + q
                G = gm[q]
                val = lp_value(G)
                assert tiny_game.mu[k, f] == MIXED
                row = np.searchsorted(stored.mixed_states, f)
                alpha = stored.uav_mixed[row][ua].astype(np.float64)
                beta = stored.target_mixed[row][: G.shape[1]].astype(np.float64)
                assert np.max(alpha @ G) <= val + 1e-5 * val  # γ guarantees the value
                assert np.min(G @ beta) >= val - 1e-5 * val  # κ guarantees it too
                out[f] = np.float32(val)
        assert np.allclose(tiny_game.values[k], out, rtol=1e-5, atol=0)
        v = tiny_game.values[k]  # continue from the solver's stage (exactness is per stage)


def test_no_pure_deviation_improves(tiny_game: uavtrack.Policy) -> None:
    """Saddle inequalities of Section 2.3 at sampled states of stage 0."""
    cfg = TINY
    succ = successors(cfg)
    g = uavtrack.solver.game_solver(cfg).costs(None)
    n1, n2 = cfg.axes()[0].count, cfg.axes()[1].count
    p = n1 * n2
    rng = np.random.default_rng(0)
    nc = len(cfg.uav.roll_commands)
    for s in rng.choice(len(g) // p, 25, replace=False):
        gm = matrices(cfg, succ, tiny_game.values[1], g, s)
        ua = succ[(s % 6, (s // 6) % nc, s // (6 * nc))][0]
        zeta = np.array(
            [
                [
                    cfg.axes_si()[d][0] + cfg.axes_si()[d][1] * idx
                    for d, idx in enumerate(_unflat(cfg, s * p + q))
                ]
                for q in range(p)
            ]
        )
        alpha = tiny_game.query(zeta)[:, ua]
        _, beta = tiny_game.target_strategy(zeta)
        for q in range(p):
            G = gm[q]
            b = beta[q, : G.shape[1]]
            val = alpha[q] @ G @ b
            assert val == pytest.approx(tiny_game.values[0, s * p + q], rel=1e-5)
            assert np.min(G @ b) >= val - 1e-5 * val  # UAV: no row does better against κ
            assert np.max(alpha[q] @ G) <= val + 1e-5 * val  # target: no column does better


def _unflat(cfg: uavtrack.Config, f: int) -> list[int]:
    out = []
    for a in cfg.axes():
        out.append(f % a.count)
        f //= a.count
    return out


def test_pure_share_and_policy_surface(tiny_game: uavtrack.Policy) -> None:
    share = tiny_game.pure_share()
    assert 0.5 < share <= 1.0
    d = tiny_game.query(np.zeros((3, 5)))
    assert d.shape == (3, 5) and np.allclose(d.sum(axis=1), 1.0)
    rng = np.random.default_rng(1)
    r = tiny_game.sample(np.zeros((100, 5)), rng)
    assert set(np.round(np.degrees(r))) <= {-15.0, 0.0, 15.0}
    acts, probs = tiny_game.target_strategy([[0.0, 0.0, 0.0, 0.0, 0.0], [0, 0, 0, 0, 6.0]])
    assert np.allclose(probs.sum(axis=1), 1.0)
    assert np.isnan(acts[0, 2:]).all() and not np.isnan(acts[1]).any()  # |D(0)| = 2, |D(6)| = 9


def test_game_policy_file_round_trip(tiny_game: uavtrack.Policy, tmp_path) -> None:
    path = tiny_game.save(tmp_path / "gamma.npz")
    back = uavtrack.load_policy(path)
    assert back.is_game and back.stages == tiny_game.stages
    for a, b in zip(back.game, tiny_game.game, strict=True):
        assert np.array_equal(a.mixed_states, b.mixed_states)
        assert np.array_equal(a.uav_mixed, b.uav_mixed)
        assert np.array_equal(a.target_pure, b.target_pure)
    z = np.zeros((4, 5))
    assert np.array_equal(back.query(z), tiny_game.query(z))


def test_game_threads_and_paths_agree() -> None:
    a = uavtrack.solve(TINY, progress=False, threads=1, simd="scalar")
    b = uavtrack.solve(TINY, progress=False, threads=2)
    assert np.array_equal(a.values, b.values) and np.array_equal(a.mu, b.mu)
    assert np.array_equal(a.game[0].uav_mixed, b.game[0].uav_mixed)
