//! Task configuration files (`envs/<task>.toml`) and keyword overrides.
//!
//! A task file has `task = "takeoff" | "skim"` and the sections `[physics]` (overrides of
//! `envs/beetle.toml`), `[solver]`, `[action]` and one task section (`[takeoff]` or `[skim]`).
//! Every key is checked: unknown keys and bad values are errors naming the key.

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::env::task::{SkimTask, TakeoffTask};
use crate::error::ConfigError;
use crate::integrate::SolverOptions;
use crate::params::Params;

/// Lift and thrust limits; actions in [-1, 1] map linearly onto them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionLimits {
    /// Lift amplitude bounds, in units of body weight (q = L / m g).
    pub q_min: f64,
    pub q_max: f64,
    /// Thrust-to-lift ratio bounds (body-angle range).
    pub p_min: f64,
    pub p_max: f64,
    /// Muscle limit on the total wing-force amplitude q·√(1+p²); larger requests scale q down.
    pub force_max: f64,
}

impl ActionLimits {
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (k, v) in [
            ("q_min", self.q_min),
            ("q_max", self.q_max),
            ("p_min", self.p_min),
            ("p_max", self.p_max),
            ("force_max", self.force_max),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::invalid(k, v, "must be a finite number >= 0"));
            }
        }
        if self.q_max < self.q_min {
            return Err(ConfigError::invalid(
                "q_max",
                self.q_max,
                "must be >= q_min",
            ));
        }
        if self.p_max < self.p_min {
            return Err(ConfigError::invalid(
                "p_max",
                self.p_max,
                "must be >= p_min",
            ));
        }
        if self.force_max <= 0.0 {
            return Err(ConfigError::invalid(
                "force_max",
                self.force_max,
                "must be > 0",
            ));
        }
        Ok(())
    }
}

/// Which task a config describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskKind {
    Takeoff,
    Skim,
}

/// A whole task configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskConfig {
    pub task: TaskKind,
    pub physics: Params,
    pub solver: SolverOptions,
    pub action: ActionLimits,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub takeoff: Option<TakeoffTask>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skim: Option<SkimTask>,
}

/// Sets the keys of `overrides` in `table`, refusing keys `table` does not already have.
pub fn merge_known(
    section: &str,
    table: &mut toml::Table,
    overrides: &toml::Table,
) -> Result<(), ConfigError> {
    for (k, v) in overrides {
        match table.get_mut(k) {
            Some(slot) => *slot = v.clone(),
            None => {
                let known: Vec<&str> = table.keys().map(String::as_str).collect();
                return Err(ConfigError::Unknown {
                    key: format!("{section}.{k}"),
                    known: known.join(", "),
                });
            }
        }
    }
    Ok(())
}

fn section_mut<'a>(
    root: &'a mut toml::Table,
    name: &str,
) -> Result<&'a mut toml::Table, ConfigError> {
    match root.get_mut(name) {
        Some(toml::Value::Table(t)) => Ok(t),
        Some(_) => Err(ConfigError::invalid(
            name,
            "(not a table)",
            "must be a [section]",
        )),
        None => Err(ConfigError::Parse(format!("missing section [{name}]"))),
    }
}

/// Replaces `root[name]` by `defaults` with the section's keys merged in (unknown keys error).
fn fill_defaults<T: serde::Serialize>(
    root: &mut toml::Table,
    name: &str,
    defaults: &T,
) -> Result<(), ConfigError> {
    let over = match root.remove(name) {
        Some(toml::Value::Table(t)) => t,
        None => toml::Table::new(),
        Some(_) => {
            return Err(ConfigError::invalid(
                name,
                "(not a table)",
                "must be a [section]",
            ))
        }
    };
    let mut table = toml::Table::try_from(defaults).map_err(ConfigError::parse)?;
    merge_known(name, &mut table, &over)?;
    root.insert(name.into(), toml::Value::Table(table));
    Ok(())
}

impl TaskConfig {
    /// Parses a task file's text, applies `overrides` (keys `key` or `section.key`), validates.
    pub fn from_toml_str(text: &str, overrides: &toml::Table) -> Result<Self, ConfigError> {
        let mut root: toml::Table = text.parse().map_err(ConfigError::parse)?;
        // [physics] in a task file only overrides the beetle defaults; [solver] likewise fills
        // in the solver defaults, so every solver key can be overridden.
        fill_defaults(&mut root, "physics", &Params::default())?;
        fill_defaults(&mut root, "solver", &SolverOptions::default())?;

        let task_section = match root.get("task") {
            Some(toml::Value::String(s)) => s.clone(),
            _ => {
                return Err(ConfigError::Parse(
                    "missing `task = \"takeoff\" | \"skim\"`".into(),
                ))
            }
        };
        let sections = ["physics", "solver", "action", task_section.as_str()];
        for (key, value) in overrides {
            let (sec, k) = match key.split_once('.') {
                Some((s, k)) => (s.to_string(), k.to_string()),
                None => {
                    let mut hits = Vec::new();
                    for s in sections {
                        if let Some(toml::Value::Table(t)) = root.get(s) {
                            if t.contains_key(key) {
                                hits.push(s);
                            }
                        }
                    }
                    match hits.as_slice() {
                        [s] => (s.to_string(), key.clone()),
                        [] => {
                            let mut known = Vec::new();
                            for s in sections {
                                if let Some(toml::Value::Table(t)) = root.get(s) {
                                    known.extend(t.keys().cloned());
                                }
                            }
                            return Err(ConfigError::Unknown {
                                key: key.clone(),
                                known: known.join(", "),
                            });
                        }
                        _ => {
                            return Err(ConfigError::invalid(
                                key,
                                "(ambiguous)",
                                "appears in several sections; write `section.key`",
                            ))
                        }
                    }
                }
            };
            let mut one = toml::Table::new();
            one.insert(k, value.clone());
            merge_known(&sec, section_mut(&mut root, &sec)?, &one)?;
        }
        let cfg: TaskConfig = toml::Value::Table(root)
            .try_into()
            .map_err(ConfigError::parse)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The whole resolved config as a task file ([`TaskConfig::from_toml_str`] reads it back).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a TaskConfig always serialises")
    }

    /// Reads `path` (a task file) and applies `overrides`.
    pub fn from_file(path: &Path, overrides: &toml::Table) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_toml_str(&text, overrides)
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.physics.validate()?;
        self.solver.validate()?;
        self.action.validate()?;
        match self.task {
            TaskKind::Takeoff => self
                .takeoff
                .as_ref()
                .ok_or_else(|| {
                    ConfigError::Parse("task = \"takeoff\" needs a [takeoff] section".into())
                })?
                .validate(),
            TaskKind::Skim => self
                .skim
                .as_ref()
                .ok_or_else(|| ConfigError::Parse("task = \"skim\" needs a [skim] section".into()))?
                .validate(),
        }
    }
}
