//! skimmer: the interfacial flight of the water-lily beetle (Mukundarajan et al.) as a
//! reinforcement-learning environment. Pure-Rust core; the pyo3 bindings live in `python/`
//! behind the `python` feature.
//!
//! The modules form layers, each using only the ones before it (`tests/layering.rs` checks
//! this): `error` → `model` (params, forces, state, contact, rhs) → `integrate` → `pool` →
//! `exclusive` → `sim` → `analysis` → `env` (tasks, config, the env) → `batch` → `python`.

pub mod analysis;
pub mod batch;
pub mod env;
pub mod error;
pub mod exclusive;
pub mod integrate;
pub mod model;
pub mod pool;
pub mod sim;
pub mod spread;

#[cfg(feature = "python")]
mod python;

pub use env::config::ActionLimits;
pub use env::config::TaskConfig;
pub use env::{AnyTask, TASKS};
pub use error::{ConfigError, SimError};
pub use integrate::{SimState, SolverOptions};
pub use model::forces::Model;
pub use model::params::{Meniscus, Params};
pub use sim::{simulate, SimResult, SimSetup};
