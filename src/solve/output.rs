//! What a driver needs of a solver and what one backward stage returns: the same contract for
//! the stochastic policy μ* and the game policy γ*, so that a driver (the Python binding, the
//! benches) treats both alike. The solvers implement [`StageSolver`] and build their
//! [`StageOutput`]; this module depends on neither.

use crate::solve::kernel::SimdPath;
use crate::Result;

/// A backward value iteration over the grid, one stage per call.
pub trait StageSolver: Sync {
    /// g at every grid point (f32, flat order with ζ1 fastest): V_K.
    fn costs(&self) -> Result<Vec<f32>>;

    /// Stage `stage` from V_{k+1} (`v_next`) and g (`costs`) on the kernel path `path`.
    fn stage(
        &self,
        stage: usize,
        costs: &[f32],
        v_next: &[f32],
        path: SimdPath,
    ) -> Result<StageOutput>;
}

/// One solved stage k.
#[derive(Debug, Clone, PartialEq)]
pub struct StageOutput {
    /// V_k (f32, flat state order).
    pub values: Vec<f32>,
    /// The UAV's command index per state, [`crate::solve::game::MIXED`] where γ* is mixed.
    pub actions: Vec<u8>,
    /// The kernel path that ran.
    pub simd: SimdPath,
    /// State-sample lookups (state × action × sample) for μ*; 0 for γ* (no sampling).
    pub lookups: u64,
    /// (slice, command) items for μ*; the number of states solved (one matrix game each) for
    /// γ*.
    pub items: u64,
    /// γ*: the largest |upper − lower| value gap over the mixed games; 0 for μ*.
    pub max_gap: f64,
    /// γ*: the rest of the equilibrium; `None` for μ*.
    pub tables: Option<GameTables>,
}

/// The equilibrium tables of a game stage besides the UAV's pure actions.
#[derive(Debug, Clone, PartialEq)]
pub struct GameTables {
    /// The target's action slot in D(v) where its strategy is pure, MIXED where mixed.
    pub target_pure: Vec<u8>,
    /// Flat indices of the mixed states, increasing (M of them).
    pub mixed_states: Vec<u32>,
    /// (M, |C|) row-major: γ over C at each mixed state.
    pub uav_mixed: Vec<f32>,
    /// (M, [`MAX_COLS`](crate::solve::matrix_game::MAX_COLS)) row-major: κ over the slots of D(v) at each mixed state (MAX_COLS is
    /// the most target actions |D(v)|).
    pub target_mixed: Vec<f32>,
    /// |C|: the row length of `uav_mixed`.
    pub n_commands: usize,
}
