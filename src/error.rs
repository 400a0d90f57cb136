//! Error types of the core. The binding layer maps them to Python exceptions.

use std::fmt::Display;
use thiserror::Error;

/// A configuration that cannot be used: it names the field and the bad value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    #[error("invalid value for `{field}`: {value} ({reason})")]
    Invalid {
        field: String,
        value: String,
        reason: String,
    },
    #[error("unknown config key `{key}`; known keys: {known}")]
    Unknown { key: String, known: String },
    #[error("malformed config: {0}")]
    Parse(String),
    #[error("cannot read config file `{path}`: {reason}")]
    Io { path: String, reason: String },
}

impl ConfigError {
    pub fn invalid(field: &str, value: impl Display, reason: &str) -> Self {
        ConfigError::Invalid {
            field: field.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }
    pub fn parse(e: impl Display) -> Self {
        ConfigError::Parse(e.to_string())
    }
}

/// A step or simulation that cannot proceed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    #[error("invalid action: {0}")]
    Action(String),
    #[error("invalid input: {0}")]
    Input(String),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("integrator budget exceeded at t = {t} s: {what}")]
    Budget { t: f64, what: &'static str },
    #[error("integrator step size underflow at t = {t} s (h = {h} s)")]
    StepUnderflow { t: f64, h: f64 },
    #[error("non-finite state at t = {t} s")]
    NonFinite { t: f64 },
    #[error("{0}")]
    State(String),
    /// The call would need more memory or work than the documented limits allow.
    #[error("too large: {0}")]
    TooLarge(String),
    /// Stopped on request (Ctrl-C in Python) before it finished.
    #[error("interrupted")]
    Interrupted,
}
