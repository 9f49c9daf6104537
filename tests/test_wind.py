"""Wind in the planning model (issue 27): the windless problem unchanged bit for bit, the wind
triangle against an independent integration, the still target's drift, the config's checks,
the policy's lookups in wind and ``verify`` with its own successor."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import uavtrack
from test_config_digest import PRESET_DIGESTS as PINNED_DIGESTS
from uavtrack import _core
from uavtrack.config import load_preset
from uavtrack.exceptions import ConfigError
from uavtrack.solver import stochastic_solver
from uavtrack.verify.grid import _successors

# Hashes of μ and V of a short quick solve and the config digests, computed on main before the
# wind existed (commit 79755d2): the windless problem must reproduce them exactly (the presets
# with a roll-library CSV are left out: their digest holds the CSV's absolute path).
WINDLESS_TABLES = {
    ("mc", "nearest"): "788852b758c37a35614e32203e6a3d77993bad2b699d2b47831b1940a3b646a0",
    ("lattice", "multilinear"): "124d2db11bcbe0403f1c18ce4f27ae423b1c62121556c1b11d8d0731a43af4b2",
}
# The windless presets' pinned digests (test_config_digest.py), less the wind presets and those
# with a roll CSV.
PRESET_DIGESTS = {
    name: digest
    for name, digest in PINNED_DIGESTS.items()
    if not load_preset(name).wind.is_library and load_preset(name).roll_response.source != "csv"
}

BASE = uavtrack.load_preset("quick-stochastic").with_overrides(
    {"solver": {"horizon": 3, "samples": 12}}
)
WINDY = BASE.with_overrides(
    {
        "grid": {"position": {"start": -200.0, "stop": 200.0, "step": 40.0}},
        "wind": {"speed": 6.0, "directions": 8},
    }
)


def _hash(p: uavtrack.Policy) -> str:
    return hashlib.sha256(p.mu.tobytes() + p.values.tobytes()).hexdigest()


@pytest.mark.parametrize(("sampling", "successor"), list(WINDLESS_TABLES))
def test_windless_tables_are_todays_bit_for_bit(sampling: str, successor: str) -> None:
    cfg = BASE.with_overrides({"solver": {"sampling": sampling, "successor": successor}})
    calm = cfg.with_overrides({"wind": {"speed": 0.0}})
    assert calm == cfg and calm.digest() == cfg.digest() and not calm.has_wind
    assert len(calm.axes()) == 5 and calm.n_states == cfg.n_states
    assert _hash(uavtrack.solve(calm, seed=3, threads=2)) == WINDLESS_TABLES[(sampling, successor)]


def test_preset_digests_are_unchanged() -> None:
    for name, digest in PRESET_DIGESTS.items():
        cfg = uavtrack.load_preset(name)
        assert "wind" not in cfg.to_dict()
        assert cfg.digest() == digest, name


def test_wind_config_round_trips_and_has_a_sixth_axis() -> None:
    assert WINDY.has_wind and len(WINDY.axes()) == 6
    z6 = WINDY.axes()[5]
    assert (z6.name, z6.count, z6.step, z6.periodic, z6.unit) == ("zeta6", 8, 45.0, True, "deg")
    assert (
        WINDY.n_states
        == BASE.with_overrides(
            {"grid": {"position": {"start": -200.0, "stop": 200.0, "step": 40.0}}}
        ).n_states
        * 8
    )
    again = uavtrack.Config.from_dict(WINDY.to_dict())
    assert again == WINDY and again.digest() == WINDY.digest() != BASE.digest()


@pytest.mark.parametrize(
    ("wind", "key", "words"),
    [
        ({"speed": -1.0}, "wind.speed", ">= 0"),
        ({"speed": 18.0}, "wind.speed", "< uav.airspeed = 18"),
        ({"speed": "6"}, "wind.speed", "number"),
        ({"speed": 4.0, "directions": 2}, "wind.directions", "[4, 360]"),
        ({"speed": 4.0, "directions": 6.5}, "wind.directions", "integer"),
        ({"speeds": [0.0, 4.0, 2.0]}, "wind.speeds", "strictly increasing"),
        ({"speeds": [0.0, 19.0]}, "wind.speeds", "< uav.airspeed"),
        ({"speeds": [0.0, 2.0], "speed": 2.0}, "wind.speed", "not both"),
        ({"gust": 2.0}, "wind.gust", "accepted keys in [wind]: speed, directions, speeds"),
    ],
)
def test_bad_wind_configs_are_refused_naming_the_key(
    wind: dict[str, object], key: str, words: str
) -> None:
    with pytest.raises(ConfigError) as e:
        BASE.with_overrides({"wind": wind})
    assert e.value.key == key and key in str(e.value) and words in str(e.value), str(e.value)


def test_the_game_model_refuses_wind() -> None:
    game = uavtrack.load_preset("quick-game")
    with pytest.raises(ConfigError) as e:
        game.with_overrides({"wind": {"speed": 3.0}})
    assert e.value.key == "wind.speed" and "game solver is windless" in str(e.value)


def _fly(y0: list[float], rhs, period: float) -> np.ndarray:
    sol = solve_ivp(rhs, (0.0, period), y0, rtol=1e-11, atol=1e-11, method="DOP853")
    return sol.y[:, -1]


def test_successor_matches_an_independent_integration_of_the_wind_triangle() -> None:
    # A UAV in a steady bank and a turning target, flown over the ground with scipy: the UAV's
    # ground velocity is s·(cos ψ_a, sin ψ_a) + w, the target's v·(cos ψ_g, sin ψ_g). The
    # successor of verify.grid (from the agents' own-frame, windless transitions and ζ6) must
    # give the relative state eqs (9)-(10) give at the end of the hold, and ζ6' = ψ_w − ψ_g(T).
    cfg, T = WINDY, WINDY.solver.period
    rng = np.random.default_rng(4)
    s, g = 18.0, 9.81
    for _ in range(20):
        phi, v, omega_g = rng.uniform(-0.5, 0.5), rng.uniform(0, 15), rng.uniform(-0.3, 0.3)
        w_dir, w = rng.uniform(0, 2 * math.pi), cfg.wind.speed
        wv = (w * math.cos(w_dir), w * math.sin(w_dir))
        ua = [rng.uniform(-150, 150), rng.uniform(-150, 150), rng.uniform(0, 6.3)]
        tg = [rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(0, 6.3)]
        rate = -g * math.tan(phi) / s

        def uav_rhs(_t, y, wind=wv, rate=rate):
            return [s * math.cos(y[2]) + wind[0], s * math.sin(y[2]) + wind[1], rate]

        def tgt_rhs(_t, y, v=v, om=omega_g):
            return [v * math.cos(y[2]), v * math.sin(y[2]), om]

        ua_end, tg_end = _fly(ua, uav_rhs, T), _fly(tg, tgt_rhs, T)
        # Own-frame, windless transitions (what the solver's pools hold).
        u_air = _fly([0.0, 0.0, 0.0], lambda t, y: uav_rhs(t, y, (0.0, 0.0)), T)
        t_own = _fly([0.0, 0.0, 0.0], tgt_rhs, T)
        u = {k: np.array([x]) for k, x in zip(("dx", "dy", "dpsi"), u_air, strict=True)}
        u["roll_end"] = np.array([phi])
        t = {k: np.array([x]) for k, x in zip(("dx", "dy", "dpsi"), t_own, strict=True)}
        t["v_next"] = np.array([v])
        zeta = np.append(
            uavtrack.model.relative_state([*ua, phi], [*tg, v])[0],
            uavtrack.model.relative_wind_direction(tg[2], wv)[0],
        )
        got = _successors(cfg, zeta, u, t)[0]
        want = uavtrack.model.relative_state([*ua_end, phi], [*tg_end, v])[0]
        assert np.allclose(got[:2], want[:2], atol=1e-6), (got, want)
        assert math.isclose(math.remainder(got[2] - want[2], 2 * math.pi), 0, abs_tol=1e-9)
        z6 = uavtrack.model.relative_wind_direction(tg_end[2], wv)[0]
        assert math.isclose(math.remainder(got[5] - z6, 2 * math.pi), 0, abs_tol=1e-9)


def _decode(cfg: uavtrack.Config, item: dict[str, np.ndarray], j: tuple[int, int]) -> np.ndarray:
    """The solver's successor of grid position j = (j1, j2) for each sample of an item: its
    fixed-point warp decoded to (ζ1', ζ2') (m) and its next slice to (i3', i4', i5', i6')."""
    axes = cfg.axes_si()
    (x0, h1), (y0, h2) = axes[0][:2], axes[1][:2]
    n3, n4, n5 = (a[2] for a in axes[2:5])
    w = item["warp"].astype(np.float64)
    one = float(1 << _core.WARP_FRAC_BITS)
    u1 = (w[:, 0] * j[0] + w[:, 1] * j[1] + w[:, 2]) / one - 0.5
    u2 = (w[:, 3] * j[0] + w[:, 4] * j[1] + w[:, 5]) / one - 0.5
    ns = item["next_slice"].astype(np.int64)
    return np.column_stack(
        [
            x0 + u1 * h1,
            y0 + u2 * h2,
            ns % n3,
            (ns // n3) % n4,
            (ns // (n3 * n4)) % n5,
            ns // (n3 * n4 * n5),
        ]
    )


def test_rust_successor_in_wind_matches_the_independent_one() -> None:
    cfg = WINDY
    solver = stochastic_solver(cfg, 5)
    si = cfg.axes_si()
    step6 = si[5][1]
    for i3, i4, i5, i6, cmd in [
        (0, 2, 1, 0, 2),
        (3, 0, 4, 5, 1),
        (7, 4, 2, 3, 3),
        (11, 1, 5, 7, 0),
    ]:
        item = solver.item_samples(1, i3, i4, i5, cmd, i6)
        u = {k: item[f"uav_{k}"] for k in ("dx", "dy", "dpsi", "roll_end")}
        t = {k: item[f"target_{k}"] for k in ("dx", "dy", "dpsi", "v_next")}
        for j in [(0, 0), (4, 7), (10, 10)]:
            zeta = np.array(
                [
                    si[0][0] + j[0] * si[0][1],
                    si[1][0] + j[1] * si[1][1],
                    i3 * si[2][1],
                    si[3][0] + i4 * si[3][1],
                    i5 * si[4][1],
                    i6 * step6,
                ]
            )
            want = _successors(cfg, zeta, u, t)
            got = _decode(cfg, item, j)
            # Positions: within the warp's fixed point (2^-14 of a step per lane unit).
            assert np.allclose(got[:, :2], want[:, :2], atol=0.01 * si[0][1])
            i6_want = np.mod(np.floor(want[:, 5] / step6 + 0.5).astype(np.int64), si[5][2])
            assert np.array_equal(got[:, 5], i6_want)


def test_a_still_target_drifts_relative_to_the_uav_by_the_wind() -> None:
    # σ_a = 0 and v = 0: the target stays put (σ_ω(0) = 0), so every predicted relative motion
    # is the UAV's air displacement plus W·T along ζ6, and ζ6 does not turn.
    cfg = WINDY.with_overrides({"target": {"accel_std": 0.0}})
    solver = stochastic_solver(cfg, 2)
    si = cfg.axes_si()
    wt = cfg.wind.speed * cfg.solver.period
    for i6 in range(8):
        i3 = 2
        item = solver.item_samples(0, i3, 2, 0, 2, i6)
        assert np.all(item["target_dx"] == 0) and np.all(item["target_dpsi"] == 0)
        z3 = i3 * si[2][1]
        j = (5, 5)
        got = _decode(cfg, item, j)
        start = np.array([si[0][0] + 5 * si[0][1], si[1][0] + 5 * si[1][1]])
        air = np.column_stack(
            [
                math.cos(z3) * item["uav_dx"] - math.sin(z3) * item["uav_dy"],
                math.sin(z3) * item["uav_dx"] + math.cos(z3) * item["uav_dy"],
            ]
        )
        drift = got[:, :2] - start - air
        z6 = i6 * si[5][1]
        assert np.allclose(drift, [wt * math.cos(z6), wt * math.sin(z6)], atol=0.01 * si[0][1])
        assert np.all(got[:, 5] == i6)


@pytest.fixture(scope="module")
def windy_policy() -> uavtrack.Policy:
    return uavtrack.solve(WINDY.with_overrides({"solver": {"horizon": 2}}), seed=1)


def test_wind_policy_lookups_take_zeta6(windy_policy: uavtrack.Policy) -> None:
    p = windy_policy
    zeta = np.array([[40.0, -80.0, 0.5, 0.0, 6.0, 0.0], [40.0, -80.0, 0.5, 0.0, 6.0, 3.2]])
    flat, _ = p.flat_index(zeta)
    assert flat[1] - flat[0] == 4 * (p.config.n_states // 8)
    with pytest.raises(ValueError, match=r"expected \(N, 6\)"):
        p.query(zeta[:, :5])
    # command(): ground-frame ζ and the wind's direction relative to the target as ζ6.
    uav, tgt, wind = [10.0, 20.0, 1.0, 0.0], [-30.0, 5.0, 2.0, 6.0], (0.0, 6.0)
    z = np.append(uavtrack.model.relative_state(uav, tgt)[0], (math.pi / 2 - 2.0) % (2 * math.pi))
    assert p.command(uav, tgt, wind=wind)[0] == p.query(z)[0]
    # A policy binary holds five axes: the encoder of one refuses it, naming the library.
    with pytest.raises(ValueError, match="encode it as a wind library"):
        uavtrack.policy.encode(p)


def test_wind_policy_saves_and_verifies(windy_policy: uavtrack.Policy, tmp_path) -> None:
    path = tmp_path / "mu-wind.npz"
    windy_policy.save(path)
    back = uavtrack.load_policy(path)
    assert back.config == windy_policy.config and np.array_equal(back.mu, windy_policy.mu)
    from uavtrack.verify import verify

    report = verify(path, states=60, seed=3)
    assert report.passed, report.to_json()
    names = {c.name for c in report.checks}
    assert {"bellman", "value"} <= names


@pytest.fixture(scope="module")
def library() -> uavtrack.PolicyLibrary:
    cfg = uavtrack.load_preset("quick-wind").with_overrides(
        {"solver": {"horizon": 2, "samples": 8}, "wind": {"speeds": [0.0, 3.0, 6.0]}}
    )
    return uavtrack.solve_library(cfg, seed=2)


def test_library_members_are_the_single_speed_solves(library: uavtrack.PolicyLibrary) -> None:
    assert library.speeds == (0.0, 3.0, 6.0)
    calm, _, six = library.members
    assert not calm.config.has_wind and six.config.has_wind
    assert calm.config.n_states * 8 == six.config.n_states
    again = uavtrack.solve(library.members[2].config, seed=2)
    assert _hash(again) == _hash(six)


def test_library_selects_the_nearest_speed(library: uavtrack.PolicyLibrary) -> None:
    got = library.select([0.0, 1.4, 1.5, 1.6, 4.4, 4.5, 4.6, 20.0])
    assert got.tolist() == [0, 0, 0, 1, 1, 1, 2, 2]
    with pytest.raises(ValueError, match=">= 0"):
        library.select([-1.0])
    # command(): each row flies the member of its estimate's speed.
    uav = np.array([[0.0, 0.0, 0.3, 0.0]] * 3)
    tgt = np.array([[40.0, 80.0, 1.2, 3.0]] * 3)
    wind = np.array([[0.5, 0.0], [0.0, -3.2], [4.0, 4.0]])
    got = library.command(uav, tgt, wind)
    for r, k in enumerate([0, 1, 2]):
        want = library.members[k].command(uav[r], tgt[r], wind=tuple(wind[r]))[0]
        assert got[r] == want


def test_library_round_trips_and_flies(library: uavtrack.PolicyLibrary, tmp_path) -> None:
    from uavtrack.policy import is_library, load_library
    from uavtrack.sim import LibraryController, PolicyController, Scenario, simulate_batch
    from uavtrack.sim.targets import StochasticTarget

    path = library.save(tmp_path / "lib.npz")
    assert is_library(path) and not is_library(tmp_path / "missing.npz")
    back = load_library(path)
    assert back.speeds == library.speeds
    for a, b in zip(back.members, library.members, strict=True):
        assert a.config == b.config and _hash(a) == _hash(b)
    # In a 6 m/s wind the library flies its 6 m/s member: the same runs as that policy alone.
    sc = Scenario(duration=30.0, warmup=0.0)
    winds = np.array([[6.0, 0.0], [0.0, 6.0]])
    target = StochasticTarget(library.members[2].config)
    a = simulate_batch(LibraryController(back), target, scenario=sc, seed=1, runs=2, winds=winds)
    b = simulate_batch(
        PolicyController(library.members[2]), target, scenario=sc, seed=1, runs=2, winds=winds
    )
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.roll_command, y.roll_command)
