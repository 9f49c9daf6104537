"""A JSBSim truth model: the policies flown by a 6-DOF flight-dynamics engine (issue 13).

:class:`JSBSimTruth` describes it: an aircraft of the ``jsbsim`` package (or a user's aircraft
folder) flown by our own autopilot (:class:`Autopilot`), which the policy commands with its roll
command as on a real airframe. :class:`JSBSimAircraft` flies N such aircraft for the closed loop
(:mod:`uavtrack.sim.run`) with the truth-model interface of :mod:`uavtrack.sim.aircraft`, as
the kinematic truth model does; :func:`fly_commands`
flies one alone through held roll commands (used by the roll-response identification,
:mod:`uavtrack.identify_roll`).

Frames (PAPER_NOTES.md, "Frames and signs"). Our plane (x, y) is east, north; headings ψ are
counter-clockwise from +x (east). JSBSim works in NED with the true heading ψ_J clockwise from
north, so ψ = π/2 − ψ_J. Roll signs agree: JSBSim's φ > 0 is right wing down, which turns the
aircraft clockwise (ψ_J grows, ψ falls), as eq. (1) ψ̇ = −(α_g/s)·tan φ does for φ > 0. The wind
(w1, w2) (m/s, the direction it blows to, east and north) is JSBSim's ``atmosphere/wind-east``
and ``wind-north``. The UAV state the controller sees is (x, y, ψ_a, φ) with ψ_a the heading of
the *air-relative* velocity (ground velocity minus the total wind, turbulence included), as the
kinematic model's air heading.

Line of sight with attitude: the camera sits on a pan-tilt gimbal fixed to the body. With
d = (N, E, D) from the UAV to the target (D = the height above the target) the body-frame
line of sight is R_x(φ)·R_y(θ)·R_z(ψ_J)·d (the aerospace 3-2-1 Euler angles); azimuth
ϑ = atan2(y_b, x_b), elevation φ_el = atan2(z_b, hypot(x_b, y_b)). At zero pitch and the
nominal height this is PAPER_NOTES.md's rolled body frame exactly. The gimbal's pan and tilt
follow (ϑ, φ_el) within their limits (:class:`uavtrack.sim.gimbal.Gimbal`), i.e. they
compensate the body roll and pitch only as far as the limits allow: a steep bank or a pitch-up
can push the target out of the field of regard.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import model
from uavtrack._utils.choices import DEFAULT_AIRCRAFT
from uavtrack._utils.fields import check_fields, integer, number, string
from uavtrack.config import Config

__all__ = [
    "DEFAULT_AIRCRAFT",
    "FDM_RATE_HZ",
    "FT",
    "Autopilot",
    "JSBSimAircraft",
    "JSBSimTruth",
    "attitude_cost",
    "attitude_line_of_sight",
    "fly_commands",
    "shipped_aircraft",
]

Array = NDArray[np.float64]

FT = 0.3048
"""Metres per foot (JSBSim's properties are in feet)."""

FDM_RATE_HZ = 120
"""JSBSim's integration rate, Hz (its default, 1/120 s steps)."""

# DEFAULT_AIRCRAFT (the J3Cub; uavtrack._utils.choices says why) is defined below every
# layer, so that the CLI's --help shows it without loading the simulator.


@cache
def _jsbsim() -> Any:
    import jsbsim

    jsbsim.FGJSBBase().debug_lvl = 0  # no banner
    return jsbsim


def shipped_aircraft() -> tuple[str, ...]:
    """The aircraft the jsbsim package ships (folders ``aircraft/NAME`` with ``NAME.xml``)."""
    root = Path(_jsbsim().get_default_root_dir()) / "aircraft"
    return tuple(sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()))


def resolve_aircraft(name: str) -> tuple[str | None, str, str]:
    """(root folder or None for the package's, aircraft folder, model name) of ``name``: an
    aircraft the jsbsim package ships, or a folder DIR holding DIR/<basename>.xml. A
    ValueError names the value and what is accepted."""
    if not isinstance(name, str) or not name.strip():
        raise ValueError(
            f"aircraft = {name!r}: expected the name of an aircraft shipped with "
            "jsbsim or an aircraft folder"
        )
    shipped = shipped_aircraft()
    if name in shipped:
        return None, "aircraft", name
    p = Path(name).expanduser()
    if p.is_dir():
        p = p.resolve()
        if (p / f"{p.name}.xml").is_file():
            return str(p.parent), str(p.parent), p.name
        raise ValueError(
            f"aircraft = {name!r}: the folder has no {p.name}.xml; expected an "
            "aircraft folder DIR holding DIR/<DIR's name>.xml, or one of the "
            f"aircraft shipped with jsbsim: {', '.join(shipped)}"
        )
    raise ValueError(
        f"aircraft = {name!r}: unknown aircraft; expected one shipped with jsbsim "
        f"({', '.join(shipped)}) or an aircraft folder DIR holding "
        "DIR/<DIR's name>.xml"
    )


@contextmanager
def _quiet() -> Iterator[None]:
    """Silences JSBSim's C++ output on stdout (its trim reports) while inside."""
    try:
        fd = os.dup(1)
    except OSError:  # no stdout to silence
        yield
        return
    try:
        sys.stdout.flush()
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            try:
                yield
            finally:
                os.dup2(fd, 1)
    finally:
        os.close(fd)


@dataclass(frozen=True, kw_only=True)
class Autopilot:
    """Our autopilot's gains. Inputs are JSBSim's attitude and rates (rad, rad/s), altitude (m),
    climb rate (m/s) and true airspeed (m/s); outputs are JSBSim's normalized commands
    (``fcs/aileron-cmd-norm`` etc., −1 … 1; throttle 0 … 1) added to the trim.

    - Roll-attitude hold on the ailerons (a rate loop inside an attitude loop, plus an
      integrator for the spiral mode's steady aileron in a turn):
      p_c = clip(``k_phi``·(φ_c − φ), ±``roll_rate_limit_deg``),
      δa = ``k_p``·(p_c − p) + ``k_i``·∫(φ_c − φ)dt.
    - Coordinated turns on the rudder: sideslip feedback plus a yaw damper about the
      coordinated-turn yaw rate r_c = (g/V)·sin φ·cos θ:
      δr = −``k_beta``·β + ``k_r``·(r − r_c) (JSBSim: δr > 0 yaws left and raises β).
    - Altitude hold on the elevator (JSBSim: δe > 0 pitches down): a pitch command
      θ_c = θ_trim + clip(``k_h``·(h_c − h) − ``k_hdot``·ḣ + ``k_hi``·∫(h_c − h)dt,
      ±``pitch_limit_deg``), then δe = −``k_theta``·(θ_c − θ) + ``k_q``·(q − q_c)
      − ``k_turn``·(1/cos φ − 1), with q_c = r_c·tan φ the pitch rate of the steady
      coordinated turn (so the damper does not fight the turn) and the last term the extra
      lift of a banked turn, fed forward.
    - Airspeed hold on the throttle: δt = δt_trim + ``k_v``·(V_c − V) + ``k_vi``·∫(V_c − V)dt.

    Each integral term is limited to ±``integral_limit`` (normalized command; rad for the pitch
    loop) against wind-up. The loops run every ``every`` FDM steps (default 2: 60 Hz).
    The defaults were tuned on the J3Cub at 20–22 m/s, 170 m (steps of 15° settle within
    about 2 s, the policies' hold T, to within ±2°); another aircraft may need its own gains.
    """

    k_phi: float = field(default=5.0, metadata=number(ge=0, unit="1/s").meta)
    k_p: float = field(default=3.0, metadata=number(ge=0, unit="per rad/s").meta)
    k_i: float = field(default=4.0, metadata=number(ge=0, unit="per rad·s").meta)
    roll_rate_limit_deg: float = field(default=25.0, metadata=number(gt=0, unit="deg/s").meta)
    k_beta: float = field(default=8.0, metadata=number(ge=0, unit="per rad").meta)
    k_r: float = field(default=1.0, metadata=number(ge=0, unit="per rad/s").meta)
    k_h: float = field(default=0.04, metadata=number(ge=0, unit="rad/m").meta)
    k_hdot: float = field(default=0.08, metadata=number(ge=0, unit="rad per m/s").meta)
    k_hi: float = field(default=0.005, metadata=number(ge=0, unit="rad per m·s").meta)
    pitch_limit_deg: float = field(default=11.5, metadata=number(gt=0, unit="deg").meta)
    k_theta: float = field(default=4.0, metadata=number(ge=0, unit="per rad").meta)
    k_q: float = field(default=1.0, metadata=number(ge=0, unit="per rad/s").meta)
    k_turn: float = field(default=3.0, metadata=number(ge=0).meta)
    k_v: float = field(default=0.2, metadata=number(ge=0, unit="per m/s").meta)
    k_vi: float = field(default=0.05, metadata=number(ge=0, unit="per m").meta)
    integral_limit: float = field(default=0.5, metadata=number(gt=0).meta)
    every: int = field(default=2, metadata=integer(ge=1, unit="FDM steps").meta)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, kw_only=True)
class JSBSimTruth:
    """The JSBSim truth model (units: m/s, s).

    ``aircraft``: an aircraft shipped with jsbsim (:func:`shipped_aircraft`) or an aircraft
    folder; it starts trimmed in level flight at the config's altitude above the target's
    ground and at the config's airspeed, and the autopilot (``autopilot``) holds both while it
    follows the roll commands. Wind: the scenario's steady wind plus JSBSim's MIL-F-8785C
    (Dryden) turbulence, ``atmosphere/turb-type`` 3, of intensity ``turbulence_w20`` (the
    wind speed at 20 ft of the low-altitude model, m/s: σ_w = 0.1·W20 and, at 170 m,
    σ_u = σ_v ≈ 1.2·σ_w; 0: no turbulence). The default 5 m/s (about 10 kt, below the
    standard's "light" 15 kt) gives σ_u ≈ 0.6 m/s, the size of the kinematic model's airspeed
    fluctuation (σ_s = 0.8 m/s, Table 5). The turbulence is seeded from the run's ``truth``
    stream (``atmosphere/randomseed``), so a seed gives the same run. ``workers``: processes
    a batch of runs is spread over (None: every core this process may use; 1: none).
    """

    aircraft: str = field(default=DEFAULT_AIRCRAFT, metadata=string().meta)
    turbulence_w20: float = field(default=5.0, metadata=number(ge=0, unit="m/s").meta)
    autopilot: Autopilot = field(default_factory=Autopilot)
    workers: int | None = field(default=None, metadata=integer(ge=1, optional=True).meta)

    dead_time = 0.0
    """The loop adds no dead time of its own (the aircraft's actuators have their lags)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if not isinstance(self.autopilot, Autopilot):
            raise ValueError("autopilot: expected a uavtrack.sim.jsbsim.Autopilot")
        resolve_aircraft(self.aircraft)

    def describe(self) -> str:
        """A one-line summary."""
        turb = (
            f"Dryden turbulence W20 {self.turbulence_w20:g} m/s"
            if self.turbulence_w20
            else "no turbulence"
        )
        return f"JSBSim {self.aircraft} with our autopilot, {turb}"

    def n_workers(self, runs: int) -> int:
        """How many processes ``runs`` runs are spread over."""
        if self.workers is not None:
            return max(1, min(self.workers, runs))
        try:
            cores = len(os.sched_getaffinity(0))
        except AttributeError:  # not on Linux
            cores = os.cpu_count() or 1
        return max(1, min(cores, runs))

    # The truth-model interface (uavtrack.sim.aircraft.Truth).

    def make_aircraft(
        self,
        config: Config,
        dt: float,
        uav: Array,
        rngs: Sequence[np.random.Generator],
        wind: Array,
    ) -> JSBSimAircraft:
        """The N aircraft of a batch (:class:`JSBSimAircraft`), trimmed in the steady
        ``wind``."""
        return JSBSimAircraft(self, config, dt, uav, list(rngs), wind)

    def view(
        self, target: Array, recorded: Mapping[str, Array], config: Config
    ) -> tuple[Array, Array, Array, Array]:
        """The line of sight in the body frame of the recorded attitude and height
        (:func:`attitude_line_of_sight`) and its cost (:func:`attitude_cost`)."""
        uav, att = recorded["uav"], recorded["attitude"]
        az, el, rho = attitude_line_of_sight(
            uav[:, :2], target[:, :2], att[:, 0], att[:, 1], uav[:, 3], recorded["altitude"]
        )
        return az, el, rho, attitude_cost(az, el, rho, config)

    def trajectory_fields(self, recorded: Mapping[str, Array]) -> dict[str, Array]:
        """The body ``pitch`` and ``sideslip`` (rad) and the ``altitude`` (m above the
        target)."""
        att = recorded["attitude"]
        return {"pitch": att[:, :, 1], "sideslip": att[:, :, 2], "altitude": recorded["altitude"]}


# ------------------------------------------------------------------------------------------------
# One aircraft


class _Flight:
    """One trimmed JSBSim aircraft and the autopilot's state."""

    def __init__(
        self,
        truth: JSBSimTruth,
        config: Config,
        *,
        x: float,
        y: float,
        psi: float,
        wind: tuple[float, float],
        seed: int,
    ) -> None:
        jsb = _jsbsim()
        root, path, name = resolve_aircraft(truth.aircraft)
        fdm = jsb.FGFDMExec(root)
        fdm.set_debug_level(0)
        if root is not None:
            fdm.set_aircraft_path(path)
        with _quiet():
            ok = fdm.load_model(name)
        if not ok:
            raise ValueError(f"aircraft = {truth.aircraft!r}: JSBSim could not load {name}.xml")
        fdm.set_dt(1.0 / FDM_RATE_HZ)
        u = config.uav
        self.fdm, self.ap, self.g = fdm, truth.autopilot, u.gravity
        self.h_cmd, self.v_cmd = u.altitude, u.airspeed
        self.x0, self.y0 = x, y
        w1, w2 = wind
        fdm["ic/lat-geod-deg"] = 0.0
        fdm["ic/long-gc-deg"] = 0.0
        fdm["ic/terrain-elevation-ft"] = 0.0
        fdm["ic/h-agl-ft"] = u.altitude / FT
        # The heading, the steady wind (JSBSim's initial condition takes it as a magnitude and
        # the direction it blows to, clockwise from north; ours is (w1, w2) = east, north) and
        # the ground velocity = air velocity along the heading + wind, NED; run_ic hands the
        # wind to the atmosphere and the trim settles the airspeed (checked below).
        psi_j = math.pi / 2 - psi
        fdm["ic/psi-true-rad"] = psi_j
        fdm["ic/vw-mag-fps"] = math.hypot(w1, w2) / FT
        fdm["ic/vw-dir-deg"] = math.degrees(math.atan2(w1, w2)) % 360.0
        fdm["ic/vn-fps"] = (u.airspeed * math.cos(psi_j) + w2) / FT
        fdm["ic/ve-fps"] = (u.airspeed * math.sin(psi_j) + w1) / FT
        fdm["ic/vd-fps"] = 0.0
        fdm["fcs/mixture-cmd-norm"] = 1.0
        fdm["atmosphere/randomseed"] = seed
        with _quiet():
            fdm.run_ic()
            fdm["propulsion/set-running"] = -1
            trimmed = _trim(fdm)
        if not trimmed:
            raise ValueError(_untrimmable(truth.aircraft, config))
        got = (fdm["atmosphere/wind-east-fps"] * FT, fdm["atmosphere/wind-north-fps"] * FT)
        vt, beta = fdm["velocities/vt-fps"] * FT, fdm["aero/beta-deg"]
        if (
            abs(got[0] - w1) > 1e-6
            or abs(got[1] - w2) > 1e-6
            or abs(vt - u.airspeed) > 0.01
            or abs(beta) > 0.5
        ):
            raise RuntimeError(
                f"JSBSim: trimmed with wind {got} m/s (set {wind}), airspeed "
                f"{vt:.3f} m/s (set {u.airspeed:g}), sideslip {beta:.2f} deg"
            )
        if truth.turbulence_w20 > 0:
            fdm["atmosphere/turb-type"] = 3
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = (
                truth.turbulence_w20 / FT
            )
            fdm["atmosphere/turbulence/milspec/severity"] = 3
        self.throttle0 = fdm["fcs/throttle-cmd-norm"]
        self.theta0 = fdm["attitude/theta-rad"]
        self.i_roll = self.i_alt = self.i_speed = 0.0
        self.command = 0.0
        self.steps = 0
        self.psi_air = psi
        self._psi_wrapped = psi

    # The autopilot (Autopilot's docstring gives the laws and signs).
    def _autopilot(self, dt: float) -> None:
        f, ap = self.fdm, self.ap
        phi, p = f["attitude/phi-rad"], f["velocities/p-rad_sec"]
        q, r = f["velocities/q-rad_sec"], f["velocities/r-rad_sec"]
        theta, beta = f["attitude/theta-rad"], f["aero/beta-rad"]
        v = f["velocities/vt-fps"] * FT
        h = f["position/h-agl-ft"] * FT
        hdot = -f["velocities/v-down-fps"] * FT
        lim = ap.integral_limit
        e = self.command - phi
        self.i_roll = _clip(self.i_roll + e * dt, lim / ap.k_i if ap.k_i else 0.0)
        pmax = math.radians(ap.roll_rate_limit_deg)
        pc = _clip(ap.k_phi * e, pmax)
        ail = ap.k_p * (pc - p) + ap.k_i * self.i_roll
        rc = self.g * math.sin(phi) * math.cos(theta) / max(v, 1.0)
        rud = -ap.k_beta * beta + ap.k_r * (r - rc)
        eh = self.h_cmd - h
        self.i_alt = _clip(self.i_alt + eh * dt, lim / ap.k_hi if ap.k_hi else 0.0)
        thc = self.theta0 + _clip(
            ap.k_h * eh - ap.k_hdot * hdot + ap.k_hi * self.i_alt, math.radians(ap.pitch_limit_deg)
        )
        cphi = max(math.cos(phi), 0.2)
        qc = rc * math.sin(phi) / cphi  # the steady turn's pitch rate, (g/V)·sin φ·tan φ·cos θ
        elev = -ap.k_theta * (thc - theta) + ap.k_q * (q - qc) - ap.k_turn * (1.0 / cphi - 1.0)
        ev = self.v_cmd - v
        self.i_speed = _clip(self.i_speed + ev * dt, lim / ap.k_vi if ap.k_vi else 0.0)
        thr = self.throttle0 + ap.k_v * ev + ap.k_vi * self.i_speed
        f["fcs/aileron-cmd-norm"] = _clip(ail, 1.0)
        f["fcs/rudder-cmd-norm"] = _clip(rud, 1.0)
        f["fcs/elevator-cmd-norm"] = _clip(elev, 1.0)
        f["fcs/throttle-cmd-norm"] = min(max(thr, 0.0), 1.0)

    def run(self, n: int) -> None:
        """``n`` FDM steps, the autopilot every ``every`` of them."""
        every, f = self.ap.every, self.fdm
        dt = every / FDM_RATE_HZ
        for _ in range(n):
            if self.steps % every == 0:
                self._autopilot(dt)
            if not f.run():
                raise RuntimeError(
                    f"JSBSim stopped the simulation at t = {f['simulation/sim-time-sec']:.2f} s"
                )
            self.steps += 1
        h = f["position/h-agl-ft"] * FT
        if h < 0.25 * self.h_cmd:
            raise ValueError(
                f"uav.airspeed = {self.v_cmd:g} m/s: the aircraft fell to {h:.1f} m "
                f"above the target at t = {f['simulation/sim-time-sec']:.2f} s (the "
                f"autopilot could not hold uav.altitude = {self.h_cmd:g} m); "
                "expected an airspeed at which the aircraft holds its altitude in "
                "the turns flown (a faster one)"
            )

    def sample(self) -> tuple[float, ...]:
        """(x, y, ψ_a unwrapped, φ, φ̇, airspeed, wind x, wind y, ψ body, θ, β, height)."""
        f = self.fdm
        wn, we = f["atmosphere/total-wind-north-fps"], f["atmosphere/total-wind-east-fps"]
        vn, ve = f["velocities/v-north-fps"], f["velocities/v-east-fps"]
        psi = math.atan2(vn - wn, ve - we)
        d = (psi - self._psi_wrapped + math.pi) % (2 * math.pi) - math.pi
        self.psi_air += d
        self._psi_wrapped = psi
        return (
            self.x0 + f["position/from-start-neu-e-ft"] * FT,
            self.y0 + f["position/from-start-neu-n-ft"] * FT,
            self.psi_air,
            f["attitude/phi-rad"],
            f["velocities/phidot-rad_sec"],
            f["velocities/vt-fps"] * FT,
            we * FT,
            wn * FT,
            math.pi / 2 - f["attitude/psi-rad"],
            f["attitude/theta-rad"],
            f["aero/beta-rad"],
            f["position/h-agl-ft"] * FT,
        )


def _clip(x: float, lim: float) -> float:
    return -lim if x < -lim else (lim if x > lim else x)


def _trim(fdm: Any) -> bool:
    try:
        fdm["simulation/do_simple_trim"] = 1
    except Exception:  # jsbsim.TrimFailureError (its base class varies between versions)
        return False
    return 0.0 <= fdm["fcs/throttle-cmd-norm"] < 1.0


@cache
def _trim_range(aircraft: str, altitude: float) -> tuple[float, float] | None:
    """The airspeeds (m/s, 1 m/s steps from 5 to 120) at which ``aircraft`` trims in level
    flight at ``altitude`` (m): (lowest, highest), or None."""
    jsb = _jsbsim()
    root, path, name = resolve_aircraft(aircraft)
    ok = []
    for v in range(5, 121):
        fdm = jsb.FGFDMExec(root)
        fdm.set_debug_level(0)
        if root is not None:
            fdm.set_aircraft_path(path)
        with _quiet():
            fdm.load_model(name)
            fdm.set_dt(1.0 / FDM_RATE_HZ)
            fdm["ic/h-agl-ft"] = altitude / FT
            fdm["ic/vt-fps"] = v / FT
            fdm["fcs/mixture-cmd-norm"] = 1.0
            fdm.run_ic()
            fdm["propulsion/set-running"] = -1
            if _trim(fdm):
                ok.append(v)
    return (ok[0], ok[-1]) if ok else None


def _untrimmable(aircraft: str, config: Config) -> str:
    u = config.uav
    rng = _trim_range(aircraft, u.altitude)
    accepted = (
        "it trims at no airspeed from 5 to 120 m/s"
        if rng is None
        else f"it trims from {rng[0]} to {rng[1]} m/s (1-m/s steps)"
    )
    return (
        f"uav.airspeed = {u.airspeed:g} m/s (config {config.name}): aircraft "
        f"{aircraft!r} cannot fly it (no level-flight trim at {u.altitude:g} m); expected "
        f"an airspeed the aircraft can fly: {accepted}"
    )


# ------------------------------------------------------------------------------------------------
# The closed loop's aircraft: N flights with the interface of uavtrack.sim.aircraft.Aircraft


class JSBSimAircraft:
    """N JSBSim aircraft for :func:`uavtrack.sim.run.simulate_batch` (an
    :class:`uavtrack.sim.aircraft.Aircraft`: ``command``, ``state``, ``sample``, ``advance``).

    ``dt`` is the scenario's integration step; the aircraft integrate at 1/120 s, so every
    span asked of them (a sampling interval) must be a whole number of 1/120-s steps."""

    def __init__(
        self,
        truth: JSBSimTruth,
        config: Config,
        dt: float,
        uav: Array,
        rngs: list[np.random.Generator],
        wind: Array,
    ) -> None:
        self.truth, self.dt = truth, dt
        seeds = [int(rng.integers(1, 2**31 - 1)) for rng in rngs]
        self.flights = [
            _Flight(
                truth,
                config,
                x=float(u[0]),
                y=float(u[1]),
                psi=float(u[2]),
                wind=(float(w[0]), float(w[1])),
                seed=s,
            )
            for u, w, s in zip(uav, wind, seeds, strict=True)
        ]
        self._last = np.array([f.sample() for f in self.flights])

    def command(self, r: Array) -> None:
        """New roll commands (rad), effective at once."""
        for f, c in zip(self.flights, np.asarray(r, dtype=np.float64), strict=True):
            f.command = float(c)

    def state(self) -> Array:
        """(N, 4): x, y, ψ_a (air heading, unwrapped), φ."""
        return self._last[:, :4].copy()

    @property
    def p(self) -> Array:
        """The roll rates φ̇ (rad/s)."""
        return self._last[:, 4].copy()

    def sample(self, wind: Array) -> dict[str, Array]:
        """The current sample (the wind was set at the start; as :meth:`advance` gives
        them)."""
        return _fields(self._last[:, None, :])

    def _fdm_steps(self, steps: int, what: str) -> int:
        k = steps * self.dt * FDM_RATE_HZ
        n = round(k)
        if n < 1 or abs(n - k) > 1e-6:
            raise ValueError(
                f"{what} = {steps * self.dt:g} s: expected a whole multiple of the "
                f"JSBSim step 1/{FDM_RATE_HZ} s"
            )
        return n

    def advance(self, steps: int, wind: Array, every: int) -> dict[str, Array]:
        """Fly ``steps`` scenario steps (the wind was set at the start); returns the samples
        at every ``every``-th step (N, steps // every, ...)."""
        per = self._fdm_steps(every, "log_dt")
        k = steps // every
        out = np.empty((len(self.flights), k, 12))
        for i, f in enumerate(self.flights):
            for j in range(k):
                f.run(per)
                out[i, j] = f.sample()
        self._last = out[:, -1, :].copy()
        return _fields(out)


def _fields(s: Array) -> dict[str, Array]:
    return {
        "uav": s[:, :, :4].copy(),
        "roll_rate": s[:, :, 4].copy(),
        "airspeed": s[:, :, 5].copy(),
        "wind": s[:, :, 6:8].copy(),
        "attitude": s[:, :, 8:11].copy(),
        "altitude": s[:, :, 11].copy(),
    }


# ------------------------------------------------------------------------------------------------
# Line of sight and cost with the aircraft's attitude


def attitude_line_of_sight(
    uav_xy: ArrayLike,
    target_xy: ArrayLike,
    heading: ArrayLike,
    pitch: ArrayLike,
    roll: ArrayLike,
    height: ArrayLike,
) -> tuple[Array, Array, Array]:
    """Azimuth ϑ, elevation φ_el (rad) and horizontal range ρ (m) of the target in the body
    frame of a UAV with body ``heading`` ψ (rad, our convention: counter-clockwise from +x),
    ``pitch`` θ and ``roll`` φ (rad) at ``height`` (m) above the target (the module docstring
    gives the rotation)."""
    a, t = np.asarray(uav_xy, dtype=np.float64), np.asarray(target_xy, dtype=np.float64)
    de, dn = t[..., 0] - a[..., 0], t[..., 1] - a[..., 1]
    dd = np.asarray(height, dtype=np.float64)
    psi_j = np.pi / 2 - np.asarray(heading, dtype=np.float64)
    th, ph = np.asarray(pitch, dtype=np.float64), np.asarray(roll, dtype=np.float64)
    x1 = np.cos(psi_j) * dn + np.sin(psi_j) * de  # R_z(ψ_J)
    y1 = -np.sin(psi_j) * dn + np.cos(psi_j) * de
    x2 = np.cos(th) * x1 - np.sin(th) * dd  # R_y(θ)
    z2 = np.sin(th) * x1 + np.cos(th) * dd
    yb = np.cos(ph) * y1 + np.sin(ph) * z2  # R_x(φ)
    zb = -np.sin(ph) * y1 + np.cos(ph) * z2
    az = np.arctan2(yb, x2)
    el = np.arctan2(zb, np.hypot(x2, yb))
    return az, el, np.hypot(de, dn)


def attitude_cost(
    azimuth: ArrayLike, elevation: ArrayLike, rho: ArrayLike, config: Config
) -> Array:
    """Eqs (11)–(12) from the line of sight itself: g = g1(ϑ) + λ2²(φ_el − φ_ref)² + (λ3 ρ)²."""
    c = config.cost
    az = np.asarray(azimuth, dtype=np.float64)
    g1 = model.azimuth_penalty(az.ravel(), config).reshape(az.shape)
    g2 = (c.lambda2 * (np.asarray(elevation) - c.elevation_ref)) ** 2
    g3 = (c.lambda3 * np.asarray(rho)) ** 2
    return g1 + g2 + g3


# ------------------------------------------------------------------------------------------------
# One aircraft alone


def fly_commands(
    commands_deg: Sequence[float],
    hold: float | Sequence[float],
    *,
    config: Config,
    truth: JSBSimTruth | None = None,
    wind: tuple[float, float] = (0.0, 0.0),
    seed: int = 0,
    psi: float = 0.0,
) -> dict[str, Array]:
    """One aircraft, trimmed at the config's altitude and airspeed, flown through the roll
    commands ``commands_deg`` (deg) held ``hold`` seconds each (one value, or one per
    command; whole multiples of 1/120 s). Returns every FDM step's t (s), command (rad),
    x, y (m), ψ_a (rad), φ, φ̇, airspeed, θ, β and height (m) above the target."""
    truth = JSBSimTruth() if truth is None else truth
    holds = (
        [float(hold)] * len(commands_deg)
        if isinstance(hold, int | float)
        else [float(h) for h in hold]
    )
    if len(holds) != len(commands_deg):
        raise ValueError(f"hold: {len(holds)} values for {len(commands_deg)} commands")
    f = _Flight(truth, config, x=0.0, y=0.0, psi=psi, wind=wind, seed=seed)
    rows, cmds = [f.sample()], [math.radians(commands_deg[0]) if commands_deg else 0.0]
    for c, h in zip(commands_deg, holds, strict=True):
        n = round(h * FDM_RATE_HZ)
        if n < 1 or abs(n - h * FDM_RATE_HZ) > 1e-6:
            raise ValueError(
                f"hold = {h:g} s: expected a positive whole multiple of 1/{FDM_RATE_HZ} s"
            )
        f.command = math.radians(c)
        for _ in range(n):
            f.run(1)
            rows.append(f.sample())
            cmds.append(f.command)
    s = np.array(rows)
    return {
        "t": np.arange(s.shape[0]) / FDM_RATE_HZ,
        "command": np.array(cmds),
        "x": s[:, 0],
        "y": s[:, 1],
        "psi": s[:, 2],
        "phi": s[:, 3],
        "roll_rate": s[:, 4],
        "airspeed": s[:, 5],
        "pitch": s[:, 9],
        "sideslip": s[:, 10],
        "height": s[:, 11],
    }
