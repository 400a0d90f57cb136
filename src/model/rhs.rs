//! Right-hand side of the equations of motion for one mode of the piecewise-smooth system
//! (docs/model.md#equations-of-motion).

use crate::model::contact::Mode;
use crate::model::forces::{
    air_drag, capillary_wave_drag_branch, gravity, surface_tension, water_drag, wing_thrust, Model,
};
use crate::model::state::{State, Wing, XDOT, Y, YDOT};

/// du/dt in `mode`, with the x-branch `fast` (capillary–gravity wave drag on) and the
/// half-stroke `down` fixed for the stretch being integrated.
#[inline]
pub fn rhs(m: &Model, wing: &Wing, mode: Mode, fast: bool, down: bool, t: f64, u: &State) -> State {
    rhs_given_lift(m, wing, mode, fast, wing.lift_y(m, t, down), u)
}

/// [`rhs`] with the wing's lift `ly` = L_y(t) already evaluated: the lift depends on t alone,
/// and a DOPRI5 step evaluates two stages at the same time (k6 and k7), so the integrator
/// computes it once per distinct time.
#[inline(always)]
pub fn rhs_given_lift(m: &Model, wing: &Wing, mode: Mode, fast: bool, ly: f64, u: &State) -> State {
    let mass = m.params.mass;
    let xdot = u[XDOT];
    let ydot = u[YDOT];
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
