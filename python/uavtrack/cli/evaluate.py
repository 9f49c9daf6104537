"""``uavtrack evaluate``: fly policies and baselines over many runs and winds; print and write
Table 7- and Tables 8/9-style statistics, and with a baseline the paired differences of every
policy against every baseline on common random numbers (and, with ``--report``, an HTML
report). With ``--sensor camera`` every controller flies on the tracker's estimate, and the
tables and the paired comparisons add the track's quality (geolocation error, time with a
track, losses, NEES, detections)."""

from __future__ import annotations

import argparse
from pathlib import Path

from uavtrack._utils.choices import SPREADS
from uavtrack.cli import _sim

HELP = (
    "fly policies and baselines over many runs and winds; print and write Table 7- and "
    "Tables 8/9-style statistics"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--policy",
        metavar="FILE",
        action="append",
        default=[],
        help=_sim.POLICY_HELP + "; repeat for several",
    )
    parser.add_argument(
        "--label",
        metavar="NAME",
        action="append",
        default=[],
        help="the name of a --policy in the tables, the CSV and the JSON, one per --policy in "
        "its order (default: μ*, μ* (wind library), with the config's name where two collide)",
    )
    parser.add_argument(
        "--baseline",
        choices=_sim.BASELINE_CHOICES,
        action="append",
        default=[],
        help="a baseline controller; repeat for several",
    )
    _sim.add_policy_arguments(parser)
    _sim.add_sim_arguments(parser, evaluate=True)
    parser.add_argument(
        "--spread",
        choices=SPREADS,
        default="sd",
        help="what the tables' ± shows: the standard deviation over runs (sd) "
        "or the standard error of the mean, sd/sqrt(runs) (se) "
        "(default: sd)",
    )
    parser.add_argument(
        "-o",
        "--output",
        metavar="PREFIX",
        default="evaluation",
        help="writes PREFIX.csv and PREFIX.json, and with a policy and a "
        "baseline PREFIX-paired.csv (default: evaluation)",
    )
    parser.add_argument(
        "--report",
        metavar="DIR",
        default=None,
        help="also write DIR/report.html: tables, figures, configs, command",
    )


def run(args: argparse.Namespace) -> int:
    from uavtrack import sim
    from uavtrack._utils.progress import Progress
    from uavtrack.evaluate import evaluate

    if not args.policy and not args.baseline:
        raise ValueError("evaluate: give at least one --policy FILE or --baseline NAME")
    if any(w < 0 for w in args.wind):
        raise ValueError(f"--wind {args.wind}: expected wind speeds >= 0 (m/s)")
    prefix = Path(args.output)
    if not prefix.parent.exists():
        raise ValueError(f"--output {prefix}: folder {prefix.parent} does not exist")
    if args.replan is not None and not args.policy:
        raise ValueError(
            f"--replan {args.replan:g}: only for a --policy (a baseline keeps its own period)"
        )
    policies, pol_ctrls = _sim.load_controllers(args, args.policy, args.label)
    target = _sim.load_target(args, policies)
    # The sweep and the evaluation fly in the policies' world (the baselines have no config).
    scenario = _sim.scenario(args, (0.0, 0.0)).in_world_of(pol_ctrls)
    radius = _sim.standoff(args.standoff)
    if "lgvf" in args.baseline and args.standoff == "auto":
        bar = Progress("standoff sweep", not args.no_progress)
        sweep = sim.standoff_sweep(
            target,
            runs=args.runs,
            minutes=args.minutes,
            seed=args.seed + sim.SWEEP_SEED,
            scenario=scenario,
            progress=bar.update,
        )
        bar.finish()
        print(sweep.table() + "\n")
        radius = sweep.best
    ctrls = [*pol_ctrls, *(_sim.baseline(b, args, radius) for b in args.baseline)]
    ev = evaluate(
        ctrls,
        target,
        minutes=args.minutes,
        runs=args.runs,
        winds=args.wind,
        wind_direction_deg=args.wind_direction,
        seed=args.seed,
        scenario=scenario,
        progress=not args.no_progress,
    )
    print(ev.tables(spread=args.spread))
    paired = bool(ev.default_pairs())
    if paired:
        for st in ev.paired_statistics:
            print("\n" + ev.paired_table(statistic=st).text())
    csv_path = ev.to_csv(prefix.with_name(prefix.name + ".csv"))
    json_path = ev.to_json(prefix.with_name(prefix.name + ".json"))
    if paired:
        pcsv = ev.paired_to_csv(
            prefix.with_name(prefix.name + "-paired.csv"), statistic=ev.paired_statistics
        )
        print(f"\nwrote {csv_path}, {pcsv} and {json_path}")
    else:
        print(f"\nwrote {csv_path} and {json_path}")
    if args.report is not None:
        from uavtrack.report import write_report

        w0 = args.wind[0] if args.wind else 0.0
        first = scenario.with_(wind=sim.wind_vector(w0, args.wind_direction))
        runs = {
            label: sim.simulate(c, target, scenario=first, seed=args.seed)
            for label, c in zip(ev.controllers, ctrls, strict=True)
        }
        world = sim.world_config(ctrls, first)
        path = write_report(
            args.report,
            ev,
            controllers=ctrls,
            runs=runs,
            config=world,
            argv=args.argv,
            spread=args.spread,
        )
        print(f"wrote {path}")
    return 0
