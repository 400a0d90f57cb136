//! Task configuration files (`envs/<task>.toml`) and keyword overrides.
//!
//! A task file has `task = "<name>"` and the sections `[physics]` (overrides of
//! `envs/beetle.toml`), `[solver]`, `[action]` and the task's own section `[<name>]`.
//! Every key is checked: unknown keys and bad values are errors naming the key.

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::env::tasks::AnyTask;
use crate::env::variation::{Actuation, Disturbance, Domain, Sensing};
use crate::error::{ConfigError, SimError};
use crate::integrate::SolverOptions;
use crate::model::forces::Model;
use crate::model::params::{check_in, merge_known, Params};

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

/// The largest lift amplitude, thrust ratio and total force (q in units of m g) an action
/// range may reach: far beyond any insect, finite so rewards and efforts stay finite.
pub const MAX_Q: f64 = 100.0;
pub const MAX_P: f64 = 100.0;
pub const MAX_FORCE: f64 = 1000.0;

impl ActionLimits {
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_in("q_min", self.q_min, 0.0, MAX_Q)?;
        check_in("q_max", self.q_max, 0.0, MAX_Q)?;
        check_in("p_min", self.p_min, 0.0, MAX_P)?;
        check_in("p_max", self.p_max, 0.0, MAX_P)?;
        check_in("force_max", self.force_max, 0.0, MAX_FORCE)?;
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

    /// The (q, p) an action in [-1, 1]² maps to: each component clipped to [-1, 1], mapped
    /// linearly onto [q_min, q_max] and [p_min, p_max]; then q·√(1+p²) capped at `force_max` by
    /// lowering q (docs/model.md#actions). Non-finite actions are errors.
    pub fn to_qp(&self, action: [f64; 2]) -> Result<(f64, f64), SimError> {
        for (i, a) in action.iter().enumerate() {
            if !a.is_finite() {
                return Err(SimError::Action(format!(
                    "action[{i}] = {a} is not finite (actions must be finite numbers in [-1, 1])"
                )));
            }
        }
        let u0 = 0.5 * (action[0].clamp(-1.0, 1.0) + 1.0);
        let u1 = 0.5 * (action[1].clamp(-1.0, 1.0) + 1.0);
        let q = self.q_min + u0 * (self.q_max - self.q_min);
        let p = self.p_min + u1 * (self.p_max - self.p_min);
        Ok((self.cap_force(q, p), p))
    }

    /// `q`, lowered where the total wing-force amplitude q·√(1+p²) would exceed `force_max`
    /// (the muscle limit), so that it is `force_max`. The one cap: of a mapped action, and of
    /// the command again after actuation noise.
    pub fn cap_force(&self, q: f64, p: f64) -> f64 {
        let norm = (1.0 + p * p).sqrt();
        if q * norm > self.force_max {
            self.force_max / norm
        } else {
            q
        }
    }

    /// The action that asks for (q, p): the inverse of the linear map, clipped to [-1, 1] (a
    /// component whose range is a single value maps to 0). The force cap is not inverted: an
    /// action asking for more than `force_max` gets less from [`ActionLimits::to_qp`].
    pub fn to_action(&self, q: f64, p: f64) -> [f64; 2] {
        let inv = |v: f64, lo: f64, hi: f64| {
            if hi > lo {
                (2.0 * (v - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        [
            inv(q, self.q_min, self.q_max),
            inv(p, self.p_min, self.p_max),
        ]
    }
}

/// A whole task configuration: the physics, the solver, the action limits and the task's section.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskConfig {
    pub physics: Params,
    pub solver: SolverOptions,
    pub action: ActionLimits,
    pub task: AnyTask,
    /// What a benchmark level varies (all off by default; docs/tasks.md).
    pub sensing: Sensing,
    pub actuation: Actuation,
    pub disturbance: Disturbance,
    pub domain: Domain,
}

/// The optional sections, every key off by default.
const VARIATION_SECTIONS: [&str; 4] = ["sensing", "actuation", "disturbance", "domain"];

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

/// The largest task file read (1 MiB; the built-in ones are a few kilobytes).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

impl TaskConfig {
    /// Parses a task file's text, applies `overrides` (keys `key` or `section.key`), validates.
    pub fn from_toml_str(text: &str, overrides: &toml::Table) -> Result<Self, ConfigError> {
        let mut root: toml::Table = text.parse().map_err(ConfigError::parse)?;
        // [physics] in a task file only overrides the beetle defaults; [solver] likewise fills
        // in the solver defaults, so every solver key can be overridden.
        fill_defaults(&mut root, "physics", &Params::default())?;
        fill_defaults(&mut root, "solver", &SolverOptions::default())?;
        fill_defaults(&mut root, "sensing", &Sensing::default())?;
        fill_defaults(&mut root, "actuation", &Actuation::default())?;
        fill_defaults(&mut root, "disturbance", &Disturbance::default())?;
        fill_defaults(&mut root, "domain", &Domain::default())?;

        let task_section = match root.remove("task") {
            Some(toml::Value::String(s)) => s,
            _ => return Err(ConfigError::Parse("missing `task = \"<name>\"`".into())),
        };
        let mut sections = vec!["physics", "solver", "action", task_section.as_str()];
        sections.extend(VARIATION_SECTIONS);
        for (key, value) in overrides {
            let (sec, k) = match key.split_once('.') {
                Some((s, k)) => (s.to_string(), k.to_string()),
                None => (section_of(&root, &sections, key)?, key.clone()),
            };
            let mut one = toml::Table::new();
            one.insert(k, value.clone());
            merge_known(&sec, section_mut(&mut root, &sec)?, &one)?;
        }
        let part = |name: &str, root: &mut toml::Table| {
            root.remove(name)
                .ok_or_else(|| ConfigError::Parse(format!("missing section [{name}]")))
        };
        let physics: Params = part("physics", &mut root)?
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse(format!("[physics]: {e}")))?;
        let solver: SolverOptions = part("solver", &mut root)?
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse(format!("[solver]: {e}")))?;
        let action: ActionLimits = part("action", &mut root)?
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse(format!("[action]: {e}")))?;
        let sensing: Sensing = parse_section("sensing", &mut root)?;
        let actuation: Actuation = parse_section("actuation", &mut root)?;
        let disturbance: Disturbance = parse_section("disturbance", &mut root)?;
        let domain: Domain = parse_section("domain", &mut root)?;
        let section = root.remove(&task_section).ok_or_else(|| {
            ConfigError::Parse(format!(
                "task = {task_section:?} needs a [{task_section}] section"
            ))
        })?;
        // Every known section has been taken out: anything left is unknown.
        if let Some(extra) = root.keys().next() {
            return Err(ConfigError::Unknown {
                key: extra.clone(),
                known: format!(
                    "task, physics, solver, action, {task_section}, {}",
                    VARIATION_SECTIONS.join(", ")
                ),
            });
        }
        let cfg = TaskConfig {
            physics,
            solver,
            action,
            task: AnyTask::parse(&task_section, section)?,
            sensing,
            actuation,
            disturbance,
            domain,
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// The whole resolved config as a task file ([`TaskConfig::from_toml_str`] reads it back).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.to_table()).expect("a TaskConfig always serialises")
    }

    /// The whole resolved config as a TOML table.
    pub fn to_table(&self) -> toml::Table {
        let mut t = toml::Table::new();
        t.insert("task".into(), toml::Value::String(self.task.name().into()));
        let value =
            |v: Result<toml::Value, toml::ser::Error>| v.expect("config sections always serialise");
        t.insert(
            "physics".into(),
            value(toml::Value::try_from(&self.physics)),
        );
        t.insert("solver".into(), value(toml::Value::try_from(&self.solver)));
        t.insert("action".into(), value(toml::Value::try_from(&self.action)));
        t.insert(self.task.name().into(), self.task.section());
        t.insert(
            "sensing".into(),
            value(toml::Value::try_from(&self.sensing)),
        );
        t.insert(
            "actuation".into(),
            value(toml::Value::try_from(&self.actuation)),
        );
        t.insert(
            "disturbance".into(),
            value(toml::Value::try_from(&self.disturbance)),
        );
        t.insert("domain".into(), value(toml::Value::try_from(&self.domain)));
        t
    }

    /// Reads `path` (a task file of at most [`MAX_CONFIG_BYTES`]) and applies `overrides`. The
    /// read stops past the bound, so `/dev/zero` or a huge file is refused, not read to the end.
    pub fn from_file(path: &Path, overrides: &toml::Table) -> Result<Self, ConfigError> {
        use std::io::Read;
        let io = |reason: String| ConfigError::Io {
            path: path.display().to_string(),
            reason,
        };
        let file = std::fs::File::open(path).map_err(|e| io(e.to_string()))?;
        let mut bytes = Vec::new();
        file.take(MAX_CONFIG_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| io(e.to_string()))?;
        if bytes.len() as u64 > MAX_CONFIG_BYTES {
            return Err(io(format!(
                "larger than {MAX_CONFIG_BYTES} bytes; a task file is a few kilobytes"
            )));
        }
        let text = String::from_utf8(bytes).map_err(|e| io(e.to_string()))?;
        Self::from_toml_str(&text, overrides)
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.physics.validate()?;
        self.solver.validate()?;
        self.action.validate()?;
        self.sensing.validate()?;
        self.actuation.validate()?;
        self.disturbance.validate()?;
        self.domain.validate()?;
        self.task.validate(&Model::new(self.physics.clone()))?;
        if self.domain.is_active() {
            for factors in self.domain.corners() {
                let model = Model::new(Domain::apply(&self.physics, factors));
                self.task.validate(&model).map_err(|e| match e {
                    ConfigError::Invalid {
                        field,
                        value,
                        reason,
                    } => ConfigError::Invalid {
                        field,
                        value,
                        reason: format!(
                            "{reason}, for every episode the [domain] can draw: at sigma x {}, \
                             r x {}, mass x {} it does not",
                            factors[0], factors[1], factors[2]
                        ),
                    },
                    other => other,
                })?;
            }
        }
        Ok(())
    }
}

/// Takes section `name` out of `root` and deserializes it (errors name the section).
fn parse_section<S: serde::de::DeserializeOwned>(
    name: &str,
    root: &mut toml::Table,
) -> Result<S, ConfigError> {
    let v = root
        .remove(name)
        .ok_or_else(|| ConfigError::Parse(format!("missing section [{name}]")))?;
    v.try_into()
        .map_err(|e: toml::de::Error| ConfigError::Parse(format!("[{name}]: {e}")))
}

/// The one section of `sections` that has `key` (for an override given without its section).
fn section_of(root: &toml::Table, sections: &[&str], key: &str) -> Result<String, ConfigError> {
    let has = |s: &str| matches!(root.get(s), Some(toml::Value::Table(t)) if t.contains_key(key));
    let hits: Vec<&str> = sections.iter().copied().filter(|s| has(s)).collect();
    match hits.as_slice() {
        [s] => Ok(s.to_string()),
        [] => {
            let mut known = Vec::new();
            for s in sections {
                if let Some(toml::Value::Table(t)) = root.get(*s) {
                    known.extend(t.keys().cloned());
                }
            }
            Err(ConfigError::Unknown {
                key: key.to_string(),
                known: known.join(", "),
            })
        }
        _ => Err(ConfigError::invalid(
            key,
            "(ambiguous)",
            "appears in several sections; write `section.key`",
        )),
    }
}
