"""Target-model identification (uavtrack.identify, ``uavtrack fit-target``, ``target-track``,
``plot target-fit``): parameters recovered from the model's own tracks, determinism, refused
tracks, the TOML a config includes, the commands and the figure."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

import uavtrack
from uavtrack import identify, model, plots, sim
from uavtrack.cli import main
from uavtrack.config import load_config
from uavtrack.exceptions import TrackFileError
from uavtrack.sim import targets

# Known parameters, away from the presets' (Table 4) so that nothing is recovered by default.
TRUE = {
    "max_speed": 15.0,
    "accel_std": 0.7,
    "turn_rate_peak_std": 0.4,
    "turn_rate_final_std": 0.08,
    "window_nu1": 0.2,
    "window_nu2": 0.6,
    "min_turn_radius": 5.0,
}
CONFIG = uavtrack.load_preset("quick-stochastic").with_overrides({"target": TRUE})
# Relative tolerances at 8 tracks of 20 minutes (3600 fitted holds of 2 s): about four standard
# deviations of each estimate, measured over 8 seeds of such data sets (sd: v̄ 0.03 %, σ_a
# 1.4 %, σ̄ 2.1 %, σ_f 1.9 %, ν1 2.2 %, ν2 3.0 %, ϱ < 0.01 %; the largest error seen 6.2 %, ν2).
# v̄ and ϱ are quantiles that sit on the model's atoms at the bounds, so they come out almost
# exact; the hold extraction adds at most 0.05 m/s to a boundary speed where the speed
# saturates inside a hold's last chords, hence 0.5 % rather than less.
TOLERANCE = {
    "max_speed": 0.005,
    "accel_std": 0.06,
    "turn_rate_peak_std": 0.08,
    "turn_rate_final_std": 0.08,
    "window_nu1": 0.09,
    "window_nu2": 0.12,
    "min_turn_radius": 0.005,
}
LOG_DT = 0.1


def model_tracks(
    n_tracks: int, minutes: float, seed: int = 7
) -> tuple[list[sim.Track], np.ndarray]:
    """Tracks of the stochastic target with CONFIG (2-s holds, sampled every 0.1 s), and the
    true states (N, n, 4)."""
    n = round(60 * minutes / LOG_DT) + 1
    rngs = [sim.run_streams(seed, r)["target"] for r in range(n_tracks)]
    states = targets.StochasticTarget(CONFIG).prepare(rngs, n, LOG_DT).track
    t = np.arange(n) * LOG_DT
    return [
        sim.Track.from_positions(t, s[:, 0], s[:, 1], source=f"<model track {k}>")
        for k, s in enumerate(states)
    ], states


@pytest.fixture(scope="module")
def recovery() -> tuple[identify.TargetFit, list[sim.Track]]:
    tracks, _ = model_tracks(8, 20.0)
    return identify.fit_target(tracks, period=2.0, bootstrap=0), tracks


@pytest.fixture(scope="module")
def drives(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two road drives of 4 minutes (plus the 60-s warm-up), written by target-track."""
    d = tmp_path_factory.mktemp("drives")
    out = []
    for seed in (101, 102):
        path = d / f"drive{seed}.csv"
        assert (
            main(
                [
                    "target-track",
                    "--target",
                    "road",
                    "--seed",
                    str(seed),
                    "--minutes",
                    "4",
                    "-o",
                    str(path),
                ]
            )
            == 0
        )
        out.append(path)
    return out


@pytest.fixture(scope="module")
def road_fit(drives: list[Path]) -> identify.TargetFit:
    return identify.fit_target(drives, period=2.0, bootstrap=20)


# ------------------------------------------------------------------------------------------------
# Recovery from the model's own tracks


def test_parameters_are_recovered_from_model_tracks(
    recovery: tuple[identify.TargetFit, list[sim.Track]],
) -> None:
    fit, _ = recovery
    assert fit.n_fit == 8 * 450 and fit.n_heldout == 8 * 150
    for key, want in TRUE.items():
        assert fit[key] == pytest.approx(want, rel=TOLERANCE[key]), key
    # The model fits its own data: small distances between predicted and held-out holds.
    assert max(fit.gof.values()) < 0.06, fit.gof


def test_holds_are_extracted_exactly_from_model_tracks() -> None:
    tracks, states = model_tracks(2, 10.0)
    m = round(2.0 / LOG_DT)
    for tr, s in zip(tracks, states, strict=True):
        h = identify.track_holds(tr, 2.0)
        n = h.n
        assert n == (s.shape[0] - 1) // m
        v0, v1 = s[: n * m : m, 3], s[m : n * m + 1 : m, 3]
        dpsi = s[m : n * m + 1 : m, 2] - s[: n * m : m, 2]
        # Exact but where the speed saturates inside the first or last two chords of a hold.
        assert np.median(np.abs(h.v0 - v0)) < 1e-6 and np.max(np.abs(h.v0 - v0)) < 0.05
        assert np.median(np.abs(h.v1 - v1)) < 1e-6 and np.max(np.abs(h.v1 - v1)) < 0.05
        assert np.median(np.abs(h.dpsi - dpsi)) < 1e-5 and np.max(np.abs(h.dpsi - dpsi)) < 0.005
        # dx, dy: the displacement in the start frame, as the model's sampler reports it.
        c, sn = np.cos(s[: n * m : m, 2]), np.sin(s[: n * m : m, 2])
        ex = s[m : n * m + 1 : m, 0] - s[: n * m : m, 0]
        ey = s[m : n * m + 1 : m, 1] - s[: n * m : m, 1]
        assert np.max(np.abs(h.dx - (c * ex + sn * ey))) < 0.05
        assert np.max(np.abs(h.dy - (-sn * ex + c * ey))) < 0.05
        assert np.array_equal(h.t0, tr.t[: n * m : m])


def test_window_is_the_models_turn_rate_std() -> None:
    nu = np.linspace(-0.1, 1.3, 301)
    t = CONFIG.target
    got = identify.window(
        nu, t.turn_rate_peak_std, t.turn_rate_final_std, t.window_nu1, t.window_nu2
    )
    assert np.allclose(got, model.turn_rate_std(nu, CONFIG), rtol=0, atol=1e-12)


def test_intervals_bracket_the_estimates_with_a_plausible_width() -> None:
    tracks, _ = model_tracks(4, 10.0, seed=3)
    fit = identify.fit_target(tracks, period=2.0, bootstrap=40, seed=5)
    for e in fit.estimates.values():
        assert e.low <= e.value <= e.high, e
    # σ_a: the censored-normal MLE has a standard error close to σ/√(2n) (few holds censored):
    # the 95 % interval should be about 3.9 of them wide.
    e = fit.estimates["accel_std"]
    se = e.value / math.sqrt(2 * e.holds)
    assert 0.5 * 3.92 * se < e.high - e.low < 2.0 * 3.92 * se
    assert fit.failed == 0 and fit.block == 15


def test_identification_is_deterministic() -> None:
    tracks, _ = model_tracks(2, 8.0, seed=11)
    a = identify.fit_target(tracks, bootstrap=15)
    b = identify.fit_target(tracks, bootstrap=15)
    assert a.to_toml() == b.to_toml() and a.table() == b.table()
    for k in TRUE:
        ea, eb = a.estimates[k], b.estimates[k]
        assert (ea.value, ea.low, ea.high) == (eb.value, eb.low, eb.high)
    assert a.gof == b.gof
    c = identify.fit_target(tracks, bootstrap=15, seed=1)
    assert c.values == a.values and c.estimates["accel_std"].low != a.estimates["accel_std"].low


def test_every_fourth_hold_is_held_out(
    recovery: tuple[identify.TargetFit, list[sim.Track]],
) -> None:
    fit, _ = recovery
    h = fit.holds
    assert np.array_equal(h.heldout, h.index % 4 == 3)
    assert h.n == fit.n_fit + fit.n_heldout
    obs = fit.observed()
    assert obs["dx"].size == fit.n_heldout
    pred = fit.predicted()
    assert pred["dx"].size == 20 * fit.n_heldout


# ------------------------------------------------------------------------------------------------
# Road traffic: the fit works, and says how badly the model describes it


def test_fit_of_road_drives(road_fit: identify.TargetFit) -> None:
    fit = road_fit
    v = fit.values
    assert 10.0 < v["max_speed"] <= 14.0  # speed limits up to 14 m/s
    assert 0 < v["window_nu1"] < v["window_nu2"] < 1
    assert 0 <= v["turn_rate_final_std"] <= v["turn_rate_peak_std"]
    assert 0 < v["min_turn_radius"] < 30.0  # 12-m turns, some taken from a standstill
    # Cars mostly drive straight: the observed heading change piles up at 0, which the
    # model's normal turn rate cannot reproduce.
    assert fit.gof["dpsi"] > 0.2 and fit.gof["dy"] > 0.2
    assert np.mean(np.abs(fit.holds.dpsi) < 1e-6) > 0.5


# ------------------------------------------------------------------------------------------------
# Bad tracks: refused with the file, the line and the reason


def _csv(path: Path, t: np.ndarray, x: np.ndarray, y: np.ndarray) -> Path:
    path.write_text(
        "t,x,y\n"
        + "".join(
            f"{a!r},{b!r},{c!r}\n"
            for a, b, c in zip(t.tolist(), x.tolist(), y.tolist(), strict=True)
        ),
        encoding="utf-8",
    )
    return path


def test_bad_tracks_are_refused_with_file_line_and_reason(tmp_path: Path) -> None:
    t = np.arange(101) * 0.1
    x, y = 5.0 * t, 0.1 * t * t
    short = _csv(tmp_path / "short.csv", t[:31], x[:31], y[:31])  # 3 s: one hold of 2 s
    with pytest.raises(
        TrackFileError,
        match=r"short.csv: line 32: the track ends at t = 3 s "
        r"after 3 s: 1 hold\(s\) of T = 2 s; at least two "
        r"holds \(4 s\) are needed",
    ):
        identify.fit_target([short])
    keep = np.r_[0:40, 45:101]
    gap = _csv(tmp_path / "gap.csv", t[keep], x[keep], y[keep])
    with pytest.raises(
        TrackFileError,
        match=r"gap.csv: line 42: a gap: t = 4.5 s comes 0.6 s "
        r"after the previous sample, 6× the median "
        r"interval 0.1 s \(at most 2.5× is accepted\)",
    ):
        identify.fit_target([gap])
    still = _csv(tmp_path / "still.csv", t, np.full(t.size, 3.0), np.full(t.size, -2.0))
    with pytest.raises(
        TrackFileError,
        match=r"still.csv: lines 2-102: the target never moves "
        r"\(every speed below 0.1 m/s\)",
    ):
        identify.fit_target([still])
    bad = tmp_path / "nan.csv"
    bad.write_text("t,x,y\n0,0,0\n0.1,nan,0\n", encoding="utf-8")
    with pytest.raises(
        TrackFileError,
        match=r"nan.csv: line 3, column 'x': 'nan'; expected a "
        r"finite value",
    ):
        identify.fit_target([bad])
    good = _csv(tmp_path / "good.csv", t, x, y)
    with pytest.raises(
        TrackFileError,
        match=r"good.csv: the period T = 0.25 s is not a whole multiple of the track's "
        r"sample interval dt = 0.1 s \(T/dt = 2.5\); choose a period that is \(e.g. "
        r"T = 0.2 s or 0.3 s\)$",
    ):
        identify.fit_target([good], period=0.25)
    with pytest.raises(
        TrackFileError,
        match=r"good.csv: the period T = 0.05 s is shorter than the track's sample interval "
        r"dt = 0.1 s; choose a period that is a whole multiple of dt \(e.g. T = 0.1 s or "
        r"0.2 s\)$",
    ):
        identify.fit_target([good], period=0.05)
    # The first bad file stops the fit, whichever its position.
    with pytest.raises(TrackFileError, match=r"still\.csv"):
        identify.fit_target([good, still])


def test_bad_track_objects_name_the_sample(tmp_path: Path) -> None:
    t = np.arange(101) * 0.1
    x = 5.0 * t
    x[17] = np.nan
    track = sim.Track(t, x, 0 * t, 0 * t, 0 * t, source="<mine>")
    with pytest.raises(
        TrackFileError,
        match=r"<mine>: sample 17 \(t = 1.7 s\): x = nan; "
        r"expected finite values",
    ):
        identify.fit_target([track])
    with pytest.raises(ValueError, match="tracks: int"):
        identify.fit_target([3])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="tracks: empty"):
        identify.fit_target([])


def test_irregular_times_are_resampled(tmp_path: Path) -> None:
    # Jittered times (within the gap limit) are resampled onto the median interval.
    rng = np.random.default_rng(0)
    t = np.arange(801) * 0.1 + rng.uniform(-0.02, 0.02, 801)
    t[0], t[-1] = 0.0, 80.0
    dist = 6.0 * t + 0.05 * t * t  # along a straight line, 0.1 m/s² from 6 m/s
    track = sim.Track.from_positions(t, dist * np.cos(0.3), dist * np.sin(0.3))
    h = identify.track_holds(track, 2.0)
    assert h.n == 40 and np.allclose(h.t0, np.arange(40) * 2.0)
    assert np.allclose(h.v0, 6.0 + 0.1 * h.t0, atol=0.01)
    assert np.allclose(h.accel, 0.1, atol=0.01) and np.allclose(h.dpsi, 0.0, atol=1e-9)


# ------------------------------------------------------------------------------------------------
# The TOML section, configs, apply


def test_written_toml_is_included_by_a_config(road_fit: identify.TargetFit, tmp_path: Path) -> None:
    fit = road_fit
    path = fit.write(tmp_path / "fit.toml")
    text = path.read_text(encoding="utf-8")
    table = tomllib.loads(text)
    assert set(table) == {"target"}
    assert table["target"] == fit.config_overrides()["target"]
    for e in fit.estimates.values():
        assert f"{e.key} = " in text and f"{e.holds} holds" in text
    assert f"{fit.n_fit} fitted, {fit.n_heldout} held out" in text
    assert "[solver] period = 2" in text
    axis = fit.speed_axis(3.0, below=18.0)
    assert f"speed = {{ start = 0.0, stop = {axis['stop']!r}, step = 3.0 }}" in text
    cfg_file = tmp_path / "road.toml"
    cfg_file.write_text(
        'preset = "quick-stochastic"\ntarget = "fit.toml"\n[grid]\n'
        f"speed = {{ start = 0.0, stop = {axis['stop']!r}, step = 3.0 }}\n",
        encoding="utf-8",
    )
    cfg = load_config(cfg_file)
    assert cfg == fit.apply(uavtrack.load_preset("quick-stochastic"))
    assert cfg.target.max_speed == fit.config_overrides()["target"]["max_speed"]
    assert cfg.target.max_accel == uavtrack.load_preset("quick-stochastic").target.max_accel
    # Without the speed axis the preset's W (up to 15 m/s) tops above the fitted v̄.
    cfg_file.write_text('preset = "quick-stochastic"\ntarget = "fit.toml"\n', encoding="utf-8")
    with pytest.raises(uavtrack.ConfigError, match="above the target's max speed"):
        load_config(cfg_file)


def test_speed_part_keeps_the_including_configs_turn_rate_window(
    road_fit: identify.TargetFit, tmp_path: Path
) -> None:
    fit = road_fit
    path = fit.write(tmp_path / "speed.toml", parts="speed")
    table = tomllib.loads(path.read_text(encoding="utf-8"))["target"]
    assert set(table) == {"max_speed", "accel_std", "min_turn_radius"}
    assert table == fit.config_overrides("speed")["target"]
    text = path.read_text(encoding="utf-8")
    assert "# turn_rate_peak_std = " in text and "the speed part" in text  # kept as comments
    base = uavtrack.load_preset("quick-stochastic")
    cfg = fit.apply(base, parts="speed")
    assert cfg.target.accel_std == table["accel_std"]
    assert cfg.target.turn_rate_peak_std == base.target.turn_rate_peak_std
    assert (cfg.target.window_nu1, cfg.target.window_nu2) == (
        base.target.window_nu1,
        base.target.window_nu2,
    )
    with pytest.raises(ValueError, match="parts = 'turn': expected one of 'all', 'speed'"):
        fit.to_toml("turn")


def test_apply_checks_the_period(road_fit: identify.TargetFit) -> None:
    game = uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"period": 1.0}})
    with pytest.raises(
        ValueError,
        match=r"solver.period = 1 s, but the target model was "
        r"fitted with holds of T = 2 s",
    ):
        road_fit.apply(game)
    cfg = road_fit.model_config()
    assert cfg.solver.period == 2.0 and cfg.grid.speed.stop <= cfg.target.max_speed


def test_table_lists_estimates_intervals_and_holds(road_fit: identify.TargetFit) -> None:
    text = road_fit.table()
    for e in road_fit.estimates.values():
        assert e.key in text and str(e.holds) in text
    assert "95 % intervals: moving-block bootstrap over holds, 20 replicates" in text
    assert "goodness of fit" in text and "n/a" not in text
    nothing = identify.fit_target([road_fit.sources[0]], bootstrap=0)
    assert "n/a" in nothing.table() and "no intervals" in nothing.table()
    assert all(math.isnan(e.low) for e in nothing.estimates.values())


# ------------------------------------------------------------------------------------------------
# The commands and the figure


def test_target_track_is_what_a_run_with_that_seed_meets(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for target, model_ in (
        ("road", targets.RoadTarget()),
        ("stochastic", targets.StochasticTarget()),
    ):
        out = tmp_path / f"{target}.csv"
        assert (
            main(
                [
                    "target-track",
                    "--target",
                    target,
                    "--seed",
                    "5",
                    "--run",
                    "2",
                    "--minutes",
                    "0.5",
                    "--warmup",
                    "10",
                    "-o",
                    str(out),
                ]
            )
            == 0
        )
        assert f"wrote {out} (401 rows, every 0.1 s, 40 s)" in capsys.readouterr().out
        tr = targets.read_track_csv(out)
        run = sim.simulate(
            sim.ConstantBank(-15.0),
            model_,
            scenario=sim.Scenario(duration=40.0, warmup=10.0),
            seed=5,
            run=2,
        )
        assert np.array_equal(tr.t, run.t)
        assert np.array_equal(tr.x, run.target[:, 0]) and np.array_equal(tr.y, run.target[:, 1])


def test_target_track_option_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(
            [
                "target-track",
                "--target",
                "road",
                "--preset",
                "paper-game",
                "-o",
                str(tmp_path / "x.csv"),
            ]
        )
        == 2
    )
    assert "only used with --target stochastic" in capsys.readouterr().err
    assert main(["target-track", "--target", "evasive", "-o", str(tmp_path / "x.csv")]) == 2


def test_fit_target_command(
    drives: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fit.toml"
    assert (
        main(
            ["fit-target", *map(str, drives), "--period", "2", "--bootstrap", "10", "-o", str(out)]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "95 % interval" in text and "holds" in text and f"wrote {out}" in text
    for key in TRUE:
        assert key in text
    assert tomllib.loads(out.read_text(encoding="utf-8"))["target"]["max_speed"] > 0
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y\n0,0,0\n0.1,1,0\n0.2,2,0\n", encoding="utf-8")
    assert main(["fit-target", str(bad)]) == 2
    assert "bad.csv: line 4: the track ends" in capsys.readouterr().err


def test_plot_target_fit_command(
    drives: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fit.png"
    assert main(["plot", "target-fit", *map(str, drives), "--period", "2", "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    img = imread(out)
    assert img.shape[:2] == (660, 840) and float(img[..., :3].std()) > 0.05


def test_figure_has_the_panels(road_fit: identify.TargetFit) -> None:
    fig = plots.target_fit(road_fit)
    axes = fig.axes
    assert len(axes) == 4
    titles = [ax.get_title() for ax in axes[:3]]
    assert titles[0].startswith("dx, along the start heading")
    assert titles[1].startswith("dy, to the start heading's left")
    assert titles[2].startswith("heading change")
    for ax, key in zip(axes[:3], ("dx", "dy", "dpsi"), strict=True):
        assert f"KS distance {road_fit.gof[key]:.3f}" in ax.get_title()
        assert len(ax.lines) == 3 and ax.get_xlabel() == "fitted model"
    assert not axes[3].axison and "v̄" in axes[3].texts[0].get_text()


def test_package_exports_fit_target_lazily() -> None:
    import subprocess
    import sys

    assert uavtrack.fit_target is identify.fit_target and uavtrack.TargetFit is identify.TargetFit
    code = (
        "import sys, uavtrack; assert not [m for m in sys.modules if m.startswith("
        "'uavtrack.sim') or m == 'uavtrack.identify']; uavtrack.fit_target; "
        "assert 'uavtrack.identify' in sys.modules"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
