"""Size of the embedded binary against general-purpose compressors, in one run.

For a solved policy (default: solve quick-stochastic; or ``--policy FILE.npz``, e.g. the
paper-scale μ*): the binary of embedded_export/FORMAT.md (random access, at most one 16-row
segment decoded per lookup) against one byte per state, xz (LZMA, preset 9 extreme) on the whole
raw table and zlib level 9 per (ζ1, ζ2) slice — neither of which allows a bounded-time lookup
without decompressing a whole stream or slice.

Run: ``.venv/bin/python benches/export_size.py --policy /path/to/mu.npz``.
"""

from __future__ import annotations

import argparse
import lzma
import sys
import time
import zlib

import numpy as np

import uavtrack
from uavtrack.policy import encode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default=None, help="a policy .npz (default: quick-stochastic)")
    args = ap.parse_args()
    if args.policy:
        policy = uavtrack.load_policy(args.policy)
    else:
        policy = uavtrack.solve(uavtrack.load_preset("quick-stochastic"), progress=False)
    raw = np.ascontiguousarray(policy.mu[0]).tobytes()
    n = len(raw)
    t = time.perf_counter()
    data, _ = encode(policy)
    t_bin = time.perf_counter() - t
    t = time.perf_counter()
    xz = len(lzma.compress(raw, preset=9 | lzma.PRESET_EXTREME))
    t_xz = time.perf_counter() - t
    p = policy.config.axes()[0].count * policy.config.axes()[1].count
    zl = sum(len(zlib.compress(raw[i : i + p], 9)) for i in range(0, n, p))
    print(f"{policy.config.name}: {n:,} states, one byte per state = {n:,} bytes")
    print(
        f"  binary (random access) : {len(data):>10,} bytes  {n / len(data):6.1f}×  "
        f"{8 * len(data) / n:.4f} bits/state  ({t_bin:.2f} s)"
    )
    print(
        f"  xz -9e, whole table    : {xz:>10,} bytes  {n / xz:6.1f}×  (no random access, "
        f"{t_xz:.1f} s)"
    )
    print(
        f"  zlib -9 per slice      : {zl:>10,} bytes  {n / zl:6.1f}×  (decode a whole slice "
        "per lookup)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
