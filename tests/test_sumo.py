"""Targets driven by Eclipse SUMO (issue 24, ``--target sumo``; the ``sumo`` extra): a drive is
deterministic per seed, the car stops at red lights, bad networks are refused naming the file
and the reason, and the road workflow runs on SUMO traffic end to end (target-track → fit-target
→ solve → evaluate), and a design flies its candidates on SUMO traffic."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from design_bases import tiny_base
from uavtrack import load_config, sim
from uavtrack.cli import main
from uavtrack.design_search import design, load_space
from uavtrack.exceptions import ConfigError
from uavtrack.sim import targets

pytest.importorskip("sumo", reason="the sumo extra (pip install 'uavtrack[sumo]')")

SMALL = targets.SumoOptions(size=4, spacing=150.0, traffic=300.0, warmup=30.0)


def test_a_drive_is_deterministic_per_seed() -> None:
    a = targets.sumo_drive(5, 120.0, SMALL)
    b = targets.sumo_drive(5, 120.0, SMALL)
    c = targets.sumo_drive(6, 120.0, SMALL)
    assert a.t.size == b.t.size == 1201 and a.t[-1] == pytest.approx(120.0)
    for name in ("x", "y", "psi", "v"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.x, c.x)
    assert a.vehicles > 0  # background traffic was inserted
    # The heading is the direction of motion (SUMO's angle converted): compare with the
    # positions' finite differences where the car moves.
    vx, vy = np.gradient(a.x, a.t), np.gradient(a.y, a.t)
    moving = np.hypot(vx, vy) > 2.0
    err = np.angle(np.exp(1j * (np.arctan2(vy, vx) - a.psi)))[moving]
    assert np.median(np.abs(err)) < 0.05
    # The target model is the same drive, per run stream.
    rng = sim.run_streams(1, 0)["target"]
    seed = int(sim.run_streams(1, 0)["target"].integers(0, 2**31))
    track = targets.SumoTarget(SMALL).prepare([rng], 601, 0.1).track[0]
    d = targets.sumo_drive(seed, 60.0, SMALL)
    assert np.allclose(track[:, 0], d.x) and np.allclose(track[:, 3], d.v)


def test_the_drive_cache_gives_the_drive_bit_for_bit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A drive kept in the cache is read back identical, without SUMO; a changed option is
    another key; an unreadable cache file is made again; the CLI's --sumo-cache keeps the
    drives; a design's units use the drive cache of this machine."""
    cache = tmp_path / "cache"
    first = targets.sumo_drive(5, 60.0, SMALL, cache=cache)
    files = sorted(cache.glob("*.npz"))
    assert [f.name for f in files] == [f"{targets.sumo.drive_key(5, 60.0, SMALL)}.npz"]
    fresh = targets.sumo_drive(5, 60.0, SMALL)
    ran: list[object] = []
    real = targets.sumo._drive
    monkeypatch.setattr(targets.sumo, "_drive", lambda *a: ran.append(a) or real(*a))
    again = targets.sumo_drive(5, 60.0, SMALL, cache=cache)
    assert ran == []  # read back, not run
    for name in ("t", "x", "y", "psi", "v", "lights"):
        assert np.array_equal(getattr(again, name), getattr(fresh, name)), name
        assert np.array_equal(getattr(first, name), getattr(fresh, name)), name
    assert again.vehicles == fresh.vehicles
    busier = targets.SumoOptions(size=4, spacing=150.0, traffic=301.0, warmup=30.0)
    assert targets.sumo.drive_key(5, 60.0, busier) != targets.sumo.drive_key(5, 60.0, SMALL)
    assert targets.sumo.drive_key(5, 61.0, SMALL) != targets.sumo.drive_key(5, 60.0, SMALL)
    files[0].write_bytes(b"not a drive")
    mended = targets.sumo_drive(5, 60.0, SMALL, cache=cache)
    assert len(ran) == 1 and np.array_equal(mended.x, fresh.x)
    files[0].write_bytes(files[0].read_bytes()[:200])  # a truncated zip
    assert np.array_equal(targets.sumo_drive(5, 60.0, SMALL, cache=cache).x, fresh.x)
    assert len(ran) == 2
    assert targets.sumo_drive(5, 60.0, SMALL, cache=cache).t.size == fresh.t.size
    assert len(ran) == 2
    # The target model reads through the cache too.
    rng = sim.run_streams(1, 0)["target"]
    track = targets.SumoTarget(SMALL, cache=cache).prepare([rng], 301, 0.1).track[0]
    assert len(ran) == 3 and len(list(cache.glob("*.npz"))) == 2
    rng = sim.run_streams(1, 0)["target"]
    assert np.array_equal(
        targets.SumoTarget(SMALL, cache=cache).prepare([rng], 301, 0.1).track[0], track
    )
    assert len(ran) == 3
    # The units' cache folder.
    from uavtrack.design_search.unit import drive_cache

    monkeypatch.setenv("UAVTRACK_CACHE", str(tmp_path / "u"))
    assert drive_cache() == tmp_path / "u" / "sumo-drives"
    monkeypatch.delenv("UAVTRACK_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert drive_cache() == tmp_path / "x" / "uavtrack" / "sumo-drives"


def test_it_stops_at_red_lights() -> None:
    # No other traffic: every standstill is at a traffic light (the generated junctions all
    # have one), just before the junction.
    opts = targets.SumoOptions(size=4, spacing=150.0, traffic=0.0, warmup=0.0)
    d = targets.sumo_drive(11, 600.0, opts)
    assert d.lights.shape[0] == 16
    still = d.v < 0.1
    still[: int(5 / 0.1)] = False  # the departure from rest
    starts = np.flatnonzero(still[1:] & ~still[:-1]) + 1
    assert starts.size >= 2, "no stop in 10 minutes on a grid of traffic lights"
    for i in starts:
        dist = np.hypot(d.lights[:, 0] - d.x[i], d.lights[:, 1] - d.y[i]).min()
        assert dist < 25.0, (d.t[i], dist)
    # Stops last as a red phase does (SUMO's default programs: 31 s green, 4 s yellow).
    ends = np.flatnonzero(~still[1:] & still[:-1]) + 1
    lengths = [(ends[ends > i][0] - i) * 0.1 for i in starts if (ends > i).any()]
    assert max(lengths) > 5.0


def test_bad_networks_are_refused_naming_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.net.xml"
    bad.write_text("<net><edge id='a'>\n", encoding="utf-8")
    with pytest.raises(
        ValueError, match=r"bad\.net\.xml: not well-formed XML \(no element found: line 2"
    ):
        targets.sumo_drive(1, 60.0, targets.SumoOptions(network=str(bad)))
    city = tmp_path / "city.osm"
    city.write_text("<net/>\n", encoding="utf-8")
    with pytest.raises(
        ValueError,
        match=r"city\.osm: the root element is <net>; expected <osm> \(an OpenStreetMap",
    ):
        targets.sumo_drive(1, 60.0, targets.SumoOptions(network=str(city)))
    # Well-formed but not a network SUMO can read: netconvert's own error.
    junk = tmp_path / "junk.net.xml"
    junk.write_text("<net><edge/></net>\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"junk\.net\.xml: SUMO's netconvert (failed|crashed)"):
        targets.sumo_drive(1, 60.0, targets.SumoOptions(network=str(junk)))
    with pytest.raises(ValueError, match=r"network = 'roads.txt': expected one of grid, spider, "):
        targets.SumoOptions(network="roads.txt")
    with pytest.raises(ValueError, match=r"network = '.*nowhere.osm': no such file"):
        targets.SumoOptions(network=str(tmp_path / "nowhere.osm"))
    # A network without a road for cars.
    empty = tmp_path / "foot.net.xml"
    empty.write_text(
        '<net version="1.20"><location netOffset="0,0" convBoundary="0,0,100,0" '
        'origBoundary="0,0,100,0" projParameter="!"/>'
        '<edge id="e" from="a" to="b" priority="1"><lane id="e_0" index="0" speed="5" '
        'length="100" allow="pedestrian" shape="0,0 100,0"/></edge>'
        '<junction id="a" type="dead_end" x="0" y="0" incLanes="" intLanes="" shape="0,0"/>'
        '<junction id="b" type="dead_end" x="100" y="0" incLanes="e_0" intLanes="" '
        'shape="100,0"/></net>\n',
        encoding="utf-8",
    )
    with pytest.raises(ValueError, match=r"foot\.net\.xml: 0 edge\(s\) a passenger car may drive"):
        targets.sumo_drive(1, 60.0, targets.SumoOptions(network=str(empty)))


def test_cli_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "x.csv")
    assert main(["target-track", "--target", "road", "--sumo-traffic", "5", "-o", out]) == 2
    assert "--sumo-traffic 5.0: only used with --target sumo" in capsys.readouterr().err
    assert main(["target-track", "--target", "sumo", "--sumo-network", "a.txt", "-o", out]) == 2
    err = capsys.readouterr().err
    assert "--sumo-network: network = 'a.txt': expected one of grid, spider, random" in err
    assert not Path(out).exists()
    assert main(["target-track", "--target", "road", "--sumo-cache", "c", "-o", out]) == 2
    assert "--sumo-cache c: only used with --target sumo" in capsys.readouterr().err


def test_sumo_traffic_workflow(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """target-track --target sumo → fit-target → a quick solve → evaluate --target sumo."""

    def cli(*args: str) -> str:
        assert main(list(args)) == 0, capsys.readouterr().err
        return capsys.readouterr().out

    drive = tmp_path / "drive.csv"
    out = cli("target-track", "--target", "sumo", "--seed", "4", "--minutes", "5", "-o", str(drive))
    assert "SUMO traffic on grid" in out
    out = cli(
        "fit-target",
        str(drive),
        "--period",
        "1",
        "--parts",
        "speed",
        "--bootstrap",
        "0",
        "-o",
        str(tmp_path / "t.toml"),
    )
    assert "negligible" in out  # SUMO's positions are exact
    (tmp_path / "my.toml").write_text(
        'preset = "quick-road"\nname = "sumo-road"\ntarget = "t.toml"\n'
        "[grid]\nspeed = { start = 0.0, stop = 9.0, step = 3.0 }\n",
        encoding="utf-8",
    )
    cli(
        "solve",
        "--config",
        str(tmp_path / "my.toml"),
        "-o",
        str(tmp_path / "p.npz"),
        "--no-progress",
    )
    out = cli(
        "evaluate",
        "--policy",
        str(tmp_path / "p.npz"),
        "--baseline",
        "lgvf",
        "--standoff",
        "80",
        "--target",
        "sumo",
        "--sumo-traffic",
        "300",
        "--runs",
        "2",
        "--minutes",
        "1",
        "--warmup",
        "10",
        "-o",
        str(tmp_path / "ev"),
        "--no-progress",
    )
    assert "SUMO traffic" in out and (tmp_path / "ev-paired.csv").is_file()


DESIGN_BASE = tiny_base("quick-road")

DESIGN_SPACE = """\
[search]
"solver.samples" = [10, 20]
[evaluate]
targets = ["sumo"]
runs = 2
minutes = 1
warmup = 10
standoff = 80
[constraints]
lost_sight = "any"
[screen]
rungs = 1
"""


def _design_on(folder: Path, target: str) -> list[dict[str, str]]:
    folder.mkdir()
    (folder / "base.toml").write_text(DESIGN_BASE)
    (folder / "space.toml").write_text(DESIGN_SPACE.replace('"sumo"', f'"{target}"'))
    base = load_config(folder / "base.toml")
    space = load_space(folder / "space.toml", base)
    assert [t.label for t in space.evaluate.targets] == [target]
    r = design(base, space, folder / "design", use_ray=False)
    assert r.solves == 2 and r.best is not None
    for u in (folder / "design" / "units").glob("*/result.json"):
        res = json.loads(u.read_text())
        got = (
            [res["target"]] if res["kind"] == "baseline" else [x["target"] for x in res["targets"]]
        )
        assert got == [target], (u, got)
    with (folder / "design" / "design.csv").open() as f:
        return list(csv.DictReader(f))


def test_a_design_flies_its_candidates_on_sumo_traffic(tmp_path: Path) -> None:
    """`[evaluate] targets = ["sumo"]` (issue 25 on issue 24's traffic): every unit, LGVF's
    included, is flown on SUMO drives; the same design on the home-made road driver scores
    the same binaries differently."""
    on_sumo = _design_on(tmp_path / "sumo", "sumo")
    on_road = _design_on(tmp_path / "road", "road")
    assert len(on_sumo) == 2 and any(k.startswith("sumo@0") for k in on_sumo[0])
    assert [r["bin_bytes"] for r in on_sumo] == [r["bin_bytes"] for r in on_road]
    g_sumo = [float(r["mean_g"]) for r in on_sumo]
    g_road = [float(r["mean_g"]) for r in on_road]
    assert all(np.isfinite(g_sumo)) and all(a != b for a, b in zip(g_sumo, g_road, strict=True))


def test_a_design_on_sumo_without_the_extra_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "base.toml").write_text(DESIGN_BASE)
    (tmp_path / "space.toml").write_text(DESIGN_SPACE)
    monkeypatch.setitem(sys.modules, "sumo", None)  # import sumo fails, as without the extra
    with pytest.raises(ConfigError) as err:
        load_space(tmp_path / "space.toml", load_config(tmp_path / "base.toml"))
    msg = str(err.value)
    assert "space.toml: evaluate.targets = 'sumo'" in msg and "uavtrack[sumo]" in msg, msg
