"""Per-call cost of a one-state lookup through the Python binding, against the binary's size.

`_core.PolicyBinary` opens a file once and keeps the parsed reader beside the bytes, so a call
costs the lookup and nothing else: the per-call time should not grow with the file. Measured in
one run on three binaries of the quick presets (a μ_0 of about 11 KB, a γ_0 of about 200 KB, and
every stage of γ*, about 3 MB), next to what one `open` of each file costs (the
work the binding repeated on every call before it kept the reader; `open` here includes the
CRC, which that repeat skipped, so the baseline column is an upper bound of the old cost).

Run: ``.venv/bin/python benches/binary_lookup.py``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

import uavtrack
from uavtrack import _core
from uavtrack.policy import export_policy, open_binary


def best_of(fn, repeats: int = 7, number: int = 2000) -> float:
    """Seconds per call: the best of ``repeats`` timings of ``number`` calls."""
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t) / number)
    return best


def main() -> int:
    quick_mu = uavtrack.load_preset("quick-stochastic")
    quick_game = uavtrack.load_preset("quick-game")
    print("solving quick-stochastic and quick-game (all stages) …", flush=True)
    mu = uavtrack.solve(quick_mu, progress=False)
    game = uavtrack.solve(quick_game, progress=False, all_stages=True)
    with tempfile.TemporaryDirectory() as d:
        files = {
            "quick μ_0": (mu, dict()),
            "quick γ_0": (game, dict()),
            "quick γ*, all 15 stages": (game, dict(all_stages=True)),
        }
        print(
            f"{'binary':<32} {'bytes':>11} {'lookup_flat (1 state)':>22} "
            f"{'open (each call before)':>24}"
        )
        for k, (name, (policy, opts)) in enumerate(files.items()):
            path = Path(d) / f"b{k}.bin"
            export_policy(policy, path, **opts)
            data = path.read_bytes()
            b = open_binary(path)
            rng = np.random.default_rng(k)
            states = rng.integers(0, b.n_states, 64).astype(np.uint32)
            one = [states[i : i + 1] for i in range(states.size)]
            i = iter(range(1 << 62))

            def lookup(b=b, one=one, i=i) -> None:
                b.lookup_flat(one[next(i) % len(one)], 0)

            per_call = best_of(lookup)
            per_open = best_of(lambda data=data: _core.PolicyBinary(data), number=50)
            print(
                f"{name:<32} {len(data):>11,} {per_call * 1e6:>19.2f} µs "
                f"{per_open * 1e6:>21.1f} µs",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
