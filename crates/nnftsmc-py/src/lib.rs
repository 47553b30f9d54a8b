//! Python binding of `nnftsmc-core`: the private module `nnftsmc._nnftsmc`.
use pyo3::prelude::*;

/// The compiled core of the `nnftsmc` package.
#[pymodule]
fn _nnftsmc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
