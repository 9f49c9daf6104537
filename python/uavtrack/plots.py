"""Figures of the paper from policies, runs and configs (matplotlib, no global state).

One function per figure, each returning a :class:`matplotlib.figure.Figure` of the fixed size
:data:`DEFAULT_SIZE` at :data:`DEFAULT_DPI` (840 × 660 pixels as PNG):

- :func:`surface` — the control surface μ_0 / γ_0 on the (ζ1, ζ2) plane at a slice
  (ζ3, ζ4, ζ5), one colour per roll command, a game policy's mixed states shown apart
  (Figures 4 and 10);
- :func:`trajectory` — UAV and target paths of a run (Figures 13 and 16);
- :func:`geometry` — azimuth with the pan limits, and planar distance, against time
  (Figures 14 and 17);
- :func:`roll` — the roll-command sequence of a run (Figures 15 and 18);
- :func:`target_samples` — sampled target positions after one hold (Figure 9);
- :func:`turn_rate_window` — the turn-rate window h(ν) (Figure 8);
- :func:`cost` — the azimuth penalty g1(ϑ) (Figure 3);
- :func:`target_fit` — how well a fitted Section 3.3 target model
  (:func:`uavtrack.identify.fit_target`) predicts the held-out holds of the tracks it was fitted
  to: quantile–quantile plots of the displacement along and across the start heading and of
  the heading change after one hold.

:func:`save` writes a figure as PNG, SVG or PDF (by the suffix), atomically. Figures are built
on :class:`matplotlib.figure.Figure` directly, so no pyplot state or backend is touched.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from uavtrack import model
from uavtrack._utils.checks import SEED_BOUND
from uavtrack._utils.format import fmt_g
from uavtrack._utils.io import write_atomic
from uavtrack.config import Config
from uavtrack.sim import default_commands_deg

if TYPE_CHECKING:
    from uavtrack.identify import TargetFit
    from uavtrack.policy import Policy
    from uavtrack.sim import Trajectory

__all__ = [
    "DEFAULT_DPI",
    "DEFAULT_SIZE",
    "FORMATS",
    "LEFT_COLORS",
    "LEVEL_COLOR",
    "MIXED_COLOR",
    "RIGHT_COLORS",
    "command_colors",
    "cost",
    "geometry",
    "load_run",
    "roll",
    "save",
    "snap_slice",
    "surface",
    "target_fit",
    "target_samples",
    "to_png_bytes",
    "track",
    "trajectory",
    "turn_rate_window",
]

DEFAULT_SIZE: tuple[float, float] = (7.0, 5.5)
"""Figure size, inches."""
DEFAULT_DPI = 120
"""Resolution, dots per inch (with :data:`DEFAULT_SIZE`: 840 × 660 pixels)."""
FORMATS: dict[str, str] = {".png": "png", ".svg": "svg", ".pdf": "pdf"}
"""Accepted file suffixes of :func:`save` and their formats."""

LEFT_COLORS: tuple[str, ...] = ("#08519c", "#6baed6")
"""Colours of the left (negative) roll commands of C, the steepest first: blues."""
RIGHT_COLORS: tuple[str, ...] = ("#a50f15", "#fb6a4a")
"""Colours of the right (positive) roll commands of C, the steepest first: reds."""
LEVEL_COLOR = "#d9d9d9"
"""Colour of wings level (0°)."""
MIXED_COLOR = "#ffd92f"
"""Colour of a game policy's mixed states (also hatched)."""

UAV_COLOR = "#1f77b4"
TARGET_COLOR = "#d62728"


def command_colors(commands_deg: Sequence[float]) -> dict[float, str]:
    """A colour per roll command of C (deg): grey level; on each side the steepest bank the
    first colour of :data:`LEFT_COLORS` / :data:`RIGHT_COLORS`, the next the second. A side
    with more commands than colours takes them all from the coolwarm colormap."""
    left = sorted(c for c in commands_deg if c < 0)
    right = sorted((c for c in commands_deg if c > 0), reverse=True)
    out = {float(c): LEVEL_COLOR for c in commands_deg if c == 0}
    for side, palette in ((left, LEFT_COLORS), (right, RIGHT_COLORS)):
        if len(side) <= len(palette):
            out |= {float(c): col for c, col in zip(side, palette, strict=False)}
        else:
            out |= {float(c): _colormap(c) for c in side}
    return out


def _colormap(deg: float) -> str:
    from matplotlib import colormaps

    x = min(max((float(deg) + 45.0) / 90.0, 0.0), 1.0)
    rgba = colormaps["coolwarm"](x)
    return "#" + "".join(f"{round(255 * c):02x}" for c in rgba[:3])


def _figure(nrows: int = 1, ncols: int = 1, **kw: Any) -> tuple[Figure, Any]:
    fig = Figure(figsize=DEFAULT_SIZE, dpi=DEFAULT_DPI, layout="constrained")
    axes = fig.subplots(nrows, ncols, **kw)
    return fig, axes


_g = partial(fmt_g, digits=6)
"""Numbers in figure titles and messages: six significant digits."""


# ------------------------------------------------------------------------------------------------
# Saving


def save(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` to ``path`` as PNG, SVG or PDF (chosen by the suffix), atomically (a
    temporary file in the same folder, then a rename). Returns the path."""
    dest = Path(path)
    fmt = FORMATS.get(dest.suffix.lower())
    if fmt is None:
        raise ValueError(
            f"{dest}: unknown image suffix {dest.suffix!r}; expected one of {', '.join(FORMATS)}"
        )
    folder = dest.parent if str(dest.parent) else Path()
    if not folder.is_dir():
        raise ValueError(f"{dest}: folder {folder} does not exist")
    if dest.is_dir():
        raise ValueError(f"{dest}: is a directory; expected a file path")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=fig.dpi, metadata=_metadata(fmt))
    return write_atomic(dest, buf.getvalue())


def _metadata(fmt: str) -> dict[str, Any] | None:
    # No creation dates, so that the same figure gives the same file.
    if fmt == "svg":
        return {"Date": None}
    if fmt == "pdf":
        return {"CreationDate": None}
    return None


def to_png_bytes(fig: Figure) -> bytes:
    """The figure as PNG bytes (for embedding)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi)
    return buf.getvalue()


# ------------------------------------------------------------------------------------------------
# Control surface (Figures 4 and 10)


def snap_slice(config: Config, slice_: Sequence[float]) -> tuple[float, float, float]:
    """Snap a slice (ζ3 deg, ζ4 deg, ζ5 m/s) to the grid by q (eq. 19).

    ζ3 wraps (any finite value); ζ4 and ζ5 must lie within half a step of the grid's range,
    else ``ValueError`` names the value and the range. Returns the snapped (deg, deg, m/s).
    """
    vals = [float(v) for v in slice_]
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise ValueError(
            f"slice {tuple(slice_)}: expected three finite numbers "
            "ZETA3_DEG,ZETA4_DEG,ZETA5 (deg, deg, m/s)"
        )
    axes = config.axes()
    out = []
    for v, ax, name in zip(
        vals, axes[2:5], ("ζ3 (heading)", "ζ4 (roll)", "ζ5 (target speed)"), strict=True
    ):
        if ax.periodic:
            period = ax.step * ax.count
            i = round(((v - ax.start) % period) / ax.step) % ax.count
        else:
            lo, hi = ax.start - ax.step / 2, ax.stop + ax.step / 2
            if not lo <= v <= hi:
                raise ValueError(
                    f"slice {name} = {_g(v)} {ax.unit}: outside the grid's range "
                    f"[{_g(ax.start)}, {_g(ax.stop)}] {ax.unit} (step {_g(ax.step)}; "
                    f"values up to half a step past the ends are snapped)"
                )
            i = min(max(round((v - ax.start) / ax.step), 0), ax.count - 1)
        out.append(ax.start + i * ax.step)
    return out[0], out[1], out[2]


def surface(policy: Policy, slice_: Sequence[float] = (0.0, 0.0, 8.0), *, stage: int = 0) -> Figure:
    """The control surface of ``policy`` at stage ``stage`` on the (ζ1, ζ2) plane at the slice
    (ζ3 deg, ζ4 deg, ζ5 m/s; ζ6 = 0 for a policy planned in wind), snapped by
    :func:`snap_slice`: one colour per roll command
    (:func:`command_colors`); a game policy's mixed states in :data:`MIXED_COLOR`, hatched."""
    cfg = policy.config
    z3, z4, z5 = snap_slice(cfg, slice_)
    pos = cfg.axes()[0]
    xs = np.asarray(pos.values(), dtype=np.float64)
    z1, z2 = np.meshgrid(xs, xs)  # rows: ζ2, columns: ζ1
    n = z1.size
    zeta = np.column_stack(
        [
            z1.ravel(),
            z2.ravel(),
            np.full(n, math.radians(z3)),
            np.full(n, math.radians(z4)),
            np.full(n, z5),
        ]
    )
    if policy.n_zeta == 6:
        # Planned in wind: the slice at ζ6 = 0, the wind blowing along the target's heading.
        zeta = np.column_stack([zeta, np.zeros(n)])
    commands_deg = [float(c) for c in np.degrees(policy.commands)]
    nc = len(commands_deg)
    if policy.is_game:
        dist = np.asarray(policy.query(zeta, stage=stage))
        pure = dist.max(axis=1) >= 1.0 - 1e-9
        cat = np.where(pure, dist.argmax(axis=1), nc)
        symbol = rf"$\gamma^*_{{{stage}}}$"
    else:
        r = np.asarray(policy.query(zeta, stage=stage))
        cat = np.abs(r[:, None] - policy.commands[None, :]).argmin(axis=1)
        symbol = rf"$\mu^*_{{{stage}}}$"
    cat = cat.reshape(z1.shape)
    palette = command_colors(commands_deg)
    colors = [palette[c] for c in commands_deg] + [MIXED_COLOR]
    cmap = ListedColormap(colors)
    norm = BoundaryNorm(np.arange(-0.5, nc + 1.5), cmap.N)
    edges = np.concatenate([xs - pos.step / 2, [xs[-1] + pos.step / 2]])

    fig, ax = _figure()
    ax.pcolormesh(edges, edges, cat, cmap=cmap, norm=norm, shading="flat")
    mixed = cat == nc
    if mixed.any():
        ax.contourf(xs, xs, mixed.astype(float), levels=[0.5, 1.5], colors="none", hatches=["///"])
    # The target at the origin, heading along +ζ1.
    ax.plot([0.0], [0.0], marker="o", color="black", markersize=6, linestyle="none")
    ax.annotate(
        "",
        xy=(0.12 * edges[-1], 0.0),
        xytext=(0.0, 0.0),
        arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.5},
    )
    ax.set_aspect("equal")
    ax.set_xlim(edges[0], edges[-1])
    ax.set_ylim(edges[0], edges[-1])
    ax.set_xlabel("ζ1, UAV ahead of the target (m)")
    ax.set_ylabel("ζ2, UAV to the target's left (m)")
    handles = [
        Patch(facecolor=palette[c], edgecolor="black", label=f"{c:+g}°" if c else "0°")
        for c in commands_deg
    ]
    if policy.is_game:
        handles.append(Patch(facecolor=MIXED_COLOR, edgecolor="black", hatch="///", label="mixed"))
    ax.legend(
        handles=handles,
        title="roll command",
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        borderaxespad=0.0,
    )
    asked = tuple(float(v) for v in slice_)
    note = (
        ""
        if asked == (z3, z4, z5)
        else f"\n(snapped by q from {_g(asked[0])}°, {_g(asked[1])}°, {_g(asked[2])} m/s)"
    )
    ax.set_title(
        f"{symbol} of {cfg.name} (seed {policy.seed}) at ζ3 = {_g(z3)}°, "
        f"ζ4 = {_g(z4)}°, ζ5 = {_g(z5)} m/s{note}",
        fontsize=10,
    )
    return fig


# ------------------------------------------------------------------------------------------------
# Runs (Figures 13-18)

_RUN_NEEDS = (
    "t",
    "uav_x",
    "uav_y",
    "target_x",
    "target_y",
    "azimuth_deg",
    "rho",
    "roll_command_deg",
)


def load_run(run: str | os.PathLike[str] | Trajectory | Mapping[str, Any]) -> dict[str, Any]:
    """The columns of a run: a run CSV path (``uavtrack simulate`` / ``Trajectory.to_csv``),
    a :class:`~uavtrack.sim.Trajectory` or a mapping of columns. ``ValueError`` names a missing
    file, a missing column or an unreadable value."""
    if isinstance(run, Mapping):
        cols = {k: np.asarray(v, dtype=np.float64) for k, v in run.items()}
        name = "run"
    elif isinstance(run, str | os.PathLike):
        p = Path(run)
        if not p.is_file():
            raise ValueError(f"{p}: no such run file (write one with uavtrack simulate)")
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f"{p}: cannot read the run file ({exc})") from None
        lines = [ln for ln in text.splitlines() if ln.strip()]
        if not lines:
            raise ValueError(f"{p}: empty run file; expected a header and rows")
        header = [h.strip() for h in lines[0].split(",")]
        rows = []
        for k, ln in enumerate(lines[1:], start=2):
            cells = ln.split(",")
            if len(cells) != len(header):
                raise ValueError(f"{p}: line {k}: {len(cells)} fields; expected {len(header)}")
            try:
                rows.append([float(c) for c in cells])
            except ValueError:
                raise ValueError(f"{p}: line {k}: not a number in {ln[:60]!r}") from None
        if not rows:
            raise ValueError(f"{p}: no rows after the header")
        data = np.array(rows)
        cols = {h: data[:, i] for i, h in enumerate(header)}
        name = p.stem
    elif hasattr(run, "columns"):
        cols = run.columns()
        name = run.controller or "run"
    else:
        raise ValueError(f"run: {type(run).__name__}; expected a run CSV path or a Trajectory")
    missing = [c for c in _RUN_NEEDS if c not in cols]
    if missing:
        raise ValueError(
            f"{name}: missing column(s) {', '.join(repr(m) for m in missing)} "
            "(expected a run CSV of uavtrack simulate)"
        )
    cols = dict(cols)
    cols["_name"] = name
    return cols


def trajectory(run: Any, *, title: str | None = None) -> Figure:
    """UAV and target paths of a run (m), circles at the start, squares at the end."""
    c = load_run(run)
    fig, ax = _figure()
    for who, color, label in (("uav", UAV_COLOR, "UAV"), ("target", TARGET_COLOR, "target")):
        x, y = c[f"{who}_x"], c[f"{who}_y"]
        ax.plot(x, y, color=color, lw=1.2 if who == "uav" else 1.8, label=label)
        ax.plot(
            x[0],
            y[0],
            marker="o",
            color=color,
            markersize=8,
            linestyle="none",
            markeredgecolor="black",
            label=f"{label} start",
        )
        ax.plot(
            x[-1],
            y[-1],
            marker="s",
            color=color,
            markersize=8,
            linestyle="none",
            markeredgecolor="black",
            label=f"{label} end",
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    t = c["t"]
    ax.set_title(title or f"Trajectories of {c['_name']}, {_g(t[-1] - t[0])} s")
    return fig


def geometry(run: Any, config: Config, *, title: str | None = None) -> Figure:
    """Azimuth ϑ (deg) with the gimbal's pan limits dashed (``config.camera``), and planar
    distance ρ (m), against time (s)."""
    c = load_run(run)
    t = c["t"]
    fig, (a1, a2) = _figure(2, 1, sharex=True)
    a1.plot(t, c["azimuth_deg"], color=UAV_COLOR, lw=1.0, label="azimuth ϑ")
    lo, hi = config.camera.pan_limits_deg
    for v, lab in ((lo, "pan limits"), (hi, None)):
        a1.axhline(v, color="black", linestyle="--", lw=1.0, label=lab)
    a1.set_ylabel("azimuth ϑ (deg)")
    a1.set_ylim(-180, 180)
    a1.set_yticks(np.arange(-180, 181, 45))
    a1.grid(True, alpha=0.3)
    a1.legend(loc="upper right", fontsize=9)
    a2.plot(t, c["rho"], color=TARGET_COLOR, lw=1.0)
    a2.set_ylabel("planar distance ρ (m)")
    a2.set_xlabel("time t (s)")
    a2.set_ylim(bottom=0)
    a2.grid(True, alpha=0.3)
    a1.set_title(title or f"Azimuth and distance of {c['_name']} (pan limits of {config.name})")
    return fig


def roll(run: Any, *, title: str | None = None) -> Figure:
    """The roll-command sequence (deg, held between decisions) and the actual roll, against
    time (s)."""
    c = load_run(run)
    t = c["t"]
    fig, ax = _figure()
    if "uav_phi" in c:
        ax.plot(t, np.degrees(c["uav_phi"]), color="0.6", lw=0.8, label="roll φ")
    ax.plot(
        t,
        c["roll_command_deg"],
        color=UAV_COLOR,
        lw=1.4,
        drawstyle="steps-post",
        label="roll command r",
    )
    known = run.commands_deg if hasattr(run, "commands_deg") else default_commands_deg()
    cmds = sorted(
        {round(float(v), 6) for v in c["roll_command_deg"]} | {round(float(v), 6) for v in known}
    )
    ax.set_yticks(cmds)
    ax.set_ylabel("roll (deg)")
    ax.set_xlabel("time t (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=9)
    ax.set_title(title or f"Roll commands of {c['_name']}")
    return fig


_TRACK_NEEDS = ("est_x", "est_y", "geo_error", "track_status", "detections", "false_detections")


def track(run: Any, *, title: str | None = None) -> Figure:
    """A run flown on a camera (``uavtrack simulate --sensor camera``, issue 22): the
    estimated target path against the true one (m; the UAV's in grey), then against time the
    geolocation error |x̂ − x| (m) with the track's position sd, the track status, and the
    detections and false detections per second (1-s bins)."""
    c = load_run(run)
    missing = [k for k in _TRACK_NEEDS if k not in c]
    if missing:
        raise ValueError(
            f"{c['_name']}: missing column(s) {', '.join(repr(m) for m in missing)}: not a "
            "run flown on a camera (uavtrack simulate --sensor camera)"
        )
    t = c["t"]
    fig, axes = _figure(3, 1, gridspec_kw={"height_ratios": [2.2, 1, 1]})
    fig.set_size_inches(DEFAULT_SIZE[0], DEFAULT_SIZE[1] * 1.8)
    a0, a1, a2 = axes
    a0.plot(c["uav_x"], c["uav_y"], color="0.75", lw=0.7, label="UAV")
    a0.plot(c["target_x"], c["target_y"], color=TARGET_COLOR, lw=1.8, label="target (truth)")
    tracked = c["track_status"] == 2
    ex = np.where(tracked, c["est_x"], np.nan)
    ey = np.where(tracked, c["est_y"], np.nan)
    a0.plot(ex, ey, color=UAV_COLOR, lw=1.0, label="estimate (confirmed track)")
    a0.set_aspect("equal", adjustable="datalim")
    a0.set_xlabel("x (m)")
    a0.set_ylabel("y (m)")
    a0.grid(True, alpha=0.3)
    a0.legend(loc="best", fontsize=9)
    a1.plot(t, c["geo_error"], color=UAV_COLOR, lw=0.9, label="geolocation error")
    if "est_sd" in c:
        a1.plot(t, c["est_sd"], color="0.4", lw=0.8, linestyle="--", label="track sd")
    lost = ~tracked
    if lost.any():
        a1.fill_between(
            t,
            0,
            1,
            where=lost,
            transform=a1.get_xaxis_transform(),
            color="0.85",
            label="no confirmed track",
        )
    a1.set_ylabel("error (m)")
    a1.set_ylim(bottom=0)
    a1.grid(True, alpha=0.3)
    a1.legend(loc="upper right", fontsize=9)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    per = max(1, round(1.0 / dt))
    k = t.size // per
    tb = t[: k * per : per]
    det = c["detections"][: k * per].reshape(k, per).sum(axis=1) * (1.0 / (per * dt))
    fal = c["false_detections"][: k * per].reshape(k, per).sum(axis=1) * (1.0 / (per * dt))
    a2.step(tb, det, where="post", color=TARGET_COLOR, lw=1.0, label="detections")
    a2.step(tb, fal, where="post", color="black", lw=0.8, label="false detections")
    a2.set_ylabel("per second")
    a2.set_xlabel("time t (s)")
    a2.set_ylim(bottom=0)
    a2.grid(True, alpha=0.3)
    a2.legend(loc="upper right", fontsize=9)
    a0.set_title(title or f"Estimate against the truth, {c['_name']}")
    return fig


# ------------------------------------------------------------------------------------------------
# Models (Figures 3, 8, 9)


def target_samples(
    config: Config, *, speeds: Sequence[float] = (8.0, 16.0), n: int = 1000, seed: int | None = None
) -> Figure:
    """Stochastic target positions after one hold of T s (Section 3.3) from each initial speed
    (m/s), ``n`` samples each, in the target's initial frame (it starts at the origin heading
    along +x)."""
    if n < 1:
        raise ValueError(f"n = {n}: expected at least one sample")
    fig, ax = _figure()
    palette = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b"]
    for k, v in enumerate(speeds):
        if not (math.isfinite(v) and 0 <= v <= config.target.max_speed):
            raise ValueError(
                f"speed {_g(v)} m/s: expected 0 to the target's max speed "
                f"{_g(config.target.max_speed)} m/s"
            )
        s = model.sample_target(
            np.full(n, float(v)),
            config,
            seed=((config.seed if seed is None else seed) + k) % SEED_BOUND,
        )
        ax.scatter(
            s["dx"],
            s["dy"],
            s=6,
            alpha=0.5,
            color=palette[k % len(palette)],
            label=f"v = {_g(v)} m/s",
            edgecolors="none",
        )
    ax.plot([0.0], [0.0], marker="o", color="black", linestyle="none", label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x, along the initial heading (m)")
    ax.set_ylabel("y, to the left (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", markerscale=2)
    ax.set_title(
        f"Target positions after T = {_g(config.solver.period)} s, {n} samples "
        f"per speed ({config.name})"
    )
    return fig


def turn_rate_window(config: Config) -> Figure:
    """The turn-rate standard deviation h(ν) (rad/s) over ν = v/v̄ ∈ [0, 1] (Section 3.3)."""
    t = config.target
    nu = np.linspace(0.0, 1.0, 501)
    h = model.turn_rate_std(nu, config)
    fig, ax = _figure()
    ax.plot(nu, h, color=UAV_COLOR, lw=2.0, label="h(ν)")
    for v, lab in (
        (t.window_nu1, f"ν1 = {_g(t.window_nu1)}"),
        (t.window_nu2, f"ν2 = {_g(t.window_nu2)}"),
    ):
        ax.axvline(v, color="0.4", linestyle="--", lw=1.0)
        ax.annotate(
            lab,
            (v, 0.02 * t.turn_rate_peak_std),
            xytext=(4, 0),
            textcoords="offset points",
            fontsize=9,
        )
    ax.axhline(
        t.turn_rate_peak_std,
        color="0.6",
        linestyle=":",
        lw=1.0,
        label=f"σ̄ = {_g(t.turn_rate_peak_std)} rad/s",
    )
    ax.axhline(
        t.turn_rate_final_std,
        color="0.6",
        linestyle="-.",
        lw=1.0,
        label=f"σ_f = {_g(t.turn_rate_final_std)} rad/s",
    )
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.15 * max(float(h.max()), t.turn_rate_peak_std))
    ax.set_xlabel("normalized target speed ν = v / v̄")
    ax.set_ylabel("turn-rate standard deviation σ_ω (rad/s)")
    vmax = t.max_speed
    top = ax.secondary_xaxis("top", functions=(lambda x: x * vmax, lambda v: v / vmax))
    top.set_xlabel("target speed v (m/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    ax.set_title(f"Turn-rate window h (v̄ = {_g(vmax)} m/s, {config.name})")
    return fig


def cost(config: Config) -> Figure:
    """The azimuth penalty g1(ϑ) (eq. 12) over ϑ ∈ [−180°, 180°], with the pan limits dashed."""
    deg = np.linspace(-180.0, 180.0, 721)
    g1 = model.azimuth_penalty(np.radians(deg), config)
    fig, ax = _figure()
    ax.plot(deg, g1, color=UAV_COLOR, lw=2.0, label="g1(ϑ)")
    c = config.cost
    ax.axvspan(
        c.azimuth_lo_deg,
        c.azimuth_hi_deg,
        color="#2ca02c",
        alpha=0.15,
        label=f"g1 = 0: [{_g(c.azimuth_lo_deg)}°, {_g(c.azimuth_hi_deg)}°]",
    )
    lo, hi = config.camera.pan_limits_deg
    ax.axvline(lo, color="black", linestyle="--", lw=1.0, label=f"pan limits {_g(lo)}°, {_g(hi)}°")
    ax.axvline(hi, color="black", linestyle="--", lw=1.0)
    ax.set_xlim(-180, 180)
    ax.set_xticks(np.arange(-180, 181, 45))
    ax.set_ylim(bottom=0)
    ax.set_xlabel("azimuth ϑ (deg)")
    ax.set_ylabel("azimuth penalty g1 (cost units)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center")
    ax.set_title(f"Azimuth penalty (eq. 12, λ1 = {_g(c.lambda1)}) of {config.name}")
    return fig


# ------------------------------------------------------------------------------------------------
# A fitted target model against its held-out holds

_FIT_PANELS = (
    ("dx", "dx, along the start heading (m)", 1.0),
    ("dy", "dy, to the start heading's left (m)", 1.0),
    ("dpsi", "heading change Δψ (deg)", 180.0 / math.pi),
)
_FIT_LEVELS = np.concatenate([[0.001, 0.0025], np.linspace(0.005, 0.995, 199), [0.9975, 0.999]])


def target_fit(fit: TargetFit, *, title: str | None = None) -> Figure:
    """Goodness of fit of a fitted target model (:class:`uavtrack.identify.TargetFit`): for the
    held-out holds, quantile–quantile plots of samples of the fitted model drawn from the
    observed start speeds (:meth:`~uavtrack.identify.TargetFit.predicted`, x) against the
    observed values (y) of dx, dy and the heading change after one hold, with the 1:1 line
    and each panel's Kolmogorov–Smirnov distance; the fourth panel lists the estimates. Points
    on the line: the model reproduces that distribution; a flat run: the observations pile
    up at one value (a car driving straight) where the model spreads them."""
    obs, pred = fit.observed(), fit.predicted()
    if obs["dx"].size == 0:
        raise ValueError("the fit has no held-out holds to compare with the model")
    fig, axes = _figure(2, 2)
    for ax, (key, label, scale) in zip(axes.flat, _FIT_PANELS, strict=False):
        qp = np.quantile(pred[key] * scale, _FIT_LEVELS)
        qo = np.quantile(obs[key] * scale, _FIT_LEVELS)
        lo, hi = float(min(qp.min(), qo.min())), float(max(qp.max(), qo.max()))
        pad = 0.04 * (hi - lo) if hi > lo else 1.0
        ax.plot(
            [lo - pad, hi + pad],
            [lo - pad, hi + pad],
            color="0.4",
            linestyle="--",
            lw=1.0,
            label="1:1",
        )
        ax.plot(
            qp,
            qo,
            marker="o",
            markersize=2.5,
            linestyle="none",
            color=TARGET_COLOR,
            label="quantiles 0.1-99.9 %",
        )
        quart = np.searchsorted(_FIT_LEVELS, [0.25, 0.5, 0.75])
        ax.plot(
            qp[quart],
            qo[quart],
            marker="s",
            markersize=5,
            linestyle="none",
            color="black",
            label="quartiles",
        )
        ax.set_xlim(lo - pad, hi + pad)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("fitted model", fontsize=9)
        ax.set_ylabel("observed", fontsize=9)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.3)
        ks = fit.gof.get(key, float("nan"))
        ax.set_title(f"{label}\nKS distance {ks:.3f}", fontsize=9)
        if key == "dx":
            ax.legend(loc="lower right", fontsize=7)
    text = axes.flat[3]
    text.axis("off")
    rows = []
    for e in fit.estimates.values():
        ci = f" [{fmt_g(e.low, 3)}, {fmt_g(e.high, 3)}]" if math.isfinite(e.low) else ""
        rows.append(f"{e.symbol:<4} {fmt_g(e.value, 4):>9}{ci} {e.unit}")
    straight = math.radians(0.5)
    lines = [
        f"T = {_g(fit.period)} s, {len(fit.sources)} track(s)",
        f"{fit.n_fit} holds fitted, {fit.n_heldout} held out",
        "",
        *rows,
    ]
    if fit.bootstrap:
        lines += [f"(95 % block bootstrap, {fit.bootstrap} replicates)"]
    lines += [
        "",
        "held-out holds with |Δψ| < 0.5°:",
        f"  observed {100 * np.mean(np.abs(obs['dpsi']) < straight):.0f} %, "
        f"model {100 * np.mean(np.abs(pred['dpsi']) < straight):.0f} %",
        "KS distance: 0 = same distribution",
    ]
    text.text(
        0.0,
        1.0,
        "\n".join(lines),
        transform=text.transAxes,
        va="top",
        ha="left",
        family="monospace",
        fontsize=8,
    )
    fig.suptitle(
        title
        or f"Section 3.3 fit vs {fit.n_heldout} held-out holds "
        f"(model samples from the observed start speeds)",
        fontsize=10,
    )
    return fig
