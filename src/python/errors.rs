//! The one mapping of core errors (and panics) to Python exceptions.

use std::panic::AssertUnwindSafe;

use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::PyClass;

use crate::error::{ConfigError, SimError};

/// The message of a panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

pub(crate) fn internal(msg: String) -> PyErr {
    PyRuntimeError::new_err(format!(
        "internal error in skimmer's Rust core (please report): {msg}"
    ))
}

/// Runs `f`, turning a Rust panic into a Python `RuntimeError` (pyo3 would raise
/// `PanicException`, a `BaseException` that `except Exception` does not catch).
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => Err(internal(panic_message(payload.as_ref()))),
    }
}

/// The one answer to a call on an env (or batch) that another call is still inside: a step
/// released the GIL and another Python thread reached the same object (pyo3's own answer is a
/// bare "Already borrowed", or a `PanicException` where a method borrows by hand).
fn busy(name: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "skimmer {name} is busy: it is being stepped from another thread (or another call on it \
         has not returned); use one env from one thread at a time, or one env per thread"
    ))
}

/// Shared access to `slf` for a method, or [`busy`]: every method of `Env` and `BatchEnv` goes
/// through this or [`borrow_mut`], so concurrent use is always the same clean `RuntimeError`.
pub(crate) fn borrow<'py, T: PyClass>(slf: &Bound<'py, T>) -> PyResult<PyRef<'py, T>> {
    slf.try_borrow().map_err(|_| busy(T::NAME))
}

/// Exclusive access to `slf` for a method, or [`busy`].
pub(crate) fn borrow_mut<'py, T: PyClass<Frozen = pyo3::pyclass::boolean_struct::False>>(
    slf: &Bound<'py, T>,
) -> PyResult<PyRefMut<'py, T>> {
    slf.try_borrow_mut().map_err(|_| busy(T::NAME))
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

/// Bad input is a `ValueError`, a call too large for memory a `MemoryError`; a call out of
/// order or an integrator failure a `RuntimeError`.
pub(crate) fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::Action(_) | SimError::Input(_) | SimError::Config(_) => {
            PyValueError::new_err(e.to_string())
        }
        SimError::TooLarge(_) => PyMemoryError::new_err(e.to_string()),
        SimError::Interrupted => PyKeyboardInterrupt::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}
