"""Target models: the stochastic target follows eq. (4) with Section 3.3's draws, the evasive
target plays κ* within D(v), the road driver obeys its network and limits, and the replayed
track round-trips through its CSV file, which is validated with clear errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import uavtrack
from uavtrack import _core, sim
from uavtrack._utils.angles import wrap_angle
from uavtrack.config import DEFAULT_PRESET
from uavtrack.sim import ConstantBank, targets
from uavtrack.sim.targets import road

QUICK_GAME = uavtrack.load_preset("quick-game").with_overrides({"solver": {"horizon": 4}})
WORLD = uavtrack.load_preset(DEFAULT_PRESET)


@pytest.fixture(scope="module")
def gamma() -> uavtrack.Policy:
    return uavtrack.solve(QUICK_GAME, progress=False)


def rngs(seed: int, n: int) -> list[np.random.Generator]:
    return [np.random.default_rng([seed, k]) for k in range(n)]


def test_stochastic_target_follows_eq_4_between_draws() -> None:
    n, log_dt = 301, 0.1
    tr = targets.StochasticTarget().prepare(rngs(1, 3), n, log_dt).track
    assert tr.shape == (3, n, 4) and np.isfinite(tr).all()
    vmax = WORLD.target.max_speed
    assert tr[..., 3].min() >= 0 and tr[..., 3].max() <= vmax
    h = round(WORLD.solver.period / log_dt)
    for r in range(3):
        for k in range(0, n - 1, h):
            start, end = tr[r, k], tr[r, k + h]
            omega = (end[2] - start[2]) / WORLD.solver.period
            # Turn rate saturated to the minimum turn radius with v' = v + aT clipped.
            assert abs(omega) <= min(start[3], end[3]) / WORLD.target.min_turn_radius + 1e-9
            seg = tr[r, k : k + h + 1, 3]
            if 0 < seg.min() and seg.max() < vmax:  # no saturation: a constant acceleration
                a = (end[3] - start[3]) / WORLD.solver.period
                again = _core.target_step(
                    start[None],
                    np.array([omega]),
                    np.array([a]),
                    period=WORLD.solver.period,
                    max_speed=vmax,
                )[0]
                assert np.allclose(again, end, atol=1e-9)
                assert np.allclose(np.diff(seg), a * log_dt, atol=1e-9)
    again = targets.StochasticTarget().prepare(rngs(1, 3), n, log_dt).track
    assert np.array_equal(again, tr)


def test_stochastic_target_draws_match_section_3_3() -> None:
    """Speed changes over a hold have sd σ_a·T (away from the speed bounds)."""
    tr = targets.StochasticTarget(initial_speed=(8.0, 10.0)).prepare(rngs(2, 40), 201, 0.1).track
    dv = tr[:, 20::20, 3] - tr[:, :-20:20, 3]
    mid = (tr[:, :-20:20, 3] > 3) & (tr[:, :-20:20, 3] < 15)
    assert dv[mid].std() == pytest.approx(WORLD.target.accel_std * 2.0, rel=0.15)


def test_evasive_target_plays_kappa(gamma: uavtrack.Policy) -> None:
    tgt = targets.EvasiveTarget(gamma)
    sc = sim.Scenario(duration=60.0, warmup=0.0)
    tr = sim.simulate(ConstantBank(-15.0), tgt, scenario=sc, seed=4)
    speeds = tr.target[::20, 3]
    assert np.allclose(speeds, np.round(speeds / 2.0) * 2.0, atol=1e-9)  # on W = {0, 2, …, 14}
    assert speeds.min() >= 0 and speeds.max() <= QUICK_GAME.target.max_speed + 1e-9
    # Each hold's (ω, a) is one of D(v) at its start speed, and is what κ* allows.
    h = 20
    for k in range(0, tr.t.size - 1, h):
        v0 = tr.target[k, 3]
        omega = (tr.target[k + h, 2] - tr.target[k, 2]) / 2.0
        a = (tr.target[k + h, 3] - v0) / 2.0
        d = uavtrack.model.target_actions(v0, QUICK_GAME)
        assert np.min(np.hypot(d[:, 0] - omega, d[:, 1] - a)) < 1e-9
        zeta = uavtrack.model.relative_state(tr.uav[k], tr.target[k])
        actions, probs = gamma.target_strategy(zeta)
        hit = np.nanargmin(np.hypot(actions[0, :, 0] - omega, actions[0, :, 1] - a))
        assert probs[0, hit] > 0
    with pytest.raises(ValueError, match="must be a game policy"):
        targets.EvasiveTarget(
            uavtrack.solve(
                uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"horizon": 2}}),
                progress=False,
            )
        )


def test_road_network_and_driver() -> None:
    net = targets.generate_road_network(np.random.default_rng(5))
    degree = np.bincount(net.edges.ravel(), minlength=len(net.nodes))
    assert degree.min() >= 2 and len(net.edges) < 2 * 8 * 7
    assert road._connected(len(net.nodes), [tuple(e) for e in net.edges])
    again = targets.generate_road_network(np.random.default_rng(5))
    assert np.array_equal(net.nodes, again.nodes) and np.array_equal(net.edges, again.edges)
    t, x, y, psi, v = targets.drive_route(net, np.random.default_rng(6), length=8000.0)
    assert np.all(np.diff(t) >= 0) and t[-1] > 500
    assert v.max() <= net.speed_limits.max() + 1e-9 and v.min() == 0.0  # it stops
    dt = np.diff(t)
    ok = dt > 1e-6
    acc = np.diff(v)[ok] / dt[ok]
    assert acc.max() <= 1.2 + 1e-6 and acc.min() >= -2.0 - 1e-6
    step = np.hypot(np.diff(x), np.diff(y))
    moving = step > 0.5
    heading = np.arctan2(np.diff(y), np.diff(x))[moving]
    mid = 0.5 * (psi[:-1] + psi[1:])[moving]
    assert np.abs(wrap_angle(heading - mid)).max() < 0.1
    tr = targets.RoadTarget().prepare(rngs(3, 2), 6001, 0.1).track
    assert np.isfinite(tr).all() and not np.allclose(tr[0], tr[1])
    # The speed is what the positions say.
    sp = np.hypot(np.diff(tr[0, :, 0]), np.diff(tr[0, :, 1])) / 0.1
    assert np.abs(sp - 0.5 * (tr[0, 1:, 3] + tr[0, :-1, 3])).max() < 0.3


def circle(n: int = 601, dt: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = 3.0 + np.arange(n) * dt  # does not start at 0
    w = 0.05
    return t, 100 * np.cos(w * (t - 3.0)), 100 * np.sin(w * (t - 3.0))


def test_replay_round_trip(tmp_path: Path) -> None:
    t, x, y = circle()
    path = targets.write_track_csv(tmp_path / "track.csv", t, x, y)
    assert path.read_text().splitlines()[0] == "t,x,y"
    track = targets.read_track_csv(path)
    assert np.array_equal(track.t, t) and np.array_equal(track.x, x)
    assert np.array_equal(track.y, y)
    assert track.duration == pytest.approx(300.0)
    assert np.allclose(track.v[1:-1], 5.0, rtol=1e-3)
    tr = targets.ReplayTarget(path).prepare(rngs(0, 2), 2001, 0.1).track
    tt = np.arange(2001) * 0.1
    assert np.allclose(tr[0, :, 0], 100 * np.cos(0.05 * tt), atol=0.2)
    assert np.allclose(tr[1], tr[0])
    heading = wrap_angle(tr[0, 10:-10, 2] - (0.05 * tt[10:-10] + math.pi / 2))
    assert np.abs(heading).max() < 1e-3
    with pytest.raises(ValueError, match="covers 300 s; the run needs 400 s"):
        targets.ReplayTarget(track).prepare(rngs(0, 1), 4001, 0.1)
    # A simulated target, written as a track and replayed, is the same target.
    sc = sim.Scenario(duration=40.0, warmup=0.0)
    a = sim.simulate(ConstantBank(-15.0), targets.StochasticTarget(), scenario=sc, seed=9)
    targets.write_track_csv(tmp_path / "sim.csv", a.t, a.target[:, 0], a.target[:, 1])
    b = sim.simulate(
        ConstantBank(-15.0), targets.ReplayTarget(tmp_path / "sim.csv"), scenario=sc, seed=9
    )
    assert np.allclose(b.target[:, :2], a.target[:, :2], atol=1e-9)
    assert not list(tmp_path.glob(".*tmp"))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty file; expected a header line 't,x,y'"),
        ("t,x\n0,1\n1,2\n", "line 1: missing column(s) 'y'"),
        ("time,x,y\n0,1,2\n", "missing column(s) 't'"),
        ("t,x,y\n0,0,0\n1,1,1\n1,2,2\n", "line 4, column 't': 1 is not after the previous time 1"),
        ("t,x,y\n0,0,0\n2,1,1\n1,2,2\n", "line 4, column 't': 1 is not after"),
        ("t,x,y\n0,0,0\n1,nan,1\n", "line 3, column 'x': 'nan'; expected a finite value"),
        ("t,x,y\n0,0,0\n1,1,inf\n", "line 3, column 'y': 'inf'; expected a finite value"),
        ("t,x,y\n0,0,0\n1,abc,1\n", "line 3, column 'x': 'abc' is not a number"),
        ("t,x,y\n0,0,0\n1,1\n", "line 3: column 'y' is missing"),
        ("t,x,y\n0,0,0\n", "1 data row(s); a track needs at least 2"),
    ],
)
def test_bad_track_files(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(targets.TrackFileError) as err:
        targets.read_track_csv(path)
    assert str(path) in str(err.value)
    assert message in str(err.value)


def test_track_extra_columns_and_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "extra.csv"
    path.write_text("id,y,t,x\na,0,0,0\nb,1,1,1\n\nc,2,2,2\n")
    track = targets.read_track_csv(path)
    assert list(track.t) == [0.0, 1.0, 2.0] and list(track.y) == [0.0, 1.0, 2.0]
    with pytest.raises(targets.TrackFileError, match="cannot open the track file"):
        targets.read_track_csv(tmp_path / "nope.csv")
    with pytest.raises(ValueError, match=r"t\[1\] = 0 is not after"):
        targets.Track.from_positions([0.0, 0.0], [1.0, 2.0], [0.0, 0.0])


def test_short_reprs_and_keyword_only_options() -> None:
    t, x, y = circle(n=11)
    track = targets.Track.from_positions(t, x, y, source="circle")
    assert repr(track) == "Track(n=11, t=3…8 s, source='circle')"
    net = targets.generate_road_network(np.random.default_rng(5))
    assert repr(net) == (
        f"RoadNetwork(nodes=64, edges={len(net.edges)}, speed_limits="
        f"{net.speed_limits.min():g}…{net.speed_limits.max():g} m/s)"
    )
    with pytest.raises(TypeError):
        targets.drive_route(net, np.random.default_rng(6), 100.0)  # type: ignore[misc]
    with pytest.raises(TypeError):
        targets.StochasticTarget(None, (4.0, 8.0))  # type: ignore[misc]
    with pytest.raises(TypeError):
        targets.RoadTarget({})  # type: ignore[misc]
    with pytest.raises(TypeError):
        targets.zoh_states(np.zeros((1, 4)), [0.0], [0.0], 2.0, 18.0, 4)  # type: ignore[misc]
    with pytest.raises(TypeError):
        targets.Track.from_positions(t, x, y, "circle")  # type: ignore[misc]


def test_stochastic_target_defaults_to_the_default_preset() -> None:
    assert targets.StochasticTarget().config == WORLD


def test_evasive_draws_are_the_inverse_cdf_of_kappa(gamma: uavtrack.Policy) -> None:
    """κ* is drawn with the shared inverse-CDF helper, one uniform per run from the run's
    target stream: the draws are those of a per-run searchsorted of the cumulated weights (the
    target's original sampler), bit for bit."""
    tgt = targets.EvasiveTarget(gamma)
    batch = tgt.prepare(rngs(7, 6), 201, 0.1)
    uav = np.column_stack(
        [np.linspace(-150, 150, 6), np.linspace(80, -80, 6), np.linspace(0, 3, 6), np.zeros(6)]
    )
    mirror = rngs(7, 6)
    for r in mirror:  # the same streams, past prepare's start draws
        r.uniform(0.0, 2 * math.pi)
        r.choice(tgt.speeds)
    for i in range(0, 200, 20):
        zeta = uavtrack.model.relative_state(uav, batch.track[:, i])
        actions, probs = gamma.target_strategy(zeta)
        want = []
        for k, r in enumerate(mirror):
            cdf = np.cumsum(probs[k])
            want.append(
                min(
                    int(np.searchsorted(cdf, r.random() * cdf[-1], side="right")),
                    probs.shape[1] - 1,
                )
            )
        batch.advance(i, uav)
        assert np.array_equal(batch.actions_taken[-1], actions[np.arange(6), want])


def test_target_arguments_name_the_argument_and_unit(gamma: uavtrack.Policy) -> None:
    net = targets.generate_road_network(np.random.default_rng(5))
    vmax = WORLD.target.max_speed
    cases = [
        (
            lambda: targets.StochasticTarget(initial_speed=(4.0, 40.0)),
            "initial_speed = (4.0, 40.0): expected [lo, hi] with 0 <= lo <= hi <= "
            f"target.max_speed, i.e. 0 <= lo <= hi <= {vmax:g} (m/s)",
        ),
        (
            lambda: targets.EvasiveTarget(gamma, initial_speed=(10.0, 4.0)),
            "initial_speed = (10.0, 4.0): expected [lo, hi] with 0 <= lo <= hi (m/s)",
        ),
        (
            lambda: targets.generate_road_network(np.random.default_rng(1), size=(1, 8)),
            "size[0] = 1: expected an integer >= 2 (intersections)",
        ),
        (
            lambda: targets.generate_road_network(np.random.default_rng(1), spacing=0),
            "spacing = 0: expected a finite number > 0 (m)",
        ),
        (
            lambda: targets.generate_road_network(np.random.default_rng(1), jitter=0.5),
            "jitter = 0.5: expected a finite number in [0, 0.5) of the spacing",
        ),
        (
            lambda: targets.generate_road_network(np.random.default_rng(1), removal=1.5),
            "removal = 1.5: expected a finite number in [0, 1]",
        ),
        (
            lambda: targets.generate_road_network(np.random.default_rng(1), speed_limits=(8.0, 0)),
            "speed_limits = (8.0, 0): expected a non-empty list of finite numbers > 0 (m/s)",
        ),
        (
            lambda: targets.drive_route(net, np.random.default_rng(6), length=100.0, decel=0),
            "decel = 0: expected a finite number > 0 (m/s²)",
        ),
        (
            lambda: targets.drive_route(
                net, np.random.default_rng(6), length=100.0, stop_time=(8.0, 2.0)
            ),
            "stop_time = (8.0, 2.0): expected [lo, hi] with 0 <= lo <= hi (s)",
        ),
        (
            lambda: targets.drive_route(
                net, np.random.default_rng(6), length=100.0, stop_probability=-0.1
            ),
            "stop_probability = -0.1: expected a finite number in [0, 1]",
        ),
        (
            lambda: targets.RoadTarget(driver={"cruise": (0.0, 1.0)}).prepare(rngs(1, 1), 11, 0.1),
            "cruise = (0.0, 1.0): expected [lo, hi] with 0 < lo <= hi of the speed limit",
        ),
        (
            lambda: targets.StochasticTarget().prepare(rngs(1, 1), 1, 0.1),
            "n = 1: expected an integer >= 2 (samples)",
        ),
        (
            lambda: targets.StochasticTarget().prepare(rngs(1, 1), 11, -0.1),
            "log_dt = -0.1: expected a finite number > 0 (s)",
        ),
    ]
    for make, message in cases:
        with pytest.raises(ValueError) as err:
            make()
        assert str(err.value) == message
    # Converted once: the stochastic target's speeds as floats.
    assert targets.StochasticTarget(initial_speed=[4, 12]).initial_speed == (4.0, 12.0)
