//! The two tasks: their config sections, rewards and episode ends.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// A range `[a, b]` of a uniformly drawn start offset.
pub type Range = [f64; 2];

/// Seeded start-state ranges shared by both tasks (in units of H, 2πfH and c_min).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartRanges {
    pub y: Range,
    pub ydot: Range,
    pub xdot: Range,
}

fn check_range(field: &str, r: Range) -> Result<(), ConfigError> {
    if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
        return Err(ConfigError::invalid(
            field,
            format!("[{}, {}]", r[0], r[1]),
            "must be a finite range [a, b] with a <= b",
        ));
    }
    Ok(())
}

fn check_non_negative(field: &str, v: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(ConfigError::invalid(
            field,
            v,
            "must be a finite number >= 0",
        ));
    }
    Ok(())
}

/// `[takeoff]`: leave the water and stay airborne.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TakeoffTask {
    /// Wingbeats before truncation.
    pub horizon: u64,
    /// Airborne wingbeats after the last meniscus break that make a take-off.
    pub success_beats: u64,
    pub success_bonus: f64,
    pub beat_cost: f64,
    pub energy_cost: f64,
    pub start_y: Range,
    pub start_ydot: Range,
    pub start_xdot: Range,
}

impl TakeoffTask {
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.horizon == 0 {
            return Err(ConfigError::invalid("horizon", 0, "must be > 0"));
        }
        if self.success_beats == 0 {
            return Err(ConfigError::invalid("success_beats", 0, "must be > 0"));
        }
        check_non_negative("success_bonus", self.success_bonus)?;
        check_non_negative("beat_cost", self.beat_cost)?;
        check_non_negative("energy_cost", self.energy_cost)?;
        check_range("start_y", self.start_y)?;
        check_range("start_ydot", self.start_ydot)?;
        check_range("start_xdot", self.start_xdot)
    }
    pub fn start(&self) -> StartRanges {
        StartRanges {
            y: self.start_y,
            ydot: self.start_ydot,
            xdot: self.start_xdot,
        }
    }
}

/// `[skim]`: go far along the water without breaking the meniscus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkimTask {
    pub horizon: u64,
    pub break_penalty: f64,
    pub energy_cost: f64,
    pub start_y: Range,
    pub start_ydot: Range,
    pub start_xdot: Range,
}

impl SkimTask {
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.horizon == 0 {
            return Err(ConfigError::invalid("horizon", 0, "must be > 0"));
        }
        check_non_negative("break_penalty", self.break_penalty)?;
        check_non_negative("energy_cost", self.energy_cost)?;
        check_range("start_y", self.start_y)?;
        check_range("start_ydot", self.start_ydot)?;
        check_range("start_xdot", self.start_xdot)
    }
    pub fn start(&self) -> StartRanges {
        StartRanges {
            y: self.start_y,
            ydot: self.start_ydot,
            xdot: self.start_xdot,
        }
    }
}

/// The task-specific part of a step's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    pub reward: f64,
    pub terminated: bool,
    pub success: bool,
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

impl TakeoffTask {
    pub fn outcome(&self, b: &BeatSummary) -> Outcome {
        let success = b.airborne_time >= (self.success_beats as f64 - 1e-9) * b.period;
        let mut reward = -self.beat_cost - self.energy_cost * b.effort;
        if success {
            reward += self.success_bonus;
        }
        Outcome {
            reward,
            terminated: success,
            success,
        }
    }
}

impl SkimTask {
    pub fn outcome(&self, b: &BeatSummary) -> Outcome {
        let mut reward = b.dx / b.dx_scale - self.energy_cost * b.effort;
        if b.broke {
            reward -= self.break_penalty;
        }
        Outcome {
            reward,
            terminated: b.broke,
            success: false,
        }
    }
}
