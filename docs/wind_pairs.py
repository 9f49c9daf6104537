"""Paired differences between the policies of an ``uavtrack evaluate`` JSON (not only against
its baseline): avg g and losses of sight, A − B run by run on common random numbers, with the
95 % t interval (docs/solving.md, "Wind in the planning model"; issue 27).

Run: ``python docs/wind_pairs.py ev-wind.json "A name" "B name" [...pairs]``: each pair of
controller names (as the JSON's ``controllers`` list them) prints one row per wind speed.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy import stats


def main(argv: list[str]) -> None:
    if len(argv) < 3 or len(argv) % 2 == 0:
        raise SystemExit(__doc__)
    d = json.loads(open(argv[0]).read())
    names = [c["name"] for c in d["controllers"]]
    rec = d["records"]

    def runs(name: str, w: float, key: str) -> np.ndarray:
        rows = sorted(
            (r for r in rec if r["controller"] == name and r["wind_mps"] == w),
            key=lambda r: r["run"],
        )
        return np.array([r[key] for r in rows], dtype=float)

    print("| A − B | wind (m/s) | A | B | A − B [95 % interval] | relative | lost sight A / B |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for a, b in zip(argv[1::2], argv[2::2], strict=True):
        for n in (a, b):
            if n not in names:
                raise SystemExit(f"{n!r}: not a controller of {argv[0]} ({', '.join(names)})")
        for w in d["winds_mps"]:
            ga, gb = runs(a, w, "g_mean"), runs(b, w, "g_mean")
            diff = ga - gb
            n = diff.size
            se = diff.std(ddof=1) / np.sqrt(n)
            h = stats.t.ppf(0.975, n - 1) * se
            la, lb = runs(a, w, "lost_count").sum(), runs(b, w, "lost_count").sum()
            print(
                f"| {a} − {b} | {w:g} | {ga.mean():.2f} | {gb.mean():.2f} | "
                f"{diff.mean():+.2f} [{diff.mean() - h:+.2f}, {diff.mean() + h:+.2f}] | "
                f"{100 * diff.mean() / gb.mean():+.1f} % | {la:g} / {lb:g} |"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
