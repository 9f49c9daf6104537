"""The main job behind ``uavtrack run``: what a user runs first on a preset.

For now it draws and summarizes samples of the models the solvers will use, so a user can see
that the configured aircraft and target behave as intended before spending compute on a solve.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, TextIO

import numpy as np

from uavtrack import model

if TYPE_CHECKING:
    from uavtrack.config import Config


def _table(out: TextIO, title: str, header: list[str], rows: list[list[str]]) -> None:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    out.write(f"\n{title}\n")
    out.write("  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True)) + "\n")
    for r in rows:
        out.write("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) + "\n")


def summarize_target(config: Config, samples: int, seed: int, out: TextIO) -> None:
    """Section 3.3: the stochastic target's draws at a few speeds against h(v/v̄) and σ_a."""
    t = config.target
    speeds = config.grid.speed.values()
    picks = np.unique(np.round(np.quantile(speeds, [0.0, 0.25, 0.5, 0.75, 1.0]), 9))
    rows = []
    for k, v in enumerate(picks):
        d = model.sample_target(np.full(samples, v), config, seed=seed + k)
        h = float(model.turn_rate_std([v / t.max_speed], config)[0])
        clipped = np.mean(d["turn_rate"] != d["turn_rate_raw"])
        rows.append([
            f"{v:.1f}",
            f"{d['accel'].std():.3f} / {t.accel_std:.3f}",
            f"{d['turn_rate_raw'].std():.3f} / {h:.3f}",
            f"{100 * clipped:.1f}",
            f"{d['v_next'].mean():.2f}",
            f"{np.hypot(d['dx'], d['dy']).mean():.1f}",
            f"{np.degrees(np.abs(d['dpsi'])).mean():.1f}",
        ])
    _table(
        out,
        f"Stochastic target over one hold (T = {config.solver.period:g} s, {samples} samples each)",
        ["v m/s", "sd a (drawn / σ_a)", "sd ω̃ (drawn / h)", "ω clipped %", "mean v'",
         "mean dist m", "mean |Δψ| deg"],
        rows,
    )


def summarize_uav(config: Config, samples: int, seed: int, out: TextIO) -> None:
    """Section 3.2: the stochastic UAV's draws for every (roll, command) pair with r ∈ U(φ)."""
    lib = model.roll_library(config, seed=seed)
    rows = []
    for phi in config.uav.roll_commands_deg:
        for r in np.degrees(model.uav_actions(np.radians(phi), config)):
            d = model.sample_uav(config, phi, float(np.round(r, 9)), samples, seed=seed,
                                 library=lib)
            rows.append([
                f"{phi:+.0f}",
                f"{r:+.0f}",
                f"{np.degrees(d['roll_end']).mean():+.2f} ± {np.degrees(d['roll_end']).std():.2f}",
                f"{np.degrees(d['dpsi']).mean():+.2f} ± {np.degrees(d['dpsi']).std():.2f}",
                f"{d['dx'].mean():.2f}",
                f"{d['dy'].mean():+.2f}",
            ])
    _table(
        out,
        f"Stochastic UAV over one hold ({samples} samples each; roll library of "
        f"{config.roll_response.library_size} responses per pair, source "
        f"{config.roll_response.source})",
        ["φ deg", "r deg", "φ(T) deg", "Δψ deg", "forward m", "left m"],
        rows,
    )


def summarize_cost(config: Config, out: TextIO) -> None:
    """Eqs (11)–(12) at a few telling states, with the paper's elevation example."""
    h = config.uav.altitude
    rho45 = h / np.tan(np.pi / 4 - np.radians(-30.0))
    states = {
        "target left, φ = −30°, ρ = h/tan 75°": [0.0, -rho45, 0.0, np.radians(-30.0), 8.0],
        "target ahead 100 m, level": [-100.0, 0.0, 0.0, 0.0, 8.0],
        "target behind-left 100 m, level": [70.7, -70.7, 0.0, 0.0, 8.0],
        "target right 100 m, level": [0.0, 100.0, 0.0, 0.0, 8.0],
    }
    z = np.array(list(states.values()))
    az, el, rho = model.line_of_sight(z, h)
    t = model.cost_terms(z, config)
    rows = [
        [name, f"{np.degrees(az[i]):+.1f}", f"{np.degrees(el[i]):.1f}", f"{rho[i]:.1f}",
         f"{t['g1'][i]:.2f}", f"{t['g2'][i]:.2f}", f"{t['g3'][i]:.2f}", f"{t['g'][i]:.2f}"]
        for i, name in enumerate(states)
    ]
    _table(out, "Viewing-geometry cost g (eqs 11–12)",
           ["state", "ϑ deg", "φ_el deg", "ρ m", "g1", "g2", "g3", "g"], rows)


def run_main_job(config: Config, samples: int = 2000, seed: int | None = None,
                 out: TextIO | None = None) -> None:
    """Runs the main job on ``config``: model samples and their summaries, written to ``out``."""
    import sys

    stream = sys.stdout if out is None else out
    s = config.seed if seed is None else seed
    summarize_cost(config, stream)
    summarize_target(config, samples, s, stream)
    summarize_uav(config, samples, s, stream)
