//! What reset and step can reach: bounds on an env's state at time t after a number of
//! wingbeats, so that a restored state is refused unless the env could have got there.
//!
//! A reset starts within the explicit-start limits. From there every force but the drags is
//! bounded (the wing's by the action limits, gravity, the surface tension by F) and the drags
//! only slow the body down, so each speed grows at most linearly in t and each position at most
//! quadratically; a ripple adds at most one bounded kick per wingbeat. The bounds are loose (a
//! beetle gets nowhere near them) but they are finite and they keep every reward of the next
//! steps finite: a restored x or ẏ near the largest double cannot be produced this way.

use crate::env::config::{ActionLimits, MAX_P};
use crate::env::variation::Disturbance;
use crate::model::forces::Model;
use crate::model::state::{State, WORK, X, XDOT, Y, YDOT};

/// Bounds of an explicit start (docs/model.md#env): far outside them the model has nothing to
/// say, and a large x would lose the distance reward to rounding.
pub const START_Y_LIMIT_H: f64 = 100.0;
pub const START_SPEED_LIMIT: f64 = 100.0;
pub const START_X_LIMIT_M: f64 = 1000.0;

/// The largest |N(0, 1)| draw [`crate::env::variation::normal`] can return: its Box–Muller
/// radius √(−2 ln u₁) with u₁ at least 2⁻⁵³ (a uniform double in (0, 1]).
pub fn normal_max() -> f64 {
    (-2.0 * 2f64.powi(-53).ln()).sqrt()
}

/// The largest wing-force amplitude q·√(1+p²) (units of m g) any step can command: the cap
/// `force_max`, or the action box's corner when a rate limit raises q past the cap's q for the
/// current p.
pub fn wing_force_max(a: &ActionLimits) -> f64 {
    a.force_max
        .max(a.q_max * (1.0 + a.p_max.min(MAX_P).powi(2)).sqrt())
}

/// Bounds on |x|, |ẋ|, |y|, |ẏ| and the last wingbeat's |W| at time `t` after `beats`
/// wingbeats.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    pub bound: State,
}

/// A bound is compared with this much slack, for the rounding of the arithmetic that built it.
const SLACK: f64 = 1e-9;

impl Reach {
    pub fn new(
        m: &Model,
        action: &ActionLimits,
        ripples: &Disturbance,
        t: f64,
        beats: u64,
    ) -> Self {
        let wing = wing_force_max(action) * m.weight;
        let (ax, ay) = (
            wing / m.params.mass,
            (wing + m.weight + m.f_max) / m.params.mass,
        );
        let kicks = beats as f64 * ripples.kick_ydot * normal_max() * m.ydot_scale();
        let vx = START_SPEED_LIMIT * m.params.c_min + ax * t;
        let vy = START_SPEED_LIMIT * m.ydot_scale() + ay * t + kicks;
        let mut bound = [0.0; 5];
        bound[XDOT] = vx;
        bound[YDOT] = vy;
        bound[X] = START_X_LIMIT_M + vx * t;
        bound[Y] = START_Y_LIMIT_H * m.h_max + vy * t;
        bound[WORK] = wing * (vx + vy) * m.period();
        Reach {
            bound: bound.map(|b| b * (1.0 + SLACK)),
        }
    }

    /// `Err` naming the first component of `u` beyond its bound.
    pub fn check(&self, u: &State) -> Result<(), String> {
        const NAMES: [&str; 5] = ["x", "xdot", "y", "ydot", "work"];
        for ((name, v), b) in NAMES.iter().zip(u).zip(self.bound) {
            if v.is_nan() || v.abs() > b {
                return Err(format!(
                    "{name} = {v:e} is beyond what reset and step can reach by then (|{name}| <= {b:e})"
                ));
            }
        }
        Ok(())
    }
}
