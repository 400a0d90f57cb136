//! The one mapping of core errors (and panics) to Python exceptions.

use std::panic::AssertUnwindSafe;

use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::error::{ConfigError, SimError};
use crate::exclusive::{Exclusive, Held, Refusal};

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
/// released the GIL and another Python thread reached the same object.
fn busy(name: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "skimmer {name} is busy: it is being stepped from another thread (or another call on it \
         has not returned); use one env from one thread at a time, or one env per thread"
    ))
}

/// The answer to a call on an env (or batch) whose state this process inherited, through
/// `fork`, from a call that was inside it on another thread of the parent.
fn inherited(name: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "skimmer {name} was being stepped on another thread when this process was forked from \
         its parent; that step never finished here, so the state is unknown: call reset() (or \
         set_state()) first"
    ))
}

fn refused(r: Refusal, name: &str) -> PyErr {
    match r {
        Refusal::Busy => busy(name),
        Refusal::Inherited => inherited(name),
    }
}

/// The episode state behind `cell`, or the clean `RuntimeError` of [`busy`] or [`inherited`]:
/// every method of `Env` and `BatchEnv` that reads or writes it goes through this or
/// [`lock_anew`].
pub(crate) fn lock<'a, T>(cell: &'a Exclusive<T>, name: &str) -> PyResult<Held<'a, T>> {
    cell.lock().map_err(|r| refused(r, name))
}

/// [`lock`] for a call that sets the whole state (a reset, a restore): an inherited state is
/// first replaced by `fresh()`.
pub(crate) fn lock_anew<'a, T>(
    cell: &'a Exclusive<T>,
    name: &str,
    fresh: impl FnOnce() -> PyResult<T>,
) -> PyResult<Held<'a, T>> {
    cell.lock_or_replace(fresh).map_err(|r| refused(r, name))?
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
