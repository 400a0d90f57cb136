//! The task registry: the one list of tasks the core (and so the Python package) knows.
//!
//! Adding a task: write `<name>.rs` here with a struct implementing [`Task`] (copy `skim.rs`),
//! write `envs/<name>.toml`, and add `<name>::<Type>` to the `tasks!` line below
//! (docs/architecture.md, "Adding a task").

use crate::env::task::{self, BeatSummary, Metric, Outcome, StartRanges, Task};
use crate::error::ConfigError;
use crate::model::forces::Model;

/// A registered task's name, gymnasium id, built-in config text, description and metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskInfo {
    pub name: &'static str,
    pub id: &'static str,
    pub toml: &'static str,
    pub doc: &'static str,
    pub metrics: &'static [Metric],
    /// Reaching the horizon (no termination, no integrator failure) is a success.
    pub survival_is_success: bool,
}

/// Declares the task modules and builds [`AnyTask`] (a task chosen by name at run time, each
/// method passing on to the task's own) and [`TASKS`] from them.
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
            name: <$module::$ty as Task>::NAME,
            id: <$module::$ty as Task>::ID,
            toml: <$module::$ty as Task>::TOML,
            doc: <$module::$ty as Task>::DOC,
            metrics: <$module::$ty as Task>::METRICS,
            survival_is_success: <$module::$ty as Task>::SURVIVAL_IS_SUCCESS,
        },)+];

        impl AnyTask {
            /// The task's name: its TOML section and `task = "…"` value.
            pub fn name(&self) -> &'static str {
                match self { $(AnyTask::$ty(_) => <$module::$ty as Task>::NAME,)+ }
            }
            /// Reads the `[name]` section of a config whose `task = name`.
            pub fn parse(name: &str, section: toml::Value) -> Result<Self, ConfigError> {
                $(if name == <$module::$ty as Task>::NAME {
                    return Ok(AnyTask::$ty(task::parse(name, section)?));
                })+
                Err(unknown_task(name))
            }
            /// The section as TOML (the inverse of [`AnyTask::parse`]).
            pub fn section(&self) -> toml::Value {
                match self { $(AnyTask::$ty(t) => task::section(t),)+ }
            }
            /// Checks every key, against the physics where it matters (start ranges against H).
            pub fn validate(&self, model: &Model) -> Result<(), ConfigError> {
                match self { $(AnyTask::$ty(t) => task::validate(t, model),)+ }
            }
            pub fn start(&self) -> StartRanges {
                match self { $(AnyTask::$ty(t) => t.start(),)+ }
            }
            /// Wingbeats before truncation.
            pub fn horizon(&self) -> u64 {
                match self { $(AnyTask::$ty(t) => t.horizon(),)+ }
            }
            pub fn outcome(&self, beat: &BeatSummary) -> Outcome {
                match self { $(AnyTask::$ty(t) => t.outcome(beat),)+ }
            }
            /// Whether reaching the horizon (no termination, no integrator failure) is a success.
            pub fn survival_is_success(&self) -> bool {
                match self { $(AnyTask::$ty(_) => <$module::$ty as Task>::SURVIVAL_IS_SUCCESS,)+ }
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
