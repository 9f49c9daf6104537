"""A self-contained HTML report of an evaluation (``uavtrack evaluate ... --report DIR``): the
tables (with a baseline, the paired differences of every policy against every baseline), the
figures (embedded as base64 PNG), the configs and seed, and the command line that reproduces
it."""

from __future__ import annotations

import base64
import html
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from uavtrack import plots
from uavtrack._utils.io import write_atomic
from uavtrack.config import Config
from uavtrack.evaluate import Evaluation, Table
from uavtrack.policy import Policy
from uavtrack.sim import BinaryPolicyController, PolicyController

__all__ = ["write_report"]

_STYLE = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}
pre{background:#f4f4f4;padding:.8em;overflow-x:auto;font-size:13px}
img{max-width:100%;border:1px solid #ddd;margin:.3em 0}
h2{border-bottom:1px solid #ccc;padding-bottom:.2em}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:14px}
caption{text-align:left;font-weight:600;padding:.3em 0}
th,td{padding:.25em .7em;border-bottom:1px solid #e3e3e3;text-align:right;white-space:nowrap}
th:first-child,td:first-child{text-align:left}
thead th{border-bottom:2px solid #999}"""


def _img(fig: Any, alt: str) -> str:
    data = base64.b64encode(plots.to_png_bytes(fig)).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _html_table(t: Table) -> str:
    """One evaluation table as an HTML table (caption, header row, one row per statistic)."""
    e = html.escape
    head = "".join(f'<th scope="col">{e(h)}</th>' for h in t.header)
    body = "".join(
        "<tr>"
        + f'<th scope="row">{e(r[0])}</th>'
        + "".join(f"<td>{e(c)}</td>" for c in r[1:])
        + "</tr>"
        for r in t.rows
    )
    return (
        f"<table><caption>{e(t.title)}</caption><thead><tr>{head}</tr></thead>"
        f"<tbody>{body}</tbody></table>"
    )


def write_report(
    folder: str | Path,
    evaluation: Evaluation,
    *,
    controllers: Sequence[Any],
    runs: dict[str, Any],
    config: Config,
    argv: Sequence[str] | None = None,
    spread: str = "sd",
) -> Path:
    """Writes ``folder/report.html``: ``evaluation``'s tables (± as ``spread``: ``"sd"`` or
    ``"se"``, :meth:`~uavtrack.evaluate.Evaluation.table7`) and, when it has a policy and a
    baseline, its paired differences (:meth:`~uavtrack.evaluate.Evaluation.paired_table`); a
    control surface per solved policy in ``controllers`` (a :class:`~uavtrack.policy.Policy` or
    a :class:`~uavtrack.sim.PolicyController`; a policy flown from its binary gets its config
    only), the trajectory, geometry and roll figures of one run per controller (``runs``:
    label → Trajectory; gimbal limits from ``config``), each policy's config and seed, and the
    command line (``argv``, default ``sys.argv``). The folder is created if needed; returns
    the file."""
    out = Path(folder)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--report {out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    cmd = shlex.join(["uavtrack", *(sys.argv[1:] if argv is None else argv)])
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>uavtrack evaluation: {html.escape(evaluation.target)}</title>",
        f"<style>{_STYLE}</style></head><body>",
        f"<h1>uavtrack evaluation — {html.escape(evaluation.target)} target</h1>",
        f"<p>{evaluation.runs} runs × {evaluation.minutes:g} min, winds "
        f"{', '.join(f'{w:g}' for w in evaluation.winds)} m/s, seed {evaluation.seed}.</p>",
        "<h2>Reproduce</h2>",
        f"<pre>{html.escape(cmd)}</pre>",
        "<h2>Tables</h2>",
        *(_html_table(t) for t in evaluation.table_list(spread=spread)),
    ]
    if evaluation.default_pairs():
        parts += [
            "<h2>Paired differences</h2>",
            "<p>Every controller flew the same runs (target track, start and "
            "disturbances per run and wind), so each row differences the statistic run "
            "by run.</p>",
            _html_table(evaluation.paired_table()),
        ]
    for c in controllers:
        policy = c.policy if isinstance(c, PolicyController) else c
        if isinstance(policy, Policy):
            name = "γ*" if policy.is_game else "μ*"
            cfg = policy.config
            parts.append(f"<h2>{name}: {html.escape(cfg.name)} (seed {policy.seed})</h2>")
            parts.append(_img(plots.surface(policy), f"control surface of {name}"))
            parts.append(
                f"<details><summary>config (digest {cfg.digest()[:12]})"
                f"</summary><pre>{html.escape(cfg.to_toml())}</pre></details>"
            )
        elif isinstance(c, BinaryPolicyController) and c.config is not None:
            parts.append(f"<h2>{html.escape(c.describe())}</h2>")
            parts.append(
                f"<details><summary>config (digest {c.config.digest()[:12]})"
                f"</summary><pre>{html.escape(c.config.to_toml())}</pre></details>"
            )
    for label, traj in runs.items():
        parts.append(f"<h2>One run: {html.escape(label)}</h2>")
        parts.append(_img(plots.trajectory(traj, title=f"{label}: trajectories"), label))
        parts.append(_img(plots.geometry(traj, config, title=f"{label}: viewing geometry"), label))
        parts.append(_img(plots.roll(traj, title=f"{label}: roll commands"), label))
    parts.append("</body></html>")
    return write_atomic(out / "report.html", "\n".join(parts) + "\n")
