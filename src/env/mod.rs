//! The environment layer: tasks, their configs, the env itself, observations, infos and state
//! bytes. This file is the task registry: the one list of tasks the core (and so the Python
//! package) knows.
//!
//! Adding a task: write `src/env/<name>.rs` with a struct implementing [`task::TaskDef`] (copy
//! `skim.rs`), write `envs/<name>.toml`, and add `<name>::<Type>` to the `tasks!` line below.
//! Adding a benchmark level (a variant of a task): write `envs/levels/<name>.toml` with `task`,
//! `description` and only the keys that differ, and add one `level!` line to [`LEVELS`].

pub mod config;
pub mod environment;
pub mod info;
pub mod obs;
pub mod reach;
pub mod snapshot;
pub mod task;
pub mod variation;

use std::path::Path;

use crate::error::ConfigError;
use crate::model::forces::Model;
use config::TaskConfig;
use task::{BeatSummary, Outcome, StartRanges, Task, TaskDef};

pub use environment::{Env, StartState, StepResult};
pub use info::{Failure, StepInfo, FIELDS};
pub use obs::{observation, OBS_DIM, OBS_LIMIT};
pub use snapshot::{EnvSnapshot, Phase};

/// A registered task's name, gymnasium id, built-in config text and description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskInfo {
    pub name: &'static str,
    pub id: &'static str,
    pub toml: &'static str,
    pub doc: &'static str,
}

/// Declares the task modules and builds [`AnyTask`] (a task chosen by name at run time) and
/// [`TASKS`] from them.
macro_rules! tasks {
    ($($module:ident :: $ty:ident),+ $(,)?) => {
        $(pub mod $module;)+

        /// Any registered task, chosen at run time from a config's `task = "…"`.
        #[derive(Debug, Clone, PartialEq)]
        pub enum AnyTask {
            $($ty($module::$ty),)+
        }

        /// Every registered task, in registration order.
        pub const TASKS: &[TaskInfo] = &[$(TaskInfo {
            name: <$module::$ty as TaskDef>::NAME,
            id: <$module::$ty as TaskDef>::ID,
            toml: <$module::$ty as TaskDef>::TOML,
            doc: <$module::$ty as TaskDef>::DOC,
        },)+];

        impl Task for AnyTask {
            fn name(&self) -> &'static str {
                match self { $(AnyTask::$ty(t) => t.name(),)+ }
            }
            fn parse(name: &str, section: toml::Value) -> Result<Self, ConfigError> {
                $(if name == <$module::$ty as TaskDef>::NAME {
                    return Ok(AnyTask::$ty(<$module::$ty as Task>::parse(name, section)?));
                })+
                Err(unknown_task(name))
            }
            fn section(&self) -> toml::Value {
                match self { $(AnyTask::$ty(t) => t.section(),)+ }
            }
            fn validate(&self, model: &Model) -> Result<(), ConfigError> {
                match self { $(AnyTask::$ty(t) => Task::validate(t, model),)+ }
            }
            fn start(&self) -> StartRanges {
                match self { $(AnyTask::$ty(t) => Task::start(t),)+ }
            }
            fn horizon(&self) -> u64 {
                match self { $(AnyTask::$ty(t) => Task::horizon(t),)+ }
            }
            fn outcome(&self, beat: &BeatSummary) -> Outcome {
                match self { $(AnyTask::$ty(t) => Task::outcome(t, beat),)+ }
            }
            fn survival_is_success(&self) -> bool {
                match self { $(AnyTask::$ty(t) => t.survival_is_success(),)+ }
            }
        }
    };
}

tasks! { takeoff::Takeoff, skim::Skim }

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

fn unknown_task(name: &str) -> ConfigError {
    let known: Vec<String> = TASKS.iter().map(|t| format!("{:?}", t.name)).collect();
    ConfigError::invalid(
        "task",
        format!("{name:?}"),
        &format!("unknown task; registered: {}", known.join(", ")),
    )
}

/// The registered task called `name`.
pub fn task_info(name: &str) -> Result<&'static TaskInfo, ConfigError> {
    TASKS
        .iter()
        .find(|t| t.name == name)
        .ok_or_else(|| unknown_task(name))
}

impl TaskConfig<AnyTask> {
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
