//! What a benchmark level varies around a task: sensing (noise, partial observation, delay),
//! actuation (noise on q and p, a rate limit on q), disturbances (vertical kicks while on the
//! water) and the domain (σ, r and mass drawn per episode). Each is a config section with every
//! key off by default, so a task file without them behaves as before, bit for bit: nothing here
//! draws from the env's random stream unless it is switched on.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::model::params::{check_in, Params};

/// `[sensing]`: what the policy sees.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensing {
    /// Standard deviation of Gaussian noise added to the scaled y, ẏ, ẋ of each observation.
    pub obs_noise: f64,
    /// Only y and the contact state are seen: the velocities read 0.
    pub partial: bool,
    /// Wingbeats the observation lags behind the state (0 or 1).
    pub obs_delay: u32,
}

/// `[actuation]`: how faithfully the wings follow the action.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Actuation {
    /// Multiplicative noise on q and p per wingbeat: q·max(0, 1 + q_noise·N(0, 1)).
    pub q_noise: f64,
    pub p_noise: f64,
    /// The most q may change from one wingbeat to the next (units of m g; 0: no limit). It
    /// starts from q = 0 at a reset.
    pub q_rate_max: f64,
}

/// `[disturbance]`: ripples on the water.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Disturbance {
    /// Probability per wingbeat of a vertical kick while attached.
    pub kick_prob: f64,
    /// Standard deviation of the kick's ẏ change, in units of 2πfH.
    pub kick_ydot: f64,
}

/// `[domain]`: physical parameters drawn per episode (domain randomization).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Domain {
    /// σ, r and the mass are scaled by U(1 − spread, 1 + spread) at each reset.
    pub sigma_spread: f64,
    pub r_spread: f64,
    pub mass_spread: f64,
}

impl Sensing {
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_in("obs_noise", self.obs_noise, 0.0, 10.0)?;
        if self.obs_delay > 1 {
            return Err(ConfigError::invalid(
                "obs_delay",
                self.obs_delay,
                "must be 0 or 1",
            ));
        }
        Ok(())
    }
    pub fn is_active(&self) -> bool {
        self.obs_noise > 0.0 || self.partial || self.obs_delay > 0
    }
}

impl Actuation {
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_in("q_noise", self.q_noise, 0.0, 1.0)?;
        check_in("p_noise", self.p_noise, 0.0, 1.0)?;
        check_in("q_rate_max", self.q_rate_max, 0.0, 100.0)
    }
}

impl Disturbance {
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_in("kick_prob", self.kick_prob, 0.0, 1.0)?;
        check_in("kick_ydot", self.kick_ydot, 0.0, 10.0)
    }
}

impl Domain {
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_in("sigma_spread", self.sigma_spread, 0.0, 0.5)?;
        check_in("r_spread", self.r_spread, 0.0, 0.5)?;
        check_in("mass_spread", self.mass_spread, 0.0, 0.5)
    }
    pub fn is_active(&self) -> bool {
        self.sigma_spread > 0.0 || self.r_spread > 0.0 || self.mass_spread > 0.0
    }

    /// The factors (σ, r, mass) of one episode, drawn only when the domain varies.
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> [f64; 3] {
        if !self.is_active() {
            return [1.0; 3];
        }
        let mut f = |s: f64| 1.0 + s * (2.0 * rng.random::<f64>() - 1.0);
        [f(self.sigma_spread), f(self.r_spread), f(self.mass_spread)]
    }

    /// The corners of the box the factors are drawn from (the nominal `[1, 1, 1]` alone when
    /// the domain does not vary). A start range is checked against each: its bounds, in H
    /// above the rest height, move with rest/H, which is monotone in σ and in the mass, so the
    /// corners are the extremes of every episode the level can draw.
    pub fn corners(&self) -> Vec<[f64; 3]> {
        if !self.is_active() {
            return vec![[1.0; 3]];
        }
        let s = [self.sigma_spread, self.r_spread, self.mass_spread];
        (0..8)
            .map(|bits: usize| {
                std::array::from_fn(|i| {
                    if bits >> i & 1 == 1 {
                        1.0 + s[i]
                    } else {
                        1.0 - s[i]
                    }
                })
            })
            .collect()
    }

    /// `base` with the factors applied (r kept within [0, 1]).
    pub fn apply(base: &Params, factors: [f64; 3]) -> Params {
        let mut p = base.clone();
        p.sigma *= factors[0];
        p.r = (p.r * factors[1]).clamp(0.0, 1.0);
        p.mass *= factors[2];
        p
    }
}

/// A standard normal draw (Box–Muller on two uniforms of the env's stream).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // in (0, 1]
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
