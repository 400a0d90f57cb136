//! What a task is: its config section, start distribution, reward, episode end, success and the
//! metrics an evaluation reports.
//!
//! A task is one file `src/env/tasks/<name>.rs` with a serde struct for its TOML section that
//! implements [`Task`], one file `envs/<name>.toml`, and one line in the `tasks!` registry of
//! `src/env/tasks/mod.rs`, which builds `AnyTask`, the task chosen at run time by name.
//!
//! The rule every task keeps: **a reward is finite for every restorable state.** A state can be
//! restored from bytes anywhere within what reset and step can reach (`src/env/reach.rs`): far
//! beyond where a beetle goes, so a reward must not square or exponentiate a position or speed
//! without bounding it first. The fuzz targets check it for every registered task.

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

/// The scales of the episode's physics: the observation is the state in these units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// The meniscus height H (m): y / H is the observed height.
    pub h: f64,
    /// 2πfH (m/s): ẏ / 2πfH is the observed vertical speed.
    pub ydot: f64,
    /// c_min (m/s), the slowest capillary–gravity wave: ẋ / c_min is the observed forward speed.
    pub c_min: f64,
    /// The wingbeat period 1 / f (s).
    pub period: f64,
}

/// What a task sees of one wingbeat: the state at its end and what happened during it.
///
/// After an integrator failure the wingbeat is discarded: the state is the one it started from
/// and no break or distance is counted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeatSummary {
    /// The state at the end of the wingbeat (SI units, unscaled and unclipped).
    pub x: f64,
    pub xdot: f64,
    pub y: f64,
    pub ydot: f64,
    pub attached: bool,
    /// The units of the observation, and the period.
    pub scales: Scales,
    /// Wing effort of the wingbeat: ∫|F_wing| dt / (m g / f).
    pub effort: f64,
    /// Forward distance covered during the wingbeat (m).
    pub dx: f64,
    /// The meniscus broke at least once during the wingbeat.
    pub broke: bool,
    /// Airborne at the end, continuously since a break at least `airborne_time` ago (s).
    pub airborne_time: f64,
}

/// The task-specific part of a step's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    pub reward: f64,
    pub terminated: bool,
    pub success: bool,
}

/// How a [`Metric`] aggregates its per-episode values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aggregate {
    /// The mean (with its normal 95 % interval).
    Mean,
    /// The fraction of episodes where the value is true (with its Wilson interval).
    Rate,
    /// The median (with its bootstrap interval).
    Median,
    /// The 90th percentile.
    P90,
}

impl Aggregate {
    pub fn name(self) -> &'static str {
        match self {
            Aggregate::Mean => "mean",
            Aggregate::Rate => "rate",
            Aggregate::Median => "median",
            Aggregate::P90 => "p90",
        }
    }
}

/// Which episodes a [`Metric`] counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Over {
    All,
    /// Only those that ended in success (`info["success"]` at their last step).
    Successes,
}

impl Over {
    pub fn name(self) -> &'static str {
        match self {
            Over::All => "all",
            Over::Successes => "successes",
        }
    }
}

/// The per-episode values a [`Metric`] can summarise, with how each is computed from the steps'
/// infos: the one episode accumulator (Python's rollout) computes exactly these.
pub const EPISODE_VALUES: &[(&str, &str)] = &[
    ("ret", "the return: the sum of the rewards"),
    ("length", "the wingbeats taken"),
    ("success", "info[\"success\"] of the last step"),
    ("broke", "whether any step had info[\"breaks\"] > 0"),
    (
        "last_break_time",
        "info[\"last_break_time\"] of the last step (s; none without a break)",
    ),
    (
        "x_before_break",
        "info[\"x\"] at the start of the wingbeat of the first break, or of the last step \
         when none (m)",
    ),
    (
        "speed",
        "info[\"x\"] / info[\"t\"] of the last step (m/s): the mean forward speed from x = 0",
    ),
    ("effort", "the sum of info[\"effort\"] (units of m g / f)"),
    ("energy", "the sum of info[\"wing_energy\"] (J)"),
];

/// The scales a [`Metric`] may divide by: keys of the env's `constants`.
pub const METRIC_SCALES: &[&str] = &["period", "c_min", "H", "ydot_scale"];

/// One number an evaluation reports about a task: `aggregate` of the per-episode value `of`
/// over the episodes `over`, each value divided by the constant `per` (if any) and multiplied by
/// `factor`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metric {
    /// The result's key, e.g. `"success_rate"`.
    pub name: &'static str,
    /// A per-episode value of [`EPISODE_VALUES`].
    pub of: &'static str,
    pub over: Over,
    pub aggregate: Aggregate,
    /// A key of [`METRIC_SCALES`] the value is divided by (e.g. `"period"`: seconds to wingbeats).
    pub per: Option<&'static str>,
    pub factor: f64,
    /// The unit of the result ("" for a fraction or a pure number).
    pub unit: &'static str,
    /// The one metric of the task a summary across tasks shows.
    pub headline: bool,
    pub meaning: &'static str,
}

impl Metric {
    /// The metric `name`: `aggregate` of `of` over every episode, unscaled, not the headline.
    pub const fn new(
        name: &'static str,
        of: &'static str,
        aggregate: Aggregate,
        unit: &'static str,
        meaning: &'static str,
    ) -> Self {
        Metric {
            name,
            of,
            over: Over::All,
            aggregate,
            per: None,
            factor: 1.0,
            unit,
            headline: false,
            meaning,
        }
    }
    /// Only over the successful episodes.
    pub const fn over_successes(mut self) -> Self {
        self.over = Over::Successes;
        self
    }
    /// Each value divided by the constant `per`, then multiplied by `factor`.
    pub const fn scaled(mut self, per: Option<&'static str>, factor: f64) -> Self {
        self.per = per;
        self.factor = factor;
        self
    }
    /// The task's headline metric.
    pub const fn headline(mut self) -> Self {
        self.headline = true;
        self
    }
}

/// The episode return, which every task reports.
pub const RETURN: Metric = Metric::new("return_mean", "ret", Aggregate::Mean, "", "episode return");

/// The share of episodes that ended in success; `meaning` says what success is in the task.
pub const fn success_rate(meaning: &'static str) -> Metric {
    Metric::new("success_rate", "success", Aggregate::Rate, "", meaning)
}

/// One task: a serde struct for its TOML section `[NAME]` (every key checked), plus its
/// constants and rules. Every section has the keys `horizon`, `start_y`, `start_ydot` and
/// `start_xdot`, which [`Task::horizon`] and [`Task::start`] hand to the env.
pub trait Task:
    Clone + Debug + PartialEq + Send + Sync + Serialize + DeserializeOwned + 'static
{
    /// The section name and `task = "…"` value, e.g. `"takeoff"`.
    const NAME: &'static str;
    /// The gymnasium id, e.g. `"skimmer/Takeoff-v1"`.
    const ID: &'static str;
    /// The built-in config file (`include_str!` of `envs/<name>.toml`). Every key of its
    /// `[NAME]` section carries its meaning as a trailing `# comment` (the Arguments table).
    const TOML: &'static str;
    /// The gymnasium-style description: action, observation, reward, start, episode end.
    const DOC: &'static str;
    /// Reaching the horizon without an ending is a success (a survival task).
    const SURVIVAL_IS_SUCCESS: bool = false;
    /// What an evaluation reports, exactly one of them the headline.
    const METRICS: &'static [Metric];

    /// Wingbeats before truncation.
    fn horizon(&self) -> u64;
    fn start(&self) -> StartRanges;
    /// Checks the task's own keys (counts, reward weights); the horizon and the start ranges
    /// are checked for every task.
    fn validate_keys(&self) -> Result<(), ConfigError>;
    /// The reward, the ending and the success of one wingbeat. Finite for every restorable
    /// state (the module doc).
    fn outcome(&self, beat: &BeatSummary) -> Outcome;
}

/// Reads task `D`'s section of a config whose `task = name`.
pub fn parse<D: Task>(name: &str, section: toml::Value) -> Result<D, ConfigError> {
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

/// The section as TOML (the inverse of [`parse`]).
pub fn section<D: Task>(task: &D) -> toml::Value {
    toml::Value::try_from(task).expect("a task section always serialises")
}

/// Checks every key: the horizon, the task's own keys, then the start ranges against the
/// physics.
pub fn validate<D: Task>(task: &D, model: &Model) -> Result<(), ConfigError> {
    check_horizon(task.horizon())?;
    task.validate_keys()?;
    check_start(model, &task.start())
}

/// One key of a task's section: its name and meaning (its default is the config's value).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Argument {
    pub key: String,
    pub meaning: String,
}

/// The keys of section `[name]` of a task file, in the file's order, each with the meaning its
/// line's trailing `# comment` gives (empty where there is none).
pub fn arguments(toml_text: &str, name: &str) -> Vec<Argument> {
    let header = format!("[{name}]");
    let mut inside = false;
    let mut out = Vec::new();
    for line in toml_text.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            inside = line == header;
            continue;
        }
        let Some((key, rest)) = line.split_once('=') else {
            continue;
        };
        if inside && !key.trim_start().starts_with('#') {
            let meaning = rest.split_once('#').map_or("", |(_, c)| c.trim());
            out.push(Argument {
                key: key.trim().to_string(),
                meaning: meaning.to_string(),
            });
        }
    }
    out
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
