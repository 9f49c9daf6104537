"""Paired differences between the controllers of one ``uavtrack evaluate`` run
(docs/solving.md, "Paper scale"): ``evaluate`` pairs every policy with the baseline; this pairs
every controller with a reference controller of the same file (run r of every controller met
the same target, start and disturbances: common random numbers), per wind, on avg g, with the
standard error, the 95 % t interval, the change relative to the reference and the losses of
sight (field-of-regard exits, total over the runs).

Usage: ``python docs/policy_pairs.py EVAL.json [REFERENCE]`` (REFERENCE: a controller's name in
the file, by default the first controller).
"""

from __future__ import annotations

import json
import math
import sys
from collections import defaultdict

from scipy import stats


def main(path: str, reference: str | None = None) -> None:
    data = json.loads(open(path, encoding="utf-8").read())
    names = [c["name"] for c in data["controllers"]]
    ref = reference or names[0]
    if ref not in names:
        raise SystemExit(f"{path}: no controller {ref!r}; it has {', '.join(names)}")
    runs: dict[tuple[str, float], dict[int, dict[str, float]]] = defaultdict(dict)
    for r in data["records"]:
        runs[(r["controller"], r["wind_mps"])][r["run"]] = r
    print(
        f"| A − {ref} | wind (m/s) | avg g A | avg g {ref} | A − ref (± se) | 95 % interval "
        f"| relative | lost sight A / {ref} |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in names:
        if name == ref:
            continue
        for wind in data["winds_mps"]:
            a, b = runs[(name, wind)], runs[(ref, wind)]
            common = sorted(set(a) & set(b))
            d = [a[r]["g_mean"] - b[r]["g_mean"] for r in common]
            n = len(d)
            mean = sum(d) / n
            se = math.sqrt(sum((x - mean) ** 2 for x in d) / (n - 1) / n) if n > 1 else math.nan
            t = stats.t.ppf(0.975, n - 1) if n > 1 else math.nan
            ma = sum(a[r]["g_mean"] for r in common) / n
            mb = sum(b[r]["g_mean"] for r in common) / n
            la = sum(int(a[r]["lost_count"]) for r in common)
            lb = sum(int(b[r]["lost_count"]) for r in common)
            print(
                f"| {name} | {wind:g} | {ma:.3f} | {mb:.3f} | {mean:+.3f} ± {se:.3f} "
                f"| [{mean - t * se:+.3f}, {mean + t * se:+.3f}] | {100 * mean / mb:+.1f} % "
                f"| {la} / {lb} |"
            )


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        raise SystemExit(__doc__.strip().splitlines()[-3])
    main(*sys.argv[1:])
