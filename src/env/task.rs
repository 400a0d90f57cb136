//! What a task is: its config section, start distribution, reward, episode end and success.
//!
//! A task is one file under `src/env/` with a struct that implements [`TaskDef`] (its TOML
//! section, serde-checked), one file `envs/<name>.toml`, and one line in the `tasks!` list of
//! `src/env/mod.rs`. The env and the batch are generic over [`Task`], which every [`TaskDef`]
//! implements and so does the registry's `AnyTask` (the task chosen at run time, by name).

use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::ConfigError;
use crate::model::forces::Model;

/// A range `[a, b]` of a uniformly drawn start offset.
pub type Range = [f64; 2];

/// Seeded start-state ranges (in units of H above the rest height, 2πfH and c_min).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartRanges {
    pub y: Range,
    pub ydot: Range,
    pub xdot: Range,
}

impl StartRanges {
    pub fn of(y: Range, ydot: Range, xdot: Range) -> Self {
        StartRanges { y, ydot, xdot }
    }
}

/// What a task needs to know about one wingbeat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeatSummary {
    /// Wing effort of the wingbeat: ∫|F_wing| dt / (m g / f).
    pub effort: f64,
    /// Forward distance covered (m) and its scale c_min / f.
    pub dx: f64,
    pub dx_scale: f64,
    /// The meniscus broke at least once during the wingbeat.
    pub broke: bool,
    /// Airborne at the end, continuously since a break at least `airborne_time` ago (s).
    pub airborne_time: f64,
    pub period: f64,
}

/// The task-specific part of a step's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    pub reward: f64,
    pub terminated: bool,
    pub success: bool,
}

/// The behaviour the env needs from a task (what [`crate::env::Env`] is generic over).
pub trait Task: Clone + Debug + PartialEq + Send + Sync + 'static {
    /// The task's name: its TOML section and `task = "…"` value.
    fn name(&self) -> &'static str;
    /// Reads the `[name]` section of a config whose `task = name`.
    fn parse(name: &str, section: toml::Value) -> Result<Self, ConfigError>;
    /// The section as TOML (the inverse of [`Task::parse`]).
    fn section(&self) -> toml::Value;
    /// Checks every key, against the physics where it matters (start ranges against H).
    fn validate(&self, model: &Model) -> Result<(), ConfigError>;
    fn start(&self) -> StartRanges;
    /// Wingbeats before truncation.
    fn horizon(&self) -> u64;
    fn outcome(&self, beat: &BeatSummary) -> Outcome;
    /// Whether reaching the horizon (no termination, no integrator failure) is a success.
    fn survival_is_success(&self) -> bool;
}

/// The keys every task section has (declared by `task_section!`): horizon and start ranges.
pub trait Section {
    /// Wingbeats before truncation.
    fn horizon(&self) -> u64;
    fn start(&self) -> StartRanges;
}

/// Declares a task's section struct (`pub struct Name { own keys }`, serde-checked) with the
/// keys every task has around its own: `horizon` first, the start ranges `start_y`,
/// `start_ydot`, `start_xdot` last (the order of the written TOML), and their [`Section`].
macro_rules! task_section {
    (
        $(#[$attr:meta])*
        pub struct $name:ident {
            $($(#[$key_attr:meta])* pub $key:ident: $ty:ty,)*
        }
    ) => {
        $(#[$attr])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// Wingbeats before truncation.
            pub horizon: u64,
            $($(#[$key_attr])* pub $key: $ty,)*
            /// Start offsets, drawn uniformly (see [`StartRanges`](crate::env::task::StartRanges)).
            pub start_y: $crate::env::task::Range,
            pub start_ydot: $crate::env::task::Range,
            pub start_xdot: $crate::env::task::Range,
        }

        impl $crate::env::task::Section for $name {
            fn horizon(&self) -> u64 {
                self.horizon
            }
            fn start(&self) -> $crate::env::task::StartRanges {
                $crate::env::task::StartRanges::of(self.start_y, self.start_ydot, self.start_xdot)
            }
        }
    };
}
pub(crate) use task_section;

/// One task's definition: a serde struct for its section (declared with `task_section!`)
/// plus its constants and rules.
pub trait TaskDef:
    Section + Clone + Debug + PartialEq + Send + Sync + Serialize + DeserializeOwned + 'static
{
    /// The section name and `task = "…"` value, e.g. `"takeoff"`.
    const NAME: &'static str;
    /// The gymnasium id, e.g. `"skimmer/Takeoff-v1"`.
    const ID: &'static str;
    /// The built-in config file (`include_str!` of `envs/<name>.toml`).
    const TOML: &'static str;
    /// The gymnasium-style description: action, observation, reward, start, episode end.
    const DOC: &'static str;
    /// Reaching the horizon without an ending is a success (a survival task).
    const SURVIVAL_IS_SUCCESS: bool = false;

    /// Checks the task's own keys (counts, reward weights); [`Task::validate`] checks the
    /// horizon before them and the start ranges, against the physics, after them.
    fn validate_keys(&self) -> Result<(), ConfigError>;
    fn outcome(&self, beat: &BeatSummary) -> Outcome;
}

impl<D: TaskDef> Task for D {
    fn name(&self) -> &'static str {
        D::NAME
    }
    fn parse(name: &str, section: toml::Value) -> Result<Self, ConfigError> {
        if name != D::NAME {
            return Err(ConfigError::invalid(
                "task",
                format!("{name:?}"),
                &format!("this config is for task {name:?}, not {:?}", D::NAME),
            ));
        }
        section
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse(format!("[{}]: {e}", D::NAME)))
    }
    fn section(&self) -> toml::Value {
        toml::Value::try_from(self).expect("a task section always serialises")
    }
    fn validate(&self, model: &Model) -> Result<(), ConfigError> {
        check_horizon(Section::horizon(self))?;
        self.validate_keys()?;
        check_start(model, &Section::start(self))
    }
    fn start(&self) -> StartRanges {
        Section::start(self)
    }
    fn horizon(&self) -> u64 {
        Section::horizon(self)
    }
    fn outcome(&self, beat: &BeatSummary) -> Outcome {
        TaskDef::outcome(self, beat)
    }
    fn survival_is_success(&self) -> bool {
        D::SURVIVAL_IS_SUCCESS
    }
}

/// A finite range `[a, b]` with `a <= b`.
pub fn check_range(field: &str, r: Range) -> Result<(), ConfigError> {
    if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
        return Err(ConfigError::invalid(
            field,
            format!("[{}, {}]", r[0], r[1]),
            "must be a finite range [a, b] with a <= b",
        ));
    }
    Ok(())
}

/// The largest reward weight (bonus, cost, penalty) a task accepts: larger ones would only
/// drown the other terms, and keep every reward far from overflow.
pub const MAX_REWARD_WEIGHT: f64 = 1e6;

/// The longest episode a task accepts, in wingbeats (24 h at 116 Hz).
pub const MAX_HORIZON: u64 = 10_000_000;

/// A reward weight in `[0, MAX_REWARD_WEIGHT]`.
pub fn check_non_negative(field: &str, v: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && (0.0..=MAX_REWARD_WEIGHT).contains(&v)) {
        return Err(ConfigError::invalid(
            field,
            v,
            &format!("must lie in [0, {MAX_REWARD_WEIGHT:e}]"),
        ));
    }
    Ok(())
}

/// A horizon in `[1, MAX_HORIZON]`.
pub fn check_horizon(horizon: u64) -> Result<(), ConfigError> {
    if horizon == 0 || horizon > MAX_HORIZON {
        return Err(ConfigError::invalid(
            "horizon",
            horizon,
            &format!("must lie in [1, {MAX_HORIZON}]"),
        ));
    }
    Ok(())
}

/// The start ranges against the physics: every drawn start must be one the model can take —
/// an attached claw at most at H (the meniscus would have broken above it, unless wetted) and
/// at least 100 H below the water line; speeds within 100 of their scales.
pub fn check_start(model: &Model, start: &StartRanges) -> Result<(), ConfigError> {
    check_range("start_y", start.y)?;
    check_range("start_ydot", start.ydot)?;
    check_range("start_xdot", start.xdot)?;
    let (h, rest) = (model.h_max, model.rest_height());
    let y_hi = if model.params.wetted { 100.0 * h } else { h };
    let (lo, hi) = ((-100.0 * h - rest) / h, (y_hi - rest) / h);
    // The ends as a reset computes them (rest + H u, monotone in u even rounded): an end at the
    // limit in units of H can land an ulp beyond it in metres.
    let y_at = |u: f64| rest + h * u;
    if y_at(start.y[0]) < -100.0 * h || y_at(start.y[1]) > y_hi {
        return Err(ConfigError::invalid(
            "start_y",
            format!("[{}, {}]", start.y[0], start.y[1]),
            &format!(
                "must lie in [{lo}, {hi}]: y = rest height + H·U(a, b) must stay within [-100 H, {}]",
                if model.params.wetted { "100 H" } else { "H" }
            ),
        ));
    }
    for (field, r) in [("start_ydot", start.ydot), ("start_xdot", start.xdot)] {
        if r[0] < -100.0 || r[1] > 100.0 {
            return Err(ConfigError::invalid(
                field,
                format!("[{}, {}]", r[0], r[1]),
                "must lie in [-100, 100] (units of 2 pi f H and c_min)",
            ));
        }
    }
    Ok(())
}
