"""``uavtrack evaluate --report DIR``: a self-contained HTML report."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import pytest

import uavtrack
from uavtrack.cli import main


def test_evaluate_writes_a_self_contained_report(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture) -> None:
    cfg = uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"horizon": 3}})
    pol = uavtrack.solve(cfg, progress=False).save(tmp_path / "q.npz")
    rep = tmp_path / "rep"
    argv = ["evaluate", "--policy", str(pol), "--baseline", "lgvf", "--standoff", "100",
            "--target", "stochastic", "--minutes", "0.5", "--runs", "1", "--wind", "0,3",
            "-o", str(tmp_path / "res"), "--report", str(rep), "--no-progress"]
    assert main(argv) == 0
    html = (rep / "report.html").read_text()
    assert "Table 7-style" in html and "Tables 8/9-style" in html
    # The tables are HTML tables (one Table 7-style, one per controller over the winds), with a
    # header row and one row per statistic, not preformatted text.
    tables = re.findall(r"<table>.*?</table>", html, flags=re.S)
    assert len(tables) == 3 and all("<thead>" in t and "<caption>" in t for t in tables)
    assert "<pre>Table 7" not in html and "avg g" in tables[0]
    assert (rep / "report.html").stat().st_mode & 0o777 == 0o644  # readable by a web server
    assert "uavtrack evaluate" in html and "--report" in html  # the reproducing command
    assert "[solver]" in html and "seed 1" in html  # the config and seed
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert len(images) == 1 + 3 * 2  # a surface, and three figures per controller
    assert all(base64.b64decode(b)[:8] == b"\x89PNG\r\n\x1a\n" for b in images)
    assert "<img" in html and "http" not in html.split("<body>")[1]  # nothing external
    (tmp_path / "file").write_text("x")
    argv[-2] = str(tmp_path / "file")
    assert main(argv) == 2
    assert "not a folder" in capsys.readouterr().err
