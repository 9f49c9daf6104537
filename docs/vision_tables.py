"""The tables of docs/vision.md, "Results", from ``uavtrack evaluate --sensor ...`` JSON files:
per wind, each controller's track quality and avg g (mean ± sd over runs), then every policy
against every baseline, paired run by run (mean difference and its 95 % t interval) on the
geolocation RMS, the time with a track and avg g.

Usage: ``python docs/vision_tables.py EVALUATION.json [...]`` (Markdown on stdout).
"""

from __future__ import annotations

import json
import math
import sys

ROWS = (
    ("geo_rms_m", "geo RMS (m)", 1.0),
    ("geo_p95_m", "geo p95 (m)", 1.0),
    ("track_share", "tracked (%)", 100.0),
    ("track_losses", "losses", 1.0),
    ("reacquire_s", "reacquire (s)", 1.0),
    ("nees", "NEES", 1.0),
    ("detections_per_min", "det./min", 1.0),
    ("g_mean", "avg g", 1.0),
    ("rho_mean", "avg ρ (m)", 1.0),
    ("lost_count", "lost sight", 1.0),
)
PAIRED = (("geo_rms_m", "geo RMS (m)"), ("track_share", "tracked (%)"), ("g_mean", "avg g"))


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "–"
    a = abs(x)
    return f"{x:.3g}" if a < 10 else (f"{x:.1f}" if a < 1000 else f"{x:,.0f}")


def _cell(values: list[float]) -> str:
    v = [x for x in values if math.isfinite(x)]
    if not v:
        return "–"
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
    out = f"{_fmt(m)} ± {_fmt(sd)}"
    return out + (f" ({len(values) - len(v)} –)" if len(v) < len(values) else "")


def main(paths: list[str]) -> None:
    for path in paths:
        d = json.loads(open(path, encoding="utf-8").read())
        names = [c["name"] for c in d["controllers"]]
        print(f"\n**{path}**: {d['target']}, {d['runs']} runs × {d['minutes']:g} min\n")
        for w in d["winds_mps"]:
            recs = [r for r in d["records"] if r["wind_mps"] == w]
            print(f"| wind {w:g} m/s | " + " | ".join(names) + " |")
            print("| --- |" + " --- |" * len(names))
            for key, label, scale in ROWS:
                cells = [
                    _cell([scale * r[key] for r in recs if r["controller"] == n]) for n in names
                ]
                print(f"| {label} | " + " | ".join(cells) + " |")
            print()
        pd = [p for p in d.get("paired", []) if p["statistic"] in dict(PAIRED)]
        if pd:
            print("| A − B | wind | statistic | A | B | A − B [95 % interval] | relative |")
            print("| --- | --- | --- | --- | --- | --- | --- |")
            for p in pd:
                lo, hi = p["ci"]
                drop = f" ({len(p['dropped'])} runs left out)" if p.get("dropped") else ""
                print(
                    f"| {p['a']} − {p['b']} | {p['wind_mps']:g} | {dict(PAIRED)[p['statistic']]} "
                    f"| {_fmt(p['mean_a'])} | {_fmt(p['mean_b'])} | {_fmt(p['mean'])} "
                    f"[{_fmt(lo)}, {_fmt(hi)}]{drop} | {p['relative']:+.1f} % |"
                )


if __name__ == "__main__":
    main(sys.argv[1:])
