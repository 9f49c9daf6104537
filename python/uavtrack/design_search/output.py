"""What a design writes: ``DIR/design.csv`` (one row per candidate and level of the screen),
``DIR/report.html`` (the table, the Pareto figures, the screen's savings, the winner's figures)
and ``DIR/best/`` (the winner's ``config.toml``, ``policy.npz`` and ``policy.bin``), each file
atomically."""

from __future__ import annotations

import base64
import csv
import html
import io
import math
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from uavtrack import plots
from uavtrack._utils.format import fmt_g
from uavtrack._utils.io import write_atomic
from uavtrack._utils.memory import format_bytes
from uavtrack.design_search.search import CandidateResult, DesignResult

__all__ = ["csv_rows", "write_best", "write_csv", "write_outputs", "write_report"]

_MIB = 1 << 20


def _num(x: Any, digits: int = 4) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        return "nan" if not math.isfinite(x) else f"{x:.{digits}g}"
    return str(x)


def _setting(v: Any) -> str:
    if isinstance(v, list | tuple):
        return " ".join(fmt_g(x) for x in v)
    return fmt_g(v) if isinstance(v, int | float) and not isinstance(v, bool) else str(v)


def csv_rows(result: DesignResult) -> tuple[list[str], list[list[str]]]:
    """The header and rows of design.csv: per candidate and level, its settings, states,
    solve and evaluation time, peak memory (estimated and measured), binary bytes, the mean
    avg g, and per target and wind the paired difference against LGVF with its 95 %
    interval (absolute and relative) and the losses of sight of both."""
    keys = [k for k, _ in result.space.values]
    pairs: list[tuple[str, float]] = []
    for r in result.rows:
        if r.result is not None:
            for t in r.result["targets"]:
                for p in t["paired"]:
                    if (t["target"], p["wind"]) not in pairs:
                        pairs.append((t["target"], p["wind"]))
    header = [
        "level",
        "key",
        "candidate",
        *keys,
        "states",
        "solve_s",
        "eval_s",
        "solve_cpu_s",
        "eval_cpu_s",
        "solve_shared_by",
        "est_peak_MiB",
        "measured_peak_MiB",
        "est_full_peak_MiB",
        "bin_bytes",
        "mean_g",
    ]
    per = (
        "g",
        "g_lgvf",
        "diff",
        "diff_lo",
        "diff_hi",
        "rel_pct",
        "rel_lo_pct",
        "rel_hi_pct",
        "lost",
        "lost_lgvf",
    )
    for target, wind in pairs:
        header += [f"{target}@{fmt_g(wind)}:{p}" for p in per]
    header += ["promoted", "chosen", "infeasible"]
    rows = []
    for r in result.rows:
        settings = dict(r.candidate.settings)
        res = r.result or {}
        row = [
            str(r.level),
            r.key,
            r.candidate.label,
            *(_setting(settings[k]) for k in keys),
            str(r.config.n_states),
            _num(res.get("solve_s")),
            _num(res.get("eval_s")),
            _num(res.get("solve_cpu_s")),
            _num(res.get("eval_cpu_s")),
            _num(res.get("shared_solve")),
            _num(res["est_peak_bytes"] / _MIB if res else None),
            _num(res["measured_peak_bytes"] / _MIB if res else None),
            _num(r.est_full_peak / _MIB),
            _num(res.get("bin_bytes")),
            _num(r.objective if res else None),
        ]
        found = {(t["target"], p["wind"]): p for t in res.get("targets", []) for p in t["paired"]}
        for pair in pairs:
            p = found.get(pair)
            row += [_num(None if p is None else p[k]) for k in per]
        row += [
            "yes" if r.promoted else "",
            "yes" if r.chosen else "",
            "; ".join(r.infeasible),
        ]
        rows.append(row)
    return header, rows


def write_csv(result: DesignResult) -> Path:
    """Writes ``DIR/design.csv``."""
    header, rows = csv_rows(result)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return write_atomic(result.out / "design.csv", buf.getvalue())


def write_best(result: DesignResult) -> Path | None:
    """Writes ``DIR/best/`` (config.toml, policy.npz, policy.bin) of the winner; None (and
    nothing written) when no candidate meets the constraints."""
    best = result.best
    if best is None:
        return None
    folder = result.out / "best"
    folder.mkdir(exist_ok=True)
    unit = result.out / "units" / best.key
    write_atomic(folder / "policy.bin", (unit / "policy.bin").read_bytes())
    write_atomic(folder / "policy.npz", (unit / "policy.npz").read_bytes())
    replan = best.candidate.replan
    head = (
        f"# uavtrack design: the winner ({best.candidate.label}; unit {best.key})\n"
        f"# fly it re-planning every {fmt_g(replan) + ' s' if replan else 'T (its hold)'}"
        + (f": uavtrack evaluate ... --replan {fmt_g(replan)}\n" if replan else "\n")
    )
    write_atomic(folder / "config.toml", head + best.config.to_toml())
    return folder


def _img(fig: Any, alt: str) -> str:
    data = base64.b64encode(plots.to_png_bytes(fig)).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _pareto(result: DesignResult) -> Any:
    """avg g against binary bytes and against solve time, for the top level's candidates."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), layout="constrained")
    axes = fig.subplots(1, 2)
    top = [r for r in result.rows if r.level == result.levels - 1 and r.result]
    for ax, (field, label, log) in zip(
        axes,
        (("bin_bytes", "binary size (bytes)", True), ("solve_s", "solve time (s)", True)),
        strict=True,
    ):
        xs = [r.result[field] for r in top]  # type: ignore[index]
        ys = [r.objective for r in top]
        colors = [
            "tab:green" if r.chosen else "tab:red" if r.infeasible else "tab:blue" for r in top
        ]
        ax.scatter(xs, ys, c=colors)
        # The Pareto front: no other candidate is both smaller (faster) and cheaper.
        front = sorted(
            (x, y)
            for x, y in zip(xs, ys, strict=True)
            if not any(
                x2 <= x and y2 <= y and (x2, y2) != (x, y) for x2, y2 in zip(xs, ys, strict=True)
            )
        )
        if front:
            ax.plot(*zip(*front, strict=True), color="0.5", lw=1, ls="--", label="Pareto front")
            ax.legend(loc="best")
        if log:
            ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("mean avg g (targets × winds)")
        ax.grid(True, alpha=0.3)
    fig.suptitle("candidates at full scale: green the winner, red infeasible")
    return fig


def _table_html(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    e = html.escape
    head = "".join(f"<th>{e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


_STYLE = """body{font-family:system-ui,sans-serif;max-width:1400px;margin:2em auto;padding:0 1em}
pre{background:#f4f4f4;padding:.8em;overflow-x:auto;font-size:13px}
img{max-width:100%;border:1px solid #ddd;margin:.3em 0}
.wide{overflow-x:auto}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:13px}
th,td{padding:.2em .6em;border-bottom:1px solid #e3e3e3;text-align:right;white-space:nowrap}
thead th{border-bottom:2px solid #999}"""


def _best_summary(best: CandidateResult) -> list[list[str]]:
    rows = []
    assert best.result is not None
    for t in best.result["targets"]:
        for p in t["paired"]:
            rows.append(
                [
                    t["target"],
                    fmt_g(p["wind"]),
                    f"{p['g']:.3f}",
                    f"{p['g_lgvf']:.3f} (r_d {fmt_g(t['standoff_m'])} m)",
                    f"{p['diff']:+.3f} [{p['diff_lo']:+.3f}, {p['diff_hi']:+.3f}]",
                    f"{p['rel_pct']:+.1f} % [{p['rel_lo_pct']:+.1f}, {p['rel_hi_pct']:+.1f}]",
                    f"{p['lost']} vs {p['lost_lgvf']}",
                ]
            )
    return rows


def _work(config: Any) -> int:
    """A solve's work: states × N_p × K (what its time grows with)."""
    return config.n_states * config.solver.samples * config.solver.horizon


def _savings(result: DesignResult) -> str:
    """What the screen saved, in solver work (states × N_p × K) against solving every
    candidate at full scale."""
    if result.levels == 1:
        return "<p>No screen (<code>[screen] rungs = 1</code>): every candidate at full scale.</p>"
    level0 = [r for r in result.rows if r.level == 0]
    # A config solved once per level, whatever the re-planning periods it was flown at.
    distinct = {r.config.digest(): r for r in level0}
    full = sum(_work(r.candidate.config) for r in distinct.values())
    solved = {(r.level, r.config.digest()): r for r in result.rows if r.result}
    spent = sum(_work(r.config) for r in solved.values())
    secs = sum(r.result["solve_s"] for r in solved.values() if r.result) + sum(
        r.result["eval_s"] for r in result.rows if r.result
    )
    finals = sum(1 for r in result.rows if r.level == result.levels - 1)
    if not full:
        return ""
    return (
        f"<p>{len(level0)} candidates ({len(distinct)} distinct configs: those that differ in "
        f"their re-planning period alone share a solve) screened on {result.levels - 1} cheap "
        f"level(s) (position step × {fmt_g(result.space.screen.coarsen)} per level), "
        f"{finals} at full scale; {len(solved)} policies solved. Solver work (states × N_p × "
        f"K): {spent:,} against {full:,} for every config at full scale "
        f"({100 * spent / full:.0f} %); the units' solve + evaluation time {secs:.1f} s.</p>"
    )


def write_report(result: DesignResult, argv: Sequence[str] | None = None) -> Path:
    """Writes ``DIR/report.html``."""
    header, rows = csv_rows(result)
    e = html.escape
    sp = result.space
    ev = sp.evaluate
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>uavtrack design: {e(sp.base.name)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>uavtrack design — {e(sp.base.name)}</h1>",
        f"<p>Targets {e(', '.join(t.label for t in ev.targets))}; truth model "
        f"{e(ev.truth_model)}{' (' + e(ev.aircraft) + ')' if ev.aircraft else ''}; winds "
        f"{', '.join(fmt_g(w) for w in ev.winds)} m/s; {ev.runs} runs × {fmt_g(ev.minutes)} "
        f"min (after {fmt_g(ev.warmup)} s) at full scale, seed {ev.seed}, every candidate on "
        "the same runs as LGVF (common random numbers). Winner: the lowest mean avg g over "
        "targets and winds among the full-scale candidates that lose sight no more often "
        f"than LGVF{'' if sp.constraints.lost_sight == 'baseline' else ' (not required)'}, "
        f"whose binary fits {sp.constraints.flash_budget:,} bytes and whose estimated peak "
        "solve memory fits a node ("
        + (format_bytes(result.node_memory) if result.node_memory else "not known")
        + ").</p>",
    ]
    if argv is not None:
        parts.append(f"<pre>{e(shlex.join(['uavtrack', *argv]))}</pre>")
    best = result.best
    parts.append("<h2>Winner</h2>")
    if best is None:
        parts.append("<p><b>No candidate meets the constraints</b>; see the last column.</p>")
    else:
        assert best.result is not None
        parts += [
            f"<p><b>{e(best.candidate.label)}</b> (unit {best.key}): "
            f"{best.config.n_states:,} states, solved in {best.result['solve_s']:.2f} s, binary "
            f"{best.result['bin_bytes']:,} bytes, estimated peak "
            f"{format_bytes(best.result['est_peak_bytes'])}, measured "
            f"{format_bytes(best.result['measured_peak_bytes'])}. In "
            "<code>best/</code>: config.toml, policy.npz, policy.bin.</p>",
            _table_html(
                [
                    "target",
                    "wind (m/s)",
                    "avg g",
                    "LGVF avg g",
                    "paired diff [95 %]",
                    "relative [95 %]",
                    "lost sight",
                ],
                _best_summary(best),
            ),
        ]
        try:
            from uavtrack.policy import load_policy

            pol = load_policy(result.out / "best" / "policy.npz")
            parts.append(_img(plots.surface(pol), "the winner's control surface"))
        except (OSError, ValueError) as exc:
            parts.append(f"<p>(control surface not drawn: {e(str(exc))})</p>")
    parts += [
        "<h2>Pareto figure</h2>",
        _img(_pareto(result), "avg g against binary size and solve time"),
        "<h2>The screen</h2>",
        _savings(result),
        "<h2>Every candidate</h2>",
        "<p>One row per candidate and level; paired differences are candidate − LGVF in avg g "
        "per target @ wind, with the 95 % t interval over paired runs.</p>",
        f"<div class='wide'>{_table_html(header, rows)}</div>",
        "<h2>Baselines</h2>",
        _table_html(
            ["level:target", "standoff (m)", "unit"],
            [[k, fmt_g(v["standoff_m"]), v["key"]] for k, v in result.baselines.items()],
        ),
        "<h2>Space</h2>",
        f"<pre>{e(sp.text)}</pre>",
        "<details><summary>base config</summary>",
        f"<pre>{e(sp.base.to_toml())}</pre></details>",
        "</body></html>",
    ]
    return write_atomic(result.out / "report.html", "\n".join(parts) + "\n")


def write_outputs(result: DesignResult, argv: Sequence[str] | None = None) -> list[Path]:
    """design.csv, best/ and report.html (in that order: the report draws the winner from
    best/)."""
    out = [write_csv(result)]
    best = write_best(result)
    if best is not None:
        out.append(best)
    out.append(write_report(result, argv))
    return out
