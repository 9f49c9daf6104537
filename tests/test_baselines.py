"""Baselines (LGVF standoff tracking, constant-bank orbit, the standoff sweep) and the
multi-run evaluation: its tables, CSV and JSON files and the ``uavtrack evaluate`` command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import uavtrack
from quick import QUICK
from uavtrack import cli, sim
from uavtrack._utils.progress import Progress
from uavtrack.evaluate import evaluate
from uavtrack.sim import LGVF, ConstantBank, standoff_sweep, targets

QUIET = sim.TruthModel(roll_noise_deg=0.0, airspeed_std=0.0)


class Still(targets.TargetModel):
    name = "still"

    def prepare(self, rngs, n, log_dt):
        return targets.TargetBatch(np.zeros((len(rngs), n, 4)))


def straight_track(speed: float, seconds: float) -> targets.Track:
    t = np.arange(0.0, seconds + 1.0, 1.0)
    return targets.Track.from_positions(t, speed * t, 0.0 * t)


def test_lgvf_converges_to_a_counter_clockwise_standoff_orbit() -> None:
    sc = sim.Scenario(duration=240.0, warmup=0.0, truth=QUIET)
    for rd in (80.0, 150.0):
        tr = sim.simulate(LGVF(rd), Still(), scenario=sc, seed=1)
        late = tr.t > 150
        assert np.abs(tr.rho[late] - rd).max() < 3.0
        # Counter-clockwise: the target on the left, the heading turning left.
        assert np.all(tr.azimuth[late] < 0)
        assert np.all(np.diff(np.unwrap(tr.uav[late, 2])) > 0)
        # Steady bank of the orbit: tan φ = s² / (α_g r_d).
        bank = -math.atan(QUICK.uav.airspeed**2 / (QUICK.uav.gravity * rd))
        assert np.median(tr.uav[late, 3]) == pytest.approx(bank, abs=math.radians(1.0))


def test_lgvf_follows_a_moving_target_in_wind() -> None:
    sc = sim.Scenario(duration=300.0, warmup=0.0, wind=(3.0, 2.0), truth=QUIET)
    tr = sim.simulate(
        LGVF(150.0), targets.ReplayTarget(straight_track(8.0, 300.0)), scenario=sc, seed=2
    )
    late = tr.t > 100
    assert abs(tr.rho[late].mean() - 150.0) < 25.0
    assert tr.in_for[late].mean() > 0.95
    roll = tr.roll_command
    assert np.abs(roll).max() <= math.radians(30.0) + 1e-12
    steps = np.abs(np.diff(roll[::2]))  # decisions every 0.2 s = 2 samples
    assert steps.max() <= math.radians(25.0) * 0.2 + 1e-12


def test_constant_bank_orbit_radius() -> None:
    sc = sim.Scenario(duration=60.0, warmup=0.0, truth=sim.TruthModel.planning())
    tr = sim.simulate(ConstantBank(-15.0), Still(), scenario=sc, seed=1)
    assert np.all(tr.roll_command == math.radians(-15.0))
    late = tr.t > 10
    x, y = tr.uav[late, 0], tr.uav[late, 1]
    # Least-squares circle: x² + y² + D x + E y + F = 0.
    d, e, _f = np.linalg.lstsq(
        np.column_stack([x, y, np.ones_like(x)]), -(x * x + y * y), rcond=None
    )[0]
    r = np.hypot(x + d / 2, y + e / 2)
    want = QUICK.uav.airspeed**2 / (QUICK.uav.gravity * math.tan(math.radians(15.0)))
    assert np.allclose(r, want, rtol=1e-2)
    with pytest.raises(ValueError, match="bank_deg = 95"):
        ConstantBank(95.0)
    with pytest.raises(ValueError, match="standoff = -1"):
        LGVF(-1.0)


def test_standoff_sweep_picks_the_lowest_mean_cost() -> None:
    sc = sim.Scenario(duration=90.0, warmup=30.0)
    res = standoff_sweep(radii=(90.0, 300.0), runs=2, minutes=1.0, scenario=sc)
    assert res.radii == (90.0, 300.0)
    assert res.best == 90.0 and res.g_mean[0] < res.g_mean[1]
    assert res.minutes == pytest.approx(1.0)
    assert "← chosen" in res.table()
    with pytest.raises(ValueError, match="radii"):
        standoff_sweep(radii=(), runs=1)


def test_baseline_and_sweep_arguments_name_the_argument_and_unit() -> None:
    cases = [
        (
            lambda: LGVF(max_roll_deg=95.0),
            "max_roll_deg = 95.0: expected a finite number in (0, 90) (deg)",
        ),
        (lambda: LGVF(gain=0), "gain = 0: expected a finite number > 0 (1/s)"),
        (lambda: LGVF(period=float("nan")), "period = nan: expected a finite number > 0 (s)"),
        (
            lambda: LGVF(max_roll_rate_deg=-5),
            "max_roll_rate_deg = -5: expected a finite number > 0 (deg/s)",
        ),
        (lambda: ConstantBank(-90), "bank_deg = -90: expected a finite number in (-90, 90) (deg)"),
        (lambda: ConstantBank(period=0), "period = 0: expected a finite number > 0 (s)"),
        (
            lambda: standoff_sweep(radii=(100.0, -50.0)),
            "radii = (100.0, -50.0): expected a non-empty list of finite numbers > 0 (m)",
        ),
        (lambda: standoff_sweep(runs=1.5), "runs = 1.5: expected an integer >= 1"),
        (lambda: standoff_sweep(minutes=-1), "minutes = -1: expected a finite number > 0 (min)"),
        (lambda: standoff_sweep(seed=-1), "seed = -1: expected an integer in [0, 2**64)"),
    ]
    for make, message in cases:
        with pytest.raises(ValueError) as err:
            make()
        assert str(err.value) == message
    # Converted once: ints become floats, the name and description unchanged.
    assert LGVF(120).standoff == 120.0 and LGVF(120).name == "LGVF 120 m"
    assert ConstantBank(-15).name == "orbit -15°" and ConstantBank(-15).period == 2.0


def test_evaluate_arguments_name_the_argument_and_unit() -> None:
    lgvf = LGVF()
    cases = [
        (
            {"winds": (3.0, -1.0)},
            "winds = (3.0, -1.0): expected a non-empty list of finite numbers >= 0 (m/s)",
        ),
        (
            {"winds": [float("nan")]},
            "winds = [nan]: expected a non-empty list of finite numbers >= 0 (m/s)",
        ),
        ({"winds": ()}, "winds = (): expected a non-empty list of finite numbers >= 0 (m/s)"),
        (
            {"wind_direction_deg": float("inf")},
            "wind_direction_deg = inf: expected a finite number (deg)",
        ),
        ({"minutes": 0}, "minutes = 0: expected a finite number > 0 (min)"),
        ({"runs": True}, "runs = True: expected an integer >= 1"),
        ({"batch_size": 0}, "batch_size = 0: expected an integer >= 1 (runs)"),
        ({"seed": 2**64}, "seed = 18446744073709551616: expected an integer in [0, 2**64)"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError) as err:
            evaluate([lgvf], Still(), **kwargs)
        assert str(err.value) == message


def test_evaluate_tables_and_files(
    tmp_path: Path, mu: uavtrack.Policy, gamma: uavtrack.Policy
) -> None:
    sc = sim.Scenario(duration=90.0, warmup=30.0)
    ev = evaluate(
        [mu, gamma, LGVF(120.0), ConstantBank(-15.0)],
        targets.StochasticTarget(),
        minutes=1.0,
        runs=2,
        winds=(0.0, 4.5),
        seed=3,
        scenario=sc,
    )
    assert ev.controllers == ["μ*", "γ*", "LGVF 120 m", "orbit -15°"]
    assert len(ev.records) == 4 * 2 * 2
    assert all(r.metrics.samples == 600 for r in ev.records)
    text = ev.tables()
    assert text.startswith("Table 7-style: ")
    assert text.count("Tables 8/9-style") == 4
    assert "avg g(ζ)" in text and "lost sight" in text and "roll -15°" in text
    assert "4.5 m/s" in text and " ± " in text
    # Same seeds: the per-run statistics are reproducible.
    again = evaluate(
        [mu], targets.StochasticTarget(), minutes=1.0, runs=2, winds=(0.0, 4.5), seed=3, scenario=sc
    )
    assert [r.metrics for r in again.records] == [r.metrics for r in ev.records[:4]]
    csv_path = ev.to_csv(tmp_path / "ev.csv")
    lines = csv_path.read_text().splitlines()
    assert lines[0] == "controller,wind_mps,statistic,unit,mean,sd,runs"
    assert len(lines) == 1 + 4 * 2 * len(ev.statistics)
    data = json.loads(ev.to_json(tmp_path / "ev.json").read_text())
    assert data["format"] == "uavtrack-evaluation" and len(data["records"]) == 16
    g = next(
        r
        for r in data["summary"]
        if r["controller"] == "μ*" and r["wind_mps"] == 4.5 and r["statistic"] == "g_mean"
    )
    runs = [
        r["g_mean"] for r in data["records"] if r["controller"] == "μ*" and r["wind_mps"] == 4.5
    ]
    assert g["mean"] == pytest.approx(np.mean(runs)) and g["runs"] == 2
    assert not list(tmp_path.glob(".*tmp"))
    with pytest.raises(ValueError, match="a wind speed is repeated"):
        evaluate([mu], Still(), winds=(3.0, 3.0), runs=1, minutes=1.0)
    with pytest.raises(ValueError, match="runs = 0"):
        evaluate([mu], Still(), runs=0)


def test_progress_line(capsys: pytest.CaptureFixture[str]) -> None:
    bar = Progress("evaluate", True)
    for f in np.linspace(0, 1, 50):
        bar.update(float(f), "μ*")
    bar.finish()
    err = capsys.readouterr().err.splitlines()
    assert 2 <= len(err) <= 12 and "100.0 %" in err[-1] and "ETA" in err[-1]
    Progress("x", False).update(0.5)
    assert capsys.readouterr().err == ""


def test_cli_evaluate(
    tmp_path: Path, mu: uavtrack.Policy, gamma: uavtrack.Policy, capsys: pytest.CaptureFixture[str]
) -> None:
    a = mu.save(tmp_path / "mu.npz")
    b = gamma.save(tmp_path / "gamma.npz")
    prefix = tmp_path / "res"
    argv = [
        "evaluate",
        "--policy",
        str(a),
        "--policy",
        str(b),
        "--baseline",
        "lgvf",
        "--target",
        "evasive",
        "--minutes",
        "0.5",
        "--warmup",
        "10",
        "--runs",
        "2",
        "--wind",
        "0,3",
        "-o",
        str(prefix),
        "--no-progress",
    ]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "Table 7-style: evasive" in out and out.count("Tables 8/9-style") == 3
    assert (tmp_path / "res.csv").is_file() and (tmp_path / "res.json").is_file()
    data = json.loads((tmp_path / "res.json").read_text())
    assert [c["name"] for c in data["controllers"]] == ["μ*", "γ*", "LGVF 100 m"]
    assert (
        cli.main(
            [
                "evaluate",
                "--baseline",
                "lgvf",
                "--standoff",
                "auto",
                "--minutes",
                "0.5",
                "--warmup",
                "10",
                "--runs",
                "1",
                "-o",
                str(prefix),
                "--no-progress",
            ]
        )
        == 0
    )
    assert "LGVF standoff sweep" in capsys.readouterr().out
    assert cli.main(["evaluate", "-o", str(prefix)]) == 2
    assert "at least one --policy" in capsys.readouterr().err
    assert cli.main(["evaluate", "--baseline", "orbit", "--wind", "0,x"]) == 2
    assert "comma-separated numbers" in capsys.readouterr().err
    assert (
        cli.main(
            [
                "evaluate",
                "--baseline",
                "orbit",
                "--target",
                "replay",
                "--track",
                str(tmp_path / "none.csv"),
            ]
        )
        == 2
    )
    assert "cannot open the track file" in capsys.readouterr().err
    assert (
        cli.main(["evaluate", "--baseline", "orbit", "-o", str(tmp_path / "no" / "dir" / "x")]) == 2
    )
    assert "does not exist" in capsys.readouterr().err


def test_evaluate_records_replan_periods_and_checks_them_first(mu: uavtrack.Policy) -> None:
    """Policies flown from their tables or binary, with a replan period: the settings record
    each controller's decision period (policies: hold T and replan period S), the roles pair
    the policies with the baselines, and a bad period is refused before anything is flown."""
    from uavtrack.policy.binary import encode

    sc = sim.Scenario(duration=40.0, warmup=10.0)
    binary = sim.BinaryPolicyController(encode(mu)[0], QUICK, replan=1.0)
    ev = evaluate(
        [sim.PolicyController(mu, replan=1.0), binary, LGVF()],
        targets.StochasticTarget(),
        minutes=0.5,
        runs=2,
        seed=3,
        scenario=sc,
    )
    assert ev.controllers == ["μ* (replan 1 s)", "μ* (replan 1 s) (bin)", "LGVF 100 m"]
    assert ev.roles == ["policy", "policy", "baseline"]
    assert ev.settings["decision_period_s"] == {
        "μ* (replan 1 s)": 1.0,
        "μ* (replan 1 s) (bin)": 1.0,
        "LGVF 100 m": 0.2,
    }
    pols = ev.settings["policies"]
    assert [(p["hold_s"], p["replan_s"]) for p in pols] == [(2.0, 1.0), (2.0, 1.0)]
    assert pols[1]["binary"] == "bytes" and "binary" not in pols[0]
    assert ev.runs_of("μ* (replan 1 s)", 0.0) == ev.runs_of("μ* (replan 1 s) (bin)", 0.0)
    assert "replan every 1 s" in ev.descriptions[0]
    calls: list[float] = []

    class Spy(ConstantBank):
        def __call__(self, inp):
            calls.append(inp.t)
            return super().__call__(inp)

    with pytest.raises(ValueError, match=r"replan period of μ\* = 0\.15 s: expected a whole"):
        evaluate(
            [Spy(-15.0), sim.PolicyController(mu, replan=0.15)],
            Still(),
            minutes=0.5,
            runs=1,
            scenario=sc,
        )
    assert calls == []  # refused before the first controller flew


def test_cli_evaluate_labels(
    tmp_path: Path, mu: uavtrack.Policy, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--label`` names each ``--policy`` as given, in order (a binary without "(bin)", a
    re-planned policy without "(replan S s)"), in the tables, the paired rows and the JSON, so
    evaluations can be paired by name; a wrong count, a repeat or an empty name is refused."""
    npz = mu.save(tmp_path / "mu.npz")
    mu.export(tmp_path / "mu.bin", format="bin")
    toml = tmp_path / "quick.toml"
    toml.write_text(QUICK.to_toml())
    prefix = tmp_path / "lab"
    common = ["--minutes", "0.5", "--warmup", "10", "--runs", "2", "--wind", "0,3"]
    common += ["--baseline", "lgvf", "--no-progress", "--config", str(toml), "-o", str(prefix)]
    pols = ["--policy", str(npz), "--policy", str(tmp_path / "mu.bin")]
    labels = ["--label", "npz every 1 s", "--label", "onboard"]
    assert cli.main(["evaluate", *pols, *labels, "--replan", "1", *common]) == 0
    out = capsys.readouterr().out
    assert "onboard − LGVF 100 m" in out and "npz every 1 s − LGVF 100 m" in out
    data = json.loads((tmp_path / "lab.json").read_text())
    assert [c["name"] for c in data["controllers"]] == ["npz every 1 s", "onboard", "LGVF 100 m"]
    g = {(r["controller"], r["wind_mps"], r["run"]): r["g_mean"] for r in data["records"]}
    assert g["npz every 1 s", 3, 1] == g["onboard", 3, 1]  # the binary flies the npz's decisions
    for bad, why in [
        (["--label", "A"], "1 given for 2 --policy"),
        (["--label", "A", "--label", "A"], "'A': given twice"),
        (["--label", "A", "--label", " "], "' ': expected a non-empty name"),
    ]:
        assert cli.main(["evaluate", *pols, *bad, *common]) == 2
        assert why in capsys.readouterr().err
