"""Paper-scale solve times of the successor settings (issue 26), all in one run on one host:

the paper preset (`paper-stochastic`: nearest, plain Monte Carlo, 4-m cells, N_p = 1000) and
the cheaper settings that `benches/total_error.py`'s error model predicts to be as accurate,
each solved in a child process of its own (`uavtrack solve --stage0-only`), one after the
other, then exported to the onboard binary (`uavtrack export --format bin`). It prints, per
setting: states, wall time, state-samples, state-samples per second, peak RSS, binary bytes,
and the ratio of the paper preset's wall time to the setting's (the issue's target: >= 7.7).

The policies are left in ``--out`` (default ``bench-out/successor-paper``) for the closed-loop
comparison that docs/solving.md runs on them (``uavtrack evaluate ... --policy``). Run:
``.venv/bin/python benches/successor_paper.py`` (about 50 minutes on 2 cores, the paper preset
alone 20, from the timings each setting printed here; ``--only NAME …``
runs some of the settings).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

SETTINGS: dict[str, str] = {
    # The paper's setting (Table 6 grid, eq. 19's nearest successor, plain MC at N_p = 1000).
    "paper": 'preset = "paper-stochastic"\n',
    # The total-error model's cheapest multilinear setting (7-m cells, lattice N_p ≈ 127).
    "ml-7m-lat128": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 7.0 }\n"
        '[solver]\nsuccessor = "multilinear"\nsampling = "lattice"\nsamples = 128\n'
    ),
    # The same at 6-m cells: one step finer, for a margin on accuracy.
    "ml-6m-lat128": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 6.0 }\n"
        '[solver]\nsuccessor = "multilinear"\nsampling = "lattice"\nsamples = 128\n'
    ),
    # Trilinear successors (V_{k+1} also interpolated along the heading ζ3): twice the reads
    # per lookup of the multilinear one, so the heading axis is coarsened to pay for them.
    "tl-7m-h30-lat128": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 7.0 }\n"
        "heading = { start = 0.0, stop = 330.0, step = 30.0 }\n"
        '[solver]\nsuccessor = "trilinear"\nsampling = "lattice"\nsamples = 128\n'
    ),
    "tl-7m-h30-lat64": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 7.0 }\n"
        "heading = { start = 0.0, stop = 330.0, step = 30.0 }\n"
        '[solver]\nsuccessor = "trilinear"\nsampling = "lattice"\nsamples = 64\n'
    ),
    "tl-9m-h30-lat128": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 9.0 }\n"
        "heading = { start = 0.0, stop = 330.0, step = 30.0 }\n"
        '[solver]\nsuccessor = "trilinear"\nsampling = "lattice"\nsamples = 128\n'
    ),
    "tl-7m-h45-lat128": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 7.0 }\n"
        "heading = { start = 0.0, stop = 315.0, step = 45.0 }\n"
        '[solver]\nsuccessor = "trilinear"\nsampling = "lattice"\nsamples = 128\n'
    ),
    # The multilinear 7-m setting on the same 30° heading axis: what the heading weight adds.
    "ml-7m-h30-lat128": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 7.0 }\n"
        "heading = { start = 0.0, stop = 330.0, step = 30.0 }\n"
        '[solver]\nsuccessor = "multilinear"\nsampling = "lattice"\nsamples = 128\n'
    ),
    # On the paper's 15° headings (the query snaps the heading to its grid, so a coarser heading
    # axis costs in closed loop whatever the successor): fewer samples and coarser positions.
    "ml-7m-lat64": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 7.0 }\n"
        '[solver]\nsuccessor = "multilinear"\nsampling = "lattice"\nsamples = 64\n'
    ),
    "ml-9m-lat64": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 9.0 }\n"
        '[solver]\nsuccessor = "multilinear"\nsampling = "lattice"\nsamples = 64\n'
    ),
    "tl-9m-lat64": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 9.0 }\n"
        '[solver]\nsuccessor = "trilinear"\nsampling = "lattice"\nsamples = 64\n'
    ),
    "tl-10.5m-lat64": (
        'preset = "paper-stochastic"\n'
        "[grid]\nposition = { start = -252.0, stop = 252.0, step = 10.5 }\n"
        '[solver]\nsuccessor = "trilinear"\nsampling = "lattice"\nsamples = 64\n'
    ),
    # The nearest successor's best paper-grid setting so far (docs/solving.md: lattice at 200).
    "nearest-4m-lat200": (
        'preset = "paper-stochastic"\n[solver]\nsampling = "lattice"\nsamples = 200\n'
    ),
}


def run(cmd: list[str]) -> str:
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out.stdout


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("bench-out/successor-paper"))
    ap.add_argument("--only", nargs="*", default=None, help="settings to run (default: all)")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    exe = [sys.executable, "-m", "uavtrack"]
    load = os.getloadavg()
    print(f"{os.cpu_count()} CPUs, load average at start {load[0]:.2f}", flush=True)
    rows = []
    for name, text in SETTINGS.items():
        if args.only and name not in args.only:
            continue
        cfg = args.out / f"{name}.toml"
        cfg.write_text(text)
        npz = args.out / f"{name}.npz"
        t = time.perf_counter()
        solve = ["solve", "--config", str(cfg), "--seed", "1", "--stage0-only", "--no-progress"]
        log = run([*exe, *solve, "-o", str(npz)])
        wall = time.perf_counter() - t
        states = int(re.search(r"model, ([\d,]+) states", log).group(1).replace(",", ""))
        lookups = float(re.search(r"([\d.e+]+) state-samples,", log).group(1))
        rss = float(re.search(r"peak RSS (\d+) MB", log).group(1))
        solve_wall = float(re.search(r"wall time ([\d.]+) s", log).group(1))
        simd = re.search(r"SIMD path (\S+)", log).group(1)
        bin_path = args.out / f"{name}.bin"
        run([*exe, "export", "--format", "bin", "-o", str(bin_path), str(npz)])
        row = dict(
            name=name,
            states=states,
            wall=solve_wall,
            process=wall,
            lookups=lookups,
            rss=rss,
            simd=simd,
            bytes=bin_path.stat().st_size,
        )
        rows.append(row)
        print(
            f"{name:>18}: {states:>11,} states, solve {solve_wall:7.1f} s "
            f"(process {wall:6.1f} s), {lookups:.3e} state-samples, "
            f"{lookups / solve_wall:.3e}/s, peak RSS {rss:.0f} MB, SIMD {simd}, "
            f"binary {row['bytes']:,} B",
            flush=True,
        )
    base = next((r for r in rows if r["name"] == "paper"), None)
    if base is not None:
        for r in rows:
            print(
                f"{r['name']:>18}: paper / this = {base['wall'] / r['wall']:.2f}x faster, "
                f"binary {r['bytes'] / base['bytes']:.3f} of the paper's"
            )
    load = os.getloadavg()
    print(f"load average at end {load[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
