//! The one integrator: adaptive DOPRI5 over the piecewise-smooth system, never stepping across
//! a switch. Stroke reversals (known in closed form) end integration stretches; every other
//! switch is an event located on the step's dense output, where the integration restarts with
//! a fresh step, in the new mode.
//!
//! Why not an existing crate: `ode_solvers` has dense output but no event location, and
//! `differential-equations` locates events but stores solutions on the heap and has no
//! notion of a mode switch with Filippov sliding; restarting it at every event would cost an
//! allocation each time. It allocates nothing (`tests/alloc.rs` checks it).

pub mod dopri5;
mod events;

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, SimError};
use crate::model::contact::{self, Level, Mode, Transition};
use crate::model::forces::{Branch, Model};
use crate::model::params::check_in;
use crate::model::rhs::rhs_given_lift;
use crate::model::state::{State, Wing, XDOT, Y, YDOT};
use dopri5::Step;
use events::{find_event, Event};

/// Integrator settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverOptions {
    /// Relative tolerance of the embedded error estimate. The absolute tolerance of each
    /// component is `rtol` times its scale (1 mm for x, c_min for ẋ, H for y, 2πfH for ẏ).
    pub rtol: f64,
    /// A claw that reaches a switch of S slower than this (m/s), with both sides pushing into
    /// it, is captured there (Filippov sliding, ẏ := 0) instead of chattering (docs/model.md#sliding).
    pub capture_speed: f64,
    /// Step attempts allowed per wingbeat before the integration gives up.
    pub max_steps_per_beat: u64,
    /// Events allowed per wingbeat (the Zeno guard).
    pub max_events_per_beat: u64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            rtol: 1e-8,
            capture_speed: 1e-4,
            max_steps_per_beat: 200_000,
            max_events_per_beat: 20_000,
        }
    }
}

impl SolverOptions {
    pub fn with_rtol(rtol: f64) -> Self {
        SolverOptions {
            rtol,
            ..Default::default()
        }
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        check_in("rtol", self.rtol, 1e-14, 1e-2)?;
        check_in("capture_speed", self.capture_speed, 0.0, 1.0)?;
        for (field, v) in [
            ("max_steps_per_beat", self.max_steps_per_beat),
            ("max_events_per_beat", self.max_events_per_beat),
        ] {
            if v == 0 || v > MAX_BUDGET {
                return Err(ConfigError::invalid(
                    field,
                    v,
                    &format!("must lie in [1, {MAX_BUDGET}]"),
                ));
            }
        }
        Ok(())
    }
}

/// The largest per-wingbeat step or event budget: bounds the work of one wingbeat.
pub const MAX_BUDGET: u64 = 10_000_000;

/// The complete dynamical state: restoring it restores the future bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimState {
    pub t: f64,
    pub u: State,
    pub mode: Mode,
    /// |ẋ| > c_min: the capillary–gravity wave drag's square root is switched on.
    pub fast: bool,
    /// The step size the controller suggests next (0: pick one).
    pub h: f64,
    /// The step each half-stroke starts from: `[downstroke, upstroke]` (0: none yet). The step
    /// carried across a stroke reversal suits the other half-stroke, and an env step is one
    /// wingbeat, one stretch of each kind, so the memory lives in the state (docs/physics.md).
    pub h_stretch: [f64; 2],
}

impl SimState {
    /// A state at time `t`, classified into its mode under `wing` (e.g. resting on y = −H).
    /// `xy = [x, ẋ, y, ẏ]`.
    pub fn new(
        m: &Model,
        wing: &Wing,
        t: f64,
        xy: [f64; 4],
        attached: bool,
    ) -> Result<Self, SimError> {
        let [x, xdot, y, ydot] = xy;
        for (name, v) in [("t", t), ("x", x), ("xdot", xdot), ("y", y), ("ydot", ydot)] {
            if !v.is_finite() {
                return Err(SimError::Input(format!(
                    "initial {name} must be finite, got {v}"
                )));
            }
        }
        let mut u = [x, xdot, y, ydot, 0.0];
        let down = stroke_is_down(m, wing, t, next_phase_point(m, wing, t, 0.0));
        let mode = contact::classify(m, wing, t, down, &mut u, attached)?;
        Ok(SimState {
            t,
            u,
            mode,
            fast: xdot.abs() > m.params.c_min,
            h: 0.0,
            h_stretch: [0.0; 2],
        })
    }

    pub fn attached(&self) -> bool {
        self.mode.attached()
    }

    /// This state with `other`'s step-size control (its suggestion and its per-half-stroke
    /// memory): a state re-made mid-run (a kick, a perturbed copy) integrates on as before.
    pub fn with_control_of(mut self, other: &SimState) -> Self {
        self.h = other.h;
        self.h_stretch = other.h_stretch;
        self
    }
}

/// Receives what happens during an integration. All methods default to doing nothing.
pub trait Observer {
    /// A transition of the contact state machine at time `t`.
    fn on_transition(&mut self, _t: f64, _what: Transition) {}
    /// Whether [`Observer::on_step`] should be called.
    fn wants_steps(&self) -> bool {
        false
    }
    /// An accepted step (with its dense output) integrated in `mode`, taken up to `t1` (the
    /// step's end, or an event inside it where the state was read off the dense output).
    fn on_step(&mut self, _step: &Step, _t1: f64, _mode: Mode) {}
    /// Asked every [`POLL_STEPS`] attempted steps: `true` stops [`advance`] with
    /// [`SimError::Interrupted`], leaving its state argument as it was.
    fn interrupted(&mut self) -> bool {
        false
    }
}

/// How many attempted steps [`advance`] takes between two [`Observer::interrupted`] polls: a
/// wingbeat takes a few dozen, so only a step that runs far past its usual cost (an extreme
/// tolerance or step budget) is ever polled, and a poll costs nothing on the usual ones.
pub const POLL_STEPS: u64 = 1024;

/// An observer that ignores everything.
pub struct Quiet;
impl Observer for Quiet {}

/// Work counters of one call to [`advance`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub steps: u64,
    pub rejected: u64,
    pub events: u64,
    pub rhs_evals: u64,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.steps += o.steps;
        self.rejected += o.rejected;
        self.events += o.events;
        self.rhs_evals += o.rhs_evals;
    }
}

/// The first time after `t` (by more than rounding) at which the stroke phase 2πft + φ equals
/// `offset` modulo π: offset 0 gives stroke reversals, π/2 the force extrema.
pub fn next_phase_point(m: &Model, wing: &Wing, t: f64, offset: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let theta = m.omega * t + wing.phi - offset;
    let mut k = (theta / pi).floor() + 1.0;
    let tiny = 8.0 * f64::EPSILON * t.abs().max(m.period());
    let mut tk = (k * pi - wing.phi + offset) / m.omega;
    // Rounding can leave the first candidate at or before t; the next one is half a stroke
    // later. Bounded: where t or φ is so large that k + 1 == k, no later point is found and
    // [`advance`] refuses the time instead of looping.
    for _ in 0..4 {
        if tk > t + tiny {
            break;
        }
        k += 1.0;
        tk = (k * pi - wing.phi + offset) / m.omega;
    }
    tk
}

/// Whether [t, t_b] (between two stroke reversals) is a downstroke.
fn stroke_is_down(m: &Model, wing: &Wing, t: f64, t_b: f64) -> bool {
    (m.omega * 0.5 * (t + t_b) + wing.phi).sin() >= 0.0
}

/// Whether `t` is a stroke reversal, up to the rounding of the times that name one: an env's
/// wingbeat ends at `(beat + 1) / f`, a few ulps from the reversal `next_phase_point` computes.
fn is_reversal(m: &Model, wing: &Wing, t: f64) -> bool {
    let pi = std::f64::consts::PI;
    let k = ((m.omega * t + wing.phi) / pi).round();
    let tk = (k * pi - wing.phi) / m.omega;
    (t - tk).abs() <= 64.0 * f64::EPSILON * t.abs().max(m.period())
}

/// |Σ_j E_j √c_j| over DOPRI5's error weights and nodes: the error estimate of one step over a
/// forcing K√τ that switches on at the step's start is this times K h^{3/2}
/// (tests/integrator.rs checks it against the tableau).
pub const SQRT_ONSET_ERROR: f64 = 3.042_520_089_459_912e-4;

/// The first step after the capillary–gravity wave drag switches on (|ẋ| rose through c_min),
/// sized so that its error estimate is about half the tolerance. Past the onset
/// |ẋ| − c_min ≈ a τ, so the drag's deceleration is K √τ with K = (k_wave / m) √(a / c_min),
/// and the step's error is [`SQRT_ONSET_ERROR`] · K h^{3/2}: the controller's h⁵ model would
/// propose a step far too long and see it rejected. `accel` is ẍ on the fast side at the
/// onset; `None` where |ẋ| is not growing there.
fn onset_step(m: &Model, rtol: f64, atol_xdot: f64, xdot: f64, accel: f64) -> Option<f64> {
    let a = accel * xdot.signum();
    // NaN (a non-finite stage) counts as not growing.
    if a.is_nan() || a <= 0.0 {
        return None;
    }
    let c = m.params.c_min;
    let k = m.k_wave / m.params.mass * (a / c).sqrt();
    // The RMS norm over 4 components: |r_ẋ| = 1 gives an error of 1/2.
    let scale = atol_xdot + rtol * xdot.abs().max(c);
    Some((scale / (SQRT_ONSET_ERROR * k)).powf(2.0 / 3.0))
}

/// L_y(t) over one stretch (fixed wing and half-stroke), remembering the last time asked: a
/// step's last two stages share a time (k6 and k7), and so do an event step's end and the
/// restart after it, so a sine is saved at each. The value is the same either way.
struct LiftMemo<'a> {
    m: &'a Model,
    wing: &'a Wing,
    down: bool,
    t: f64,
    ly: f64,
}

impl<'a> LiftMemo<'a> {
    fn new(m: &'a Model, wing: &'a Wing, down: bool) -> Self {
        LiftMemo {
            m,
            wing,
            down,
            t: f64::NAN,
            ly: 0.0,
        }
    }

    #[inline]
    fn at(&mut self, t: f64) -> f64 {
        if t != self.t {
            self.t = t;
            self.ly = self.wing.lift_y(self.m, t, self.down);
        }
        self.ly
    }
}

/// RMS of the error relative to `atol_i + rtol·max(|u0_i|, |u1_i|)` over x, ẋ, y, ẏ.
#[inline]
fn error_norm(step: &Step, atol: &[f64; 4], rtol: f64) -> f64 {
    let e = step.error();
    let mut s = 0.0;
    for i in 0..4 {
        let sc = atol[i] + rtol * step.u0[i].abs().max(step.u1[i].abs());
        let r = e[i] / sc;
        s += r * r;
    }
    (s * 0.25).sqrt()
}

/// Integrates `state` from its time to `t_end` under the constant wing `wing`: stretch by
/// stretch (each up to the next stroke reversal or `t_end`), each stretch step by step.
///
/// On error the state is left as it was.
pub fn advance<O: Observer>(
    m: &Model,
    opts: &SolverOptions,
    wing: &Wing,
    state: &mut SimState,
    t_end: f64,
    obs: &mut O,
) -> Result<Stats, SimError> {
    let mut run = Run::new(m, opts, wing, *state, obs);
    // Whether the stretch about to start begins at a stroke reversal (a new half-stroke).
    let mut at_reversal = is_reversal(m, wing, run.st.t);
    while run.st.t < t_end {
        at_reversal = run.stretch(t_end, at_reversal)?;
    }
    *state = run.st;
    Ok(run.stats)
}

/// One call of [`advance`]: the state being integrated (a copy, written back only on success),
/// its work counters and the step-size controller's memory.
struct Run<'a, O: Observer> {
    m: &'a Model,
    opts: &'a SolverOptions,
    wing: &'a Wing,
    obs: &'a mut O,
    st: SimState,
    stats: Stats,
    rtol: f64,
    atol: [f64; 4],
    /// The smallest step that still advances t by more than rounding.
    h_min: f64,
    /// ln of the previous accepted error (PI control), kept as a log so a step costs one exp.
    ln_err_old: f64,
}

/// One step attempt: its size, whether it was clipped to end exactly at `t_stop` (the
/// stretch's end, or a force extremum while sliding), and that time.
#[derive(Debug, Clone, Copy)]
struct Attempt {
    h: f64,
    clipped: bool,
    t_stop: f64,
}

/// One stretch: a fixed half-stroke (the wing's lift is smooth in it) up to `t_b`.
struct Stretch<'a> {
    t_b: f64,
    down: bool,
    /// The half-stroke's kind: 0 downstroke, 1 upstroke (its index in `h_stretch`).
    kind: usize,
    /// Whether the stretch's first accepted step sets the half-stroke's remembered step.
    remember: bool,
    lift: LiftMemo<'a>,
    /// The right-hand side at the current state (DOPRI5's first stage, reused from the last
    /// accepted step's last).
    k1: State,
    rejected_last: bool,
    /// Time, size and error of the last rejected attempt.
    last_reject: Option<(f64, f64, f64)>,
}

impl<'a, O: Observer> Run<'a, O> {
    fn new(
        m: &'a Model,
        opts: &'a SolverOptions,
        wing: &'a Wing,
        st: SimState,
        obs: &'a mut O,
    ) -> Self {
        let period = m.period();
        let rtol = opts.rtol;
        let mut st = st;
        if st.h.is_nan() || st.h <= 0.0 {
            st.h = 1e-2 * period;
        }
        Run {
            m,
            opts,
            wing,
            obs,
            h_min: 16.0 * f64::EPSILON * st.t.abs().max(period),
            st,
            stats: Stats::default(),
            rtol,
            atol: [
                rtol * 1e-3,
                rtol * m.params.c_min,
                rtol * m.h_max,
                rtol * m.ydot_scale(),
            ],
            ln_err_old: (1e-4f64).ln(),
        }
    }

    /// Integrates one stretch, from the state's time to the next stroke reversal or `t_end`;
    /// returns whether the next stretch starts at a reversal.
    fn stretch(&mut self, t_end: f64, at_reversal: bool) -> Result<bool, SimError> {
        let (m, wing) = (self.m, self.wing);
        let t_rev = next_phase_point(m, wing, self.st.t, 0.0);
        let t_b = t_rev.min(t_end);
        if t_b.is_nan() || t_b <= self.st.t {
            return Err(SimError::Input(format!(
                "t = {} s with stroke phase {} rad is beyond the resolution of the stroke \
                 phase (2 pi f t + phi loses its fraction)",
                self.st.t, wing.phi
            )));
        }
        let down = stroke_is_down(m, wing, self.st.t, t_b);
        let kind = if down { 0 } else { 1 };
        // A new half-stroke starts from the step its last one of the same kind began with; its
        // first accepted step updates that memory.
        if at_reversal && self.st.h_stretch[kind] > 0.0 {
            self.st.h = self.st.h_stretch[kind];
        }
        self.st.mode = contact::recheck_sliding(m, wing, self.st.mode, self.st.t, down);
        let mut lift = LiftMemo::new(m, wing, down);
        let k1 = rhs_given_lift(
            m,
            wing,
            self.st.mode,
            self.st.fast,
            lift.at(self.st.t),
            &self.st.u,
        );
        self.stats.rhs_evals += 1;
        let mut s = Stretch {
            t_b,
            down,
            kind,
            remember: at_reversal,
            lift,
            k1,
            rejected_last: false,
            last_reject: None,
        };
        while self.st.t < t_b {
            self.attempt(&mut s)?;
        }
        Ok(t_rev <= t_end)
    }

    /// One step attempt within the budget: rejected (a smaller step next), or accepted up to
    /// the step's end or to the first event inside it.
    fn attempt(&mut self, s: &mut Stretch<'a>) -> Result<(), SimError> {
        let (m, wing) = (self.m, self.wing);
        let st = &self.st;
        let tried = self.stats.steps + self.stats.rejected;
        if tried >= self.opts.max_steps_per_beat {
            return Err(SimError::Budget {
                t: st.t,
                what: "too many steps in one wingbeat",
            });
        }
        if tried % POLL_STEPS == POLL_STEPS - 1 && self.obs.interrupted() {
            return Err(SimError::Interrupted);
        }
        let mut t_stop = s.t_b;
        if matches!(st.mode, Mode::Sliding(_)) {
            // The sliding exit conditions depend on L_y(t) alone; between force extrema it is
            // monotone, so no exit can hide inside a step.
            t_stop = t_stop.min(next_phase_point(m, wing, st.t, 0.5 * std::f64::consts::PI));
        }
        let remaining = t_stop - st.t;
        let clipped = st.h * 1.01 >= remaining;
        let hh = if clipped { remaining } else { st.h };
        if hh < self.h_min && !clipped {
            return Err(SimError::StepUnderflow { t: st.t, h: hh });
        }
        let (mode, fast) = (st.mode, st.fast);
        let lift = &mut s.lift;
        let mut f = |t: f64, u: &State| rhs_given_lift(m, wing, mode, fast, lift.at(t), u);
        let step = dopri5::step(&mut f, st.t, &st.u, &s.k1, hh);
        self.stats.rhs_evals += 6;
        let err = error_norm(&step, &self.atol, self.rtol);
        if err.is_nan() || err > 1.0 {
            // Rejected (a non-finite error counts as a huge one).
            return self.reject(s, hh, err);
        }
        self.stats.steps += 1;
        let at = Attempt {
            h: hh,
            clipped,
            t_stop,
        };
        match find_event(m, wing, mode, fast, s.down, &step) {
            Some((theta, ev)) => self.take_event(s, &step, theta, ev, at)?,
            None => self.accept(s, &step, err, at),
        }
        if !self.st.u.iter().all(|v| v.is_finite()) {
            return Err(SimError::NonFinite { t: self.st.t });
        }
        Ok(())
    }

    /// A rejected attempt of size `hh` with error `err`: the next one is smaller.
    fn reject(&mut self, s: &mut Stretch<'a>, hh: f64, err: f64) -> Result<(), SimError> {
        self.stats.rejected += 1;
        let st = &mut self.st;
        // The controller assumes error ∝ h⁵. Near the √ onset of the wave drag (|ẋ| → c_min)
        // the solution is not smooth and the error falls more slowly; after a second rejection
        // at the same point, estimate the observed order from the two attempts and shrink by
        // it, instead of creeping down by 0.6× per try.
        let order = match s.last_reject {
            Some((t_r, h_r, e_r)) if t_r == st.t && err.is_finite() && hh < h_r => {
                ((e_r / err).ln() / (h_r / hh).ln()).clamp(1.0, 5.0)
            }
            _ => 5.0,
        };
        let fac = if err.is_finite() {
            (0.9 * err.powf(-1.0 / order)).max(0.2)
        } else {
            0.2
        };
        s.last_reject = Some((st.t, hh, err));
        st.h = hh * fac;
        s.rejected_last = true;
        if st.h < self.h_min {
            return Err(SimError::StepUnderflow { t: st.t, h: st.h });
        }
        Ok(())
    }

    /// An accepted step with no event in it: the state moves to its end, and the PI controller
    /// proposes the next step.
    fn accept(&mut self, s: &mut Stretch<'a>, step: &Step, err: f64, at: Attempt) {
        let Attempt {
            h: hh,
            clipped,
            t_stop,
        } = at;
        let st = &mut self.st;
        if self.obs.wants_steps() {
            self.obs.on_step(step, step.t0 + hh, st.mode);
        }
        st.t = if clipped { t_stop } else { st.t + hh };
        st.u = step.u1;
        s.k1 = step.k7;
        // PI step-size control (Hairer & Wanner, DOPRI5: β = 0.04).
        let e = err.max(1e-10);
        let ln_e = e.ln();
        let mut fac = (0.9 * (-0.17 * ln_e + 0.04 * self.ln_err_old).exp()).clamp(0.2, 10.0);
        if s.rejected_last {
            fac = fac.min(1.0);
        }
        self.ln_err_old = ln_e.max((1e-4f64).ln());
        let proposal = hh * fac;
        if s.remember && !clipped {
            let old = st.h_stretch[s.kind];
            st.h_stretch[s.kind] = if old > 0.0 {
                proposal.min(STRETCH_GROWTH * old)
            } else {
                proposal
            };
        }
        s.remember = false;
        st.h = if clipped && fac >= 1.0 {
            proposal.max(st.h)
        } else {
            proposal
        };
        s.rejected_last = false;
    }

    /// An accepted step with the event `ev` at fraction `theta` of it: the state moves onto the
    /// switch and the event's transition is applied there.
    fn take_event(
        &mut self,
        s: &mut Stretch<'a>,
        step: &Step,
        theta: f64,
        ev: Event,
        at: Attempt,
    ) -> Result<(), SimError> {
        let (m, wing) = (self.m, self.wing);
        let Attempt {
            h: hh,
            clipped,
            t_stop,
        } = at;
        s.remember = false;
        let onset = ev == Event::XToFast;
        let (t1, u1) = if onset && theta < 1.0 {
            // The slow side is smooth up to the onset, so the 4th-order continuous extension is
            // as good a state there as a step redone to it.
            let t1 = self.st.t + theta * hh;
            if self.obs.wants_steps() {
                self.obs.on_step(step, t1, self.st.mode);
            }
            (t1, step.dense(theta))
        } else {
            let (part, h_ev) = self.step_onto_switch(s, step, theta, ev, hh);
            if self.obs.wants_steps() {
                self.obs.on_step(&part, part.t0 + part.h, self.st.mode);
            }
            let t1 = if h_ev / hh >= 1.0 && clipped {
                t_stop
            } else {
                self.st.t + h_ev
            };
            (t1, part.u1)
        };
        let st = &mut self.st;
        st.t = t1;
        st.u = u1;
        apply_event(m, wing, self.opts, ev, st, s.down, self.obs);
        self.stats.events += 1;
        if self.stats.events > self.opts.max_events_per_beat {
            return Err(SimError::Budget {
                t: st.t,
                what: "too many events in one wingbeat (Zeno chatter)",
            });
        }
        s.k1 = rhs_given_lift(m, wing, st.mode, st.fast, s.lift.at(st.t), &st.u);
        self.stats.rhs_evals += 1;
        if onset && st.fast {
            if let Some(h) = onset_step(m, self.rtol, self.atol[XDOT], st.u[XDOT], s.k1[XDOT]) {
                st.h = st.h.min(h);
            }
        }
        Ok(())
    }

    /// The step from the state up to the event at fraction `theta` of `step` (size `hh`), and
    /// its size. The root was found on the 4th-order interpolant; on a height switch it is
    /// polished on the integrated solution (Newton on y, redoing the step), so the snap onto the
    /// switch moves the state by far less than the tolerance.
    fn step_onto_switch(
        &mut self,
        s: &mut Stretch<'a>,
        step: &Step,
        theta: f64,
        ev: Event,
        hh: f64,
    ) -> (Step, f64) {
        let (m, wing, st) = (self.m, self.wing, &self.st);
        let (mode, fast) = (st.mode, st.fast);
        let lift = &mut s.lift;
        let mut f = |t: f64, u: &State| rhs_given_lift(m, wing, mode, fast, lift.at(t), u);
        let mut h_ev = theta * hh;
        let mut part = if theta >= 1.0 {
            *step
        } else {
            self.stats.rhs_evals += 6;
            dopri5::step(&mut f, st.t, &st.u, &s.k1, h_ev)
        };
        if let Some((comp, level)) = switched_height(m, mode, ev) {
            for _ in 0..3 {
                let g = part.u1[comp] - level;
                let rate = part.k7[comp];
                if g.abs() <= 1e-2 * self.atol[comp] || rate == 0.0 {
                    break;
                }
                let h_new = h_ev - g / rate;
                if !(h_new > 0.0 && h_new <= hh) {
                    break;
                }
                h_ev = h_new;
                self.stats.rhs_evals += 6;
                part = dopri5::step(&mut f, st.t, &st.u, &s.k1, h_ev);
            }
        }
        (part, h_ev)
    }
}

/// How much a half-stroke's remembered first step may grow from one stretch to the next: the
/// controller's factor after a well-inside step (up to 10×) would overshoot the next
/// half-stroke's start and cost a rejection.
const STRETCH_GROWTH: f64 = 1.2;

/// The height switch an event crosses (`None` for the others). Only these are polished: a claw
/// bouncing on y = −H crosses it hundreds of times a wingbeat, and each snap's error would add
/// up; the |ẋ| = c_min switch is crossed about twice a wingbeat, where the √ onset makes the
/// interpolant poor and polishing costs ~12 % of the run time for no visible gain.
fn switched_height(m: &Model, mode: Mode, ev: Event) -> Option<(usize, f64)> {
    match ev {
        Event::YLow => events::y_bounds(m, mode).map(|(lo, _)| (Y, lo)),
        Event::YHigh => events::y_bounds(m, mode).map(|(_, hi)| (Y, hi)),
        _ => None,
    }
}

/// Applies the transition of event `ev` at the state's time, snapping the state exactly onto
/// the switch so the new mode starts inside its own region.
fn apply_event<O: Observer>(
    m: &Model,
    wing: &Wing,
    opts: &SolverOptions,
    ev: Event,
    st: &mut SimState,
    down: bool,
    obs: &mut O,
) {
    let c = m.params.c_min;
    let t = st.t;
    let cap = opts.capture_speed;
    let before = st.mode;
    st.mode = match (ev, st.mode) {
        (Event::XToFast, mode) => {
            st.fast = true;
            st.u[XDOT] = c.copysign(st.u[XDOT]);
            mode
        }
        (Event::XToSlow, mode) => {
            st.fast = false;
            st.u[XDOT] = c.copysign(st.u[XDOT]);
            mode
        }
        (Event::SlideUp, Mode::Sliding(level)) => {
            obs.on_transition(t, Transition::SlideEnd);
            Mode::Free(level.sides().1)
        }
        (Event::SlideDown, Mode::Sliding(level)) => {
            obs.on_transition(t, Transition::SlideEnd);
            Mode::Free(level.sides().0)
        }
        (Event::YLow, Mode::Airborne) => {
            st.u[Y] = 0.0;
            obs.on_transition(t, Transition::Reattach);
            st.fast = st.u[XDOT].abs() > c;
            contact::cross(m, wing, Level::Zero, t, down, &mut st.u, false, cap)
        }
        (Event::YLow, Mode::Free(Branch::Lower)) => {
            st.u[Y] = -m.h_max;
            contact::cross(m, wing, Level::MinusH, t, down, &mut st.u, false, cap)
        }
        (Event::YLow, Mode::Free(Branch::Upper)) => {
            st.u[Y] = 0.0;
            contact::cross(m, wing, Level::Zero, t, down, &mut st.u, false, cap)
        }
        (Event::YLow, Mode::Free(Branch::Above)) => {
            st.u[Y] = m.h_max;
            Mode::Free(Branch::Upper)
        }
        (Event::YHigh, Mode::Free(Branch::Below)) => {
            st.u[Y] = -m.h_max;
            contact::cross(m, wing, Level::MinusH, t, down, &mut st.u, true, cap)
        }
        (Event::YHigh, Mode::Free(Branch::Lower)) => {
            st.u[Y] = 0.0;
            contact::cross(m, wing, Level::Zero, t, down, &mut st.u, true, cap)
        }
        (Event::YHigh, Mode::Free(Branch::Upper)) => {
            st.u[Y] = m.h_max;
            if m.params.wetted {
                Mode::Free(Branch::Above)
            } else {
                obs.on_transition(t, Transition::Break);
                Mode::Airborne
            }
        }
        (_, mode) => mode,
    };
    if let Mode::Sliding(_) = st.mode {
        st.u[YDOT] = 0.0;
        if !matches!(before, Mode::Sliding(_)) {
            obs.on_transition(t, Transition::SlideStart);
        }
    } else if st.mode != before {
        obs.on_transition(t, Transition::Switch);
    }
}
