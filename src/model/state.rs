//! The continuous state vector and the wing forcing held over a stretch of time.
//!
//! `u = [x, ẋ, y, ẏ, W]`, W being the mechanical work the wing force has done on the body
//! (∫ L_y ẏ + T_x ẋ dt), carried as a quadrature so energy budgets come for free
//! (docs/model.md#state).

use crate::model::forces::{wing_lift, Model};

/// Number of state components.
pub const N: usize = 5;
pub type State = [f64; N];
pub const X: usize = 0;
pub const XDOT: usize = 1;
pub const Y: usize = 2;
pub const YDOT: usize = 3;
pub const WORK: usize = 4;

/// The wing forcing held over a stretch of time: amplitude, thrust ratio and stroke half.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wing {
    /// Lift amplitude L (N).
    pub lift: f64,
    /// Thrust-to-lift ratio p.
    pub p: f64,
    /// Upstroke/downstroke force ratio r.
    pub r: f64,
    /// Stroke phase at t = 0 (rad).
    pub phi: f64,
}

impl Wing {
    /// L_y(t) on a fixed half-stroke (`down` = downstroke formula), continued smoothly, so a
    /// stage that strays over a stroke reversal does not see the slope jump.
    #[inline]
    pub fn lift_y(&self, m: &Model, t: f64, down: bool) -> f64 {
        let s = (m.omega * t + self.phi).sin();
        if down {
            self.lift * s
        } else {
            self.r * self.lift * s
        }
    }

    /// L_y(t) with the half-stroke taken from the sign of s (for points off a reversal).
    #[inline]
    pub fn lift_y_at(&self, m: &Model, t: f64) -> f64 {
        wing_lift(self.lift, self.r, (m.omega * t + self.phi).sin())
    }
}
