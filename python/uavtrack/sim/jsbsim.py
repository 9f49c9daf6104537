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
    "PACKAGED_AIRCRAFT_DIR",
    "WING_AUTOPILOT",
    "Autopilot",
    "FlownTrim",
    "JSBSimAircraft",
    "JSBSimTruth",
    "aircraft_file",
    "attitude_cost",
    "attitude_line_of_sight",
    "default_autopilot",
    "flown_trim",
    "fly_commands",
    "packaged_aircraft",
    "shipped_aircraft",
]

Array = NDArray[np.float64]

FT = 0.3048
"""Metres per foot (JSBSim's properties are in feet)."""

FDM_RATE_HZ = 120
"""JSBSim's integration rate, Hz (its default, 1/120 s steps)."""

# DEFAULT_AIRCRAFT (the Zagi wing; uavtrack._utils.choices says why) is defined below every
# layer, so that the CLI's --help shows it without loading the simulator.


@cache
def _jsbsim() -> Any:
    import jsbsim

    jsbsim.FGJSBBase().debug_lvl = 0  # no banner
    return jsbsim


PACKAGED_AIRCRAFT_DIR = Path(__file__).resolve().parent.parent / "aircraft"
"""The JSBSim aircraft folders shipped with uavtrack (``aircraft/NAME/NAME.xml`` in the
package): the Zagi flying wing, ``zagi``."""

_FLOWN_TRIM = frozenset({"zagi"})
"""Aircraft that JSBSim's own trim cannot trim (a light propeller): trimmed by flying them."""


def packaged_aircraft() -> tuple[str, ...]:
    """The aircraft shipped with uavtrack (:data:`PACKAGED_AIRCRAFT_DIR`)."""
    return tuple(
        sorted(p.name for p in PACKAGED_AIRCRAFT_DIR.iterdir() if (p / f"{p.name}.xml").is_file())
    )


def shipped_aircraft() -> tuple[str, ...]:
    """The aircraft the jsbsim package ships (folders ``aircraft/NAME`` with ``NAME.xml``)."""
    root = Path(_jsbsim().get_default_root_dir()) / "aircraft"
    return tuple(sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()))


def _known() -> str:
    return ", ".join(packaged_aircraft() + shipped_aircraft())


def resolve_aircraft(name: str) -> tuple[str | None, str, str]:
    """(root folder or None for the jsbsim package's, aircraft path, model name) of ``name``:
    an aircraft shipped with uavtrack (:func:`packaged_aircraft`), one the jsbsim package ships,
    a folder DIR holding DIR/<DIR's name>.xml, or an aircraft's XML file itself (DIR/NAME.xml
    with its ``Engines/`` beside it, as an autopilot's SITL folders have them; then the aircraft
    path is its folder). A ValueError names the value and what is accepted."""
    if not isinstance(name, str) or not name.strip():
        raise ValueError(
            f"aircraft = {name!r}: expected the name of an aircraft shipped with "
            "uavtrack or jsbsim, an aircraft folder or an aircraft's XML file"
        )
    if name in packaged_aircraft():
        return str(PACKAGED_AIRCRAFT_DIR), str(PACKAGED_AIRCRAFT_DIR), name
    shipped = shipped_aircraft()
    if name in shipped:
        return None, "aircraft", name
    p = Path(name).expanduser()
    if p.is_file() and p.suffix.lower() == ".xml":
        p = p.resolve()
        return str(p.parent), str(p.parent), p.stem
    if p.is_dir():
        p = p.resolve()
        if (p / f"{p.name}.xml").is_file():
            return str(p.parent), str(p.parent), p.name
        models = sorted(x.name for x in p.glob("*.xml") if _is_fdm_config(x))
        found = (
            f"; its JSBSim aircraft files: {', '.join(models)} (pass the file itself, e.g. "
            f"{p / models[0]})"
            if models
            else ""
        )
        raise ValueError(
            f"aircraft = {name!r}: the folder has no {p.name}.xml{found}; expected an "
            "aircraft folder DIR holding DIR/<DIR's name>.xml, an aircraft's XML file, or one "
            f"of the aircraft shipped with uavtrack or jsbsim: {_known()}"
        )
    raise ValueError(
        f"aircraft = {name!r}: unknown aircraft; expected one shipped with uavtrack or jsbsim "
        f"({_known()}), an aircraft folder DIR holding DIR/<DIR's name>.xml or an aircraft's "
        "XML file"
    )


def _is_fdm_config(path: Path) -> bool:
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return "<fdm_config" in f.read(4096)
    except OSError:
        return False


def _is_xml_file(name: str) -> bool:
    p = Path(name).expanduser()
    return p.suffix.lower() == ".xml" and p.is_file()


def aircraft_file(name: str) -> str:
    """The XML file of aircraft ``name`` (:func:`resolve_aircraft`), for messages."""
    root, path, model = resolve_aircraft(name)
    if _is_xml_file(name):
        return str(Path(path) / f"{model}.xml")
    base = Path(_jsbsim().get_default_root_dir()) / "aircraft" if root is None else Path(path)
    return str(base / model / f"{model}.xml")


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
      δa = δa_0 + ``k_p``·(p_c − p) + ``k_i``·∫(φ_c − φ)dt, the integral taken only while
      |φ_c − φ| ≤ ``roll_integral_band_deg`` (against its wind-up in a step; the default,
      180°, always integrates).
    - Coordinated turns on the rudder: sideslip feedback plus a yaw damper about the
      coordinated-turn yaw rate r_c = (g/V)·sin φ·cos θ:
      δr = δr_0 − ``k_beta``·β + ``k_r``·(r − r_c) (JSBSim: δr > 0 yaws left and raises β).
    - Altitude hold on the elevator (JSBSim: δe > 0 pitches down): a pitch command
      θ_c = θ_trim + clip(``k_h``·(h_c − h) − ``k_hdot``·ḣ + ``k_hi``·∫(h_c − h)dt,
      ±``pitch_limit_deg``), then δe = δe_0 − ``k_theta``·(θ_c − θ) + ``k_q``·(q − q_c)
      − ``k_turn``·(1/cos φ − 1), with q_c = r_c·tan φ the pitch rate of the steady
      coordinated turn (so the damper does not fight the turn) and the last term the extra
      lift of a banked turn, fed forward.
    - Airspeed hold on the throttle: δt = δt_trim + ``k_v``·(V_c − V) + ``k_vi``·∫(V_c − V)dt.

    Each integral term is limited to ±``integral_limit`` (normalized command; rad for the pitch
    loop) against wind-up. The loops run every ``every`` FDM steps (default 2: 60 Hz). The
    baselines δa_0, δr_0, δe_0 are the trim's commands: 0 after JSBSim's trim (which holds
    the trim in the aircraft's own trim commands), the flown trim's commands after ours
    (:func:`flown_trim`).
    The defaults were tuned on the J3Cub at 20–22 m/s, 170 m (steps of 15° settle within
    about 2 s, the policies' hold T, to within ±2°); another aircraft may need its own gains:
    :data:`WING_AUTOPILOT` are the Zagi's (:func:`default_autopilot`).
    """

    k_phi: float = field(default=5.0, metadata=number(ge=0, unit="1/s").meta)
    k_p: float = field(default=3.0, metadata=number(ge=0, unit="per rad/s").meta)
    k_i: float = field(default=4.0, metadata=number(ge=0, unit="per rad·s").meta)
    roll_rate_limit_deg: float = field(default=25.0, metadata=number(gt=0, unit="deg/s").meta)
    roll_integral_band_deg: float = field(
        default=180.0, metadata=number(gt=0, le=180, unit="deg").meta
    )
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


WING_AUTOPILOT = Autopilot(
    k_phi=5.0,
    k_p=0.8,
    k_i=1.0,
    roll_rate_limit_deg=40.0,
    roll_integral_band_deg=2.0,
    k_beta=0.0,
    k_r=0.0,
    k_theta=1.0,
    k_q=0.2,
    k_turn=0.5,
)
"""The autopilot's gains for the Zagi flying wing (``zagi``), tuned on it at 18 m/s, 170 m in
calm air: its elevons turn a normalized command into 0.4 rad, ten times the Cub's elevator
authority per unit of command at this speed, so the Cub's loop gains would oscillate; steps of
15° come within 2° of the command in 0.55 s and within 0.8° at the hold T = 2 s, 30° steps
(the rate limit of 40°/s) within 1 s; the height stays within 0.3 m through steps to ±30°.
The roll integrator runs only within 2° of the command (without that band, the wind-up of a
30° step kept the roll 1–2° past the command for several seconds). No rudder: ``k_beta`` and
``k_r`` are 0."""


def default_autopilot(aircraft: str) -> Autopilot:
    """The autopilot gains ``aircraft`` is flown with by default: :data:`WING_AUTOPILOT` for the
    Zagi (``zagi``), the :class:`Autopilot` defaults (tuned on the J3Cub) for every other."""
    return WING_AUTOPILOT if aircraft == "zagi" else Autopilot()


@dataclass(frozen=True, kw_only=True)
class JSBSimTruth:
    """The JSBSim truth model (units: m/s, s).

    ``aircraft``: one shipped with uavtrack (:func:`packaged_aircraft`: the default, the Zagi
    flying wing ``zagi``), one shipped with jsbsim (:func:`shipped_aircraft`) or an aircraft
    folder DIR holding DIR/<DIR's name>.xml (an autopilot's SITL model, say); it starts trimmed
    in level flight at the config's altitude above the target's ground and at the config's
    airspeed (JSBSim's trim, else ours: :func:`_trimmed_flight`), and the autopilot
    (``autopilot``; None: :func:`default_autopilot` of the aircraft) holds both while it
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
    autopilot: Autopilot | None = None
    workers: int | None = field(default=None, metadata=integer(ge=1, optional=True).meta)

    dead_time = 0.0
    """The loop adds no dead time of its own (the aircraft's actuators have their lags)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.autopilot is None:
            object.__setattr__(self, "autopilot", default_autopilot(self.aircraft))
        if not isinstance(self.autopilot, Autopilot):
            raise ValueError("autopilot: expected a uavtrack.sim.jsbsim.Autopilot or None")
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
    """One JSBSim aircraft flown by our autopilot, and the autopilot's state. Made trimmed by
    :func:`_trimmed_flight`; bare (untrimmed) by :meth:`_Flight.__init__`."""

    def __init__(
        self,
        fdm: Any,
        ap: Autopilot,
        *,
        gravity: float,
        altitude: float,
        airspeed: float,
        x: float = 0.0,
        y: float = 0.0,
        psi: float = 0.0,
        engines: int = 1,
    ) -> None:
        self.fdm, self.ap, self.g = fdm, ap, gravity
        self.h_cmd, self.v_cmd = altitude, airspeed
        self.x0, self.y0 = x, y
        self.engines = engines
        self.throttle0 = fdm["fcs/throttle-cmd-norm"]
        self.theta0 = fdm["attitude/theta-rad"]
        # Baselines the loops' outputs are added to (0 after JSBSim's trim, which holds the
        # trim in the aircraft's own trim commands; the flown trim's outputs after ours).
        self.elev0 = self.ail0 = self.rud0 = 0.0
        self.trimming = False
        self._roll_band = math.radians(ap.roll_integral_band_deg)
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
        if abs(e) <= self._roll_band:
            self.i_roll = _clip(self.i_roll + e * dt, lim / ap.k_i if ap.k_i else 0.0)
        pmax = math.radians(ap.roll_rate_limit_deg)
        pc = _clip(ap.k_phi * e, pmax)
        ail = self.ail0 + ap.k_p * (pc - p) + ap.k_i * self.i_roll
        rc = self.g * math.sin(phi) * math.cos(theta) / max(v, 1.0)
        rud = self.rud0 - ap.k_beta * beta + ap.k_r * (r - rc)
        eh = self.h_cmd - h
        self.i_alt = _clip(self.i_alt + eh * dt, lim / ap.k_hi if ap.k_hi else 0.0)
        thc = self.theta0 + _clip(
            ap.k_h * eh - ap.k_hdot * hdot + ap.k_hi * self.i_alt, math.radians(ap.pitch_limit_deg)
        )
        if self.trimming:
            # The flown trim (_fly_trim): the elevator's baseline integrates the pitch loop's
            # steady error away, so that any elevator trim is found.
            self.elev0 = _clip(self.elev0 - ap.k_theta * (thc - theta) * dt / _TRIM_TAU_S, 1.0)
        cphi = max(math.cos(phi), 0.2)
        qc = rc * math.sin(phi) / cphi  # the steady turn's pitch rate, (g/V)·sin φ·tan φ·cos θ
        elev = (
            self.elev0
            - ap.k_theta * (thc - theta)
            + ap.k_q * (q - qc)
            - ap.k_turn * (1.0 / cphi - 1.0)
        )
        ev = self.v_cmd - v
        self.i_speed = _clip(self.i_speed + ev * dt, lim / ap.k_vi if ap.k_vi else 0.0)
        thr = self.throttle0 + ap.k_v * ev + ap.k_vi * self.i_speed
        f["fcs/aileron-cmd-norm"] = _clip(ail, 1.0)
        f["fcs/rudder-cmd-norm"] = _clip(rud, 1.0)
        f["fcs/elevator-cmd-norm"] = _clip(elev, 1.0)
        _set_throttle(f, min(max(thr, 0.0), 1.0), self.engines)

    def run(self, n: int) -> None:
        """``n`` FDM steps, the autopilot every ``every`` of them."""
        every, f = self.ap.every, self.fdm
        dt = every / FDM_RATE_HZ
        for _ in range(n):
            if self.steps % every == 0:
                self._autopilot(dt)
            if not f.run():
                raise RuntimeError(
                    f"JSBSim stopped the simulation at t = {self.steps / FDM_RATE_HZ:.2f} s"
                )
            self.steps += 1
        h = f["position/h-agl-ft"] * FT
        if h < 0.25 * self.h_cmd and not self.trimming:
            raise ValueError(
                f"uav.airspeed = {self.v_cmd:g} m/s: the aircraft fell to {h:.1f} m "
                f"above the target at t = {self.steps / FDM_RATE_HZ:.2f} s (the "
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


def _set_throttle(fdm: Any, value: float, engines: int) -> None:
    fdm["fcs/throttle-cmd-norm"] = value
    for i in range(1, engines):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = value


# ------------------------------------------------------------------------------------------------
# Loading and trimming an aircraft


def _load(aircraft: str) -> Any:
    """A fresh FGFDMExec with ``aircraft`` loaded, at the flight step 1/FDM_RATE_HZ."""
    jsb = _jsbsim()
    root, path, name = resolve_aircraft(aircraft)
    fdm = jsb.FGFDMExec(root)
    fdm.set_debug_level(0)
    if root is not None:
        fdm.set_aircraft_path(path)
    folder = Path(path)
    with _quiet():
        try:
            if _is_xml_file(aircraft):  # the file itself: its folder is the aircraft's
                ok = fdm.load_model_with_paths(
                    name, str(folder), str(folder / "Engines"), str(folder / "Systems"), False
                )
            else:
                ok = fdm.load_model(name)
        except Exception as exc:  # jsbsim raises its own error types for a bad XML
            raise ValueError(
                f"aircraft = {aircraft!r}: JSBSim could not load {aircraft_file(aircraft)}: "
                f"{str(exc).strip()}"
            ) from None
    if not ok:
        raise ValueError(
            f"aircraft = {aircraft!r}: JSBSim could not load {aircraft_file(aircraft)}"
        )
    fdm.set_dt(1.0 / FDM_RATE_HZ)
    return fdm


def _engines(fdm: Any) -> int:
    return int(fdm.get_propulsion().get_num_engines())


def _set_ic(
    fdm: Any,
    *,
    altitude: float,
    airspeed: float,
    psi: float,
    wind: tuple[float, float],
    alpha: float = 0.0,
    beta: float = 0.0,
    theta: float = 0.0,
    phi: float = 0.0,
) -> None:
    """The initial condition: ``altitude`` (m) above flat ground at 0°N 0°E, heading ``psi``
    (rad, ours: counter-clockwise from east), attitude ``theta``, ``phi`` and the air velocity
    of ``airspeed`` (m/s) at ``alpha``, ``beta`` (rad) in the body frame, plus the steady
    ``wind`` (w1, w2) (m/s, east, north: the direction it blows to). JSBSim's initial
    condition takes the wind as a magnitude and the direction it blows to, clockwise from
    north, and the ground velocity in NED: air velocity (body → NED) + wind."""
    w1, w2 = wind
    fdm["ic/lat-geod-deg"] = 0.0
    fdm["ic/long-gc-deg"] = 0.0
    fdm["ic/terrain-elevation-ft"] = 0.0
    fdm["ic/h-agl-ft"] = altitude / FT
    psi_j = math.pi / 2 - psi
    fdm["ic/psi-true-rad"] = psi_j
    fdm["ic/theta-rad"] = theta
    fdm["ic/phi-rad"] = phi
    fdm["ic/vw-mag-fps"] = math.hypot(w1, w2) / FT
    fdm["ic/vw-dir-deg"] = math.degrees(math.atan2(w1, w2)) % 360.0
    u = airspeed * math.cos(alpha) * math.cos(beta)
    v = airspeed * math.sin(beta)
    w = airspeed * math.sin(alpha) * math.cos(beta)
    # body → NED (3-2-1 Euler angles ψ_J, θ, φ)
    cps, sps = math.cos(psi_j), math.sin(psi_j)
    cth, sth = math.cos(theta), math.sin(theta)
    cph, sph = math.cos(phi), math.sin(phi)
    vn = cth * cps * u + (sph * sth * cps - cph * sps) * v + (cph * sth * cps + sph * sps) * w
    ve = cth * sps * u + (sph * sth * sps + cph * cps) * v + (cph * sth * sps - sph * cps) * w
    vd = -sth * u + sph * cth * v + cph * cth * w
    fdm["ic/vn-fps"] = (vn + w2) / FT
    fdm["ic/ve-fps"] = (ve + w1) / FT
    fdm["ic/vd-fps"] = vd / FT
    for rate in ("p", "q", "r"):
        fdm[f"ic/{rate}-rad_sec"] = 0.0
    fdm["fcs/mixture-cmd-norm"] = 1.0


def _trim(fdm: Any) -> bool:
    """JSBSim's own level-flight trim, accepted when it converges with the throttle in
    [0, 1) and a thrust below five times the weight (a light propeller, spun up by JSBSim in
    0.5-s steps, can report a converged trim at a thrust of 10⁷ lbf)."""
    try:
        fdm["simulation/do_simple_trim"] = 1
    except Exception:  # jsbsim.TrimFailureError (its base class varies between versions)
        return False
    thrust = sum(abs(fdm[f"propulsion/engine[{i}]/thrust-lbs"]) for i in range(_engines(fdm)))
    weight = fdm["inertia/weight-lbs"]
    return (
        0.0 <= fdm["fcs/throttle-cmd-norm"] < 1.0
        and math.isfinite(thrust)
        and (thrust < 5.0 * weight)
    )


def _start_engines(fdm: Any, engines: int) -> None:
    """Every engine running, without JSBSim's spin-up (``propulsion/set-running``, which
    integrates the propellers in 0.5-s steps at full throttle): the running flag of each, its
    magnetos (a piston engine's) and its starter, which :func:`_spin_up` releases."""
    for name, value in (("propulsion/magneto_cmd", 3), ("propulsion/starter_cmd", 1)):
        try:
            fdm[name] = value
        except Exception:  # not every propulsion system has it
            pass
    for i in range(engines):
        fdm[f"propulsion/engine[{i}]/set-running"] = 1


def _spin_up(fdm: Any, throttle: float, engines: int) -> None:
    """Spins the propellers up to their steady speed at ``throttle`` with the airframe held at
    its initial condition (re-initialized every 0.05 s; JSBSim keeps the engines' state across
    ``run_ic``). JSBSim's propeller divides the power by max(Ω, 1 rad/s), so from rest a light
    propeller's first step is a kick (10⁵ rpm at full power and 1/120 s for a 4·10⁻⁵ kg·m²
    one), and a propeller at rest with no power stays at rest until a command gives it power,
    in flight, with that kick (and a torque reaction of the power over 0.01 rad/s). So the
    throttle is ramped from 0 to full over 0.25 s on steps ten times shorter than the flight's,
    then down to ``throttle`` over 0.1 s (a propeller turning stays turning: windmilling if the
    engine gives no power), then held on the flight's steps until the thrust is steady (to
    10⁻⁴ of it over 0.1 s) or 5 s have passed."""
    dt = 1.0 / FDM_RATE_HZ
    hold = round(0.05 * FDM_RATE_HZ)
    fdm.set_dt(dt / 10)
    ramp = round(0.25 * FDM_RATE_HZ * 10)
    for k in range(ramp):
        _set_throttle(fdm, (k + 1) / ramp, engines)
        fdm.run()
        if (k + 1) % (hold * 10) == 0:
            fdm.run_ic()
    fdm.set_dt(dt)
    fdm.run_ic()
    down = round(0.1 * FDM_RATE_HZ)
    for k in range(down):
        _set_throttle(fdm, 1.0 + (throttle - 1.0) * (k + 1) / down, engines)
        fdm.run()
    fdm.run_ic()

    def thrust() -> float:
        return sum(fdm[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(engines))

    last = thrust()
    for _ in range(50):  # 50 x 0.1 s
        for j in range(2 * hold):
            fdm.run()
            if j == hold - 1:
                fdm.run_ic()
        fdm.run_ic()
        now = thrust()
        if abs(now - last) <= 1e-4 * max(abs(now), 1e-3):
            break
        last = now
    try:
        fdm["propulsion/starter_cmd"] = 0
    except Exception:  # not every propulsion system has a starter
        pass


@dataclass(frozen=True)
class FlownTrim:
    """Level flight found by flying the aircraft with our autopilot (:func:`flown_trim`): the
    angles of attack ``alpha``, sideslip ``beta``, pitch ``theta`` and roll ``phi`` (rad), the
    normalized commands ``throttle``, ``elevator``, ``aileron`` and ``rudder`` that hold it,
    ``rudder_base`` (the rudder loop's baseline there) and ``seconds``, the flight time it
    took (s)."""

    airspeed: float
    altitude: float
    alpha: float
    beta: float
    theta: float
    phi: float
    throttle: float
    elevator: float
    aileron: float
    rudder: float
    rudder_base: float
    seconds: float


class _NoTrim(Exception):
    """Why a flown trim failed: ``kind`` (thrust, elevator authority, stall, a diverging
    state, did not settle) and the measurement."""

    def __init__(self, kind: str, detail: str) -> None:
        super().__init__(f"{kind}: {detail}")
        self.kind, self.detail = kind, detail


_TRIM_TAU_S = 2.0
"""Time constant of the elevator baseline's integration while trimming (s)."""
_TRIM_MAX_S = 240.0
"""Longest flight a flown trim may take (simulated s)."""
_TRIM_WINDOW_S = 5.0
"""The flight is trimmed when the last this many seconds are steady (_settled)."""
_TRIM_SATURATED_S = 20.0
"""From this flight time on, a limit held through the window ends the search (_check_saturated)."""
_ALPHA_STALL = math.radians(15.0)


def _fly_trim(
    aircraft: str, ap: Autopilot, airspeed: float, altitude: float, gravity: float
) -> FlownTrim:
    """Flies ``aircraft`` level at ``airspeed`` (m/s) and ``altitude`` (m), in calm air,
    heading north, with our autopilot (roll 0, its altitude and airspeed holds, and an
    elevator baseline that integrates the pitch loop's error), from an initial 3° angle of
    attack, until the last :data:`_TRIM_WINDOW_S` seconds are steady (:func:`_settled`), for at
    most :data:`_TRIM_MAX_S` simulated seconds. Raises :class:`_NoTrim` with what failed.

    Every bound is in simulated time, none in wall-clock time, so whether an aircraft trims
    never depends on how loaded the machine is (a try takes well under a second of CPU: a
    settled trim 28–39 simulated seconds)."""
    fdm = _load(aircraft)
    a0 = math.radians(3.0)
    _set_ic(fdm, altitude=altitude, airspeed=airspeed, psi=0.0, wind=(0.0, 0.0), alpha=a0, theta=a0)
    fdm["atmosphere/randomseed"] = 1
    n_eng = _engines(fdm)
    thr0 = 0.6
    with _quiet():
        fdm.run_ic()
        _start_engines(fdm, n_eng)
        _spin_up(fdm, thr0, n_eng)
    fl = _Flight(fdm, ap, gravity=gravity, altitude=altitude, airspeed=airspeed, engines=n_eng)
    fl.throttle0, fl.theta0, fl.trimming = thr0, a0, True
    per = round(0.1 * FDM_RATE_HZ)
    win = round(_TRIM_WINDOW_S * 10)
    rows: list[tuple[float, ...]] = []
    for k in range(round(_TRIM_MAX_S * 10)):
        fl.run(per)
        f = fdm
        row = (
            f["velocities/vt-fps"] * FT,
            f["position/h-agl-ft"] * FT,
            f["attitude/phi-rad"],
            f["attitude/theta-rad"],
            f["aero/alpha-rad"],
            f["aero/beta-rad"],
            f["fcs/elevator-cmd-norm"],
            f["fcs/aileron-cmd-norm"],
            f["fcs/rudder-cmd-norm"],
            f["fcs/throttle-cmd-norm"],
            f["velocities/r-rad_sec"],
        )
        rows.append(row)
        t = (k + 1) / 10
        _check_diverging(row, airspeed, altitude, t)
        if len(rows) >= win and k % 10 == 9:
            w = np.array(rows[-win:])
            if t >= _TRIM_SATURATED_S:
                _check_saturated(w, airspeed)
            if _settled(w, airspeed, altitude):
                m = w.mean(axis=0)
                rc = gravity * math.sin(m[2]) * math.cos(m[3]) / airspeed
                return FlownTrim(
                    airspeed=airspeed,
                    altitude=altitude,
                    alpha=float(m[4]),
                    beta=float(m[5]),
                    theta=float(m[3]),
                    phi=float(m[2]),
                    throttle=float(m[9]),
                    elevator=float(m[6]),
                    aileron=float(m[7]),
                    rudder=float(m[8]),
                    rudder_base=float(m[8] + ap.k_beta * m[5] - ap.k_r * (m[10] - rc)),
                    seconds=t,
                )
    raise _diagnose(np.array(rows[-win:]), airspeed)


def _check_diverging(row: tuple[float, ...], airspeed: float, altitude: float, t: float) -> None:
    v, h, phi, theta, alpha = row[:5]
    thr, elev = row[9], row[6]
    if not all(math.isfinite(x) for x in row):
        raise _NoTrim("a diverging state", f"JSBSim's state is not finite at t = {t:.1f} s")
    bad = None
    if abs(phi) > math.radians(60):
        bad = f"the roll reached {math.degrees(phi):+.0f}°"
    elif abs(theta) > math.radians(45):
        bad = f"the pitch reached {math.degrees(theta):+.0f}°"
    elif v < 0.5 * airspeed or v > 2.0 * airspeed:
        bad = f"the airspeed reached {v:.1f} m/s"
    elif abs(h - altitude) > min(100.0, 0.5 * altitude):
        bad = f"the height reached {h:.0f} m"
    if bad is None:
        return
    at = f"{bad} at t = {t:.1f} s"
    if alpha > _ALPHA_STALL and h < altitude:
        raise _NoTrim("stall", f"{at}, at an angle of attack of {math.degrees(alpha):.1f}°")
    if abs(elev) >= 0.999:
        raise _NoTrim("elevator authority", f"{at} with the elevator at its stop ({elev:+.0f})")
    if thr >= 0.999 and v < airspeed:
        raise _NoTrim("thrust", f"{at} at full throttle")
    raise _NoTrim("a diverging state", f"{at} (the autopilot could not hold it level)")


def _check_saturated(w: Array, airspeed: float) -> None:
    """Fails early when the window ``w`` shows a limit that more flight will not lift: the
    throttle at full all through, the airspeed steady below the command (thrust), or the
    elevator at a stop all through (its authority)."""
    v, elev, thr = w[:, 0], w[:, 6], w[:, 9]
    if thr.min() >= 0.999 and np.ptp(v) < 0.1 and v.mean() < airspeed - 0.2:
        raise _NoTrim("thrust", f"at full throttle the airspeed settles at {v.mean():.1f} m/s")
    if np.abs(elev).min() >= 0.999:
        raise _NoTrim("elevator authority", f"the elevator stays at its stop ({elev.mean():+.0f})")


def _settled(w: Array, airspeed: float, altitude: float) -> bool:
    """The window ``w`` (rows of _fly_trim) is steady level flight at the commands."""
    v, h, phi = w[:, 0], w[:, 1], w[:, 2]
    ctl = w[:, [6, 7, 9]]
    return bool(
        abs(v.mean() - airspeed) < 0.01
        and np.ptp(v) < 0.02
        and abs(h.mean() - altitude) < 0.05
        and np.ptp(h) < 0.05
        and abs(phi.mean()) < math.radians(0.2)
        and np.ptp(phi) < math.radians(0.2)
        and np.ptp(ctl, axis=0).max() < 0.01
    )


def _unsteady(w: Array) -> str:
    return (
        f"over the last {_TRIM_WINDOW_S:g} s the airspeed varied by {np.ptp(w[:, 0]):.2f} m/s, "
        f"the height by {np.ptp(w[:, 1]):.2f} m and the roll by "
        f"{math.degrees(np.ptp(w[:, 2])):.2f}°"
    )


def _diagnose(w: Array, airspeed: float) -> _NoTrim:
    v, alpha, elev, thr = w[:, 0], w[:, 4], w[:, 6], w[:, 9]
    if thr.mean() >= 0.99 and v.mean() < airspeed - 0.2:
        return _NoTrim("thrust", f"at full throttle the airspeed settles at {v.mean():.1f} m/s")
    if np.abs(elev).mean() >= 0.99:
        return _NoTrim("elevator authority", f"the elevator stays at its stop ({elev.mean():+.2f})")
    if alpha.mean() > _ALPHA_STALL:
        return _NoTrim("stall", f"the angle of attack stays at {math.degrees(alpha.mean()):.1f}°")
    return _NoTrim("did not settle", f"after {_TRIM_MAX_S:g} s of flight, {_unsteady(w)}")


_FLOWN: dict[tuple[str, Autopilot, float, float, float], FlownTrim] = {}
"""The flown trims found in this process (:func:`flown_trim`)."""


def flown_trim(
    aircraft: str, autopilot: Autopilot, airspeed: float, altitude: float, gravity: float = 9.81
) -> FlownTrim:
    """Level flight of ``aircraft`` at ``airspeed`` (m/s) and ``altitude`` (m) found by flying
    it with ``autopilot`` (:func:`_fly_trim`; remembered per process). Raises a
    :class:`_NoTrim` (a ValueError's cause in :func:`_trimmed_flight`) saying what fails."""
    key = (aircraft, autopilot, float(airspeed), float(altitude), float(gravity))
    if key not in _FLOWN:
        _FLOWN[key] = _fly_trim(aircraft, autopilot, airspeed, altitude, gravity)
    return _FLOWN[key]


def _where(config: Config) -> str:
    return config.source if config.source != "<dict>" else f"config {config.name}"


def _say(msg: str) -> None:
    print(f"uavtrack jsbsim: {msg}", file=sys.stderr, flush=True)


def _trim_or_refuse(truth: JSBSimTruth, config: Config, *, jsbsim_tried: bool) -> FlownTrim:
    """The flown trim at the config's airspeed and altitude, or a ValueError that says what
    fails there, where (the aircraft file, the config's source) and at which of seven other
    airspeeds (0.65–3 times the config's) the aircraft holds level flight.
    Prints its progress on stderr: when it starts to fly a trim after JSBSim's failed
    (``jsbsim_tried``), and airspeed by airspeed once the config's has failed."""
    u = config.uav
    key = (truth.aircraft, truth.autopilot, float(u.airspeed), float(u.altitude), float(u.gravity))
    if jsbsim_tried and key not in _FLOWN:
        _say(
            f"JSBSim's own trim failed for aircraft {truth.aircraft!r} at {u.airspeed:g} m/s, "
            f"{u.altitude:g} m; trimming it by flying it with our autopilot"
        )
    try:
        return flown_trim(truth.aircraft, truth.autopilot, u.airspeed, u.altitude, u.gravity)
    except _NoTrim as exc:
        why = exc
    label = f"{truth.aircraft!r} ({aircraft_file(truth.aircraft)})"
    _say(
        f"aircraft {label} cannot hold {u.airspeed:g} m/s level at {u.altitude:g} m "
        f"({why}); trying other airspeeds"
    )
    tried, flies = [], []
    for f in (1.25, 0.8, 1.5, 0.65, 2.0, 2.5, 3.0):
        v = round(u.airspeed * f, 1)
        tried.append(v)
        try:
            tr = _fly_trim(truth.aircraft, truth.autopilot, v, u.altitude, u.gravity)
        except _NoTrim as e:
            _say(f"  {v:g} m/s: no ({e.kind})")
            continue
        flies.append(v)
        _say(f"  {v:g} m/s: holds level flight (throttle {tr.throttle:.2f})")
    how = ", after JSBSim's own trim failed" if jsbsim_tried else ""
    if flies:
        accepted = (
            f"of {', '.join(f'{v:g}' for v in sorted(tried))} m/s it holds "
            f"{', '.join(f'{v:g}' for v in sorted(flies))} m/s"
        )
    else:
        accepted = f"it holds none of {', '.join(f'{v:g}' for v in sorted(tried))} m/s either"
    raise ValueError(
        f"uav.airspeed = {u.airspeed:g} m/s ({_where(config)}): aircraft {label} cannot hold "
        f"it in level flight at uav.altitude = {u.altitude:g} m: {why.kind}: {why.detail} "
        f"(flown with our autopilot{how}); expected an airspeed the aircraft can hold: "
        f"{accepted}"
    ) from None


def _trimmed_flight(
    truth: JSBSimTruth,
    config: Config,
    *,
    x: float,
    y: float,
    psi: float,
    wind: tuple[float, float],
    seed: int,
) -> _Flight:
    """One aircraft trimmed in level flight at the config's altitude and airspeed, heading
    ``psi`` in the steady ``wind``, its turbulence seeded with ``seed``.

    The trim: JSBSim's own (``do_simple_trim``, its engines started by
    ``propulsion/set-running``) where it succeeds (:func:`_trim`), else ours: the level flight
    that our autopilot flies the aircraft to (:func:`flown_trim`, once per process and
    condition), started at that state and those commands, its propellers spun up with the
    airframe held (:func:`_spin_up`). The aircraft shipped with uavtrack (``zagi``, a light
    propeller) always take ours."""
    u = config.uav
    w1, w2 = wind
    fdm = None
    if truth.aircraft not in _FLOWN_TRIM:
        fdm = _load(truth.aircraft)
        _set_ic(fdm, altitude=u.altitude, airspeed=u.airspeed, psi=psi, wind=wind)
        fdm["atmosphere/randomseed"] = seed
        with _quiet():
            fdm.run_ic()
            fdm["propulsion/set-running"] = -1
            trimmed = _trim(fdm)
        if not trimmed:
            fdm = None
    if fdm is not None:
        fl = _Flight(
            fdm,
            truth.autopilot,
            gravity=u.gravity,
            altitude=u.altitude,
            airspeed=u.airspeed,
            x=x,
            y=y,
            psi=psi,
            engines=_engines(fdm),
        )
        beta_max = 0.5
    else:
        tr = _trim_or_refuse(truth, config, jsbsim_tried=truth.aircraft not in _FLOWN_TRIM)
        fdm = _load(truth.aircraft)
        _set_ic(
            fdm,
            altitude=u.altitude,
            airspeed=u.airspeed,
            psi=psi,
            wind=wind,
            alpha=tr.alpha,
            beta=tr.beta,
            theta=tr.theta,
            phi=tr.phi,
        )
        fdm["atmosphere/randomseed"] = seed
        n_eng = _engines(fdm)
        fdm["fcs/elevator-cmd-norm"] = tr.elevator
        fdm["fcs/aileron-cmd-norm"] = tr.aileron
        fdm["fcs/rudder-cmd-norm"] = tr.rudder
        with _quiet():
            fdm.run_ic()
            _start_engines(fdm, n_eng)
            _spin_up(fdm, tr.throttle, n_eng)
        fdm.set_sim_time(0.0)
        fl = _Flight(
            fdm,
            truth.autopilot,
            gravity=u.gravity,
            altitude=u.altitude,
            airspeed=u.airspeed,
            x=x,
            y=y,
            psi=psi,
            engines=n_eng,
        )
        fl.throttle0, fl.theta0 = tr.throttle, tr.theta
        fl.elev0, fl.ail0, fl.rud0 = tr.elevator, tr.aileron, tr.rudder_base
        beta_max = abs(math.degrees(tr.beta)) + 0.5
    got = (fdm["atmosphere/wind-east-fps"] * FT, fdm["atmosphere/wind-north-fps"] * FT)
    vt, beta = fdm["velocities/vt-fps"] * FT, fdm["aero/beta-deg"]
    if (
        abs(got[0] - w1) > 1e-6
        or abs(got[1] - w2) > 1e-6
        or abs(vt - u.airspeed) > 0.01
        or abs(beta) > beta_max
    ):
        raise RuntimeError(
            f"JSBSim: trimmed with wind {got} m/s (set {wind}), airspeed "
            f"{vt:.3f} m/s (set {u.airspeed:g}), sideslip {beta:.2f} deg"
        )
    if truth.turbulence_w20 > 0:
        fdm["atmosphere/turb-type"] = 3
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = truth.turbulence_w20 / FT
        fdm["atmosphere/turbulence/milspec/severity"] = 3
    return fl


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
            _trimmed_flight(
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
    f = _trimmed_flight(truth, config, x=0.0, y=0.0, psi=psi, wind=wind, seed=seed)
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
