//! The contact state machine: attached (on a branch of S, or sliding on one of its switches)
//! or airborne, and the transitions the integrator's events trigger.

use crate::error::SimError;
use crate::model::forces::{gravity, surface_tension, Branch, Model};
use crate::model::state::{State, Wing, Y, YDOT};

/// A switch of the surface-tension law on which the claw can rest (Filippov sliding).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// y = −H: S jumps from +F (below) to ≈ 0 (literal reading) above.
    MinusH,
    /// y = 0: S jumps from +F sech(H/R) to −F sech(H/R).
    Zero,
}

impl Level {
    pub fn height(self, m: &Model) -> f64 {
        match self {
            Level::MinusH => -m.h_max,
            Level::Zero => 0.0,
        }
    }
    /// The branches below and above the switch.
    pub fn sides(self) -> (Branch, Branch) {
        match self {
            Level::MinusH => (Branch::Below, Branch::Lower),
            Level::Zero => (Branch::Lower, Branch::Upper),
        }
    }
}

/// The discrete state of the hybrid system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Attached, moving on one branch of S.
    Free(Branch),
    /// Attached, resting on a switch of S with ẏ = 0 (both sides push into it).
    Sliding(Level),
    /// Detached: the meniscus has broken, no surface forces.
    Airborne,
}

impl Mode {
    pub fn attached(self) -> bool {
        !matches!(self, Mode::Airborne)
    }
}

/// What a transition means to an observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// The meniscus broke (y rose above +H): a take-off event.
    Break,
    /// The claw came back down to y = 0 and the meniscus formed again.
    Reattach,
    /// The claw was captured on a switch (sliding starts).
    SlideStart,
    /// The claw left a switch (sliding ends).
    SlideEnd,
    /// Any other switch crossing (branch of S, or |ẋ| = c_min).
    Switch,
}

/// Vertical acceleration of a claw resting at the switch `y = level` (ẏ = 0, so no water drag)
/// if it were on `branch`: the one-sided vector fields of the Filippov construction.
#[inline]
pub fn side_acceleration(m: &Model, lift_y: f64, level: f64, branch: Branch) -> f64 {
    (lift_y - gravity(m) + surface_tension(m, level, branch)) / m.params.mass
}

/// One-sided accelerations (below, above) at a switch, at time `t` with half-stroke `down`.
pub fn sides_at(m: &Model, wing: &Wing, level: Level, t: f64, down: bool) -> (f64, f64) {
    let ly = wing.lift_y(m, t, down);
    let c = level.height(m);
    let (lo, hi) = level.sides();
    (
        side_acceleration(m, ly, c, lo),
        side_acceleration(m, ly, c, hi),
    )
}

/// Both one-sided vector fields point into the switch: the claw can rest on it.
pub fn pushes_in(below: f64, above: f64) -> bool {
    below > 0.0 && above < 0.0
}

/// The switch (if any) at height `y`.
pub fn level_at(m: &Model, y: f64) -> Option<Level> {
    if y == -m.h_max {
        Some(Level::MinusH)
    } else if y == 0.0 {
        Some(Level::Zero)
    } else {
        None
    }
}

/// The mode of an attached claw that reaches the switch `level` with vertical speed `ydot`
/// (`up` = crossing upward). It is captured (sliding, ẏ := 0) when slower than the capture
/// speed and both sides push into the switch; otherwise it crosses onto the far side.
#[allow(clippy::too_many_arguments)] // the event's whole context; bundling it would only rename it
pub fn cross(
    m: &Model,
    wing: &Wing,
    level: Level,
    t: f64,
    down: bool,
    u: &mut State,
    up: bool,
    capture_speed: f64,
) -> Mode {
    let (below, above) = sides_at(m, wing, level, t, down);
    if u[YDOT].abs() < capture_speed && pushes_in(below, above) {
        u[YDOT] = 0.0;
        return Mode::Sliding(level);
    }
    let (lo, hi) = level.sides();
    Mode::Free(if up { hi } else { lo })
}

/// The mode of an initial state (attached or not) at time `t`.
pub fn classify(
    m: &Model,
    wing: &Wing,
    t: f64,
    down: bool,
    u: &mut State,
    attached: bool,
) -> Result<Mode, SimError> {
    let y = u[Y];
    let ydot = u[YDOT];
    if !attached {
        if y < 0.0 {
            return Err(SimError::State(format!(
                "a detached claw must start at y >= 0, got y = {y} m"
            )));
        }
        return Ok(Mode::Airborne);
    }
    if y > m.h_max && !m.params.wetted {
        return Err(SimError::State(format!(
            "an attached claw must start at y <= H = {} m (the meniscus breaks above), got y = {y} m",
            m.h_max
        )));
    }
    if let Some(level) = level_at(m, y) {
        let (lo, hi) = level.sides();
        if ydot > 0.0 {
            return Ok(Mode::Free(hi));
        }
        if ydot < 0.0 {
            return Ok(Mode::Free(lo));
        }
        let (below, above) = sides_at(m, wing, level, t, down);
        return Ok(if pushes_in(below, above) {
            Mode::Sliding(level)
        } else if above > 0.0 {
            Mode::Free(hi)
        } else {
            Mode::Free(lo)
        });
    }
    Ok(Mode::Free(Branch::at(m, y)))
}

/// Re-checks a sliding claw when the forcing changes (a new wingbeat's amplitude, a stroke
/// reversal): it leaves the switch on the side whose field now points away.
pub fn recheck_sliding(m: &Model, wing: &Wing, mode: Mode, t: f64, down: bool) -> Mode {
    if let Mode::Sliding(level) = mode {
        let (below, above) = sides_at(m, wing, level, t, down);
        let (lo, hi) = level.sides();
        if above > 0.0 {
            return Mode::Free(hi);
        }
        if below < 0.0 {
            return Mode::Free(lo);
        }
    }
    mode
}

/// Whether the continuous state `u` can be in `mode`: a sliding claw sits exactly on its switch
/// with ẏ = 0; a free one lies on its branch's interval (within `slack`·H); an airborne one at
/// y ≥ 0; every component finite. The error says what is off.
pub fn consistent(m: &Model, mode: Mode, u: &State, slack: f64) -> Result<(), String> {
    if let Some(v) = u.iter().find(|v| !v.is_finite()) {
        return Err(format!("non-finite state component {v}"));
    }
    let (y, ydot) = (u[Y], u[YDOT]);
    let tol = slack * m.h_max;
    match mode {
        Mode::Sliding(level) => {
            if y != level.height(m) || ydot != 0.0 {
                return Err(format!(
                    "sliding on {level:?} (y = {} m) but y = {y} m, ydot = {ydot} m/s",
                    level.height(m)
                ));
            }
        }
        Mode::Free(branch) => {
            let (lo, hi) = branch.interval(m);
            if !(y >= lo - tol && y <= hi + tol) {
                return Err(format!(
                    "attached on branch {branch:?} [{lo}, {hi}] m but y = {y} m"
                ));
            }
            if branch == Branch::Above && !m.params.wetted {
                return Err("attached above H, but the meniscus is not wetted".into());
            }
        }
        Mode::Airborne => {
            if y < -tol {
                return Err(format!("airborne below the water line, y = {y} m"));
            }
        }
    }
    Ok(())
}
