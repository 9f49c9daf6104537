"""``uavtrack design`` (issue 25): space.toml refused key by key, and a design over a tiny space
on quick grids that picks the known best, resumes after an interrupt without re-solving, gives
the same results on 1 or 2 workers, and survives a killed Ray node with identical results.

The tiny space: the base is a 13 × 13-position, 60°-heading quick grid (30,420 states, K = 6,
N_p = 20; a unit costs about a second of CPU); its candidates cross the command set C (the
paper's five commands, or only level and right rolls, which cannot hold the target in the
camera's band on the left: known bad) with N_p (10 or 20). The screen solves them on a
coarser grid first and keeps the better half for full scale.
"""

from __future__ import annotations

import csv
import json
import textwrap
import time
from pathlib import Path

import pytest

from design_bases import tiny_base
from uavtrack import load_config
from uavtrack.cli import main
from uavtrack.design_search import design, load_space
from uavtrack.exceptions import ConfigError

ray = pytest.importorskip("ray", reason="the design extra (Ray) is not installed")

BASE = tiny_base("quick-stochastic")

GOOD_C = [-30.0, -15.0, 0.0, 15.0, 30.0]
BAD_C = [0.0, 15.0, 30.0]

SPACE = f"""\
[search]
"uav.roll_commands_deg" = [{GOOD_C}, {BAD_C}]
"solver.samples" = [10, 20]

[evaluate]
targets = ["stochastic"]
runs = 4
minutes = 2
standoff = 100

[constraints]
lost_sight = "any"
flash_budget = "64K"

[screen]
rungs = 2
eta = 2
runs = 3
minutes = 1
"""

DECISIVE = ("level", "key", "candidate", "states", "bin_bytes", "mean_g", "promoted", "chosen")
"""design.csv columns that must not depend on workers, failures or resuming (the rest are
timings and memory)."""


def _write(folder: Path, space: str = SPACE) -> tuple[Path, Path]:
    base, sp = folder / "base.toml", folder / "space.toml"
    base.write_text(BASE)
    sp.write_text(space)
    return base, sp


def _table(out: Path) -> list[dict[str, str]]:
    with (out / "design.csv").open() as f:
        rows = list(csv.DictReader(f))
    keep = [k for k in rows[0] if k in DECISIVE or "@" in k]
    return [{k: r[k] for k in keep} for r in rows]


def _check_known_best(out: Path) -> None:
    rows = _table(out)
    top = [r for r in rows if r["level"] == "1"]
    assert len(top) == 2 and len(rows) == 6
    # The screen kept the two cheapest of level 0 by the measured table.
    low = sorted((r for r in rows if r["level"] == "0"), key=lambda r: float(r["mean_g"]))
    assert {r["key"] for r in low[:2] if r["promoted"]} == {r["key"] for r in low[:2]}
    chosen = [r for r in rows if r["chosen"]]
    assert len(chosen) == 1 and chosen[0]["level"] == "1"
    assert float(chosen[0]["mean_g"]) == min(float(r["mean_g"]) for r in top)
    # The known-bad command set (no left roll) lost at level 0, by a wide margin.
    bad = [r for r in rows if "roll_commands_deg=[0,15,30]" in r["candidate"]]
    assert bad and all(r["level"] == "0" and not r["promoted"] for r in bad)
    assert min(float(r["mean_g"]) for r in bad) > 2 * float(chosen[0]["mean_g"])
    best = out / "best"
    cfg = load_config(best / "config.toml")
    assert list(cfg.uav.roll_commands_deg) == GOOD_C
    assert (best / "policy.bin").stat().st_size == int(chosen[0]["bin_bytes"])
    assert (best / "policy.npz").stat().st_size > 0
    html = (out / "report.html").read_text()
    assert "Pareto" in html and chosen[0]["key"] in html


# -- space.toml is validated strictly -------------------------------------------------------


@pytest.mark.parametrize(
    ("body", "named"),
    [
        ('[search]\n"solver.perid" = [1.0]\n', ["search.solver.perid", "solver.period"]),
        ('[search]\n"solver.period" = [2.0, -1.0]\n', ["search.solver.period", "-1.0", "> 0"]),
        ('[search]\n"solver.horizon" = 5\n', ["search.solver.horizon", "5", "list of values"]),
        (
            '[search]\n"solver.sampling" = ["mc", "halton"]\n',
            ["solver.sampling", "'halton'", "'lhs'"],
        ),
        ("[search]\nreplan = [0.25]\n", ["search.replan", "0.25", "multiple of 0.1"]),
        ('[search]\n"grid.position.step" = [35.0]\n', ["grid.position", "35"]),
        ('[serach]\n"solver.period" = [1.0]\n', ["serach", "[search]"]),
        ('[search]\n"solver.period" = [1.0]\n[evaluate]\nruns = 1\n', ["evaluate.runs", ">= 2"]),
        (
            '[search]\n"solver.period" = [1.0]\n[evaluate]\ntargets = ["evasive"]\n',
            ["evaluate.targets", "'evasive'", "'sumo'", "replay:FILE"],
        ),
        (
            '[search]\n"solver.period" = [1.0]\n[evaluate]\ntargets = ["replay:none.csv"]\n',
            ["evaluate.targets", "none.csv"],
        ),
        (
            '[search]\n"solver.period" = [1.0]\n[constraints]\nflash_budget = "lots"\n',
            ["constraints.flash_budget", "'lots'", "64K"],
        ),
        ('[search]\n"solver.period" = [1.0]\n[screen]\nkeep = 2\n', ["screen.keep", "eta"]),
        ("[evaluate]\nruns = 4\n", ["search", "at least one setting"]),
        (
            '[search]\n"solver.period" = [1.0]\n[evaluate]\naircraft = "zagi"\n',
            ["evaluate.aircraft", "'zagi'", "truth_model = 'jsbsim'"],
        ),
    ],
)
def test_bad_space_is_refused_naming_the_key(tmp_path: Path, body: str, named: list[str]) -> None:
    base, sp = _write(tmp_path, body)
    with pytest.raises(ConfigError) as err:
        load_space(sp, load_config(base))
    for text in [str(sp), *named]:
        assert text in str(err.value), str(err.value)


def test_bad_space_on_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    base, sp = _write(tmp_path, '[search]\n"uav.airspeed" = [18.0, 20.0]\n')
    assert main(["design", "--config", str(base), "--space", str(sp), "-o", "x"]) == 2
    err = capsys.readouterr().err
    assert "search.uav.airspeed: unknown setting" in err and "solver.period" in err


def test_space_ranges_and_candidates(tmp_path: Path) -> None:
    text = textwrap.dedent(
        """\
        [search]
        solver.horizon = { start = 3, stop = 9, step = 3 }
        replan = ["hold", 0.5]
        """
    )
    base, sp = _write(tmp_path, text)
    space = load_space(sp, load_config(base))
    cands = space.candidates()
    assert [c.config.solver.horizon for c in cands] == [3, 3, 6, 6, 9, 9]
    assert [c.replan for c in cands] == [None, 0.5] * 3
    assert len({c.key for c in cands}) == 6


def test_a_replay_too_short_for_the_runs_is_refused(tmp_path: Path) -> None:
    rows = "\n".join(f"{t},{2.0 * t},0.0" for t in range(101))
    (tmp_path / "held-out.csv").write_text("t,x,y\n" + rows + "\n")
    body = '[search]\n"solver.period" = [1.0]\n[evaluate]\ntargets = ["replay:held-out.csv"]\n'
    base, sp = _write(tmp_path, body)
    with pytest.raises(ConfigError) as err:
        load_space(sp, load_config(base))
    msg = str(err.value)
    assert "evaluate.targets" in msg and "360 s" in msg and "covers 100 s" in msg, msg
    ok = body + "minutes = 0.5\nwarmup = 60\n"
    sp.write_text(ok)
    space = load_space(sp, load_config(base))
    assert [t.label for t in space.evaluate.targets] == ["replay:held-out.csv"]


def test_a_command_set_brings_its_roll_step(tmp_path: Path) -> None:
    """Searching C sets the roll step Δ to the set's spacing (the config requires it)."""
    body = '[search]\n"uav.roll_commands_deg" = [[-30.0, -15.0, 0.0, 15.0, 30.0], ' + (
        "[-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]]\n"
    )
    base, sp = _write(tmp_path, body)
    cands = load_space(sp, load_config(base)).candidates()
    assert [c.config.uav.roll_step_deg for c in cands] == [15.0, 10.0]


def test_a_command_set_the_measured_roll_library_lacks_is_refused(tmp_path: Path) -> None:
    """With a measured (csv) roll library, a candidate whose commands it does not hold is
    refused when the space is read, naming the candidate and identify-roll."""
    body = '[search]\n"uav.roll_commands_deg" = [[-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]]\n'
    base, sp = _write(tmp_path, body)
    base.write_text('preset = "j3cub-stochastic"\n')
    with pytest.raises(ConfigError) as err:
        load_space(sp, load_config(base))
    msg = str(err.value)
    assert str(sp) in msg and "search.uav.roll_commands_deg = [-30,-20,-10,0,10,20,30]" in msg
    assert "j3cub-roll.csv" in msg and "identify-roll" in msg, msg
    # The library's own commands at a shorter hold are fine.
    sp.write_text('[search]\n"solver.period" = [1.0, 2.0]\n')
    assert len(load_space(sp, load_config(base)).candidates()) == 2


# -- designs -------------------------------------------------------------------------------


def _interrupted_then_resumed(folder: Path, **kw: object) -> list[dict[str, str]]:
    """A design interrupted after its second candidate unit, then run again: only the
    unfinished units are solved, it picks the known best, and a third run solves nothing."""
    base, sp = _write(folder)
    out = folder / "design"
    seen: list[str] = []

    def interrupt(event: str, key: str) -> None:
        if event == "computed" and key.startswith("c-"):
            seen.append(key)
            if len(seen) == 2:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        design(base, sp, out, on_unit=interrupt, **kw)  # type: ignore[arg-type]
    assert not (out / "design.csv").exists()
    finished = {p.parent.name for p in (out / "units").glob("c-*/result.json")}
    assert finished == set(seen)
    r = design(base, sp, out, **kw)  # type: ignore[arg-type]
    assert set(r.reused) >= finished
    # 4 candidates at level 0 and 2 at level 1, of which 2 were finished before.
    assert r.solves == 6 - len(finished) == 4
    _check_known_best(out)
    table = _table(out)
    again = design(base, sp, out, **kw)  # type: ignore[arg-type]
    assert again.solves == 0 and again.computed == []
    assert _table(out) == table
    return table


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, str]]:
    """The tiny design run in this process (one worker), interrupted and resumed."""
    return _interrupted_then_resumed(tmp_path_factory.mktemp("in-process"), use_ray=False)


def test_design_in_process_resumes_and_picks_the_known_best(
    reference: list[dict[str, str]],
) -> None:
    assert len(reference) == 6


@pytest.fixture
def local_ray():  # type: ignore[no-untyped-def]
    """A local Ray of 2 workers, loopback only (stopped before the multi-node test starts
    its own)."""
    from uavtrack.design_search import search

    if ray.is_initialized():
        ray.shutdown()
    stop = search.start_ray(workers=2)
    assert stop is not None
    # The local Ray listens on the loopback address only.
    assert [n["NodeManagerAddress"] for n in ray.nodes()] == ["127.0.0.1"]
    assert ray.cluster_resources()["CPU"] == 2
    yield ray
    stop()


def test_design_on_ray_resumes_picks_the_known_best_and_matches_one_worker(
    tmp_path: Path, reference: list[dict[str, str]], local_ray: object
) -> None:
    """The same design on a local Ray of 2 workers: interrupted and resumed, and the table
    is the one-worker table (results do not depend on the number of workers)."""
    assert _interrupted_then_resumed(tmp_path) == reference


def test_design_survives_a_killed_node(tmp_path: Path, reference: list[dict[str, str]]) -> None:
    """A multi-node Ray on this machine (``ray.cluster_utils.Cluster``): a head without CPUs
    and two 1-CPU worker nodes; the node that did not finish the first candidate (so is
    running one, or has just finished it) is killed. Ray reruns a unit it was running
    elsewhere and the table is the one of a run in this process."""
    from ray.cluster_utils import Cluster

    if ray.is_initialized():
        ray.shutdown()
    base, sp = _write(tmp_path)
    node_args = {"node_ip_address": "127.0.0.1", "object_store_memory": 80 << 20}
    cluster = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 0, "include_dashboard": False, **node_args},
    )
    try:
        workers = [cluster.add_node(num_cpus=1, **node_args) for _ in range(2)]
        cluster.wait_for_nodes()
        out = tmp_path / "cluster"
        killed: list[str] = []
        kill_unix: list[float] = []
        after: list[str] = []

        def result_of(key: str) -> dict[str, object]:
            return json.loads((out / "units" / key / "result.json").read_text())

        def kill(event: str, key: str) -> None:
            if event != "computed" or not key.startswith("c-"):
                return
            if killed:
                after.append(key)
                return
            other = next(w for w in workers if w.node_id != result_of(key)["node"])
            killed.append(other.node_id)
            kill_unix.append(time.time())
            cluster.remove_node(other, allow_graceful=False)

        r = design(base, sp, out, address=cluster.address, on_unit=kill)
        assert killed and r.solves == 6 and len(after) == 5
        # Everything that finished after the kill ran on the node that lived. The killed node
        # may have finished its unit in the moment before the kill (its result already with
        # the driver, reported later): at most that one unit, finished before the kill.
        on_killed = [result_of(k) for k in after if result_of(k)["node"] == killed[0]]
        assert len(on_killed) <= 1
        assert all(float(str(u["finished_unix"])) < kill_unix[0] for u in on_killed)
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert _table(out) == reference
    _check_known_best(out)


def test_replan_variants_share_one_solve_and_fly_as_alone(tmp_path: Path) -> None:
    """A candidate unit solves its config once and flies it at each re-planning period: a
    period flown beside another gives the runs it gives flown alone (so resuming a job with
    some of its periods on disk changes no figure), and every period carries the one
    binary's figures. The driver pairs the runs with LGVF's: a policy paired with LGVF's
    own records gives exactly 0."""
    from uavtrack.design_search.space import EvalSpec
    from uavtrack.design_search.unit import baseline_unit, candidate_unit, paired

    base, _ = _write(tmp_path)
    cfg = load_config(base)
    plan = EvalSpec(runs=2, minutes=0.5, warmup=10.0, standoff=100.0)
    both = candidate_unit(cfg, [None, 1.0], cfg, plan)
    alone = candidate_unit(cfg, [1.0], cfg, plan)
    assert [r["replan"] for r in both["results"]] == [None, 1.0]
    assert both["bin"] == alone["bin"]  # (the npz is a zip: its bytes carry a time)
    assert both["results"][1]["targets"] == alone["results"][0]["targets"]
    assert both["results"][0]["targets"] != both["results"][1]["targets"]
    assert {r["shared_solve"] for r in both["results"]} == {2}
    assert len({r["solve_s"] for r in both["results"]}) == 1
    lgvf = baseline_unit(cfg, plan.targets[0], plan)
    same = paired({"target": "stochastic", "records": lgvf["records"]}, lgvf, plan)
    assert [(p["diff"], p["diff_lo"], p["diff_hi"]) for p in same] == [(0.0, 0.0, 0.0)]
    with pytest.raises(ValueError, match="no re-planning period"):
        candidate_unit(cfg, [], cfg, plan)
