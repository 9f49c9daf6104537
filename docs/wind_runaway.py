"""The runs of an ``uavtrack evaluate`` JSON that no controller can fly, and the mean avg g of
every controller on the others (docs/solving.md, "Wind in the planning model"; issue 27).

A run is a *runaway* at a wind speed when some controller's mean range over its metrics window
exceeds ``--range`` (default 200 m): the target got away (in strong wind, a target that drives
upwind faster than the UAV's ground speed leaves every controller behind). Those few runs hold
much of the total cost in strong wind. This prints, per wind speed, which runs they are, the
share of controller A's total cost they hold, every controller's mean avg g on the other runs,
and in how many of those runs controller A had a lower avg g than controller B.

Run: ``python docs/wind_runaway.py ev-wind.json "A name" "B name" [--range 200]``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("evaluation", help="the JSON `uavtrack evaluate -o NAME` wrote (NAME.json)")
    ap.add_argument("a", help="controller A, as the JSON's `controllers` name it")
    ap.add_argument("b", help="controller B")
    ap.add_argument("--range", type=float, default=200.0, help="runaway threshold, m")
    args = ap.parse_args()
    with open(args.evaluation, encoding="utf-8") as f:
        d = json.load(f)
    names = [c["name"] for c in d["controllers"]]
    for n in (args.a, args.b):
        if n not in names:
            raise SystemExit(f"{args.evaluation}: no controller {n!r}; it has {names}")
    rec = {(r["controller"], r["wind_mps"], r["run"]): r for r in d["records"]}
    print(
        "| W (m/s) | runaway runs | their share of A's cost | "
        + " | ".join(f"{n}, other runs" for n in names)
        + " | A below B (other runs) |"
    )
    print("| --- " * (len(names) + 4) + "|")
    for w in d["winds_mps"]:
        runs = sorted({k[2] for k in rec if k[1] == w})
        far = [i for i in runs if any(rec[(n, w, i)]["rho_mean"] > args.range for n in names)]
        keep = [i for i in runs if i not in far]

        def g(n: str, i: int, w: float = w) -> float:
            return float(rec[(n, w, i)]["g_mean"])

        share = sum(g(args.a, i) for i in far) / sum(g(args.a, i) for i in runs)
        rest = [float(np.mean([g(n, i) for i in keep])) for n in names]
        wins = sum(g(args.a, i) < g(args.b, i) for i in keep)
        print(
            f"| {w:g} | {', '.join(map(str, far)) or 'none'} | {share:.0%} | "
            + " | ".join(f"{x:.2f}" for x in rest)
            + f" | {wins} of {len(keep)} |"
        )


if __name__ == "__main__":
    main()
