"""The road-traffic workflow of docs/own-vehicle.md ("Your own vehicle"), end to end on the
quick grid: tracks → fit-target → a config including the fit over quick-road → solve → export →
evaluate of the binary against LGVF on a held-out replay, with the paired table."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import uavtrack
from uavtrack.cli import main


def test_tracks_to_a_flown_binary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    def cli(*args: str) -> str:
        assert main(list(args)) == 0, capsys.readouterr().err
        return capsys.readouterr().out

    for s in (11, 12, 13):
        cli(
            "target-track",
            "--target",
            "road",
            "--seed",
            str(s),
            "--minutes",
            "6",
            "-o",
            str(tmp_path / f"drive{s}.csv"),
        )
    fitted = [str(tmp_path / f"drive{s}.csv") for s in (11, 12)]
    out = cli(
        "fit-target",
        *fitted,
        "--period",
        "1",
        "--parts",
        "speed",
        "--bootstrap",
        "20",
        "-o",
        str(tmp_path / "my-target.toml"),
    )
    assert "σ_a" in out and "95 %" in out
    text = (tmp_path / "my-target.toml").read_text(encoding="utf-8")
    axis = re.search(r"#   (speed = \{[^}]*\})   # quick-stochastic", text)
    assert axis is not None
    (tmp_path / "my.toml").write_text(
        f'preset = "quick-road"\nname = "my-road"\ntarget = "my-target.toml"\n[grid]\n'
        f"{axis.group(1)}\n",
        encoding="utf-8",
    )
    cfg = uavtrack.load_config(tmp_path / "my.toml")
    base = uavtrack.load_preset("quick-road")
    assert cfg.target.accel_std != base.target.accel_std  # fitted
    assert cfg.target.turn_rate_peak_std == base.target.turn_rate_peak_std  # the preset's window
    assert cfg.solver.period == 1.0 and len(cfg.uav.roll_commands_deg) == 7
    cli(
        "solve",
        "--config",
        str(tmp_path / "my.toml"),
        "-o",
        str(tmp_path / "my.npz"),
        "--no-progress",
    )
    cli("export", str(tmp_path / "my.npz"), "--format", "bin", "-o", str(tmp_path / "my.bin"))
    out = cli(
        "evaluate",
        "--policy",
        str(tmp_path / "my.bin"),
        "--config",
        str(tmp_path / "my.toml"),
        "--baseline",
        "lgvf",
        "--standoff",
        "80",
        "--target",
        "replay",
        "--track",
        str(tmp_path / "drive13.csv"),
        "--runs",
        "3",
        "--minutes",
        "2",
        "--wind",
        "0,6",
        "-o",
        str(tmp_path / "ev"),
        "--no-progress",
    )
    assert "Paired differences (common random numbers)" in out
    assert re.search(r"μ\* \(bin\) − LGVF 80 m +0 ", out) and re.search(r"− LGVF 80 m +6 ", out)
    assert (tmp_path / "ev-paired.csv").read_text(encoding="utf-8").count("\n") == 3


def test_road_presets_load_and_quick_road_solves() -> None:
    road, quick = uavtrack.load_preset("road-stochastic"), uavtrack.load_preset("quick-road")
    assert road.n_states == 43_354_752 and quick.n_states == 315_000
    for cfg in (road, quick):
        assert cfg.solver.period == 1.0 and cfg.solver.horizon == 30
        assert cfg.uav.roll_commands_deg == (-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0)
        assert cfg.grid.speed.stop <= cfg.target.max_speed
    assert road.target == quick.target
    p = uavtrack.solve(quick, seed=1)
    assert p.mu.shape == (2, quick.n_states) and set(p.command_shares()) == {
        "-30",
        "-20",
        "-10",
        "+0",
        "+10",
        "+20",
        "+30",
    }
