"""Tests that pin the physics of the paper's models (each asserts a number)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from uavtrack import _core, load_preset, model

GAME = load_preset("paper-game")
STOCH = load_preset("paper-stochastic")
DEG = np.pi / 180


def test_paper_elevation_example() -> None:
    # Target directly left of the UAV, roll −30°, h = 170 m ⇒ elevation 45° at ρ = 45.55 m.
    rho = 170.0 / np.tan(np.radians(75.0))
    assert rho == pytest.approx(45.55, abs=5e-3)
    az, el, r = model.line_of_sight([0.0, -rho, 0.0, -30 * DEG, 0.0], 170.0)
    assert np.degrees(el[0]) == pytest.approx(45.0, abs=1e-10)
    assert np.degrees(az[0]) == pytest.approx(-90.0, abs=1e-10)
    assert r[0] == pytest.approx(rho)
    # The same geometry built from world states through eqs (9)–(10).
    uav = [[10.0, 20.0 - rho, 0.0, -30 * DEG]]  # heading +x, target 45.55 m to its left (+y)
    tgt = [[10.0, 20.0, 0.0, 5.0]]
    z = model.relative_state(uav, tgt)
    assert model.line_of_sight(z, 170.0)[1][0] == pytest.approx(np.pi / 4, abs=1e-12)


def test_azimuth_penalty_band_and_pan_limit() -> None:
    inside = np.radians(np.linspace(-90.0, -30.0, 61))
    assert np.all(model.azimuth_penalty(inside, GAME) == 0.0)
    assert model.azimuth_penalty([np.radians(-135.0)], GAME)[0] == pytest.approx(16.0, rel=1e-12)
    # (λ1 · 60°)² at ϑ = +30°, just past the band's upper end.
    assert model.azimuth_penalty([np.radians(30.0)], GAME)[0] == pytest.approx(
        (16 / np.pi * np.radians(60.0)) ** 2
    )


def test_parameter_dicts_are_checked_key_by_key() -> None:
    z = np.zeros((1, 5))
    good = model.cost_params(STOCH)
    assert _core.cost_terms(z, good).shape == (1, 4)
    missing = {k: v for k, v in good.items() if k != "lambda2"}
    with pytest.raises(ValueError, match=r"missing cost parameter 'lambda2'; expected: .*altitude"):
        _core.cost_terms(z, missing)
    with pytest.raises(ValueError, match=r"unknown cost parameter 'lamda2'; expected: .*lambda2"):
        _core.cost_terms(z, {**good, "lamda2": 1.0})
    with pytest.raises(ValueError, match=r"cost parameter 'altitude' = 'high': expected a real"):
        _core.cost_terms(z, {**good, "altitude": "high"})


def test_cost_terms_add_up() -> None:
    z = np.array([[30.0, -80.0, 0.3, -15 * DEG, 8.0], [-200.0, 50.0, 4.0, 30 * DEG, 0.0]])
    t = model.cost_terms(z, STOCH)
    assert np.allclose(t["g"], t["g1"] + t["g2"] + t["g3"])
    assert np.allclose(t["g3"], (0.015 * np.hypot(z[:, 0], z[:, 1])) ** 2)
    _, el, _ = model.line_of_sight(z, 170.0)
    assert np.allclose(t["g2"], (20 / np.pi) ** 2 * (el - np.pi / 4) ** 2)


def test_azimuth_wraps_to_minus_pi_pi() -> None:
    # A target exactly behind the UAV has azimuth −π (the interval is [−π, π)).
    az, _, _ = model.line_of_sight([[50.0, 0.0, 0.0, 0.0, 0.0]], 170.0)
    assert az[0] == -np.pi
    rng = np.random.default_rng(0)
    z = np.column_stack(
        [
            rng.uniform(-300, 300, 5000),
            rng.uniform(-300, 300, 5000),
            rng.uniform(-20, 20, 5000),
            rng.uniform(-0.6, 0.6, 5000),
            rng.uniform(0, 18, 5000),
        ]
    )
    az, _, _ = model.line_of_sight(z, 170.0)
    assert np.all((az >= -np.pi) & (az < np.pi))
    # A heading off by whole turns gives the same line of sight.
    z2 = z.copy()
    z2[:, 2] += 4 * np.pi
    assert np.allclose(model.line_of_sight(z2, 170.0)[0], az, atol=1e-9)


def test_target_straight_below_has_azimuth_left() -> None:
    # At the nadir the azimuth is undefined; the convention is −90° (no azimuth penalty).
    az, el, rho = model.line_of_sight(
        [[0.0, 0.0, 1.0, 0.0, 5.0], [-0.0, 0.0, 0.0, 0.0, 5.0]], 170.0
    )
    assert np.all(az == -np.pi / 2) and np.allclose(el, np.pi / 2) and np.all(rho == 0)
    assert np.all(model.cost_terms([[0.0, 0.0, 2.0, 0.0, 0.0]], GAME)["g1"] == 0.0)


def test_relative_heading_wraps_to_zero_two_pi() -> None:
    uav = np.array([[0.0, 0.0, -0.25, 0.0], [0.0, 0.0, 7.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    tgt = np.array([[0.0, 0.0, 0.25, 3.0], [0.0, 0.0, 0.0, 3.0], [0.0, 0.0, 1.0, 3.0]])
    z = model.relative_state(uav, tgt)
    assert z[:, 2] == pytest.approx([2 * np.pi - 0.5, 7.0 - 2 * np.pi, 0.0])
    # Eq. (9): the UAV 10 m ahead of a target heading +y has ζ1 = 10, ζ2 = 0.
    z = model.relative_state([0.0, 10.0, 0.0, 0.0], [0.0, 0.0, np.pi / 2, 3.0])
    assert z[0, :2] == pytest.approx([10.0, 0.0], abs=1e-12)


def test_heading_quantization_is_periodic() -> None:
    axes = STOCH.axes_si()
    z = np.array([[0.0, 0.0, np.radians(d), 0.0, 8.0] for d in (-7.0, 352.6, 367.0, 187.6)])
    idx, outside = _core.quantize(z, axes)
    assert list(idx[:, 2]) == [0, 0, 0, 13]
    assert not outside.any()
    far = np.array([[1e4, -1e4, 0.0, 0.0, 40.0]])
    idx, outside = _core.quantize(far, axes)
    assert list(idx[0]) == [126, 0, 0, 2, 17] and outside[0]


def test_negative_roll_turns_left() -> None:
    s = model.uav_step([0.0, 0.0, 0.0, 0.0], [-15 * DEG], GAME)[0]
    assert s[2] > 0.0 and s[1] > 0.0  # heading increases (counter-clockwise), moves to the left
    s = model.uav_step([0.0, 0.0, 0.0, 0.0], [15 * DEG], GAME)[0]
    assert s[2] < 0.0 and s[1] < 0.0


def test_uav_step_matches_adaptive_integration() -> None:
    u = GAME.uav
    rng = np.random.default_rng(3)
    for _ in range(6):
        x0 = [
            rng.uniform(-50, 50),
            rng.uniform(-50, 50),
            rng.uniform(0, 6.28),
            rng.choice(u.roll_commands),
        ]
        r = float(rng.choice(model.uav_actions(x0[3], GAME)))

        def rhs(_t: float, x: np.ndarray, r: float = r) -> list[float]:
            return [
                u.airspeed * np.cos(x[2]),
                u.airspeed * np.sin(x[2]),
                -(u.gravity / u.airspeed) * np.tan(x[3]),
                -u.roll_rate * (x[3] - r),
            ]

        ref = solve_ivp(rhs, (0.0, 2.0), x0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        got = model.uav_step(x0, [r], GAME)[0]
        assert np.allclose(got, ref, rtol=0, atol=1e-8)


def test_target_step_matches_adaptive_integration() -> None:
    for w, a, v0 in [(0.26, 1.0, 4.0), (-0.26, -1.0, 6.0), (0.0, 1.0, 0.0), (1.5, -2.0, 3.0)]:
        vmax = 14.0

        def rhs(
            _t: float, x: np.ndarray, w: float = w, a: float = a, vmax: float = vmax
        ) -> list[float]:
            sat = (x[3] <= 0 and a < 0) or (x[3] >= vmax and a > 0)
            return [x[3] * np.cos(x[2]), x[3] * np.sin(x[2]), w, 0.0 if sat else a]

        ref = solve_ivp(
            rhs,
            (0.0, 2.0),
            [1.0, 2.0, 0.3, v0],
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
            max_step=1e-3,
        ).y[:, -1]
        got = model.target_step([1.0, 2.0, 0.3, v0], [w], [a], GAME)[0]
        assert np.allclose(got, ref, atol=1e-6), (w, a, v0, got, ref)


def test_target_action_sets_eqs_5_to_7() -> None:
    t = GAME.target
    speeds = GAME.grid.speed.values()
    sizes = {}
    for v in speeds:
        d = model.target_actions(v, GAME)
        sizes[float(v)] = len(d)
        nxt = v + d[:, 1] * GAME.solver.period
        # W is invariant under D_a(v): every successor speed is again in W.
        assert np.all(np.min(np.abs(nxt[:, None] - speeds[None, :]), axis=1) < 1e-12)
        if v in (0.0, t.max_speed):
            assert np.all(d[:, 0] == 0.0)  # no turning when stopped or flat out
    assert sizes[0.0] == 2 and sizes[14.0] == 2
    assert all(n == 9 for v, n in sizes.items() if v not in (0.0, 14.0))
    assert sorted(set(sizes.values())) == [2, 9]


def test_uav_action_sets_eq_3() -> None:
    assert np.degrees(model.uav_actions(-30 * DEG, GAME)) == pytest.approx([-30, -15])
    assert np.degrees(model.uav_actions(0.0, GAME)) == pytest.approx([-15, 0, 15])
    assert np.degrees(model.uav_actions(30 * DEG, GAME)) == pytest.approx([15, 30])


def test_turn_rate_window_h() -> None:
    t = STOCH.target
    n1, n2 = t.window_nu1, t.window_nu2
    h = model.turn_rate_std([0.0, n1, 0.3, n2, 1.0, 1.5], STOCH)
    assert h == pytest.approx([0.0, 0.5, 0.5, 0.5, 0.1, 0.1], abs=1e-12)
    # Continuity at the breakpoints, and monotone pieces.
    eps = 1e-9
    for b in (n1, n2, 1.0):
        lo, hi = model.turn_rate_std([b - eps, b + eps], STOCH)
        assert abs(hi - lo) < 1e-6
    rise = model.turn_rate_std(np.linspace(0, n1, 100), STOCH)
    fall = model.turn_rate_std(np.linspace(n2, 1, 100), STOCH)
    assert np.all(np.diff(rise) >= 0) and np.all(np.diff(fall) <= 0)
    # Midpoint of the rising taper is σ̄/2.
    assert model.turn_rate_std([n1 / 2], STOCH)[0] == pytest.approx(0.25)


@pytest.mark.parametrize("v", [2.0, 8.0, 16.0])
def test_target_samples_match_their_distributions(v: float) -> None:
    n = 200_000
    d = model.sample_target(np.full(n, v), STOCH, seed=11)
    sa = STOCH.target.accel_std
    sw = float(model.turn_rate_std([v / STOCH.target.max_speed], STOCH)[0])
    assert abs(d["accel"].mean()) < 5 * sa / np.sqrt(n)
    assert d["accel"].var() == pytest.approx(sa**2, rel=0.02)
    assert abs(d["turn_rate_raw"].mean()) < 5 * sw / np.sqrt(n)
    assert d["turn_rate_raw"].var() == pytest.approx(sw**2, rel=0.02)


def test_turn_rates_respect_minimum_turn_radius() -> None:
    n = 100_000
    for v in (0.0, 0.5, 3.0, 9.0):
        d = model.sample_target(np.full(n, v), STOCH, seed=5)
        bound = np.minimum(d["v_next"], v) / STOCH.target.min_turn_radius
        assert np.all(np.abs(d["turn_rate"]) <= bound + 1e-12)
        assert np.all((d["v_next"] >= 0) & (d["v_next"] <= STOCH.target.max_speed))
    # At 3 m/s the bound (≈ 0.43 rad/s) is below σ_ω, so saturation must actually happen.
    d = model.sample_target(np.full(n, 3.0), STOCH, seed=5)
    assert np.mean(d["turn_rate"] != d["turn_rate_raw"]) > 0.05


def test_target_sample_is_a_zoh_step() -> None:
    d = model.sample_target(np.full(50, 9.0), STOCH, seed=2)
    st = np.column_stack([np.zeros(50), np.zeros(50), np.zeros(50), np.full(50, 9.0)])
    nxt = model.target_step(st, d["turn_rate"], d["accel"], STOCH)
    assert np.allclose(nxt[:, 0], d["dx"]) and np.allclose(nxt[:, 1], d["dy"])
    assert np.allclose(nxt[:, 3], d["v_next"])


def test_zero_wind_is_identity() -> None:
    psi = np.linspace(-3, 3, 7)
    v = np.linspace(0, 14, 7)
    p, s = model.apparent_target(psi, v, (0.0, 0.0))
    assert np.array_equal(p, psi) and np.array_equal(s, v)
    # A 3 m/s wind blowing to +x against a target heading +x at 10 m/s: apparent 7 m/s.
    p, s = model.apparent_target([0.0], [10.0], (3.0, 0.0))
    assert p[0] == pytest.approx(0.0) and s[0] == pytest.approx(7.0)
    p, s = model.apparent_target([np.pi / 2], [4.0], (3.0, 0.0))
    assert s[0] == pytest.approx(5.0) and p[0] == pytest.approx(np.arctan2(4.0, -3.0))


def test_same_seed_same_samples_whatever_the_threads() -> None:
    v = np.linspace(0, 17, 20_000)
    a = model.sample_target(v, STOCH, seed=9, threads=1)
    b = model.sample_target(v, STOCH, seed=9, threads=2)
    c = model.sample_target(v, STOCH, seed=10, threads=2)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.array_equal(a["accel"], c["accel"])
    lib = model.roll_library(STOCH)
    u1 = model.sample_uav(0.0, -15.0, STOCH, n=5000, seed=4, library=lib, threads=1)
    u2 = model.sample_uav(0.0, -15.0, STOCH, n=5000, seed=4, library=lib, threads=2)
    assert all(np.array_equal(u1[k], u2[k]) for k in u1)
    lib2 = model.roll_library(STOCH)
    assert np.array_equal(lib.trajectories(2, 1), lib2.trajectories(2, 1))


def test_stochastic_uav_samples() -> None:
    n = 20_000
    d = model.sample_uav(0.0, -15.0, STOCH, n=n, seed=1)
    # Airspeed draws follow N(s̄, σ_s²) (Table 5).
    assert d["airspeed"].mean() == pytest.approx(18.0, abs=5 * 0.8 / np.sqrt(n))
    assert d["airspeed"].var() == pytest.approx(16 / 25, rel=0.05)
    # A left command turns the UAV left, and the roll ends near the command.
    assert np.all(d["dpsi"] > 0)
    assert np.degrees(d["roll_end"]).mean() == pytest.approx(-15.0, abs=2.0)
    # Straight and level: distance s·T.
    d0 = model.sample_uav(0.0, 0.0, STOCH, n=n, seed=1)
    assert d0["dx"].mean() == pytest.approx(36.0, rel=0.01)


def test_uav_sample_integration_matches_adaptive_solver() -> None:
    lib = model.roll_library(STOCH)
    traj = lib.trajectories(2, 1)[0]  # roll 0 → command −15°
    t = np.linspace(0.0, 2.0, traj.size)
    s, g = 17.3, STOCH.uav.gravity

    def rhs(tt: float, x: np.ndarray) -> list[float]:
        phi = np.interp(tt, t, traj)
        return [s * np.cos(x[2]), s * np.sin(x[2]), -(g / s) * np.tan(phi)]

    ref = solve_ivp(rhs, (0, 2.0), [0, 0, 0], rtol=1e-10, atol=1e-10, max_step=1e-3).y[:, -1]
    # Replay the same trajectory with a library of one entry via the CSV loader.
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "roll.csv"
        rows = ["trial,phi0_deg,r_deg,t_s,roll_deg"]
        for p0, r in [
            (a, b) for a in (-30, -15, 0, 15, 30) for b in (-30, -15, 0, 15, 30) if abs(a - b) <= 15
        ]:
            for k in range(t.size):
                rows.append(f"{p0}_{r},{p0},{r},{float(t[k])!r},{float(np.degrees(traj[k]))!r}")
        path.write_text("\n".join(rows) + "\n")
        cfg = STOCH.with_overrides(
            {
                "uav": {"airspeed_std": 0.0, "airspeed": s},
                "roll_response": {"source": "csv", "csv_path": str(path)},
            }
        )
        d = model.sample_uav(0.0, -15.0, cfg, n=3, seed=1)
    assert np.allclose(d["dx"], ref[0], atol=2e-3) and np.allclose(d["dy"], ref[1], atol=2e-3)
    assert np.allclose(d["dpsi"], ref[2], atol=1e-5)


def test_roll_csv_errors_name_the_problem(tmp_path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("trial,phi0_deg,r_deg,t_s\na,0,0,0\n")
    cfg = STOCH.with_overrides({"roll_response": {"source": "csv", "csv_path": str(bad)}})
    with pytest.raises(ValueError, match=r"bad\.csv.*roll_deg"):
        model.roll_library(cfg)
    bad.write_text("trial,phi0_deg,r_deg,t_s,roll_deg\na,0,0,0,0\na,0,0,2,0\n")
    with pytest.raises(ValueError, match="at least one trial"):
        model.roll_library(cfg)
    bad.write_text("trial,phi0_deg,r_deg,t_s,roll_deg\na,0,0,0,0\na,0,0,1,0\n")
    with pytest.raises(ValueError, match="whole hold period"):
        model.roll_library(cfg)


def test_bad_arrays_are_refused() -> None:
    with pytest.raises(ValueError, match=r"zeta: shape \(3, 4\)"):
        model.line_of_sight(np.zeros((3, 4)), 170.0)
    with pytest.raises(ValueError, match="NaN"):
        model.cost([[np.nan, 0, 0, 0, 0]], GAME)
    with pytest.raises(ValueError, match="commands"):
        model.uav_step(np.zeros((3, 4)), np.zeros(2), GAME)
    with pytest.raises(ValueError, match="roll_deg"):
        model.sample_uav(7.0, 0.0, STOCH, n=10)
    with pytest.raises(ValueError, match="command"):
        model.sample_uav(-30.0, 30.0, STOCH, n=10)


finite = st.floats(-1e3, 1e3, allow_nan=False)
angle = st.floats(-20.0, 20.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(finite, finite, angle, finite, finite, angle, angle, finite, finite)
def test_relative_state_is_invariant_under_rigid_motions(
    xa: float,
    ya: float,
    pa: float,
    xg: float,
    yg: float,
    pg: float,
    rot: float,
    tx: float,
    ty: float,
) -> None:
    """Eqs (9)–(10) describe the UAV in the target's frame: moving and turning the whole scene
    changes nothing (ζ3 up to whole turns)."""
    z = model.relative_state([xa, ya, pa, 0.1], [xg, yg, pg, 4.0])[0]
    c, s = np.cos(rot), np.sin(rot)

    def move(x: float, y: float) -> tuple[float, float]:
        return c * x - s * y + tx, s * x + c * y + ty

    z2 = model.relative_state([*move(xa, ya), pa + rot, 0.1], [*move(xg, yg), pg + rot, 4.0])[0]
    assert np.allclose(z[:2], z2[:2], atol=1e-6 * (1 + np.abs(z[:2]).max()))
    d3 = (z[2] - z2[2] + np.pi) % (2 * np.pi) - np.pi
    assert abs(d3) < 1e-9 and 0 <= z2[2] < 2 * np.pi
