//! uavtrack: optimal roll-command policies for vision-based target tracking with a small UAV
//! (Quintero & Hespanha). The core is pure Rust; `python/` is the only PyO3 seam.

pub mod error;
pub mod export;
pub mod grid;
pub mod model;
pub mod parallel;
pub mod rng;
pub mod solve;
pub mod vision;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, Result};

/// The crate's version, recorded in every policy file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
