"""Paired comparisons on common random numbers (``Evaluation.paired``): the per-run differences,
their mean, standard error and t interval against hand computations, a controller against
itself (exactly 0 ± 0), the paired table, its CSV and JSON, ``--spread se`` and the
``uavtrack evaluate`` output."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import uavtrack
from uavtrack import cli, sim
from uavtrack._utils.format import fmt_stat
from uavtrack.evaluate import Evaluation, evaluate
from uavtrack.sim import LGVF, ConstantBank, targets

RUNS = 5
SC = sim.Scenario(duration=60.0, warmup=10.0)


@pytest.fixture(scope="module")
def ev(mu: uavtrack.Policy) -> Evaluation:
    """μ*, LGVF, the orbit and a second LGVF identical to the first, 5 runs at two winds."""
    return evaluate(
        [mu, LGVF(), ConstantBank(-15.0), LGVF()],
        targets.StochasticTarget(),
        minutes=50 / 60,
        runs=RUNS,
        winds=(0.0, 4.5),
        seed=2,
        scenario=SC,
    )


def by_hand(ev: Evaluation, controller: str, wind: float, key: str) -> np.ndarray:
    recs = sorted(
        (r for r in ev.records if r.controller == controller and r.wind == wind),
        key=lambda r: r.run,
    )
    assert [r.run for r in recs] == list(range(RUNS))
    return np.array([r.metrics.value(key) for r in recs])


@pytest.mark.parametrize("wind", [0.0, 4.5])
def test_differences_are_the_per_run_differences(ev: Evaluation, wind: float) -> None:
    pd = ev.paired("μ*", "LGVF 100 m", wind=wind)
    a, b = by_hand(ev, "μ*", wind, "g_mean"), by_hand(ev, "LGVF 100 m", wind, "g_mean")
    assert pd.runs == tuple(range(RUNS)) and pd.n == RUNS and pd.wind == wind
    assert np.array_equal(pd.differences, a - b)
    assert np.array_equal(pd.values_a, a) and np.array_equal(pd.values_b, b)
    assert pd.mean_a == pytest.approx(a.mean()) and pd.mean_b == pytest.approx(b.mean())
    assert pd.relative == pytest.approx(100 * (a - b).mean() / b.mean())
    la = by_hand(ev, "μ*", wind, "lost_count")
    lb = by_hand(ev, "LGVF 100 m", wind, "lost_count")
    assert (pd.lost_a, pd.lost_b) == (int(la.sum()), int(lb.sum()))
    assert pd.lost_per_run_a == pytest.approx(la.mean())
    assert pd.lost_per_run_b == pytest.approx(lb.mean())
    # Another statistic, in displayed units (the FOV share in %).
    fov = ev.paired("μ*", "orbit -15°", wind=wind, statistic="fov_share")
    want = 100 * (
        by_hand(ev, "μ*", wind, "fov_share") - by_hand(ev, "orbit -15°", wind, "fov_share")
    )
    assert np.allclose(fov.differences, want, rtol=0, atol=1e-12) and fov.unit == "%"


def test_interval_against_a_hand_computation(ev: Evaluation) -> None:
    for level in (0.95, 0.8):
        pd = ev.paired("μ*", "LGVF 100 m", level=level)
        d = by_hand(ev, "μ*", 0.0, "g_mean") - by_hand(ev, "LGVF 100 m", 0.0, "g_mean")
        n = d.size
        mean = d.sum() / n
        sd = math.sqrt(((d - mean) ** 2).sum() / (n - 1))
        se = sd / math.sqrt(n)
        t = stats.t.ppf(1 - (1 - level) / 2, n - 1)
        assert t == pytest.approx({0.95: 2.7764451, 0.8: 1.5332063}[level])  # 4 dof, tables
        assert pd.mean == pytest.approx(mean, rel=1e-12)
        assert pd.se == pytest.approx(se, rel=1e-12)
        assert pd.ci == pytest.approx((mean - t * se, mean + t * se), rel=1e-12)
        assert pd.level == level and pd.resolved == (not pd.ci[0] <= 0 <= pd.ci[1])


def test_a_controller_against_itself_is_exactly_zero(ev: Evaluation) -> None:
    for a, b in (
        ("μ*", "μ*"),
        ("LGVF 100 m", "LGVF 100 m"),
        # Two identical controllers on common random numbers fly the same runs.
        ("LGVF 100 m", "LGVF 100 m #2"),
    ):
        for w in ev.winds:
            pd = ev.paired(a, b, wind=w)
            assert pd.differences == (0.0,) * RUNS
            assert (pd.mean, pd.se, pd.ci, pd.relative) == (0.0, 0.0, (0.0, 0.0), 0.0)
            assert pd.lost_a == pd.lost_b and not pd.resolved
            assert "0 ± 0 (se)" in pd.summary()


def test_one_run_and_bad_arguments(mu: uavtrack.Policy, ev: Evaluation) -> None:
    one = evaluate(
        [mu, LGVF()], targets.StochasticTarget(), minutes=0.5, runs=1, seed=2, scenario=SC
    )
    pd = one.paired("μ*", "LGVF 100 m")
    assert pd.n == 1 and math.isnan(pd.se) and all(math.isnan(x) for x in pd.ci)
    assert pd.mean == pd.differences[0] and not pd.resolved
    with pytest.raises(ValueError, match="controller = 'γ\\*': expected one of 'μ\\*'"):
        ev.paired("γ*", "LGVF 100 m")
    with pytest.raises(ValueError, match=r"statistic = 'g': expected one of .*g_mean"):
        ev.paired("μ*", "LGVF 100 m", statistic="g")
    with pytest.raises(ValueError, match="wind = 3 m/s: μ\\* has no runs there"):
        ev.paired("μ*", "LGVF 100 m", wind=3.0)
    with pytest.raises(ValueError, match="level = 1"):
        ev.paired("μ*", "LGVF 100 m", level=1)


def test_paired_table_json_and_csv(tmp_path: Path, ev: Evaluation) -> None:
    assert ev.roles == ["policy", "baseline", "baseline", "baseline"]
    assert ev.default_pairs() == [
        ("μ*", "LGVF 100 m"),
        ("μ*", "orbit -15°"),
        ("μ*", "LGVF 100 m #2"),
    ]
    table = ev.paired_table()
    assert table.title.startswith("Paired differences (common random numbers): avg g(ζ)")
    assert len(table.rows) == 3 * 2  # pairs × winds
    pd = ev.paired("μ*", "orbit -15°", wind=4.5)
    row = table.rows[3]
    assert row[:4] == ["μ* − orbit -15°", "4.5", fmt_stat(pd.mean_a), fmt_stat(pd.mean_b)]
    assert row[4:6] == [
        f"{fmt_stat(pd.mean)} ± {fmt_stat(pd.se)}",
        f"[{fmt_stat(pd.ci[0])}, {fmt_stat(pd.ci[1])}]",
    ]
    assert row[6] == f"{pd.relative:+.1f} %"
    assert row[7:] == [
        f"{pd.lost_a} ({fmt_stat(pd.lost_per_run_a)})",
        f"{pd.lost_b} ({fmt_stat(pd.lost_per_run_b)})",
    ]
    data = json.loads(ev.to_json(tmp_path / "ev.json").read_text())
    assert len(data["paired"]) == 6
    first = data["paired"][0]
    assert first["a"] == "μ*" and first["b"] == "LGVF 100 m" and first["wind_mps"] == 0
    assert first["differences"] == list(ev.paired("μ*", "LGVF 100 m").differences)
    assert first["n"] == RUNS and first["statistic"] == "g_mean"
    lines = ev.paired_to_csv(tmp_path / "p.csv").read_text().splitlines()
    assert lines[0].startswith("a,b,wind_mps,statistic,unit,runs,mean_a,mean_b,mean_difference,se")
    assert len(lines) == 1 + 6 and lines[1].startswith('"μ*","LGVF 100 m",0,g_mean,"-",5,')
    # Pairs given explicitly; no policy, no default pairs (and no 'paired' in the JSON).
    assert len(ev.paired_list([("orbit -15°", "LGVF 100 m")])) == 2
    base = evaluate([LGVF()], targets.StochasticTarget(), minutes=0.5, runs=1, scenario=SC)
    assert base.default_pairs() == [] and "paired" not in base.to_dict()


def test_spread_se_divides_the_sd_by_root_n(ev: Evaluation) -> None:
    sd, se = ev.table7(), ev.table7(spread="se")
    assert sd.title.endswith("(mean ± sd over runs)")
    assert se.title.endswith("(mean ± standard error over runs)")
    g = next(i for i, st in enumerate(ev.statistics) if st.key == "g_mean")
    v = by_hand(ev, "μ*", 0.0, "g_mean")
    assert se.rows[g][1] == f"{fmt_stat(v.mean())} ± {fmt_stat(v.std(ddof=1) / math.sqrt(RUNS))}"
    assert sd.rows[g][1] == f"{fmt_stat(v.mean())} ± {fmt_stat(v.std(ddof=1))}"
    assert ev.tables() == "\n\n".join(t.text() for t in ev.table_list(spread="sd"))
    assert "standard error" in ev.wind_table("μ*", spread="se").title
    with pytest.raises(ValueError, match="spread = 'var': expected one of 'sd', 'se'"):
        ev.table7(spread="var")


def test_cli_evaluate_prints_and_writes_the_paired_differences(
    tmp_path: Path, mu: uavtrack.Policy, capsys: pytest.CaptureFixture[str]
) -> None:
    pol = mu.save(tmp_path / "mu.npz")
    prefix = tmp_path / "res"
    argv = [
        "evaluate",
        "--policy",
        str(pol),
        "--baseline",
        "lgvf",
        "--baseline",
        "orbit",
        "--minutes",
        "0.5",
        "--warmup",
        "10",
        "--runs",
        "3",
        "--wind",
        "0,3",
        "-o",
        str(prefix),
        "--no-progress",
    ]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "Paired differences (common random numbers)" in out
    assert out.count("μ* − LGVF 100 m") == 2 and out.count("μ* − orbit -15°") == 2
    assert "(mean ± sd over runs)" in out and "standard error over runs" not in out
    assert (tmp_path / "res-paired.csv").is_file()
    data = json.loads((tmp_path / "res.json").read_text())
    assert len(data["paired"]) == 4
    assert data["settings"]["decision_period_s"] == {
        "μ*": 2.0,
        "LGVF 100 m": 0.2,
        "orbit -15°": 2.0,
    }
    assert cli.main([*argv, "--spread", "se"]) == 0
    assert "(mean ± standard error over runs)" in capsys.readouterr().out
    # No baseline: no paired table, no paired file.
    assert (
        cli.main(
            [
                "evaluate",
                "--policy",
                str(pol),
                "--minutes",
                "0.5",
                "--warmup",
                "10",
                "--runs",
                "2",
                "-o",
                str(tmp_path / "solo"),
                "--no-progress",
            ]
        )
        == 0
    )
    assert "Paired" not in capsys.readouterr().out
    assert not (tmp_path / "solo-paired.csv").exists()
    assert cli.main([*argv, "--spread", "var"]) == 2


def test_policies_of_different_configs_are_labelled_by_config(mu: uavtrack.Policy) -> None:
    import dataclasses

    from uavtrack.evaluate import _labels
    from uavtrack.sim import LGVF, as_controller

    road = dataclasses.replace(mu, config=mu.config.with_overrides({"name": "road"}))
    ctrls = [as_controller(mu), as_controller(road), LGVF()]
    assert _labels(ctrls) == ["μ* quick-stochastic", "μ* road", "LGVF 100 m"]
    assert _labels([as_controller(mu), as_controller(mu)]) == ["μ*", "μ* #2"]
