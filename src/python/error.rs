//! Core errors into Python exceptions, in one place.
//!
//! A reader error of the compact policy binary ([`Error::PolicyFormat`]) becomes
//! `uavtrack.exceptions.PolicyFormatError(message, kind)` (a ValueError; `kind` is the name of
//! the `uavtrack_policy::Error` variant), a file the OS cannot read ([`Error::Read`]) an
//! OSError, an allocation the allocator refused ([`Error::OutOfMemory`]) a MemoryError, and
//! every other core error a ValueError with the core's message.

use pyo3::exceptions::{PyMemoryError, PyOSError, PyValueError};
use pyo3::PyErr;

use crate::Error;

pyo3::import_exception!(uavtrack.exceptions, PolicyFormatError);

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match &e {
            Error::PolicyFormat(kind) => PolicyFormatError::new_err((e.to_string(), kind.name())),
            Error::Read { .. } => PyOSError::new_err(e.to_string()),
            Error::OutOfMemory { .. } => PyMemoryError::new_err(e.to_string()),
            _ => PyValueError::new_err(e.to_string()),
        }
    }
}

/// A ValueError for an argument the bindings cannot convert (a missing dict key, a wrong
/// number of axes): the binding layer's own errors, before the core is called.
pub(crate) fn value_error(message: String) -> PyErr {
    PyValueError::new_err(message)
}
