"""Total error of μ*/V_0, discretization and sampling together, for the nearest successor of
eq. (19) and the multilinear one (``[solver] successor``), against a reference of the continuous
problem (issue #26).

Family: the quick-stochastic problem (heading 12 × 30°, roll 5 × 15°, speed 6 × 3 m/s, K = 15,
T = 2 s, the model of Tables 4–5) with positions over ±240 m at ``--steps`` (default 48, 40, 24,
16 m: 11 … 31 points a side), so that a whole sweep runs on this machine in minutes.

1. The reference: multilinear, lattice sampling, N_p = ``--ref-samples`` (1000), on an
   ``--ref-step`` grid (8 m: 61 points a side, 2× finer than the finest grid under test, and every
   grid under test is a subset of it). Its own error is stated: its sampling error from a second
   seed (RMS of V_A − V_B over √2), and how far it still is from the next coarser multilinear
   grid (``--ref-step`` × 1.5, same N_p), the discretization error its refinement removed.
2. For each successor × sampler (plain MC, lattice) × step × N_p in ``--samples``: V_0 at the
   grid's points against V_ref (RMS, relative to the RMS of V_ref), the share of points whose
   command is μ_ref's, and the near-optimal share: at ``--q-states`` stratified states, the
   share whose command's reference Q (one backup of V_1^ref with ``--ref-samples`` fresh
   samples, read multilinearly) is within 2 reference standard errors of the best command's.
   And each solve's wall time on this machine.
3. The error model RMS(h, N_p)² = (c_h·h^a)² + (c_n·N_p^−b)² fitted per successor and sampler
   (scipy least squares on log RMS), and from it, for each: the predicted error of the paper's
   setting (nearest, plain MC, 4 m, N_p 1000) and the cheapest (h, N_p) predicted to match it,
   cost ∝ N_p·states·(lookups per sample: 1 nearest, 4 multilinear). Quick-scale fits
   extrapolated to 4 m: the closed-loop comparison at paper scale is the judge.
4. ``PREFIX.csv`` (the table), ``PREFIX.json`` (everything) and ``PREFIX.png`` (RMS against N_p per
   step, one panel per successor × sampler).

Run: ``.venv/bin/python benches/total_error.py --out out/total-error`` (solves are cached by
setting and seed under ``--out``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path

import numpy as np
from sample_efficiency import solve_with_library

import uavtrack
from uavtrack import model
from uavtrack.verify.grid import (
    _actions,
    _flat,
    _point,
    _q,
    _read,
    _stratified_states,
    _successors,
    _unflat,
)

SPAN = 240.0
SEEDS = (11, 12)


def family(step: float, successor: str, sampling: str, samples: int) -> uavtrack.Config:
    base = uavtrack.load_preset("quick-stochastic")
    n = round(2 * SPAN / step)
    if abs(n * step - 2 * SPAN) > 1e-9:
        raise SystemExit(f"step {step} m: must divide the span {2 * SPAN:g} m")
    return base.with_overrides(
        {
            "name": f"total-error-{step:g}m",
            "grid": {"position": {"start": -SPAN, "stop": SPAN, "step": step}},
            "solver": {"samples": samples, "sampling": sampling, "successor": successor},
        }
    )


def solve(cfg: uavtrack.Config, seed: int, out: Path) -> dict:
    """V_0, μ_0 and V_1 of ``cfg`` at sampling ``seed`` with the config's own roll library
    (``sample_efficiency.solve_with_library``), cached under ``out`` by digest and seed."""
    f = out / f"solve-{cfg.digest()[:16]}-{seed}.npz"
    if f.exists():
        z = np.load(f)
        return {k: z[k] for k in z.files}
    t = time.perf_counter()
    v0, mu0, v1 = solve_with_library(cfg, seed, keep_v1=True)
    res = {"v0": v0, "mu0": mu0, "v1": v1, "wall": np.float64(time.perf_counter() - t)}
    tmp = f.with_suffix(".tmp.npz")
    np.savez(tmp, **res)
    tmp.replace(f)
    return res


def on_reference(cfg: uavtrack.Config, ref: uavtrack.Config) -> np.ndarray:
    """Flat indices, on the reference grid, of the points of ``cfg``'s grid (in its flat
    order): its position steps are whole multiples of the reference's, over the same span."""
    r = round(cfg.axes()[0].step / ref.axes()[0].step)
    idx = _unflat(cfg, np.arange(cfg.n_states))
    idx[:, :2] *= r
    return _flat(ref, idx)


def read(cfg: uavtrack.Config, v: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """V at successors ζ' (M, 5) as ``cfg``'s successor reads it (verify's independent read)."""
    return _read(cfg, v, zeta)


def reference_q(
    ref: uavtrack.Config, v1: np.ndarray, n_states: int, n_samples: int, seed: int
) -> dict[str, np.ndarray]:
    """Reference Q and its standard error per command at stratified reference states."""
    rng = np.random.default_rng(seed)
    idx = _stratified_states(ref, n_states, rng)
    zeta = _point(ref, idx)
    g = model.cost(zeta, ref)
    lib = model.roll_library(ref)
    c_deg = np.degrees(ref.uav.roll_commands)
    q = np.full((n_states, len(c_deg)), np.inf)
    se = np.zeros_like(q)
    for s in range(n_states):
        i4, v = int(idx[s, 3]), float(zeta[s, 4])
        t = model.sample_target(np.full(n_samples, v), ref, seed=int(rng.integers(2**62)))
        for a in _actions(ref, i4):
            u = model.sample_uav(
                float(c_deg[i4]),
                float(c_deg[a]),
                ref,
                n=n_samples,
                seed=int(rng.integers(2**62)),
                library=lib,
            )
            vals = read(ref, v1, _successors(ref, zeta[s], u, t))
            q[s, a] = g[s] + vals.mean()
            se[s, a] = vals.std(ddof=1) / math.sqrt(n_samples)
    return {"zeta": zeta, "q": q, "se": se}


def near_optimal(cfg: uavtrack.Config, mu0: np.ndarray, qref: dict[str, np.ndarray]) -> float:
    """Share of the reference's Q states where ``cfg``'s command (at q(ζ) of its own grid) is
    within 2 standard errors of the best reference Q."""
    flat = _flat(cfg, _q(cfg, qref["zeta"]))
    cmd = mu0[flat].astype(np.int64)
    q, se = qref["q"], qref["se"]
    best = q.argmin(axis=1)
    rows = np.arange(q.shape[0])
    gap = q[rows, cmd] - q[rows, best]
    tol = 2.0 * np.hypot(se[rows, cmd], se[rows, best])
    return float(np.mean(gap <= tol))


def fit_error_model(rows: list[dict]) -> dict[str, float]:
    """RMS² = (c_h·h^a)² + (c_n·N_p^−b)², least squares on log RMS."""
    from scipy.optimize import least_squares

    h = np.array([r["step"] for r in rows], dtype=float)
    n = np.array([r["samples"] for r in rows], dtype=float)
    e = np.array([r["v0_rms"] for r in rows], dtype=float)

    def resid(p: np.ndarray) -> np.ndarray:
        lch, a, lcn, b = p
        pred = np.hypot(np.exp(lch) * h**a, np.exp(lcn) * n**-b)
        return np.log(pred) - np.log(e)

    fit = least_squares(
        resid,
        x0=[math.log(1e-3), 1.0, math.log(0.1), 0.5],
        bounds=([-30, 0.0, -30, 0.0], [10, 4.0, 10, 2.0]),
    )
    lch, a, lcn, b = fit.x
    return {
        "c_h": math.exp(lch),
        "a": a,
        "c_n": math.exp(lcn),
        "b": b,
        "rms_log_residual": float(np.sqrt(np.mean(fit.fun**2))),
    }


def predict(m: dict[str, float], h: float, n: float) -> float:
    return float(math.hypot(m["c_h"] * h ** m["a"], m["c_n"] * n ** -m["b"]))


def cheapest(m: dict[str, float], target: float, lookups: int) -> dict[str, float] | None:
    """The (h, N_p) of least cost N_p·(2·SPAN/h + 1)²·lookups predicted within ``target``."""
    best = None
    for h in np.arange(2.0, 48.01, 0.5):
        floor = m["c_h"] * h ** m["a"]
        if floor >= target:
            continue
        n = (
            (m["c_n"] / math.sqrt(target**2 - floor**2)) ** (1.0 / m["b"])
            if m["b"] > 0
            else math.inf
        )
        n = max(1.0, math.ceil(n))
        cost = n * (2 * SPAN / h + 1) ** 2 * lookups
        if best is None or cost < best["cost"]:
            best = {"step": float(h), "samples": float(n), "cost": float(cost)}
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/total-error"))
    ap.add_argument("--steps", type=float, nargs="+", default=[48.0, 40.0, 24.0, 16.0])
    ap.add_argument("--samples", type=int, nargs="+", default=[20, 40, 80, 160, 320])
    ap.add_argument("--ref-step", type=float, default=8.0)
    ap.add_argument("--ref-samples", type=int, default=1000)
    ap.add_argument("--q-states", type=int, default=300)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    ref = family(args.ref_step, "multilinear", "lattice", args.ref_samples)
    print(
        f"reference: {ref.n_states:,} states, multilinear, lattice N_p {args.ref_samples}",
        flush=True,
    )
    ra = solve(ref, SEEDS[0], args.out)
    rb = solve(ref, SEEDS[1], args.out)
    vref = ra["v0"]
    scale = float(np.sqrt(np.mean(vref**2)))
    ref_sampling = float(np.sqrt(np.mean((ra["v0"] - rb["v0"]) ** 2)) / math.sqrt(2) / scale)
    coarse = family(args.ref_step * 1.5, "multilinear", "lattice", args.ref_samples)
    cz = solve(coarse, SEEDS[0], args.out)
    pts = _point(coarse, _unflat(coarse, np.arange(coarse.n_states)))
    ref_vs_coarse = float(np.sqrt(np.mean((read(ref, vref, pts) - cz["v0"]) ** 2)) / scale)
    print(
        f"  its sampling error {100 * ref_sampling:.3f} % (seed A vs B); it differs from the "
        f"{args.ref_step * 1.5:g}-m grid by {100 * ref_vs_coarse:.3f} % RMS "
        f"(reference wall {float(ra['wall']):.0f} s)",
        flush=True,
    )
    qref = reference_q(ref, ra["v1"], args.q_states, args.ref_samples, 7)

    rows: list[dict] = []
    for successor in ("nearest", "multilinear"):
        for sampling in ("mc", "lattice"):
            for step in args.steps:
                for n_p in args.samples:
                    cfg = family(step, successor, sampling, n_p)
                    r = solve(cfg, SEEDS[0], args.out)
                    at = on_reference(cfg, ref)
                    err = r["v0"] - vref[at]
                    row = {
                        "successor": successor,
                        "sampling": sampling,
                        "step": step,
                        "samples": n_p,
                        "states": cfg.n_states,
                        "v0_rms": float(np.sqrt(np.mean(err**2)) / scale),
                        "v0_bias": float(np.mean(err) / scale),
                        "command_agreement": float(np.mean(r["mu0"] == ra["mu0"][at])),
                        "near_optimal": near_optimal(cfg, r["mu0"], qref),
                        "wall_s": float(r["wall"]),
                    }
                    rows.append(row)
                    print(
                        f"  {successor:<11} {sampling:<7} {step:>4g} m  N_p {n_p:>4}: V_0 RMS "
                        f"{100 * row['v0_rms']:6.2f} %, agree "
                        f"{100 * row['command_agreement']:5.1f} %, near-opt "
                        f"{100 * row['near_optimal']:5.1f} %, "
                        f"{row['wall_s']:6.1f} s",
                        flush=True,
                    )

    fits = {}
    paper = None
    for successor in ("nearest", "multilinear"):
        for sampling in ("mc", "lattice"):
            sel = [r for r in rows if r["successor"] == successor and r["sampling"] == sampling]
            fits[f"{successor}/{sampling}"] = fit_error_model(sel)
    paper = predict(fits["nearest/mc"], 4.0, 1000)
    choice = {}
    for key, m in fits.items():
        lookups = 4 if key.startswith("multilinear") else 1
        choice[key] = cheapest(m, paper, lookups)
    paper_cost = 1000 * (2 * SPAN / 4 + 1) ** 2
    print("\nerror model RMS² = (c_h·h^a)² + (c_n·N_p^−b)²:")
    for key, m in fits.items():
        c = choice[key]
        where = (
            "none within the grid range"
            if c is None
            else f"cheapest at the paper's predicted accuracy: {c['step']:g} m, N_p "
            f"{c['samples']:.0f} ({paper_cost / c['cost']:.1f}× cheaper than 4 m, N_p 1000, "
            "nearest)"
        )
        print(
            f"  {key:<20} a = {m['a']:.2f}, b = {m['b']:.2f} (fit residual "
            f"{m['rms_log_residual']:.2f} in log); {where}"
        )
    print(f"  the paper setting's predicted V_0 RMS: {100 * paper:.2f} %")

    with open(args.out / "total-error.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (args.out / "total-error.json").write_text(
        json.dumps(
            {
                "reference": {
                    "step": args.ref_step,
                    "samples": args.ref_samples,
                    "sampling_error": ref_sampling,
                    "vs_coarser": ref_vs_coarse,
                    "states": ref.n_states,
                    "wall_s": float(ra["wall"]),
                },
                "rows": rows,
                "fits": fits,
                "paper_predicted_rms": paper,
                "cheapest": choice,
                "wall_s": time.perf_counter() - t0,
            },
            indent=2,
        )
    )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 8), sharex=True, sharey=True)
    for ax, key in zip(axes.flat, fits, strict=True):
        successor, sampling = key.split("/")
        for step in args.steps:
            sel = [
                r
                for r in rows
                if r["successor"] == successor and r["sampling"] == sampling and r["step"] == step
            ]
            ax.loglog(
                [r["samples"] for r in sel],
                [100 * r["v0_rms"] for r in sel],
                "o-",
                label=f"{step:g} m",
            )
        ax.set_title(key)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("N_p")
    for ax in axes[:, 0]:
        ax.set_ylabel("V_0 RMS error vs reference (%)")
    axes[0, 0].legend()
    fig.tight_layout()
    fig.savefig(args.out / "total-error.png", dpi=110)
    print(f"\nwrote {args.out}/total-error.{{csv,json,png}} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
