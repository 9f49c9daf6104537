"""Paper-scale benchmark of the stochastic solve (issue: μ* in minutes), all in one run:

1. the full paper-stochastic solve (Table 6 grid, N_p = 1000, K = 15), in a child process so its
   peak RSS is its own: wall time, state-samples per second, peak RSS;
2. one stage (k = K−1) at paper scale with the best SIMD path (run before and after the scalar
   stage; the faster counts) and with the scalar path;
3. the numpy formulation of the same inner loop (vectorized per sample, one thread) on a reduced
   workload of paper-size slices;
4. the same inner loop in numba (``@njit(parallel=True)``, parallel over items on both cores,
   compiled before timing): what a user would write in Python (``pip install numba``, in the
   ``bench`` extra; skipped with a note when numba is missing);

and the ratios between them. Run: ``.venv/bin/python benches/stochastic_solve.py`` (about 6
minutes on 2 cores; ``--skip-full`` leaves out part 1).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

import uavtrack
from uavtrack import _core
from uavtrack.solver import stochastic_solver

CHILD = r"""
import json, resource, sys, time
import uavtrack
cfg = uavtrack.load_preset("paper-stochastic")
t = time.perf_counter()
p = uavtrack.solve(cfg, seed=1, progress=True)
wall = time.perf_counter() - t
r = p.report
print(json.dumps({"wall": wall, "lookups": r.lookups, "simd": r.simd,
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "shares": p.command_shares()}))
"""


def full_solve() -> dict[str, object]:
    out = subprocess.run([sys.executable, "-c", CHILD], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def one_stage(simd: str) -> tuple[float, int]:
    cfg = uavtrack.load_preset("paper-stochastic")
    solver = stochastic_solver(cfg)
    g = solver.costs(None)
    t = time.perf_counter()
    stats = solver.stage(cfg.solver.horizon - 1, g, g, simd=simd)
    return time.perf_counter() - t, stats.lookups


def numpy_rate(samples: int = 200) -> float:
    """Lookups per second of the inner loop written in numpy, vectorized over a 127 × 127 slice
    per sample (the formulation of the pure-numpy reference), one thread."""
    cfg = uavtrack.load_preset("paper-stochastic")
    solver = stochastic_solver(cfg)
    n1 = n2 = 127
    rng = np.random.default_rng(0)
    v = rng.random((64, n1 * n2), dtype=np.float32)
    smp = solver.item_samples(14, 0, 2, 8, 2)
    w = smp["warp"][:samples].astype(np.int64)
    nxt = rng.integers(0, 64, size=samples)
    j2, j1 = np.meshgrid(np.arange(n2), np.arange(n1), indexing="ij")
    frac = _core.WARP_FRAC_BITS
    acc = np.zeros(n1 * n2, dtype=np.float32)
    t = time.perf_counter()
    for i in range(samples):
        a11, a12, b1, a21, a22, b2 = w[i]
        t1 = np.clip((a11 * j1 + a12 * j2 + b1) >> frac, 0, n1 - 1)
        t2 = np.clip((a21 * j1 + a22 * j2 + b2) >> frac, 0, n2 - 1)
        acc += v[nxt[i]][(t2 * n1 + t1).ravel()]
    return samples * n1 * n2 / (time.perf_counter() - t)


def _numba_workload(items: int, samples: int) -> tuple[np.ndarray, ...]:
    cfg = uavtrack.load_preset("paper-stochastic")
    solver = stochastic_solver(cfg)
    rng = np.random.default_rng(0)
    v = rng.random((64, 127 * 127), dtype=np.float32)
    warps = np.stack(
        [
            solver.item_samples(14, 0, 2, 8, 2)["warp"][:samples].astype(np.int64)
            for _ in range(items)
        ]
    )
    nxt = rng.integers(0, 64, size=(items, samples))
    return v, warps, nxt


def numba_rate(items: int = 16, samples: int = 500) -> float | None:
    """Lookups per second of the inner loop in numba, parallel over ``items`` (slice, command)
    items of ``samples`` samples each on 127 × 127 slices, every item with its own accumulator
    (as the Rust stage); None when numba is not installed."""
    try:
        import numba
    except ImportError:
        return None
    frac = _core.WARP_FRAC_BITS

    @numba.njit(parallel=True, fastmath=False, cache=False)
    def stage(v: np.ndarray, warps: np.ndarray, nxt: np.ndarray, out: np.ndarray) -> None:
        n1 = n2 = 127
        for it in numba.prange(warps.shape[0]):
            acc = np.zeros(n1 * n2, dtype=np.float32)
            for i in range(warps.shape[1]):
                a11, a12, b1 = warps[it, i, 0], warps[it, i, 1], warps[it, i, 2]
                a21, a22, b2 = warps[it, i, 3], warps[it, i, 4], warps[it, i, 5]
                src = v[nxt[it, i]]
                for j2 in range(n2):
                    for j1 in range(n1):
                        t1 = min(max((a11 * j1 + a12 * j2 + b1) >> frac, 0), n1 - 1)
                        t2 = min(max((a21 * j1 + a22 * j2 + b2) >> frac, 0), n2 - 1)
                        acc[j2 * n1 + j1] += src[t2 * n1 + t1]
            out[it] = acc.sum()

    v, warps, nxt = _numba_workload(items, samples)
    out = np.zeros(items)
    stage(v, warps[:2, :4], nxt[:2, :4], out[:2])  # compile
    t = time.perf_counter()
    stage(v, warps, nxt, out)
    return items * samples * 127 * 127 / (time.perf_counter() - t)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-full", action="store_true", help="leave out the full solve")
    args = ap.parse_args()
    best = _core.simd_paths()[0]
    print(
        f"uavtrack {uavtrack.__version__}, {os.cpu_count()} CPUs, SIMD paths "
        f"{', '.join(_core.simd_paths())}; paper-stochastic: 34,838,640 states, N_p = 1000, "
        "K = 15",
        flush=True,
    )
    full = None
    if not args.skip_full:
        full = full_solve()
        rate = full["lookups"] / full["wall"]
        print(
            f"full solve      : {full['wall']:.1f} s wall ({full['wall'] / 60:.2f} min), "
            f"{full['lookups']:.3e} state-samples, {rate:.3e} state-samples/s, "
            f"peak RSS {full['rss_mb']:.0f} MB, SIMD {full['simd']}",
            flush=True,
        )
        print(f"μ_0 shares      : {full['shares']}", flush=True)
    # The SIMD stage runs before and after the scalar one and the faster run counts: this
    # machine's speed drifts by tens of percent within minutes, and bracketing shows by how much.
    t_before, n = one_stage(best)
    t_scalar, _ = one_stage("scalar")
    t_after, _ = one_stage(best)
    t_simd = min(t_before, t_after)
    print(
        f"one stage {best:>6}: {t_simd:.1f} s, {n / t_simd:.3e} state-samples/s (runs before "
        f"and after the scalar stage: {t_before:.1f} s, {t_after:.1f} s)",
        flush=True,
    )
    print(f"one stage scalar: {t_scalar:.1f} s, {n / t_scalar:.3e} state-samples/s", flush=True)
    r_np = numpy_rate()
    print(
        f"numpy (1 thread): {r_np:.3e} state-samples/s (reduced workload: 200 samples on a "
        "127 × 127 slice)"
    )
    r_nb = numba_rate()
    if r_nb is None:
        print("numba           : not installed (pip install numba); skipped")
    else:
        print(
            f"numba ({os.cpu_count()} thr.) : {r_nb:.3e} state-samples/s (reduced workload: 16 "
            "items x 500 samples on 127 × 127 slices, parallel over items)"
        )
    print(
        f"ratios          : {best}/scalar = {t_scalar / t_simd:.2f}x, "
        f"{best}/numpy = {n / t_simd / r_np:.1f}x"
        + ("" if r_nb is None else f", {best}/numba = {n / t_simd / r_nb:.1f}x")
    )
    self_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"(this process, one-stage runs: peak RSS {self_rss:.0f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
