"""``uavtrack design`` flown in JSBSim (issue 25): a tiny design whose candidates are flown from
their binaries in JSBSim's Zagi flying wing (the aircraft shipped with uavtrack), in this
process (no Ray). It records the truth model and the aircraft in every unit, its figures are
not those of the same design in the kinematic truth model, the winner meets the design's rule,
it resumes an interrupted design without re-solving, runs twice to the same table, and a wrong
JSBSim option in space.toml is refused before anything runs.

The tiny space: the base is wing-stochastic (the Zagi's 18 m/s and the roll library measured on
it in JSBSim, python/uavtrack/presets/wing-roll.csv, 2 responses per pair) on the 13 × 13-position,
60°-heading quick grid of tests/test_design.py (30,420 states, K = 6); its four candidates cross
N_p (10 or 20) with the re-planning period (every T, or 1 s). A two-level screen flies them on a
coarser grid first (2 runs × 15 s) and keeps the better half for full scale (2 runs × 30 s),
each run after a 10-s warm-up on the stochastic target, LGVF at a fixed 100 m (no standoff
sweep).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import pytest

from design_bases import tiny_base
from uavtrack import load_config
from uavtrack.design_search import design, load_space
from uavtrack.exceptions import ConfigError

pytest.importorskip("jsbsim", reason="the jsbsim package (JSBSim's truth model) is not installed")

BASE = tiny_base(
    "wing-stochastic",
    grid="speed = { start = 0.0, stop = 15.0, step = 3.0 }\n",
    extra="[uav.roll_response]\nlibrary_size = 2\n",
)

JSBSIM = 'truth_model = "jsbsim"\naircraft = "zagi"\n'

SPACE = f"""\
[search]
"solver.samples" = [10, 20]
replan = ["hold", 1.0]

[evaluate]
targets = ["stochastic"]
{JSBSIM}runs = 2
minutes = 0.5
warmup = 10
standoff = 100

[constraints]
lost_sight = "baseline"
flash_budget = "64K"

[screen]
rungs = 2
eta = 2
runs = 2
minutes = 0.25
"""

KINEMATIC = SPACE.replace(JSBSIM, "")

DECISIVE = ("level", "key", "candidate", "states", "bin_bytes", "mean_g", "promoted", "chosen")
"""design.csv columns that must not depend on resuming or on the run (the rest are timings
and memory)."""


def _write(folder: Path, space: str = SPACE) -> tuple[Path, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    base, sp = folder / "base.toml", folder / "space.toml"
    base.write_text(BASE)
    sp.write_text(space)
    return base, sp


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "design.csv").open() as f:
        return list(csv.DictReader(f))


def _table(out: Path) -> list[dict[str, str]]:
    rows = _rows(out)
    keep = [k for k in rows[0] if k in DECISIVE or "@" in k or k == "infeasible"]
    return [{k: r[k] for k in keep} for r in rows]


def _units(out: Path) -> dict[str, dict[str, object]]:
    return {p.parent.name: json.loads(p.read_text()) for p in (out / "units").glob("*/result.json")}


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The tiny design in JSBSim, interrupted after its second candidate and resumed, then run
    again from scratch into another folder; and the same design in the kinematic truth
    model. Returns the three output folders."""
    root = tmp_path_factory.mktemp("design-jsbsim")
    base, sp = _write(root / "a")
    out = root / "a" / "design"
    seen: list[str] = []

    def interrupt(event: str, key: str) -> None:
        if event == "computed" and key.startswith("c-"):
            seen.append(key)
            if len(seen) == 2:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        design(base, sp, out, use_ray=False, on_unit=interrupt)
    assert not (out / "design.csv").exists()
    finished = {p.parent.name for p in (out / "units").glob("c-*/result.json")}
    assert finished == set(seen)
    r = design(base, sp, out, use_ray=False)
    # 4 candidates at level 0 and 2 at level 1, 2 of them finished before the interrupt; the
    # baseline of level 0 was on disk too. The candidates that differ in their re-planning
    # period alone share a solve: 2 distinct configs at level 0, the first solved before the
    # interrupt (the interrupt came as its second unit was saved).
    top_configs = {row.config.digest() for row in r.rows if row.level == 1}
    assert set(r.reused) >= finished and len(finished) == 2
    assert r.solves == 1 + len(top_configs)
    assert r.best is not None
    table = _table(out)
    again = design(base, sp, out, use_ray=False)
    assert again.solves == 0 and again.computed == [] and _table(out) == table

    base2, sp2 = _write(root / "b")
    fresh = design(base2, sp2, root / "b" / "design", use_ray=False)
    assert fresh.solves == 2 + len(top_configs) and fresh.reused == []
    assert len(fresh.computed) == 8  # 2 baselines and 6 candidate units

    base3, sp3 = _write(root / "c", KINEMATIC)
    design(base3, sp3, root / "c" / "design", use_ray=False)
    return {"jsbsim": out, "again": root / "b" / "design", "kinematic": root / "c" / "design"}


def test_every_unit_was_flown_in_jsbsim_with_the_zagi(flown: dict[str, Path]) -> None:
    units = _units(flown["jsbsim"])
    # Two baselines (one per level) and six candidate units (4 + 2).
    assert sorted(k[0] for k in units) == ["b"] * 2 + ["c"] * 6
    for key, u in units.items():
        assert u["truth_model"] == "jsbsim" and u["aircraft"] == "zagi", key
        assert str(u["truth"]).startswith("JSBSim zagi with our autopilot"), u["truth"]
    for key, u in _units(flown["kinematic"]).items():
        assert u["truth_model"] == "default" and u["aircraft"] is None, key
    html = (flown["jsbsim"] / "report.html").read_text()
    assert "truth model jsbsim (zagi)" in html


def test_jsbsim_figures_are_not_the_kinematic_ones(flown: dict[str, Path]) -> None:
    """The same candidates (same configs, same runs) flown in JSBSim and in the kinematic
    truth model: every paired figure differs, LGVF's included."""
    jsb, kin = _rows(flown["jsbsim"]), _rows(flown["kinematic"])
    assert [(r["level"], r["candidate"]) for r in jsb if r["level"] == "0"] == [
        (r["level"], r["candidate"]) for r in kin if r["level"] == "0"
    ]
    # Flying differs, not solving: level 0's binaries are the same bytes in both.
    kin0 = {r["candidate"]: r for r in kin if r["level"] == "0"}
    for r in (r for r in jsb if r["level"] == "0"):
        k = kin0[r["candidate"]]
        assert r["bin_bytes"] == k["bin_bytes"] and r["key"] != k["key"]
        for col in ("stochastic@0:g", "stochastic@0:g_lgvf", "stochastic@0:diff"):
            assert float(r[col]) != float(k[col]), (r["candidate"], col)
    assert {r["stochastic@0:g_lgvf"] for r in jsb} != {r["stochastic@0:g_lgvf"] for r in kin}


def test_the_winner_meets_the_rule_and_best_holds_its_files(flown: dict[str, Path]) -> None:
    out = flown["jsbsim"]
    rows = _rows(out)
    assert len(rows) == 6 and sum(r["level"] == "1" for r in rows) == 2
    for r in rows:
        lost, lost_lgvf = int(r["stochastic@0:lost"]), int(r["stochastic@0:lost_lgvf"])
        assert bool(r["infeasible"]) == (lost > lost_lgvf or int(r["bin_bytes"]) > 64 * 1024), r
    # The screen promoted the better half of level 0 by the table's rule.
    low = sorted(
        (r for r in rows if r["level"] == "0"),
        key=lambda r: (bool(r["infeasible"]), float(r["mean_g"]), r["key"]),
    )
    assert [bool(r["promoted"]) for r in low] == [True, True, False, False]
    top = [r for r in rows if r["level"] == "1" and not r["infeasible"]]
    chosen = [r for r in rows if r["chosen"]]
    assert len(chosen) == 1 and chosen[0] in top
    assert float(chosen[0]["mean_g"]) == min(float(r["mean_g"]) for r in top)
    assert int(chosen[0]["stochastic@0:lost"]) <= int(chosen[0]["stochastic@0:lost_lgvf"])
    best = out / "best"
    cfg = load_config(best / "config.toml")
    assert cfg.uav.airspeed == 18.0 and cfg.roll_response.source == "csv"
    assert Path(cfg.roll_response.csv_path).name == "wing-roll.csv"
    assert cfg.n_states == int(chosen[0]["states"]) == 30420
    assert (best / "policy.bin").stat().st_size == int(chosen[0]["bin_bytes"])
    unit = out / "units" / chosen[0]["key"]
    assert (best / "policy.bin").read_bytes() == (unit / "policy.bin").read_bytes()
    assert (best / "policy.npz").read_bytes() == (unit / "policy.npz").read_bytes()


def test_the_same_design_twice_gives_the_same_table(flown: dict[str, Path]) -> None:
    """Resumed after an interrupt or run from scratch: the same table, JSBSim's turbulence
    seeded from the runs."""
    assert _table(flown["again"]) == _table(flown["jsbsim"])
    a, b = _units(flown["jsbsim"]), _units(flown["again"])
    assert a.keys() == b.keys()
    for key in a:
        assert json.dumps(a[key].get("targets", a[key].get("records"))) == json.dumps(
            b[key].get("targets", b[key].get("records"))
        ), key


# -- a wrong JSBSim option is refused before anything runs ---------------------------------


@pytest.mark.parametrize(
    ("evaluate", "named"),
    [
        (
            'truth_model = "jsbsim"\naircraft = "Cessna"\n',
            ["evaluate.aircraft", "'Cessna'", "unknown aircraft", "zagi", "J3Cub"],
        ),
        (
            'truth_model = "jsbsim"\naircraft = "plane"\n',
            ["evaluate.aircraft", "'plane'", "has no plane.xml", "zagi"],
        ),
        (
            'truth_model = "jsbsim"\naircraft = ""\n',
            ["evaluate.aircraft", "''", "an aircraft name or folder"],
        ),
        (
            'truth_model = "jsbsim"\nturbulence = -1.0\n',
            ["evaluate.turbulence", "-1.0", ">= 0"],
        ),
        ('truth_model = "JSBSim"\n', ["evaluate.truth_model", "'JSBSim'", "jsbsim"]),
        ("turbulence = 5.0\n", ["evaluate.turbulence", "truth_model = 'jsbsim'"]),
    ],
)
def test_a_wrong_jsbsim_option_is_refused(tmp_path: Path, evaluate: str, named: list[str]) -> None:
    (tmp_path / "plane").mkdir()  # an aircraft folder without its XML file
    base, sp = _write(tmp_path, f'[search]\n"solver.samples" = [10]\n[evaluate]\n{evaluate}')
    with pytest.raises(ConfigError) as err:
        load_space(sp, load_config(base))
    for text in [str(sp), *named]:
        assert text in str(err.value), str(err.value)
    # design() refuses it too, before it writes anything.
    with pytest.raises(ConfigError):
        design(base, sp, tmp_path / "design", use_ray=False)
    assert not (tmp_path / "design").exists()


def test_an_aircraft_folder_is_read_relative_to_the_space_file(tmp_path: Path) -> None:
    """``aircraft`` may be a folder beside space.toml (DIR holding DIR/<DIR's name>.xml)."""
    from uavtrack.sim.jsbsim import PACKAGED_AIRCRAFT_DIR

    plane = tmp_path / "wing"
    plane.mkdir()
    (plane / "wing.xml").write_text((PACKAGED_AIRCRAFT_DIR / "zagi" / "zagi.xml").read_text())
    body = '[search]\n"solver.samples" = [10]\n[evaluate]\ntruth_model = "jsbsim"\n'
    base, sp = _write(tmp_path, body + 'aircraft = "wing"\n')
    space = load_space(sp, load_config(base))
    assert space.evaluate.aircraft == str(plane.resolve())


def test_jsbsim_without_the_jsbsim_package_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "jsbsim", None)  # import jsbsim raises ImportError
    body = '[search]\n"solver.samples" = [10]\n[evaluate]\ntruth_model = "jsbsim"\n'
    base, sp = _write(tmp_path, body)
    with pytest.raises(ConfigError) as err:
        load_space(sp, load_config(base))
    msg = str(err.value)
    assert str(sp) in msg and "evaluate.truth_model = 'jsbsim'" in msg, msg
    assert "pip install jsbsim" in msg, msg


def test_an_unknown_aircraft_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``uavtrack design`` exits with status 2 naming the key and the value, before Ray
    starts or anything is written."""
    pytest.importorskip("ray", reason="the design extra (Ray) is not installed")
    from uavtrack.cli import main

    base, sp = _write(tmp_path, SPACE.replace('aircraft = "zagi"', 'aircraft = "Cessna"'))
    out = tmp_path / "design"
    assert main(["design", "--config", str(base), "--space", str(sp), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{sp}: evaluate.aircraft = 'Cessna': unknown aircraft" in err, err
    assert not out.exists()


def test_replan_variants_shared_one_solve(flown: dict[str, Path]) -> None:
    """The candidates that differ in their re-planning period alone (N_p 10 every T and every
    1 s, and N_p 20 likewise) flew one binary each, solved once: the same bytes and the same
    solve time, and design.csv says two candidates shared it."""
    rows = [r for r in _rows(flown["again"]) if r["level"] == "0"]
    by_samples: dict[str, list[dict[str, str]]] = {}
    for r in rows:
        by_samples.setdefault(r["solver.samples"], []).append(r)
    assert sorted(by_samples) == ["10", "20"]
    for group in by_samples.values():
        assert len(group) == 2 and {r["solve_shared_by"] for r in group} == {"2"}
        assert len({r["solve_s"] for r in group}) == 1
        bins = {(flown["again"] / "units" / r["key"] / "policy.bin").read_bytes() for r in group}
        assert len(bins) == 1
