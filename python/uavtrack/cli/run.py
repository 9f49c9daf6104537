"""``uavtrack run``, the main job: what a user runs first on a preset.

It draws and summarizes samples of the models the solvers use, so a user can see that the
configured aircraft and target behave as intended, solves the config's policy and shows it on
the paper's slice, then saves and exports it, verifies it, flies it in closed loop beside the
LGVF baseline (enough runs, :data:`JOB_RUNS` × :data:`JOB_MINUTES`, that the paired difference
of the mean cost is resolved when it is as large as on the default preset), flies the exported
binary once against the policy file, and plots it. (Paper presets take minutes to solve; the
quick presets seconds.)
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import numpy as np

from uavtrack import model
from uavtrack._utils.format import text_table
from uavtrack.cli._args import (
    add_config_arguments,
    add_seed_argument,
    int_in,
    load_from_args,
    print_config,
)

if TYPE_CHECKING:
    from uavtrack.config import Config
    from uavtrack.policy import Policy


def _table(out: TextIO, title: str, header: list[str], rows: list[list[str]]) -> None:
    out.write("\n" + text_table(header, rows, title=title, left=()) + "\n")


def _glyphs(commands_deg: Sequence[float]) -> dict[float, str]:
    """One character per roll command for the character map: 0 for wings level; on each side
    the steepest bank an upper-case L (left, negative) or R, the next a lower-case l or r,
    then k, j, i or s, t, u."""
    left = sorted(c for c in commands_deg if c < 0)
    right = sorted((c for c in commands_deg if c > 0), reverse=True)
    out = {c: "0" for c in commands_deg if c == 0}
    out |= dict(zip(left, "Llkji", strict=False)) | dict(zip(right, "Rrstu", strict=False))
    return out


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
            d = model.sample_uav(phi, float(np.round(r, 9)), config, n=samples, seed=seed,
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


def summarize_policy(config: Config, seed: int, out: TextIO) -> Policy:
    """Solves ``config`` (μ* or γ*) and prints the solve figures and the policy on the paper's
    slice (ζ3, ζ4, ζ5) = (0, 0, 8 m/s) of Figures 4 and 10, as a character map."""
    from uavtrack.solver import solve

    policy = solve(config, seed=seed, progress=False)
    r = policy.report
    assert r is not None
    kind = "game policy γ*" if policy.is_game else "stochastic policy μ*"
    out.write(f"\nSolved the {kind}: {config.n_states:,} states, K = {config.solver.horizon}, "
              f"{r.wall_seconds:.2f} s wall, SIMD path {r.simd}")
    if policy.is_game:
        out.write(f", pure saddle point at {100 * policy.pure_share():.1f} % of states\n")
    else:
        out.write(f", {r.lookups_per_second:.3g} state-samples/s\n")
    shares = ", ".join(f"{c}: {100 * f:.1f} %" for c, f in policy.command_shares().items())
    out.write(f"Stage-0 command shares: {shares}\n")
    pos = config.grid.position.values()
    speed = float(config.grid.speed.values()[np.argmin(np.abs(config.grid.speed.values() - 8))])
    glyph = _glyphs(config.uav.roll_commands_deg)
    legend = ", ".join(f"{g} = {c:g}°".replace("-", "−") if c <= 0 else f"{g} = +{c:g}°"
                       for c, g in sorted(glyph.items()))
    out.write(f"\nμ_0 on the slice ζ3 = 0, ζ4 = 0, ζ5 = {speed:g} m/s (rows: ζ2 from +{pos[-1]:g} "
              f"to {pos[0]:g} m, columns: ζ1 from {pos[0]:g} to +{pos[-1]:g} m);\n"
              f"{legend}, * = mixed\n")
    z1, z2 = np.meshgrid(pos, pos[::-1])
    zeta = np.column_stack([z1.ravel(), z2.ravel(), np.zeros(z1.size), np.zeros(z1.size),
                            np.full(z1.size, speed)])
    if policy.is_game:
        dist = policy.query(zeta)
        cmd = np.where(dist.max(axis=1) < 1.0, np.nan, policy.commands[dist.argmax(axis=1)])
    else:
        cmd = policy.query(zeta)
    by_index = [glyph[c] for c in config.uav.roll_commands_deg]
    idx = np.abs(np.degrees(cmd)[:, None] - np.asarray(config.uav.roll_commands_deg)).argmin(1)
    for row, nan in zip(idx.reshape(z1.shape), np.isnan(cmd).reshape(z1.shape), strict=True):
        out.write("  " + "".join("*" if m else by_index[i] for i, m in zip(row, nan, strict=True))
                  + "\n")
    return policy


JOB_RUNS = 40
"""Runs of the main job's closed-loop comparison of the policy with LGVF."""
JOB_MINUTES = 5.0
"""Minutes per run (after the 60-s warm-up) of that comparison. On ``quick-stochastic`` (seed
1) μ* − LGVF in mean cost g is −1.33 ± 0.31 (se) over 40 paired runs × 5 min, the 95 %
interval [−1.95, −0.71] (seeds 2, 3, 7: t = −5.1, −3.9, −5.5), where 3 runs × 3 min gave
+0.71 ± 1.96: within noise. About 2 s on 2 cores."""


def ship_and_check(policy: Policy, folder: Path, seed: int, out: TextIO, *,
                   runs: int = JOB_RUNS, minutes: float = JOB_MINUTES) -> None:
    """Saves, exports, verifies, flies and plots ``policy`` into ``folder``: ``runs`` runs ×
    ``minutes`` beside LGVF on the stochastic target (Table 7-style, and the paired difference
    of the mean cost g with its 95 % interval), and one 3-minute run flown from the policy
    file and from its binary."""
    from uavtrack import plots
    from uavtrack.evaluate import evaluate
    from uavtrack.policy import export_policy
    from uavtrack.sim import LGVF, BinaryPolicyController, StochasticTarget, simulate
    from uavtrack.verify import verify

    folder.mkdir(parents=True, exist_ok=True)
    npz = policy.save(folder / "policy.npz")
    rep = export_policy(policy, folder / "policy.bin")
    out.write(f"\nSaved {npz}\n{rep.summary()}\n")
    v = verify(npz, bin=rep.path, states=200, seed=seed)
    out.write("\n" + v.table() + "\n")
    target = StochasticTarget()
    ev = evaluate([policy, LGVF()], target, minutes=minutes, runs=runs, seed=seed)
    out.write("\n" + ev.table7().text() + "\n")
    a, b = ev.controllers
    pd = ev.paired(a, b)
    out.write("\n" + ev.paired_table().text() + "\n")
    lo, hi = pd.ci
    if pd.resolved:
        verdict = (f"{a} has the {'lower' if pd.mean < 0 else 'higher'} mean cost g than {b}: "
                   f"mean per-run difference {pd.mean:+.3g} ± {pd.se:.2g} (se), 95 % interval "
                   f"[{lo:.3g}, {hi:.3g}] excludes 0")
    else:
        verdict = (f"{a} − {b} in mean cost g is not resolved: mean per-run difference "
                   f"{pd.mean:+.3g} ± {pd.se:.2g} (se), 95 % interval [{lo:.3g}, {hi:.3g}] "
                   "includes 0")
    out.write(f"{verdict} ({pd.n} paired runs × {minutes:g} min); lost sight {pd.lost_a} vs "
              f"{pd.lost_b} times\n")
    traj = simulate(policy, target, minutes=3.0, seed=seed)
    flown = simulate(BinaryPolicyController(rep.path, policy.config), target, minutes=3.0,
                     seed=seed)
    same = bool(np.array_equal(flown.uav, traj.uav) and
                np.array_equal(flown.roll_command, traj.roll_command))
    at = np.searchsorted(traj.t, traj.decision_times())
    cmds = np.count_nonzero(flown.roll_command[at] != traj.roll_command[at])
    out.write(f"\nFlown from {rep.path.name} through the no_std reader: "
              + ("the same trajectory as from " + npz.name if same else
                 f"{cmds} of {traj.decision_times().size} decisions differ from {npz.name}")
              + f" (3 min, seed {seed})\n")
    written = [npz, rep.path, folder / "run.csv"]
    traj.to_csv(written[-1])
    for name, fig in (("surface", plots.surface(policy)), ("trajectory", plots.trajectory(traj)),
                      ("geometry", plots.geometry(traj, policy.config))):
        written.append(plots.save(fig, folder / f"{name}.png"))
    out.write(f"\nWrote {folder}/: {', '.join(Path(p).name for p in written)}\n")


def run_main_job(config: Config, *, samples: int = 2000, seed: int | None = None,
                 out: TextIO | None = None, folder: str | Path | None = None,
                 runs: int = JOB_RUNS, minutes: float = JOB_MINUTES) -> None:
    """Runs the main job on ``config``: model samples and their summaries; the solve of the
    config's policy and a look at it; then, with ``folder``, the policy saved and exported,
    verified, flown in closed loop against the stochastic target beside LGVF (``runs`` runs ×
    ``minutes``, :func:`ship_and_check`), and plotted."""
    stream = sys.stdout if out is None else out
    s = config.seed if seed is None else seed
    summarize_cost(config, stream)
    summarize_target(config, samples, s, stream)
    summarize_uav(config, samples, s, stream)
    policy = summarize_policy(config, s, stream)
    if folder is not None:
        ship_and_check(policy, Path(folder), s, stream, runs=runs, minutes=minutes)


HELP = "run the main job on the resolved configuration"
DEFAULT_SAMPLES = 2000
"""Default number of model samples per summary row of ``uavtrack run``."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument(
        "--samples", metavar="N", type=int_in(1, None, ">= 1"), default=DEFAULT_SAMPLES,
        help=f"model samples drawn per summary row (default: {DEFAULT_SAMPLES})",
    )
    add_seed_argument(parser, None, "random seed (default: the config's seed)")
    parser.add_argument("--out", metavar="DIR", default="out",
                        help="folder for the policy, its binary, a run and figures (default: out)")
    parser.add_argument("--no-files", action="store_true",
                        help="only print: no solve outputs, no closed-loop check")


def run(args: argparse.Namespace) -> int:
    config = load_from_args(args)
    print_config(config, sys.stdout)
    sys.stdout.flush()
    seed = config.seed if args.seed is None else args.seed
    run_main_job(config, samples=args.samples, seed=seed, out=sys.stdout,
                 folder=None if args.no_files else args.out)
    return 0
