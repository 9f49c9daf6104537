"""A fit in configs: the fitted ``[target]`` keys as overrides (rounded as the written
section has them; :data:`PARTS`), a ``[grid] speed`` axis for the fitted v̄, a config with
the fit applied, and a config of the fitted model for sampling it. These are the bodies of
:class:`~uavtrack.identify.TargetFit`'s methods of the same names, documented there."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from uavtrack._utils.fields import check_arg, number
from uavtrack._utils.format import fmt_g
from uavtrack.config import DEFAULT_PRESET, Config, load_preset

if TYPE_CHECKING:
    from uavtrack.identify.fit import TargetFit

__all__ = ["PARTS"]

PARTS: dict[str, tuple[str, ...]] = {
    "all": (
        "max_speed",
        "accel_std",
        "turn_rate_peak_std",
        "turn_rate_final_std",
        "window_nu1",
        "window_nu2",
        "min_turn_radius",
    ),
    "speed": ("max_speed", "accel_std", "min_turn_radius"),
}
"""Which fitted ``[target]`` keys :meth:`TargetFit.to_toml` writes and :meth:`TargetFit.apply`
applies: ``all`` of Section 3.3, or only the ``speed`` model (v̄, σ_a and the turn-radius bound
ϱ), leaving the turn-rate window to the including config. On intersection traffic the window's
maximum-likelihood fit describes the tracks better but plans worse than a wider window (the
turns it makes rare are the ones that lose the target; docs/evaluation.md, "Against LGVF on
road traffic"), so ``speed`` is the part to take from such tracks."""

_TOML_DIGITS = 6  # significant digits of the values written (and applied)


def _round(x: float, digits: int = _TOML_DIGITS) -> float:
    return float(f"{x:.{digits}g}")


def _parts(parts: str) -> tuple[str, ...]:
    if parts not in PARTS:
        raise ValueError(f"parts = {parts!r}: expected one of {', '.join(map(repr, PARTS))}")
    return PARTS[parts]


def config_overrides(fit: TargetFit, parts: str = "all") -> dict[str, Any]:
    """:meth:`TargetFit.config_overrides`."""
    return _overrides(fit.values, parts)


def _overrides(exact: dict[str, float], parts: str = "all") -> dict[str, Any]:
    keys = _parts(parts)
    vals = {k: _round(v) for k, v in exact.items()}
    # Rounding must not break the constraints between keys.
    if not vals["turn_rate_final_std"] <= vals["turn_rate_peak_std"]:
        vals["turn_rate_final_std"] = exact["turn_rate_final_std"]
        vals["turn_rate_peak_std"] = exact["turn_rate_peak_std"]
    if not 0 < vals["window_nu1"] < vals["window_nu2"] < 1:
        vals["window_nu1"], vals["window_nu2"] = exact["window_nu1"], exact["window_nu2"]
    for k in ("max_speed", "min_turn_radius"):
        if not vals[k] > 0:
            vals[k] = exact[k]
    return {"target": {k: v for k, v in vals.items() if k in keys}}


def speed_axis(
    fit: TargetFit, step: float = 1.0, *, start: float = 0.0, below: float | None = None
) -> dict[str, float]:
    """:meth:`TargetFit.speed_axis`."""
    return _speed_axis(fit.values, step, start=start, below=below)


def _speed_axis(
    values: dict[str, float], step: float = 1.0, *, start: float = 0.0, below: float | None = None
) -> dict[str, float]:
    step = check_arg("step", step, number(gt=0, unit="m/s"))
    vbar = _overrides(values)["target"]["max_speed"]
    k = math.floor((vbar - start) / step + 1e-9)
    if below is not None:
        while k > 0 and start + k * step >= below:
            k -= 1
    return {"start": float(start), "stop": float(start + max(k, 0) * step), "step": float(step)}


def apply(fit: TargetFit, config: Config, parts: str = "all") -> Config:
    """:meth:`TargetFit.apply` (``fit`` applied to ``config``)."""
    if not math.isclose(config.solver.period, fit.period, rel_tol=1e-9):
        raise ValueError(
            f"{config.name}: solver.period = {fmt_g(config.solver.period)} s, but the target "
            f"model was fitted with holds of T = {fmt_g(fit.period)} s (its parameters are "
            f"per hold): fit with --period {fmt_g(config.solver.period)} or set [solver] "
            f"period = {fmt_g(fit.period)}"
        )
    over: dict[str, Any] = config_overrides(fit, parts)
    ax = config.grid.speed
    vbar = over["target"]["max_speed"]
    if config.model == "stochastic" and ax.stop > vbar * (1 + 1e-9):
        over["grid"] = {
            "speed": speed_axis(fit, ax.step, start=ax.start, below=config.uav.airspeed)
        }
    return config.with_overrides(over)


def model_config(fit: TargetFit, base: Config | None = None) -> Config:
    """:meth:`TargetFit.model_config`."""
    return _model_config(fit.values, fit.period, base)


def _model_config(values: dict[str, float], period: float, base: Config | None = None) -> Config:
    """A config of the model with the target parameters ``values`` at hold ``period`` (s)."""
    base = load_preset(DEFAULT_PRESET) if base is None else base
    over: dict[str, Any] = _overrides(values)
    over["solver"] = {"period": period}
    ax = base.grid.speed
    over["grid"] = {"speed": _speed_axis(values, ax.step, start=ax.start, below=base.uav.airspeed)}
    rr = base.roll_response
    fix: dict[str, Any] = {}
    if rr.dead_time[1] >= period:
        fix["dead_time"] = [0.0, period / 2]
    steps = period / rr.dt
    if abs(steps - round(steps)) > 1e-9 * steps:
        fix["dt"] = period / math.ceil(steps)
    if fix:
        over["uav"] = {"roll_response": fix}
    return base.with_overrides(over)
