//! Right-hand side of the equations of motion for one mode of the piecewise-smooth system.
//!
//! State vector `u = [x, ẋ, y, ẏ, W]`, W being the mechanical work the wing force has done on
//! the body (∫ L_y ẏ + T_x ẋ dt), carried as a quadrature so energy budgets come for free.

use crate::contact::Mode;
use crate::forces::{
    air_drag, capillary_wave_drag_branch, gravity, surface_tension, water_drag, wing_lift,
    wing_thrust, Branch, Model,
};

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

/// Vertical acceleration of a claw resting at the switch `y = level` (ẏ = 0, so no water drag)
/// if it were on `branch`: the one-sided vector fields of the Filippov construction.
#[inline]
pub fn side_acceleration(m: &Model, lift_y: f64, level: f64, branch: Branch) -> f64 {
    (lift_y - gravity(m) + surface_tension(m, level, branch)) / m.params.mass
}

/// du/dt in `mode`, with the x-branch `fast` (capillary–gravity wave drag on) and the
/// half-stroke `down` fixed for the stretch being integrated.
#[inline]
pub fn rhs(m: &Model, wing: &Wing, mode: Mode, fast: bool, down: bool, t: f64, u: &State) -> State {
    let mass = m.params.mass;
    let xdot = u[XDOT];
    let ydot = u[YDOT];
    let ly = wing.lift_y(m, t, down);
    let tx = wing_thrust(wing.p, ly);
    let mut fx = tx - air_drag(m, xdot);
    let (vy, ay) = match mode {
        Mode::Free(branch) => {
            fx -= water_drag(m, xdot) + capillary_wave_drag_branch(m, xdot, fast);
            let fy = ly - gravity(m) - water_drag(m, ydot) + surface_tension(m, u[Y], branch);
            (ydot, fy / mass)
        }
        Mode::Sliding(_) => {
            fx -= water_drag(m, xdot) + capillary_wave_drag_branch(m, xdot, fast);
            (0.0, 0.0)
        }
        Mode::Airborne => (ydot, (ly - gravity(m)) / mass),
    };
    [xdot, fx / mass, vy, ay, ly * vy + tx * xdot]
}
