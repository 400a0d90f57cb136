//! The observation vector: the state scaled to O(1).

use crate::integrate::SimState;
use crate::model::forces::Model;
use crate::model::state::{XDOT, Y, YDOT};

/// Length of the observation vector.
pub const OBS_DIM: usize = 4;

/// The scaled y, ẏ and ẋ are clipped to ±OBS_LIMIT (y = 100 H = 26 mm: far out of the water's
/// reach), so the observation space has finite bounds.
pub const OBS_LIMIT: f64 = 100.0;

/// `[y / H, ẏ / (2πfH), ẋ / c_min, attached]` as float32 (attached: 1.0 or 0.0), the first
/// three clipped to ±[`OBS_LIMIT`].
pub fn observation(m: &Model, s: &SimState) -> [f32; OBS_DIM] {
    let clip = |v: f64| v.clamp(-OBS_LIMIT, OBS_LIMIT) as f32;
    [
        clip(s.u[Y] / m.h_max),
        clip(s.u[YDOT] / m.ydot_scale()),
        clip(s.u[XDOT] / m.params.c_min),
        if s.attached() { 1.0 } else { 0.0 },
    ]
}
