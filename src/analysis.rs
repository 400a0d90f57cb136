//! Analyses of the vertical dynamics: the largest Lyapunov exponent.
//!
//! Method: two trajectories (Benettin et al.), renormalised every wingbeat, rather than the
//! variational equations with saltation matrices. Why: the vertical motion switches mode many
//! times a wingbeat (branches of S, Filippov sliding on y = −H, whose capture *collapses*
//! perturbations exactly), and the two-trajectory method handles all of it with the one
//! integrator that is tested against the oracle, instead of a second, saltation-matrix code
//! path for every switch type. The separation d0 is small (1e-7 in the scaled (y/H, ẏ/2πfH)
//! plane) and the integration tight (the setup's rtol, 1e-10 by default), so the finite-size
//! error is far below the exponents' spread across q.

use nalgebra::Vector2;

use crate::error::SimError;
use crate::integrate::{advance, Quiet, SimState};
use crate::model::forces::Model;
use crate::model::state::{Wing, XDOT, Y, YDOT};
use crate::pool::{Cancel, Pool};
use crate::sim::{check_work, SimSetup};

/// The result for one (q, p).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lyapunov {
    /// Largest exponent (1/s); −∞ when both trajectories came to rest exactly (captured on a
    /// switch: a superstable orbit).
    pub exponent: f64,
    /// Wingbeats averaged over.
    pub beats: usize,
    /// The meniscus broke (take-off) before the end: the exponent covers the attached part.
    pub broke: bool,
}

fn scaled(m: &Model, s: &SimState) -> Vector2<f64> {
    Vector2::new(s.u[Y] / m.h_max, s.u[YDOT] / m.ydot_scale())
}

/// Largest Lyapunov exponent of the vertical motion at constant (q, p), after `transient`
/// wingbeats, averaged over `beats` wingbeats, from the setup's start.
pub fn largest_lyapunov(
    setup: &SimSetup,
    q: f64,
    p: f64,
    transient: usize,
    beats: usize,
    d0: f64,
    cancel: &Cancel,
) -> Result<Lyapunov, SimError> {
    setup.validate()?;
    for (name, v) in [("q", q), ("p", p)] {
        if !v.is_finite() {
            return Err(SimError::Input(format!("`{name}` must be finite, got {v}")));
        }
    }
    if !(d0.is_finite() && d0 > 0.0) {
        return Err(SimError::Input(format!("d0 must be > 0, got {d0}")));
    }
    let m = Model::new(setup.params.clone());
    let wing = Wing {
        lift: q * m.weight,
        p,
        r: m.params.r,
        phi: setup.phi,
    };
    let period = m.period();
    let y0 = setup.y0.unwrap_or_else(|| m.rest_height());
    let xy = [setup.x0, setup.xdot0, y0, setup.ydot0];
    let mut a = SimState::new(&m, &wing, 0.0, xy, true)?;
    let mut k = 0usize;
    let step = |s: &mut SimState, k: usize| {
        advance(
            &m,
            &setup.solver,
            &wing,
            s,
            (k + 1) as f64 * period,
            &mut Quiet,
        )
    };
    for _ in 0..transient {
        if cancel.is_cancelled() {
            return Err(SimError::Interrupted);
        }
        step(&mut a, k)?;
        k += 1;
        if !a.attached() {
            return Ok(Lyapunov {
                exponent: f64::NAN,
                beats: 0,
                broke: true,
            });
        }
    }
    // The perturbed twin: displaced along (1, 1)/√2 in the scaled plane, re-classified (a
    // claw resting on −H is lifted off it).
    let place = |a: &SimState, dir: Vector2<f64>| -> Result<SimState, SimError> {
        let y = a.u[Y] + dir[0] * m.h_max;
        let ydot = a.u[YDOT] + dir[1] * m.ydot_scale();
        let b =
            SimState::new(&m, &wing, a.t, [a.u[0], a.u[XDOT], y, ydot], true)?.with_control_of(a);
        Ok(b)
    };
    let mut dir = Vector2::new(1.0, 1.0).normalize() * d0;
    let mut b = place(&a, dir)?;
    let mut sum = 0.0;
    let mut n = 0usize;
    let floor = 1e-12 * d0;
    for _ in 0..beats {
        if cancel.is_cancelled() {
            return Err(SimError::Interrupted);
        }
        step(&mut a, k)?;
        step(&mut b, k)?;
        k += 1;
        if !a.attached() || !b.attached() {
            let exponent = if n > 0 {
                sum / (n as f64 * period)
            } else {
                f64::NAN
            };
            return Ok(Lyapunov {
                exponent,
                beats: n,
                broke: true,
            });
        }
        let delta = scaled(&m, &b) - scaled(&m, &a);
        let d = delta.norm();
        if d <= floor {
            // Both captured on the same switch: the perturbation is gone, exactly.
            return Ok(Lyapunov {
                exponent: f64::NEG_INFINITY,
                beats: n + 1,
                broke: false,
            });
        }
        sum += (d / d0).ln();
        n += 1;
        dir = delta * (d0 / d);
        b = place(&a, dir)?;
    }
    Ok(Lyapunov {
        exponent: sum / (n as f64 * period),
        beats: n,
        broke: false,
    })
}

/// [`largest_lyapunov`] for many q values at once, in parallel over `threads` workers.
#[allow(clippy::too_many_arguments)] // the scan's whole setting, plus the pool and the cancel flag
pub fn lyapunov_batch(
    setup: &SimSetup,
    qs: &[f64],
    p: f64,
    transient: usize,
    beats: usize,
    d0: f64,
    threads: Option<usize>,
    cancel: &Cancel,
) -> Result<Vec<Lyapunov>, SimError> {
    // Two trajectories per q, no output arrays: only the work is bounded.
    check_work(2 * qs.len(), transient + beats)?;
    let mut pool = Pool::new(threads).map_err(SimError::Input)?;
    pool.map(qs, &|&q| {
        largest_lyapunov(setup, q, p, transient, beats, d0, cancel)
    })
    .map_err(SimError::Input)?
    .into_iter()
    .collect()
}
