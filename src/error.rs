//! Typed errors of the core; `python.rs` converts them into Python exceptions in one place.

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
    /// A data file (for example measured roll responses) that cannot be used.
    #[error("{path}: {message}")]
    File { path: String, message: String },
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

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
