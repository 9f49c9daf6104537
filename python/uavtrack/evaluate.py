"""Multi-run closed-loop evaluation: the paper's Table 7 and Tables 8–9, from simulation.

:func:`evaluate` flies every controller on the same runs (run r of the seed gives every
controller and every wind the same target track, start and disturbances: common random
numbers) for each steady wind speed, and collects the statistics of :mod:`uavtrack.sim.metrics`
over the window after the warm-up. :class:`Evaluation` prints them as a Table 7-style table
(statistics × controllers, at the first wind speed) and Tables 8/9-style tables (statistics ×
wind speeds, one per controller), every entry the mean ± the standard deviation over runs (or,
with ``spread="se"``, ± its standard error), and writes them as CSV and JSON (atomically: a
temporary file, then a rename).

Because every controller meets the same runs, two controllers are best compared run by run:
:meth:`Evaluation.paired` gives the per-run differences of a statistic between controllers A
and B at one wind (A − B in run r, for every run r), their mean, its standard error and a t
interval, the relative difference and the losses of sight of each (:class:`PairedDifference`);
:meth:`Evaluation.paired_table` shows them for every policy against every baseline.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uavtrack import _core
from uavtrack._utils.choices import SPREADS
from uavtrack._utils.fields import check_arg, choice, integer, number, numbers
from uavtrack._utils.format import fmt_stat, text_table
from uavtrack._utils.io import write_atomic
from uavtrack._utils.progress import Progress
from uavtrack.policy import Policy
from uavtrack.sim import (
    STATISTICS,
    TRACK_STATISTICS,
    BinaryPolicyController,
    Controller,
    LibraryController,
    Metrics,
    PolicyController,
    Scenario,
    Statistic,
    TargetModel,
    aggregate,
    as_controller,
    check_decision_period,
    flight_scenario,
    roll_share_key,
    simulate_batch,
    wind_vector,
    world_config,
)
from uavtrack.sim._checks import MINUTES, RUNS, SEED

__all__ = [
    "PAIRED_STATISTIC",
    "PAPER_TABLE7",
    "PAPER_TABLE8",
    "PAPER_TABLE9",
    "SPREADS",
    "TRACK_PAIRED",
    "Evaluation",
    "PairedDifference",
    "RunRecord",
    "Table",
    "evaluate",
]

PAPER_TABLE7: dict[str, dict[str, float]] = {
    "γ*": {
        "azimuth_min_deg": -166.7,
        "azimuth_max_deg": 16.63,
        "azimuth_var_deg2": 1026.8,
        "rho_mean": 150.9,
        "rho_var": 2104.0,
        "g_mean": 10.76,
        "lost_count": 1,
    },
    "μ*": {
        "azimuth_min_deg": -140.3,
        "azimuth_max_deg": 20.19,
        "azimuth_var_deg2": 663.3,
        "rho_mean": 131.8,
        "rho_var": 1372.0,
        "g_mean": 7.753,
        "lost_count": 0,
    },
}
"""The paper's Table 7 (15-minute flights; lost-sight counts from Section 4.4's text)."""
PAPER_TABLE8: dict[float, dict[str, float]] = {
    3.0: {
        "azimuth_min_deg": -165.5,
        "azimuth_max_deg": 61.09,
        "azimuth_var_deg2": 1378.0,
        "rho_mean": 158.5,
        "rho_var": 2967.0,
        "g_mean": 12.28,
    },
    4.5: {
        "azimuth_min_deg": -164.6,
        "azimuth_max_deg": 55.16,
        "azimuth_var_deg2": 1273.0,
        "rho_mean": 182.4,
        "rho_var": 5890.0,
        "g_mean": 14.81,
    },
    6.0: {
        "azimuth_min_deg": -172.3,
        "azimuth_max_deg": 86.15,
        "azimuth_var_deg2": 2318.0,
        "rho_mean": 217.5,
        "rho_var": 9415.0,
        "g_mean": 23.74,
    },
}
"""The paper's Table 8: γ* in steady wind (Aviones simulation; not run at 7.5 m/s)."""
PAPER_TABLE9: dict[float, dict[str, float]] = {
    3.0: {
        "azimuth_min_deg": -132.0,
        "azimuth_max_deg": 8.688,
        "azimuth_var_deg2": 634.7,
        "rho_mean": 138.8,
        "rho_var": 1692.0,
        "g_mean": 7.813,
    },
    4.5: {
        "azimuth_min_deg": -136.1,
        "azimuth_max_deg": 20.22,
        "azimuth_var_deg2": 954.6,
        "rho_mean": 140.0,
        "rho_var": 2385.0,
        "g_mean": 8.846,
    },
    6.0: {
        "azimuth_min_deg": -152.6,
        "azimuth_max_deg": 30.5,
        "azimuth_var_deg2": 927.3,
        "rho_mean": 146.3,
        "rho_var": 2542.0,
        "g_mean": 9.244,
    },
    7.5: {
        "azimuth_min_deg": -131.5,
        "azimuth_max_deg": 45.52,
        "azimuth_var_deg2": 1529.0,
        "rho_mean": 190.8,
        "rho_var": 8181.0,
        "g_mean": 15.82,
    },
}
"""The paper's Table 9: μ* in steady wind (Aviones simulation)."""

# SPREADS, what the ± of the tables shows (sd or se), is defined in uavtrack._utils.choices
# (the CLI's --help shows it without loading the simulator) and exported from here.
PAIRED_STATISTIC = "g_mean"
"""The statistic paired comparisons difference by default: the mean cost g, what the policies
minimize."""
TRACK_PAIRED: tuple[str, ...] = ("geo_rms_m", "geo_p95_m", "track_share", "track_losses")
"""The track-quality statistics an evaluation flown on a camera also compares paired (its
:meth:`Evaluation.paired_statistics`)."""

_WINDS = numbers(ge=0, min_length=1, unit="m/s")
_SPREAD = choice(SPREADS)
_LEVEL = number(gt=0, lt=1)
_WIND_DIRECTION = number(unit="deg")
_BATCH_SIZE = integer(ge=1, unit="runs")


@dataclass(frozen=True)
class RunRecord:
    """The statistics of one run of one controller at one wind speed (m/s)."""

    controller: str
    wind: float
    run: int
    metrics: Metrics


def _roll_stats(commands_deg: Sequence[float]) -> tuple[Statistic, ...]:
    return tuple(
        Statistic(
            f"roll_share_{roll_share_key(c)}", f"roll {c:+.0f}°" if c else "roll 0°", "%", 100.0
        )
        for c in commands_deg
    )


def _cell(mean: float, sd: float) -> str:
    return f"{fmt_stat(mean)} ± {fmt_stat(sd)}"


_SPREAD_TEXT = {"sd": "mean ± sd over runs", "se": "mean ± standard error over runs"}


@dataclass(frozen=True)
class PairedDifference:
    """A paired comparison of controllers ``a`` and ``b`` at one ``wind`` (m/s) on common
    random numbers: run r of both met the same target track, start and disturbances, so the
    per-run differences ``differences[i]`` = A − B in run ``runs[i]`` of ``statistic``
    (displayed units, ``unit``) remove what the runs share. ``mean`` is their mean, ``se`` its
    standard error (sample sd with divisor n − 1, over √n; NaN for one run), ``ci`` the
    ``level`` t interval mean ± t_{(1+level)/2, n−1}·se; ``relative`` is 100·mean/``mean_b``
    (%, the change from B; NaN when B's mean is 0). ``lost_a`` / ``lost_b``: the losses of
    sight (field-of-regard exits) of each, total over the runs; ``lost_per_run_a`` /
    ``lost_per_run_b`` their means per run."""

    a: str
    b: str
    wind: float
    statistic: str
    label: str
    unit: str
    runs: tuple[int, ...]
    values_a: tuple[float, ...]
    values_b: tuple[float, ...]
    differences: tuple[float, ...]
    mean_a: float
    mean_b: float
    mean: float
    se: float
    ci: tuple[float, float]
    level: float
    relative: float
    lost_a: int
    lost_b: int
    lost_per_run_a: float
    lost_per_run_b: float
    dropped: tuple[int, ...] = ()
    """Runs left out because the statistic is NaN in A or B (a geolocation error of a run that
    never had a track in its window); empty for every statistic but the track's."""

    @property
    def n(self) -> int:
        """The number of paired runs."""
        return len(self.runs)

    @property
    def resolved(self) -> bool:
        """Whether the interval excludes 0 (the difference is resolved at ``level``)."""
        lo, hi = self.ci
        return bool(lo > 0 or hi < 0)

    def summary(self) -> str:
        """One line: A − B = mean ± se (level interval), relative, losses of sight."""
        lo, hi = self.ci
        return (
            f"{self.a} − {self.b}, {self.label} at {self.wind:g} m/s over {self.n} paired "
            f"runs: {fmt_stat(self.mean)} ± {fmt_stat(self.se)} (se), "
            f"{100 * self.level:g} % interval [{fmt_stat(lo)}, {fmt_stat(hi)}] "
            f"({_percent(self.relative)} of {self.b}'s {fmt_stat(self.mean_b)}); lost "
            f"sight {self.lost_a} vs {self.lost_b} times "
            f"({fmt_stat(self.lost_per_run_a)} vs {fmt_stat(self.lost_per_run_b)} per run)"
            + (f"; {len(self.dropped)} run(s) without a track left out" if self.dropped else "")
        )

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict of every field (and ``n``, ``resolved``)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["wind_mps"] = out.pop("wind")
        for k in ("runs", "values_a", "values_b", "differences", "ci", "dropped"):
            out[k] = list(out[k])
        if not self.dropped:
            del out["dropped"]
        return out | {"n": self.n, "resolved": self.resolved}


def _percent(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{x:+.1f} %"


@dataclass(frozen=True)
class Table:
    """One table of an evaluation, for any renderer: ``title``, ``header`` and ``rows`` of
    cells (the first column names the statistic, the others are mean ± sd or the unit)."""

    title: str
    header: list[str]
    rows: list[list[str]]

    def text(self) -> str:
        """The table as plain text (first column left-aligned, the rest right-aligned)."""
        return text_table(self.header, self.rows, title=self.title)


@dataclass
class Evaluation:
    """The results of :func:`evaluate`: one :class:`RunRecord` per (controller, wind, run),
    and the settings that produced them."""

    controllers: list[str]
    descriptions: list[str]
    winds: list[float]
    runs: int
    minutes: float
    seed: int
    target: str
    settings: dict[str, Any]
    commands_deg: tuple[float, ...]
    """The roll set C of the world config, deg (the roll-share rows)."""
    records: list[RunRecord] = field(default_factory=list)
    roles: list[str] = field(default_factory=list)
    """Per controller, ``"policy"`` (a solved policy, flown from its tables or its binary) or
    ``"baseline"``: :meth:`default_pairs` pairs every policy with every baseline."""

    def __repr__(self) -> str:
        return (
            f"Evaluation(controllers={self.controllers}, target={self.target!r}, "
            f"winds={self.winds}, runs={self.runs}, minutes={self.minutes:g}, "
            f"seed={self.seed}, records={len(self.records)})"
        )

    @property
    def tracked(self) -> bool:
        """Whether the runs flew on a camera and a tracker (issue 22): the track statistics
        are then in the tables, the JSON and the paired comparisons."""
        return any(r.metrics.tracked for r in self.records)

    @property
    def statistics(self) -> tuple[Statistic, ...]:
        """The table rows: :data:`uavtrack.sim.metrics.STATISTICS`, the roll-command shares
        and, flown on a camera, :data:`uavtrack.sim.metrics.TRACK_STATISTICS`."""
        rows = STATISTICS + _roll_stats(self.commands_deg)
        return rows + TRACK_STATISTICS if self.tracked else rows

    @property
    def paired_statistics(self) -> tuple[str, ...]:
        """What :meth:`to_dict` and the CLI compare paired: the mean cost g, and flown on a
        camera the track statistics of :data:`TRACK_PAIRED` too."""
        return (PAIRED_STATISTIC, *TRACK_PAIRED) if self.tracked else (PAIRED_STATISTIC,)

    def runs_of(self, controller: str, wind: float) -> list[Metrics]:
        """The per-run statistics of a controller at a wind speed."""
        return [
            r.metrics
            for r in self.records
            if r.controller == controller and math.isclose(r.wind, wind, abs_tol=1e-9)
        ]

    def summary(self) -> list[dict[str, Any]]:
        """Rows {controller, wind_mps, statistic, label, unit, mean, sd, runs}; displayed units
        (roll shares and the time in FOV in %)."""
        rows = []
        for c in self.controllers:
            for w in self.winds:
                ms = self.runs_of(c, w)
                if not ms:
                    continue
                for st in self.statistics:
                    m, s = aggregate(ms, st.key)
                    rows.append(
                        {
                            "controller": c,
                            "wind_mps": w,
                            "statistic": st.key,
                            "label": st.label,
                            "unit": st.unit,
                            "mean": m * st.scale,
                            "sd": s * st.scale,
                            "runs": len(ms),
                        }
                    )
        return rows

    def _cells(self, controller: str, wind: float, spread: str) -> list[str]:
        ms = self.runs_of(controller, wind)
        root = math.sqrt(len(ms)) if spread == "se" else 1.0
        out = []
        for st in self.statistics:
            m, s = aggregate(ms, st.key)
            out.append(_cell(m * st.scale, s * st.scale / root))
        return out

    def table7(self, wind: float | None = None, *, spread: str = "sd") -> Table:
        """Table 7-style: statistics × controllers at ``wind`` (default: the first speed);
        ``spread``: ± the sd over runs (``"sd"``) or the standard error of the mean (``"se"``)."""
        spread = check_arg("spread", spread, _SPREAD)
        w = self.winds[0] if wind is None else wind
        cols = [self._cells(c, w, spread) for c in self.controllers]
        rows = [
            [st.label, *(col[i] for col in cols), st.unit] for i, st in enumerate(self.statistics)
        ]
        title = (
            f"Table 7-style: {self.target} target, wind {w:g} m/s, {self.runs} runs × "
            f"{self.minutes:g} min ({_SPREAD_TEXT[spread]})"
        )
        return Table(title, ["statistic", *self.controllers, "unit"], rows)

    def wind_table(self, controller: str, *, spread: str = "sd") -> Table:
        """Tables 8/9-style: statistics × wind speeds for one controller (``spread`` as for
        :meth:`table7`)."""
        spread = check_arg("spread", spread, _SPREAD)
        cols = [self._cells(controller, w, spread) for w in self.winds]
        rows = [
            [st.label, *(col[i] for col in cols), st.unit] for i, st in enumerate(self.statistics)
        ]
        title = (
            f"Tables 8/9-style: {controller} in steady wind, {self.target} target, "
            f"{self.runs} runs × {self.minutes:g} min ({_SPREAD_TEXT[spread]})"
        )
        return Table(title, ["statistic", *(f"{w:g} m/s" for w in self.winds), "unit"], rows)

    def table_list(self, *, spread: str = "sd") -> list[Table]:
        """The Table 7-style table, then (with more than one wind speed) one wind table per
        controller (``spread`` as for :meth:`table7`)."""
        parts = [self.table7(spread=spread)]
        if len(self.winds) > 1:
            parts += [self.wind_table(c, spread=spread) for c in self.controllers]
        return parts

    def tables(self, *, spread: str = "sd") -> str:
        """:meth:`table_list` as plain text, a blank line between tables."""
        return "\n\n".join(t.text() for t in self.table_list(spread=spread))

    # -- paired comparisons ------------------------------------------------------------------

    def _statistic(self, key: str) -> Statistic:
        for st in self.statistics:
            if st.key == key:
                return st
        raise ValueError(
            f"statistic = {key!r}: expected one of {', '.join(st.key for st in self.statistics)}"
        )

    def _by_run(self, controller: str, wind: float) -> dict[int, Metrics]:
        if controller not in self.controllers:
            raise ValueError(
                f"controller = {controller!r}: expected one of "
                f"{', '.join(map(repr, self.controllers))}"
            )
        got = {
            r.run: r.metrics
            for r in self.records
            if r.controller == controller and math.isclose(r.wind, wind, abs_tol=1e-9)
        }
        if not got:
            raise ValueError(
                f"wind = {wind:g} m/s: {controller} has no runs there (winds "
                f"{', '.join(f'{w:g}' for w in self.winds)} m/s)"
            )
        return got

    def paired(
        self,
        a: str,
        b: str,
        *,
        wind: float | None = None,
        statistic: str = PAIRED_STATISTIC,
        level: float = 0.95,
    ) -> PairedDifference:
        """The paired comparison A − B of ``statistic`` (a :attr:`statistics` key; default
        the mean cost g) at ``wind`` (default: the first speed), run by run on the runs both
        flew, with a ``level`` t interval (:class:`PairedDifference`). A controller compared
        with itself gives exactly 0 ± 0."""
        from scipy import stats

        st = self._statistic(statistic)
        level = check_arg("level", level, _LEVEL)
        w = self.winds[0] if wind is None else float(wind)
        ra, rb = self._by_run(a, w), self._by_run(b, w)
        runs = tuple(sorted(set(ra) & set(rb)))
        if not runs:
            raise ValueError(f"{a} and {b} flew no common runs at {w:g} m/s")
        va = np.array([ra[r].value(st.key) for r in runs], dtype=np.float64) * st.scale
        vb = np.array([rb[r].value(st.key) for r in runs], dtype=np.float64) * st.scale
        bad = np.isnan(va) | np.isnan(vb)
        dropped = tuple(r for r, b in zip(runs, bad, strict=True) if b)
        if dropped:
            runs = tuple(r for r, b in zip(runs, bad, strict=True) if not b)
            va, vb = va[~bad], vb[~bad]
            if not runs:
                raise ValueError(f"{a} and {b}: {st.key} is NaN in every run at {w:g} m/s")
        d = va - vb
        n = d.size
        mean = float(d.mean())
        if n > 1:
            se = float(d.std(ddof=1)) / math.sqrt(n)
            half = float(stats.t.ppf(0.5 + level / 2, n - 1)) * se
            ci = (mean - half, mean + half)
        else:
            se, ci = float("nan"), (float("nan"), float("nan"))
        mean_b = float(vb.mean())
        lost_a = [ra[r].lost_count for r in runs]
        lost_b = [rb[r].lost_count for r in runs]
        return PairedDifference(
            a=a,
            b=b,
            wind=w,
            statistic=st.key,
            label=st.label,
            unit=st.unit,
            runs=runs,
            values_a=tuple(va.tolist()),
            values_b=tuple(vb.tolist()),
            differences=tuple(d.tolist()),
            mean_a=float(va.mean()),
            mean_b=mean_b,
            mean=mean,
            se=se,
            ci=ci,
            level=level,
            relative=100.0 * mean / mean_b if mean_b != 0 else float("nan"),
            lost_a=int(sum(lost_a)),
            lost_b=int(sum(lost_b)),
            lost_per_run_a=float(np.mean(lost_a)),
            lost_per_run_b=float(np.mean(lost_b)),
            dropped=dropped,
        )

    def default_pairs(self) -> list[tuple[str, str]]:
        """Every policy against every baseline (by :attr:`roles`), policies first."""
        role = dict(zip(self.controllers, self.roles, strict=False))
        pol = [c for c in self.controllers if role.get(c) == "policy"]
        base = [c for c in self.controllers if role.get(c) == "baseline"]
        return [(p, b) for p in pol for b in base]

    def paired_list(
        self,
        pairs: Sequence[tuple[str, str]] | None = None,
        *,
        statistic: str = PAIRED_STATISTIC,
        level: float = 0.95,
    ) -> list[PairedDifference]:
        """:meth:`paired` for each pair (default: :meth:`default_pairs`) at every wind."""
        chosen = self.default_pairs() if pairs is None else list(pairs)
        return [
            self.paired(a, b, wind=w, statistic=statistic, level=level)
            for a, b in chosen
            for w in self.winds
        ]

    def paired_table(
        self,
        pairs: Sequence[tuple[str, str]] | None = None,
        *,
        statistic: str = PAIRED_STATISTIC,
        level: float = 0.95,
    ) -> Table:
        """The paired comparisons of :meth:`paired_list` as a table: one row per pair and
        wind with both means, the mean difference ± its standard error, the interval, the
        relative difference and the losses of sight (total, and per run)."""
        rows = []
        for pd in self.paired_list(pairs, statistic=statistic, level=level):
            lo, hi = pd.ci
            rows.append(
                [
                    f"{pd.a} − {pd.b}",
                    f"{pd.wind:g}",
                    fmt_stat(pd.mean_a),
                    fmt_stat(pd.mean_b),
                    _cell(pd.mean, pd.se),
                    f"[{fmt_stat(lo)}, {fmt_stat(hi)}]",
                    _percent(pd.relative),
                    f"{pd.lost_a} ({fmt_stat(pd.lost_per_run_a)})",
                    f"{pd.lost_b} ({fmt_stat(pd.lost_per_run_b)})",
                ]
            )
        st = self._statistic(statistic)
        unit = "" if st.unit in ("", "-") else f", {st.unit}"
        title = (
            f"Paired differences (common random numbers): {st.label}{unit}, A − B run by "
            f"run, {self.target} target, {self.runs} runs × {self.minutes:g} min (mean "
            f"of A, of B, of A − B ± its standard error, {100 * level:g} % t interval, "
            "relative to B; lost sight: total (per run))"
        )
        head = [
            "A − B",
            "wind m/s",
            "A",
            "B",
            "difference",
            f"{100 * level:g} % interval",
            "relative",
            "lost sight A",
            "lost sight B",
        ]
        return Table(title, head, rows)

    def paired_to_csv(
        self,
        path: str | Path,
        pairs: Sequence[tuple[str, str]] | None = None,
        *,
        statistic: str | Sequence[str] = PAIRED_STATISTIC,
        level: float = 0.95,
    ) -> Path:
        """The paired comparisons as CSV (one row per statistic, pair and wind; ``statistic``:
        one key or several), atomically."""
        lines = [
            "a,b,wind_mps,statistic,unit,runs,mean_a,mean_b,mean_difference,se,ci_low,"
            "ci_high,level,relative_pct,lost_a,lost_b,lost_per_run_a,lost_per_run_b"
        ]
        keys = [statistic] if isinstance(statistic, str) else list(statistic)
        got = [pd for k in keys for pd in self.paired_list(pairs, statistic=k, level=level)]
        for pd in got:
            a, b = (x.replace('"', '""') for x in (pd.a, pd.b))
            nums = (pd.mean_a, pd.mean_b, pd.mean, pd.se, *pd.ci, pd.level, pd.relative)
            lines.append(
                f'"{a}","{b}",{pd.wind:g},{pd.statistic},"{pd.unit}",{pd.n},'
                + ",".join(f"{x:.10g}" for x in nums)
                + f",{pd.lost_a},{pd.lost_b},{pd.lost_per_run_a:.10g},"
                f"{pd.lost_per_run_b:.10g}"
            )
        return write_atomic(path, "\n".join(lines) + "\n")

    def to_csv(self, path: str | Path) -> Path:
        """The summary as CSV (one row per controller, wind and statistic), atomically."""
        lines = ["controller,wind_mps,statistic,unit,mean,sd,runs"]
        for r in self.summary():
            name = r["controller"].replace('"', '""')
            lines.append(
                f'"{name}",{r["wind_mps"]:g},{r["statistic"]},"{r["unit"]}",'
                f"{r['mean']:.10g},{r['sd']:.10g},{r['runs']}"
            )
        return write_atomic(path, "\n".join(lines) + "\n")

    def to_dict(self) -> dict[str, Any]:
        """Everything: settings, the summary and every run's statistics."""
        return {
            "format": "uavtrack-evaluation",
            "package_version": _core.__version__,
            "controllers": [
                {"name": c, "description": d}
                for c, d in zip(self.controllers, self.descriptions, strict=True)
            ],
            "winds_mps": self.winds,
            "runs": self.runs,
            "minutes": self.minutes,
            "seed": self.seed,
            "target": self.target,
            "settings": self.settings,
            "summary": self.summary(),
            **(
                {
                    "paired": [
                        pd.as_dict()
                        for st in self.paired_statistics
                        for pd in self.paired_list(statistic=st)
                    ]
                }
                if self.default_pairs()
                else {}
            ),
            "records": [
                {
                    "controller": r.controller,
                    "wind_mps": r.wind,
                    "run": r.run,
                    **r.metrics.as_dict(),
                }
                for r in self.records
            ],
        }

    def to_json(self, path: str | Path) -> Path:
        """:meth:`to_dict` as JSON, atomically."""
        text = json.dumps(self.to_dict(), indent=1, ensure_ascii=False, allow_nan=True)
        return write_atomic(path, text + "\n")


def _labels(ctrls: list[Controller]) -> list[str]:
    """Column labels: each controller's name, "(bin)" added for a policy flown from its compact
    binary unless it was given a name; where names still collide (two μ* policies, say) and the
    colliding controllers' configs have more than one name, the name with the config's name;
    then a running number (#2, #3, …) for what still collides."""
    names = [
        f"{c.name} (bin)" if isinstance(c, BinaryPolicyController) and not c.labelled else c.name
        for c in ctrls
    ]
    configs = [None if c.config is None else c.config.name for c in ctrls]

    def by_config(name: str) -> bool:
        group = [cfg for n, cfg in zip(names, configs, strict=True) if n == name]
        return len(group) > 1 and None not in group and len(set(group)) > 1

    out: list[str] = []
    for name, cfg in zip(names, configs, strict=True):
        if cfg is not None and by_config(name):
            name = f"{name} {cfg}"
        base, k = name, 2
        while name in out:
            name, k = f"{base} #{k}", k + 1
        out.append(name)
    return out


def _same_world(ctrls: list[Controller]) -> None:
    cfgs = [c.config for c in ctrls if c.config is not None]
    for c in cfgs[1:]:
        a, b = cfgs[0], c
        for part in ("cost", "camera"):
            if getattr(a, part) != getattr(b, part):
                raise ValueError(
                    f"policies {a.name} and {b.name} differ in [{part}]; they "
                    "would be scored by different costs"
                )
        for k in ("airspeed", "gravity", "altitude"):
            if getattr(a.uav, k) != getattr(b.uav, k):
                raise ValueError(f"policies {a.name} and {b.name} differ in uav.{k}")


def evaluate(
    controllers: Sequence[Controller | Policy],
    target: TargetModel,
    *,
    minutes: float = 15.0,
    runs: int = 20,
    winds: Sequence[float] = (0.0,),
    wind_direction_deg: float = 0.0,
    seed: int = 1,
    scenario: Scenario | None = None,
    progress: bool = False,
    batch_size: int = 100,
) -> Evaluation:
    """Flies each controller (or policy) on ``runs`` runs at each steady wind speed (m/s,
    blowing towards ``wind_direction_deg``, counter-clockwise from +x; the paper's Tables 8–9
    blow east, +x). ``scenario`` gives everything else (warm-up, wind-estimate error,
    observation, truth model, steps); its duration is replaced by warm-up + ``minutes``. The
    metrics window is [warm-up, warm-up + minutes·60 s). Every controller flies the same runs
    (common random numbers), so :meth:`Evaluation.paired` can compare any two run by run.
    A policy decides every T seconds unless given as
    ``PolicyController(policy, replan=S)`` (or :class:`uavtrack.sim.BinaryPolicyController`
    with ``replan``); every controller's decision period is checked against the scenario
    before anything is flown."""
    ctrls = [as_controller(c) for c in controllers]
    if not ctrls:
        raise ValueError("controllers: expected at least one controller or policy")
    _same_world(ctrls)
    runs = check_arg("runs", runs, RUNS)
    minutes = check_arg("minutes", minutes, MINUTES)
    ws = list(check_arg("winds", winds, _WINDS))
    if len(set(ws)) != len(ws):
        raise ValueError(f"winds = {ws!r}: a wind speed is repeated")
    wind_direction_deg = check_arg("wind_direction_deg", wind_direction_deg, _WIND_DIRECTION)
    seed = check_arg("seed", seed, SEED)
    batch_size = check_arg("batch_size", batch_size, _BATCH_SIZE)
    sc = flight_scenario(minutes, scenario).in_world_of(ctrls)
    commands = world_config(ctrls, sc).uav.roll_commands_deg
    for c in ctrls:
        check_decision_period(c, sc)
    labels = _labels(ctrls)
    # Batches of (wind, run) pairs, vectorized; every pair draws from its run's streams.
    pairs = [(w, r) for w in ws for r in range(runs)]
    batches = [pairs[k : k + batch_size] for k in range(0, len(pairs), batch_size)]
    bar = Progress("evaluate", progress)
    total = len(ctrls) * len(pairs)
    done = 0
    ev = Evaluation(
        controllers=labels,
        descriptions=[c.describe() for c in ctrls],
        winds=ws,
        runs=runs,
        minutes=minutes,
        seed=seed,
        target=target.describe(),
        settings=_settings(sc, wind_direction_deg, ctrls, labels),
        commands_deg=tuple(float(c) for c in commands),
        roles=[
            "policy"
            if isinstance(c, PolicyController | BinaryPolicyController | LibraryController)
            else "baseline"
            for c in ctrls
        ],
    )
    for label, ctrl in zip(labels, ctrls, strict=True):
        for batch in batches:
            wind_rows = np.array([wind_vector(w, wind_direction_deg) for w, _ in batch])

            def tick(f: float, done: int = done, n: int = len(batch), label: str = label) -> None:
                bar.update((done + f * n) / total, label)

            trajs = simulate_batch(
                ctrl,
                target,
                scenario=sc,
                seed=seed,
                runs=[r for _, r in batch],
                winds=wind_rows,
                progress=tick,
            )
            for (w, r), tr in zip(batch, trajs, strict=True):
                ev.records.append(RunRecord(label, w, r, tr.metrics()))
            done += len(batch)
    bar.finish()
    return ev


def _settings(
    sc: Scenario, direction: float, ctrls: list[Controller], labels: list[str]
) -> dict[str, Any]:
    ob, tr = sc.observation, sc.truth
    sensor = sc.sensor_of(world_config(ctrls, sc))
    policies = []
    for c in ctrls:
        if c.config is None:
            continue
        entry: dict[str, Any] = {
            "controller": c.name,
            "config": c.config.name,
            "digest": c.config.digest(),
        }
        if isinstance(c, PolicyController | BinaryPolicyController | LibraryController):
            entry |= {"hold_s": c.hold, "replan_s": c.period}
        if isinstance(c, BinaryPolicyController):
            entry["binary"] = c.source
        policies.append(entry)
    return {
        "warmup_s": sc.warmup,
        "window_s": [sc.warmup, sc.duration],
        "wind_direction_deg": direction,
        "wind_error_mps": list(sc.wind_error),
        "wind_error_std_mps": sc.wind_error_std,
        "observation": {
            "noise_std_m": ob.noise_std,
            "velocity": ob.velocity,
            "window_s": ob.window,
        },
        "truth": {"model": type(tr).__name__} | dataclasses.asdict(tr),
        "dt_s": sc.dt,
        "log_dt_s": sc.log_dt,
        "initial_range_m": list(sc.initial_range),
        "world_config": None if sc.config is None else sc.config.name,
        "policies": policies,
        "decision_period_s": {label: c.period for label, c in zip(labels, ctrls, strict=True)},
        **({"sensor": dataclasses.asdict(sensor)} if sensor.camera else {}),
    }
