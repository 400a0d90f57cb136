//! The environment layer: tasks, their configs, the env itself, observations, infos and state
//! bytes. The task registry is `tasks/mod.rs`; this file holds the benchmark levels.
//!
//! Adding a task: see `tasks/mod.rs`.
//! Adding a benchmark level (a variant of a task): write `envs/levels/<name>.toml` with `task`,
//! `description` and only the keys that differ, and add one `level!` line to [`LEVELS`].

pub mod config;
pub mod environment;
pub mod info;
pub mod obs;
pub mod reach;
pub mod snapshot;
pub mod task;
pub mod tasks;
pub mod variation;

use std::path::Path;

use crate::env::config::TaskConfig;
use crate::env::task::{arguments, Argument};
use crate::error::ConfigError;

pub use environment::{Env, StartState, StepResult};
pub use info::{Failure, StepInfo, FIELDS};
pub use obs::{observation, OBS_DIM, OBS_LIMIT};
pub use snapshot::{EnvSnapshot, Phase};
pub use tasks::{task_info, AnyTask, TaskInfo, TASKS};

/// A benchmark level: a registered variant of a task, whose file holds only what differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LevelInfo {
    pub name: &'static str,
    pub id: &'static str,
    /// `envs/levels/<file>`: `task = "…"`, `description = "…"` and the changed sections.
    pub toml: &'static str,
}

macro_rules! level {
    ($name:literal, $id:literal, $file:literal) => {
        LevelInfo {
            name: $name,
            id: $id,
            toml: include_str!(concat!("../../envs/levels/", $file)),
        }
    };
}

/// Every registered level, by axis: physics, sensing, actuation, disturbances.
pub const LEVELS: &[LevelInfo] = &[
    level!(
        "takeoff-2legs",
        "skimmer/Takeoff-TwoLegs-v1",
        "takeoff_2legs.toml"
    ),
    level!(
        "takeoff-weak",
        "skimmer/Takeoff-Weak-v1",
        "takeoff_weak.toml"
    ),
    level!(
        "takeoff-random",
        "skimmer/Takeoff-Random-v1",
        "takeoff_random.toml"
    ),
    level!(
        "takeoff-noisy",
        "skimmer/Takeoff-Noisy-v1",
        "takeoff_noisy.toml"
    ),
    level!(
        "takeoff-partial",
        "skimmer/Takeoff-Partial-v1",
        "takeoff_partial.toml"
    ),
    level!(
        "takeoff-delayed",
        "skimmer/Takeoff-Delayed-v1",
        "takeoff_delayed.toml"
    ),
    level!(
        "takeoff-shaky",
        "skimmer/Takeoff-Shaky-v1",
        "takeoff_shaky.toml"
    ),
    level!(
        "takeoff-sluggish",
        "skimmer/Takeoff-Sluggish-v1",
        "takeoff_sluggish.toml"
    ),
    level!("skim-random", "skimmer/Skim-Random-v1", "skim_random.toml"),
    level!("skim-noisy", "skimmer/Skim-Noisy-v1", "skim_noisy.toml"),
    level!(
        "skim-partial",
        "skimmer/Skim-Partial-v1",
        "skim_partial.toml"
    ),
    level!("skim-shaky", "skimmer/Skim-Shaky-v1", "skim_shaky.toml"),
    level!(
        "skim-ripples",
        "skimmer/Skim-Ripples-v1",
        "skim_ripples.toml"
    ),
];

/// Something `gymnasium.make` can build: a task, or a level of one.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    pub name: &'static str,
    pub id: &'static str,
    /// The task it is (or is a level of).
    pub task: &'static TaskInfo,
    /// The level's changes as `section.key` overrides of the task's file (empty for a task).
    pub changes: toml::Table,
    /// The level's one-line description (empty for a task).
    pub description: String,
}

impl EnvSpec {
    /// The task's description, with the level's appended.
    pub fn doc(&self) -> String {
        if self.description.is_empty() {
            self.task.doc.to_string()
        } else {
            format!(
                "{}\n\nLevel {}: {}",
                self.task.doc, self.id, self.description
            )
        }
    }
}

impl EnvSpec {
    /// The Arguments table of this env: every key of its task's section with its default here
    /// (the task's, or the level's where the level changes it) and its meaning (the comment on
    /// its line of `envs/<task>.toml`).
    pub fn arguments(&self) -> Result<Vec<(Argument, toml::Value)>, ConfigError> {
        let cfg = TaskConfig::from_toml_str(self.task.toml, &self.changes)?;
        let mut table = cfg.to_table();
        let section = match table.remove(self.task.name) {
            Some(toml::Value::Table(t)) => t,
            _ => toml::Table::new(),
        };
        arguments(self.task.toml, self.task.name)
            .into_iter()
            .map(|a| match section.get(&a.key) {
                Some(v) => Ok((a, v.clone())),
                None => Err(ConfigError::Parse(format!(
                    "[{}] has no key {:?} (a comment line that looks like a key?)",
                    self.task.name, a.key
                ))),
            })
            .collect()
    }
}

/// The spec of a task or level by name.
pub fn env_spec(name: &str) -> Result<EnvSpec, ConfigError> {
    if let Ok(task) = task_info(name) {
        return Ok(EnvSpec {
            name: task.name,
            id: task.id,
            task,
            changes: toml::Table::new(),
            description: String::new(),
        });
    }
    let level = LEVELS.iter().find(|l| l.name == name).ok_or_else(|| {
        let known: Vec<String> = TASKS
            .iter()
            .map(|t| t.name)
            .chain(LEVELS.iter().map(|l| l.name))
            .map(|n| format!("{n:?}"))
            .collect();
        ConfigError::invalid(
            "task",
            format!("{name:?}"),
            &format!("unknown task or level; registered: {}", known.join(", ")),
        )
    })?;
    let mut root: toml::Table = level.toml.parse().map_err(ConfigError::parse)?;
    let text = |root: &mut toml::Table, key: &str| match root.remove(key) {
        Some(toml::Value::String(s)) => Ok(s),
        _ => Err(ConfigError::Parse(format!(
            "level {name:?} needs `{key} = \"…\"`"
        ))),
    };
    let task = task_info(&text(&mut root, "task")?)?;
    let description = text(&mut root, "description")?;
    let mut changes = toml::Table::new();
    for (section, v) in root {
        let toml::Value::Table(t) = v else {
            return Err(ConfigError::invalid(
                &section,
                "(not a table)",
                "must be a [section]",
            ));
        };
        for (k, x) in t {
            changes.insert(format!("{section}.{k}"), x);
        }
    }
    Ok(EnvSpec {
        name: level.name,
        id: level.id,
        task,
        changes,
        description,
    })
}

/// Every task and level, tasks first.
pub fn env_specs() -> Vec<EnvSpec> {
    TASKS
        .iter()
        .map(|t| t.name)
        .chain(LEVELS.iter().map(|l| l.name))
        .map(|n| env_spec(n).expect("every registered task and level parses"))
        .collect()
}

impl TaskConfig {
    /// The built-in config of the task `name` (`envs/<name>.toml`) with `overrides` applied.
    pub fn builtin(name: &str, overrides: &toml::Table) -> Result<Self, ConfigError> {
        Self::from_toml_str(task_info(name)?.toml, overrides)
    }

    /// The config an env of task or level `name` is built from: the task's built-in file (or
    /// the file at `path`, which must be a config of that task), then the level's changes,
    /// then `overrides`.
    pub fn load(
        name: &str,
        path: Option<&Path>,
        overrides: &toml::Table,
    ) -> Result<Self, ConfigError> {
        let spec = env_spec(name)?;
        let base = match path {
            Some(p) => Self::from_file(p, &spec.changes)?,
            None => Self::from_toml_str(spec.task.toml, &spec.changes)?,
        };
        if base.task.name() != spec.task.name {
            return Err(ConfigError::invalid(
                "task",
                format!("{:?}", base.task.name()),
                &format!(
                    "the config file is for task {:?}, not {:?}",
                    base.task.name(),
                    spec.task.name
                ),
            ));
        }
        if overrides.is_empty() {
            return Ok(base);
        }
        // The user's keys go on top of the level's (two passes, so a bare key of the user's
        // always wins over a dotted one of the level's).
        Self::from_toml_str(&base.to_toml_string(), overrides)
    }
}
