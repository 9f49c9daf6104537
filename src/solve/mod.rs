//! Dynamic programming over the grid Z: the stochastic policy μ* (eqs 25–27) and its hot kernel.

pub mod kernel;
pub mod stochastic;

pub use kernel::{SimdPath, Warp};
pub use stochastic::{StageStats, StochasticProblem};
