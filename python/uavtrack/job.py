"""The main job, what a user runs first on a preset (``uavtrack run``): :func:`run_job`.

It draws and summarizes samples of the models the solvers use, so a user can see that the
configured aircraft and target behave as intended (:func:`summarize_cost`,
:func:`summarize_target`, :func:`summarize_uav`), solves the config's policy and shows it on
the paper's slice (:func:`summarize_policy`), then, given a folder, saves and exports it,
verifies it, flies it in closed loop beside the LGVF baseline (enough runs, :data:`JOB_RUNS` ×
:data:`JOB_MINUTES`, that the paired difference of the mean cost is resolved when it is as
large as on the default preset), flies both again on the estimate of the documented camera and
tracker (:func:`camera_line`: one line of geolocation RMS with its paired interval), flies the
exported binary once against the policy file, and plots it (:func:`ship_and_check`). (Paper
presets take minutes to solve; the quick presets seconds.)

The summaries are text; :func:`run_job` writes each part to its ``stream`` as soon as it is
done (a solve can take minutes) and returns what it made (:class:`JobResult`). The simulator,
the evaluator, the checker and the plots are imported when the folder part runs, so that
importing this module (the CLI's parser does, for its defaults) stays light.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import numpy as np

from uavtrack import model
from uavtrack._utils.checks import check_seed
from uavtrack._utils.fields import check_arg, integer, number
from uavtrack._utils.format import text_table
from uavtrack.config import Config
from uavtrack.policy import Policy
from uavtrack.solver import solve

if TYPE_CHECKING:
    from uavtrack.evaluate import Evaluation, PairedDifference
    from uavtrack.sim import Trajectory
    from uavtrack.verify.report import VerifyReport

__all__ = [
    "DEFAULT_MODEL_DRAWS",
    "JOB_CAMERA_MINUTES",
    "JOB_CAMERA_RUNS",
    "JOB_MINUTES",
    "JOB_RUNS",
    "JobResult",
    "Shipped",
    "camera_line",
    "run_job",
    "ship_and_check",
    "summarize_cost",
    "summarize_policy",
    "summarize_target",
    "summarize_uav",
]

DEFAULT_MODEL_DRAWS = 2000
"""Draws of each model per summary row (``uavtrack run --model-draws``): how many samples of
the stochastic target and UAV over one hold each row of :func:`summarize_target` and
:func:`summarize_uav` summarizes (not the solver's N_p, ``[solver] samples``)."""
JOB_RUNS = 40
"""Runs of the main job's closed-loop comparison of the policy with LGVF."""
JOB_MINUTES = 5.0
"""Minutes per run (after the 60-s warm-up) of that comparison. On ``quick-stochastic`` (seed
1) μ* − LGVF in mean cost g is −1.33 ± 0.31 (se) over 40 paired runs × 5 min, the 95 %
interval [−1.95, −0.71] (seeds 2, 3, 7: t = −5.1, −3.9, −5.5), where 3 runs × 3 min gave
+0.71 ± 1.96: within noise. About 2 s on 2 cores."""
JOB_CAMERA_RUNS = 40
"""Runs of the main job's camera-in-the-loop line (issue 22): the policy and LGVF flown on the
tracker's estimate of the documented camera (``--sensor camera``), paired on the geolocation
RMS. The camera's cost is per frame and nearly the same for 1 or 40 runs flown together, so
the line flies many short runs."""
JOB_CAMERA_MINUTES = 1.0
"""Minutes per run (after a 30-s warm-up) of that line (the line costs about 2 × 900 frames
of the camera loop, a few seconds of CPU)."""
JOB_CAMERA_WARMUP = 30.0
"""Seconds of warm-up of that line."""
CHECK_MINUTES = 3.0
"""Minutes (after the warm-up) of the run flown from the policy file and from its binary."""

_DRAWS = integer(ge=1, unit="draws")
_RUNS = integer(ge=1)
_MINUTES = number(gt=0, unit="min")


def _table(title: str, header: list[str], rows: list[list[str]]) -> str:
    return text_table(header, rows, title=title, left=())


def _glyphs(commands_deg: Sequence[float]) -> dict[float, str]:
    """One character per roll command for the character map: 0 for wings level; on each side
    the steepest bank an upper-case L (left, negative) or R, the next a lower-case l or r,
    then k, j, i or s, t, u."""
    left = sorted(c for c in commands_deg if c < 0)
    right = sorted((c for c in commands_deg if c > 0), reverse=True)
    out = {c: "0" for c in commands_deg if c == 0}
    out |= dict(zip(left, "Llkji", strict=False)) | dict(zip(right, "Rrstu", strict=False))
    return out


def summarize_target(config: Config, draws: int, seed: int) -> str:
    """Section 3.3: ``draws`` draws of the stochastic target over one hold at a few speeds,
    against h(v/v̄) and σ_a, as a table."""
    draws = check_arg("draws", draws, _DRAWS)
    t = config.target
    speeds = config.grid.speed.values()
    picks = np.unique(np.round(np.quantile(speeds, [0.0, 0.25, 0.5, 0.75, 1.0]), 9))
    rows = []
    for k, v in enumerate(picks):
        d = model.sample_target(np.full(draws, v), config, seed=seed + k)
        h = float(model.turn_rate_std([v / t.max_speed], config)[0])
        clipped = np.mean(d["turn_rate"] != d["turn_rate_raw"])
        rows.append(
            [
                f"{v:.1f}",
                f"{d['accel'].std():.3f} / {t.accel_std:.3f}",
                f"{d['turn_rate_raw'].std():.3f} / {h:.3f}",
                f"{100 * clipped:.1f}",
                f"{d['v_next'].mean():.2f}",
                f"{np.hypot(d['dx'], d['dy']).mean():.1f}",
                f"{np.degrees(np.abs(d['dpsi'])).mean():.1f}",
            ]
        )
    return _table(
        f"Stochastic target over one hold (T = {config.solver.period:g} s, {draws} samples each)",
        [
            "v m/s",
            "sd a (drawn / σ_a)",
            "sd ω̃ (drawn / h)",
            "ω clipped %",
            "mean v'",
            "mean dist m",
            "mean |Δψ| deg",
        ],
        rows,
    )


def summarize_uav(config: Config, draws: int, seed: int) -> str:
    """Section 3.2: ``draws`` draws of the stochastic UAV over one hold for every (roll,
    command) pair with r ∈ U(φ), as a table."""
    draws = check_arg("draws", draws, _DRAWS)
    lib = model.roll_library(config, seed=seed)
    rows = []
    for phi in config.uav.roll_commands_deg:
        for r in np.degrees(model.uav_actions(np.radians(phi), config)):
            d = model.sample_uav(
                phi, float(np.round(r, 9)), config, n=draws, seed=seed, library=lib
            )
            roll_end, dpsi = np.degrees(d["roll_end"]), np.degrees(d["dpsi"])
            rows.append(
                [
                    f"{phi:+.0f}",
                    f"{r:+.0f}",
                    f"{roll_end.mean():+.2f} ± {roll_end.std():.2f}",
                    f"{dpsi.mean():+.2f} ± {dpsi.std():.2f}",
                    f"{d['dx'].mean():.2f}",
                    f"{d['dy'].mean():+.2f}",
                ]
            )
    return _table(
        f"Stochastic UAV over one hold ({draws} samples each; roll library of "
        f"{config.roll_response.library_size} responses per pair, source "
        f"{config.roll_response.source})",
        ["φ deg", "r deg", "φ(T) deg", "Δψ deg", "forward m", "left m"],
        rows,
    )


def summarize_cost(config: Config) -> str:
    """Eqs (11)–(12) at a few telling states, with the paper's elevation example, as a
    table."""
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
        [
            name,
            f"{np.degrees(az[i]):+.1f}",
            f"{np.degrees(el[i]):.1f}",
            f"{rho[i]:.1f}",
            f"{t['g1'][i]:.2f}",
            f"{t['g2'][i]:.2f}",
            f"{t['g3'][i]:.2f}",
            f"{t['g'][i]:.2f}",
        ]
        for i, name in enumerate(states)
    ]
    return _table(
        "Viewing-geometry cost g (eqs 11–12)",
        ["state", "ϑ deg", "φ_el deg", "ρ m", "g1", "g2", "g3", "g"],
        rows,
    )


def summarize_policy(policy: Policy) -> str:
    """A solved policy (μ* or γ*): its solve figures (from its report, when it has one), its
    stage-0 command shares and the policy on the paper's slice (ζ3, ζ4, ζ5) = (0, 0, 8 m/s) of
    Figures 4 and 10 (the speed of the grid nearest 8 m/s), as a character map."""
    if not isinstance(policy, Policy):
        raise ValueError(f"policy: {type(policy).__name__}; expected a uavtrack Policy")
    config = policy.config
    lines = []
    r = policy.report
    kind = "game policy γ*" if policy.is_game else "stochastic policy μ*"
    if r is not None:
        head = (
            f"Solved the {kind}: {config.n_states:,} states, K = {config.solver.horizon}, "
            f"{r.wall_seconds:.2f} s wall, SIMD path {r.simd}"
        )
        if policy.is_game:
            head += f", pure saddle point at {100 * policy.pure_share():.1f} % of states"
        else:
            head += f", {r.lookups_per_second:.3g} state-samples/s"
        lines.append(head)
    shares = ", ".join(f"{c}: {100 * f:.1f} %" for c, f in policy.command_shares().items())
    lines.append(f"Stage-0 command shares: {shares}")
    pos = config.grid.position.values()
    speed = float(config.grid.speed.values()[np.argmin(np.abs(config.grid.speed.values() - 8))])
    glyph = _glyphs(config.uav.roll_commands_deg)
    legend = ", ".join(
        f"{g} = {c:g}°".replace("-", "−") if c <= 0 else f"{g} = +{c:g}°"
        for c, g in sorted(glyph.items())
    )
    lines += [
        "",
        f"μ_0 on the slice ζ3 = 0, ζ4 = 0, ζ5 = {speed:g} m/s (rows: ζ2 from "
        f"+{pos[-1]:g} to {pos[0]:g} m, columns: ζ1 from {pos[0]:g} to +{pos[-1]:g} m);",
        f"{legend}, * = mixed",
    ]
    z1, z2 = np.meshgrid(pos, pos[::-1])
    zeta = np.column_stack(
        [z1.ravel(), z2.ravel(), np.zeros(z1.size), np.zeros(z1.size), np.full(z1.size, speed)]
    )
    if policy.is_game:
        dist = policy.query(zeta)
        cmd = np.where(dist.max(axis=1) < 1.0, np.nan, policy.commands[dist.argmax(axis=1)])
    else:
        cmd = policy.query(zeta)
    by_index = [glyph[c] for c in config.uav.roll_commands_deg]
    idx = np.abs(np.degrees(cmd)[:, None] - np.asarray(config.uav.roll_commands_deg)).argmin(1)
    for row, nan in zip(idx.reshape(z1.shape), np.isnan(cmd).reshape(z1.shape), strict=True):
        lines.append(
            "  " + "".join("*" if m else by_index[i] for i, m in zip(row, nan, strict=True))
        )
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Shipped:
    """What :func:`ship_and_check` made and found: the ``files`` written into ``folder`` (the
    policy file, its binary, a run's CSV and the figures), the ``verification`` of the policy
    and its binary, the closed-loop ``evaluation`` beside LGVF and its ``paired`` difference
    of the mean cost g, the ``run`` flown from the policy file, and how many of its
    decisions the run flown from the binary changed (``binary_differences``; 0 when
    ``binary_same``: the same trajectory)."""

    folder: Path
    files: tuple[Path, ...]
    verification: VerifyReport
    evaluation: Evaluation
    paired: PairedDifference
    run: Trajectory
    binary_same: bool
    binary_differences: int


def ship_and_check(
    policy: Policy,
    folder: str | Path,
    seed: int,
    out: TextIO,
    *,
    runs: int = JOB_RUNS,
    minutes: float = JOB_MINUTES,
) -> Shipped:
    """Saves, exports, verifies, flies and plots ``policy`` into ``folder``: ``runs`` runs ×
    ``minutes`` beside LGVF on the stochastic target (Table 7-style, and the paired difference
    of the mean cost g with its 95 % interval), and one :data:`CHECK_MINUTES`-minute run flown
    from the policy file and from its binary. Each part's report is written to ``out`` as it
    is done."""
    from uavtrack import plots
    from uavtrack.evaluate import evaluate
    from uavtrack.policy import export_policy
    from uavtrack.sim import LGVF, BinaryPolicyController, StochasticTarget, simulate
    from uavtrack.verify import verify

    runs = check_arg("runs", runs, _RUNS)
    minutes = check_arg("minutes", minutes, _MINUTES)
    folder = Path(folder)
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
        verdict = (
            f"{a} has the {'lower' if pd.mean < 0 else 'higher'} mean cost g than {b}: "
            f"mean per-run difference {pd.mean:+.3g} ± {pd.se:.2g} (se), 95 % interval "
            f"[{lo:.3g}, {hi:.3g}] excludes 0"
        )
    else:
        verdict = (
            f"{a} − {b} in mean cost g is not resolved: mean per-run difference "
            f"{pd.mean:+.3g} ± {pd.se:.2g} (se), 95 % interval [{lo:.3g}, {hi:.3g}] "
            "includes 0"
        )
    out.write(
        f"{verdict} ({pd.n} paired runs × {minutes:g} min); lost sight {pd.lost_a} vs "
        f"{pd.lost_b} times\n"
    )
    out.write(camera_line(policy, seed) + "\n")
    traj = simulate(policy, target, minutes=CHECK_MINUTES, seed=seed)
    flown = simulate(
        BinaryPolicyController(rep.path, policy.config), target, minutes=CHECK_MINUTES, seed=seed
    )
    same = bool(
        np.array_equal(flown.uav, traj.uav)
        and np.array_equal(flown.roll_command, traj.roll_command)
    )
    at = np.searchsorted(traj.t, traj.decision_times())
    cmds = int(np.count_nonzero(flown.roll_command[at] != traj.roll_command[at]))
    out.write(
        f"\nFlown from {rep.path.name} through the no_std reader: "
        + (
            "the same trajectory as from " + npz.name
            if same
            else f"{cmds} of {traj.decision_times().size} decisions differ from {npz.name}"
        )
        + f" ({CHECK_MINUTES:g} min, seed {seed})\n"
    )
    written = [Path(npz), Path(rep.path), folder / "run.csv"]
    traj.to_csv(written[-1])
    for name, fig in (
        ("surface", plots.surface(policy)),
        ("trajectory", plots.trajectory(traj)),
        ("geometry", plots.geometry(traj, policy.config)),
    ):
        written.append(Path(plots.save(fig, folder / f"{name}.png")))
    out.write(f"\nWrote {folder}/: {', '.join(p.name for p in written)}\n")
    return Shipped(
        folder=folder,
        files=tuple(written),
        verification=v,
        evaluation=ev,
        paired=pd,
        run=traj,
        binary_same=same,
        binary_differences=cmds,
    )


def camera_line(
    policy: Policy, seed: int, *, runs: int = JOB_CAMERA_RUNS, minutes: float = JOB_CAMERA_MINUTES
) -> str:
    """One line: ``policy`` and LGVF flown on the estimate of the documented camera and tracker
    (``--sensor camera``, :mod:`uavtrack.sim.vision`) after the stochastic target, ``runs``
    runs × ``minutes``: the geolocation RMS of each and their paired difference with its 95 %
    interval, and the time each had a track."""
    from uavtrack.config import load_sensor
    from uavtrack.evaluate import evaluate
    from uavtrack.sim import LGVF, Scenario, StochasticTarget

    sc = Scenario.flight(minutes, warmup=JOB_CAMERA_WARMUP, sensor=load_sensor("camera"))
    ev = evaluate(
        [policy, LGVF()], StochasticTarget(), minutes=minutes, runs=runs, seed=seed, scenario=sc
    )
    a, b = ev.controllers
    pd = ev.paired(a, b, statistic="geo_rms_m")
    share = ev.paired(a, b, statistic="track_share")
    lo, hi = pd.ci
    return (
        f"Camera in the loop (--sensor camera, {pd.n} paired runs × {minutes:g} min): "
        f"geolocation RMS {a} {pd.mean_a:.2f} m vs {b} {pd.mean_b:.2f} m, difference "
        f"{pd.mean:+.2f} m, 95 % interval [{lo:.2f}, {hi:.2f}] ({_pct(pd.relative)}); "
        f"tracked {share.mean_a:.1f} % vs {share.mean_b:.1f} % of the time"
    )


def _pct(x: float) -> str:
    return "nan" if x != x else f"{x:+.1f} %"


@dataclass(frozen=True)
class JobResult:
    """What :func:`run_job` made: the ``config`` and ``seed`` it ran with, the solved
    ``policy`` and, when it was given a folder, what :func:`ship_and_check` made and found
    (``shipped``; None otherwise)."""

    config: Config
    seed: int
    policy: Policy
    shipped: Shipped | None = None


def run_job(
    config: Config,
    *,
    model_draws: int = DEFAULT_MODEL_DRAWS,
    seed: int | None = None,
    folder: str | Path | None = None,
    runs: int = JOB_RUNS,
    minutes: float = JOB_MINUTES,
    stream: TextIO | None = None,
) -> JobResult:
    """Runs the main job on ``config``: the cost at a few states and ``model_draws`` draws of
    each model per summary row (:func:`summarize_cost`, :func:`summarize_target`,
    :func:`summarize_uav`); the solve of the config's policy (seeded with ``seed``, default
    the config's) and a look at it (:func:`summarize_policy`); then, with ``folder``, the
    policy saved and exported, verified, flown in closed loop against the stochastic target
    beside LGVF (``runs`` runs × ``minutes``) and plotted (:func:`ship_and_check`). Each
    part's text is written to ``stream`` (default: none) as soon as it is done."""
    if not isinstance(config, Config):
        raise ValueError(f"config: {type(config).__name__}; expected a uavtrack Config")
    model_draws = check_arg("model_draws", model_draws, _DRAWS)
    s = config.seed if seed is None else check_seed(seed, "seed")
    out = stream if stream is not None else io.StringIO()
    out.write("\n" + summarize_cost(config) + "\n")
    out.write("\n" + summarize_target(config, model_draws, s) + "\n")
    out.write("\n" + summarize_uav(config, model_draws, s) + "\n")
    policy = solve(config, seed=s, progress=False)
    out.write("\n" + summarize_policy(policy))
    shipped = None
    if folder is not None:
        shipped = ship_and_check(policy, folder, s, out, runs=runs, minutes=minutes)
    return JobResult(config=config, seed=s, policy=policy, shipped=shipped)
