//! Reader of uavtrack's compact embedded policy format (specification: `FORMAT.md` in this
//! crate).
//!
//! A policy file holds the roll-command policy of Quintero & Hespanha's vision-based UAV target
//! tracking on the grid Z of five uniform axes (ζ1, ζ2 positions, ζ3 relative heading, ζ4 roll,
//! ζ5 target speed): per stage, for every state, a command index into the roll set C, or for a
//! game policy γ* a mixed strategy over C, and optionally the value V_k quantized to 16 bits.
//! The tables are run-length coded per (ζ1, ζ2) slice with checkpoints, so a lookup decodes at
//! most R rows of one slice (R is the file's checkpoint spacing, typically 16).
//!
//! The reader is `no_std`, has no dependencies, never allocates, and reads the file in place
//! (`&[u8]`, for instance a table in flash): [`PolicyFile::open`] validates everything it can
//! without decoding the bodies (magic, version, sizes, every offset and length, the CRC-32),
//! and every later read is bounds-checked, so no byte string makes it panic.
//!
//! ```
//! # fn demo(bytes: &[u8]) -> Result<(), uavtrack_policy::Error> {
//! use uavtrack_policy::{Action, PolicyFile};
//! let policy = PolicyFile::open(bytes)?;
//! // ζ = (m, m, rad, rad, m/s); stage slot 0 is stage 0, the receding-horizon controller's.
//! match policy.lookup(0, [12.0, -40.0, 0.5, 0.0, 8.0])? {
//!     Action::Command(i) => {
//!         let _roll_rad = policy.command_rad(i as usize);
//!     }
//!     Action::Mixed(d) => {
//!         let _i = d.pick(0x1234); // 15 random bits
//!     }
//! }
//! # Ok(()) }
//! ```
//!
//! The feature `alloc` adds the encoder, the module `encode` (it needs `alloc` for its output and
//! working buffers; the reader never does). Without features the crate uses only `core`.

#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(
    clippy::indexing_slicing,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::unreachable,
    clippy::todo
)]
#![cfg_attr(
    test,
    allow(clippy::indexing_slicing, clippy::unwrap_used, clippy::panic)
)]

#[cfg(feature = "alloc")]
extern crate alloc;

mod bits;
mod bytes;
mod crc;
mod decode;
#[cfg(feature = "alloc")]
pub mod encode;
mod error;
mod file;
pub mod format;
mod library;
mod types;

pub use crc::{crc32, Crc32};
pub use error::Error;
pub use file::PolicyFile;
pub use format::{
    CHECKSUM_SIZE, FLAG_MIXED, FLAG_VALUES, HEADER_SIZE, LIBRARY_MAGIC, LIBRARY_VERSION, MAGIC,
    MAX_COMMANDS, PROB_BITS, PROB_ONE, VERSION,
};
pub use library::{Member, PolicyLibrary};
pub use types::{Action, Axis, Distribution, StageInfo, MIXED_ACTION};
