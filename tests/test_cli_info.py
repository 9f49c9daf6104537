"""The command-line interface: ``info`` output, config errors and the ``run`` wiring."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest

from uavtrack import __version__, cli
from uavtrack.config import Config, load_preset


def test_info_paper_stochastic(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["info", "--preset", "paper-stochastic"]) == 0
    out = capsys.readouterr().out
    assert "states: 34,838,640" in out
    cfg = load_preset("paper-stochastic")
    assert f"digest: {cfg.digest()}" in out
    # The TOML part loads back to the same config.
    toml_part = out.split("\n\nζ ")[0]
    assert Config.from_dict(tomllib.loads(toml_part)) == cfg
    table = [line for line in out.splitlines() if line.startswith("ζ")]
    assert len(table) == 6
    assert table[3].split()[:8] == ["ζ3", "heading", "Ψ", "24", "0", "345", "15", "deg"]
    assert table[3].split()[-1] == "yes"


def test_info_default_preset(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["info"]) == 0
    assert "states: 225,000" in capsys.readouterr().out


def test_info_config_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "my.toml"
    path.write_text('preset = "quick-game"\n[uav]\naltitude = 150\n', encoding="utf-8")
    assert cli.main(["info", "--config", str(path)]) == 0
    out = capsys.readouterr().out
    assert "states: 138,720" in out
    assert "altitude = 150.0" in out
    assert str(path) in out


def test_info_bad_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.toml"
    path.write_text('preset = "quick-game"\n[solver]\nhorizon = 0\n', encoding="utf-8")
    assert cli.main(["info", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uavtrack: error: ")
    assert "solver.horizon = 0" in err and str(path) in err
    assert "Traceback" not in err


def test_info_missing_file_and_unknown_preset(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["info", "--config", str(tmp_path / "nope.toml")]) == 2
    assert "uavtrack: error: " in capsys.readouterr().err
    assert cli.main(["info", "--preset", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uavtrack: error: ") and "paper-stochastic" in err


def test_preset_and_config_exclusive(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["info", "--preset", "paper-game", "--config", "x.toml"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_no_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main([]) == 2
    assert "usage" in capsys.readouterr().err


def test_run_calls_main_job(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    calls: list[dict[str, Any]] = []

    def run_job(
        config: Config, *, model_draws: int, seed: int | None, stream: Any, folder: Any
    ) -> int:
        calls.append({"config": config, "model_draws": model_draws, "seed": seed, "folder": folder})
        stream.write("job done\n")
        return 7  # the exit status is 0 whatever the job returns

    monkeypatch.setattr("uavtrack.job.run_job", run_job)
    assert cli.main(["run", "--preset", "quick-game"]) == 0
    assert calls[-1]["model_draws"] == 2000 and calls[-1]["seed"] is None  # the config's
    assert calls[-1]["config"] == load_preset("quick-game")
    out = capsys.readouterr().out
    assert "states: 138,720" in out and out.endswith("job done\n")
    assert cli.main(["run", "--model-draws", "5", "--seed", "9"]) == 0
    assert (calls[-1]["model_draws"], calls[-1]["seed"]) == (5, 9)
    assert calls[-1]["config"].name == "quick-stochastic"
    assert calls[-1]["folder"] == "out"
    assert cli.main(["run", "--no-files"]) == 0 and calls[-1]["folder"] is None
    assert cli.main(["run", "--model-draws", "0"]) == 2
    capsys.readouterr()
    # --samples, the old name of --model-draws, still works, hidden, with a warning.
    assert cli.main(["run", "--samples", "6"]) == 0 and calls[-1]["model_draws"] == 6
    assert "--samples is deprecated; use --model-draws" in capsys.readouterr().err
    assert cli.main(["run", "--samples", "0"]) == 2
    assert cli.main(["run", "--help"]) == 0
    assert "--samples" not in capsys.readouterr().out


def test_python_dash_m() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "uavtrack", "info", "--preset", "paper-game"],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert "states: 9,032,640" in proc.stdout


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"uavtrack {__version__}"


def test_simulate_and_evaluate_help_name_the_new_options(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """--replan, the .bin policy's --preset/--config and (evaluate) --spread are documented;
    --help imports no simulator."""
    before = set(sys.modules)
    for name in ("simulate", "evaluate"):
        assert cli.main([name, "--help"]) == 0
        text = " ".join(capsys.readouterr().out.split())
        assert "--replan S" in text and "hold T" in text and "LGVF 0.2 s" in text
        assert "compact binary (.bin" in text and "--preset NAME" in text
        assert ("--spread {sd,se}" in text) == (name == "evaluate")
    assert not {m for m in set(sys.modules) - before if m.startswith("uavtrack.sim")}
