"""Quality of μ*/V_0 against samples per (state, action), for every ``[solver] sampling`` scheme,
measured against a high-sample plain-MC reference (issue: μ* with a tenth of the samples).

Grid: the paper's heading, roll and speed axes, horizon and period (Tables 1, 4–6) with coarser
positions (``--position-step``, default 18 m: 29 × 29 instead of 127 × 127), so that every solve
takes seconds. Every solve uses the roll library of the config's seed (the model is fixed;
only the samples change with the seed). Steps:

1. The reference: plain MC at ``--ref-samples`` (20,000) with two seeds, A and B. Its own error
   is estimated from their disagreement (RMS of V_A − V_B over √2, relative). The reference
   value is V_ref = V_A (so the errors below include its error, stated beside them); the
   reference command is μ_A.
2. Reference Q at ``--q-states`` stratified states: Q_ref(ζ, r) = g(ζ) + mean of V_1^A(q(ζ'))
   over ``--ref-samples`` fresh plain-MC transitions per command, with its standard error.
3. For every scheme, N_p in ``--samples`` and seed in ``--seeds``: the RMS and 99th-percentile
   relative error of V_0 against V_ref (over all states), the share of states whose command is
   μ_ref's, and the share of the Q states whose command's Q_ref lies within one reference
   standard error (of the difference) of the best command's. Mean over the seeds.
4. A log–log figure of the errors against N_p per scheme (``PREFIX.png``), the table
   (``PREFIX.csv``) and everything (``PREFIX.json``).

``--paper`` adds the paper-scale part: the full paper-stochastic solve (127² positions) with
plain MC at N_p = 1000 and with ``--scheme`` at N_p = ``--scheme-samples`` (default lattice at
100), both timed on this machine in the same run, ``uavtrack verify`` of the second (fresh
plain-MC samples), then a paired closed-loop check of the two policies on the stochastic
target (``--runs`` runs × ``--minutes`` min, common random numbers, 0 m/s wind).

Run: ``.venv/bin/python benches/sample_efficiency.py`` (about 25 minutes on 2 cores; every solve
is cached under ``--out`` by config digest and seed, so a rerun reuses them). Add ``--paper``
for another ~10 minutes.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

import uavtrack
from uavtrack import _core, model
from uavtrack.config import SAMPLINGS
from uavtrack.verify.grid import _actions, _flat, _point, _q, _stratified_states, _successors

REF_SEEDS = (1001, 1002)


def medium_config(step: float) -> uavtrack.Config:
    paper = uavtrack.load_preset("paper-stochastic")
    pos = paper.grid.position
    span = pos.stop - pos.start
    n = round(span / step)
    if abs(n * step - span) > 1e-9:
        raise SystemExit(f"--position-step {step}: must divide the paper's span {span} m")
    return paper.with_overrides(
        {
            "name": "medium-stochastic",
            "grid": {"position": {"start": pos.start, "stop": pos.stop, "step": step}},
        }
    )


def solve_with_library(
    cfg: uavtrack.Config, seed: int, *, keep_v1: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Backward value iteration as :func:`uavtrack.solve` runs it, but with the roll library of
    the config's own seed whatever the sampling ``seed``: every solve of the comparison shares
    one model (Section 3.2's library), so the errors measured are the sampler's alone."""
    u = cfg.uav
    solver = _core.StochasticSolver(
        cfg.axes_si(),
        cost=model.cost_params(cfg),
        uav={"airspeed_mean": u.airspeed, "airspeed_std": u.airspeed_std, "gravity": u.gravity},
        target=model.target_params(cfg),
        library=model.roll_library(cfg),
        roll_step=u.roll_step,
        period=cfg.solver.period,
        samples=cfg.solver.samples,
        seed=seed,
        sampling=cfg.solver.sampling,
        successor=cfg.solver.successor,
    )
    g = solver.costs(None)
    v, v1 = g, None
    for k in reversed(range(cfg.solver.horizon)):
        if k == 0 and keep_v1:
            v1 = v.astype(np.float64)
        out = solver.stage(k, g, v)
        v = out.values
    return v.astype(np.float64), out.actions, v1


def solved(
    cfg: uavtrack.Config, seed: int, out: Path, *, keep_v1: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, float]:
    """(V_0 f64, μ_0, V_1 or None, wall s) of ``cfg`` at sampling ``seed``, cached in ``out``."""
    f = out / f"solve-{cfg.digest()[:16]}-{seed}{'-v1' if keep_v1 else ''}.npz"
    if f.exists():
        z = np.load(f)
        return z["v0"], z["mu0"], (z["v1"] if keep_v1 else None), float(z["wall"])
    t = time.perf_counter()
    v0, mu0, v1 = solve_with_library(cfg, seed, keep_v1=keep_v1)
    wall = time.perf_counter() - t
    tmp = f.with_suffix(".tmp.npz")
    np.savez(tmp, v0=v0, mu0=mu0, wall=wall, **({"v1": v1} if keep_v1 else {}))
    tmp.replace(f)
    return v0, mu0, v1, wall


def reference_q(
    cfg: uavtrack.Config, v1: np.ndarray, n_states: int, n_samples: int, seed: int
) -> dict[str, np.ndarray]:
    """Q_ref and its standard error per command at ``n_states`` stratified states."""
    rng = np.random.default_rng(seed)
    idx = _stratified_states(cfg, n_states, rng)
    zeta = _point(cfg, idx)
    g = model.cost(zeta, cfg)
    lib = model.roll_library(cfg)
    c_deg = np.degrees(cfg.uav.roll_commands)
    n_c = len(c_deg)
    q = np.full((n_states, n_c), np.inf)
    se = np.zeros((n_states, n_c))
    for s in range(n_states):
        i4, v = int(idx[s, 3]), float(zeta[s, 4])
        t = model.sample_target(np.full(n_samples, v), cfg, seed=int(rng.integers(2**62)))
        for a in _actions(cfg, i4):
            u = model.sample_uav(
                float(c_deg[i4]),
                float(c_deg[a]),
                cfg,
                n=n_samples,
                seed=int(rng.integers(2**62)),
                library=lib,
            )
            vals = v1[_flat(cfg, _q(cfg, _successors(cfg, zeta[s], u, t)))]
            q[s, a] = g[s] + vals.mean()
            se[s, a] = vals.std(ddof=1) / math.sqrt(n_samples)
    return {"flat": _flat(cfg, idx), "q": q, "se": se}


def near_optimal(mu: np.ndarray, ref: dict[str, np.ndarray]) -> float:
    """Share of the Q states whose command's Q_ref is within one standard error (of the
    difference) of the best command's."""
    a = mu[ref["flat"]].astype(np.int64)
    rows = np.arange(a.size)
    best = np.argmin(ref["q"], axis=1)
    gap = ref["q"][rows, a] - ref["q"][rows, best]
    tol = np.hypot(ref["se"][rows, a], ref["se"][rows, best])
    return float(np.mean(gap <= tol))


def metrics(
    v0: np.ndarray,
    mu0: np.ndarray,
    v_ref: np.ndarray,
    mu_ref: np.ndarray,
    ref_q: dict[str, np.ndarray],
) -> dict[str, float]:
    e = np.abs(v0 - v_ref) / v_ref
    return {
        "rms": float(np.sqrt(np.mean(e**2))),
        "p99": float(np.percentile(e, 99)),
        "agree": float(np.mean(mu0 == mu_ref)),
        "near": near_optimal(mu0, ref_q),
    }


def figure(rows: list[dict[str, object]], ref_err: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for scheme in dict.fromkeys(str(r["sampling"]) for r in rows):
        sub = [r for r in rows if r["sampling"] == scheme]
        n = [int(r["samples"]) for r in sub]  # type: ignore[call-overload]
        for ax, key in zip(axes, ("rms", "p99", "disagree"), strict=True):
            y = [
                100 * (1 - float(r["agree"]))
                if key == "disagree"  # type: ignore[arg-type]
                else 100 * float(r[key])
                for r in sub
            ]  # type: ignore[arg-type]
            ax.loglog(n, y, "o-", label=scheme)
    axes[0].axhline(100 * ref_err, color="grey", ls=":", label="reference's own error")
    titles = (
        "V_0 RMS relative error (%)",
        "V_0 99th-percentile relative error (%)",
        "states whose command differs from μ_ref (%)",
    )
    for ax, title in zip(axes, titles, strict=True):
        ax.set_xlabel("N_p (samples per state and action)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)


def paper_part(args: argparse.Namespace, out: Path) -> dict[str, object]:
    from uavtrack.evaluate import evaluate
    from uavtrack.policy import Policy
    from uavtrack.sim import targets

    paper = uavtrack.load_preset("paper-stochastic")
    cfgs = {
        "mc-1000": paper,
        f"{args.scheme}-{args.scheme_samples}": paper.with_overrides(
            {"solver": {"sampling": args.scheme, "samples": args.scheme_samples}}
        ),
    }
    policies: dict[str, Policy] = {}
    walls: dict[str, float] = {}
    for label, cfg in cfgs.items():
        f = out / f"paper-{label}.npz"
        t = time.perf_counter()
        p = uavtrack.solve(cfg, seed=1)
        walls[label] = time.perf_counter() - t
        p.save(f)
        policies[label] = p
        print(
            f"paper scale, {label}: {walls[label]:.1f} s "
            f"({p.report.lookups_per_second:.3g} state-samples/s)",
            flush=True,
        )
    a, b = list(cfgs)
    from uavtrack.verify import verify

    rep = verify(policies[b], states=500)
    bell = next(c for c in rep.checks if c.name == "bellman")
    print(
        f"uavtrack verify of {b} (fresh plain-MC samples, 500 states): "
        f"{'passed' if rep.passed else 'FAILED'}; bellman: {bell.summary}",
        flush=True,
    )
    v_a, v_b = policies[a].values[0].astype(np.float64), policies[b].values[0].astype(np.float64)
    e = np.abs(v_b - v_a) / v_a
    agree = float(np.mean(policies[a].mu[0] == policies[b].mu[0]))
    ev = evaluate(
        [policies[a], policies[b]],
        targets.StochasticTarget(),
        minutes=args.minutes,
        runs=args.runs,
        seed=1,
    )
    d = ev.paired(ev.controllers[1], ev.controllers[0])
    res = {
        "wall_s": walls,
        "ratio": walls[a] / walls[b],
        "verify_passed": rep.passed,
        "verify_bellman": bell.summary,
        "v0_rms_between": float(np.sqrt(np.mean(e**2))),
        "agree_between": agree,
        "closed_loop": {
            "a": b,
            "b": a,
            "mean_a": d.mean_a,
            "mean_b": d.mean_b,
            "diff": d.mean,
            "ci": list(d.ci),
            "relative_pct": d.relative,
            "lost_a": d.lost_a,
            "lost_b": d.lost_b,
            "runs": args.runs,
            "minutes": args.minutes,
        },
    }
    print(
        f"paper scale: {b} {walls[b]:.1f} s vs {a} {walls[a]:.1f} s: {res['ratio']:.2f}x "
        f"faster; V_0 differs {100 * res['v0_rms_between']:.2f} % RMS, commands agree at "
        f"{100 * agree:.2f} %"
    )
    print(
        f"closed loop ({args.runs} runs x {args.minutes:g} min, stochastic target, paired): "
        f"avg g {b} {d.mean_a:.4f} vs {a} {d.mean_b:.4f}: {d.mean:+.4f} "
        f"[{d.ci[0]:+.4f}, {d.ci[1]:+.4f}] ({d.relative:+.2f} %); losses of sight "
        f"{d.lost_a} vs {d.lost_b}"
    )
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("out/sample_efficiency"))
    ap.add_argument("--position-step", type=float, default=18.0)
    ap.add_argument("--ref-samples", type=int, default=20000)
    ap.add_argument("--samples", default="25,50,100,200,500,1000")
    ap.add_argument("--samplers", default=",".join(SAMPLINGS))
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--q-states", type=int, default=600)
    ap.add_argument("--paper", action="store_true")
    ap.add_argument("--scheme", default="lattice", choices=[s for s in SAMPLINGS if s != "mc"])
    ap.add_argument("--scheme-samples", type=int, default=100)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--minutes", type=float, default=15.0)
    args = ap.parse_args()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    base = medium_config(args.position_step)
    samples = [int(s) for s in args.samples.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    schemes = args.samplers.split(",")
    for s in schemes:
        if s not in SAMPLINGS:
            raise SystemExit(f"--samplers: {s!r} is not one of {', '.join(SAMPLINGS)}")
    print(
        f"grid: {base.n_states:,} states ({args.position_step:g}-m positions), K = "
        f"{base.solver.horizon}, T = {base.solver.period:g} s",
        flush=True,
    )

    ref_cfg = base.with_overrides({"solver": {"samples": args.ref_samples}})
    v_ref, mu_ref, v1_ref, wall_ref = solved(ref_cfg, REF_SEEDS[0], out, keep_v1=True)
    v_b, mu_b, _, _ = solved(ref_cfg, REF_SEEDS[1], out)
    assert v1_ref is not None
    e_ab = (v_b - v_ref) / v_ref
    ref_err = float(np.sqrt(np.mean(e_ab**2)) / math.sqrt(2))
    print(
        f"reference: plain MC, N_p = {args.ref_samples}, seeds {REF_SEEDS}: {wall_ref:.0f} s "
        f"per solve; A vs B: V_0 {100 * np.sqrt(np.mean(e_ab**2)):.3f} % RMS, commands agree "
        f"at {100 * np.mean(mu_b == mu_ref):.2f} % -> the reference's own error "
        f"{100 * ref_err:.3f} % RMS",
        flush=True,
    )
    qf = out / f"refq-{ref_cfg.digest()[:16]}-{args.q_states}.npz"
    if qf.exists():
        ref_q = dict(np.load(qf))
    else:
        t = time.perf_counter()
        ref_q = reference_q(ref_cfg, v1_ref, args.q_states, args.ref_samples, seed=7)
        np.savez(qf, **ref_q)
        print(f"reference Q at {args.q_states} states: {time.perf_counter() - t:.0f} s", flush=True)
    near_a, near_b = near_optimal(mu_ref, ref_q), near_optimal(mu_b, ref_q)
    print(
        f"  the reference's own command is near-optimal at {100 * near_a:.1f} % of the Q "
        f"states (μ_B: {100 * near_b:.1f} %)"
    )

    rows: list[dict[str, object]] = []
    header = (
        f"{'sampling':9} {'N_p':>5} {'solve s':>8} {'V0 RMS %':>9} {'V0 p99 %':>9} "
        f"{'same cmd %':>10} {'near-opt %':>10}"
    )
    print(header)
    for scheme in schemes:
        for n in samples:
            cfg = base.with_overrides({"solver": {"samples": n, "sampling": scheme}})
            ms, walls = [], []
            for seed in seeds:
                v0, mu0, _, wall = solved(cfg, seed, out)
                ms.append(metrics(v0, mu0, v_ref, mu_ref, ref_q))
                walls.append(wall)
            row: dict[str, object] = {
                "sampling": scheme,
                "samples": n,
                "seeds": len(seeds),
                "wall_s": float(np.mean(walls)),
            }
            for k in ms[0]:
                vals = [m[k] for m in ms]
                row[k] = float(np.mean(vals))
                row[k + "_sd"] = float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0
            rows.append(row)
            print(
                f"{scheme:9} {n:>5} {row['wall_s']:>8.1f} {100 * row['rms']:>9.3f} "  # type: ignore[operator]
                f"{100 * row['p99']:>9.3f} {100 * row['agree']:>10.2f} "  # type: ignore[operator]
                f"{100 * row['near']:>10.1f}",
                flush=True,
            )  # type: ignore[operator]
    prefix = out / "sample_efficiency"
    figure(rows, ref_err, prefix.with_suffix(".png"))
    keys = list(rows[0])
    csv = prefix.with_suffix(".csv")
    tmp = csv.with_suffix(".tmp")
    tmp.write_text(
        ",".join(keys) + "\n" + "".join(",".join(str(r[k]) for k in keys) + "\n" for r in rows)
    )
    tmp.replace(csv)
    result: dict[str, object] = {
        "grid_states": base.n_states,
        "position_step": args.position_step,
        "ref_samples": args.ref_samples,
        "ref_seeds": REF_SEEDS,
        "ref_own_error": ref_err,
        "q_states": args.q_states,
        "seeds": seeds,
        "rows": rows,
    }
    if args.paper:
        result["paper"] = paper_part(args, out)
    js = prefix.with_suffix(".json")
    tmp = js.with_suffix(".tmp")
    tmp.write_text(json.dumps(result, indent=2))
    tmp.replace(js)
    print(f"wrote {prefix}.png, .csv, .json")


if __name__ == "__main__":
    main()
