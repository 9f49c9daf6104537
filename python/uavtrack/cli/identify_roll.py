"""``uavtrack identify-roll``: fly roll-command steps in JSBSim and write the measured roll
responses as the CSV that ``[uav.roll_response] source = "csv"`` loads
(:mod:`uavtrack.identify.roll`)."""

from __future__ import annotations

import argparse

from uavtrack._utils.choices import DEFAULT_AIRCRAFT
from uavtrack.cli._args import add_seed_argument, float_in, int_in, output_file
from uavtrack.config import PRESETS, ConfigError, resolve

HELP = (
    "fly roll-command steps for every (phi0, r), r in U(phi0), in JSBSim with turbulence "
    "and write the roll responses as a roll-library CSV"
)
DEFAULT_CONFIG = "wing-stochastic"
"""The preset whose airspeed, altitude, roll set C, roll step and hold T are used by default
(the default aircraft's)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--preset",
        metavar="NAME",
        help=f"the preset giving the airspeed, altitude, roll set C, roll step "
        f"and hold T: one of {', '.join(PRESETS)} (default: "
        f"{DEFAULT_CONFIG})",
    )
    group.add_argument("--config", metavar="FILE", help="a TOML config instead of --preset")
    parser.add_argument(
        "--aircraft",
        metavar="NAME",
        default=DEFAULT_AIRCRAFT,
        help="an aircraft shipped with uavtrack or jsbsim, an aircraft folder DIR "
        "holding DIR/<DIR's name>.xml, or an aircraft's XML file (an autopilot's SITL model) "
        f"(default: {DEFAULT_AIRCRAFT}, the Zagi flying wing shipped with uavtrack)",
    )
    parser.add_argument(
        "--turbulence",
        metavar="W20",
        type=float_in(0, ">= 0 (m/s)"),
        default=5.0,
        help="Dryden turbulence intensity, the wind speed at 20 ft "
        "of MIL-F-8785C, m/s (default: 5)",
    )
    parser.add_argument(
        "--trials",
        metavar="N",
        type=int_in(1, 10001, "with 1 <= N <= 10000"),
        default=20,
        help="steps flown per (phi0, r) pair (default: 20)",
    )
    add_seed_argument(
        parser, 1, "random seed of the turbulence and the settling holds (default: 1)"
    )
    parser.add_argument(
        "-o",
        "--output",
        metavar="CSV",
        required=True,
        help="where to write the roll responses (written atomically)",
    )


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from uavtrack import sim
    from uavtrack.identify.roll import identify_roll, roll_pairs, write_roll_csv

    out = output_file(args.output)
    try:
        config = resolve(
            preset=args.preset if args.preset or args.config else DEFAULT_CONFIG, config=args.config
        )
    except OSError as exc:
        raise ConfigError(f"{args.config}: {exc}") from exc
    try:
        truth = sim.JSBSimTruth(aircraft=args.aircraft, turbulence_w20=args.turbulence, workers=1)
    except ValueError as e:
        raise ValueError(f"--aircraft: {e}") from None
    u = config.uav
    pairs = roll_pairs(config)
    print(
        f"identifying the roll response of {args.aircraft} at {u.airspeed:g} m/s, "
        f"{u.altitude:g} m ({config.name}): {len(pairs)} (phi0, r) pairs x {args.trials} "
        f"trials, hold T = {config.solver.period:g} s, turbulence W20 {args.turbulence:g} "
        f"m/s, seed {args.seed}",
        flush=True,
    )
    trials = identify_roll(config, truth=truth, trials=args.trials, seed=args.seed)
    ap = truth.autopilot
    gains = ", ".join(f"{k} {getattr(ap, k):g}" for k in ap.__dataclass_fields__)
    header = (
        f"roll responses of JSBSim {args.aircraft} (uavtrack identify-roll)\n"
        f"config {config.name}: airspeed {u.airspeed:g} m/s, altitude {u.altitude:g} m, "
        f"C = {list(u.roll_commands_deg)} deg, hold T = {config.solver.period:g} s\n"
        f"turbulence W20 {args.turbulence:g} m/s, {args.trials} trials per pair, seed "
        f"{args.seed}\nautopilot: {gains}\n"
        "columns: trial label, phi0_deg (roll held before the step), r_deg (command), "
        "t_s (s since the step), roll_deg (JSBSim's roll)"
    )
    path = write_roll_csv(out, trials, header=header)
    settled = np.array([t.settled_error_deg for t in trials])
    end = np.array([np.degrees(t.roll[-1]) - t.r_deg for t in trials])
    print(
        f"roll error at the end of the settling holds: mean {settled.mean():+.2f} deg, "
        f"max |error| {np.abs(settled).max():.2f} deg; after T: mean {end.mean():+.2f} deg, "
        f"sd {end.std():.2f} deg"
    )
    print(f"wrote {path} ({len(trials)} trials)")
    return 0
