"""Benchmark of the game policy γ* (issue: the zero-sum tracking game at paper scale), in one run:

1. the full paper-game solve (Table 3 grid, K = 15) in a child process: wall time, peak RSS and
   the share of states with a pure saddle point (the paper: more than 95 %);
2. the exact matrix-game solver against scipy.optimize.linprog (HiGHS) and nashpy (support
   enumeration) on the same random 3 × 9 games: time per game and ratios.

Run: ``.venv/bin/python benches/game_solve.py`` (nashpy from the ``bench`` extra:
``.venv/bin/pip install nashpy``).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
from scipy.optimize import linprog

from uavtrack import _core

CHILD = r"""
import json, resource, time
import uavtrack
cfg = uavtrack.load_preset("paper-game")
t = time.perf_counter()
p = uavtrack.solve(cfg, progress=True)
wall = time.perf_counter() - t
print(json.dumps({"wall": wall, "pure": p.pure_share(), "simd": p.report.simd,
                  "gap": p.meta.get("max_value_gap"), "shares": p.command_shares(),
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def lp_value(g: np.ndarray) -> float:
    m, n = g.shape
    r = linprog(
        np.r_[np.zeros(m), 1.0],
        A_ub=np.c_[g.T, -np.ones(n)],
        b_ub=np.zeros(n),
        A_eq=np.r_[np.ones(m), 0.0][None],
        b_eq=[1.0],
        bounds=[(0, None)] * m + [(None, None)],
        method="highs",
    )
    return float(r.x[-1])


def main() -> int:
    out = subprocess.run([sys.executable, "-c", CHILD], check=True, capture_output=True, text=True)
    full = json.loads(out.stdout.strip().splitlines()[-1])
    print(
        f"paper-game solve : {full['wall']:.1f} s wall, peak RSS {full['rss_mb']:.0f} MB, "
        f"pure saddle at {100 * full['pure']:.2f} % of states (stage 0), "
        f"max value gap of mixed games {full['gap']:.2e}, SIMD {full['simd']}"
    )
    print(f"γ_0 shares       : {full['shares']}")
    rng = np.random.default_rng(7)
    games = rng.normal(50, 20, (20_000, 3, 9))
    games = games[games.max(axis=2).min(axis=1) != games.min(axis=1).max(axis=1)]  # mixed only
    t = time.perf_counter()
    ours = _core.matrix_games(games)[0]
    t_ours = (time.perf_counter() - t) / len(games)
    k = 300
    t = time.perf_counter()
    lp = [lp_value(g) for g in games[:k]]
    t_lp = (time.perf_counter() - t) / k
    assert np.allclose(lp, ours[:k], atol=1e-9 * 50)
    print(
        f"matrix games 3×9 : ours {t_ours * 1e6:.2f} µs/game ({len(games)} mixed games, "
        f"2 threads); linprog(HiGHS) {t_lp * 1e6:.0f} µs/game ⇒ {t_lp / t_ours:.0f}× faster"
    )
    try:
        import nashpy
    except ImportError:
        print("nashpy          : not installed (pip install nashpy) — skipped")
        return 0
    k = 100
    missed = 0
    t = time.perf_counter()
    for g in games[:k]:
        # nashpy maximizes for both players: the row player's payoff is −G.
        if next(iter(nashpy.Game(-g, g).support_enumeration()), None) is None:
            missed += 1
    t_np = (time.perf_counter() - t) / k
    print(
        f"nashpy           : {t_np * 1e6:.0f} µs/game (support enumeration; no equilibrium "
        f"found for {missed} of {k}) ⇒ {t_np / t_ours:.0f}× slower than ours"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
