//! The pyo3 module `skimmer._core`: conversions, GIL release and error mapping only; the
//! physics, the tasks and every default live in the core.

mod batch;
mod convert;
mod env;
mod errors;
mod interrupt;
mod science;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::PyEnv>()?;
    m.add_class::<env::PyActionMap>()?;
    m.add_class::<batch::PyBatchEnv>()?;
    science::register(m)?;
    m.add_function(wrap_pyfunction!(errors::_debug_panic, m)?)?;
    m.add_function(wrap_pyfunction!(interrupt::_at_exit, m)?)?;
    // Before the interpreter stops daemon threads, no thread may be on its way back to the GIL
    // from a skimmer frame (src/python/interrupt.rs).
    m.py()
        .import("atexit")?
        .call_method1("register", (m.getattr("_at_exit")?,))?;
    m.add_function(wrap_pyfunction!(env::state_with_stream, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("OBS_LIMIT", crate::env::OBS_LIMIT)?;
    Ok(())
}
