//! `skimmer/Skim-v1`: go far along the water without breaking the meniscus.

use serde::{Deserialize, Serialize};

use crate::env::task::{
    check_non_negative, success_rate, Aggregate, BeatSummary, Metric, Outcome, Range, StartRanges,
    Task, RETURN,
};
use crate::error::ConfigError;

/// `[skim]`: go far along the water without breaking the meniscus. The keys' meanings are in
/// envs/skim.toml.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Skim {
    pub horizon: u64,
    pub break_penalty: f64,
    pub energy_cost: f64,
    pub start_y: Range,
    pub start_ydot: Range,
    pub start_xdot: Range,
}

/// The mean forward speed of an episode.
const SPEED: Metric = Metric::new(
    "speed_ms_mean",
    "speed",
    Aggregate::Mean,
    "m/s",
    "mean forward speed over the episode",
);

impl Task for Skim {
    const NAME: &'static str = "skim";
    const ID: &'static str = "skimmer/Skim-v1";
    const TOML: &'static str = include_str!("../../../envs/skim.toml");
    const SURVIVAL_IS_SUCCESS: bool = true;
    const METRICS: &'static [Metric] = &[
        success_rate("episodes that reached the horizon without breaking the meniscus"),
        Metric::new(
            "break_rate",
            "broke",
            Aggregate::Rate,
            "",
            "episodes in which the meniscus broke",
        ),
        SPEED.headline(),
        Metric {
            name: "speed_cmin_mean",
            unit: "c_min",
            meaning: "mean forward speed over the episode, in units of c_min",
            ..SPEED.scaled(Some("c_min"), 1.0)
        },
        Metric::new(
            "distance_mm_mean",
            "x_before_break",
            Aggregate::Mean,
            "mm",
            "distance along the water before the first meniscus break (or in the whole episode)",
        )
        .scaled(None, 1e3),
        RETURN,
    ];
    const DOC: &'static str = "\
skimmer/Skim-v1: go far along the water without breaking the meniscus.

Action space: as Takeoff-v1 (Box(-1, 1, (2,), float32) mapped to q and p) with q in [0, 4],
p in [0, 2] (the body-angle range) and force_max = 9.

Observation space: as Takeoff-v1, [y/H, ydot/(2 pi f H), xdot/c_min, attached].

Rewards per wingbeat: dx / (c_min/f) - energy_cost * effort (the first term is the wingbeat's
mean speed in units of c_min); a meniscus break costs break_penalty (50).

Starting state: attached near rest, y = y_rest + H * U(start_y) (default [0, 0.05]),
ydot = xdot = 0; reset options as Takeoff-v1.

Episode end: terminated when the meniscus breaks; truncated after horizon (200) wingbeats
(info[\"success\"] is then true) or on an integrator budget overrun.";

    fn horizon(&self) -> u64 {
        self.horizon
    }
    fn start(&self) -> StartRanges {
        StartRanges::of(self.start_y, self.start_ydot, self.start_xdot)
    }

    fn validate_keys(&self) -> Result<(), ConfigError> {
        check_non_negative("break_penalty", self.break_penalty)?;
        check_non_negative("energy_cost", self.energy_cost)
    }

    fn outcome(&self, b: &BeatSummary) -> Outcome {
        let mut reward = b.dx / (b.scales.c_min * b.scales.period) - self.energy_cost * b.effort;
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
