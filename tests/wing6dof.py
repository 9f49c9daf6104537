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
- the propeller's torque reaction, Q = P/Ω (the power the disk absorbs over its speed), and its
  gyroscopic moment are included (the book's Zagi has k_Tp = 0, no torque).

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
from scipy.integrate import solve_ivp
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


def forces_moments(
    z: Zagi, x: Array, de: float, da: float, u_wake: float, rho: float, g: float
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
    fy_aero = qbar * z.S * (z.CYb * beta + z.CYp * bv * p + z.CYr * bv * r + z.CYda * da)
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
    en = qbar * z.S * z.b * (z.Cnb * beta + z.Cnp * bv * p + z.Cnr * bv * r + z.Cnda * da)
    # The propeller: its torque reaction −P/Ω on the airframe (a clockwise prop seen from
    # behind rolls the airframe left) and the gyroscopic moment −ω × h of its spin h.
    hx = z.prop_ixx * omega
    torque = -power / omega if omega > 0 else 0.0
    mom = np.array([ell + torque, em - r * hx, en + q * hx])
    return f, mom


def derivatives(z: Zagi, x: Array, de: float, da: float, u_wake: float, rho: float, g: float):
    """Eqs (3.14)-(3.17): ẋ of the 12-state flat-earth rigid body."""
    f, (ell, em, en) = forces_moments(z, x, de, da, u_wake, rho, g)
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
) -> Array:
    """The state at times ``t`` (s) from ``x0``, the inputs (δe, δa rad; u m/s) given at ``t``
    and interpolated linearly between (RK45, rtol 1e-9)."""

    def rhs(s: float, x: Array) -> Array:
        return derivatives(
            z, x, np.interp(s, t, de), np.interp(s, t, da), np.interp(s, t, u_wake), rho, g
        )

    sol = solve_ivp(rhs, (t[0], t[-1]), x0, t_eval=t, rtol=1e-9, atol=1e-9, max_step=0.01)
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y.T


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
