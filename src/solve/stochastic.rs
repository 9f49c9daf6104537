//! The stochastic optimal control problem (Section 3.4): backward value iteration, eq. (27) with
//! the quantization q of eq. (19):
//!
//! V_K = g,  V_k(ζ) = g(ζ) + min_{r ∈ U(φ)} (1/N_p) Σ_i V_{k+1}(q(ζ'_i)),  μ_k = the arg-min.
//!
//! Sampling. For stage k, every (roll index, command) pair gets a pool of N_p UAV transitions
//! (Section 3.2) and every speed index a pool of N_p target transitions (Section 3.3), each from
//! its own seeded stream, placed by the scheme of [`Sampling`] (independent, Latin hypercube or
//! scrambled Sobol'). The (slice, command) item (ζ3, ζ4, ζ5, r) pairs UAV sample i with target
//! sample π(i), π a permutation drawn from the item's own stream (the identity for Sobol', whose
//! UAV and target pools are two halves of one point set), and applies the same sampled
//! transition to every position of the slice: ζ'₁₂ = R(−Δψ_g)(ζ₁₂ + R(ζ3)·d_a − d_g) with the
//! next (ζ3', ζ4', ζ5') common to the whole slice. The samples of an item are ordered by their
//! next slice (stable), so that consecutive gathers read the same slice of V_{k+1}.
//!
//! Summation. Per state, the sum over samples runs in that order, in f32 within blocks of
//! [`SAMPLE_BLOCK`] samples, each block added into an f64 total; the expectation is the total
//! over N_p. Q = g + expectation in f64; V_k is stored as f32.
//!
//! Ties. Commands are tried in the order: keep the current roll, then by increasing roll
//! command; a later command replaces the incumbent only if its Q is strictly smaller.

use crate::error::try_filled;
use crate::grid::Grid;
use crate::model::roll::RollLibrary;
use crate::model::target::{self, StochasticTargetParams, TargetSample};
use crate::model::uav::{self, StochasticUavParams, UavSample};
use crate::model::wind::Wind;
use crate::model::CostParams;
use crate::parallel::map_indices;
use crate::rng::{inverse_normal, rng_for};
use crate::solve::kernel::{accumulate_with, SimdPath, SliceShape, Sources, Successor, Warp};
use crate::solve::output::{StageOutput, StageSolver};
use crate::solve::sampling::{
    bits_to_unit, korobov_generator, lattice_point, open_unit, owen_scramble, permutation,
    sobol_bits, strata, stratified, Sampling, SOBOL_DIMS,
};
use crate::solve::transition::{check_grid, grid_costs, rigid_successors, Motion, WindHold};
use crate::{Error, Result};
use rand::Rng;
use rayon::prelude::*;

/// Stream id of the per-stage UAV sample pools.
pub const STREAM_POOL_UAV: u64 = 0x504f_4f4c_5541; // "POOLUA"
/// Stream id of the per-stage target sample pools.
pub const STREAM_POOL_TARGET: u64 = 0x504f_4f4c_5447; // "POOLTG"
/// Stream id of the per-item pairing permutations.
pub const STREAM_PAIRING: u64 = 0x5041_4952; // "PAIR"
/// Stream id of the per-pool strata permutations (Latin hypercube).
pub const STREAM_STRATA: u64 = 0x5354_5241_5441; // "STRATA"
/// Stream id of the per-point jitters (Latin hypercube).
pub const STREAM_POINTS: u64 = 0x504f_494e_5453; // "POINTS"
/// Stream id of the per-pool scramble seeds (Sobol').
pub const STREAM_SCRAMBLE: u64 = 0x5343_524d_424c; // "SCRMBL"
/// Pool kinds in the strata and scramble stream paths.
const POOL_UAV: u64 = 0;
const POOL_TARGET: u64 = 1;
/// Samples summed in f32 before each f64 flush.
pub const SAMPLE_BLOCK: usize = 64;
/// Rows of a slice processed together (keeps the accumulators in L1).
const ROW_BLOCK: usize = 8;

/// Everything that defines a stochastic solve.
#[derive(Debug, Clone)]
pub struct StochasticProblem {
    /// The grid Z: axes ζ1, ζ2 (m), ζ3 (rad, periodic), ζ4 (rad, the roll set C), ζ5 (m/s).
    pub grid: Grid,
    /// The cost g (eqs 11–12).
    pub cost: CostParams,
    /// The stochastic UAV (Table 5).
    pub uav: StochasticUavParams,
    /// The stochastic target (Table 4).
    pub target: StochasticTargetParams,
    /// The roll-response library Φ(φ0, r); its roll set must be the grid's ζ4 axis.
    pub library: RollLibrary,
    /// The roll step Δ (rad).
    pub roll_step: f64,
    /// The hold period T (s).
    pub period: f64,
    /// Samples per (state, action) N_p.
    pub samples: usize,
    /// How the pools' samples are drawn.
    pub sampling: Sampling,
    /// How V_{k+1} is read at a sampled successor: the nearest grid point (eq. 19), its
    /// bilinear interpolation in (ζ1, ζ2) or its trilinear one in (ζ1, ζ2, ζ3) (`kernel`,
    /// "Multilinear successors", "Trilinear successors").
    pub successor: Successor,
    /// The seed of every random stream.
    pub seed: u64,
    /// The steady wind of the planning model (issue 27, `model::wind`): its speed W and the
    /// points of the wind-direction axis ζ6; [`Wind::NONE`] is the paper's windless problem.
    pub wind: Wind,
}

/// The stream (stream id `id`, then the pool's path, then `extra`) of a pool's scheme.
fn pool_stream(seed: u64, id: u64, pool: &[u64], extra: &[u64]) -> crate::rng::StreamRng {
    let path: Vec<u64> = std::iter::once(id)
        .chain(pool.iter().copied())
        .chain(extra.iter().copied())
        .collect();
    rng_for(seed, &path)
}

/// A UAV sample as the rigid motion of eq. (9) (its end value: the roll φ').
fn uav_motion(u: &UavSample) -> Motion {
    Motion {
        dx: u.dx,
        dy: u.dy,
        dpsi: u.dpsi,
        end: u.roll_end,
    }
}

/// A target sample as the rigid motion of eq. (9) (its end value: the speed v').
fn target_motion(g: &TargetSample) -> Motion {
    Motion {
        dx: g.dx,
        dy: g.dy,
        dpsi: g.dpsi,
        end: g.v_next,
    }
}

/// One sample of an item, ready for the kernel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ItemSample {
    /// Flat index of the next (ζ3', ζ4', ζ5') slice (for a trilinear successor, the slice of the
    /// heading point at or below ζ3').
    pub next_slice: u32,
    /// For a trilinear successor, the slice of the next heading point (mod n3); else
    /// `next_slice`.
    pub next_hi: u32,
    /// For a trilinear successor, ζ3''s fraction of a heading step past `next_slice`'s; else 0.
    pub f3: f32,
    /// The rigid motion in grid units.
    pub warp: Warp,
    /// Index of the UAV sample in its pool.
    pub uav: u32,
    /// Index of the target sample in its pool.
    pub target: u32,
}

/// The sample pools of one stage.
#[derive(Debug, Clone)]
pub struct StagePools {
    /// [roll index · |C| + command index] → N_p UAV samples (empty where r ∉ U(φ)).
    pub uav: Vec<Vec<UavSample>>,
    /// [speed index] → N_p target samples.
    pub target: Vec<Vec<TargetSample>>,
}

/// The samples of one item with the raw transitions behind each warp, in the item's order.
#[derive(Debug, Clone, PartialEq)]
pub struct ItemDetail {
    /// The ordered samples, as the stage uses them.
    pub samples: Vec<ItemSample>,
    /// Per sample: its UAV transition.
    pub uav: Vec<UavSample>,
    /// Per sample: its target transition.
    pub target: Vec<TargetSample>,
}

/// Work done by one stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageStats {
    /// Sample lookups (state × action × sample).
    pub lookups: u64,
    /// (slice, action) items.
    pub items: u64,
}

impl StochasticProblem {
    /// Checks the problem's consistency (the config layer has checked each value).
    pub fn check(&self) -> Result<()> {
        check_grid(&self.grid)?;
        let ax = &self.grid.axes;
        let c = self.library.commands();
        let same = c.len() == ax[3].count
            && c.iter()
                .enumerate()
                .all(|(k, v)| (v - ax[3].value(k)).abs() < 1e-9);
        if !same {
            return Err(Error::invalid(
                "roll library",
                format!("{c:?}"),
                "the roll set C of the grid's ζ4 axis",
            ));
        }
        Wind::new(self.wind.speed, self.wind.directions)?;
        if self.n_states() > u32::MAX as usize {
            return Err(Error::invalid(
                "grid",
                self.n_states(),
                "fewer than 2^32 states with the wind-direction axis ζ6",
            ));
        }
        if self.samples == 0 || self.samples > u32::MAX as usize {
            return Err(Error::invalid(
                "samples",
                self.samples,
                "an integer in [1, 2^32)",
            ));
        }
        Ok(())
    }

    /// States per (ζ1, ζ2) slice.
    pub fn slice_len(&self) -> usize {
        self.grid.slice_len()
    }

    /// Number of (ζ3, ζ4, ζ5, ζ6) slices: the grid's (ζ3, ζ4, ζ5) slices times the points
    /// of the wind-direction axis.
    pub fn n_slices(&self) -> usize {
        self.grid.n_slices() * self.wind.directions
    }

    /// Number of states N_s: the grid's times the points of the wind-direction axis ζ6 (flat
    /// order ζ1 fastest, ζ6 slowest, so a windless problem's order is the grid's).
    pub fn n_states(&self) -> usize {
        self.grid.len() * self.wind.directions
    }

    /// Whether the problem is the windless one of the paper (W = 0, a one-point ζ6 axis).
    pub fn is_windless(&self) -> bool {
        self.wind.is_calm() && self.wind.directions == 1
    }

    /// The (i3, i4, i5, i6) indices of flat slice `s` (ζ6 slowest).
    pub fn unslice(&self, s: usize) -> [usize; 4] {
        let n = self.grid.n_slices();
        let (i3, i4, i5) = self.grid.unslice(s % n);
        [i3, i4, i5, s / n]
    }

    /// [`StochasticProblem::actions`] for a roll index that may lie outside C.
    pub fn checked_actions(&self, roll_index: usize) -> Result<Vec<usize>> {
        let n = self.grid.axes[3].count;
        if roll_index >= n {
            return Err(Error::invalid(
                "roll_index",
                roll_index,
                &format!("expected an index below {n}"),
            ));
        }
        Ok(self.actions(roll_index))
    }

    /// Command indices of U(C[i4]) (eq. 3) in tie-breaking order: keep the current roll first,
    /// then by increasing command.
    pub fn actions(&self, i4: usize) -> Vec<usize> {
        let c = self.library.commands();
        let mut a: Vec<usize> = (0..c.len())
            .filter(|&j| (c[j] - c[i4]).abs() <= self.roll_step + 1e-9)
            .collect();
        a.sort_by_key(|&j| (j != i4, j));
        a
    }

    /// g(ζ) at every grid point, as f32 (V_K, eq. 25). g does not involve the wind (eqs
    /// 11–12 see the UAV's heading and roll, not its track), so it repeats over ζ6.
    pub fn costs(&self) -> Result<Vec<f32>> {
        let g = grid_costs(&self.grid, &self.cost)?;
        if self.wind.directions == 1 {
            return Ok(g);
        }
        let mut all = Vec::new();
        crate::error::try_grow(&mut all, self.n_states(), "g at every grid point")?;
        for _ in 0..self.wind.directions {
            all.extend_from_slice(&g);
        }
        Ok(all)
    }

    /// The sample pools of stage `stage`, drawn by [`StochasticProblem::sampling`].
    pub fn pools(&self, stage: usize) -> Result<StagePools> {
        let n = self.library.commands().len();
        // The lattice's generator depends on N_p only: searched once per stage.
        let lattice = if self.sampling == Sampling::Lattice {
            korobov_generator(self.samples as u64)
        } else {
            [1; SOBOL_DIMS]
        };
        let mut uav = Vec::with_capacity(n * n);
        for i4 in 0..n {
            // The variance-reduced schemes give every command of a roll the same points
            // (common random numbers across the commands compared in one minimum).
            let points = (self.sampling != Sampling::Mc)
                .then(|| self.pool_points(&[POOL_UAV, stage as u64, i4 as u64], [0, 1], lattice));
            for j in 0..n {
                let entry_ok = self.library.entry(i4, j).is_ok();
                uav.push(match (&points, entry_ok) {
                    (_, false) => Vec::new(),
                    (None, true) => map_indices(self.samples, |i| {
                        let path = [STREAM_POOL_UAV, stage as u64, i4 as u64, j as u64, i as u64];
                        let mut rng = rng_for(self.seed, &path);
                        uav::sample_transition(&self.library, i4, j, &self.uav, &mut rng)
                    })
                    .into_iter()
                    .collect::<Result<Vec<_>>>()?,
                    (Some(pts), true) => map_indices(pts.len(), |i| {
                        uav::transition_from_unit(&self.library, i4, j, &self.uav, pts[i])
                    })
                    .into_iter()
                    .collect::<Result<Vec<_>>>()?,
                });
            }
        }
        let target = (0..self.grid.axes[4].count)
            .map(|i5| {
                let v = self.grid.axes[4].value(i5);
                if self.sampling == Sampling::Mc {
                    return map_indices(self.samples, |i| {
                        let path = [STREAM_POOL_TARGET, stage as u64, i5 as u64, i as u64];
                        let mut rng = rng_for(self.seed, &path);
                        target::sample_transition(v, &self.target, self.period, &mut rng)
                    });
                }
                let pts =
                    self.pool_points(&[POOL_TARGET, stage as u64, i5 as u64], [2, 3], lattice);
                map_indices(pts.len(), |i| {
                    let z = pts[i].map(inverse_normal);
                    target::transition_from_normals(v, &self.target, self.period, z)
                })
            })
            .collect();
        Ok(StagePools { uav, target })
    }

    /// The N_p points u ∈ (0, 1)² of pool `pool` (a stream path) in dimensions `dims` of the
    /// scheme's point set (`lattice`: the lattice's generator); not used by plain MC.
    fn pool_points(
        &self,
        pool: &[u64],
        dims: [usize; 2],
        lattice: [u64; SOBOL_DIMS],
    ) -> Vec<[f64; 2]> {
        let n = self.samples;
        match self.sampling {
            Sampling::Mc | Sampling::Lhs => {
                let st = strata(&mut pool_stream(self.seed, STREAM_STRATA, pool, &[]), n, 2);
                map_indices(n, |i| {
                    let mut rng = pool_stream(self.seed, STREAM_POINTS, pool, &[i as u64]);
                    let u0 = stratified(st[0][i], open_unit(&mut rng), n);
                    [u0, stratified(st[1][i], open_unit(&mut rng), n)]
                })
            }
            Sampling::Sobol => {
                let mut rng = pool_stream(self.seed, STREAM_SCRAMBLE, pool, &[]);
                let sc: [u32; SOBOL_DIMS] = std::array::from_fn(|_| rng.random());
                map_indices(n, |i| {
                    dims.map(|d| bits_to_unit(owen_scramble(sobol_bits(i as u32, d), sc[d])))
                })
            }
            Sampling::Lattice => {
                let mut rng = pool_stream(self.seed, STREAM_SCRAMBLE, pool, &[]);
                let shift: [f64; SOBOL_DIMS] = std::array::from_fn(|_| open_unit(&mut rng));
                map_indices(n, |i| {
                    dims.map(|d| lattice_point(i as u64, lattice[d], n as u64, shift[d]))
                })
            }
        }
    }

    /// The ordered samples of item (stage, ζ3, ζ4, ζ5 and ζ6 indices, command index). The
    /// pairing π does not depend on ζ6: the wind directions of one (ζ3, ζ4, ζ5) slice share
    /// their samples (common random numbers), so a windless problem draws what it always has.
    pub fn item_samples(
        &self,
        pools: &StagePools,
        stage: usize,
        idx: [usize; 4],
        command: usize,
    ) -> Vec<ItemSample> {
        let [i3, i4, i5, i6] = idx;
        let n = self.library.commands().len();
        let uav = &pools.uav[i4 * n + command];
        let tgt = &pools.target[i5];
        let np = self.samples;
        // π pairs UAV sample i with target sample π(i): drawn per item for plain MC, per slice
        // (common to its commands) for the Latin hypercube, the identity for the joint point
        // sets of Sobol' and the lattice.
        let perm: Vec<u32> = if self.sampling.pairs_by_index() {
            (0..np as u32).collect()
        } else {
            let path = [
                STREAM_PAIRING,
                stage as u64,
                i3 as u64,
                i4 as u64,
                i5 as u64,
                command as u64,
            ];
            let path = if self.sampling == Sampling::Mc {
                &path[..]
            } else {
                &path[..5]
            };
            permutation(&mut rng_for(self.seed, path), np)
        };
        self.order_samples(uav, tgt, [i3, i6], &perm)
    }

    /// The wind's part of a hold at ζ6 index `i6`; `None` for the windless problem.
    fn wind_hold(&self, i6: usize) -> Option<WindHold> {
        if self.is_windless() {
            return None;
        }
        let axis = self.wind.axis();
        let zeta6 = axis.value(i6);
        Some(WindHold {
            drift: self.wind.drift(zeta6, self.period),
            zeta6,
            axis,
        })
    }

    /// The item samples pairing UAV sample i with target sample `perm[i]` at heading index
    /// `i3` and wind-direction index `i6`, ordered (stably) by next slice.
    fn order_samples(
        &self,
        uav: &[UavSample],
        tgt: &[TargetSample],
        [i3, i6]: [usize; 2],
        perm: &[u32],
    ) -> Vec<ItemSample> {
        let hold = self.wind_hold(i6);
        let mut out: Vec<ItemSample> = perm
            .iter()
            .enumerate()
            .map(|(i, &it)| {
                let (iu, u, g) = (i as u32, &uav[i], &tgt[it as usize]);
                let (um, tm) = (uav_motion(u), target_motion(g));
                let heading = self.successor.interpolates_heading();
                let (next, warp) =
                    rigid_successors(&self.grid, i3, &um, &tm, hold.as_ref(), heading);
                ItemSample {
                    next_slice: next.slice as u32,
                    next_hi: next.hi as u32,
                    f3: next.f3,
                    warp,
                    uav: iu,
                    target: it,
                }
            })
            .collect();
        out.sort_by_key(|s| s.next_slice);
        out
    }

    /// The samples of item (stage, slice (i3, i4, i5, i6), command) with their raw
    /// transitions, after checking that the slice lies in the grid and the command in
    /// U(C\[i4\]).
    pub fn item_detail(&self, stage: usize, idx: [usize; 4], command: usize) -> Result<ItemDetail> {
        let [i3, i4, i5, i6] = idx;
        let ax = &self.grid.axes;
        if i3 >= ax[2].count || i4 >= ax[3].count || i5 >= ax[4].count {
            return Err(Error::SliceOutOfRange {
                slice: (i3, i4, i5),
                counts: (ax[2].count, ax[3].count, ax[4].count),
            });
        }
        if i6 >= self.wind.directions {
            return Err(Error::invalid(
                "i6",
                i6,
                &format!(
                    "a wind-direction index below {} (the ζ6 axis)",
                    self.wind.directions
                ),
            ));
        }
        let actions = self.actions(i4);
        if !actions.contains(&command) {
            return Err(Error::invalid(
                "command",
                command,
                &format!("expected one of U = {actions:?}"),
            ));
        }
        let pools = self.pools(stage)?;
        let samples = self.item_samples(&pools, stage, idx, command);
        let n = self.library.commands().len();
        let uav = &pools.uav[i4 * n + command];
        let tgt = &pools.target[i5];
        Ok(ItemDetail {
            uav: samples.iter().map(|s| uav[s.uav as usize]).collect(),
            target: samples.iter().map(|s| tgt[s.target as usize]).collect(),
            samples,
        })
    }

    /// [`StochasticProblem::solve_stage`] into new tables, as a [`StageOutput`] (the shape both
    /// solvers return).
    pub fn stage(
        &self,
        stage: usize,
        costs: &[f32],
        v_next: &[f32],
        path: SimdPath,
    ) -> Result<StageOutput> {
        let n = self.n_states();
        let mut values = try_filled(n, 0.0f32, "V_k of the stage")?;
        let mut actions = try_filled(n, 0u8, "μ_k of the stage")?;
        let stats = self.solve_stage(stage, costs, v_next, &mut values, &mut actions, path)?;
        Ok(StageOutput {
            values,
            actions,
            simd: path,
            lookups: stats.lookups,
            items: stats.items,
            max_gap: 0.0,
            tables: None,
        })
    }

    /// One backward stage of eq. (27): from V_{k+1} (`v_next`) and g (`costs`) to V_k (`v_out`)
    /// and μ_k (`mu_out`, command indices into C). Parallel over slices; each slice's result is
    /// independent of the others, so the output does not depend on the thread count.
    pub fn solve_stage(
        &self,
        stage: usize,
        costs: &[f32],
        v_next: &[f32],
        v_out: &mut [f32],
        mu_out: &mut [u8],
        path: SimdPath,
    ) -> Result<StageStats> {
        self.check()?;
        let n = self.n_states();
        for (name, len) in [
            ("costs", costs.len()),
            ("v_next", v_next.len()),
            ("v_out", v_out.len()),
            ("mu_out", mu_out.len()),
        ] {
            if len != n {
                return Err(Error::Shape(format!(
                    "{name}: {len} values; the grid has {n}"
                )));
            }
        }
        let pools = self.pools(stage)?;
        let (n1, n2) = (self.grid.axes[0].count, self.grid.axes[1].count);
        let shape = SliceShape::new(n1, n2);
        let p = self.slice_len();
        let inv_np = 1.0 / self.samples as f64;
        let items: u64 = v_out
            .par_chunks_mut(p)
            .zip(mu_out.par_chunks_mut(p))
            .enumerate()
            .map(|(s, (vo, mo))| {
                let [i3, i4, i5, i6] = self.unslice(s);
                let g = &costs[s * p..(s + 1) * p];
                let mut best = vec![f64::INFINITY; p];
                let mut acc32 = vec![0.0f32; shape.stride * n2];
                let mut acc64 = vec![0.0f64; p];
                let actions = self.actions(i4);
                for &cmd in &actions {
                    acc64.fill(0.0);
                    let samples = self.item_samples(&pools, stage, [i3, i4, i5, i6], cmd);
                    for block in samples.chunks(SAMPLE_BLOCK) {
                        for r0 in (0..n2).step_by(ROW_BLOCK) {
                            let rows = r0..(r0 + ROW_BLOCK).min(n2);
                            acc32[rows.start * shape.stride..rows.end * shape.stride].fill(0.0);
                            for smp in block {
                                let (lo, hi) = (smp.next_slice as usize, smp.next_hi as usize);
                                let src = Sources {
                                    lo: &v_next[lo * p..(lo + 1) * p],
                                    hi: &v_next[hi * p..(hi + 1) * p],
                                    f3: smp.f3,
                                };
                                accumulate_with(
                                    self.successor,
                                    path,
                                    &smp.warp,
                                    src,
                                    &mut acc32,
                                    shape,
                                    rows.clone(),
                                );
                            }
                            for j2 in rows {
                                let a = &acc32[j2 * shape.stride..j2 * shape.stride + n1];
                                for (t, &x) in acc64[j2 * n1..(j2 + 1) * n1].iter_mut().zip(a) {
                                    *t += x as f64;
                                }
                            }
                        }
                    }
                    for j in 0..p {
                        let q = g[j] as f64 + acc64[j] * inv_np;
                        if q < best[j] {
                            best[j] = q;
                            mo[j] = cmd as u8;
                        }
                    }
                }
                for (o, b) in vo.iter_mut().zip(&best) {
                    *o = *b as f32;
                }
                actions.len() as u64
            })
            .sum();
        Ok(StageStats {
            lookups: items * (self.samples * p) as u64,
            items,
        })
    }
}

impl StageSolver for StochasticProblem {
    fn costs(&self) -> Result<Vec<f32>> {
        StochasticProblem::costs(self)
    }

    fn stage(
        &self,
        stage: usize,
        costs: &[f32],
        v_next: &[f32],
        path: SimdPath,
    ) -> Result<StageOutput> {
        StochasticProblem::stage(self, stage, costs, v_next, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Axis;
    use crate::model::roll::RollModel;

    pub(crate) fn tiny(samples: usize) -> StochasticProblem {
        let c: Vec<f64> = [-30.0f64, -15.0, 0.0, 15.0, 30.0]
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let delta = 15f64.to_radians();
        let model = RollModel {
            natural_frequency: (2.5, 4.0),
            damping: (0.55, 1.0),
            dead_time: (0.0, 0.15),
            noise_std: 0.5f64.to_radians(),
            noise_tau: 0.3,
            library_size: 10,
            dt: 0.01,
        };
        let library = RollLibrary::generate(&model, &c, delta, 2.0, 3).unwrap();
        let pos = Axis::new("x", -120.0, 20.0, 13, false).unwrap();
        StochasticProblem {
            grid: Grid {
                axes: [
                    pos,
                    pos,
                    Axis::new("psi", 0.0, 60f64.to_radians(), 6, true).unwrap(),
                    Axis::new("phi", c[0], delta, 5, false).unwrap(),
                    Axis::new("v", 0.0, 6.0, 3, false).unwrap(),
                ],
            },
            cost: CostParams::paper(),
            uav: StochasticUavParams {
                airspeed_mean: 18.0,
                airspeed_std: 0.8,
                gravity: 9.81,
            },
            target: StochasticTargetParams {
                accel_std: 0.5,
                max_speed: 18.0,
                sigma_bar: 0.5,
                sigma_f: 0.1,
                nu1: 0.125,
                nu2: 0.5,
                min_turn_radius: 7.0,
            },
            library,
            roll_step: delta,
            period: 2.0,
            samples,
            sampling: Sampling::Mc,
            successor: Successor::Nearest,
            seed: 1,
            wind: Wind::NONE,
        }
    }

    fn solve(p: &StochasticProblem, path: SimdPath, threads: usize) -> (Vec<f32>, Vec<u8>) {
        crate::parallel::with_threads(Some(threads), || {
            let g = p.costs().unwrap();
            let mut v = g.clone();
            let mut out = vec![0.0; v.len()];
            let mut mu = vec![0u8; v.len()];
            assert_eq!(v.len(), p.n_states());
            for k in (0..3).rev() {
                p.solve_stage(k, &g, &v, &mut out, &mut mu, path).unwrap();
                std::mem::swap(&mut v, &mut out);
            }
            (v, mu)
        })
        .unwrap()
    }

    #[test]
    fn paths_and_thread_counts_agree_bit_for_bit() {
        for successor in Successor::ALL {
            for sampling in Sampling::ALL {
                let p = StochasticProblem {
                    sampling,
                    successor,
                    ..tiny(70)
                };
                let (v, mu) = solve(&p, SimdPath::Scalar, 1);
                for path in [SimdPath::Avx2, SimdPath::Avx512] {
                    if !path.is_available() {
                        continue;
                    }
                    let (v2, mu2) = solve(&p, path, 2);
                    let same = v.iter().zip(&v2).all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(same, "{sampling:?} {successor:?} {path:?}");
                    assert_eq!(mu, mu2, "{sampling:?} {successor:?} {path:?}");
                }
                assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0));
            }
        }
    }

    #[test]
    fn multilinear_successors_change_the_values_but_not_their_scale() {
        let near = solve(&tiny(70), SimdPath::Scalar, 1).0;
        let p = StochasticProblem {
            successor: Successor::Multilinear,
            ..tiny(70)
        };
        let lin = solve(&p, SimdPath::Scalar, 1).0;
        assert_ne!(near, lin);
        let mean = |v: &[f32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
        let (a, b) = (mean(&near), mean(&lin));
        assert!(
            (a - b).abs() < 0.1 * a,
            "mean V_0: nearest {a}, multilinear {b}"
        );
    }

    #[test]
    fn variance_reduced_pools_take_every_stratum() {
        // N_p equal to the library size: the Latin hypercube flies every trajectory once, and
        // its airspeeds and target normals fall one per equal-probability stratum.
        let base = tiny(10);
        let lhs = StochasticProblem {
            sampling: Sampling::Lhs,
            ..base.clone()
        };
        let pools = lhs.pools(0).unwrap();
        let n = lhs.library.commands().len();
        let entry = lhs.library.entry(2, 3).unwrap();
        let pool = &pools.uav[2 * n + 3];
        let mut used: Vec<usize> = pool
            .iter()
            .map(|s| {
                entry
                    .iter()
                    .position(|t| *t.last().unwrap() == s.roll_end)
                    .unwrap()
            })
            .collect();
        used.sort();
        used.dedup();
        assert_eq!(used.len(), 10);
        let mut strata: Vec<usize> = pool
            .iter()
            .map(|s| {
                let z = (s.airspeed - lhs.uav.airspeed_mean) / lhs.uav.airspeed_std;
                (crate::rng::normal_cdf(z) * 10.0) as usize
            })
            .collect();
        strata.sort();
        assert_eq!(strata, (0..10).collect::<Vec<_>>());
        let mut acc: Vec<usize> = pools.target[1]
            .iter()
            .map(|s| (crate::rng::normal_cdf(s.accel / lhs.target.accel_std) * 10.0) as usize)
            .collect();
        acc.sort();
        assert_eq!(acc, (0..10).collect::<Vec<_>>());
        // Plain MC keeps its pools: independent draws, not stratified.
        assert_ne!(base.pools(0).unwrap().uav[2 * n + 3], *pool);
    }

    #[test]
    fn sobol_items_pair_by_index() {
        let p = StochasticProblem {
            sampling: Sampling::Sobol,
            ..tiny(16)
        };
        let pools = p.pools(0).unwrap();
        let items = p.item_samples(&pools, 0, [1, 2, 1, 0], 3);
        assert!(items.iter().all(|s| s.uav == s.target));
        let mut idx: Vec<u32> = items.iter().map(|s| s.uav).collect();
        idx.sort();
        assert_eq!(idx, (0..16).collect::<Vec<_>>());
    }

    fn windy(samples: usize, speed: f64) -> StochasticProblem {
        StochasticProblem {
            wind: Wind::new(speed, 4).unwrap(),
            ..tiny(samples)
        }
    }

    #[test]
    fn windy_solves_agree_bit_for_bit_across_paths_threads_and_samplers() {
        for successor in Successor::ALL {
            for sampling in Sampling::ALL {
                let p = StochasticProblem {
                    sampling,
                    successor,
                    ..windy(40, 6.0)
                };
                let (v, mu) = solve(&p, SimdPath::Scalar, 1);
                for (path, threads) in [
                    (SimdPath::Scalar, 2),
                    (SimdPath::Avx2, 2),
                    (SimdPath::Avx512, 1),
                ] {
                    if !path.is_available() {
                        continue;
                    }
                    let (v2, mu2) = solve(&p, path, threads);
                    let same = v.iter().zip(&v2).all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(same, "{sampling:?} {successor:?} {path:?} {threads}");
                    assert_eq!(mu, mu2, "{sampling:?} {successor:?} {path:?}");
                }
            }
        }
    }

    #[test]
    fn calm_wind_axis_repeats_the_windless_solve() {
        // W = 0 on a four-point ζ6 axis: no drift, so every direction's block is the windless
        // solve up to the order of the f32 sums (a sample's next slice now names its direction,
        // which reorders the gathers); the configs give W = 0 a one-point axis, which is the
        // windless problem itself.
        let (v0, mu0) = solve(&tiny(30), SimdPath::Scalar, 1);
        let (v, mu) = solve(&windy(30, 0.0), SimdPath::Scalar, 1);
        let n = v0.len();
        assert_eq!(v.len(), 4 * n);
        for i6 in 0..4 {
            assert_eq!(&mu[i6 * n..(i6 + 1) * n], &mu0[..]);
            for (a, b) in v[i6 * n..(i6 + 1) * n].iter().zip(&v0) {
                assert!(
                    (a - b).abs() <= 1e-5 * b.abs(),
                    "direction {i6}: {a} against {b}"
                );
            }
        }
        // With wind the directions differ.
        let (vw, _) = solve(&windy(30, 6.0), SimdPath::Scalar, 1);
        assert_ne!(&vw[..n], &vw[2 * n..3 * n]);
    }

    #[test]
    fn still_target_drifts_by_the_wind() {
        // v = 0 and σ_a = 0: the target neither moves nor turns (σ_ω(0) = 0), so every sample's relative
        // motion is the UAV's air displacement rotated into the target frame plus W·T along ζ6.
        let mut p = windy(20, 6.0);
        p.target.accel_std = 0.0;
        let (i3, i6) = (1, 1);
        let d = p.item_detail(0, [i3, 2, 0, i6], 2).unwrap();
        let z3 = p.grid.axes[2].value(i3);
        let z6 = p.wind.axis().value(i6);
        let h = p.grid.axes[0].step;
        let n_slices = p.grid.n_slices();
        assert_eq!(d.samples.len(), 20);
        for ((s, u), t) in d.samples.iter().zip(&d.uav).zip(&d.target) {
            assert_eq!((t.dx, t.dy, t.dpsi), (0.0, 0.0, 0.0));
            let air = [
                z3.cos() * u.dx - z3.sin() * u.dy,
                z3.sin() * u.dx + z3.cos() * u.dy,
            ];
            // The warp's offset at lane (0, 0) is the source point of ζ = (x0, x0), in steps.
            let b1 = (s.warp.b1 as f64) / (1u32 << 14) as f64 - 0.5;
            let b2 = (s.warp.b2 as f64) / (1u32 << 14) as f64 - 0.5;
            let rel = [b1 * h - air[0], b2 * h - air[1]];
            let want = [12.0 * z6.cos(), 12.0 * z6.sin()];
            for k in 0..2 {
                assert!((rel[k] - want[k]).abs() < 1e-3 * h, "{rel:?} {want:?}");
            }
            // The wind's direction does not turn: the next slice keeps i6.
            assert_eq!(s.next_slice as usize / n_slices, i6);
        }
    }

    #[test]
    fn bad_wind_is_refused() {
        let p = StochasticProblem {
            wind: Wind {
                speed: -2.0,
                directions: 4,
            },
            ..tiny(5)
        };
        assert!(p.check().unwrap_err().to_string().contains("wind.speed"));
        let e = windy(5, 2.0).item_detail(0, [0, 0, 0, 4], 0).unwrap_err();
        assert!(e.to_string().contains("i6"), "{e}");
    }

    #[test]
    fn actions_prefer_keeping_the_roll() {
        let p = tiny(1);
        assert_eq!(p.actions(0), vec![0, 1]);
        assert_eq!(p.actions(2), vec![2, 1, 3]);
        assert_eq!(p.actions(4), vec![4, 3]);
    }
}
