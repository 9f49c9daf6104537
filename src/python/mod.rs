//! PyO3 bindings (feature `python`): numpy in and out, core errors into Python exceptions, heavy
//! work with the GIL released. No logic lives here: each function converts its arguments
//! (`convert`), calls the core, and converts the result back; `error` maps the core's errors
//! onto Python exceptions in one place. One file per core module: `model` (crate::model and
//! the grid), `solve` (crate::solve), `export` (crate::export, the policy binary), `vision` (crate::vision, the camera's
//! compiled frame step).

mod convert;
mod error;
mod export;
mod model;
mod solve;
mod vision;

use pyo3::prelude::*;

/// The compiled core of uavtrack.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", crate::VERSION)?;
    model::register(m)?;
    solve::register(m)?;
    export::register(m)?;
    vision::register(m)?;
    Ok(())
}
