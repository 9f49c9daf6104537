//! Typed errors of the core; the bindings (`python/error.rs`) convert them into Python
//! exceptions in one place.

use thiserror::Error;

/// Every failure the core can report. Messages name the offending argument, value and what is
/// accepted, because they reach users verbatim.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// An argument is outside what the function accepts.
    #[error("{name} = {value}: {expected}")]
    InvalidArgument {
        name: String,
        value: String,
        expected: String,
    },
    /// Array arguments whose lengths or shapes disagree.
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// An array argument whose shape is not one the function accepts.
    #[error("{name}: shape {shape:?}; expected {expected}")]
    ArrayShape {
        name: String,
        shape: Vec<usize>,
        expected: String,
    },
    /// An array argument with NaN or infinite entries where only finite ones are accepted.
    #[error("{name}: NaN or infinity; expected {expected}")]
    NotFinite { name: String, expected: String },
    /// A (ζ3, ζ4, ζ5) slice index outside the grid.
    #[error("slice {slice:?}: expected indices below {counts:?}")]
    SliceOutOfRange {
        slice: (usize, usize, usize),
        counts: (usize, usize, usize),
    },
    /// A data file (for example measured roll responses) that cannot be used.
    #[error("{path}: {message}")]
    File { path: String, message: String },
    /// A file that cannot be read at all (the operating system's error in `message`).
    #[error("{path}: {message}")]
    Read { path: String, message: String },
    /// Policy tables that the encoder of the compact binary refuses.
    #[error(transparent)]
    Encode(#[from] uavtrack_policy::encode::EncodeError),
    /// A compact policy binary that the reader refuses (or a lookup in it that fails).
    #[error("policy binary: {0}")]
    PolicyFormat(#[from] uavtrack_policy::Error),
    /// An allocation of a whole-grid array that the allocator refused.
    #[error(
        "out of memory: {what} needs {bytes} bytes more ({mib:.0} MiB), which cannot be \
         allocated; shrink the grid (fewer or wider axis steps)",
        mib = *bytes as f64 / 1048576.0
    )]
    OutOfMemory { what: String, bytes: u64 },
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// A vector of `n` copies of `value`, or [`Error::OutOfMemory`] naming `what` where the
/// allocator refuses it (instead of the abort of `vec!`): for the arrays that grow with the
/// grid.
pub fn try_filled<T: Clone>(n: usize, value: T, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    try_grow(&mut v, n, what)?;
    v.resize(n, value);
    Ok(v)
}

/// Reserves room for `n` more elements in `v`, or [`Error::OutOfMemory`] naming `what`.
pub fn try_grow<T>(v: &mut Vec<T>, n: usize, what: &str) -> Result<()> {
    v.try_reserve_exact(n).map_err(|_| Error::OutOfMemory {
        what: what.to_string(),
        bytes: (n as u64).saturating_mul(std::mem::size_of::<T>() as u64),
    })
}

impl Error {
    /// Shorthand for [`Error::InvalidArgument`].
    pub fn invalid(name: &str, value: impl std::fmt::Display, expected: &str) -> Self {
        Error::InvalidArgument {
            name: name.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }
}
