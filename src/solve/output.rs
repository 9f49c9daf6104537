//! What one backward stage returns: the same shape for the stochastic policy μ* and the game
//! policy γ*, so that a driver treats both alike.

use crate::solve::game::GameStage;
use crate::solve::kernel::SimdPath;
use crate::solve::stochastic::StageStats;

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

impl StageOutput {
    /// A stochastic stage: V_k, μ_k and the work counts.
    pub fn stochastic(
        values: Vec<f32>,
        actions: Vec<u8>,
        stats: StageStats,
        simd: SimdPath,
    ) -> Self {
        StageOutput {
            values,
            actions,
            simd,
            lookups: stats.lookups,
            items: stats.items,
            max_gap: 0.0,
            tables: None,
        }
    }

    /// A game stage over a grid of |C| = `n_commands` commands.
    pub fn game(stage: GameStage, n_commands: usize, simd: SimdPath) -> Self {
        StageOutput {
            items: stage.values.len() as u64,
            values: stage.values,
            actions: stage.uav_pure,
            simd,
            lookups: 0,
            max_gap: stage.max_gap,
            tables: Some(GameTables {
                target_pure: stage.target_pure,
                mixed_states: stage.mixed_states,
                uav_mixed: stage.uav_mixed,
                target_mixed: stage.target_mixed,
                n_commands,
            }),
        }
    }
}
