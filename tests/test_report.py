"""``uavtrack evaluate --report DIR``: a self-contained HTML report."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import pytest

import uavtrack
from uavtrack.cli import main


def test_evaluate_writes_a_self_contained_report(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    cfg = uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"horizon": 3}})
    pol = uavtrack.solve(cfg, progress=False).save(tmp_path / "q.npz")
    rep = tmp_path / "rep"
    argv = [
        "evaluate",
        "--policy",
        str(pol),
        "--baseline",
        "lgvf",
        "--standoff",
        "100",
        "--target",
        "stochastic",
        "--minutes",
        "0.5",
        "--runs",
        "1",
        "--wind",
        "0,3",
        "-o",
        str(tmp_path / "res"),
        "--report",
        str(rep),
        "--no-progress",
    ]
    assert main(argv) == 0
    html = (rep / "report.html").read_text()
    assert "Table 7-style" in html and "Tables 8/9-style" in html
    # The tables are HTML tables (one Table 7-style, one per controller over the winds, the
    # paired differences of the policy against the baseline), with a header row and one row
    # per statistic, not preformatted text.
    tables = re.findall(r"<table>.*?</table>", html, flags=re.S)
    assert len(tables) == 4 and all("<thead>" in t and "<caption>" in t for t in tables)
    assert "<pre>Table 7" not in html and "avg g" in tables[0]
    assert "Paired differences (common random numbers)" in tables[3]
    assert tables[3].count('<th scope="row">μ* − LGVF 100 m</th>') == 2  # two winds
    assert "(mean ± sd over runs)" in tables[0]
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


def test_report_of_rich_and_binary_policies(tmp_path: Path) -> None:
    """T = 1 s, |C| = 7: a policy flown from its npz and from its binary, with a replan
    period and ± standard errors; figures for every controller, a surface for the npz."""
    cfg = uavtrack.load_preset("quick-stochastic").with_overrides(
        {
            "uav": {"roll_commands_deg": [-30, -20, -10, 0, 10, 20, 30], "roll_step_deg": 10},
            "solver": {"period": 1.0, "horizon": 6},
        }
    )
    pol = uavtrack.solve(cfg, progress=False)
    npz = pol.save(tmp_path / "rich.npz")
    pol.export(tmp_path / "rich.bin", format="bin")
    toml = tmp_path / "rich.toml"
    toml.write_text(cfg.to_toml())
    rep = tmp_path / "rep"
    argv = [
        "evaluate",
        "--policy",
        str(npz),
        "--policy",
        str(tmp_path / "rich.bin"),
        "--config",
        str(toml),
        "--replan",
        "0.5",
        "--baseline",
        "lgvf",
        "--minutes",
        "0.5",
        "--warmup",
        "10",
        "--runs",
        "2",
        "--spread",
        "se",
        "-o",
        str(tmp_path / "res"),
        "--report",
        str(rep),
        "--no-progress",
    ]
    assert main(argv) == 0
    html = (rep / "report.html").read_text()
    tables = re.findall(r"<table>.*?</table>", html, flags=re.S)
    assert len(tables) == 2 and "(mean ± standard error over runs)" in tables[0]
    assert "roll -20°" in tables[0] and "roll +10°" in tables[0]
    assert "μ* (replan 0.5 s) − LGVF 100 m" in tables[1]
    assert "μ* (replan 0.5 s) (bin) − LGVF 100 m" in tables[1]
    assert "from the binary rich.bin" in html and "T = 1 s, replan every 0.5 s" in html
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert len(images) == 1 + 3 * 3  # one surface (the npz), three figures per controller
    import json

    data = json.loads((tmp_path / "res.json").read_text())
    pols = data["settings"]["policies"]
    assert [(p["hold_s"], p["replan_s"]) for p in pols] == [(1.0, 0.5), (1.0, 0.5)]
    assert pols[1]["binary"] == "rich.bin"
    # Flown from the npz or from its binary: the same runs, so the same statistics.
    recs = data["records"]
    a = [r["g_mean"] for r in recs if r["controller"] == "μ* (replan 0.5 s)"]
    b = [r["g_mean"] for r in recs if r["controller"] == "μ* (replan 0.5 s) (bin)"]
    assert len(a) == 2 and a == b
