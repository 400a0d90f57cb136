//! The one mapping of core errors (and panics) to Python exceptions.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::error::{ConfigError, SimError};

/// Runs `f`, turning a Rust panic into a Python `RuntimeError` (pyo3 would raise
/// `PanicException`, a `BaseException` that `except Exception` does not catch).
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in skimmer's Rust core (please report): {msg}"
            )))
        }
    }
}

/// Panics on purpose inside the guard (for the tests of panic handling).
#[pyfunction]
pub(crate) fn _debug_panic(msg: &str) -> PyResult<()> {
    guard(|| panic!("{msg}"))
}

/// Bad configuration: `ValueError` naming the key.
pub(crate) fn config_err(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Bad input is a `ValueError`; a call out of order or an integrator failure a `RuntimeError`.
pub(crate) fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::Action(_) | SimError::Input(_) | SimError::Config(_) => {
            PyValueError::new_err(e.to_string())
        }
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}
