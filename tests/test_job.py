"""The main job end to end on a small config: it solves, ships and checks."""

from __future__ import annotations

import io
from pathlib import Path

import uavtrack
from quick import QUICK
from uavtrack.cli.run import run_main_job


def test_main_job_solves_exports_verifies_flies_and_plots(tmp_path: Path) -> None:
    out = io.StringIO()
    run_main_job(QUICK, samples=200, out=out, folder=tmp_path / "out")
    text = out.getvalue()
    for phrase in ("Viewing-geometry cost", "Stochastic target", "Stochastic UAV",
                   "Solved the stochastic policy", "all checks passed", "Table 7-style"):
        assert phrase in text, phrase
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["geometry.png", "policy.bin", "policy.npz", "run.csv", "surface.png",
                     "trajectory.png"]
    assert uavtrack.load_policy(tmp_path / "out" / "policy.npz").config == QUICK
