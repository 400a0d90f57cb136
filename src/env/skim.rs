//! `skimmer/Skim-v1`: go far along the water without breaking the meniscus.

use crate::env::task::{check_non_negative, task_section, BeatSummary, Outcome, TaskDef};
use crate::error::ConfigError;

task_section! {
    /// `[skim]`: go far along the water without breaking the meniscus.
    pub struct Skim {
        pub break_penalty: f64,
        pub energy_cost: f64,
    }
}

impl TaskDef for Skim {
    const NAME: &'static str = "skim";
    const ID: &'static str = "skimmer/Skim-v1";
    const TOML: &'static str = include_str!("../../envs/skim.toml");
    const SURVIVAL_IS_SUCCESS: bool = true;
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

    fn validate_keys(&self) -> Result<(), ConfigError> {
        check_non_negative("break_penalty", self.break_penalty)?;
        check_non_negative("energy_cost", self.energy_cost)
    }

    fn outcome(&self, b: &BeatSummary) -> Outcome {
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
