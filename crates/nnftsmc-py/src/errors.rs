//! The one place where a core [`Error`] becomes a Python exception.

use nnftsmc_core::Error;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::create_exception!(
    nnftsmc,
    ParameterError,
    PyValueError,
    "A parameter failed validation. A `ValueError`; its `parameter` attribute names the parameter."
);

/// `ParameterError` (a `ValueError`) from a core error. `context`, when given, is the path of the value in the
/// caller's input (e.g. `"reference.x"`, `"gains['position.k1']"`): it prefixes the message and becomes the
/// exception's `parameter`; otherwise the core error's own parameter name is used.
pub(crate) fn value_error(error: Error, context: Option<&str>) -> PyErr {
    match context {
        Some(c) => invalid(c, format_args!("{c}: {error}")),
        None => invalid(error.parameter(), error),
    }
}

/// `ParameterError` for input the binding rejects before the core sees it (a missing key, a wrong shape or
/// type, an unknown key): `parameter` names the value, `message` says what is wrong (and names it too).
pub(crate) fn invalid(parameter: &str, message: impl std::fmt::Display) -> PyErr {
    let message = message.to_string();
    Python::attach(|py| {
        let err = ParameterError::new_err(message);
        // Setting an attribute on a fresh exception instance cannot fail short of memory exhaustion; the
        // message already names the parameter, so a failure here loses nothing essential.
        let _ = err.value(py).setattr("parameter", parameter);
        err
    })
}

/// Shorthand for `map_err` on core results.
pub(crate) trait IntoPyResult<T> {
    /// The result with a core error turned into `ParameterError`.
    fn py(self) -> PyResult<T>;
    /// As [`IntoPyResult::py`], naming the value's path in the caller's input.
    fn py_in(self, context: &str) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for Result<T, Error> {
    fn py(self) -> PyResult<T> {
        self.map_err(|e| value_error(e, None))
    }
    fn py_in(self, context: &str) -> PyResult<T> {
        self.map_err(|e| value_error(e, Some(context)))
    }
}
