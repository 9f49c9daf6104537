"""The closed-loop simulator: the truth model against the planning model (eq. 1) and an
independent integrator, the roll-rate limit, wind, the receding-horizon policy loop (eqs 9,
10, 28, 29), determinism by seed, the run CSV and the ``uavtrack simulate`` command."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import uavtrack
from quick import QUICK, QUICK_GAME
from uavtrack import cli, model, sim
from uavtrack.sim import ConstantBank, targets

QUIET = sim.TruthModel(roll_noise_deg=0.0, airspeed_std=0.0)


class Still(targets.TargetModel):
    """A target parked at the origin."""

    name = "still"

    def prepare(self, rngs, n, log_dt):
        return targets.TargetBatch(np.zeros((len(rngs), n, 4)))


def random_uav(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    c = np.radians(QUICK.uav.roll_commands_deg)
    u0 = np.column_stack(
        [
            rng.uniform(-100, 100, n),
            rng.uniform(-100, 100, n),
            rng.uniform(-3, 3, n),
            rng.choice(c, n),
        ]
    )
    return u0, rng.choice(c, (n, 6))


@pytest.mark.parametrize("dt", [0.01, 0.02])
def test_truth_model_reduces_to_the_planning_model(dt: float) -> None:
    """With its extras off (first-order roll, constant airspeed, no dead time, rate limit,
    turbulence or wind) the truth model is eq. (1): over six 2-s holds it agrees with
    model.uav_step within 1 cm (dt = 0.01 s: 2 mm), 1e-4 rad of heading and exactly in roll."""
    u0, cmds = random_uav(40, 1)
    out = sim.fly(u0, cmds, period=2.0, config=QUICK_GAME, truth=sim.TruthModel.planning(), dt=dt)
    ref = [u0]
    for k in range(cmds.shape[1]):
        ref.append(model.uav_step(ref[-1], cmds[:, k], QUICK_GAME))
    ref = np.stack(ref, axis=1)
    assert np.abs(out[..., :2] - ref[..., :2]).max() < (2e-3 if dt == 0.01 else 1e-2)
    assert np.abs(out[..., 2] - ref[..., 2]).max() < 1e-4
    assert np.abs(out[..., 3] - ref[..., 3]).max() < 1e-12


def test_second_order_roll_against_an_independent_integrator() -> None:
    """Second-order autopilot with dead time, in wind, no rate limit or noise, against
    scipy's solve_ivp of the same ODEs (within 1 cm and 1e-5 rad after 4 s)."""
    truth = sim.TruthModel(
        dead_time=0.1, roll_rate_limit_deg=None, roll_noise_deg=0.0, airspeed_std=0.0
    )
    u0 = np.array([[10.0, -20.0, 0.4, math.radians(-15.0)]])
    cmds = np.radians([[0.0, 15.0]])
    wind = (3.0, -1.5)
    out = sim.fly(u0, cmds, period=2.0, config=QUICK, truth=truth, wind=wind)
    s, g = QUICK.uav.airspeed, QUICK.uav.gravity
    w, z = truth.natural_frequency, truth.damping

    def rhs(r):
        def f(_t, y):
            _x, _yy, psi, phi, p = y
            return [
                s * math.cos(psi) + wind[0],
                s * math.sin(psi) + wind[1],
                -g * math.tan(phi) / s,
                p,
                w * w * (r - phi) - 2 * z * w * p,
            ]

        return f

    y = [*u0[0], 0.0]
    r_prev = 0.0  # the command before the first (the simulator starts with 0)
    for k in range(2):
        r = cmds[0, k]
        y = solve_ivp(rhs(r_prev), (0, 0.1), y, rtol=1e-11, atol=1e-11).y[:, -1]
        y = solve_ivp(rhs(r), (0.1, 2.0), y, rtol=1e-11, atol=1e-11).y[:, -1]
        r_prev = r
        assert np.abs(out[0, k + 1, :2] - y[:2]).max() < 1e-2
        assert abs(out[0, k + 1, 2] - y[2]) < 1e-5
        assert abs(out[0, k + 1, 3] - y[3]) < 1e-9


def test_roll_rate_limit_and_wind_drift() -> None:
    sc = sim.Scenario(duration=40.0, warmup=0.0, truth=QUIET, wind=(4.0, 0.0))
    tr = sim.simulate(ConstantBank(-30.0), Still(), scenario=sc, seed=3)
    lim = math.radians(QUIET.roll_rate_limit_deg)
    assert np.abs(tr.roll_rate).max() <= lim + 1e-12
    assert tr.roll_rate.min() == pytest.approx(-lim)  # the limit is reached on the 30° step
    assert tr.uav[-1, 3] == pytest.approx(math.radians(-30.0), abs=1e-4)
    # Settled in a steady bank: the air-relative circle drifts with the wind.
    k = -QUICK.uav.gravity * math.tan(math.radians(-30.0)) / QUICK.uav.airspeed
    late = tr.t > 10.0
    rate = np.gradient(np.unwrap(tr.uav[late, 2]), tr.t[late])
    assert np.allclose(rate, k, rtol=1e-4)
    air_x = tr.uav[:, 0] - 4.0 * tr.t
    period = 2 * math.pi / k
    one = np.searchsorted(tr.t, 10.0 + period)
    i10 = np.searchsorted(tr.t, 10.0)
    assert air_x[one] == pytest.approx(air_x[i10], abs=0.05 * (tr.t[one] - tr.t[i10]))


def test_policy_loop_applies_mu_with_the_wind_estimate(mu: uavtrack.Policy) -> None:
    """Each command is μ_0 at ζ from the observed states after eqs (28)–(29) with the wind
    estimate (Policy.command), held T seconds."""
    sc = sim.Scenario(duration=40.0, warmup=0.0, wind=(3.0, 1.0), wind_error=(0.5, -0.5))
    tr = sim.simulate(mu, targets.StochasticTarget(), scenario=sc, seed=5)
    every = round(QUICK.solver.period / sc.log_dt)
    for i in range(0, tr.t.size - 1, every):
        want = mu.command(tr.uav[i], tr.target[i], wind=(3.5, 0.5))
        assert tr.roll_command[i] == pytest.approx(float(want[0]))
        assert np.all(tr.roll_command[i : i + every] == tr.roll_command[i])
    assert set(np.round(np.degrees(tr.roll_command))) <= set(mu.config.uav.roll_commands_deg)


def test_roll_state_command_and_bad_controllers(mu: uavtrack.Policy) -> None:
    sc = sim.Scenario(duration=10.0, warmup=0.0)
    tr = sim.simulate(
        sim.PolicyController(mu, roll_state="command"),
        targets.StochasticTarget(),
        scenario=sc,
        seed=1,
    )
    assert np.isfinite(tr.g).all()
    with pytest.raises(ValueError, match="roll_state = 'x'"):
        sim.PolicyController(mu, roll_state="x")
    with pytest.raises(ValueError, match="expected a Controller or a Policy"):
        sim.simulate("mu.npz", targets.StochasticTarget(), scenario=sc)  # type: ignore[arg-type]
    slow = sc.with_(truth=sim.TruthModel(dead_time=0.5))
    assert sim.simulate(mu, Still(), scenario=slow, seed=1).t.size == 101  # fine every T = 2 s
    with pytest.raises(ValueError, match=r"dead_time = 0\.5 s: expected at most the controller"):
        sim.simulate(ConstantBank(-15.0, period=0.2), Still(), scenario=slow, seed=1)


def test_determinism_by_seed(mu: uavtrack.Policy, gamma: uavtrack.Policy) -> None:
    sc = sim.Scenario(
        duration=60.0,
        warmup=10.0,
        wind_error_std=0.5,
        observation=targets.Observation(noise_std=3.0, velocity="track"),
        truth=sim.TruthModel(gust_std=1.0),
    )
    for pol, tgt in ((mu, targets.StochasticTarget()), (gamma, targets.EvasiveTarget(gamma))):
        a = sim.simulate_batch(pol, tgt, scenario=sc, seed=11, runs=[0, 1, 2])
        b = sim.simulate_batch(pol, tgt, scenario=sc, seed=11, runs=[0, 1, 2])
        for x, y in zip(a, b, strict=True):
            for k, v in x.columns().items():
                assert np.array_equal(v, y.columns()[k]), k
        # A run is the same alone as in a batch, and other seeds and runs differ.
        alone = sim.simulate(pol, tgt, scenario=sc, seed=11, run=1)
        assert np.allclose(alone.uav, a[1].uav, rtol=0, atol=1e-8)
        assert np.array_equal(alone.roll_command, a[1].roll_command)
        other = sim.simulate(pol, tgt, scenario=sc, seed=12, run=1)
        assert not np.allclose(other.target, a[1].target)
        assert not np.allclose(a[0].target, a[1].target)


def test_common_random_numbers_across_controllers(mu: uavtrack.Policy) -> None:
    sc = sim.Scenario(duration=30.0, warmup=0.0)
    a = sim.simulate(mu, targets.StochasticTarget(), scenario=sc, seed=2, run=4)
    b = sim.simulate(ConstantBank(-15.0), targets.StochasticTarget(), scenario=sc, seed=2, run=4)
    assert np.array_equal(a.target, b.target)
    assert np.array_equal(a.uav[0], b.uav[0])


def test_scenario_validation() -> None:
    with pytest.raises(ValueError, match=r"duration = 100\.05 s: expected a whole multiple"):
        sim.Scenario(duration=100.05)
    with pytest.raises(ValueError, match="warmup = 60 s: expected less than the duration"):
        sim.Scenario(duration=60.0)
    with pytest.raises(ValueError, match="wind = "):
        sim.Scenario(duration=100.0, wind=(1.0, float("nan")))
    with pytest.raises(ValueError, match=r"log_dt = 0\.15 s"):
        sim.Scenario(duration=99.0, log_dt=0.15, dt=0.1)
    with pytest.raises(ValueError, match="roll_model = 'third'"):
        sim.TruthModel(roll_model="third")
    with pytest.raises(ValueError, match="gust_std = -1"):
        sim.TruthModel(gust_std=-1)
    with pytest.raises(ValueError, match="noise_std = -2"):
        targets.Observation(noise_std=-2)
    with pytest.raises(ValueError, match="seed = -1"):
        sim.run_streams(-1, 0)


def test_argument_specs_name_the_argument_value_and_unit() -> None:
    """Every parameter of the truth model and the scenario declares its spec once (field
    metadata); a bad value gets the one generated message, with the unit."""
    from uavtrack._utils.fields import specs

    assert list(specs(sim.TruthModel)) == list(sim.TruthModel.__dataclass_fields__)
    assert set(specs(sim.Scenario)) == {
        "duration",
        "warmup",
        "wind",
        "wind_error",
        "wind_error_std",
        "dt",
        "log_dt",
        "initial_range",
    }
    cases = [
        (
            lambda: sim.TruthModel(gust_std=-1.5),
            "gust_std = -1.5: expected a finite number >= 0 (m/s)",
        ),
        (
            lambda: sim.TruthModel(dead_time=float("nan")),
            "dead_time = nan: expected a finite number >= 0 (s)",
        ),
        (
            lambda: sim.TruthModel(roll_rate_limit_deg=0),
            "roll_rate_limit_deg = 0: expected a finite number > 0 (deg/s) or None",
        ),
        (
            lambda: sim.TruthModel(natural_frequency=True),
            "natural_frequency = True: expected a finite number > 0 (rad/s)",
        ),
        (
            lambda: sim.TruthModel(roll_model="third"),
            "roll_model = 'third': expected one of 'second-order', 'first-order'",
        ),
        (
            lambda: sim.Scenario(duration=-10.0),
            "duration = -10.0: expected a finite number > 0 (s)",
        ),
        (
            lambda: sim.Scenario(duration=100.0, wind=[1.0, 2.0, 3.0]),
            "wind = [1.0, 2.0, 3.0]: expected a list of 2 finite numbers (m/s)",
        ),
        (
            lambda: sim.Scenario(duration=100.0, wind_error=(0.0, float("inf"))),
            "wind_error = (0.0, inf): expected a list of 2 finite numbers (m/s)",
        ),
        (
            lambda: sim.Scenario(duration=100.0, wind_error_std=-0.1),
            "wind_error_std = -0.1: expected a finite number >= 0 (m/s)",
        ),
        (
            lambda: sim.Scenario(duration=100.0, initial_range=(200.0, 80.0)),
            "initial_range = (200.0, 80.0): expected [lo, hi] with 0 <= lo <= hi (m)",
        ),
        (
            lambda: sim.Scenario(duration=100.0, dt=0.0),
            "dt = 0.0: expected a finite number > 0 (s)",
        ),
        (
            lambda: targets.Observation(velocity="radar"),
            "velocity = 'radar': expected one of 'truth', 'track'",
        ),
        (lambda: targets.Observation(window=0), "window = 0: expected a finite number > 0 (s)"),
        (
            lambda: targets.Observation(noise_std=-2),
            "noise_std = -2: expected a finite number >= 0 (m)",
        ),
        (
            lambda: sim.simulate(ConstantBank(-15.0), Still(), minutes=0),
            "minutes = 0: expected a finite number > 0 (min)",
        ),
        (
            lambda: sim.simulate_batch(
                ConstantBank(-15.0),
                Still(),
                scenario=sim.Scenario(duration=10.0, warmup=0.0),
                runs=0,
            ),
            "runs = 0: expected an integer >= 1",
        ),
        (
            lambda: sim.simulate_batch(
                ConstantBank(-15.0),
                Still(),
                scenario=sim.Scenario(duration=10.0, warmup=0.0),
                runs=[],
            ),
            "runs = []: expected at least one run",
        ),
    ]
    for make, message in cases:
        with pytest.raises(ValueError) as err:
            make()
        assert str(err.value) == message
    u0, cmds = random_uav(2, 0)
    with pytest.raises(ValueError, match=r"^period = -2\.0: expected a finite number > 0 \(s\)$"):
        sim.fly(u0, cmds, period=-2.0, config=QUICK)
    with pytest.raises(ValueError, match=r"^wind = \(1\.0,\): expected a list of 2 finite"):
        sim.fly(u0, cmds, period=2.0, config=QUICK, wind=(1.0,))


def test_specs_store_converted_values() -> None:
    """check_fields stores what it checked: floats and tuples, even from ints, lists and
    arrays (frozen dataclasses included)."""
    tm = sim.TruthModel(dead_time=0, gust_std=np.float32(0.5))
    assert type(tm.dead_time) is float and type(tm.gust_std) is float
    sc = sim.Scenario(duration=100, wind=np.array([3.0, -1.0]), initial_range=[50, 150])
    assert sc.wind == (3.0, -1.0) and sc.initial_range == (50.0, 150.0)
    assert type(sc.duration) is float
    assert sc == sim.Scenario(duration=100.0, wind=(3.0, -1.0), initial_range=(50.0, 150.0))


def test_observed_track_velocity() -> None:
    n = 50
    t = np.arange(n) * 0.1
    track = np.zeros((1, n, 4))
    track[0, :, 0] = 5.0 * t
    track[0, :, 1] = -5.0 * t
    obs = targets.Observation(velocity="track", window=2.0)
    seen = obs.observe(track, np.zeros((1, n, 2)), 40, 0.1, None)
    assert seen[0, 3] == pytest.approx(5.0 * math.sqrt(2))
    assert seen[0, 2] == pytest.approx(-math.pi / 4)
    noisy = targets.Observation(noise_std=2.0)
    noise = noisy.noise([np.random.default_rng(0)], n)
    assert noise.shape == (1, n, 2) and noise.std() == pytest.approx(2.0, rel=0.3)


def test_run_csv(tmp_path: Path, mu: uavtrack.Policy) -> None:
    tr = sim.simulate(
        mu, targets.RoadTarget(), scenario=sim.Scenario(duration=30.0, warmup=5.0), seed=1
    )
    path = tr.to_csv(tmp_path / "run.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header == [c for c, _ in sim.RUN_CSV_COLUMNS]
    data = np.genfromtxt(path, delimiter=",", names=True)
    assert data.shape == (tr.t.size,)
    cols = tr.columns()
    for k in ("t", "uav_x", "target_y", "azimuth_deg", "rho", "g", "roll_command_deg"):
        assert np.allclose(data[k], cols[k], rtol=1e-9, atol=1e-9)
    assert not list(tmp_path.glob(".*tmp"))
    m = tr.metrics()
    assert m.t0 == pytest.approx(5.0) and m.samples == 250


def test_cli_simulate(
    tmp_path: Path, mu: uavtrack.Policy, capsys: pytest.CaptureFixture[str]
) -> None:
    pol = mu.save(tmp_path / "mu.npz")
    out = tmp_path / "run.csv"
    argv = [
        "simulate",
        "--policy",
        str(pol),
        "--minutes",
        "0.5",
        "--warmup",
        "10",
        "--seed",
        "3",
        "--wind",
        "3",
        "--obs-noise",
        "2",
        "--velocity",
        "track",
        "-o",
        str(out),
        "--no-progress",
    ]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "avg g" in text and "lost sight" in text and "wrote" in text
    rows = out.read_text().splitlines()
    assert len(rows) == 1 + 401  # 40 s every 0.1 s, both ends
    first = out.read_text()
    assert cli.main(argv) == 0
    assert out.read_text() == first  # same seed, same run
    capsys.readouterr()
    assert cli.main(["simulate", "--baseline", "orbit", "--target", "evasive", "-o", str(out)]) == 2
    assert "needs a game policy" in capsys.readouterr().err
    assert cli.main(["simulate", "--baseline", "lgvf", "--target", "replay", "-o", str(out)]) == 2
    assert "needs --track" in capsys.readouterr().err
    assert cli.main(["simulate", "--policy", str(tmp_path / "nope.npz"), "-o", str(out)]) == 2
    assert "no such policy file" in capsys.readouterr().err
    assert cli.main(["simulate", "--baseline", "lgvf", "--standoff", "-5", "-o", str(out)]) == 2
    assert "--standoff '-5'" in capsys.readouterr().err


# The names of the four modules the package replaced (uavtrack.sim, .targets, .baselines and
# .metrics): every one must resolve in uavtrack.sim, and the target models' in uavtrack.sim.targets.
OLD_SIM = [
    "CAMERA_HALF_FOV_DEG",
    "DEFAULT_DT",
    "DEFAULT_LOG_DT",
    "RUN_CSV_COLUMNS",
    "STREAMS",
    "TILT_LIMITS_DEG",
    "Controller",
    "ControllerInput",
    "Gimbal",
    "PolicyController",
    "Scenario",
    "Trajectory",
    "TruthModel",
    "as_controller",
    "fly",
    "run_streams",
    "simulate",
    "simulate_batch",
]
OLD_TARGETS = [
    "EvasiveTarget",
    "Observation",
    "ReplayTarget",
    "RoadNetwork",
    "RoadTarget",
    "StochasticTarget",
    "TargetBatch",
    "TargetModel",
    "Track",
    "TrackFileError",
    "drive_route",
    "generate_road_network",
    "read_track_csv",
    "write_track_csv",
    "zoh_states",
]
OLD_BASELINES = [
    "DEFAULT_RADII",
    "DEFAULT_STANDOFF",
    "LGVF",
    "SWEEP_SEED",
    "ConstantBank",
    "SweepResult",
    "standoff_sweep",
]
OLD_METRICS = [
    "STATISTICS",
    "Metrics",
    "Statistic",
    "aggregate",
    "compute_metrics",
    "roll_share_key",
]


def test_every_old_public_name_resolves_in_the_package() -> None:
    from uavtrack.exceptions import TrackFileError
    from uavtrack.sim import baselines, metrics

    for name in OLD_SIM + OLD_TARGETS + OLD_BASELINES + OLD_METRICS:
        assert name in sim.__all__ and getattr(sim, name) is not None, name
    for name in OLD_TARGETS:
        assert name in targets.__all__ and getattr(targets, name) is getattr(sim, name), name
    for name in OLD_BASELINES:
        assert getattr(baselines, name) is getattr(sim, name), name
    for name in OLD_METRICS:
        assert getattr(metrics, name) is getattr(sim, name), name
    assert sim.TrackFileError is TrackFileError and targets.TrackFileError is TrackFileError
    assert set(sim.__all__) <= set(dir(sim))
    assert not hasattr(targets, "write_text_atomic")  # files go through _utils.io.write_atomic
    assert not hasattr(targets.TargetModel, "hold")  # never read; the batch says hold_steps


def test_arguments_after_the_data_are_keyword_only(mu: uavtrack.Policy) -> None:
    sc = sim.Scenario(duration=10.0, warmup=0.0)
    with pytest.raises(TypeError):
        sim.simulate(mu, Still(), sc)  # type: ignore[misc]
    with pytest.raises(TypeError):
        sim.simulate_batch(mu, Still(), sc)  # type: ignore[misc]
    with pytest.raises(TypeError):
        sim.Scenario(10.0, 0.0)  # type: ignore[misc]
    with pytest.raises(TypeError):
        sim.TruthModel("first-order")  # type: ignore[misc]
    u0, cmds = random_uav(2, 0)
    with pytest.raises(TypeError):
        sim.fly(u0, cmds, 2.0, QUICK)  # type: ignore[misc]
    with pytest.raises(TypeError):
        sim.PolicyController(mu, "command")  # type: ignore[misc]
    assert sim.simulate(mu, Still(), scenario=sc, seed=1).t.size == 101


def test_trajectory_repr_is_short(mu: uavtrack.Policy) -> None:
    tr = sim.simulate(mu, Still(), scenario=sim.Scenario(duration=30.0, warmup=0.0), seed=1)
    assert repr(tr) == "Trajectory(n=301, t=0…30 s, controller='μ*', target='still')"


def test_world_config_and_the_default_roll_set(mu: uavtrack.Policy) -> None:
    """The world comes from the scenario, else the controller, else the default preset; the
    trajectory's roll set C from that world, and without one from the default preset."""
    from uavtrack.config import DEFAULT_PRESET, load_preset

    default = load_preset(DEFAULT_PRESET)
    sc = sim.Scenario(duration=10.0, warmup=0.0)
    assert sim.world_config(mu, sc) is mu.config
    assert sim.world_config(ConstantBank(-15.0), sc) == default
    assert sim.world_config(ConstantBank(-15.0)) == default
    assert sim.world_config(mu, sc.with_(config=QUICK_GAME)) is QUICK_GAME
    seven = QUICK.with_overrides({"uav": {"roll_commands_deg": [-45, -30, -15, 0, 15, 30, 45]}})
    tr = sim.simulate(ConstantBank(-15.0), Still(), scenario=sc.with_(config=seven), seed=1)
    assert tr.commands_deg == (-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0)
    assert tr.metrics().roll_shares == {
        "-45": 0.0,
        "-30": 0.0,
        "-15": 1.0,
        "0": 0.0,
        "+15": 0.0,
        "+30": 0.0,
        "+45": 0.0,
    }
    bare = sim.Trajectory(
        **{
            k: getattr(tr, k)
            for k in (
                "t",
                "uav",
                "roll_rate",
                "target",
                "roll_command",
                "airspeed",
                "wind",
                "azimuth",
                "elevation",
                "rho",
                "g",
                "pan",
                "tilt",
                "in_for",
                "in_fov",
            )
        }
    )
    assert bare.commands_deg == sim.default_commands_deg() == tuple(default.uav.roll_commands_deg)
    assert list(bare.metrics().roll_shares) == ["-30", "-15", "0", "+15", "+30"]


def test_run_streams_checks_the_run_too() -> None:
    with pytest.raises(ValueError, match="run = -2"):
        sim.run_streams(0, -2)
    a, b = sim.run_streams(3, 1), sim.run_streams(3, 1)
    assert set(a) == set(sim.STREAMS)
    assert all(a[k].random() == b[k].random() for k in sim.STREAMS)


def test_gamma_draws_are_the_inverse_cdf_of_the_policy(gamma: uavtrack.Policy) -> None:
    """γ*'s commands are drawn with the shared inverse-CDF helper, one uniform per run from the
    run's controller stream: bit for bit the draws of the controller's original per-run loop."""
    rng = np.random.default_rng(3)
    n = 40
    uav = np.column_stack(
        [
            rng.uniform(-150, 150, n),
            rng.uniform(-150, 150, n),
            rng.uniform(-3, 3, n),
            np.radians(rng.choice([-15.0, 0.0, 15.0], n)),
        ]
    )
    tgt = np.column_stack(
        [rng.uniform(-50, 50, (n, 2)), rng.uniform(-3, 3, n), rng.uniform(0, 14, n)]
    )
    wind = np.tile([2.0, -1.0], (n, 1))
    ctrl = sim.PolicyController(gamma)
    ctrl.reset([np.random.default_rng([5, k]) for k in range(n)])
    mirror = [np.random.default_rng([5, k]) for k in range(n)]
    inp = sim.ControllerInput(
        0.0, uav, np.zeros(n), tgt, wind, QUICK_GAME.uav.airspeed, QUICK_GAME.uav.gravity
    )
    for _ in range(3):
        got = ctrl(inp)
        dist = gamma.query(model.relative_state(uav, sim.apparent_rows(tgt, wind)))
        cdf = np.cumsum(dist, axis=1)
        want = np.empty(n, dtype=np.int64)
        for r in range(n):
            u = mirror[r].random() * cdf[r, -1]
            want[r] = min(int(np.count_nonzero(cdf[r] <= u)), dist.shape[1] - 1)
        assert np.array_equal(got, gamma.commands[want])
    assert 0 < np.count_nonzero((dist > 0).sum(axis=1) > 1)  # some states are mixed


# ------------------------------------------------------------------------------------------------
# Re-planning every S seconds, and policies flown from their compact binaries

# A richer policy than the quick presets': T = 1 s, |C| = 7 (-30…30 every 10°), K = 30.
RICH = QUICK.with_overrides(
    {
        "uav": {"roll_commands_deg": [-30, -20, -10, 0, 10, 20, 30], "roll_step_deg": 10},
        "solver": {"period": 1.0, "horizon": 30},
    }
)
RICH_GAME = QUICK_GAME.with_overrides(
    {
        "uav": {"roll_commands_deg": [-30, -20, -10, 0, 10, 20, 30], "roll_step_deg": 10},
        "grid": {"speed": {"start": 0.0, "stop": 14.0, "step": 1.0}},  # W = {0, āT, …, v̄}
        "solver": {"period": 1.0, "horizon": 3},
    }
)


@pytest.fixture(scope="module")
def rich() -> uavtrack.Policy:
    return uavtrack.solve(RICH, progress=False)


@pytest.fixture(scope="module")
def rich_game() -> uavtrack.Policy:
    return uavtrack.solve(RICH_GAME, progress=False)


def binary_of(policy: uavtrack.Policy) -> bytes:
    from uavtrack.policy.binary import encode

    return encode(policy)[0]


def decisions(tr: sim.Trajectory) -> np.ndarray:
    """The sample indices at which the trajectory's controller decided."""
    return np.searchsorted(tr.t, tr.decision_times())


@pytest.mark.parametrize("replan", [0.5, 1.0, 3.0])
def test_replan_decides_every_s_seconds(mu: uavtrack.Policy, replan: float) -> None:
    """With replan = S the policy decides at t = 0, S, 2S, …: each command is μ_0 of the
    state then (eqs 9, 10, 28, 29, as Policy.command) and is held S seconds, shorter (S < T)
    or longer (S > T) than the policy's T = 2 s holds."""
    sc = sim.Scenario(duration=30.0, warmup=0.0, wind=(3.0, 1.0), wind_error=(0.5, -0.5))
    ctrl = sim.PolicyController(mu, replan=replan)
    assert (ctrl.period, ctrl.hold, ctrl.replan) == (replan, 2.0, replan)
    tr = sim.simulate(ctrl, targets.StochasticTarget(), scenario=sc, seed=5)
    assert tr.decision_period == replan
    assert np.allclose(tr.decision_times(), np.arange(0.0, 30.0 - 1e-9, replan))
    every = round(replan / sc.log_dt)
    at = decisions(tr)
    assert np.array_equal(at, np.arange(0, tr.t.size - 1, every))
    for i in at:
        want = mu.command(tr.uav[i], tr.target[i], wind=(3.5, 0.5))
        assert tr.roll_command[i] == pytest.approx(float(want[0]))
        assert np.all(tr.roll_command[i : i + every] == tr.roll_command[i])
    changes = np.flatnonzero(np.diff(tr.roll_command)) + 1
    assert changes.size and np.all(np.isin(changes, at))  # the command changes only there
    name = "μ*" if replan == 2.0 else f"μ* (replan {replan:g} s)"
    assert tr.controller == name and ctrl.describe().endswith(f"replan every {replan:g} s)")


def test_replan_t_is_the_default_bit_for_bit(mu: uavtrack.Policy, gamma: uavtrack.Policy) -> None:
    sc = sim.Scenario(duration=40.0, warmup=0.0, wind_error_std=0.5)
    for pol, tgt in ((mu, targets.StochasticTarget()), (gamma, targets.EvasiveTarget(gamma))):
        a = sim.simulate_batch(pol, tgt, scenario=sc, seed=3, runs=2)
        b = sim.simulate_batch(
            sim.PolicyController(pol, replan=2.0), tgt, scenario=sc, seed=3, runs=2
        )
        for x, y in zip(a, b, strict=True):
            assert all(np.array_equal(v, y.columns()[k]) for k, v in x.columns().items())
            assert x.controller == y.controller and x.decision_period == y.decision_period == 2
    # Baselines keep their own periods.
    tr = sim.simulate(sim.LGVF(), Still(), scenario=sc, seed=1)
    assert tr.decision_period == 0.2 and tr.decision_times()[:3] == pytest.approx([0, 0.2, 0.4])


def test_replan_errors_name_the_period(mu: uavtrack.Policy) -> None:
    sc = sim.Scenario(duration=10.0, warmup=0.0)
    with pytest.raises(ValueError) as err:
        sim.PolicyController(mu, replan=0)
    assert str(err.value) == "replan = 0: expected a finite number > 0 (s) or None"
    with pytest.raises(ValueError) as err:
        sim.simulate(sim.PolicyController(mu, replan=0.25), Still(), scenario=sc)
    assert str(err.value) == (
        "replan period of μ* = 0.25 s: expected a whole multiple of the "
        "sampling interval log_dt = 0.1 s"
    )
    slow = sc.with_(truth=sim.TruthModel(dead_time=0.3))
    with pytest.raises(ValueError) as err:
        sim.simulate(sim.PolicyController(mu, replan=0.2), Still(), scenario=slow)
    assert str(err.value) == (
        "replan period of μ* = 0.2 s: expected at least the truth "
        "model's dead_time = 0.3 s (a command takes effect only after it)"
    )
    assert (
        sim.simulate(
            sim.PolicyController(mu, replan=0.3), Still(), scenario=slow, seed=1
        ).decision_period
        == 0.3
    )
    with pytest.raises(ValueError, match="replan period of μ"):
        sim.check_decision_period(sim.PolicyController(mu, replan=0.05), sc)
    assert sim.check_decision_period(mu, sc) == 20


def test_binary_mu_flies_the_same_trajectory(tmp_path: Path, mu: uavtrack.Policy) -> None:
    """μ* from its binary through the no_std reader: the same trajectories as from the npz
    (same seeds; wind, gusts, noise, several runs and a replan period)."""
    path = tmp_path / "mu.bin"
    path.write_bytes(binary_of(mu))
    sc = sim.Scenario(
        duration=120.0,
        warmup=10.0,
        wind=(4.0, -1.0),
        wind_error_std=0.3,
        observation=targets.Observation(noise_std=2.0),
        truth=sim.TruthModel(gust_std=0.8),
    )
    for replan in (None, 0.5):
        a = sim.simulate_batch(
            sim.PolicyController(mu, replan=replan),
            targets.StochasticTarget(),
            scenario=sc,
            seed=4,
            runs=3,
        )
        b = sim.simulate_batch(
            sim.BinaryPolicyController(path, QUICK, replan=replan),
            targets.StochasticTarget(),
            scenario=sc,
            seed=4,
            runs=3,
        )
        for x, y in zip(a, b, strict=True):
            assert all(np.array_equal(v, y.columns()[k]) for k, v in x.columns().items())
            assert x.controller == y.controller and x.decision_period == y.decision_period
    # A path, the bytes or an open reader; the name and description say where it came from.
    data = path.read_bytes()
    for src in (str(path), data, _core_binary(data)):
        ctrl = sim.BinaryPolicyController(src, QUICK)
        assert ctrl.name == "μ*" and ctrl.period == 2.0 and not ctrl.game
    assert (
        "from the binary mu.bin (quick-stochastic, 225,000 states)"
        in sim.BinaryPolicyController(path, QUICK).describe()
    )


def _core_binary(data: bytes):
    from uavtrack import _core

    return _core.PolicyBinary(data)


def test_binary_gamma_draws_like_the_policy(gamma: uavtrack.Policy) -> None:
    """γ*'s mixed distributions are stored in units of 2⁻¹⁵: at every state the decoded
    distribution is within 2⁻¹⁵ of the policy's, and with the same uniforms the draws agree
    unless a uniform falls that close to a CDF boundary. On these seeds no draw does, so the
    trajectories are the same, bit for bit."""
    from uavtrack.policy.binary import PROB_UNIT

    ctrl = sim.BinaryPolicyController(binary_of(gamma), QUICK_GAME)
    assert ctrl.game and ctrl.name == "γ*"
    rng = np.random.default_rng(8)
    n = 4000
    zeta = np.column_stack(
        [
            rng.uniform(-200, 200, (n, 2)),
            rng.uniform(-4, 4, n),
            np.radians(rng.choice([-30.0, -15.0, 0.0, 15.0, 30.0], n)),
            rng.uniform(0, 14, n),
        ]
    )
    got, want = ctrl._decide(zeta), gamma.query(zeta)
    mixed = (want > 0).sum(axis=1) > 1
    assert mixed.sum() > 50 and np.abs(got - want).max() <= PROB_UNIT
    assert np.array_equal(got[~mixed], want[~mixed])
    sc = sim.Scenario(duration=300.0, warmup=10.0)
    a = sim.simulate_batch(gamma, targets.EvasiveTarget(gamma), scenario=sc, seed=2, runs=4)
    b = sim.simulate_batch(ctrl, targets.EvasiveTarget(gamma), scenario=sc, seed=2, runs=4)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.uav, y.uav) and np.array_equal(x.roll_command, y.roll_command)


def test_binary_refuses_a_config_it_was_not_solved_with(
    mu: uavtrack.Policy, gamma: uavtrack.Policy
) -> None:
    data = binary_of(mu)
    cases = [
        (
            QUICK_GAME,
            "binary bytes: 225,000 states; the config quick-game has 138,720 "
            "(17 × 17 × 12 × 5 × 8). Give the config the policy was solved with",
        ),
        (
            QUICK.with_overrides(
                {"uav": {"roll_commands_deg": [-40, -20, 0, 20, 40], "roll_step_deg": 20}}
            ),
            "binary bytes: roll commands [-30, -15, 0, 15, 30] deg; the config quick-stochastic "
            "has C = [-40, -20, 0, 20, 40] deg",
        ),
        (
            QUICK.with_overrides(
                {"grid": {"position": {"start": -245.0, "stop": 235.0, "step": 20.0}}}
            ),
            "binary bytes: its grid axes differ from those of the config quick-stochastic "
            "(states in cells of the config's grid decode as other cells of the binary). Give "
            "the config the policy was solved with",
        ),
    ]
    for config, message in cases:
        with pytest.raises(ValueError) as err:
            sim.BinaryPolicyController(data, config)
        assert str(err.value) == message
    # A game binary (mixed strategies) with a stochastic config of the same grid.
    same_grid = QUICK.with_overrides(
        {
            "grid": {
                "position": {"start": -192.0, "stop": 192.0, "step": 24.0},
                "speed": {"start": 0.0, "stop": 14.0, "step": 2.0},
            }
        }
    )
    assert same_grid.n_states == QUICK_GAME.n_states
    with pytest.raises(ValueError, match=r"has mixed strategies .* is a stochastic model"):
        sim.BinaryPolicyController(binary_of(gamma), same_grid)
    with pytest.raises(ValueError, match="expected a uavtrack Config"):
        sim.BinaryPolicyController(data, "quick-stochastic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="expected a file path, bytes"):
        sim.BinaryPolicyController(3, QUICK)  # type: ignore[arg-type]
    from uavtrack.exceptions import PolicyFileError, PolicyFormatError

    with pytest.raises(PolicyFormatError):
        sim.BinaryPolicyController(data[:-3], QUICK)
    with pytest.raises(PolicyFileError, match="cannot read policy binary"):
        sim.BinaryPolicyController("/nonexistent/mu.bin", QUICK)
    # A binary that opens but does not validate (the MIXED flag set on a stochastic one, CRC
    # recomputed) is refused when the controller is made, as flight code validates at boot.
    import zlib

    bad = bytearray(data)
    bad[12] |= 1
    bad[-4:] = (zlib.crc32(bytes(bad[:-4])) & 0xFFFFFFFF).to_bytes(4, "little")
    _core_binary(bytes(bad))  # opens
    with pytest.raises(PolicyFormatError, match="binary bytes: policy binary") as e:
        sim.BinaryPolicyController(bytes(bad), QUICK)
    assert e.value.kind in ("Corrupt", "MixedMissing", "BadCheckpoints", "BadMixedTable")


def test_rich_policies_t1_seven_commands(rich: uavtrack.Policy, rich_game: uavtrack.Policy) -> None:
    """T = 1 s, |C| = 7 and K = 30 (μ*; γ* with K = 3): the loop decides every T = 1 s by
    default or every replan, only commands of the seven are flown, the metrics count seven
    roll shares, and the binaries fly the same trajectories."""
    assert len(rich.commands) == 7 and rich.config.solver.horizon == 30
    sc = sim.Scenario(duration=90.0, warmup=10.0, wind=(3.0, 0.0))
    c7 = [-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]
    for pol, tgt in (
        (rich, targets.StochasticTarget()),
        (rich_game, targets.EvasiveTarget(rich_game)),
    ):
        tr = sim.simulate(pol, tgt, scenario=sc, seed=1)
        assert tr.decision_period == 1.0 and tr.commands_deg == tuple(c7)
        assert np.array_equal(decisions(tr), np.arange(0, tr.t.size - 1, 10))
        assert set(np.round(np.degrees(tr.roll_command), 6)) <= set(c7)
        m = tr.metrics()
        assert list(m.roll_shares) == ["-30", "-20", "-10", "0", "+10", "+20", "+30"]
        assert sum(m.roll_shares.values()) == pytest.approx(1.0)
        flown = sim.simulate(
            sim.BinaryPolicyController(binary_of(pol), pol.config), tgt, scenario=sc, seed=1
        )
        assert np.array_equal(flown.uav, tr.uav)
        fast = sim.simulate(sim.PolicyController(pol, replan=0.3), tgt, scenario=sc, seed=1)
        assert fast.decision_period == 0.3
        assert np.array_equal(decisions(fast), np.arange(0, fast.t.size - 1, 3))


def test_cli_simulate_binary_and_replan(
    tmp_path: Path, mu: uavtrack.Policy, capsys: pytest.CaptureFixture[str]
) -> None:
    """``simulate --policy FILE.bin --config FILE`` flies the binary (the same run CSV as the
    npz); ``--replan S`` decides every S seconds."""
    npz = mu.save(tmp_path / "mu.npz")
    mu.export(tmp_path / "mu.bin", format="bin")
    toml = tmp_path / "quick.toml"
    toml.write_text(QUICK.to_toml())
    common = ["--minutes", "0.5", "--warmup", "10", "--seed", "3", "--wind", "3", "--no-progress"]
    assert cli.main(["simulate", "--policy", str(npz), "-o", str(tmp_path / "a.csv"), *common]) == 0
    assert (
        cli.main(
            [
                "simulate",
                "--policy",
                str(tmp_path / "mu.bin"),
                "--config",
                str(toml),
                "-o",
                str(tmp_path / "b.csv"),
                *common,
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "μ* from the binary mu.bin" in out and "decided every 2 s" in out
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    assert (
        cli.main(
            [
                "simulate",
                "--policy",
                str(npz),
                "--replan",
                "0.5",
                "-o",
                str(tmp_path / "c.csv"),
                *common,
            ]
        )
        == 0
    )
    assert "μ* (replan 0.5 s)" in capsys.readouterr().out
    data = np.genfromtxt(tmp_path / "c.csv", delimiter=",", names=True)
    changes = data["t"][1:][np.diff(data["roll_command_deg"]) != 0]
    assert changes.size and np.allclose(np.round(changes / 0.5) * 0.5, changes)
    errors = [
        (["--policy", str(tmp_path / "mu.bin")], "a compact binary does not carry its config"),
        (["--policy", str(npz), "--preset", "quick-stochastic"], "no .bin policy given"),
        (["--baseline", "lgvf", "--replan", "1"], "--replan 1: only for a --policy"),
        (
            ["--policy", str(npz), "--replan", "0.25"],
            "replan period of μ* = 0.25 s: expected a whole multiple",
        ),
        (
            ["--policy", str(tmp_path / "mu.bin"), "--preset", "quick-game"],
            "138,720 (17 × 17 × 12 × 5 × 8)",
        ),
    ]
    for argv, message in errors:
        assert cli.main(["simulate", *argv, "-o", str(tmp_path / "x.csv"), *common]) == 2
        assert message in capsys.readouterr().err, message
    assert (
        cli.main(["simulate", "--policy", str(npz), "--replan", "0", "-o", str(tmp_path / "x.csv")])
        == 2
    )
    assert "expected a number > 0 (s)" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------------
# The truth-model interface, the observation seam and what is decided once (issue 21)


@dataclass(frozen=True)
class Wrapped:
    """A truth model of the test's own: the kinematic model's behaviour behind the interface,
    counting the aircraft it makes (the loop must fly it without knowing its type)."""

    inner: sim.TruthModel = QUIET
    dead_time: float = 0.1
    made: list[int] = field(default_factory=list)

    def describe(self) -> str:
        return "wrapped " + self.inner.describe()

    def make_aircraft(self, config, dt, uav, rngs, wind):
        self.made.append(uav.shape[0])
        return self.inner.make_aircraft(config, dt, uav, rngs, wind)

    def n_workers(self, runs: int) -> int:
        return 1

    def view(self, target, recorded, config):
        return self.inner.view(target, recorded, config)

    def trajectory_fields(self, recorded):
        return {"altitude": np.full(recorded["uav"].shape[:2], 170.0)}


def test_the_loop_flies_any_truth_model_through_its_interface(mu: uavtrack.Policy) -> None:
    """Both shipped truth models are sim.Truth; a model of one's own that only implements the
    interface flies the same runs as the model it wraps, and its extra fields reach the
    trajectory."""
    assert isinstance(sim.TruthModel(), sim.Truth) and isinstance(sim.JSBSimTruth(), sim.Truth)
    assert not isinstance(object(), sim.Truth)
    wrapped = Wrapped(dead_time=QUIET.dead_time)
    sc = sim.Scenario(duration=30.0, warmup=0.0, truth=QUIET)
    ref = sim.simulate_batch(mu, targets.StochasticTarget(), scenario=sc, seed=2, runs=3)
    got = sim.simulate_batch(
        mu, targets.StochasticTarget(), scenario=sc.with_(truth=wrapped), seed=2, runs=3
    )
    assert wrapped.made == [3]
    for a, b in zip(ref, got, strict=True):
        assert np.array_equal(a.uav, b.uav) and np.array_equal(a.g, b.g)
        assert a.altitude is None and b.altitude is not None and b.altitude.shape == b.t.shape
    with pytest.raises(ValueError, match=r"truth: expected a uavtrack\.sim\.TruthModel"):
        sim.Scenario(duration=90.0, truth=object())  # type: ignore[arg-type]


@dataclass(frozen=True, kw_only=True)
class Offset(sim.Observation):
    """An observation of the test's own: the controller sees the target 50 m east of where it
    is (the seam a camera and a tracker will use)."""

    def observer(self, rngs, n, log_dt):
        return OffsetObserver()


class OffsetObserver:
    def observe(self, i, track, uav):
        seen = track[:, i].copy()
        seen[:, 0] += 50.0
        return seen


class Recorder(sim.Controller):
    """Records what it is shown; flies wings level."""

    name = "recorder"
    period = 2.0

    def __init__(self) -> None:
        self.seen: list[np.ndarray] = []

    def __call__(self, inp):
        self.seen.append(inp.target.copy())
        return np.zeros(inp.uav.shape[0])


def test_what_the_controller_sees_comes_from_the_scenarios_observer() -> None:
    """The target states handed to the controller are the observer's, at every decision; the
    recorded target stays the truth."""
    ctrl = Recorder()
    sc = sim.Scenario(duration=10.0, warmup=0.0, observation=Offset())
    tr = sim.simulate(ctrl, targets.StochasticTarget(), scenario=sc, seed=3)
    assert len(ctrl.seen) == 5
    for k, seen in enumerate(ctrl.seen):
        true = tr.target[20 * k]
        assert seen[0, 0] == pytest.approx(true[0] + 50.0) and seen[0, 1] == true[1]
    # Observation's own observer gives what Observation.observe does.
    obs = sim.Observation(noise_std=2.0, velocity="track")
    track = np.cumsum(np.ones((2, 50, 4)), axis=1)
    rngs = [np.random.default_rng(k) for k in range(2)]
    noise = obs.noise([np.random.default_rng(k) for k in range(2)], 50)
    ob = obs.observer(rngs, 50, 0.1)
    last = None
    for i in (0, 20, 40):
        want = obs.observe(track, noise, i, 0.1, last)
        got = ob.observe(i, track, np.zeros((2, 4)))
        assert np.array_equal(got, want)
        last = want


def test_world_flight_and_wind_are_decided_once(mu: uavtrack.Policy) -> None:
    """The world: the scenario's config, else the first controller's with one, else the
    default preset (Scenario.in_world_of and world_config agree); a flight lasts its warm-up
    plus the minutes; a wind vector from speed and direction."""
    from uavtrack.config import DEFAULT_PRESET, load_preset

    base = sim.Scenario.flight(2.0, warmup=30.0)
    assert (base.duration, base.warmup, base.minutes) == (150.0, 30.0, 2.0)
    assert sim.Scenario.flight(1.5).duration == 60.0 + 90.0 == sim.flight_scenario(1.5).duration
    assert base.with_minutes(0.5).duration == 60.0
    assert sim.flight_scenario(0.5, base) == base.with_minutes(0.5)
    with pytest.raises(ValueError, match="minutes = 0"):
        base.with_minutes(0.0)
    lgvf = sim.LGVF()
    assert base.in_world_of([lgvf]) is base
    assert base.in_world_of([lgvf, mu]).config is mu.config
    assert base.in_world_of(mu).config is mu.config
    assert base.with_(config=QUICK_GAME).in_world_of(mu).config is QUICK_GAME
    assert sim.world_config([lgvf, mu], base) is mu.config
    assert sim.world_config([lgvf]) == load_preset(DEFAULT_PRESET)
    w = sim.wind_vector(3.0, 90.0)
    assert w[0] == pytest.approx(0.0, abs=1e-12) and w[1] == 3.0
    assert sim.wind_vector(4.5, 0.0) == (4.5, 0.0)


def test_the_parallel_module_imports_nothing_of_the_loop() -> None:
    """sim._parallel gets the batch function from sim.run, which imports it: no import of the
    loop runs in sim._parallel (only type-checking ones)."""
    import ast
    import inspect

    from uavtrack.sim import _parallel

    found = []

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and getattr(child.test, "id", "") == "TYPE_CHECKING":
                continue
            if isinstance(child, ast.ImportFrom) and child.module == "uavtrack.sim.run":
                found.append(child.lineno)
            visit(child)

    visit(ast.parse(inspect.getsource(_parallel)))
    assert found == []
