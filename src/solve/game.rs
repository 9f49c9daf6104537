//! The game-theoretic policy γ* (Section 2.4): backward value iteration of eqs (15)–(23) on the
//! grid Z with the quantization q of eq. (19).
//!
//! For each state ζ the matrix G_ij = g(ζ) + V_{k+1}(q(f(ζ, r_i, d_j))) (eq. 20) over
//! r_i ∈ U(φ) (increasing command) and d_j ∈ D(v) (the order of
//! [`GameTargetParams::action_set`]) uses the deterministic successors of Section 2.1: the UAV's
//! zero-order-hold step with first-order roll (eq. 1) and the target's (eq. 4). As in the
//! stochastic solve, one (UAV action, target action) pair moves every position of a slice by the
//! same rigid motion, so G is filled by one warped gather per pair and slice. Each G is then
//! solved exactly ([`super::matrix_game`]): V_k(ζ) is its value, γ_k(ζ) and κ_k(ζ) its
//! strategies.

use crate::error::try_grow;
use crate::grid::Grid;
use crate::model::target::{self, GameTargetParams};
use crate::model::uav::{self, UavParams};
use crate::model::CostParams;
use crate::solve::kernel::{accumulate, SimdPath, SliceShape, Warp};
use crate::solve::matrix_game::{self, MAX_COLS, MAX_ROWS};
use crate::solve::output::{GameTables, StageOutput, StageSolver};
use crate::solve::transition::{check_grid, grid_costs, rigid_successor, Motion};
use crate::{Error, Result};
use rayon::prelude::*;

/// Marks a mixed state in the pure-action tables (255): the code the policy binary's encoder
/// and reader use for "mixed" (`uavtrack_policy::MIXED_ACTION`), so tables go to the encoder
/// as they are.
pub const MIXED: u8 = uavtrack_policy::MIXED_ACTION;

/// Everything that defines a game solve.
#[derive(Debug, Clone)]
pub struct GameProblem {
    /// The grid Z: axes ζ1, ζ2 (m), ζ3 (rad, periodic), ζ4 (rad, the roll set C), ζ5 (m/s, W).
    pub grid: Grid,
    /// The cost g (eqs 11–12).
    pub cost: CostParams,
    /// The UAV (Table 2).
    pub uav: UavParams,
    /// The evasive target (Table 2).
    pub target: GameTargetParams,
    /// The roll step Δ (rad).
    pub roll_step: f64,
    /// The hold period T (s).
    pub period: f64,
}

/// One stage's policy tables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GameStage {
    /// V_k (f32, flat state order).
    pub values: Vec<f32>,
    /// The UAV's command index into C where its strategy is pure, [`MIXED`] where mixed.
    pub uav_pure: Vec<u8>,
    /// The target's action slot in D(v) where its strategy is pure, [`MIXED`] where mixed.
    pub target_pure: Vec<u8>,
    /// Flat indices of the states with a mixed equilibrium (no pure saddle), increasing.
    pub mixed_states: Vec<u32>,
    /// Per mixed state: γ over C (|C| entries, zero off U(φ)).
    pub uav_mixed: Vec<f32>,
    /// Per mixed state: κ over the slots of D(v) ([`MAX_COLS`] entries, zero past |D(v)|).
    pub target_mixed: Vec<f32>,
    /// Largest |upper − lower| value gap over the mixed games (a rounding-level check).
    pub max_gap: f64,
}

/// One (UAV action, target action) successor of a slice.
struct Successor {
    next_slice: usize,
    warp: Warp,
}

impl GameProblem {
    /// Checks the problem's consistency (the config layer has checked each value).
    pub fn check(&self) -> Result<()> {
        check_grid(&self.grid)?;
        let ax = &self.grid.axes;
        if self.commands().len() > 255 {
            return Err(Error::invalid(
                "roll set",
                self.commands().len(),
                "at most 255 commands",
            ));
        }
        for i5 in 0..ax[4].count {
            if self.target.action_set(ax[4].value(i5)).len() > MAX_COLS {
                return Err(Error::invalid("target actions", i5, "at most 9 per speed"));
            }
        }
        for i4 in 0..ax[3].count {
            if self.actions(i4).len() > MAX_ROWS {
                return Err(Error::invalid("roll actions", i4, "at most 3 per roll"));
            }
        }
        Ok(())
    }

    /// The roll set C (rad).
    pub fn commands(&self) -> Vec<f64> {
        let a = &self.grid.axes[3];
        (0..a.count).map(|k| a.value(k)).collect()
    }

    /// Command indices of U(C[i4]) (eq. 3), increasing.
    pub fn actions(&self, i4: usize) -> Vec<usize> {
        let c = self.commands();
        (0..c.len())
            .filter(|&j| (c[j] - c[i4]).abs() <= self.roll_step + 1e-9)
            .collect()
    }

    /// g(ζ) at every grid point, as f32 (V_K).
    pub fn costs(&self) -> Result<Vec<f32>> {
        grid_costs(&self.grid, &self.cost)
    }

    /// The successors of slice (i3, i4, i5) for every (UAV action, target action), row-major.
    fn successors(&self, i3: usize, i4: usize, i5: usize) -> (usize, usize, Vec<Successor>) {
        let ax = &self.grid.axes;
        let c = self.commands();
        let v = ax[4].value(i5);
        let ua = self.actions(i4);
        let ta = self.target.action_set(v);
        let mut out = Vec::with_capacity(ua.len() * ta.len());
        for &cmd in &ua {
            // UAV in its own initial frame (eq. 1, first-order roll).
            let u = uav::step([0.0, 0.0, 0.0, c[i4]], c[cmd], &self.uav, self.period);
            let um = Motion {
                dx: u[0],
                dy: u[1],
                dpsi: u[2],
                end: u[3],
            };
            for &(w, a) in &ta {
                // Target in its own initial frame (eq. 4).
                let t = target::step([0.0, 0.0, 0.0, v], w, a, self.period, self.target.max_speed);
                let tm = Motion {
                    dx: t[0],
                    dy: t[1],
                    dpsi: t[2],
                    end: t[3],
                };
                let (next_slice, warp) = rigid_successor(&self.grid, i3, &um, &tm);
                out.push(Successor { next_slice, warp });
            }
        }
        (ua.len(), ta.len(), out)
    }

    /// [`GameProblem::solve_stage`] as a [`StageOutput`], the shape both solvers return. The
    /// game stage is deterministic: unlike the stochastic one it takes no stage number (its
    /// result does not depend on k).
    pub fn stage(&self, costs: &[f32], v_next: &[f32], path: SimdPath) -> Result<StageOutput> {
        let st = self.solve_stage(costs, v_next, path)?;
        Ok(StageOutput {
            items: st.values.len() as u64,
            values: st.values,
            actions: st.uav_pure,
            simd: path,
            lookups: 0,
            max_gap: st.max_gap,
            tables: Some(GameTables {
                target_pure: st.target_pure,
                mixed_states: st.mixed_states,
                uav_mixed: st.uav_mixed,
                target_mixed: st.target_mixed,
                n_commands: self.grid.axes[3].count,
            }),
        })
    }

    /// One backward stage of eq. (16) with G from eq. (20): V_k and the equilibrium strategies
    /// from V_{k+1} (`v_next`) and g (`costs`). Parallel over slices, independent of the thread
    /// count.
    pub fn solve_stage(&self, costs: &[f32], v_next: &[f32], path: SimdPath) -> Result<GameStage> {
        self.check()?;
        let n = self.grid.len();
        for (name, len) in [("costs", costs.len()), ("v_next", v_next.len())] {
            if len != n {
                return Err(Error::Shape(format!(
                    "{name}: {len} values; the grid has {n}"
                )));
            }
        }
        let ax = &self.grid.axes;
        let (n1, n2) = (ax[0].count, ax[1].count);
        let p = n1 * n2;
        let shape = SliceShape::new(n1, n2);
        let nc = ax[3].count;
        let slices: Vec<_> = (0..n / p)
            .into_par_iter()
            .map(|s| {
                let (i3, i4, i5) = (
                    s % ax[2].count,
                    (s / ax[2].count) % nc,
                    s / (ax[2].count * nc),
                );
                let (m, k, succ) = self.successors(i3, i4, i5);
                let ua = self.actions(i4);
                // gathered[pair][state]
                let mut gathered = vec![0.0f32; succ.len() * shape.stride * n2];
                for (pair, sc) in succ.iter().enumerate() {
                    let acc =
                        &mut gathered[pair * shape.stride * n2..(pair + 1) * shape.stride * n2];
                    let src = &v_next[sc.next_slice * p..(sc.next_slice + 1) * p];
                    accumulate(path, &sc.warp, src, acc, shape, 0..n2);
                }
                let mut out = GameStage {
                    values: vec![0.0; p],
                    uav_pure: vec![0; p],
                    target_pure: vec![0; p],
                    ..GameStage::default()
                };
                let mut g = [0.0f64; MAX_ROWS * MAX_COLS];
                for j2 in 0..n2 {
                    for j1 in 0..n1 {
                        let st = j2 * n1 + j1;
                        let lane = j2 * shape.stride + j1;
                        let cost = costs[s * p + st] as f64;
                        for pair in 0..m * k {
                            g[pair] = cost + gathered[pair * shape.stride * n2 + lane] as f64;
                        }
                        let sol = matrix_game::solve(&g, m, k);
                        out.values[st] = sol.value as f32;
                        if sol.pure {
                            let i = sol.row.iter().position(|&x| x == 1.0).unwrap_or(0);
                            let j = sol.col.iter().position(|&x| x == 1.0).unwrap_or(0);
                            out.uav_pure[st] = ua[i] as u8;
                            out.target_pure[st] = j as u8;
                        } else {
                            out.uav_pure[st] = MIXED;
                            out.target_pure[st] = MIXED;
                            out.mixed_states.push((s * p + st) as u32);
                            let mut over_c = vec![0.0f32; nc];
                            for (slot, &cmd) in ua.iter().enumerate() {
                                over_c[cmd] = sol.row[slot] as f32;
                            }
                            out.uav_mixed.extend_from_slice(&over_c);
                            out.target_mixed.extend(sol.col.iter().map(|&x| x as f32));
                            out.max_gap = out.max_gap.max((sol.value - sol.lower_value).abs());
                        }
                    }
                }
                out
            })
            .collect();
        let mut stage = GameStage::default();
        try_grow(&mut stage.values, n, "V_k of the stage")?;
        try_grow(&mut stage.uav_pure, n, "γ_k's pure actions of the stage")?;
        try_grow(&mut stage.target_pure, n, "κ_k's pure actions of the stage")?;
        for sl in slices {
            stage.values.extend_from_slice(&sl.values);
            stage.uav_pure.extend_from_slice(&sl.uav_pure);
            stage.target_pure.extend_from_slice(&sl.target_pure);
            stage.mixed_states.extend_from_slice(&sl.mixed_states);
            stage.uav_mixed.extend_from_slice(&sl.uav_mixed);
            stage.target_mixed.extend_from_slice(&sl.target_mixed);
            stage.max_gap = stage.max_gap.max(sl.max_gap);
        }
        Ok(stage)
    }
}

impl StageSolver for GameProblem {
    fn costs(&self) -> Result<Vec<f32>> {
        GameProblem::costs(self)
    }

    /// The game stage is deterministic: the same for every stage number.
    fn stage(
        &self,
        _stage: usize,
        costs: &[f32],
        v_next: &[f32],
        path: SimdPath,
    ) -> Result<StageOutput> {
        GameProblem::stage(self, costs, v_next, path)
    }
}
