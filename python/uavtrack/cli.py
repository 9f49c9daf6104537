"""Command-line interface: ``uavtrack info``, ``run``, ``solve``, ``verify`` and ``export``.

Each subcommand is a :class:`Command` in :data:`COMMANDS` (help text, an argument builder and a
handler returning the exit status); add a subcommand by adding an entry. Configuration errors
are printed as ``uavtrack: error: ...`` and exit with status 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from uavtrack import __version__
from uavtrack.config import DEFAULT_PRESET, PRESETS, Config, ConfigError, resolve

__all__ = ["COMMANDS", "Command", "build_parser", "main", "print_config"]

PROG = "uavtrack"
DEFAULT_SAMPLES = 2000
"""Default number of model samples per summary row of ``uavtrack run``."""


@dataclass(frozen=True)
class Command:
    """One subcommand: its help line, argument builder and handler (returns the exit status)."""

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


# ------------------------------------------------------------------------------------------------
# Shared pieces


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the mutually exclusive ``--preset NAME`` / ``--config FILE`` options."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--preset", metavar="NAME",
        help=f"a bundled preset: {', '.join(PRESETS)} (default: {DEFAULT_PRESET})",
    )
    group.add_argument(
        "--config", metavar="FILE",
        help='a TOML config file (complete, or `preset = "NAME"` plus overrides)',
    )


def load_from_args(args: argparse.Namespace) -> Config:
    """The Config named by ``--preset`` / ``--config`` (the default preset if neither)."""
    try:
        return resolve(preset=args.preset, config=args.config)
    except OSError as exc:
        raise ConfigError(f"{args.config}: {exc}") from exc


def _fmt(x: float) -> str:
    return f"{x:.10g}"


_AXIS_LABELS = (
    ("ζ1", "position ahead", "X"),
    ("ζ2", "position left", "X"),
    ("ζ3", "heading", "Ψ"),
    ("ζ4", "roll", "C"),
    ("ζ5", "target speed", "W"),
)


def axes_table(config: Config) -> str:
    """A text table of the five grid axes in ζ order (display units)."""
    header = ("ζ", "name", "set", "count", "first", "last", "step", "unit", "periodic")
    rows = [header]
    for (zeta, name, symbol), ax in zip(_AXIS_LABELS, config.axes(), strict=True):
        rows.append((zeta, name, symbol, str(ax.count), _fmt(ax.start), _fmt(ax.stop),
                     _fmt(ax.step), ax.unit, "yes" if ax.periodic else "no"))
    right = {3, 4, 5, 6}
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = []
    for r in rows:
        cells = [c.rjust(w) if i in right else c.ljust(w)
                 for i, (c, w) in enumerate(zip(r, widths, strict=True))]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines)


def print_config(config: Config, out: TextIO) -> None:
    """Print the resolved config as TOML, the grid axes, the state count and the digest."""
    out.write(f"# resolved config (source: {config.source})\n")
    out.write(config.to_toml())
    out.write("\n")
    out.write(axes_table(config) + "\n")
    out.write(f"states: {config.n_states:,}\n")
    out.write(f"digest: {config.digest()}\n")


def _int_in(lo: int, hi: int | None, what: str) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer {what}") from None
        if value < lo or (hi is not None and value >= hi):
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer {what}")
        return value

    return parse


# ------------------------------------------------------------------------------------------------
# Subcommands


def _info_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)


def _info(args: argparse.Namespace) -> int:
    print_config(load_from_args(args), sys.stdout)
    return 0


def _run_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument(
        "--samples", metavar="N", type=_int_in(1, None, ">= 1"), default=DEFAULT_SAMPLES,
        help=f"model samples drawn per summary row (default: {DEFAULT_SAMPLES})",
    )
    parser.add_argument(
        "--seed", metavar="S", type=_int_in(0, 2**64, "with 0 <= S < 2**64"), default=None,
        help="random seed (default: the config's seed)",
    )
    parser.add_argument("--out", metavar="DIR", default="out",
                        help="folder for the policy, its binary, a run and figures (default: out)")
    parser.add_argument("--no-files", action="store_true",
                        help="only print: no solve outputs, no closed-loop check")


def _run(args: argparse.Namespace) -> int:
    config = load_from_args(args)
    print_config(config, sys.stdout)
    sys.stdout.flush()
    from uavtrack.job import run_main_job

    seed = config.seed if args.seed is None else args.seed
    run_main_job(config, samples=args.samples, seed=seed, out=sys.stdout,
                 folder=None if args.no_files else args.out)
    return 0


def _solve_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument("-o", "--output", metavar="FILE", required=True,
                        help="where to write the policy (.npz, written atomically)")
    parser.add_argument(
        "--seed", metavar="S", type=_int_in(0, 2**64, "with 0 <= S < 2**64"), default=None,
        help="random seed of the sampling (default: the config's seed)",
    )
    parser.add_argument("--threads", metavar="N", type=_int_in(1, 4096, "with 1 <= N <= 4096"),
                        default=None, help="worker threads (default: all cores)")
    parser.add_argument("--simd", choices=["auto", "avx512", "avx2", "scalar"], default=None,
                        help="force the kernel path (default: $UAVTRACK_SIMD or auto)")
    parser.add_argument("--all-stages", action="store_true",
                        help="keep μ_k and V_k of every stage, not only stages 0 and 1")
    parser.add_argument("--stage0-only", action="store_true",
                        help="keep only stage 0 (smaller file; verify then re-solves V_1)")
    parser.add_argument("--no-progress", action="store_true", help="no progress display")


def _solve(args: argparse.Namespace) -> int:
    from uavtrack.solver import solve

    config = load_from_args(args)
    out = Path(args.output)
    if out.is_dir():
        raise ConfigError(f"--output {out}: is a directory; expected a file path")
    if not out.parent.exists():
        raise ConfigError(f"--output {out}: folder {out.parent} does not exist")
    print(f"solving {config.name} ({config.model} model, {config.n_states:,} states, "
          f"K = {config.solver.horizon}, N_p = {config.solver.samples}, "
          f"seed {config.seed if args.seed is None else args.seed})", flush=True)
    policy = solve(config, seed=args.seed, progress=not args.no_progress,
                   threads=args.threads, simd=args.simd, all_stages=args.all_stages,
                   keep_v1=not args.stage0_only)
    policy.save(out)
    r = policy.report
    assert r is not None
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    if policy.is_game:
        print(f"wall time {r.wall_seconds:.1f} s, peak RSS {r.peak_rss_mb:.0f} MB, "
              f"SIMD path {r.simd}; pure saddle point (eq. 21) at "
              f"{100 * policy.pure_share():.2f} % of states (stage 0)")
    else:
        print(f"wall time {r.wall_seconds:.1f} s, {r.lookups:.3e} state-samples, "
              f"{r.lookups_per_second:.3e} state-samples/s, peak RSS {r.peak_rss_mb:.0f} MB, "
              f"SIMD path {r.simd}")
    shares = ", ".join(f"{c}: {100 * f:.1f} %" for c, f in policy.command_shares().items())
    name = "γ_0 (pure) command shares" if policy.is_game else "μ_0 command shares"
    print(f"{name}: {shares}")
    return 0


def _verify_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("policy", metavar="POLICY", help="a policy file (.npz) to check")
    parser.add_argument("--bin", metavar="FILE", default=None,
                        help="also check this exported binary against the policy")
    parser.add_argument("--states", metavar="N", type=_int_in(1, None, ">= 1"), default=1000,
                        help="grid states to re-check (default: 1000)")
    parser.add_argument("--seed", metavar="S", type=_int_in(0, 2**63, "with 0 <= S < 2**63"),
                        default=20240607, help="seed of the check's own samples")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def _verify(args: argparse.Namespace) -> int:
    from uavtrack.policy import PolicyFileError
    from uavtrack.verify import verify

    try:
        report = verify(args.policy, bin=args.bin, states=args.states, seed=args.seed)
    except (PolicyFileError, OSError) as exc:
        print(f"{PROG}: error: unusable input: {exc}", file=sys.stderr)
        return 2
    print(report.to_json() if args.json else report.table())
    return 0 if report.passed else 1


def _float_list(text: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected comma-separated numbers, e.g. 0,3,4.5") from None
    if not values or any(v != v or v in (float("inf"), float("-inf")) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated finite numbers")
    return values


def _float_in(lo: float | None, what: str, strict: bool = False) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected a number {what}") from None
        if value != value or value in (float("inf"), float("-inf")) or (
                lo is not None and (value <= lo if strict else value < lo)):
            raise argparse.ArgumentTypeError(f"{text!r}: expected a number {what}")
        return value

    return parse


TARGET_CHOICES = ("stochastic", "evasive", "road", "replay")
"""The ``--target`` models of ``simulate`` and ``evaluate``."""
BASELINE_CHOICES = ("lgvf", "orbit")
"""The ``--baseline`` controllers."""


def _sim_arguments(parser: argparse.ArgumentParser, *, evaluate: bool) -> None:
    """The options ``simulate`` and ``evaluate`` share."""
    parser.add_argument("--target", choices=TARGET_CHOICES, default="stochastic",
                        help="target model (default: stochastic, Section 3.3 with Table 4)")
    parser.add_argument("--track", metavar="CSV", default=None,
                        help="the recorded track of --target replay (header t,x,y: s, m, m)")
    parser.add_argument("--target-policy", metavar="FILE", default=None,
                        help="the game policy γ* whose κ* the evasive target plays (default: "
                             "the first game policy given with --policy)")
    parser.add_argument("--minutes", metavar="M", type=_float_in(0, "> 0", strict=True),
                        default=15.0, help="length of the metrics window (default: 15)")
    parser.add_argument("--warmup", metavar="S", type=_float_in(0, ">= 0"), default=60.0,
                        help="seconds flown before the window (default: 60)")
    parser.add_argument("--seed", metavar="S", type=_int_in(0, 2**63, "with 0 <= S < 2**63"),
                        default=1, help="random seed (default: 1)")
    if evaluate:
        parser.add_argument("--runs", metavar="N", type=_int_in(1, None, ">= 1"), default=20,
                            help="runs per controller and wind speed (default: 20)")
        parser.add_argument("--wind", metavar="LIST", type=_float_list, default=[0.0],
                            help="steady wind speeds, m/s, comma-separated (default: 0)")
    else:
        parser.add_argument("--run", metavar="R", type=_int_in(0, 2**31, ">= 0"), default=0,
                            help="run index within the seed (default: 0)")
        parser.add_argument("--wind", metavar="SPEED", type=_float_in(0, ">= 0"), default=0.0,
                            help="steady wind speed, m/s (default: 0)")
    parser.add_argument("--wind-direction", metavar="DEG", type=_float_in(None, "(deg)"),
                        default=0.0, help="direction the wind blows to, deg counter-clockwise "
                                          "from +x (default: 0, east as in Tables 8-9)")
    parser.add_argument("--wind-error", metavar="E1,E2", type=_float_list, default=[0.0, 0.0],
                        help="bias of the controller's wind estimate, m/s (default: 0,0)")
    parser.add_argument("--wind-error-std", metavar="SD", type=_float_in(0, ">= 0"),
                        default=0.0, help="per-run random error of the wind estimate per axis, "
                                          "m/s (default: 0)")
    parser.add_argument("--gusts", metavar="SD", type=_float_in(0, ">= 0"), default=0.0,
                        help="gust standard deviation per axis, m/s (default: 0)")
    parser.add_argument("--obs-noise", metavar="SD", type=_float_in(0, ">= 0"), default=0.0,
                        help="noise on the target position the controller sees, m (default: 0)")
    parser.add_argument("--velocity", choices=["truth", "track"], default="truth",
                        help="target heading/speed the controller uses: true, or estimated "
                             "from the observed track (default: truth)")
    parser.add_argument("--truth-model", choices=["default", "planning"], default="default",
                        help="simulated aircraft: the richer truth model, or the planning "
                             "model (first-order roll, no disturbances)")
    parser.add_argument("--standoff", metavar="R", default=None,
                        help="LGVF standoff radius, m" + (", or 'auto' to sweep it first"
                                                           if evaluate else "")
                        + " (default: the documented sweep's choice)")
    parser.add_argument("--bank", metavar="DEG", type=_float_in(None, "(deg)"), default=-15.0,
                        help="roll command of the constant-bank orbit (default: -15)")
    parser.add_argument("--no-progress", action="store_true", help="no progress display")


def _load_target(args: argparse.Namespace, policies: list) -> object:
    from uavtrack import targets
    from uavtrack.policy import load_policy

    if args.track is not None and args.target != "replay":
        raise ValueError(f"--track {args.track}: only used with --target replay")
    if args.target_policy is not None and args.target != "evasive":
        raise ValueError(f"--target-policy {args.target_policy}: only used with --target evasive")
    if args.target == "stochastic":
        return targets.StochasticTarget()
    if args.target == "road":
        return targets.RoadTarget()
    if args.target == "replay":
        if args.track is None:
            raise ValueError("--target replay: needs --track CSV (header t,x,y)")
        return targets.ReplayTarget(args.track)
    if args.target_policy is not None:
        game = load_policy(args.target_policy)
    else:
        game = next((p for p in policies if p.is_game), None)
        if game is None:
            raise ValueError("--target evasive: needs a game policy (--target-policy FILE, or a "
                             "game policy among --policy)")
    return targets.EvasiveTarget(game)


def _scenario(args: argparse.Namespace, wind: tuple[float, float]) -> object:
    from uavtrack import sim, targets

    if len(args.wind_error) != 2:
        raise ValueError(f"--wind-error {args.wind_error}: expected two numbers E1,E2 (m/s)")
    truth = sim.TruthModel.planning() if args.truth_model == "planning" else \
        sim.TruthModel(gust_std=args.gusts)
    if args.truth_model == "planning" and args.gusts:
        raise ValueError("--gusts: the planning truth model has no gusts")
    return sim.Scenario(
        duration=args.warmup + 60.0 * args.minutes, warmup=args.warmup, wind=wind,
        wind_error=tuple(args.wind_error), wind_error_std=args.wind_error_std,
        observation=targets.Observation(noise_std=args.obs_noise, velocity=args.velocity),
        truth=truth,
    )


def _standoff(text: str | None) -> float | None:
    if text is None or text == "auto":
        return None
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0 and value != float("inf")):
        raise ValueError(f"--standoff {text!r}: expected a radius > 0 (m) or 'auto'")
    return value


def _baseline(name: str, args: argparse.Namespace, standoff: float | None) -> object:
    from uavtrack import baselines

    if name == "lgvf":
        return baselines.LGVF(baselines.DEFAULT_STANDOFF if standoff is None else standoff)
    return baselines.ConstantBank(args.bank)


def _simulate_arguments(parser: argparse.ArgumentParser) -> None:
    who = parser.add_mutually_exclusive_group(required=True)
    who.add_argument("--policy", metavar="FILE", help="a solved policy (.npz) to fly")
    who.add_argument("--baseline", choices=BASELINE_CHOICES, help="fly a baseline instead")
    _sim_arguments(parser, evaluate=False)
    parser.add_argument("-o", "--output", metavar="FILE", required=True,
                        help="where to write the run (CSV, one row per 0.1 s, written "
                             "atomically)")


def _simulate(args: argparse.Namespace) -> int:
    import math

    from uavtrack import sim
    from uavtrack.evaluate import ProgressLine
    from uavtrack.policy import load_policy

    out = Path(args.output)
    if out.is_dir():
        raise ValueError(f"--output {out}: is a directory; expected a file path")
    if args.standoff == "auto":
        raise ValueError("--standoff auto: only for evaluate; give a radius (m)")
    policies = [load_policy(args.policy)] if args.policy else []
    target = _load_target(args, policies)
    a = math.radians(args.wind_direction)
    scenario = _scenario(args, (args.wind * math.cos(a), args.wind * math.sin(a)))
    ctrl = policies[0] if policies else _baseline(args.baseline, args, _standoff(args.standoff))
    bar = ProgressLine("simulate", not args.no_progress)
    traj = sim.simulate(ctrl, target, scenario, seed=args.seed, run=args.run,
                        progress=bar.update)
    bar.finish()
    traj.to_csv(out)
    m = traj.metrics()
    print(f"wrote {out} ({traj.t.size} rows, every {scenario.log_dt:g} s)")
    print(f"{traj.controller} vs {target.describe()}, wind {args.wind:g} m/s, seed {args.seed} "
          f"run {args.run}; window {m.t0:g}-{m.t1:g} s:")
    print(f"  ϑ min/max {m.azimuth_min_deg:.1f}/{m.azimuth_max_deg:.1f} deg, var "
          f"{m.azimuth_var_deg2:.1f} deg²; ρ avg {m.rho_mean:.1f} m, var {m.rho_var:.0f} m²; "
          f"avg g {m.g_mean:.3f}")
    print(f"  lost sight {m.lost_count}× ({m.lost_time:.1f} s out of the FOR), in FOV "
          f"{100 * m.fov_share:.1f} %; roll commands: "
          + ", ".join(f"{k}: {100 * v:.1f} %" for k, v in m.roll_shares.items()))
    return 0


def _evaluate_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", metavar="FILE", action="append", default=[],
                        help="a solved policy (.npz); repeat for several")
    parser.add_argument("--baseline", choices=BASELINE_CHOICES, action="append", default=[],
                        help="a baseline controller; repeat for several")
    _sim_arguments(parser, evaluate=True)
    parser.add_argument("-o", "--output", metavar="PREFIX", default="evaluation",
                        help="writes PREFIX.csv and PREFIX.json (default: evaluation)")
    parser.add_argument("--report", metavar="DIR", default=None,
                        help="also write DIR/report.html: tables, figures, configs, command")


def _evaluate(args: argparse.Namespace) -> int:
    from uavtrack import baselines
    from uavtrack.evaluate import ProgressLine, evaluate
    from uavtrack.policy import load_policy

    if not args.policy and not args.baseline:
        raise ValueError("evaluate: give at least one --policy FILE or --baseline NAME")
    if any(w < 0 for w in args.wind):
        raise ValueError(f"--wind {args.wind}: expected wind speeds >= 0 (m/s)")
    prefix = Path(args.output)
    if not prefix.parent.exists():
        raise ValueError(f"--output {prefix}: folder {prefix.parent} does not exist")
    policies = [load_policy(p) for p in args.policy]
    target = _load_target(args, policies)
    scenario = _scenario(args, (0.0, 0.0))
    standoff = _standoff(args.standoff)
    if "lgvf" in args.baseline and args.standoff == "auto":
        bar = ProgressLine("standoff sweep", not args.no_progress)
        sweep = baselines.standoff_sweep(target, runs=args.runs, minutes=args.minutes,
                                         seed=args.seed + baselines.SWEEP_SEED,
                                         scenario=scenario, progress=bar.update)
        bar.finish()
        print(sweep.table() + "\n")
        standoff = sweep.best
    ctrls = [*policies, *(_baseline(b, args, standoff) for b in args.baseline)]
    ev = evaluate(ctrls, target, minutes=args.minutes, runs=args.runs, winds=args.wind,
                  wind_direction_deg=args.wind_direction, seed=args.seed, scenario=scenario,
                  progress=not args.no_progress)
    print(ev.tables())
    csv_path = ev.to_csv(prefix.with_name(prefix.name + ".csv"))
    json_path = ev.to_json(prefix.with_name(prefix.name + ".json"))
    print(f"\nwrote {csv_path} and {json_path}")
    if args.report is not None:
        from uavtrack.config import load_preset
        from uavtrack.report import write_report
        from uavtrack.sim import simulate

        a = math.radians(args.wind_direction)
        w0 = args.wind[0] if args.wind else 0.0
        first = _scenario(args, (w0 * math.cos(a), w0 * math.sin(a)))
        runs = {label: simulate(c, target, first, seed=args.seed)
                for label, c in zip(ev.controllers, ctrls, strict=True)}
        world = policies[0].config if policies else load_preset("quick-stochastic")
        path = write_report(args.report, ev, ctrls, runs, world, argv=args.argv)
        print(f"wrote {path}")
    return 0


def _export_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("policy", metavar="POLICY", help="a policy file (.npz)")
    parser.add_argument("--format", default="bin", metavar="FORMAT",
                        help="bin (compact, embedded_export/FORMAT.md) or npz (full precision)")
    parser.add_argument("-o", "--output", metavar="FILE", required=True,
                        help="where to write (atomically)")
    parser.add_argument("--all-stages", action="store_true",
                        help="every stored stage, not only stage 0")
    parser.add_argument("--values", action="store_true",
                        help="bin: also store V_k quantized to 16 bits")


def _export(args: argparse.Namespace) -> int:
    from uavtrack.export import FORMATS, export_policy
    from uavtrack.policy import load_policy

    if args.format not in FORMATS:
        raise ConfigError(f"--format {args.format!r}: expected one of {', '.join(FORMATS)}")
    policy = load_policy(args.policy)
    report = export_policy(policy, args.output, args.format, all_stages=args.all_stages,
                           values=args.values)
    print(report.summary())
    return 0


def _plot_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="figure", metavar="FIGURE", required=True)

    def add(name: str, help: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help, description=help)
        p.add_argument("-o", "--output", metavar="FILE", default=f"{name}.png",
                       help=f"image to write, .png, .svg or .pdf (default: {name}.png)")
        return p

    p = add("surface", "the control surface of a policy on the (ζ1, ζ2) plane (Figures 4, 10)")
    p.add_argument("policy", metavar="POLICY", help="a solved policy (.npz)")
    p.add_argument("--slice", metavar="ZETA3_DEG,ZETA4_DEG,ZETA5", type=_float_list,
                   default=[0.0, 0.0, 8.0],
                   help="heading (deg), roll (deg), target speed (m/s) of the slice, snapped "
                        "to the grid (default: 0,0,8)")
    p.add_argument("--stage", metavar="K", type=_int_in(0, None, ">= 0"), default=0,
                   help="the stage k of μ_k / γ_k (default: 0)")
    p = add("trajectory", "UAV and target paths of a run (Figures 13, 16)")
    p.add_argument("run", metavar="RUN.csv", help="a run written by uavtrack simulate")
    p = add("geometry", "azimuth with the pan limits, and distance, against time "
                        "(Figures 14, 17)")
    p.add_argument("run", metavar="RUN.csv", help="a run written by uavtrack simulate")
    add_config_arguments(p)
    p = add("roll", "the roll-command sequence of a run (Figures 15, 18)")
    p.add_argument("run", metavar="RUN.csv", help="a run written by uavtrack simulate")
    p = add("target-samples", "target positions after one hold from two speeds (Figure 9)")
    add_config_arguments(p)
    p.add_argument("--speeds", metavar="LIST", type=_float_list, default=[8.0, 16.0],
                   help="initial speeds, m/s, comma-separated (default: 8,16)")
    p.add_argument("--samples", metavar="N", type=_int_in(1, None, ">= 1"), default=1000,
                   help="samples per speed (default: 1000)")
    p.add_argument("--seed", metavar="S", type=_int_in(0, 2**63, "with 0 <= S < 2**63"),
                   default=None, help="random seed (default: the config's seed)")
    p = add("turn-rate-window", "the turn-rate window h(ν) of the target model (Figure 8)")
    add_config_arguments(p)
    p = add("cost", "the azimuth penalty g1(ϑ) with the pan limits (Figure 3)")
    add_config_arguments(p)


def _plot(args: argparse.Namespace) -> int:
    from uavtrack import plots

    out = Path(args.output)
    if out.suffix.lower() not in plots.FORMATS:
        raise ValueError(f"--output {out}: unknown image suffix {out.suffix!r}; expected one "
                         f"of {', '.join(plots.FORMATS)}")
    if args.figure == "surface":
        from uavtrack.policy import load_policy

        if len(args.slice) != 3:
            raise ValueError(f"--slice {','.join(f'{v:g}' for v in args.slice)}: expected "
                             "three numbers ZETA3_DEG,ZETA4_DEG,ZETA5")
        fig = plots.surface(load_policy(args.policy), args.slice, stage=args.stage)
    elif args.figure == "trajectory":
        fig = plots.trajectory(args.run)
    elif args.figure == "geometry":
        fig = plots.geometry(args.run, load_from_args(args))
    elif args.figure == "roll":
        fig = plots.roll(args.run)
    elif args.figure == "target-samples":
        fig = plots.target_samples(load_from_args(args), speeds=args.speeds, n=args.samples,
                                   seed=args.seed)
    elif args.figure == "turn-rate-window":
        fig = plots.turn_rate_window(load_from_args(args))
    else:
        fig = plots.cost(load_from_args(args))
    plots.save(fig, out)
    print(f"wrote {out}")
    return 0


COMMANDS: dict[str, Command] = {
    "info": Command(
        "print the resolved configuration, its grid and its digest", _info_arguments, _info
    ),
    "run": Command("run the main job on the resolved configuration", _run_arguments, _run),
    "solve": Command("solve the configuration's dynamic program and save the policy",
                     _solve_arguments, _solve),
    "verify": Command("check a solved policy (and its binary) independently of the solver",
                      _verify_arguments, _verify),
    "export": Command("write a policy for the aircraft: compact binary or full-precision npz",
                      _export_arguments, _export),
    "simulate": Command("fly one closed-loop run in simulation and write it as CSV",
                        _simulate_arguments, _simulate),
    "evaluate": Command("fly policies and baselines over many runs and winds; print and write "
                        "Table 7- and Tables 8/9-style statistics", _evaluate_arguments,
                        _evaluate),
    "plot": Command("draw a figure of the paper from a policy, a run or a config (PNG, SVG, "
                    "PDF)", _plot_arguments, _plot),
}
"""The subcommands, in the order ``--help`` lists them."""


# ------------------------------------------------------------------------------------------------
# Entry point


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one sub-parser per entry of :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Optimal roll-command policies for vision-based UAV target tracking "
        "(Quintero & Hespanha).",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, cmd in COMMANDS.items():
        p = sub.add_parser(name, help=cmd.help, description=cmd.help)
        cmd.add_arguments(p)
        p.set_defaults(handler=cmd.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default: ``sys.argv[1:]``) and return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)  # for reports that reproduce
    except SystemExit as exc:  # argparse has printed usage and the error (or --help)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        return int(args.handler(args))
    except (ConfigError, ValueError, OSError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
