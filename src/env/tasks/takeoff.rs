//! `skimmer/Takeoff-v1`: leave the water and stay airborne, quickly and cheaply.

use serde::{Deserialize, Serialize};

use crate::env::task::{
    check_non_negative, success_rate, Aggregate, BeatSummary, Metric, Outcome, Range, StartRanges,
    Task, MAX_HORIZON, RETURN,
};
use crate::error::ConfigError;

/// `[takeoff]`: leave the water and stay airborne. The keys' meanings are in envs/takeoff.toml.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Takeoff {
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

/// The time of the take-off: the last meniscus break of a successful episode.
const TAKEOFF_TIME: Metric = Metric::new(
    "takeoff_ms_median",
    "last_break_time",
    Aggregate::Median,
    "ms",
    "time to take-off (the last meniscus break), median over the successful episodes",
)
.over_successes()
.scaled(None, 1e3);

const TAKEOFF_BEATS: Metric = Metric::new(
    "takeoff_beats_median",
    "last_break_time",
    Aggregate::Median,
    "wingbeats",
    "wingbeats to take-off (the last meniscus break), median over the successful episodes",
)
.over_successes()
.scaled(Some("period"), 1.0);

impl Task for Takeoff {
    const NAME: &'static str = "takeoff";
    const ID: &'static str = "skimmer/Takeoff-v1";
    const TOML: &'static str = include_str!("../../../envs/takeoff.toml");
    const METRICS: &'static [Metric] = &[
        success_rate(
            "episodes that took off: airborne for success_beats wingbeats after the last break",
        ),
        TAKEOFF_TIME.headline(),
        Metric {
            name: "takeoff_ms_p90",
            aggregate: Aggregate::P90,
            meaning: "time to take-off, 90th percentile over the successful episodes",
            ..TAKEOFF_TIME
        },
        TAKEOFF_BEATS,
        Metric {
            name: "takeoff_beats_p90",
            aggregate: Aggregate::P90,
            meaning: "wingbeats to take-off, 90th percentile over the successful episodes",
            ..TAKEOFF_BEATS
        },
        RETURN,
    ];
    const DOC: &'static str = "\
skimmer/Takeoff-v1: leave the water quickly and cheaply, from any start near rest.

Action space: Box(-1, 1, (2,), float32). a[0] maps linearly to the lift amplitude q = L / (m g)
in [q_min, q_max] (default [0, 4]), a[1] to the thrust-to-lift ratio p in [p_min, p_max]
(default [0, 1]), held for one wingbeat. Out-of-range actions are clipped to [-1, 1]; the total
force q*sqrt(1 + p^2) is capped at force_max (default 4) by lowering q. NaN/inf actions raise
ValueError and change nothing.

Observation space: Box(4,) float32, [y/H, ydot/(2 pi f H), xdot/c_min, attached] with
H = 259.6 um, 2 pi f H = 0.189 m/s, c_min = 0.23 m/s, attached 1 or 0; the first three are
clipped to +-100 (y = 100 H = 26 mm is far out of the water's reach).

Rewards per wingbeat: -beat_cost - energy_cost * effort (effort = wing impulse in units of
m g / f: q sqrt(1 + p^2) (1 + r) / pi), plus success_bonus on success.

Starting state: attached, y = y_rest + H * U(start_y) (y_rest = -H), ydot = 2 pi f H *
U(start_ydot), xdot = c_min * U(start_xdot), drawn from the seed; reset(options={\"y\": ...,
\"ydot\": ..., \"xdot\": ..., \"x\": ...}) fixes any of them (SI units).

Episode end: terminated on success = airborne for success_beats (20) wingbeats after the last
meniscus break with no re-landing; truncated after horizon (200) wingbeats or if the integrator
exceeds its budget (info[\"budget_exceeded\"]).";

    fn horizon(&self) -> u64 {
        self.horizon
    }
    fn start(&self) -> StartRanges {
        StartRanges::of(self.start_y, self.start_ydot, self.start_xdot)
    }

    fn validate_keys(&self) -> Result<(), ConfigError> {
        if self.success_beats == 0 || self.success_beats > MAX_HORIZON {
            return Err(ConfigError::invalid(
                "success_beats",
                self.success_beats,
                &format!("must lie in [1, {MAX_HORIZON}] (a success longer than any horizon is none)"),
            ));
        }
        check_non_negative("success_bonus", self.success_bonus)?;
        check_non_negative("beat_cost", self.beat_cost)?;
        check_non_negative("energy_cost", self.energy_cost)
    }

    fn outcome(&self, b: &BeatSummary) -> Outcome {
        let success = b.airborne_time >= (self.success_beats as f64 - 1e-9) * b.scales.period;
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
