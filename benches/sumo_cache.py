"""What the SUMO drive cache saves: the time of a 15-min drive (the default options, as
``evaluate --target sumo`` and a design fly) run by SUMO, against the same drive read back from
the cache, measured in one run on the same seeds; and a check that the read-back drive is the
drive, bit for bit.

Run: ``.venv/bin/python benches/sumo_cache.py [DRIVES]`` (default 4; the sumo extra).
"""

from __future__ import annotations

import sys
import tempfile
import time

import numpy as np

from uavtrack.sim.targets import SumoOptions, sumo_drive


def main() -> int:
    drives = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    options = SumoOptions()
    seconds = 15 * 60.0
    with tempfile.TemporaryDirectory() as cache:
        run, read = [], []
        for seed in range(1, drives + 1):
            t0 = time.perf_counter()
            fresh = sumo_drive(seed, seconds, options, cache=cache)  # run by SUMO, then kept
            run.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            back = sumo_drive(seed, seconds, options, cache=cache)  # read from the cache
            read.append(time.perf_counter() - t0)
            for name in ("t", "x", "y", "psi", "v", "lights"):
                assert np.array_equal(getattr(fresh, name), getattr(back, name)), name
    print(f"{drives} drives of {seconds:g} s ({options.describe()})")
    print(f"run by SUMO:        {np.mean(run):8.3f} s per drive (min {min(run):.3f})")
    print(f"read from cache:    {np.mean(read):8.4f} s per drive (max {max(read):.4f})")
    print(f"ratio:              {np.mean(run) / np.mean(read):8.0f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
