//! Python binding of `nnftsmc-core`: the private module `nnftsmc._nnftsmc`.
//!
//! A shell: it converts Python values to core types (checking shapes and keys), turns every core
//! [`nnftsmc_core::Error`] into `ParameterError` (a `ValueError`) in [`errors`], and releases the GIL around
//! loops. No control logic lives here; the Python package `nnftsmc` builds scenarios, plots and the CLI on it.

mod convert;
mod errors;
mod params;
mod scenario;

use pyo3::prelude::*;

/// The compiled core of the `nnftsmc` package.
#[pymodule]
fn _nnftsmc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "ParameterError",
        m.py().get_type::<errors::ParameterError>(),
    )?;
    m.add("MAX_SEGMENTS", nnftsmc_core::trajectory::MAX_SEGMENTS)?;
    m.add_class::<params::PyQuadrotorParams>()?;
    m.add_function(wrap_pyfunction!(scenario::paper_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::reference, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::disturbance, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::check_scenario, m)?)?;
    Ok(())
}
