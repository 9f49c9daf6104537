"""The paper's models from Python: config-aware, vectorized wrappers over ``uavtrack._core``.

Units are SI (m, s, rad, m/s) unless a name ends in ``_deg``. State layouts:
UAV (x m, y m, ψ_a rad, φ rad); target (x m, y m, ψ_g rad, v m/s);
ζ = (ζ1 m, ζ2 m, ζ3 rad, ζ4 rad, ζ5 m/s) (eqs 9–10).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import _core
from uavtrack._utils.checks import check_seed
from uavtrack.exceptions import ConfigError

if TYPE_CHECKING:
    from uavtrack.config import Config

Array = NDArray[np.float64]

__all__ = [
    "apparent_target",
    "cost",
    "cost_terms",
    "line_of_sight",
    "relative_state",
    "relative_wind_direction",
    "roll_library",
    "sample_target",
    "sample_uav",
    "target_actions",
    "target_params",
    "target_step",
    "turn_rate_std",
    "uav_actions",
    "uav_step",
]


def as_rows(x: ArrayLike, k: int, name: str) -> Array:
    """``x`` as a finite float64 (N, k) array (a single row (k,) is accepted), or ValueError."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: cannot be read as a float array ({e})") from None
    if a.ndim == 1 and a.shape[0] == k:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != k:
        raise ValueError(f"{name}: shape {a.shape}; expected (N, {k}) or ({k},)")
    if not np.all(np.isfinite(a)):
        bad = int(np.argwhere(~np.isfinite(a))[0][0])
        raise ValueError(f"{name}: row {bad} holds NaN or infinity; expected finite values")
    return np.ascontiguousarray(a)


def as_vector(x: ArrayLike, name: str, n: int | None = None) -> Array:
    """``x`` as a finite float64 1-D array (a scalar is broadcast to ``n``), or ValueError."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: cannot be read as a float array ({e})") from None
    if a.ndim == 0:
        a = np.full(1 if n is None else n, float(a))
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = "(N,)" if n is None else f"({n},)"
        raise ValueError(f"{name}: shape {a.shape}; expected {want}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: holds NaN or infinity; expected finite values")
    return np.ascontiguousarray(a)


def relative_state(uav: ArrayLike, target: ArrayLike) -> Array:
    """Eqs (9)–(10): ζ (N, 5) from UAV states (N, 4) and target states (N, 4)."""
    return _core.relative_state(as_rows(uav, 4, "uav"), as_rows(target, 4, "target"))


def apparent_target(
    psi_g: ArrayLike, v: ArrayLike, wind: tuple[float, float] = (0.0, 0.0)
) -> tuple[Array, Array]:
    """Eqs (28)–(29): apparent target heading (rad) and speed (m/s) in wind (w1, w2) m/s."""
    p = as_vector(psi_g, "psi_g")
    w = as_vector(wind, "wind", 2)
    return _core.apparent_target(p, as_vector(v, "v", p.shape[0]), (float(w[0]), float(w[1])))


def relative_wind_direction(psi_g: ArrayLike, wind: tuple[float, float]) -> Array:
    """ζ6 (rad, [0, 2π)): the direction wind (w1, w2) m/s blows to, ψ_w = atan2(w2, w1),
    relative to the target's heading ψ_g (rad), the frame of eqs (9)–(10) (issue 27). A calm
    estimate (w = 0) has no direction: ζ6 = −ψ_g wrapped, as atan2(0, 0) = 0 gives."""
    p = as_vector(psi_g, "psi_g")
    w = as_vector(wind, "wind", 2)
    return np.mod(math.atan2(float(w[1]), float(w[0])) - p, 2.0 * math.pi)


def line_of_sight(zeta: ArrayLike, altitude: float) -> tuple[Array, Array, Array]:
    """Azimuth ϑ (rad, [−π, π)), elevation φ_el (rad) and planar distance ρ (m) of ζ (N, 5)."""
    return _core.line_of_sight(as_rows(zeta, 5, "zeta"), float(altitude))


def cost_params(config: Config) -> dict[str, float]:
    """The cost parameters of eqs (11)–(12) as the Rust layer takes them (angles in rad, the
    altitude in m, the weights λ1–λ3 as configured)."""
    c = config.cost
    return {
        "azimuth_lo": c.azimuth_lo,
        "azimuth_hi": c.azimuth_hi,
        "lambda1": c.lambda1,
        "lambda2": c.lambda2,
        "lambda3": c.lambda3,
        "elevation_ref": c.elevation_ref,
        "altitude": config.uav.altitude,
    }


def cost_terms(zeta: ArrayLike, config: Config) -> dict[str, Array]:
    """Eqs (11)–(12): g and its terms g1 (azimuth), g2 (elevation), g3 (distance) for ζ (N, 5)."""
    t = _core.cost_terms(as_rows(zeta, 5, "zeta"), cost_params(config))
    return {"g": t[:, 0], "g1": t[:, 1], "g2": t[:, 2], "g3": t[:, 3]}


def cost(zeta: ArrayLike, config: Config) -> Array:
    """Eq. (11): g(ζ) for ζ (N, 5)."""
    return cost_terms(zeta, config)["g"]


def azimuth_penalty(azimuth: ArrayLike, config: Config) -> Array:
    """Eq. (12), first line: g1(ϑ) for azimuths ϑ (rad)."""
    c = config.cost
    return _core.azimuth_penalty(
        as_vector(azimuth, "azimuth"), c.azimuth_lo, c.azimuth_hi, c.lambda1
    )


def uav_step(states: ArrayLike, commands: ArrayLike, config: Config) -> Array:
    """Eq. (1), first-order roll, one zero-order hold of T s: UAV states (N, 4) → (N, 4)."""
    s = as_rows(states, 4, "states")
    u = config.uav
    return _core.uav_step(
        s,
        as_vector(commands, "commands", s.shape[0]),
        airspeed=u.airspeed,
        gravity=u.gravity,
        roll_rate=u.roll_rate,
        period=config.solver.period,
    )


def uav_actions(roll: float, config: Config) -> Array:
    """Eq. (3): U(φ) = {r, r ± Δ} ∩ C (rad) for the current roll φ (rad) on C."""
    u = config.uav
    return np.array(_core.uav_action_set(float(roll), list(u.roll_commands), u.roll_step))


def target_step(states: ArrayLike, omega: ArrayLike, accel: ArrayLike, config: Config) -> Array:
    """Eq. (4), one zero-order hold of T s with (ω rad/s, a m/s²): target states (N, 4) → (N, 4)."""
    s = as_rows(states, 4, "states")
    n = s.shape[0]
    return _core.target_step(
        s,
        as_vector(omega, "omega", n),
        as_vector(accel, "accel", n),
        period=config.solver.period,
        max_speed=config.target.max_speed,
    )


def target_actions(v: float, config: Config) -> Array:
    """Eqs (5)–(7): D(v) as (M, 2) rows of (ω rad/s, a m/s²); M is 2 at v ∈ {0, v̄}, else 9."""
    t = config.target
    return _core.target_action_set(
        float(v), max_speed=t.max_speed, max_accel=t.max_accel, max_turn_rate=t.max_turn_rate
    )


def target_params(config: Config) -> dict[str, float]:
    """The stochastic target's parameters (Table 4) in the form ``_core`` takes."""
    t = config.target
    return {
        "accel_std": t.accel_std,
        "max_speed": t.max_speed,
        "sigma_bar": t.turn_rate_peak_std,
        "sigma_f": t.turn_rate_final_std,
        "nu1": t.window_nu1,
        "nu2": t.window_nu2,
        "min_turn_radius": t.min_turn_radius,
    }


def turn_rate_std(nu: ArrayLike, config: Config) -> Array:
    """Section 3.3: the turn-rate standard deviation h(ν) (rad/s) at normalized speeds ν = v/v̄."""
    return _core.turn_rate_std(as_vector(nu, "nu"), target_params(config))


def sample_target(
    speeds: ArrayLike, config: Config, *, seed: int | None = None, threads: int | None = None
) -> dict[str, Array]:
    """Section 3.3: one stochastic target transition per initial speed (m/s).

    Returns (N,) arrays: ``dx``, ``dy`` (m, in the target's initial frame), ``dpsi`` (rad),
    ``v_next`` (m/s), ``accel`` (m/s²), ``turn_rate_raw`` and ``turn_rate`` (rad/s, before and
    after the minimum-turn-radius saturation). Same seed ⇒ same samples, whatever ``threads``.
    """
    return _core.sample_target(
        as_vector(speeds, "speeds"),
        target_params(config),
        period=config.solver.period,
        seed=config.seed if seed is None else check_seed(seed),
        threads=threads,
    )


def roll_library(config: Config, *, seed: int | None = None) -> _core.RollLibrary:
    """The roll-response library Φ(φ0, r) of Section 3.2 (our reconstruction, PAPER_NOTES.md).

    Measured responses from ``[uav.roll_response] csv_path`` when ``source = "csv"``, otherwise
    generated from the randomized second-order roll model with the given (or config) seed.
    """
    r = config.roll_response
    commands = list(config.uav.roll_commands)
    if r.source == "csv":
        if r.csv_file is None or not r.csv_file.is_file():
            # A policy file's stored config keeps a CSV that is gone (config._stored_config).
            raise ConfigError(
                f"{config.source}: uav.roll_response.csv_path = {r.csv_path!r}: no such file; "
                "expected the roll-response CSV this config was solved with (solving and "
                "`uavtrack verify` read it; flying, querying and exporting a solved policy "
                "do not): copy it there, or give a config whose csv_path names it",
                source=config.source,
                key="uav.roll_response.csv_path",
            )
        return _core.RollLibrary.from_csv(
            r.csv_file, commands, delta=config.uav.roll_step, period=config.solver.period, dt=r.dt
        )
    return _core.RollLibrary.generate(
        commands,
        delta=config.uav.roll_step,
        period=config.solver.period,
        natural_frequency=tuple(r.natural_frequency),
        damping=tuple(r.damping),
        dead_time=tuple(r.dead_time),
        noise_std=r.noise_std,
        noise_tau=r.noise_tau,
        library_size=r.library_size,
        dt=r.dt,
        seed=config.seed if seed is None else check_seed(seed),
    )


def sample_uav(
    roll_deg: float,
    command_deg: float,
    config: Config,
    *,
    n: int,
    seed: int | None = None,
    library: _core.RollLibrary | None = None,
    threads: int | None = None,
) -> dict[str, Array]:
    """Section 3.2: ``n`` stochastic UAV transitions from roll ``roll_deg`` under ``command_deg``
    (the data first, then the config, as :func:`sample_target`).

    Both must be on the roll set C and the command in U(roll). Returns (n,) arrays ``dx``, ``dy``
    (m, forward and left in the UAV's initial frame), ``dpsi`` (rad), ``roll_end`` (rad) and
    ``airspeed`` (m/s).
    """
    c = np.asarray(config.uav.roll_commands_deg, dtype=np.float64)

    def index(value: float, name: str) -> int:
        hits = np.flatnonzero(np.abs(c - value) < 1e-9)
        if hits.size == 0:
            raise ValueError(f"{name} = {value!r}: expected a roll command of C {list(c)} (deg)")
        return int(hits[0])

    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n = {n!r}: expected an integer >= 1")
    lib = roll_library(config) if library is None else library
    return lib.sample(
        index(roll_deg, "roll_deg"),
        index(command_deg, "command_deg"),
        int(n),
        airspeed_mean=config.uav.airspeed,
        airspeed_std=config.uav.airspeed_std,
        gravity=config.uav.gravity,
        seed=config.seed if seed is None else check_seed(seed),
        threads=threads,
    )
