//! Open-loop simulation: a schedule of (q, p) per wingbeat, the state at each wingbeat start,
//! every meniscus break and re-attachment, and optionally a finely sampled trajectory.

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, SimError};
use crate::integrate::dopri5::Step;
use crate::integrate::{advance, Observer, SimState, SolverOptions, Stats};
use crate::model::contact::{Mode, Transition};
use crate::model::forces::Model;
use crate::model::params::{default_from_toml, Params};
use crate::model::state::{Wing, WORK, X, XDOT, Y, YDOT};
use crate::pool::{Cancel, Pool};

/// Initial condition and forcing phase of an open-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSetup {
    pub params: Params,
    pub solver: SolverOptions,
    /// Stroke phase at t = 0 (rad).
    pub phi: f64,
    /// Initial claw height; `None` = at rest ([`Model::rest_height`]).
    pub y0: Option<f64>,
    pub ydot0: f64,
    pub xdot0: f64,
    pub x0: f64,
    /// Samples per wingbeat of the dense trajectory (0 = none).
    pub dense_per_beat: u32,
}

/// The open-loop defaults of `envs/simulate.toml` (the physical ones are `envs/beetle.toml`'s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimDefaults {
    /// Stroke phase at t = 0 (rad).
    pub phi: f64,
    /// Relative tolerance of the integrator.
    pub rtol: f64,
    /// Dense samples per wingbeat when a dense trajectory is asked for.
    pub dense_per_beat: u32,
}

default_from_toml!(
    SimDefaults,
    include_str!("../envs/simulate.toml"),
    "envs/simulate.toml holds every open-loop default"
);

/// Keys of [`SimSetup::from_overrides`] that are not physical parameters.
const SETUP_KEYS: [&str; 2] = ["phi", "rtol"];

impl SimSetup {
    /// `params` with the open-loop defaults: phase, tolerance, a start at rest.
    pub fn new(params: Params) -> Self {
        let d = SimDefaults::default();
        SimSetup {
            params,
            solver: SolverOptions::with_rtol(d.rtol),
            phi: d.phi,
            y0: None,
            ydot0: 0.0,
            xdot0: 0.0,
            x0: 0.0,
            dense_per_beat: 0,
        }
    }

    /// The defaults with `params` (keys of `envs/beetle.toml`) and `args` (the same keys, or
    /// `phi` / `rtol`) applied; a key given in both is an error, as is any unknown key.
    pub fn from_overrides(params: &toml::Table, args: &toml::Table) -> Result<Self, ConfigError> {
        let mut physics = params.clone();
        let mut setup_keys = toml::Table::new();
        for (k, v) in args {
            if physics.contains_key(k) {
                return Err(ConfigError::invalid(
                    k,
                    "(given twice)",
                    "is both in params and a keyword argument; give it once",
                ));
            }
            if SETUP_KEYS.contains(&k.as_str()) {
                setup_keys.insert(k.clone(), v.clone());
            } else {
                physics.insert(k.clone(), v.clone());
            }
        }
        let mut setup = SimSetup::new(Params::with_overrides(&physics)?);
        if let Some(v) = setup_keys.get("phi") {
            setup.phi = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or_else(|| ConfigError::invalid("phi", v, "must be a number"))?;
        }
        if let Some(v) = setup_keys.get("rtol") {
            let rtol = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or_else(|| ConfigError::invalid("rtol", v, "must be a number"))?;
            setup.solver = SolverOptions::with_rtol(rtol);
        }
        setup.solver.validate()?;
        Ok(setup)
    }
}

/// The state sampled at times `t`: at every wingbeat start ([`SimResult`]) or finely
/// ([`Dense`], for plotting).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    pub xdot: Vec<f64>,
    pub y: Vec<f64>,
    pub ydot: Vec<f64>,
    pub attached: Vec<bool>,
}

impl Samples {
    /// Room for `n` samples, or [`SimError::TooLarge`].
    fn with_capacity(n: usize) -> Result<Self, SimError> {
        Ok(Samples {
            t: with_capacity(n)?,
            x: with_capacity(n)?,
            xdot: with_capacity(n)?,
            y: with_capacity(n)?,
            ydot: with_capacity(n)?,
            attached: with_capacity(n)?,
        })
    }

    fn push(&mut self, t: f64, u: &[f64], ydot: f64, attached: bool) {
        self.t.push(t);
        self.x.push(u[X]);
        self.xdot.push(u[XDOT]);
        self.y.push(u[Y]);
        self.ydot.push(ydot);
        self.attached.push(attached);
    }
}

/// A finely sampled trajectory (for plotting).
pub type Dense = Samples;

/// The result of [`simulate`]: per-wingbeat states (length n + 1) and event times.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimResult {
    /// The state at each wingbeat start.
    pub beats: Samples,
    /// Mechanical work done by the wing force on the body up to each wingbeat start (J).
    pub wing_work: Vec<f64>,
    pub takeoff_times: Vec<f64>,
    pub reattach_times: Vec<f64>,
    pub dense: Option<Dense>,
    pub stats: Stats,
}

struct Recorder<'a> {
    takeoff: &'a mut Vec<f64>,
    reattach: &'a mut Vec<f64>,
    dense: Option<&'a mut Dense>,
    /// Sample j lies at t = j·dt (computed from j, so the count never depends on rounding).
    dt: f64,
    next: u64,
}

impl Observer for Recorder<'_> {
    fn on_transition(&mut self, t: f64, what: Transition) {
        match what {
            Transition::Break => self.takeoff.push(t),
            Transition::Reattach => self.reattach.push(t),
            _ => {}
        }
    }
    fn wants_steps(&self) -> bool {
        self.dense.is_some()
    }
    fn on_step(&mut self, step: &Step, t1: f64, mode: Mode) {
        let Some(d) = self.dense.as_deref_mut() else {
            return;
        };
        loop {
            let ts = self.next as f64 * self.dt;
            // Within half a sample of the step end counts as inside (the last sample is t_end).
            if ts > t1 + 0.5 * self.dt * 1e-9 {
                break;
            }
            let th = ((ts - step.t0) / step.h).clamp(0.0, 1.0);
            let u = step.dense(th);
            let ydot = if matches!(mode, Mode::Sliding(_)) {
                0.0
            } else {
                u[YDOT]
            };
            d.push(ts, &u, ydot, mode.attached());
            self.next += 1;
        }
    }
}

/// The largest |φ| accepted (rad): any phase is one in [0, 2π); far larger values lose the
/// precision of 2πft + φ and make the stroke reversals unresolvable.
pub const MAX_PHI: f64 = 1e4;
/// The most output one call may produce (bytes); more is refused up front.
pub const MAX_OUTPUT_BYTES: f64 = 4.0 * (1u64 << 30) as f64;
/// The most wingbeats one call may integrate (all rows and twins together).
pub const MAX_WINGBEATS: f64 = 2e9;

/// Output bytes of one run of `n` wingbeats: 7 per-wingbeat arrays of n + 1 values, and
/// `dense_per_beat` dense samples of 6 arrays per wingbeat.
pub fn output_bytes(n: usize, dense_per_beat: u32) -> f64 {
    (n as f64 + 1.0) * 7.0 * 8.0 + n as f64 * dense_per_beat as f64 * (5.0 * 8.0 + 1.0)
}

/// Refuses a call whose output or work exceeds the limits, with the estimate in the message.
pub fn check_size(runs: usize, n: usize, dense_per_beat: u32) -> Result<(), SimError> {
    let bytes = runs as f64 * output_bytes(n, dense_per_beat);
    if bytes > MAX_OUTPUT_BYTES {
        return Err(SimError::TooLarge(format!(
            "{runs} run(s) of {n} wingbeats{} would return about {:.1} GB (the limit is {:.0} GB); \
             simulate in pieces (the final state of one piece is the start of the next)",
            if dense_per_beat > 0 { format!(" at {dense_per_beat} dense samples per wingbeat") } else { String::new() },
            bytes / 1e9,
            MAX_OUTPUT_BYTES / 1e9
        )));
    }
    check_work(runs, n)
}

/// Refuses a call that would integrate more than [`MAX_WINGBEATS`] wingbeats in all.
pub fn check_work(runs: usize, n: usize) -> Result<(), SimError> {
    let beats = runs as f64 * n as f64;
    if beats > MAX_WINGBEATS {
        return Err(SimError::TooLarge(format!(
            "{beats:e} wingbeats in one call (the limit is {MAX_WINGBEATS:e})"
        )));
    }
    Ok(())
}

impl SimSetup {
    /// Checks the parameters, the solver, the phase and the start.
    pub fn validate(&self) -> Result<(), SimError> {
        self.params.validate()?;
        self.solver.validate()?;
        if !(self.phi.is_finite() && self.phi.abs() <= MAX_PHI) {
            return Err(SimError::Input(format!(
                "`phi` must be a finite phase with |phi| <= {MAX_PHI:e} rad, got {:?}",
                self.phi
            )));
        }
        Ok(())
    }
}

/// A vector with room for `n` values, or [`SimError::TooLarge`] instead of an abort.
fn with_capacity<V>(n: usize) -> Result<Vec<V>, SimError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| SimError::TooLarge(format!("cannot allocate {n} output values")))?;
    Ok(v)
}

/// Integrates `n` wingbeats with lift amplitude `q[k]·m g` and thrust ratio `p[k]` over
/// wingbeat k, `t ∈ [k/f, (k+1)/f)`. `q` and `p` have length 1 (held) or `n`.
pub fn simulate(setup: &SimSetup, q: &[f64], p: &[f64], n: usize) -> Result<SimResult, SimError> {
    simulate_until(setup, q, p, n, &Cancel::new())
}

/// [`simulate`], stopping with [`SimError::Interrupted`] at the next wingbeat once `cancel` is set.
pub fn simulate_until(
    setup: &SimSetup,
    q: &[f64],
    p: &[f64],
    n: usize,
    cancel: &Cancel,
) -> Result<SimResult, SimError> {
    setup.validate()?;
    check_size(1, n, setup.dense_per_beat)?;
    for (name, v) in [("q", q), ("p", p)] {
        if v.len() != 1 && v.len() != n {
            return Err(SimError::Input(format!(
                "`{name}` must be a scalar or have length n_wingbeats = {n}, got length {}",
                v.len()
            )));
        }
        if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
            return Err(SimError::Input(format!(
                "`{name}` must be finite, got {bad}"
            )));
        }
    }
    let m = Model::new(setup.params.clone());
    // An empty schedule (n = 0) has no wingbeat: classify the start with no lift.
    let at = |v: &[f64], k: usize| match v.len() {
        0 => 0.0,
        1 => v[0],
        _ => v[k],
    };
    let wing_k = |k: usize| Wing {
        lift: at(q, k) * m.weight,
        p: at(p, k),
        r: m.params.r,
        phi: setup.phi,
    };
    let y0 = setup.y0.unwrap_or_else(|| m.rest_height());
    let first = wing_k(0);
    let xy = [setup.x0, setup.xdot0, y0, setup.ydot0];
    let mut st = SimState::new(&m, &first, 0.0, xy, true)?;

    let mut res = SimResult {
        beats: Samples::with_capacity(n + 1)?,
        wing_work: with_capacity(n + 1)?,
        ..Default::default()
    };
    let mut dense = if setup.dense_per_beat > 0 {
        Some(Dense::with_capacity(n * setup.dense_per_beat as usize + 1)?)
    } else {
        None
    };
    let dt = m.period() / setup.dense_per_beat.max(1) as f64;
    let push = |res: &mut SimResult, st: &SimState| {
        res.beats.push(st.t, &st.u, st.u[YDOT], st.attached());
        res.wing_work.push(st.u[WORK]);
    };
    push(&mut res, &st);
    let mut takeoff = Vec::new();
    let mut reattach = Vec::new();
    {
        let mut rec = Recorder {
            takeoff: &mut takeoff,
            reattach: &mut reattach,
            dense: dense.as_mut(),
            dt,
            next: 0,
        };
        for k in 0..n {
            if cancel.is_cancelled() {
                return Err(SimError::Interrupted);
            }
            let wing = wing_k(k);
            let t_end = (k + 1) as f64 / m.params.frequency;
            let s = advance(&m, &setup.solver, &wing, &mut st, t_end, &mut rec)?;
            res.stats += s;
            push(&mut res, &st);
        }
    }
    res.takeoff_times = takeoff;
    res.reattach_times = reattach;
    res.dense = dense;
    Ok(res)
}

/// One row of [`simulate_batch`]: its schedule and start.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub q: Vec<f64>,
    pub p: Vec<f64>,
    pub y0: Option<f64>,
    pub ydot0: f64,
    pub xdot0: f64,
    /// Per-row overrides of the wingbeat frequency, the force ratio r and the stroke phase
    /// (the parameters the take-off maps sweep); `None` keeps the base setup's.
    pub frequency: Option<f64>,
    pub r: Option<f64>,
    pub phi: Option<f64>,
}

/// Many open-loop runs of `base`'s parameters at once, in parallel over `threads` workers
/// (`None`: all cores); result i belongs to `rows[i]` whatever the thread count.
pub fn simulate_batch(
    base: &SimSetup,
    rows: &[Row],
    n: usize,
    threads: Option<usize>,
    cancel: &Cancel,
) -> Result<Vec<Result<SimResult, SimError>>, SimError> {
    base.validate()?;
    check_size(rows.len(), n, base.dense_per_beat)?;
    let mut pool = Pool::new(threads).map_err(SimError::Input)?;
    pool.map(rows, &|row| {
        let mut setup = base.clone();
        setup.y0 = row.y0;
        setup.ydot0 = row.ydot0;
        setup.xdot0 = row.xdot0;
        if let Some(f) = row.frequency {
            setup.params.frequency = f;
        }
        if let Some(r) = row.r {
            setup.params.r = r;
        }
        if let Some(phi) = row.phi {
            setup.phi = phi;
        }
        simulate_until(&setup, &row.q, &row.p, n, cancel)
    })
    .map_err(SimError::Input)
}
