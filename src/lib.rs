//! skimmer: the interfacial flight of the water-lily beetle (Mukundarajan et al.) as a
//! reinforcement-learning environment. Pure-Rust core; the pyo3 bindings live in `python/`
//! behind the `python` feature.

pub mod analysis;
pub mod batch;
pub mod config;
pub mod contact;
pub mod dynamics;
pub mod env;
pub mod error;
pub mod forces;
pub mod integrate;
pub mod params;
pub mod sim;

#[cfg(feature = "python")]
mod python;

pub use config::{ActionLimits, TaskConfig, TaskKind};
pub use error::{ConfigError, SimError};
pub use forces::Model;
pub use integrate::{SimState, SolverOptions};
pub use params::{Meniscus, Params};
pub use sim::{simulate, SimResult, SimSetup};
