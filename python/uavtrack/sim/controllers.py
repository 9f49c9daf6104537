"""Controllers: roll-command laws the closed loop applies every ``period`` seconds.

- :class:`PolicyController`: a solved policy μ* or γ* flown in receding horizon (Section 4.1),
  deciding every T seconds or every ``replan`` seconds.
- :class:`BinaryPolicyController`: the same, with the decisions read from the policy's compact
  binary (embedded_export/FORMAT.md) through the no_std reader, as the aircraft would.
- The baselines the optimal policies are compared with, what a user would otherwise fly:

  - :class:`LGVF`: Lyapunov guidance vector field standoff tracking (Frew, Lawrence & Morris,
    JGCD 2008; PAPER_NOTES.md), counter-clockwise so the target stays on the UAV's left as
    this gimbal needs. With the UAV's position relative to the target (x_r, y_r), range r and
    standoff radius r_d, the field is
    f = −1/(r(r² + r_d²))·[(r² − r_d²)x_r + 2 r r_d y_r, (r² − r_d²)y_r − 2 r r_d x_r];
    the desired air velocity is α·f/|f| + v_t − ŵ with α chosen so that its norm is the
    airspeed s (the target velocity v_t added, the airspeed held, the wind estimate ŵ
    removed). Its direction θ_d gives the heading-rate command ω = k·wrap(θ_d − ψ) + θ̇_d (θ̇_d
    by a finite difference along the current relative motion) and the roll command
    φ = −atan(s·ω/α_g), limited to ±``max_roll_deg`` and, from one decision to the next, to
    ``max_roll_rate_deg``. It runs every ``period`` = 0.2 s with continuous roll commands, as
    an autopilot would.
  - :class:`ConstantBank`: a constant-bank orbit, r = ``bank_deg`` always (open loop).

The standoff sweep that chose :data:`DEFAULT_STANDOFF` is :func:`uavtrack.sim.baselines.
standoff_sweep`.
"""

from __future__ import annotations

import dataclasses
import math
import os
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uavtrack import _core, model
from uavtrack._utils.angles import wrap_angle
from uavtrack._utils.fields import check_arg, choice, number
from uavtrack._utils.sampling import pick_from_cdf
from uavtrack.config import Config
from uavtrack.exceptions import PolicyFormatError
from uavtrack.policy import Policy, PolicyLibrary
from uavtrack.policy.binary import open_binary, open_library_binary, slice_axis
from uavtrack.sim._checks import SECONDS

__all__ = [
    "DEFAULT_STANDOFF",
    "LGVF",
    "ROLL_STATES",
    "BinaryLibraryController",
    "BinaryPolicyController",
    "ConstantBank",
    "Controller",
    "ControllerInput",
    "LibraryController",
    "PolicyController",
    "apparent_rows",
    "as_controller",
    "wind_zeta",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ControllerInput:
    """What a controller gets at a decision: time ``t`` (s); ``uav`` (N, 4) = (x, y, ψ_a, φ),
    its own state (air heading, actual roll); ``last_command`` (N,) rad; ``target`` (N, 4) =
    (x, y, ψ_g, v) as observed; ``wind`` (N, 2) its wind estimate (m/s, blowing to); the
    nominal ``airspeed`` and ``gravity``."""

    t: float
    uav: Array
    last_command: Array
    target: Array
    wind: Array
    airspeed: float
    gravity: float


class Controller(ABC):
    """A roll-command law applied every ``period`` seconds (a whole multiple of the sampling
    interval, and not below the truth model's dead time). :meth:`reset` hands it one generator
    per run before the first decision."""

    name: str = "controller"
    period: float = 2.0
    config: Config | None = None
    period_name: str = "controller period"
    """How errors about :attr:`period` name it (a policy with ``replan``: its replan period)."""

    def reset(self, rngs: Sequence[np.random.Generator]) -> None:  # noqa: B027
        """Called once per batch with the runs' controller streams."""

    @abstractmethod
    def __call__(self, inp: ControllerInput) -> Array:
        """Roll commands (N,), rad."""

    def describe(self) -> str:
        """A one-line description."""
        return self.name


def apparent_rows(target: Array, wind: Array) -> Array:
    """Eqs (28)–(29) row by row: target states (N, 4) with heading and speed replaced by the
    apparent ones in the winds (N, 2)."""
    t = target.copy()
    vx = t[:, 3] * np.cos(t[:, 2]) - wind[:, 0]
    vy = t[:, 3] * np.sin(t[:, 2]) - wind[:, 1]
    t[:, 2] = np.arctan2(vy, vx)
    t[:, 3] = np.hypot(vx, vy)
    return t


ROLL_STATES: tuple[str, ...] = ("measured", "command")
"""Accepted values of :attr:`PolicyController.roll_state`."""

_ROLL_STATE = choice(ROLL_STATES)
_REPLAN = number(gt=0, unit="s", optional=True)
_REPLAN_DOC = """``replan`` (s; default None: the policy's hold T) is how often the controller
    decides: every ``replan`` seconds it applies the stage-0 policy μ*_0 (or a draw from
    γ*_0) at the current state. The policy still plans with T-second holds (its value function
    assumes each command is held T seconds): re-planning more often than T (``replan`` < T) is
    receding horizon with a shorter execution interval, each command held only ``replan``
    seconds before the next decision; ``replan`` > T executes each command longer than the
    policy planned for. It must be a whole multiple of the simulator's sampling interval
    ``Scenario.log_dt`` (0.1 s) and not below the truth model's command dead time
    (``TruthModel.dead_time``, 0.1 s); :func:`uavtrack.sim.simulate_batch` refuses others."""


def wind_zeta(uav: Array, target: Array, wind: Array) -> Array:
    """ζ (N, 6) of a policy planned in wind (issue 27): eqs (9)–(10) on the ground-frame
    states, and ζ6 = atan2(ŵ2, ŵ1) − ψ_g wrapped to [0, 2π), the direction the wind estimate
    (N, 2) m/s blows to relative to the target's heading (rad)."""
    zeta6 = np.mod(np.arctan2(wind[:, 1], wind[:, 0]) - target[:, 2], 2.0 * math.pi)
    return np.column_stack([model.relative_state(uav, target), zeta6])


class _Planned(Controller):
    """A stage-0 policy flown in receding horizon: ζ from eqs (9)–(10) after eqs (28)–(29)
    with the wind estimate (a windless policy), or with the estimate's direction as ζ6 (a
    policy planned in wind), then :meth:`_decide`."""

    game: bool = False
    hold: float = 2.0
    replan: float | None = None
    labelled: bool = False  # named by the caller (``name=``): the name is shown as given

    def _setup(
        self,
        config: Config,
        game: bool,
        roll_state: str,
        replan: float | None,
        name: str | None,
        default_name: str,
    ) -> None:
        self.roll_state = check_arg("roll_state", roll_state, _ROLL_STATE)
        self.config, self.game = config, game
        self.hold = config.solver.period
        self.replan = check_arg("replan", replan, _REPLAN)
        self.period = self.hold if self.replan is None else self.replan
        if self.replan is not None:
            self.period_name = f"replan period of {default_name}"
        self.labelled = name is not None
        if name is None and self.period != self.hold:
            name = f"{default_name} (replan {self.period:g} s)"
        self.name = name or default_name
        self.rngs: list[np.random.Generator] = []

    def _replan_text(self) -> str:
        return (
            ""
            if self.period == self.hold
            else f", T = {self.hold:g} s, replan every {self.period:g} s"
        )

    def reset(self, rngs: Sequence[np.random.Generator]) -> None:
        self.rngs = list(rngs)

    def _decide(self, zeta: Array) -> Array:
        """μ*: the roll commands (N,); γ*: the distributions over C (N, |C|)."""
        raise NotImplementedError

    def __call__(self, inp: ControllerInput) -> Array:
        uav = inp.uav.copy()
        if self.roll_state == "command":
            uav[:, 3] = inp.last_command
        assert self.config is not None
        if self.config.has_wind:
            zeta = wind_zeta(uav, inp.target, inp.wind)
        else:
            zeta = model.relative_state(uav, apparent_rows(inp.target, inp.wind))
        if not self.game:
            return np.asarray(self._decide(zeta), dtype=np.float64)
        dist = np.asarray(self._decide(zeta))
        u = np.array([self.rngs[r].random() for r in range(dist.shape[0])])
        assert self.config is not None
        return self.config.uav.roll_commands[pick_from_cdf(dist, u)]


class PolicyController(_Planned):
    __doc__ = f"""A solved policy flown in receding horizon (Section 4.1): r_k = μ*_0(q(ζ)), or
    r_k ~ γ*_0(q(ζ)) drawn with the run's controller stream, every T seconds (or every
    ``replan`` seconds), with ζ from eqs (9)–(10) after eqs (28)–(29) with the wind estimate;
    a policy planned in wind (``[wind] speed`` > 0) takes the ground-frame ζ and the
    estimate's direction as ζ6 instead (:func:`wind_zeta`).
    ``roll_state``: ζ4 is the measured roll (``"measured"``, the paper's φ) or the last command
    (``"command"``).

    {_REPLAN_DOC}

    The controller's ``name`` is μ* or γ*, with ``(replan S s)`` added when S ≠ T."""

    def __init__(
        self,
        policy: Policy,
        *,
        roll_state: str = "measured",
        replan: float | None = None,
        name: str | None = None,
    ) -> None:
        if not isinstance(policy, Policy):
            raise ValueError(f"policy: {type(policy).__name__}; expected a uavtrack Policy")
        self.policy = policy
        self._setup(
            policy.config,
            policy.is_game,
            roll_state,
            replan,
            name,
            "γ*" if policy.is_game else "μ*",
        )

    def describe(self) -> str:
        c = self.policy.config
        return (
            f"{self.name} ({c.name}, {c.n_states:,} states, K = {c.solver.horizon}"
            f"{self._replan_text()})"
        )

    def _decide(self, zeta: Array) -> Array:
        return np.asarray(self.policy.query(zeta))


class LibraryController(_Planned):
    __doc__ = f"""A wind library (issue 27, :class:`uavtrack.policy.PolicyLibrary`) flown in
    receding horizon: at each decision every run flies the member planned for the speed
    nearest its wind estimate's (:meth:`PolicyLibrary.select`), with the estimate's direction
    as ζ6 (the W = 0 member, windless, applies eqs 28–29 to the estimate). ``roll_state`` and
    ``replan`` as for :class:`PolicyController`.

    {_REPLAN_DOC}"""

    def __init__(
        self,
        library: PolicyLibrary,
        *,
        roll_state: str = "measured",
        replan: float | None = None,
        name: str | None = None,
    ) -> None:
        if not isinstance(library, PolicyLibrary):
            raise ValueError(f"library: {type(library).__name__}; expected a PolicyLibrary")
        self.library = library
        self._setup(library.config, False, roll_state, replan, name, "μ* (wind library)")

    def describe(self) -> str:
        c = self.library.config
        speeds = ", ".join(f"{w:g}" for w in self.library.speeds)
        return f"{self.name} ({c.name}, W = {speeds} m/s{self._replan_text()})"

    def __call__(self, inp: ControllerInput) -> Array:
        uav = inp.uav.copy()
        if self.roll_state == "command":
            uav[:, 3] = inp.last_command
        pick = self.library.select(np.hypot(inp.wind[:, 0], inp.wind[:, 1]))
        out = np.empty(uav.shape[0])
        for k in np.unique(pick):
            rows = np.flatnonzero(pick == k)
            member = self.library.members[k]
            if member.config.has_wind:
                zeta = wind_zeta(uav[rows], inp.target[rows], inp.wind[rows])
            else:
                zeta = model.relative_state(
                    uav[rows], apparent_rows(inp.target[rows], inp.wind[rows])
                )
            out[rows] = member.query(zeta)
        return out


_GRID_CHECKS = 256
"""Grid states at which :class:`BinaryPolicyController` checks the binary's quantizer against
the config's axes."""


class BinaryPolicyController(_Planned):
    __doc__ = f"""A policy flown from its compact binary (embedded_export/FORMAT.md, ``uavtrack
    export --format bin``): every decision quantizes ζ with the no_std reader
    (:meth:`uavtrack._core.PolicyBinary.lookup`, in f32 as the aircraft does) and decodes the
    stage-0 action, so a run shows what the exported file flies.

    ``binary``: a file path, the file's bytes, or an open :class:`uavtrack._core.PolicyBinary`;
    ``config``: the config the policy was solved with, which the binary does not carry: the
    hold T, the world (airspeed, gravity, altitude, cost, camera) and the model (a ``game``
    config draws from the mixed strategies). The binary's number of states, its roll set C and
    (at {_GRID_CHECKS} grid states) its quantizer must match the config's grid, else a
    ValueError says what differs. ``roll_state`` and ``replan`` as for
    :class:`PolicyController`.

    {_REPLAN_DOC}

    Compared with :class:`PolicyController` on the policy the binary was exported from, with
    the same seed: μ* gives the same commands, hence the same trajectory, except where ζ lies
    within the f32 rounding of the reader (about 1e-7 relative) of a cell boundary; γ*'s
    mixed distributions are stored in units of 2^-15, so a draw differs only where the run's
    uniform falls within |C|·2^-15 of a boundary of the CDF (same commands otherwise, with the
    same uniforms from the same streams)."""

    def __init__(
        self,
        binary: str | os.PathLike[str] | bytes | _core.PolicyBinary,
        config: Config,
        *,
        roll_state: str = "measured",
        replan: float | None = None,
        name: str | None = None,
    ) -> None:
        if not isinstance(config, Config):
            raise ValueError(
                f"config: {type(config).__name__}; expected a uavtrack Config (the "
                "config the policy was solved with)"
            )
        self.binary, self.source = _open_arg(binary, _core.PolicyBinary, open_binary)
        game = config.model == "game"
        _check_binary(self.binary, config, game, self.source)
        self.slot = self.binary.stages.index(0)
        self._setup(config, game, roll_state, replan, name, "γ*" if game else "μ*")

    def describe(self) -> str:
        c = self.config
        assert c is not None
        return (
            f"{self.name} from the binary {self.source} ({c.name}, "
            f"{c.n_states:,} states{self._replan_text()})"
        )

    def _decide(self, zeta: Array) -> Array:
        actions, probs = self.binary.lookup(np.ascontiguousarray(zeta, dtype=np.float64), self.slot)
        if self.game:
            return np.asarray(probs, dtype=np.float64)
        assert self.config is not None
        return self.config.uav.roll_commands[np.asarray(actions, dtype=np.intp)]


def _open_arg(binary: Any, kind: Any, opener: Any) -> tuple[Any, str]:
    """A binary controller's ``binary`` argument opened as ``kind`` (``_core.PolicyBinary`` or
    ``_core.LibraryBinary``), and how to name it: an open one, bytes, or a path (``opener``)."""
    if isinstance(binary, kind):
        return binary, "binary"
    if isinstance(binary, bytes | bytearray | memoryview):
        return kind(bytes(binary)), "bytes"
    if isinstance(binary, str | os.PathLike):
        return opener(binary), Path(binary).name
    raise ValueError(
        f"binary: {type(binary).__name__}; expected a file path, bytes or a "
        f"uavtrack._core.{kind.__name__}"
    )


class BinaryLibraryController(_Planned):
    __doc__ = f"""A wind library flown from its binary (embedded_export/FORMAT.md, "Wind
    libraries"; ``uavtrack export LIBRARY.npz --format bin``): at each decision the no_std
    reader picks, per run, the member nearest the wind estimate's speed and the slice of the
    estimate's direction (ζ6), and decodes the stage-0 command there, in f32 as the aircraft
    does. As :class:`LibraryController`, the W = 0 member (windless) takes eqs 28–29's apparent
    state; a member planned in wind the ground-frame state.

    ``binary``: a file path, the bytes, or an open :class:`uavtrack._core.LibraryBinary`;
    ``config``: the library's config (``[wind] speeds``) or, for a library of one member, that
    member's (``[wind] speed``). The binary's speeds, ζ6 axes, and every slice's states, roll
    set and quantizer must match the config's members, else a ValueError says what differs.
    ``roll_state`` and ``replan`` as for :class:`PolicyController`.

    {_REPLAN_DOC}"""

    def __init__(
        self,
        binary: str | os.PathLike[str] | bytes | _core.LibraryBinary,
        config: Config,
        *,
        roll_state: str = "measured",
        replan: float | None = None,
        name: str | None = None,
    ) -> None:
        if not isinstance(config, Config):
            raise ValueError(
                f"config: {type(config).__name__}; expected a uavtrack Config (the "
                "library's config)"
            )
        self.binary, self.source = _open_arg(binary, _core.LibraryBinary, open_library_binary)
        speeds = config.wind.speeds if config.wind.is_library else (config.wind.speed,)
        what = f"wind library {self.source}"
        got = [float(w) for w in self.binary.speeds]
        if got != [float(np.float32(w)) for w in speeds]:
            raise ValueError(
                f"{what}: members at {got} m/s; the config {config.name} has "
                f"{list(speeds)} m/s. Give the config the library was solved with"
            )
        self.members = [
            config.with_wind_speed(w) if config.wind.is_library else config for w in speeds
        ]
        try:
            self.binary.validate()
        except PolicyFormatError as e:
            raise PolicyFormatError(f"{what}: {e}", e.kind) from None
        for k, member in enumerate(self.members):
            want = slice_axis(member)
            if tuple(self.binary.directions[k]) != want:
                raise ValueError(
                    f"{what}: member {k} has the ζ6 axis {self.binary.directions[k]}; the "
                    f"config's is {want}"
                )
            sub = dataclasses.replace(member, wind=dataclasses.replace(member.wind, speed=0.0))
            for j in range(want[2]):
                _check_binary(self.binary.slice(k, j), sub, False, f"{what} member {k} slice {j}")
        self.library_config = config
        self._setup(self.members[0], False, roll_state, replan, name, "μ* (wind library bin)")

    def describe(self) -> str:
        speeds = ", ".join(f"{w:g}" for w in self.binary.speeds)
        c = self.library_config
        return f"{self.name} from {self.source} ({c.name}, W = {speeds} m/s{self._replan_text()})"

    def __call__(self, inp: ControllerInput) -> Array:
        uav = inp.uav.copy()
        if self.roll_state == "command":
            uav[:, 3] = inp.last_command
        speed = np.hypot(inp.wind[:, 0], inp.wind[:, 1])
        ground = wind_zeta(uav, inp.target, inp.wind)
        pick, _ = self.binary.select(speed, ground[:, 5])
        zeta = ground.copy()
        for k in np.unique(pick):
            if not self.members[int(k)].has_wind:
                rows = np.flatnonzero(pick == k)
                zeta[rows, :5] = model.relative_state(
                    uav[rows], apparent_rows(inp.target[rows], inp.wind[rows])
                )
        actions, _ = self.binary.lookup(speed, np.ascontiguousarray(zeta), 0)
        return self.members[0].uav.roll_commands[np.asarray(actions, dtype=np.intp)]


def _check_binary(b: _core.PolicyBinary, config: Config, game: bool, source: str) -> None:
    """The binary ``b`` against the grid, roll set and model of ``config``, after it validates
    (every body decoded once, as flight code does at boot: then no lookup can fail)."""
    what = f"binary {source}"
    try:
        b.validate()
    except PolicyFormatError as e:
        raise PolicyFormatError(f"{what}: {e}", e.kind) from None
    if b.n_states != config.n_states:
        shape = " × ".join(str(a.count) for a in config.axes())
        raise ValueError(
            f"{what}: {b.n_states:,} states; the config {config.name} has "
            f"{config.n_states:,} ({shape}). Give the config the policy was "
            "solved with"
        )
    mine = config.uav.roll_commands
    theirs = np.asarray(b.commands, dtype=np.float64)
    if theirs.shape != mine.shape or not np.allclose(theirs, mine, rtol=0, atol=1e-6):

        def deg(v: np.ndarray) -> str:
            return "[" + ", ".join(f"{x:g}" for x in np.round(np.degrees(v), 4)) + "]"

        raise ValueError(
            f"{what}: roll commands {deg(theirs)} deg; the config {config.name} "
            f"has C = {deg(mine)} deg"
        )
    if 0 not in b.stages:
        raise ValueError(f"{what}: stores stages {list(b.stages)}; expected stage 0")
    if b.has_mixed and not game:
        raise ValueError(
            f"{what}: has mixed strategies (a game policy γ*); the config "
            f"{config.name} is a {config.model} model"
        )
    # The quantizer: states inside cells of the config's grid (up to 0.45 of a step off their
    # centres, clear of the f32 rounding at cell boundaries) must decode as those cells do.
    axes = config.axes_si()
    counts = [a[2] for a in axes]
    rng = np.random.default_rng(0)
    idx = np.column_stack([rng.integers(0, n, _GRID_CHECKS) for n in counts])
    off = rng.uniform(-0.45, 0.45, idx.shape)
    zeta = np.column_stack([a[0] + (idx[:, d] + off[:, d]) * a[1] for d, a in enumerate(axes)])
    flat = idx[:, 4].copy()
    for d in (3, 2, 1, 0):
        flat = flat * counts[d] + idx[:, d]
    slot = b.stages.index(0)
    got = b.lookup(np.ascontiguousarray(zeta), slot)
    want = b.lookup_flat(flat.astype(np.uint32), slot)
    if not (np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])):
        raise ValueError(
            f"{what}: its grid axes differ from those of the config "
            f"{config.name} (states in cells of the config's grid decode as other "
            "cells of the binary). Give the config the policy was solved with"
        )


def as_controller(obj: Controller | Policy | PolicyLibrary) -> Controller:
    """A :class:`Controller` for a controller, a policy (wrapped in :class:`PolicyController`)
    or a wind library (:class:`LibraryController`)."""
    if isinstance(obj, Controller):
        return obj
    if isinstance(obj, Policy):
        return PolicyController(obj)
    if isinstance(obj, PolicyLibrary):
        return LibraryController(obj)
    raise ValueError(f"controller: {type(obj).__name__}; expected a Controller or a Policy")


# ------------------------------------------------------------------------------------------------
# Baselines

DEFAULT_STANDOFF = 100.0
"""LGVF standoff radius r_d (m) chosen by the sweep of docs/evaluation.md (stochastic target,
no wind): the radius of :data:`uavtrack.sim.baselines.DEFAULT_RADII` with the lowest mean cost
g."""

_STANDOFF = number(gt=0, unit="m")
_GAIN = number(gt=0, unit="1/s")
_MAX_ROLL = number(gt=0, lt=90, unit="deg")
_MAX_ROLL_RATE = number(gt=0, unit="deg/s")
_BANK = number(gt=-90, lt=90, unit="deg")


class LGVF(Controller):
    """Lyapunov guidance vector field standoff tracking (see the module notes)."""

    def __init__(
        self,
        standoff: float = DEFAULT_STANDOFF,
        *,
        period: float = 0.2,
        gain: float = 0.5,
        max_roll_deg: float = 30.0,
        max_roll_rate_deg: float = 25.0,
        config: Config | None = None,
    ) -> None:
        self.standoff = check_arg("standoff", standoff, _STANDOFF)
        self.period = check_arg("period", period, SECONDS)
        self.gain = check_arg("gain", gain, _GAIN)
        max_roll_deg = check_arg("max_roll_deg", max_roll_deg, _MAX_ROLL)
        max_roll_rate_deg = check_arg("max_roll_rate_deg", max_roll_rate_deg, _MAX_ROLL_RATE)
        self.max_roll = math.radians(max_roll_deg)
        self.max_step = math.radians(max_roll_rate_deg) * self.period
        self.config = config
        self.name = f"LGVF {self.standoff:g} m"

    def describe(self) -> str:
        return (
            f"LGVF standoff tracking (r_d {self.standoff:g} m, k {self.gain:g} 1/s, every "
            f"{self.period:g} s, ±{math.degrees(self.max_roll):g} deg)"
        )

    def heading(self, rel: np.ndarray, c: np.ndarray, s: float) -> np.ndarray:
        """Desired air heading θ_d (rad) at relative positions ``rel`` (N, 2) with the target
        velocity minus the wind estimate ``c`` (N, 2) and airspeed ``s``."""
        xr, yr = rel[:, 0], rel[:, 1]
        r = np.maximum(np.hypot(xr, yr), 1e-6)
        rd = self.standoff
        k = -1.0 / (r * (r * r + rd * rd))
        fx = k * ((r * r - rd * rd) * xr + 2 * r * rd * yr)
        fy = k * ((r * r - rd * rd) * yr - 2 * r * rd * xr)
        norm = np.maximum(np.hypot(fx, fy), 1e-12)
        ux, uy = fx / norm, fy / norm
        b = ux * c[:, 0] + uy * c[:, 1]
        disc = b * b - (c[:, 0] ** 2 + c[:, 1] ** 2) + s * s
        alpha = -b + np.sqrt(np.maximum(disc, 0.0))
        return np.arctan2(alpha * uy + c[:, 1], alpha * ux + c[:, 0])

    def __call__(self, inp: ControllerInput) -> np.ndarray:
        s, g = inp.airspeed, inp.gravity
        uav, tgt, w = inp.uav, inp.target, inp.wind
        vt = np.column_stack([tgt[:, 3] * np.cos(tgt[:, 2]), tgt[:, 3] * np.sin(tgt[:, 2])])
        c = vt - w
        rel = uav[:, :2] - tgt[:, :2]
        theta_d = self.heading(rel, c, s)
        ground = np.column_stack([s * np.cos(uav[:, 2]), s * np.sin(uav[:, 2])]) + w
        h = 0.1
        ahead = self.heading(rel + h * (ground - vt), c, s)
        rate_d = wrap_angle(ahead - theta_d) / h
        omega = self.gain * wrap_angle(theta_d - uav[:, 2]) + rate_d
        phi = -np.arctan(s * omega / g)
        phi = np.clip(phi, -self.max_roll, self.max_roll)
        last = inp.last_command
        return np.clip(phi, last - self.max_step, last + self.max_step)


class ConstantBank(Controller):
    """A constant-bank orbit: the roll command ``bank_deg`` (negative: a left, counter-clockwise
    turn) at every decision, whatever the target does."""

    def __init__(self, bank_deg: float = -15.0, *, period: float = 2.0) -> None:
        bank_deg = check_arg("bank_deg", bank_deg, _BANK)
        self.period = check_arg("period", period, SECONDS)
        self.bank = math.radians(bank_deg)
        self.name = f"orbit {bank_deg:+g}°"

    def describe(self) -> str:
        return f"constant-bank orbit (roll command {math.degrees(self.bank):+g} deg)"

    def __call__(self, inp: ControllerInput) -> np.ndarray:
        return np.full(inp.uav.shape[0], self.bank)
