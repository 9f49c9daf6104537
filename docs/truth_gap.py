"""How far the kinematic truth model's numbers are from JSBSim's (docs/evaluation.md, "JSBSim in
the loop"): for each controller and wind of two ``uavtrack evaluate`` JSON files flown with the
same seed, runs and controllers, one with ``--truth-model default`` and one with
``--truth-model jsbsim``, the mean cost g of each and the paired difference JSBSim − kinematic
(run r of a seed meets the same target track from the same start in both), with its standard
error and 95 % interval, and the losses of sight.

Usage: ``python docs/truth_gap.py KINEMATIC.json JSBSIM.json``
"""

from __future__ import annotations

import json
import math
import sys
from collections import defaultdict


def _runs(path: str) -> dict[tuple[str, float], dict[int, dict[str, float]]]:
    data = json.loads(open(path, encoding="utf-8").read())
    out: dict[tuple[str, float], dict[int, dict[str, float]]] = defaultdict(dict)
    for r in data["records"]:
        out[(r["controller"], r["wind_mps"])][r["run"]] = r
    return out


def main(kin_path: str, jsb_path: str) -> None:
    kin, jsb = _runs(kin_path), _runs(jsb_path)
    print(
        "| controller | wind (m/s) | avg g kinematic | avg g JSBSim | JSBSim − kinematic "
        "(± se) | 95 % interval | lost sight kin / JSBSim (runs with a loss) |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for key in kin:
        if key not in jsb:
            continue
        runs = sorted(set(kin[key]) & set(jsb[key]))
        a = [kin[key][r]["g_mean"] for r in runs]
        b = [jsb[key][r]["g_mean"] for r in runs]
        d = [y - x for x, y in zip(a, b, strict=True)]
        n = len(d)
        mean = sum(d) / n
        se = math.sqrt(sum((x - mean) ** 2 for x in d) / (n - 1) / n) if n > 1 else math.nan
        from scipy.stats import t

        half = t.ppf(0.975, n - 1) * se if n > 1 else math.nan
        lk = sum(1 for r in runs if kin[key][r]["lost_count"] > 0)
        lj = sum(1 for r in runs if jsb[key][r]["lost_count"] > 0)
        print(
            f"| {key[0]} | {key[1]:g} | {sum(a) / n:.2f} | {sum(b) / n:.2f} | "
            f"{mean:+.2f} ± {se:.2f} ({100 * mean / (sum(a) / n):+.0f} %) | "
            f"[{mean - half:+.2f}, {mean + half:+.2f}] | {lk} / {lj} of {n} |"
        )


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
