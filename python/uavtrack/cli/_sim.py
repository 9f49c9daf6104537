"""The options and objects ``simulate`` and ``evaluate`` share: the policies (solved ``.npz``
files, or compact ``.bin`` binaries with the config they were solved from), the re-planning
period, the target model, the scenario and the baselines (imports of the simulator happen
inside the functions, so ``--help`` stays fast)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from uavtrack._core import BINARY_MAGIC, LIBRARY_MAGIC
from uavtrack._utils.choices import DEFAULT_AIRCRAFT
from uavtrack.cli._args import add_seed_argument, float_in, float_list, int_in, load_from_args
from uavtrack.config import PRESETS

if TYPE_CHECKING:
    from uavtrack.config import SensorConfig
    from uavtrack.policy import Policy
    from uavtrack.sim import Controller, JSBSimTruth, Scenario, TargetModel, TruthModel

TRUTH_CHOICES = ("default", "planning", "jsbsim")
"""The ``--truth-model`` choices."""
TARGET_CHOICES = ("stochastic", "evasive", "road", "sumo", "replay")
"""The ``--target`` models of ``simulate`` and ``evaluate``."""
BASELINE_CHOICES = ("lgvf", "orbit")
"""The ``--baseline`` controllers."""

POLICY_HELP = (
    "a solved policy to fly: a policy file (.npz), or its compact binary (.bin, "
    "from `uavtrack export --format bin`) with --preset/--config naming the config "
    "it was solved with"
)


def add_policy_arguments(parser: argparse.ArgumentParser) -> None:
    """``--preset``/``--config`` (the config of ``.bin`` policies) and ``--replan``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--preset",
        metavar="NAME",
        help="the preset a .bin --policy was solved with (one of "
        f"{', '.join(PRESETS)}): its grid, roll set C, hold T and world; "
        "only with a .bin policy",
    )
    group.add_argument(
        "--config",
        metavar="FILE",
        help="the TOML config a .bin --policy was solved with (as --preset)",
    )
    parser.add_argument(
        "--replan",
        metavar="S",
        type=float_in(0, "> 0 (s)", strict=True),
        default=None,
        help="re-planning period of the policies, s: decide every S seconds "
        "(mu*_0 or a draw of gamma*_0 at the current state) instead of "
        "every T; the policy still plans with T-second holds. A whole "
        "multiple of 0.1 s, not below the truth model's dead time 0.1 s "
        "(default: each policy's hold T). Baselines keep their own "
        "periods (LGVF 0.2 s)",
    )


def is_binary(path: str) -> bool:
    """Whether ``path`` names a compact policy binary: a ``.bin`` file name, or a file that
    starts with the binary's magic."""
    p = Path(path)
    if p.suffix.lower() == ".bin":
        return True
    try:
        with p.open("rb") as f:
            return f.read(len(BINARY_MAGIC)) in (BINARY_MAGIC, LIBRARY_MAGIC)
    except OSError:
        return False


def load_controllers(
    args: argparse.Namespace, files: list[str], labels: list[str] | None = None
) -> tuple[list[Policy], list[Controller]]:
    """The policies of ``files`` (``--policy``): the solved ``.npz`` policies (for the evasive
    target's κ* and the report's surfaces) and a controller per file, in order: a
    :class:`~uavtrack.sim.PolicyController` for a ``.npz`` (a
    :class:`~uavtrack.sim.LibraryController` for a wind library's ``.npz``), a
    :class:`~uavtrack.sim.BinaryPolicyController` with the ``--preset``/``--config`` config
    for a ``.bin`` (a :class:`~uavtrack.sim.BinaryLibraryController` for a wind library's);
    each decides every ``--replan`` seconds (default: its hold T), named by ``labels`` (one per
    file, ``--label``) when given."""
    from uavtrack import sim
    from uavtrack.policy import is_library, is_library_binary, load_library, load_policy

    binaries = [f for f in files if is_binary(f)]
    named = args.preset is not None or args.config is not None
    if named and not binaries:
        opt = "--preset" if args.preset is not None else "--config"
        raise ValueError(
            f"{opt}: names the config of a .bin --policy; no .bin policy given "
            "(a .npz policy carries its own config)"
        )
    if binaries and not named:
        raise ValueError(
            f"--policy {binaries[0]}: a compact binary does not carry its config; "
            "name the config it was solved with (--preset NAME or --config FILE)"
        )
    config = load_from_args(args) if binaries else None
    names = check_labels(labels or [], files)
    policies: list[Policy] = []
    ctrls: list[Controller] = []
    for f, name in zip(files, names, strict=True):
        if f in binaries:
            assert config is not None
            if is_library_binary(f):
                ctrls.append(sim.BinaryLibraryController(f, config, replan=args.replan, name=name))
            else:
                ctrls.append(sim.BinaryPolicyController(f, config, replan=args.replan, name=name))
        elif is_library(f):
            ctrls.append(sim.LibraryController(load_library(f), replan=args.replan, name=name))
        else:
            pol = load_policy(f)
            policies.append(pol)
            ctrls.append(sim.PolicyController(pol, replan=args.replan, name=name))
    return policies, ctrls


def check_labels(labels: list[str], files: list[str]) -> list[str | None]:
    """``--label``: none (every policy keeps its default name), or one non-empty, distinct
    name per ``--policy`` file, in order."""
    if not labels:
        return [None] * len(files)
    if len(labels) != len(files):
        raise ValueError(
            f"--label: {len(labels)} given for {len(files)} --policy; expected one --label per "
            "--policy, in the same order"
        )
    for label in labels:
        if not label.strip():
            raise ValueError(f"--label {label!r}: expected a non-empty name")
        if labels.count(label) > 1:
            raise ValueError(f"--label {label!r}: given twice; expected a distinct name per policy")
    return list(labels)


def add_sumo_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``--target sumo`` (:class:`uavtrack.sim.targets.SumoOptions`)."""
    parser.add_argument(
        "--sumo-network",
        metavar="NET",
        default=None,
        help="--target sumo: the road network, generated per seed by SUMO's netgenerate "
        "(grid, spider or random; traffic lights at every junction) or a SUMO .net.xml "
        "or OpenStreetMap .osm file (through netconvert) (default: grid, 6x6 junctions "
        "200 m apart, 13.89 m/s)",
    )
    parser.add_argument(
        "--sumo-traffic",
        metavar="VEH_PER_H",
        type=float_in(0, ">= 0 (vehicles per hour)"),
        default=None,
        help="--target sumo: background vehicles inserted per hour between random edges "
        "(default: 600)",
    )
    parser.add_argument(
        "--sumo-cache",
        metavar="DIR",
        default=None,
        help="--target sumo: keep each drive in DIR (made if missing) and read it back next "
        "time instead of running SUMO again; a drive is keyed by its seed, duration, options "
        "and the SUMO version (default: no cache)",
    )


def sumo_options(args: argparse.Namespace) -> dict[str, object]:
    """The keywords of the ``--sumo-*`` options: those of
    :class:`~uavtrack.sim.targets.SumoOptions`, and ``cache`` (the drive cache folder) when
    given (ValueError naming an option given without ``--target sumo``)."""
    given = {"network": args.sumo_network, "traffic": args.sumo_traffic, "cache": args.sumo_cache}
    if args.target != "sumo":
        for key, value in given.items():
            if value is not None:
                raise ValueError(f"--sumo-{key} {value}: only used with --target sumo")
    return {k: v for k, v in given.items() if v is not None}


def sumo_target(args: argparse.Namespace) -> TargetModel:
    """The SUMO target of the ``--sumo-*`` options; a missing extra or a bad option is a
    ValueError naming it."""
    from uavtrack.sim import targets

    try:
        targets.require_sumo("--target sumo")
    except ImportError as e:
        raise ValueError(str(e)) from None
    opts = sumo_options(args)
    cache = opts.pop("cache", None)
    try:
        return targets.SumoTarget(cache=cache, **opts)  # type: ignore[arg-type]
    except ValueError as e:
        key = next((k for k in opts if str(e).startswith(k)), "network")
        raise ValueError(f"--sumo-{key}: {e}") from None


def add_sim_arguments(parser: argparse.ArgumentParser, *, evaluate: bool) -> None:
    """The options ``simulate`` and ``evaluate`` share."""
    parser.add_argument(
        "--target",
        choices=TARGET_CHOICES,
        default="stochastic",
        help="target model (default: stochastic, Section 3.3 with Table 4; road: our fast "
        "generated road traffic; sumo: road traffic from the SUMO traffic simulator, "
        "the uavtrack[sumo] extra)",
    )
    add_sumo_arguments(parser)
    parser.add_argument(
        "--track",
        metavar="CSV",
        default=None,
        help="the recorded track of --target replay (header t,x,y: s, m, m)",
    )
    parser.add_argument(
        "--target-policy",
        metavar="FILE",
        default=None,
        help="the game policy γ* whose κ* the evasive target plays (default: "
        "the first game policy given with --policy)",
    )
    parser.add_argument(
        "--minutes",
        metavar="M",
        type=float_in(0, "> 0", strict=True),
        default=15.0,
        help="length of the metrics window (default: 15)",
    )
    parser.add_argument(
        "--warmup",
        metavar="S",
        type=float_in(0, ">= 0"),
        default=60.0,
        help="seconds flown before the window (default: 60)",
    )
    add_seed_argument(parser, 1, "random seed (default: 1)")
    if evaluate:
        parser.add_argument(
            "--runs",
            metavar="N",
            type=int_in(1, None, ">= 1"),
            default=20,
            help="runs per controller and wind speed (default: 20)",
        )
        parser.add_argument(
            "--wind",
            metavar="LIST",
            type=float_list,
            default=[0.0],
            help="steady wind speeds, m/s, comma-separated (default: 0)",
        )
    else:
        parser.add_argument(
            "--run",
            metavar="R",
            type=int_in(0, 2**31, ">= 0"),
            default=0,
            help="run index within the seed (default: 0)",
        )
        parser.add_argument(
            "--wind",
            metavar="SPEED",
            type=float_in(0, ">= 0"),
            default=0.0,
            help="steady wind speed, m/s (default: 0)",
        )
    parser.add_argument(
        "--wind-direction",
        metavar="DEG",
        type=float_in(None, "(deg)"),
        default=0.0,
        help="direction the wind blows to, deg counter-clockwise "
        "from +x (default: 0, east as in Tables 8-9)",
    )
    parser.add_argument(
        "--wind-error",
        metavar="E1,E2",
        type=float_list,
        default=[0.0, 0.0],
        help="bias of the controller's wind estimate, m/s (default: 0,0)",
    )
    parser.add_argument(
        "--wind-error-std",
        metavar="SD",
        type=float_in(0, ">= 0"),
        default=0.0,
        help="per-run random error of the wind estimate per axis, m/s (default: 0)",
    )
    parser.add_argument(
        "--gusts",
        metavar="SD",
        type=float_in(0, ">= 0"),
        default=0.0,
        help="gust standard deviation per axis, m/s (default: 0)",
    )
    parser.add_argument(
        "--obs-noise",
        metavar="SD",
        type=float_in(0, ">= 0"),
        default=0.0,
        help="noise on the target position the controller sees, m (default: 0)",
    )
    parser.add_argument(
        "--velocity",
        choices=["truth", "track"],
        default="truth",
        help="target heading/speed the controller uses: true, or estimated "
        "from the observed track (default: truth)",
    )
    parser.add_argument(
        "--sensor",
        metavar="SPEC",
        default=None,
        help="what the controllers see of the target: 'truth' (perfect knowledge), "
        "'camera' (the documented camera and tracker; also camera-noisy, "
        "camera-short) or a TOML file with a [sensor] table (default: the "
        "policy config's [sensor], which is the truth unless it says otherwise)",
    )
    parser.add_argument(
        "--truth-model",
        choices=TRUTH_CHOICES,
        default="default",
        help="simulated aircraft: the richer kinematic truth model, the "
        "planning model (first-order roll, no disturbances), or jsbsim "
        "(the JSBSim flight-dynamics engine flying --aircraft with our "
        "autopilot; the world's airspeed and altitude come from the "
        "policy's config)",
    )
    parser.add_argument(
        "--aircraft",
        metavar="NAME",
        default=None,
        help="the --truth-model jsbsim aircraft: one shipped with uavtrack "
        f"(default {DEFAULT_AIRCRAFT}, the Zagi flying wing) or jsbsim, or an "
        "aircraft folder DIR holding DIR/<DIR's name>.xml, or its XML file (a SITL model)",
    )
    parser.add_argument(
        "--turbulence",
        metavar="W20",
        type=float_in(0, ">= 0 (m/s)"),
        default=None,
        help="--truth-model jsbsim: intensity of JSBSim's Dryden turbulence, "
        "the wind speed at 20 ft of MIL-F-8785C, m/s (default 5; 0: none)",
    )
    parser.add_argument(
        "--standoff",
        metavar="R",
        default=None,
        help="LGVF standoff radius, m"
        + (", or 'auto' to sweep it first" if evaluate else "")
        + " (default: the documented sweep's choice)",
    )
    parser.add_argument(
        "--bank",
        metavar="DEG",
        type=float_in(None, "(deg)"),
        default=-15.0,
        help="roll command of the constant-bank orbit (default: -15)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress display")


def load_target(args: argparse.Namespace, policies: list[Policy]) -> TargetModel:
    """The target model of ``--target`` (with ``--track`` or ``--target-policy``; the evasive
    target's κ* comes from a solved ``.npz`` game policy, never from a binary)."""
    from uavtrack.policy import load_policy
    from uavtrack.sim import targets

    if args.track is not None and args.target != "replay":
        raise ValueError(f"--track {args.track}: only used with --target replay")
    if args.target_policy is not None and args.target != "evasive":
        raise ValueError(f"--target-policy {args.target_policy}: only used with --target evasive")
    sumo_options(args)
    if args.target == "sumo":
        return sumo_target(args)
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
        found = next((p for p in policies if p.is_game), None)
        if found is None:
            raise ValueError(
                "--target evasive: needs a game policy (--target-policy FILE, or a "
                "game policy among --policy; a .bin holds no target strategy κ*)"
            )
        game = found
    return targets.EvasiveTarget(game)


def scenario(args: argparse.Namespace, wind: tuple[float, float]) -> Scenario:
    """The scenario of the options (``--warmup`` plus ``--minutes``), with the steady ``wind``
    (m/s)."""
    from uavtrack import sim

    if len(args.wind_error) != 2:
        raise ValueError(f"--wind-error {args.wind_error}: expected two numbers E1,E2 (m/s)")
    truth = truth_model(args)
    sensor = None if args.sensor is None else load_sensor_arg(args.sensor)
    if sensor is not None and sensor.camera and (args.obs_noise or args.velocity != "truth"):
        raise ValueError(
            f"--sensor {args.sensor}: a camera sensor is the observation; --obs-noise and "
            "--velocity track are for --sensor truth"
        )
    return sim.Scenario.flight(
        args.minutes,
        warmup=args.warmup,
        wind=wind,
        wind_error=tuple(args.wind_error),
        wind_error_std=args.wind_error_std,
        observation=sim.Observation(noise_std=args.obs_noise, velocity=args.velocity),
        truth=truth,
        **({} if sensor is None else {"sensor": sensor}),
    )


def load_sensor_arg(spec: str) -> SensorConfig:
    """``--sensor``: ``truth``, a sensor preset or a TOML file with a ``[sensor]`` table; a
    Stone Soup tracker is refused here, before anything flies, when Stone Soup is missing."""
    from uavtrack.config import load_sensor
    from uavtrack.exceptions import ConfigError

    try:
        sensor = load_sensor(spec)
    except ConfigError as e:
        raise ValueError(f"--sensor: {e}") from None
    if sensor.camera and sensor.tracker == "stonesoup":
        from uavtrack.sim._stonesoup import require_stonesoup

        try:
            require_stonesoup(f"--sensor {spec} (tracker = 'stonesoup')")
        except ImportError as e:
            raise ValueError(str(e)) from None
    return sensor


def truth_model(args: argparse.Namespace) -> TruthModel | JSBSimTruth:
    """The aircraft of ``--truth-model`` (with ``--gusts``, ``--aircraft``, ``--turbulence``)."""
    from uavtrack import sim

    jsb = args.truth_model == "jsbsim"
    for opt, value in (("--aircraft", args.aircraft), ("--turbulence", args.turbulence)):
        if value is not None and not jsb:
            raise ValueError(f"{opt} {value}: only used with --truth-model jsbsim")
    if args.gusts and args.truth_model != "default":
        raise ValueError(
            f"--gusts: the {args.truth_model} truth model has no gusts"
            + (" (JSBSim's turbulence is set with --turbulence)" if jsb else "")
        )
    if jsb:
        try:
            return sim.JSBSimTruth(
                **({} if args.aircraft is None else {"aircraft": args.aircraft}),
                **({} if args.turbulence is None else {"turbulence_w20": args.turbulence}),
            )
        except ValueError as e:
            raise ValueError(f"--aircraft: {e}") from None
    if args.truth_model == "planning":
        return sim.TruthModel.planning()
    return sim.TruthModel(gust_std=args.gusts)


def standoff(text: str | None) -> float | None:
    """``--standoff``: a radius (m), or None for 'auto' or the default."""
    if text is None or text == "auto":
        return None
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0 and value != float("inf")):
        raise ValueError(f"--standoff {text!r}: expected a radius > 0 (m) or 'auto'")
    return value


def baseline(name: str, args: argparse.Namespace, radius: float | None) -> Controller:
    """The baseline controller ``name`` (``lgvf`` with ``radius``, or ``orbit``)."""
    from uavtrack import sim

    if name == "lgvf":
        return sim.LGVF(sim.DEFAULT_STANDOFF if radius is None else radius)
    return sim.ConstantBank(args.bank)
