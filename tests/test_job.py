"""The main job end to end on a small config: it solves, ships and checks."""

from __future__ import annotations

import io
from pathlib import Path

import uavtrack
from quick import QUICK
from uavtrack.cli import run as job


def test_main_job_solves_exports_verifies_flies_and_plots(tmp_path: Path) -> None:
    out = io.StringIO()
    job.run_main_job(QUICK, samples=200, out=out, folder=tmp_path / "out", runs=4, minutes=1.0)
    text = out.getvalue()
    for phrase in ("Viewing-geometry cost", "Stochastic target", "Stochastic UAV",
                   "Solved the stochastic policy", "all checks passed", "Table 7-style",
                   "4 runs × 1 min", "Paired differences (common random numbers)",
                   "μ* − LGVF 100 m", "95 % interval",
                   "Flown from policy.bin through the no_std reader: the same trajectory as "
                   "from policy.npz (3 min, seed 1)"):
        assert phrase in text, phrase
    assert ("excludes 0 (4 paired runs × 1 min)" in text or
            "includes 0 (4 paired runs × 1 min)" in text)
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["geometry.png", "policy.bin", "policy.npz", "run.csv", "surface.png",
                     "trajectory.png"]
    assert uavtrack.load_policy(tmp_path / "out" / "policy.npz").config == QUICK


def test_main_job_resolves_the_comparison_by_default() -> None:
    """The default closed-loop comparison is 40 runs × 5 min (measured on quick-stochastic:
    μ* − LGVF = −1.33 ± 0.31 in mean cost g, the 95 % interval clear of 0)."""
    assert (job.JOB_RUNS, job.JOB_MINUTES) == (40, 5.0)
    assert job.run_main_job.__kwdefaults__["runs"] == job.JOB_RUNS
    assert job.ship_and_check.__kwdefaults__["minutes"] == job.JOB_MINUTES
