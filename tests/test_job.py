"""The main job (:mod:`uavtrack.job`) end to end on a small config: it solves, ships and checks;
its summaries take what they summarize."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

import uavtrack
from quick import QUICK, QUICK_GAME
from uavtrack import cli, job


def test_main_job_solves_exports_verifies_flies_and_plots(tmp_path: Path) -> None:
    out = io.StringIO()
    res = job.run_job(
        QUICK, model_draws=200, stream=out, folder=tmp_path / "out", runs=4, minutes=1.0
    )
    text = out.getvalue()
    for phrase in (
        "Viewing-geometry cost",
        "Stochastic target",
        "Stochastic UAV",
        "200 samples each",
        "Solved the stochastic policy",
        "all checks passed",
        "Table 7-style",
        "4 runs × 1 min",
        "Paired differences (common random numbers)",
        "μ* − LGVF 100 m",
        "95 % interval",
        "Flown from policy.bin through the no_std reader: the same trajectory as "
        "from policy.npz (3 min, seed 1)",
    ):
        assert phrase in text, phrase
    assert (
        "excludes 0 (4 paired runs × 1 min)" in text or "includes 0 (4 paired runs × 1 min)" in text
    )
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == [
        "geometry.png",
        "policy.bin",
        "policy.npz",
        "run.csv",
        "surface.png",
        "trajectory.png",
    ]
    assert uavtrack.load_policy(tmp_path / "out" / "policy.npz").config == QUICK
    # The result carries what the text reports.
    assert res.config == QUICK and res.seed == QUICK.seed and not res.policy.is_game
    sh = res.shipped
    assert sh is not None and sh.folder == tmp_path / "out"
    assert sorted(p.name for p in sh.files) == names
    assert sh.verification.passed and sh.binary_same and sh.binary_differences == 0
    assert sh.paired.n == 4 and sh.evaluation.runs == 4
    assert sh.run.t[-1] == pytest.approx(60.0 + 180.0)


def test_main_job_without_a_folder_only_prints(tmp_path: Path) -> None:
    out = io.StringIO()
    res = job.run_job(QUICK_GAME, model_draws=50, seed=3, stream=out)
    assert res.shipped is None and res.seed == 3 and res.policy.is_game
    text = out.getvalue()
    assert "Solved the game policy γ*" in text and "pure saddle point" in text
    assert "Saved" not in text and "Table 7-style" not in text
    # Without a stream the job prints nothing and returns the same policy.
    quiet = job.run_job(QUICK_GAME, model_draws=50, seed=3)
    assert quiet.policy.command_shares() == res.policy.command_shares()


def test_summaries_summarize_what_they_are_given(mu: uavtrack.Policy) -> None:
    """summarize_policy takes a solved policy (it solves nothing); the model summaries take the
    number of draws per row."""
    text = job.summarize_policy(mu)
    assert text.startswith("Solved the stochastic policy μ*: ") and "Stage-0 command shares" in text
    rows = [line for line in text.splitlines() if line.startswith("  ")]
    assert len(rows) == QUICK.grid.position.count
    assert job.summarize_policy(mu) == text
    assert "(T = 2 s, 30 samples each)" in job.summarize_target(QUICK, 30, 1)
    assert "Stochastic UAV over one hold (30 samples each" in job.summarize_uav(QUICK, 30, 1)
    assert job.summarize_cost(QUICK).startswith("Viewing-geometry cost g (eqs 11–12)")
    with pytest.raises(ValueError, match="draws = 0"):
        job.summarize_target(QUICK, 0, 1)
    with pytest.raises(ValueError, match="model_draws = 0"):
        job.run_job(QUICK, model_draws=0)
    with pytest.raises(ValueError, match="policy: Config"):
        job.summarize_policy(QUICK)  # type: ignore[arg-type]


def test_main_job_resolves_the_comparison_by_default() -> None:
    """The default closed-loop comparison is 40 runs × 5 min (measured on quick-stochastic:
    μ* − LGVF = −1.33 ± 0.31 in mean cost g, the 95 % interval clear of 0)."""
    assert (job.JOB_RUNS, job.JOB_MINUTES) == (40, 5.0)
    assert job.run_job.__kwdefaults__["runs"] == job.JOB_RUNS
    assert job.ship_and_check.__kwdefaults__["minutes"] == job.JOB_MINUTES
    assert job.run_job.__kwdefaults__["model_draws"] == job.DEFAULT_MODEL_DRAWS == 2000


def test_cli_run_prints_the_config_then_the_job(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "tiny.toml"
    cfg.write_text('preset = "quick-game"\n[solver]\nhorizon = 2\n', encoding="utf-8")
    assert cli.main(["run", "--config", str(cfg), "--no-files", "--model-draws", "20"]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("# resolved config")
    assert "states: 138,720" in captured.out and "(T = 2 s, 20 samples each)" in captured.out
    assert "Solved the game policy γ*" in captured.out and captured.err == ""
