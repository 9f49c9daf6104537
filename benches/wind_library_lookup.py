"""Cost of a lookup with the wind estimate in a wind-library binary (issue 27; FORMAT.md, "Wind
libraries"), against a lookup in the slice it lands in, measured in one run.

``LibraryBinary.lookup`` does per state what ``uavtrack_library_lookup`` does in C: pick the
member by the estimate's speed, quantize ζ6, parse that slice's fixed tables again (header,
axes, commands; the library's open checked the rest) and decode at most R rows of one block.
The baseline is ``PolicyBinary.lookup`` on the slice held open (what flight code that keeps
its slice pays).
Batches of states inside one slice, so both columns decode the same rows.

Run: ``.venv/bin/python benches/wind_library_lookup.py [LIB.bin]`` (without a file: the
quick-wind library cut to 0, 3, 6 m/s, solved here in seconds).
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from uavtrack import _core


def best_of(fn, repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("library", nargs="?", help="a wind-library binary (default: solve one)")
    ap.add_argument("--states", type=int, default=20000)
    args = ap.parse_args()
    if args.library is None:
        import uavtrack
        from uavtrack.policy import export_library

        cfg = uavtrack.load_preset("quick-wind").with_overrides(
            {"solver": {"horizon": 2}, "wind": {"speeds": [0.0, 3.0, 6.0]}}
        )
        path = Path(tempfile.mkdtemp()) / "lib.bin"
        export_library(uavtrack.solve_library(cfg, seed=2), path)
    else:
        path = Path(args.library)
    data = path.read_bytes()
    t0 = time.perf_counter()
    lib = _core.LibraryBinary(data)
    t_open = time.perf_counter() - t0
    t0 = time.perf_counter()
    lib.validate()
    t_validate = time.perf_counter() - t0
    member = len(lib.speeds) - 1
    start, step, count, _ = lib.directions[member]
    j = count // 2
    s = lib.slice(member, j)
    rng = np.random.default_rng(1)
    axes = s.axes
    zeta5 = np.column_stack(
        [rng.uniform(a[0], a[0] + a[1] * max(a[2] - 1, 1), args.states) for a in axes]
    )
    zeta6 = np.column_stack([zeta5, np.full(args.states, start + j * step)])
    wind = np.full(args.states, float(lib.speeds[member]))
    got, _ = lib.lookup(wind, zeta6)
    want, _ = s.lookup(zeta5)
    assert np.array_equal(got, want), "the library and its slice disagree"
    t_lib = best_of(lambda: lib.lookup(wind, zeta6)) / args.states
    t_slice = best_of(lambda: s.lookup(zeta5)) / args.states
    n = sum(d[2] for d in lib.directions)
    print(
        f"{path.name}: {len(data):,} bytes, {len(lib.speeds)} members at "
        f"{', '.join(f'{w:g}' for w in lib.speeds)} m/s, {n} slices of "
        f"{math.prod(a[2] for a in axes):,} states; open {t_open * 1e3:.1f} ms, "
        f"validate {t_validate * 1e3:.1f} ms"
    )
    print(
        f"lookup with the wind estimate: {t_lib * 1e9:,.0f} ns per state; in the slice held "
        f"open: {t_slice * 1e9:,.0f} ns; ratio {t_lib / t_slice:.1f}x "
        f"(the member choice and the slice's fixed tables on every lookup)"
    )


if __name__ == "__main__":
    main()
