"""The JSBSim truth model (issue 13) on JSBSim's J3Cub: the autopilot, trim, frames, the roll
identification and its CSV, the closed loop, determinism and the errors. The Zagi flying wing
(the default aircraft since issue 23), the flown trim and the light-propeller aircraft:
tests/test_wing.py."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from uavtrack import model, sim
from uavtrack.cli import main
from uavtrack.config import load_preset
from uavtrack.identify.roll import identify_roll, roll_pairs, write_roll_csv
from uavtrack.sim.jsbsim import FDM_RATE_HZ

CFG = load_preset("j3cub-stochastic")
CUB = sim.JSBSimTruth(aircraft="J3Cub")
CALM = sim.JSBSimTruth(aircraft="J3Cub", turbulence_w20=0.0)


def test_shipped_aircraft() -> None:
    assert sim.DEFAULT_AIRCRAFT == "zagi" and "zagi" in sim.packaged_aircraft()
    assert "J3Cub" in sim.shipped_aircraft() and "c172p" in sim.shipped_aircraft()
    assert CUB.autopilot == sim.Autopilot()


@pytest.mark.parametrize("command", CFG.uav.roll_commands_deg)
def test_autopilot_holds_each_roll_command(command: float) -> None:
    """From level flight, each command of C is held within ±2° once settled (the last 4 s of
    a 10-s hold), in calm air, with a coordinated turn (small sideslip) at constant altitude."""
    r = sim.fly_commands([command], 10.0, config=CFG, truth=CALM)
    tail = slice(-4 * FDM_RATE_HZ, None)
    err = np.degrees(r["phi"][tail]) - command
    assert np.abs(err).max() <= 2.0, np.abs(err).max()
    assert np.degrees(np.abs(r["sideslip"][tail])).max() < 2.0
    assert np.abs(r["height"] - CFG.uav.altitude).max() < 3.0


def test_autopilot_holds_a_sustained_bank_in_turbulence() -> None:
    """Two minutes at the steepest bank of C, in the default turbulence, both ways: the roll
    stays near the command and the height and airspeed near the trim."""
    for c in (-30.0, 30.0):
        r = sim.fly_commands([c], 120.0, config=CFG, truth=CUB, seed=4)
        phi = np.degrees(r["phi"][10 * FDM_RATE_HZ :])
        assert abs(phi.mean() - c) < 1.0 and np.percentile(np.abs(phi - c), 95) < 3.0
        assert np.abs(r["height"] - CFG.uav.altitude).max() < 10.0
        assert abs(r["airspeed"].mean() - CFG.uav.airspeed) < 1.0
        assert 0.1 < r["airspeed"].std() < 2.0  # the turbulence is there, and held


def test_trim_holds_altitude_and_airspeed() -> None:
    r = sim.fly_commands([0.0], 60.0, config=CFG, truth=CALM)
    assert np.abs(r["height"] - CFG.uav.altitude).max() < 0.1
    assert np.abs(r["airspeed"] - CFG.uav.airspeed).max() < 0.1
    assert np.degrees(np.abs(r["phi"])).max() < 0.5
    # Another airspeed and altitude of the config: trimmed there.
    other = CFG.with_overrides({"uav": {"airspeed": 25.0, "altitude": 120.0}})
    r = sim.fly_commands([0.0], 30.0, config=other, truth=CALM)
    assert np.abs(r["height"] - 120.0).max() < 0.1
    assert np.abs(r["airspeed"] - 25.0).max() < 0.1


def test_a_left_bank_turns_left_as_in_the_kinematic_model() -> None:
    """Negative roll turns counter-clockwise (ψ grows) in both models, at about the rate of
    eq. (1); the aircraft moves along its heading (east at ψ = 0, north at ψ = π/2)."""
    for psi0 in (0.0, math.pi / 2):
        j = sim.fly_commands([-15.0, 15.0], 10.0, config=CFG, truth=CALM, psi=psi0)
        k = sim.fly(
            [[0.0, 0.0, psi0, 0.0]],
            [[math.radians(-15.0)] * 5 + [math.radians(15.0)] * 5],
            period=2.0,
            config=CFG,
        )
        half = 10 * FDM_RATE_HZ
        dj = j["psi"][half] - j["psi"][0]
        dk = k[0, 5, 2] - k[0, 0, 2]
        assert dj > 0 and dk > 0
        assert dj == pytest.approx(dk, rel=0.2)
        assert j["psi"][-1] - j["psi"][half] < 0
        # 0.5 s in, still almost straight: the displacement is along the heading.
        n = FDM_RATE_HZ // 2
        d = np.array([j["x"][n], j["y"][n]])
        assert d @ np.array([math.cos(psi0), math.sin(psi0)]) > 0.95 * np.linalg.norm(d)


def test_attitude_line_of_sight_is_the_flat_model_at_zero_pitch() -> None:
    rng = np.random.default_rng(3)
    n = 200
    uav = np.column_stack(
        [rng.uniform(-200, 200, (n, 2)), rng.uniform(-4, 4, n), rng.uniform(-0.6, 0.6, n)]
    )
    tgt = np.column_stack(
        [rng.uniform(-200, 200, (n, 2)), rng.uniform(-4, 4, n), rng.uniform(0, 15, n)]
    )
    zeta = model.relative_state(uav, tgt)
    az0, el0, rho0 = model.line_of_sight(zeta, CFG.uav.altitude)
    az, el, rho = sim.attitude_line_of_sight(
        uav[:, :2], tgt[:, :2], uav[:, 2], np.zeros(n), uav[:, 3], np.full(n, CFG.uav.altitude)
    )
    np.testing.assert_allclose(az, az0, atol=1e-9)
    np.testing.assert_allclose(el, el0, atol=1e-9)
    np.testing.assert_allclose(rho, rho0, atol=1e-9)
    np.testing.assert_allclose(
        sim.attitude_cost(az, el, rho, CFG), model.cost(zeta, CFG), rtol=1e-9
    )
    # Pitching the nose up moves a target ahead-and-below further down in the camera.
    _, up, _ = sim.attitude_line_of_sight([[0, 0]], [[100, 0]], [0.0], [0.2], [0.0], [170.0])
    _, lv, _ = sim.attitude_line_of_sight([[0, 0]], [[100, 0]], [0.0], [0.0], [0.0], [170.0])
    assert up[0] > lv[0]


def test_identified_csv_loads_into_a_library(tmp_path: Path) -> None:
    trials = identify_roll(CFG, truth=CUB, trials=2, seed=5)
    assert len(trials) == 2 * len(roll_pairs(CFG)) == 26
    path = write_roll_csv(tmp_path / "roll.csv", trials, header="test")
    cfg = CFG.with_overrides({"uav": {"roll_response": {"csv_path": str(path)}}})
    lib = model.roll_library(cfg)
    assert lib.steps == round(CFG.solver.period / CFG.roll_response.dt)
    c = list(CFG.uav.roll_commands_deg)
    for phi0, r in roll_pairs(CFG):
        tr = np.degrees(lib.trajectories(c.index(phi0), c.index(r)))
        assert tr.shape[0] == 2
        assert np.all(np.abs(tr[:, 0] - phi0) < 3.0)
        assert np.all(np.abs(tr[:, -1] - r) < 5.0)
    # The preset's committed library is one of these files.
    assert model.roll_library(CFG).trajectories(2, 3).shape[0] == 20


def test_identify_roll_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "roll.csv"
    assert (
        main(
            [
                "identify-roll",
                *("--preset", "j3cub-stochastic", "--aircraft", "J3Cub"),
                *("--trials", "1", "--seed", "2", "-o", str(out)),
            ]
        )
        == 0
    )
    text = out.read_text()
    assert text.startswith("# roll responses of JSBSim J3Cub")
    assert "trial,phi0_deg,r_deg,t_s,roll_deg" in text
    assert not list(tmp_path.glob("*.tmp*"))
    assert main(["identify-roll", "--aircraft", "no-such-plane", "-o", str(out)]) == 2
    assert "--aircraft: aircraft = 'no-such-plane': unknown aircraft" in capsys.readouterr().err
    assert main(["identify-roll", "-o", str(tmp_path / "nope" / "roll.csv")]) == 2


@pytest.fixture(scope="module")
def mu() -> sim.PolicyController:
    from uavtrack.solver import solve

    return sim.PolicyController(solve(CFG, progress=False))


def _scenario(minutes: float = 2.0, **kw: object) -> sim.Scenario:
    return sim.Scenario(
        duration=30.0 + 60.0 * minutes,
        warmup=30.0,
        truth=sim.JSBSimTruth(aircraft="J3Cub", **kw),
        config=CFG,
    )  # type: ignore[arg-type]


def test_closed_loop_keeps_the_target_in_the_field_of_regard(mu: sim.PolicyController) -> None:
    """μ* of the identified library, flown in JSBSim after the stochastic target: it stays in
    the field of regard after the warm-up, and the attitude and altitude are recorded."""
    tr = sim.simulate(mu, sim.StochasticTarget(), scenario=_scenario(2.0), seed=1)
    m = tr.metrics()
    assert m.for_share == 1.0 and m.lost_count == 0
    assert tr.pitch is not None and tr.sideslip is not None and tr.altitude is not None
    assert np.abs(tr.altitude - CFG.uav.altitude).max() < 10.0
    assert np.abs(np.degrees(tr.pitch)).max() < 20.0
    cols = [c for c, _ in tr.csv_columns]
    assert cols[-3:] == ["pitch_deg", "sideslip_deg", "altitude"]
    assert cols[: len(sim.RUN_CSV_COLUMNS)] == [c for c, _ in sim.RUN_CSV_COLUMNS]


def test_runs_are_deterministic_given_the_seed(mu: sim.PolicyController) -> None:
    sc = _scenario(0.5)
    a = sim.simulate_batch(mu, sim.StochasticTarget(), scenario=sc, seed=3, runs=2)
    b = sim.simulate_batch(
        mu, sim.StochasticTarget(), scenario=sc, seed=3, runs=[1, 0], parallel=False
    )
    for x, y in ((a[0], b[1]), (a[1], b[0])):
        for k, v in x.columns().items():
            assert np.array_equal(v, y.columns()[k]), k
    c = sim.simulate_batch(mu, sim.StochasticTarget(), scenario=sc, seed=4, runs=1)
    assert not np.array_equal(a[0].uav, c[0].uav)
    # The turbulence is seeded too: the same start with another turbulence seed differs.
    w = sim.fly_commands([0.0], 5.0, config=CFG, truth=CUB, seed=1)["airspeed"]
    assert np.array_equal(
        w, sim.fly_commands([0.0], 5.0, config=CFG, truth=CUB, seed=1)["airspeed"]
    )
    assert not np.array_equal(
        w, sim.fly_commands([0.0], 5.0, config=CFG, truth=CUB, seed=2)["airspeed"]
    )


def test_wind_drifts_the_aircraft_downwind() -> None:
    """The wind (w1, w2) blows towards +x, +y (east, north) as in the kinematic model."""
    for wind in ((6.0, 0.0), (0.0, -6.0)):
        r = sim.fly_commands(
            [0.0], 20.0, config=CFG, truth=CALM, wind=wind, psi=math.pi / 2 if wind[0] else 0.0
        )
        air = CFG.uav.airspeed * 20.0
        drift = np.array([r["x"][-1], r["y"][-1]]) - ([0.0, air] if wind[0] else [air, 0.0])
        assert drift == pytest.approx(np.array(wind) * 20.0, abs=3.0)


def test_unknown_aircraft_is_refused(tmp_path: Path) -> None:
    with pytest.raises(
        ValueError,
        match=r"aircraft = 'Cessna': unknown aircraft; expected "
        r"one shipped with uavtrack or jsbsim \(zagi, .*J3Cub.*\)",
    ):
        sim.JSBSimTruth(aircraft="Cessna")
    (tmp_path / "plane").mkdir()
    with pytest.raises(ValueError, match=r"the folder has no plane\.xml"):
        sim.JSBSimTruth(aircraft=str(tmp_path / "plane"))


def test_an_airspeed_the_aircraft_cannot_fly_is_refused() -> None:
    """At 16 m/s JSBSim's trim fails and so does ours: the error says what fails (the
    elevator's authority), names the aircraft's file and the config, and lists the airspeeds
    it holds among those tried."""
    slow = CFG.with_overrides({"uav": {"airspeed": 16.0}})
    with pytest.raises(
        ValueError,
        match=r"uav.airspeed = 16 m/s \(<j3cub-stochastic \+ overrides>\): "
        r"aircraft 'J3Cub' \(.*J3Cub\.xml\) cannot hold it in level flight at "
        r"uav.altitude = 170 m: elevator authority: .* expected an airspeed the aircraft can "
        r"hold: of .* it holds 20",
    ):
        sim.fly_commands([0.0], 1.0, config=slow, truth=CUB)


def test_cli_truth_model_jsbsim(
    tmp_path: Path, mu: sim.PolicyController, capsys: pytest.CaptureFixture[str]
) -> None:
    pol = tmp_path / "mu.npz"
    mu.policy.save(pol)
    out = tmp_path / "run.csv"
    assert (
        main(
            [
                "simulate",
                "--policy",
                str(pol),
                "--truth-model",
                "jsbsim",
                "--aircraft",
                "J3Cub",
                "--minutes",
                "0.5",
                "--warmup",
                "10",
                "--no-progress",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert out.read_text().splitlines()[0].endswith("pitch_deg,sideslip_deg,altitude")
    assert (
        main(
            [
                "simulate",
                "--policy",
                str(pol),
                "--aircraft",
                "c172p",
                "--minutes",
                "0.5",
                "-o",
                str(out),
            ]
        )
        == 2
    )
    assert "--aircraft c172p: only used with --truth-model jsbsim" in capsys.readouterr().err
    assert (
        main(
            [
                "simulate",
                "--policy",
                str(pol),
                "--truth-model",
                "jsbsim",
                "--aircraft",
                "c172p",
                "--minutes",
                "0.5",
                "-o",
                str(out),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "uav.airspeed = 22 m/s" in err and "'c172p' (" in err and ": stall: " in err
    assert (
        main(
            [
                "evaluate",
                "--policy",
                str(pol),
                "--baseline",
                "lgvf",
                "--truth-model",
                "jsbsim",
                "--aircraft",
                "J3Cub",
                "--runs",
                "2",
                "--minutes",
                "0.5",
                "--warmup",
                "10",
                "--wind",
                "0,6",
                "--no-progress",
                "-o",
                str(tmp_path / "ev"),
            ]
        )
        == 0
    )
    assert (tmp_path / "ev-paired.csv").is_file()


def test_an_airspeed_too_slow_for_a_sustained_bank_is_refused() -> None:
    """At 20 m/s the J3Cub trims but cannot hold its height in a sustained 30° bank: the run
    stops with an error naming the airspeed rather than flying on into the ground."""
    slow = CFG.with_overrides({"uav": {"airspeed": 20.0}})
    with pytest.raises(
        ValueError,
        match=r"uav.airspeed = 20 m/s: the aircraft fell to .* "
        r"could not hold uav.altitude = 170 m",
    ):
        sim.fly_commands([30.0], 180.0, config=slow, truth=CALM)
