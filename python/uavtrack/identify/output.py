"""A fit for people and for configs: the text table of the estimates (:func:`table`, what
``uavtrack fit-target`` prints) and the commented ``[target]`` TOML section a config includes
(:func:`to_toml`, :func:`write`). The bodies of :class:`~uavtrack.identify.TargetFit`'s
methods of the same names, documented there."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from uavtrack import _core
from uavtrack._utils.format import fmt_g, text_table
from uavtrack._utils.io import write_atomic
from uavtrack.identify.configs import PARTS, _parts, config_overrides, speed_axis

if TYPE_CHECKING:
    from uavtrack.identify.estimate import Estimate
    from uavtrack.identify.fit import TargetFit


def _interval(e: Estimate, digits: int = 4) -> str:
    if not (math.isfinite(e.low) and math.isfinite(e.high)):
        return "n/a"
    return f"[{fmt_g(e.low, digits)}, {fmt_g(e.high, digits)}]"


def _describe_ci(fit: TargetFit) -> str:
    if fit.noise.get("corrected"):
        return (
            "no intervals: the bootstrap does not repeat the correction for the position "
            "noise (one simulation search per replicate)"
        )
    if fit.bootstrap == 0:
        return "no intervals (bootstrap = 0)"
    failed = f", {fit.failed} failed" if fit.failed else ""
    return (
        f"95 % intervals: moving-block bootstrap over holds, {fit.bootstrap} "
        f"replicates{failed}, blocks of {fit.block} holds, seed {fit.seed}"
    )


def table(fit: TargetFit) -> str:
    """:meth:`TargetFit.table`."""
    rows = [
        (e.key, e.symbol, fmt_g(e.value, 4), _interval(e), e.unit or "-", str(e.holds), e.how)
        for e in fit.estimates.values()
    ]
    head = (
        f"Section 3.3 target model fitted to {len(fit.sources)} track(s), holds of "
        f"T = {fmt_g(fit.period)} s: {fit.n_fit} fitted, {fit.n_heldout} held out "
        f"(every {int(fit.settings['heldout_every'])}th)"
    )
    body = text_table(
        ("key", "symbol", "estimate", "95 % interval", "unit", "holds", "how"),
        rows,
        left={0, 1, 4, 6},
    )
    lines = [head, _noise_line(fit), _describe_ci(fit), body, _speeds_line(fit), _gof_line(fit)]
    lines += [f"WARNING: {w}" for w in fit.warnings]
    return "\n".join(lines)


def _noise_line(fit: TargetFit) -> str:
    n = fit.noise
    if not n:
        return "position noise: not considered"
    sigma = n["position_noise"]
    how = "estimated from the second differences" if n["estimated"] else "given"
    head = f"position noise: white, σ_n = {fmt_g(sigma, 3)} m per coordinate ({how}); "
    if not n["smoothed"]:
        return head + "negligible: the holds come from the samples' chords"
    text = (
        f"holds from the RTS smoother (q = {fmt_g(n['accel_density'], 3)} m²/s³)"
        if n["corrected"]
        else "holds from the RTS smoother through the samples (T = dt)"
    )
    if n["corrected"]:
        text += (
            f"; estimates corrected by simulation (indirect inference, {n['iterations']} "
            f"iterations, gap {n['residual']:.3f}); ϱ and the window from the holds faster "
            f"than {fmt_g(n['turn_floor'], 3)} m/s (slower headings are noise), so ϱ (the "
            "tight turns of slow holds) and the window's rise ν1 are poorly identified: take "
            "them from cleaner tracks or a preset"
        )
    return head + text


def _speeds_line(fit: TargetFit) -> str:
    h = fit.holds.select(~fit.holds.heldout)
    v = np.concatenate([h.v0, h.v1])
    stopped = float(np.mean(v < fit.settings["stopped"]))
    return (
        f"speeds: {fmt_g(float(v.min()), 3)} to {fmt_g(float(v.max()), 4)} m/s, "
        f"mean {fmt_g(float(v.mean()), 3)} m/s, {100 * stopped:.1f} % stopped "
        "(boundary speeds of the fitted holds)"
    )


def _gof_line(fit: TargetFit) -> str:
    if not fit.gof:
        return "goodness of fit: no held-out holds"
    g = fit.gof
    return (
        f"goodness of fit on the {fit.n_heldout} held-out holds (Kolmogorov-Smirnov "
        f"distance, fitted model vs observed; 0 = same distribution): dx {g['dx']:.3f}, "
        f"dy {g['dy']:.3f}, dpsi {g['dpsi']:.3f} (above {fit.gof_level:.3f}: the model "
        "does not fit)"
    )


def to_toml(fit: TargetFit, parts: str = "all") -> str:
    """:meth:`TargetFit.to_toml`."""
    import textwrap

    vals = config_overrides(fit, "all")["target"]
    written = _parts(parts)
    names = ", ".join(Path(s).name for s in fit.sources)
    paragraphs = [
        f"Section 3.3 target model fitted by `uavtrack fit-target` (uavtrack "
        f"{_core.__version__}) to {len(fit.sources)} track(s): {names}.",
        f"Holds of T = {fmt_g(fit.period)} s: {fit.n_fit} fitted, {fit.n_heldout} held "
        f"out (every {int(fit.settings['heldout_every'])}th hold of each track) for the "
        "goodness of fit. The parameters are per hold: solve with [solver] period = "
        f"{fmt_g(fit.period)}.",
        f"{_noise_line(fit)}.",
        f"{_describe_ci(fit)}.",
        _gof_line(fit) + ".",
        *[f"WARNING: {w}." for w in fit.warnings],
        _speeds_line(fit) + ".",
        f"The fitted v̄ is {fmt_g(vals['max_speed'], 6)} m/s: a stochastic config's speed "
        "axis W must stop at or below it (and below the airspeed, 18 m/s in the presets), "
        "e.g. with the step of paper-stochastic or of quick-stochastic:",
    ]
    lines = []
    for k, text in enumerate(paragraphs):
        if k in (2, len(paragraphs) - 1):
            lines.append("#")
        lines += textwrap.wrap(
            text, 98, initial_indent="# ", subsequent_indent="# ", break_on_hyphens=False
        )
    lines.append("#   [grid]")
    for step, who in ((1.0, "paper-stochastic"), (3.0, "quick-stochastic")):
        ax = speed_axis(fit, step, below=18.0)
        lines.append(
            f"#   speed = {{ start = {ax['start']!r}, stop = {ax['stop']!r}, "
            f"step = {ax['step']!r} }}   # {who}"
        )
    lines += ["", "[target]"]
    width = max(len(f"{k} = {v!r}") for k, v in vals.items())
    if written != PARTS["all"]:
        lines.insert(
            -1,
            f"# Written: the {parts} part ({', '.join(written)}); the other "
            "estimates follow as comments, the including config keeps its own.",
        )
    for key, e in fit.estimates.items():
        text = f"{'' if key in written else '# '}{key} = {vals[key]!r}"
        unit = f" ({e.unit})" if e.unit else ""
        ci = _interval(e, 6)
        lines.append(
            f"{text.ljust(width)}   # {e.symbol}{unit}, 95 % {ci}, {e.holds} holds, {e.how}"
        )
    lines.append("")
    return "\n".join(lines)


def write(fit: TargetFit, path: str | os.PathLike[str], parts: str = "all") -> Path:
    """:meth:`TargetFit.write`."""
    dest = Path(path)
    if dest.is_dir():
        raise ValueError(f"{dest}: is a directory; expected a file path")
    return write_atomic(dest, to_toml(fit, parts))
