"""Paired differences between the policies of an ``uavtrack evaluate`` JSON (not only against
its baseline): avg g and losses of sight, A − B run by run on common random numbers, with the
95 % t interval (docs/solving.md, "Wind in the planning model"; issue 27).

Run: ``python docs/wind_pairs.py ev-wind.json "A name" "B name" [...pairs]``: each pair of
controller names (as the JSON's ``controllers`` list them) prints one row per wind speed.
``ev-a.json,ev-b.json`` pairs across evaluations flown on the same runs (the same seed, runs,
minutes, target and settings but the policies and their decision periods: checked), at the
winds both flew; for instance a policy flown with ``--replan 1`` against one flown every hold.
Across files a default name (``μ*``) can mean a different policy in each: name them with
``uavtrack evaluate --label NAME`` (one per ``--policy``).
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy import stats


def _merged(paths: list[str]) -> dict:
    """One evaluation of the controllers and records of ``paths``, which must share their
    runs; its winds are those every file flew."""
    files = [json.loads(open(p).read()) for p in paths]
    first = files[0]
    same = ("seed", "runs", "minutes", "target")
    free = ("policies", "decision_period_s", "world_config")  # what the controllers are
    for path, d in zip(paths[1:], files[1:], strict=True):
        for key in same:
            if d[key] != first[key]:
                raise SystemExit(f"{path}: {key} {d[key]!r} is not {paths[0]}'s {first[key]!r}")
        a, b = first["settings"], d["settings"]
        for key in sorted((set(a) | set(b)) - set(free)):
            if a.get(key) != b.get(key):
                raise SystemExit(
                    f"{path}: settings.{key} {b.get(key)!r} is not {paths[0]}'s {a.get(key)!r}: "
                    "not the same runs"
                )
    winds = [w for w in first["winds_mps"] if all(w in d["winds_mps"] for d in files)]
    names: list[str] = []
    controllers, records = [], []
    for d in files:
        for c in d["controllers"]:
            if c["name"] in names:
                continue  # the same controller in two files: the first file's runs
            names.append(c["name"])
            controllers.append(c)
            records += [r for r in d["records"] if r["controller"] == c["name"]]
    return {"controllers": controllers, "records": records, "winds_mps": winds}


def main(argv: list[str]) -> None:
    if len(argv) < 3 or len(argv) % 2 == 0:
        raise SystemExit(__doc__)
    d = _merged(argv[0].split(","))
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
