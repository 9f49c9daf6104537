//! Dynamic programming over the grid Z: the stochastic policy μ* (eqs 25–27), the game policy
//! γ* (eqs 15–23), their shared hot kernel and the exact matrix-game solver.

pub mod game;
pub mod kernel;
pub mod matrix_game;
pub mod output;
pub mod sampling;
pub mod stochastic;
pub mod transition;

pub use game::{GameProblem, GameStage, MIXED};
pub use kernel::{SimdPath, Warp};
pub use output::{GameTables, StageOutput, StageSolver};
pub use sampling::Sampling;
pub use stochastic::{ItemDetail, StageStats, StochasticProblem};
