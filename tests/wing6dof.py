"""An independent 6-DOF model of the Zagi flying wing, for checking the JSBSim aircraft that
uavtrack ships (``python/uavtrack/aircraft/zagi``): the textbook's equations in numpy/scipy,
written from the book and not from the XML.

Source: R. W. Beard and T. W. McLain, *Small Unmanned Aircraft: Theory and Practice*, Princeton
University Press, 2012. Equations of motion: eqs (3.14)-(3.17) (flat earth, body frame, the
Γ-coefficients of Section 3.3); forces and moments: eqs (4.18)-(4.20) with the lift and drag of
eqs (4.9)-(4.11) (the blended post-stall lift of eq. 4.9 and the quadratic drag polar of 4.11);
the Zagi's figures: Appendix E (the "Zagi flying wing" tables). Units: SI (m, kg, s, rad, N).

Where the model departs from the book, the same departure is in the XML (each one is argued
there, in ``zagi.xml``'s header):

- the elevon drag term C_Dδe·δe is taken as C_Dδe·|δe| (the signed term gives the trimmed wing a
  negative drag);
- k_motor = 30 m/s instead of 20 (with 20 the wing cannot fly 18 m/s);
- the thrust law T = ½ρS_prop C_prop((k_motor δt)² − V²) takes V as the air velocity along the
  propeller's axis, u_r (the book: V_a), since that is the inflow of a propeller disk;
- the propeller's torque reaction, Q = P_m/Ω (the motor's power over the propeller's speed),
  and its gyroscopic moment −ω × h are included (the book's Zagi has k_Tp = 0, no torque);
- two winglets (ours): with the book's C_nβ = −0.0004 a wing whose roll is held diverges in yaw,
  so the XML adds fins whose side force and yaw moment the standard fin estimate gives
  (C_Yβ,w = −a_v S_v/S, C_nβ,w = a_v S_v l_v/(S b), C_Yr,w = 2 a_v S_v l_v/(S b),
  C_nr,w = −2 a_v S_v l_v²/(S b²), a_v = 1.5/rad, S_v = 0.02 m², l_v = 0.25 m).

The propeller's wake speed u (m/s) is an input: ``k_motor·δt`` in steady state (the book's
model), or the wake speed of JSBSim's spinning propeller when replaying a JSBSim run, so that
the comparison is of the airframe, not of the rotor's spin-up.

``python tests/wing6dof.py`` prints the trims at several airspeeds and bank angles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import fsolve

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Zagi:
    """The Zagi's figures (Beard & McLain 2012, Appendix E), and ours where marked."""

    m: float = 1.56  # kg
    Jx: float = 0.1147  # kg·m²
    Jy: float = 0.0576
    Jz: float = 0.1712
    Jxz: float = 0.0015  # ∫xz dm
    S: float = 0.2589  # m²
    b: float = 1.4224  # m
    c: float = 0.3302  # m
    S_prop: float = 0.0314  # m²
    C_prop: float = 1.0
    k_motor: float = 30.0  # m/s (ours: the book's 20 cannot fly 18 m/s)
    e: float = 0.9
    CL0: float = 0.09167
    CLa: float = 3.5016
    CLq: float = 2.8932
    CLde: float = 0.2724
    CDq: float = 0.0
    CDde: float = 0.3045
    CDp: float = 0.0254
    Cm0: float = -0.02338
    Cma: float = -0.5675
    Cmq: float = -1.3990
    Cmde: float = -0.3254
    M: float = 50.0
    alpha0: float = 0.4712  # rad
    CYb: float = -0.07359
    CYp: float = 0.0
    CYr: float = 0.0
    CYda: float = 0.0
    Clb: float = -0.02854
    Clp: float = -0.3209
    Clr: float = 0.03066
    Clda: float = 0.1682
    Cnb: float = -0.00040
    Cnp: float = -0.01297
    Cnr: float = -0.00434
    Cnda: float = -0.00328
    # The winglets (ours; zagi.xml, design note 5).
    CYb_w: float = -0.11587
    Cnb_w: float = 0.020366
    CYr_w: float = 0.040732
    Cnr_w: float = -0.007159
    # The propeller (ours; zagi_prop.xml): an actuator disk of area S_prop whose wake speed is
    # kappa·n·D, n in rev/s; its spin axis is body x, turning clockwise seen from behind.
    prop_kappa: float = 0.6
    prop_ixx: float = 4.0e-5  # kg·m²

    @property
    def AR(self) -> float:
        return self.b**2 / self.S

    @property
    def prop_diameter(self) -> float:
        return 2.0 * math.sqrt(self.S_prop / math.pi)


def lift_coefficient(z: Zagi, alpha: float) -> float:
    """Eq. (4.9): linear lift blended into a flat plate's past α0, with the blend σ of (4.10)."""
    a, M, a0 = alpha, z.M, z.alpha0
    sig = (1 + math.exp(-M * (a - a0)) + math.exp(M * (a + a0))) / (
        (1 + math.exp(-M * (a - a0))) * (1 + math.exp(M * (a + a0)))
    )
    flat = 2.0 * math.copysign(1.0, a) * math.sin(a) ** 2 * math.cos(a)
    return (1 - sig) * (z.CL0 + z.CLa * a) + sig * flat


def drag_coefficient(z: Zagi, alpha: float) -> float:
    """Eq. (4.11): C_D(α) = C_Dp + (C_L0 + C_Lα·α)²/(π e AR)."""
    return z.CDp + (z.CL0 + z.CLa * alpha) ** 2 / (math.pi * z.e * z.AR)


def propeller(z: Zagi, rho: float, u_wake: float, u_r: float) -> tuple[float, float, float]:
    """Thrust T (N) of the book's law on the axial inflow u_r, the power P (W) the actuator disk
    absorbs, P = T·(u + u_r)/2, and its spin rate Ω = 2π u/(κD) (rad/s)."""
    t = 0.5 * rho * z.S_prop * z.C_prop * (u_wake**2 - u_r**2)
    p = t * (u_wake + u_r) / 2.0
    omega = 2.0 * math.pi * u_wake / (z.prop_kappa * z.prop_diameter)
    return t, p, omega


def motor_power(z: Zagi, rho: float, throttle: float, u_r: float) -> float:
    """The motor's power (W): what the disk needs for the book's thrust at u = k_motor·δt,
    P = ½ρS_prop C_prop(u² − u_r²)(u + u_r)/2, no less than 0 (zagi.xml's "Motor" channel)."""
    u = z.k_motor * min(max(throttle, 0.0), 1.0)
    return max(0.0, 0.25 * rho * z.S_prop * z.C_prop * (u * u - u_r * u_r) * (u + u_r))


def forces_moments(
    z: Zagi,
    x: Array,
    de: float,
    da: float,
    u_wake: float,
    rho: float,
    g: float,
    throttle: float | None = None,
) -> tuple[Array, Array]:
    """Eqs (4.18)-(4.20): body-frame force (N) and moment (N·m) at state ``x`` (12: pn, pe, pd,
    u, v, w, φ, θ, ψ, p, q, r) in still air, with elevator δe and aileron δa (rad)."""
    u, v, w = x[3:6]
    phi, th = x[6], x[7]
    p, q, r = x[9:12]
    va = math.sqrt(u * u + v * v + w * w)
    alpha = math.atan2(w, u)
    beta = math.asin(v / va)
    qbar = 0.5 * rho * va * va
    cl = lift_coefficient(z, alpha) + z.CLq * z.c * q / (2 * va) + z.CLde * de
    cd = drag_coefficient(z, alpha) + z.CDq * z.c * q / (2 * va) + z.CDde * abs(de)
    lift, drag = qbar * z.S * cl, qbar * z.S * cd
    ca, sa = math.cos(alpha), math.sin(alpha)
    bv = z.b / (2 * va)
    fy_aero = (
        qbar
        * z.S
        * ((z.CYb + z.CYb_w) * beta + z.CYp * bv * p + (z.CYr + z.CYr_w) * bv * r + z.CYda * da)
    )
    thrust, power, omega = propeller(z, rho, u_wake, u)
    mg = z.m * g
    f = np.array(
        [
            -mg * math.sin(th) - drag * ca + lift * sa + thrust,
            mg * math.cos(th) * math.sin(phi) + fy_aero,
            mg * math.cos(th) * math.cos(phi) - drag * sa - lift * ca,
        ]
    )
    ell = qbar * z.S * z.b * (z.Clb * beta + z.Clp * bv * p + z.Clr * bv * r + z.Clda * da)
    em = qbar * z.S * z.c * (z.Cm0 + z.Cma * alpha + z.Cmq * z.c * q / (2 * va) + z.Cmde * de)
    en = (
        qbar
        * z.S
        * z.b
        * ((z.Cnb + z.Cnb_w) * beta + z.Cnp * bv * p + (z.Cnr + z.Cnr_w) * bv * r + z.Cnda * da)
    )
    # The propeller: the motor's torque reaction −P_m/Ω on the airframe (a propeller turning
    # clockwise seen from behind rolls it left; in steady state P_m is the disk's power; with
    # ``throttle``, the motor's: motor_power) and the gyroscopic moment −ω × h of its spin h.
    if throttle is not None:
        power = motor_power(z, rho, throttle, u)
    hx = z.prop_ixx * omega
    torque = -power / omega if omega > 0 else 0.0
    mom = np.array([ell + torque, em - r * hx, en + q * hx])
    return f, mom


def derivatives(
    z: Zagi,
    x: Array,
    de: float,
    da: float,
    u_wake: float,
    rho: float,
    g: float,
    throttle: float | None = None,
) -> Array:
    """Eqs (3.14)-(3.17): ẋ of the 12-state flat-earth rigid body."""
    f, (ell, em, en) = forces_moments(z, x, de, da, u_wake, rho, g, throttle)
    u, v, w, phi, th, psi, p, q, r = x[3:12]
    cph, sph, cth, sth = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
    cps, sps = math.cos(psi), math.sin(psi)
    rot = np.array(
        [
            [cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps],
            [cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps],
            [-sth, sph * cth, cph * cth],
        ]
    )
    pos = rot @ np.array([u, v, w])
    vel = np.array([r * v - q * w, p * w - r * u, q * u - p * v]) + f / z.m
    att = np.array(
        [
            p + q * sph * math.tan(th) + r * cph * math.tan(th),
            q * cph - r * sph,
            (q * sph + r * cph) / cth,
        ]
    )
    jx, jy, jz, jxz = z.Jx, z.Jy, z.Jz, z.Jxz
    gam = jx * jz - jxz**2
    g1 = jxz * (jx - jy + jz) / gam
    g2 = (jz * (jz - jy) + jxz**2) / gam
    g3, g4 = jz / gam, jxz / gam
    g5, g6 = (jz - jx) / jy, jxz / jy
    g7 = ((jx - jy) * jx + jxz**2) / gam
    g8 = jx / gam
    rates = np.array(
        [
            g1 * p * q - g2 * q * r + g3 * ell + g4 * en,
            g5 * p * r - g6 * (p * p - r * r) + em / jy,
            g7 * p * q - g1 * q * r + g4 * ell + g8 * en,
        ]
    )
    return np.concatenate([pos, vel, att, rates])


@dataclass(frozen=True)
class Trim:
    """A steady level turn (straight at φ = 0): angles in rad, δt the throttle (u = k δt),
    turn rate ψ̇ (rad/s, > 0 clockwise seen from above, i.e. turning right)."""

    airspeed: float
    phi: float
    alpha: float
    beta: float
    theta: float
    de: float
    da: float
    throttle: float
    turn_rate: float

    def state(self) -> Array:
        """The 12-state at the origin, heading north."""
        va, a, b = self.airspeed, self.alpha, self.beta
        u, v, w = va * math.cos(a) * math.cos(b), va * math.sin(b), va * math.sin(a) * math.cos(b)
        om, th, ph = self.turn_rate, self.theta, self.phi
        p, q, r = (
            -om * math.sin(th),
            om * math.sin(ph) * math.cos(th),
            om * math.cos(ph) * math.cos(th),
        )
        return np.array([0, 0, 0, u, v, w, ph, th, 0, p, q, r], dtype=float)


def trim(
    z: Zagi, airspeed: float, phi: float = 0.0, *, rho: float = 1.2250, g: float = 9.81
) -> Trim:
    """The steady level turn at ``airspeed`` (m/s) and bank ``phi`` (rad): the seven unknowns
    (α, β, θ, δe, δa, δt, ψ̇) from u̇ = v̇ = ẇ = ṗ = q̇ = ṙ = 0 and a level path."""

    def make(y: Array) -> Trim:
        a, b, th, de, da, dt, om = y
        return Trim(airspeed, phi, a, b, th, de, da, dt, om)

    def res(y: Array) -> Array:
        t = make(y)
        x = t.state()
        d = derivatives(z, x, t.de, t.da, z.k_motor * t.throttle, rho, g)
        return np.concatenate([d[3:6], d[9:12], [d[2]]])

    om0 = g * math.tan(phi) / airspeed
    y, _info, ok, msg = fsolve(
        res, [0.06, 0.0, 0.06, -0.2, 0.0, 0.6, om0], full_output=True, xtol=1e-12
    )
    if ok != 1 or np.abs(res(y)).max() > 1e-8:
        raise ValueError(f"no trim at {airspeed} m/s, bank {math.degrees(phi):g} deg: {msg}")
    return make(y)


def simulate(
    z: Zagi,
    x0: Array,
    t: Array,
    de: Array,
    da: Array,
    u_wake: Array,
    *,
    rho: float,
    g: float,
    throttle: Array | None = None,
    substeps: int = 4,
) -> Array:
    """The state at the times ``t`` (s, evenly spaced) from ``x0``, the inputs (δe, δa rad;
    u m/s) held over each interval [t_k, t_k+1) (as JSBSim holds them over a step): classical
    fourth-order Runge-Kutta on ``substeps`` steps per interval."""
    out = np.empty((len(t), 12))
    out[0] = x = np.asarray(x0, dtype=float)
    for k in range(len(t) - 1):
        h = (t[k + 1] - t[k]) / substeps
        args = (de[k], da[k], u_wake[k], rho, g, None if throttle is None else throttle[k])
        for _ in range(substeps):
            k1 = derivatives(z, x, *args)
            k2 = derivatives(z, x + 0.5 * h * k1, *args)
            k3 = derivatives(z, x + 0.5 * h * k2, *args)
            k4 = derivatives(z, x + h * k3, *args)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = x
    return out


if __name__ == "__main__":
    z = Zagi()
    print("airspeed bank | alpha beta theta (deg) | de da (deg) | throttle | turn (deg/s)")
    for va in (14.0, 16.0, 18.0, 20.0, 22.0):
        for ph in (0.0, 15.0, 30.0):
            tr = trim(z, va, math.radians(ph), rho=1.2052)
            print(
                f"{va:5.1f} {ph:4.0f} | {math.degrees(tr.alpha):6.2f} {math.degrees(tr.beta):6.2f} "
                f"{math.degrees(tr.theta):6.2f} | {math.degrees(tr.de):7.2f} "
                f"{math.degrees(tr.da):6.2f} | {tr.throttle:6.3f} | "
                f"{math.degrees(tr.turn_rate):6.2f}"
            )


# ------------------------------------------------------------------------------------------------
# The JSBSim side of the check: the shipped aircraft flown by uavtrack (imported here only).

FT = 0.3048
OMEGA_EARTH = 7.292115e-5  # rad/s
R_EQUATOR = 6378137.0  # m


def jsbsim_environment(fdm) -> tuple[float, float]:
    """(ρ kg/m³, g m/s²) where JSBSim flies: its density and its gravity less the centrifugal
    acceleration of the Earth's rotation at the equator (the flat-earth model's g)."""
    rho = fdm["atmosphere/rho-slugs_ft3"] * 515.378818
    h = fdm["position/h-sl-ft"] * FT
    return rho, fdm["accelerations/gravity-ft_sec2"] * FT - OMEGA_EARTH**2 * (R_EQUATOR + h)


def jsbsim_turn(airspeed: float, bank_deg: float, seconds: float = 60.0) -> tuple[dict, object]:
    """The JSBSim wing held by uavtrack's autopilot at ``bank_deg`` for ``seconds`` in calm air
    at ``airspeed``, 170 m: the means over the last 10 s of α, β, θ, φ (rad), δe, δa (rad, the
    elevons' mix), the throttle, the turn rate ψ̇ (rad/s) and the height and airspeed (m,
    m/s), and the fdm."""
    from uavtrack import sim
    from uavtrack.config import load_preset
    from uavtrack.sim import jsbsim

    cfg = load_preset("quick-stochastic").with_overrides(
        {"uav": {"airspeed": airspeed}, "grid": {"speed": {"start": 0, "stop": 12, "step": 3}}}
    )
    truth = sim.JSBSimTruth(aircraft="zagi", turbulence_w20=0.0)
    fl = jsbsim._trimmed_flight(truth, cfg, x=0.0, y=0.0, psi=math.pi / 2, wind=(0.0, 0.0), seed=1)
    fl.command = math.radians(bank_deg)
    f = fl.fdm
    fl.run(round((seconds - 10.0) * 120))
    rows = []
    for _ in range(10 * 120):
        fl.run(1)
        rows.append(
            [
                f["aero/alpha-rad"],
                f["aero/beta-rad"],
                f["attitude/theta-rad"],
                f["attitude/phi-rad"],
                f["fcs/zagi/elevator-rad"],
                f["fcs/zagi/aileron-rad"],
                f["fcs/throttle-cmd-norm"],
                f["velocities/psidot-rad_sec"],
                f["position/h-agl-ft"] * FT,
                f["velocities/vt-fps"] * FT,
            ]
        )
    m = np.mean(rows, axis=0)
    keys = ("alpha", "beta", "theta", "phi", "de", "da", "throttle", "turn_rate", "h", "v")
    return dict(zip(keys, m.tolist(), strict=True)), f


def compare_trims(airspeed: float, bank_deg: float, z: Zagi | None = None) -> dict[str, float]:
    """JSBSim − 6-DOF in a steady level turn (straight at 0°): the differences of α, β, θ, δe,
    δa (deg), the throttle and the turn rate (deg/s)."""
    z = Zagi() if z is None else z
    j, f = jsbsim_turn(airspeed, bank_deg)
    rho, g = jsbsim_environment(f)
    t = trim(z, airspeed, j["phi"], rho=rho, g=g)
    d = {
        "alpha": math.degrees(j["alpha"] - t.alpha),
        "beta": math.degrees(j["beta"] - t.beta),
        "theta": math.degrees(j["theta"] - t.theta),
        "de": math.degrees(j["de"] - t.de),
        "da": math.degrees(j["da"] - t.da),
        "throttle": j["throttle"] - t.throttle,
        "turn_rate": math.degrees(j["turn_rate"] - t.turn_rate),
    }
    return d


def jsbsim_steps(airspeed: float = 18.0, rate_hz: int = 120) -> dict[str, Array]:
    """From the trimmed straight flight of the JSBSim wing at ``airspeed``, the autopilot off
    and the trim's commands held: an elevator step of +0.05 (normalized, 1.2° of δe) from 0.5
    to 1.5 s, an aileron doublet of ±0.05 (1.2° of δa) from 2.0 to 3.0 s and a throttle step of
    −0.1 from 3.5 to 5 s; 6 s at every FDM step: t, the 12-state (NED m, body m/s, rad,
    rad/s), δe, δa (rad) and the propeller's wake speed u = κ n D (m/s)."""
    from uavtrack import sim
    from uavtrack.config import load_preset
    from uavtrack.sim import jsbsim

    cfg = load_preset("quick-stochastic").with_overrides(
        {"uav": {"airspeed": airspeed}, "grid": {"speed": {"start": 0, "stop": 12, "step": 3}}}
    )
    truth = sim.JSBSimTruth(aircraft="zagi", turbulence_w20=0.0)
    fl = jsbsim._trimmed_flight(truth, cfg, x=0.0, y=0.0, psi=math.pi / 2, wind=(0.0, 0.0), seed=1)
    f = fl.fdm
    f.set_dt(1.0 / rate_hz)
    e0, a0, t0 = (f[f"fcs/{c}-cmd-norm"] for c in ("elevator", "aileron", "throttle"))
    z = Zagi()
    n0 = (
        f["position/from-start-neu-n-ft"],
        f["position/from-start-neu-e-ft"],
        f["position/h-sl-ft"],
    )
    rows = []
    for k in range(6 * rate_hz + 1):
        t = k / rate_hz
        rows.append(
            [
                t,
                (f["position/from-start-neu-n-ft"] - n0[0]) * FT,
                (f["position/from-start-neu-e-ft"] - n0[1]) * FT,
                -(f["position/h-sl-ft"] - n0[2]) * FT,
                f["velocities/u-fps"] * FT,
                f["velocities/v-fps"] * FT,
                f["velocities/w-fps"] * FT,
                f["attitude/phi-rad"],
                f["attitude/theta-rad"],
                f["attitude/psi-rad"],
                f["velocities/p-rad_sec"],
                f["velocities/q-rad_sec"],
                f["velocities/r-rad_sec"],
                # the propeller's speed in the step to come (JSBSim updates it after the
                # step's thrust)
                f["propulsion/engine/propeller-rpm"] / 60 * z.prop_kappa * z.prop_diameter,
            ]
        )
        f["fcs/elevator-cmd-norm"] = e0 + (0.05 if 0.5 <= t < 1.5 else 0.0)
        f["fcs/aileron-cmd-norm"] = a0 + (0.05 if 2.0 <= t < 2.5 else -0.05 if 2.5 <= t < 3 else 0)
        f["fcs/throttle-cmd-norm"] = t0 - (0.1 if 3.5 <= t < 5.0 else 0.0)
        f.run()
        # the surfaces that JSBSim's flight controls set at the start of that step
        rows[-1] += [
            f["fcs/zagi/elevator-rad"],
            f["fcs/zagi/aileron-rad"],
            f["fcs/throttle-cmd-norm"],
        ]
    a = np.array(rows)
    rho, g = jsbsim_environment(f)
    return {
        "t": a[:, 0],
        "x": a[:, 1:13],
        "de": a[:, 14],
        "da": a[:, 15],
        "u": a[:, 13],
        "throttle": a[:, 16],
        "rho": np.float64(rho),
        "g": np.float64(g),
    }


def compare_steps(z: Zagi | None = None) -> dict[str, float]:
    """The largest JSBSim − 6-DOF differences over :func:`jsbsim_steps`' 6 s, the 6-DOF fed
    JSBSim's surface positions and propeller speed from JSBSim's initial state: attitude φ,
    θ, ψ (deg), rates p, q, r (deg/s), airspeed (m/s), α, β (deg) and height (m)."""
    z = Zagi() if z is None else z
    j = jsbsim_steps()
    x6 = simulate(
        z,
        j["x"][0],
        j["t"],
        j["de"],
        j["da"],
        j["u"],
        rho=float(j["rho"]),
        g=float(j["g"]),
        throttle=j["throttle"],
    )
    xj = j["x"]

    def air(x: Array) -> tuple[Array, Array, Array]:
        va = np.linalg.norm(x[:, 3:6], axis=1)
        return va, np.arctan2(x[:, 5], x[:, 3]), np.arcsin(x[:, 4] / va)

    vj, aj, bj = air(xj)
    v6, a6, b6 = air(x6)
    dpsi = (xj[:, 8] - x6[:, 8] + math.pi) % (2 * math.pi) - math.pi
    return {
        "phi": float(np.degrees(np.abs(xj[:, 6] - x6[:, 6])).max()),
        "theta": float(np.degrees(np.abs(xj[:, 7] - x6[:, 7])).max()),
        "psi": float(np.degrees(np.abs(dpsi)).max()),
        "p": float(np.degrees(np.abs(xj[:, 9] - x6[:, 9])).max()),
        "q": float(np.degrees(np.abs(xj[:, 10] - x6[:, 10])).max()),
        "r": float(np.degrees(np.abs(xj[:, 11] - x6[:, 11])).max()),
        "airspeed": float(np.abs(vj - v6).max()),
        "alpha": float(np.degrees(np.abs(aj - a6)).max()),
        "beta": float(np.degrees(np.abs(bj - b6)).max()),
        "height": float(np.abs(xj[:, 2] - x6[:, 2]).max()),
        "range_phi": float(np.degrees(np.ptp(xj[:, 6]))),
        "range_q": float(np.degrees(np.ptp(xj[:, 10]))),
    }
