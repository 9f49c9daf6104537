"""The cost of circling a stopped target at a steady bank (docs/evaluation.md, "The Zagi wing
in JSBSim"): the turn radius an airspeed allows against the camera's geometry.

A UAV flying a circle of radius R = s²/(g·tan φ) (eq. 1 in a steady turn) around a stopped
target has it straight to its left (azimuth −90°, in the zero-cost band of g1) at the horizontal
range ρ = R, at an elevation in the body frame of the bank; the cost g = g1 + g2 + g3 of eqs
(11)–(12) is the running cost a policy pays while it orbits. This prints it for the wing's
18 m/s and the J3Cub's 22 m/s at banks of 30° and 15° (of C), and g against R at those banks.

Usage: ``python docs/orbit_cost.py``
"""

from __future__ import annotations

import math

import numpy as np

from uavtrack import model
from uavtrack.config import load_preset


def orbit(radius: float, bank_deg: float, config) -> tuple[float, float, float]:
    """(g, azimuth, elevation in deg) of a target ``radius`` m to the left of a UAV banked
    ``bank_deg`` (negative: left, towards it) at the config's altitude."""
    uav = np.array([[0.0, 0.0, 0.0, math.radians(bank_deg)]])
    target = np.array([[0.0, radius, 0.0, 0.0]])
    zeta = model.relative_state(uav, target)
    az, el, _ = model.line_of_sight(zeta, config.uav.altitude)
    return float(model.cost(zeta, config)[0]), math.degrees(az[0]), math.degrees(el[0])


def main() -> None:
    cfg = load_preset("paper-stochastic")
    g = cfg.uav.gravity
    print("| aircraft | airspeed (m/s) | bank | turn radius R (m) | elevation (deg) | g at ρ = R |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, s in (("Zagi wing", 18.0), ("J3Cub", 22.0)):
        for bank in (30.0, 15.0):
            r = s * s / (g * math.tan(math.radians(bank)))
            cost, _, el = orbit(r, -bank, cfg)
            print(f"| {name} | {s:g} | {bank:g}° | {r:.1f} | {el:.1f} | {cost:.2f} |")
    print()
    print("| ρ (m) | " + " | ".join(f"{r:g}" for r in (45.55, 57.2, 70, 85.5, 100, 120)) + " |")
    print("| --- |" + " --- |" * 6)
    for bank in (30.0, 15.0):
        row = " | ".join(
            f"{orbit(r, -bank, cfg)[0]:.2f}" for r in (45.55, 57.2, 70, 85.5, 100, 120)
        )
        print(f"| g at {bank:g}° | {row} |")


if __name__ == "__main__":
    main()
