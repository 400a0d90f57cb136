//! Switching functions of each mode and their roots on a step's dense output.
//!
//! Convention: a switching function g is ≤ 0 while the state stays in its mode's region and
//! turns > 0 when it leaves; the event is the first root in the step. The bracket's right end
//! (already past the switch) is returned, so the restarted integration begins on the new side.

use super::dopri5::Step;
use crate::model::contact::{sides_at, Mode};
use crate::model::forces::Model;
use crate::model::state::{Wing, XDOT, Y, YDOT};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// y fell below the lower end of the region (−H, 0 or +H; re-attachment when airborne).
    YLow,
    /// y rose above the upper end (−H, 0, or +H: the meniscus breaks).
    YHigh,
    /// Sliding: the field above the switch turned upward.
    SlideUp,
    /// Sliding: the field below the switch turned downward.
    SlideDown,
    /// |ẋ| rose through c_min.
    XToFast,
    /// |ẋ| fell through c_min.
    XToSlow,
}

/// The y-interval of an attached or airborne mode (sliding has none).
pub fn y_bounds(m: &Model, mode: Mode) -> Option<(f64, f64)> {
    match mode {
        Mode::Free(b) => Some(b.interval(m)),
        Mode::Airborne => Some((0.0, f64::INFINITY)),
        Mode::Sliding(_) => None,
    }
}

/// Illinois (modified regula falsi) on θ ∈ [a, b] with g(a) ≤ 0 < g(b); returns the right end.
fn bracket_root<G: FnMut(f64) -> f64>(
    mut g: G,
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
    tol: f64,
) -> f64 {
    let mut side = 0i8;
    for _ in 0..200 {
        if b - a <= tol {
            break;
        }
        let mut c = b - gb * (b - a) / (gb - ga);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let gc = g(c);
        if gc > 0.0 {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    b
}

/// The earliest event inside `step` (as θ ∈ (0, 1]), if any.
pub fn find_event(
    m: &Model,
    wing: &Wing,
    mode: Mode,
    fast: bool,
    down: bool,
    step: &Step,
) -> Option<(f64, Event)> {
    // θ-resolution: a few ulps of the absolute time.
    let tol = (4.0 * f64::EPSILON * step.t0.abs().max(m.period()) / step.h).max(4.0 * f64::EPSILON);
    let mut best: Option<(f64, Event)> = None;
    let mut consider = |theta: f64, ev: Event| {
        if best.is_none_or(|(b, _)| theta < b) {
            best = Some((theta, ev));
        }
    };

    // Height switches (and re-attachment / break).
    if let Some((lo, hi)) = y_bounds(m, mode) {
        let y1 = step.u1[Y];
        let py = step.dense_poly(Y);
        let (y0, reach) = (step.u0[Y], py.reach());
        // Most steps stay well inside the region: the interpolant's bound proves that no
        // crossing, single or double, can hide in the step, and the root searches are skipped.
        let inside = lo - y1 <= 0.0 && y1 - hi <= 0.0 && y0 - reach > lo && y0 + reach < hi;
        // An extremum of y inside the step can hide a double crossing: check it.
        let mut ext: Option<(f64, f64)> = None;
        let (v0, v1) = (step.u0[YDOT], step.u1[YDOT]);
        if !inside && v0 * v1 < 0.0 {
            let pv = step.dense_poly(YDOT);
            let gv = |th: f64| -(pv.at(th) * v0.signum());
            let th_e = bracket_root(gv, 0.0, -v0.abs(), 1.0, v1.abs(), tol);
            ext = Some((th_e, py.at(th_e)));
        }
        for (ev, g1, gsign) in [(Event::YLow, lo - y1, -1.0), (Event::YHigh, y1 - hi, 1.0)] {
            let level = if ev == Event::YLow { lo } else { hi };
            if inside || !level.is_finite() {
                continue;
            }
            let g = |th: f64| gsign * (py.at(th) - level);
            let mut right = None;
            if let Some((th_e, y_e)) = ext {
                if gsign * (y_e - level) > 0.0 {
                    right = Some((th_e, gsign * (y_e - level)));
                }
            }
            if right.is_none() && g1 > 0.0 {
                right = Some((1.0, g1));
            }
            if let Some((b, gb)) = right {
                let g0 = gsign * (y0 - level);
                let th = bracket_root(g, 0.0, g0.min(0.0), b, gb, tol);
                consider(th, ev);
            }
        }
    }

    // Sliding exits: functions of t alone.
    if let Mode::Sliding(level) = mode {
        let t0 = step.t0;
        let h = step.h;
        let (b0, a0) = sides_at(m, wing, level, t0, down);
        let (b1, a1) = sides_at(m, wing, level, t0 + h, down);
        if a1 > 0.0 {
            let g = |th: f64| sides_at(m, wing, level, t0 + th * h, down).1;
            consider(
                bracket_root(g, 0.0, a0.min(0.0), 1.0, a1, tol),
                Event::SlideUp,
            );
        }
        if b1 < 0.0 {
            let g = |th: f64| -sides_at(m, wing, level, t0 + th * h, down).0;
            consider(
                bracket_root(g, 0.0, (-b0).min(0.0), 1.0, -b1, tol),
                Event::SlideDown,
            );
        }
    }

    // The onset of capillary–gravity wave drag, |ẋ| = c_min (attached only).
    if mode.attached() {
        let c = m.params.c_min;
        let v0 = step.u0[XDOT];
        let v1 = step.u1[XDOT];
        if fast {
            let s = v0.signum();
            let g1 = c - s * v1;
            if g1 > 0.0 {
                let px = step.dense_poly(XDOT);
                let g = |th: f64| c - s * px.at(th);
                consider(
                    bracket_root(g, 0.0, (c - s * v0).min(0.0), 1.0, g1, tol),
                    Event::XToSlow,
                );
            }
        } else {
            for s in [1.0, -1.0] {
                let g1 = s * v1 - c;
                if g1 > 0.0 {
                    let px = step.dense_poly(XDOT);
                    let g = |th: f64| s * px.at(th) - c;
                    consider(
                        bracket_root(g, 0.0, (s * v0 - c).min(0.0), 1.0, g1, tol),
                        Event::XToFast,
                    );
                }
            }
        }
    }
    best
}
