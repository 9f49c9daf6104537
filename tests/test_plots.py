"""Figures (uavtrack.plots) and ``uavtrack plot``: sizes, a reference image, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

import uavtrack
from uavtrack import plots, sim
from uavtrack.cli import main
from uavtrack.sim import targets

DATA = Path(__file__).parent / "data"
SIZE = (660, 840)  # rows, columns of a 7 × 5.5 in figure at 120 dpi


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("plots")
    mu = uavtrack.solve(uavtrack.load_preset("quick-stochastic"), seed=1, progress=False)
    gamma = uavtrack.solve(uavtrack.load_preset("quick-game"), progress=False)
    mu.save(d / "mu.npz")
    gamma.save(d / "gamma.npz")
    tr = sim.simulate(
        mu, targets.StochasticTarget(), scenario=sim.Scenario(duration=60.0, warmup=0.0), seed=1
    )
    tr.to_csv(d / "run.csv")
    return {"dir": d, "mu": d / "mu.npz", "gamma": d / "gamma.npz", "run": d / "run.csv"}


def _check_png(path: Path) -> None:
    img = imread(path)
    assert img.shape[:2] == SIZE
    assert float(img[..., :3].std()) > 0.05  # not blank


@pytest.mark.parametrize(
    "argv",
    [
        ["surface", "{mu}", "--slice", "0,0,8"],
        ["surface", "{gamma}", "--slice", "390,-15,8.9"],
        ["trajectory", "{run}"],
        ["geometry", "{run}", "--preset", "paper-game"],
        ["roll", "{run}"],
        ["target-samples", "--samples", "200"],
        ["turn-rate-window"],
        ["cost", "--preset", "paper-game"],
    ],
)
def test_cli_figures(
    quick: dict[str, Path], argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    out = quick["dir"] / f"{argv[0]}-{len(argv)}.png"
    args = [a.format(**quick) for a in argv]
    assert main(["plot", *args, "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    _check_png(out)


def test_default_output_name(quick: dict[str, Path], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(quick["dir"])
    assert main(["plot", "roll", str(quick["run"])]) == 0
    _check_png(quick["dir"] / "roll.png")


def test_python_api_and_formats(quick: dict[str, Path], tmp_path: Path) -> None:
    gamma = uavtrack.load_policy(quick["gamma"])
    fig = plots.surface(gamma, (0.0, 0.0, 8.0))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["-30°", "-15°", "0°", "+15°", "+30°", "mixed"]
    assert "quick-game" in fig.axes[0].get_title() and "ζ5 = 8 m/s" in fig.axes[0].get_title()
    cfg = uavtrack.load_preset("quick-stochastic")
    tr = sim.simulate(
        uavtrack.load_policy(quick["mu"]),
        targets.StochasticTarget(),
        scenario=sim.Scenario(duration=10.0, warmup=0.0),
        seed=2,
    )
    for fig in (plots.trajectory(tr), plots.geometry(tr, cfg), plots.roll(tr)):
        assert fig.get_size_inches().tolist() == list(plots.DEFAULT_SIZE)
    for suffix, magic in ((".svg", b"<?xml"), (".pdf", b"%PDF")):
        p = plots.save(plots.cost(cfg), tmp_path / f"c{suffix}")
        assert p.read_bytes().startswith(magic)
    assert not list(tmp_path.glob(".*.tmp"))
    with pytest.raises(ValueError, match=r"c\.jpg.*\.png, \.svg, \.pdf"):
        plots.save(plots.cost(cfg), tmp_path / "c.jpg")


def test_slice_snapping() -> None:
    cfg = uavtrack.load_preset("quick-stochastic")  # Ψ step 30°, C ±30° step 15, W 0..15 step 3
    assert plots.snap_slice(cfg, (-20.0, 7.6, 16.4)) == (330.0, 15.0, 15.0)
    assert plots.snap_slice(cfg, (725.0, -37.5, -1.5)) == (0.0, -30.0, 0.0)
    with pytest.raises(ValueError, match=r"ζ5 \(target speed\) = 16.6 m/s.*\[0, 15\] m/s"):
        plots.snap_slice(cfg, (0.0, 0.0, 16.6))
    with pytest.raises(ValueError, match=r"ζ4 \(roll\) = -40 deg.*\[-30, 30\] deg"):
        plots.snap_slice(cfg, (0.0, -40.0, 8.0))


def test_cost_matches_reference(tmp_path: Path) -> None:
    out = plots.save(plots.cost(uavtrack.load_preset("paper-game")), tmp_path / "cost.png")
    got, ref = imread(out), imread(DATA / "cost_reference.png")
    assert got.shape == ref.shape
    assert float(np.abs(got - ref).mean()) < 0.01


def test_bad_input(
    quick: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cases = [
        (["surface", str(tmp_path / "none.npz")], "none.npz: no such policy file"),
        (
            ["surface", str(quick["mu"]), "--slice", "0,0,40"],
            "ζ5 (target speed) = 40 m/s: outside the grid's range [0, 15] m/s",
        ),
        (["surface", str(quick["mu"]), "--slice", "0,0"], "expected three numbers"),
        (["trajectory", str(tmp_path / "none.csv")], "none.csv: no such run file"),
        (["roll", str(quick["run"]), "-o", str(tmp_path / "r.gif")], "unknown image suffix"),
        (["cost", "-o", str(tmp_path / "missing" / "c.png")], "does not exist"),
    ]
    bad = tmp_path / "bad.csv"
    bad.write_text("t,uav_x\n0,1\n", encoding="utf-8")
    cases.append((["roll", str(bad)], "missing column(s) 'uav_y'"))
    for argv, message in cases:
        if "-o" not in argv:
            argv = [*argv, "-o", str(tmp_path / "x.png")]
        assert main(["plot", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("uavtrack: error: ") and message in err, (argv, err)
