//! The environment layer: tasks, their configs, the env itself, observations, infos and state
//! bytes. This file is the task registry: the one list of tasks the core (and so the Python
//! package) knows.
//!
//! Adding a task: write `src/env/<name>.rs` with a struct implementing [`task::TaskDef`] (copy
//! `skim.rs`), write `envs/<name>.toml`, and add `<name>::<Type>` to the `tasks!` line below.

pub mod config;
pub mod environment;
pub mod info;
pub mod obs;
pub mod snapshot;
pub mod task;

use std::path::Path;

use crate::error::ConfigError;
use crate::model::forces::Model;
use config::TaskConfig;
use task::{BeatSummary, Outcome, StartRanges, Task, TaskDef};

pub use environment::{Env, StartState, StepResult};
pub use info::{StepInfo, FIELDS};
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

    /// The config an env of task `name` is built from: the built-in file, or the file at
    /// `path`, which must be a config of that task; `overrides` applied either way.
    pub fn load(
        name: &str,
        path: Option<&Path>,
        overrides: &toml::Table,
    ) -> Result<Self, ConfigError> {
        let info = task_info(name)?;
        let cfg = match path {
            Some(p) => Self::from_file(p, overrides)?,
            None => Self::from_toml_str(info.toml, overrides)?,
        };
        if cfg.task.name() != name {
            return Err(ConfigError::invalid(
                "task",
                format!("{:?}", cfg.task.name()),
                &format!(
                    "the config file is for task {:?}, not {name:?}",
                    cfg.task.name()
                ),
            ));
        }
        Ok(cfg)
    }
}
