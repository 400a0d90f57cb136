//! The reinforcement-learning environment: one step = one wingbeat (docs/model.md#env).
//!
//! The stroke phase is 0 (start of a downstroke) at every step boundary, so a new amplitude
//! never makes the wing force jump: it is 0 there whatever the action.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::env::config::TaskConfig;
use crate::env::config::MAX_P;
use crate::env::info::{Failure, StepInfo, NO_EVENT_YET};
use crate::env::obs::{observation, OBS_DIM, OBS_LIMIT};
use crate::env::reach::{normal_max, Reach};
pub use crate::env::reach::{START_SPEED_LIMIT, START_X_LIMIT_M, START_Y_LIMIT_H};
use crate::env::snapshot::{EnvSnapshot, Phase};
use crate::env::task::{BeatSummary, Scales};
use crate::env::variation::{normal, Domain};
use crate::error::{ConfigError, SimError};
use crate::integrate::{advance, Observer, SimState, Stats};
use crate::model::contact::{self, Mode, Transition};
use crate::model::forces::Model;
use crate::model::state::{Wing, WORK, X, XDOT, Y, YDOT};
use crate::pool::{Never, Stop};

/// An explicit start state for `reset` (SI units); unset fields are drawn as usual.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StartState {
    pub y: Option<f64>,
    pub ydot: Option<f64>,
    pub xdot: Option<f64>,
    pub x: Option<f64>,
}

/// The outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    pub obs: [f32; OBS_DIM],
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub info: StepInfo,
}

/// Counts breaks and re-attachments during one wingbeat (no allocation), and passes the
/// integrator's polls on to the caller's [`Stop`].
struct BeatEvents<'a> {
    breaks: u32,
    reattaches: u32,
    last_break: Option<f64>,
    last_reattach: Option<f64>,
    stop: &'a dyn Stop,
}

impl<'a> BeatEvents<'a> {
    fn new(stop: &'a dyn Stop) -> Self {
        BeatEvents {
            breaks: 0,
            reattaches: 0,
            last_break: None,
            last_reattach: None,
            stop,
        }
    }
}

impl Observer for BeatEvents<'_> {
    fn interrupted(&mut self) -> bool {
        self.stop.stop()
    }

    fn on_transition(&mut self, t: f64, what: Transition) {
        match what {
            Transition::Break => {
                self.breaks += 1;
                self.last_break = Some(t);
            }
            Transition::Reattach => {
                self.reattaches += 1;
                self.last_reattach = Some(t);
            }
            _ => {}
        }
    }
}

/// One wingbeat as integrated (or discarded by the failure policy).
struct Beat {
    /// The command the wing applied.
    q: f64,
    p: f64,
    /// The state the wingbeat started from.
    before: SimState,
    /// Meniscus breaks and re-attachments during it (none when discarded).
    breaks: u32,
    reattaches: u32,
    failure: Failure,
    stats: Stats,
}

/// The task's verdict on one wingbeat, and what it was judged on.
struct Judged {
    reward: f64,
    terminated: bool,
    truncated: bool,
    success: bool,
    effort: f64,
    airborne_time: f64,
}

/// One skimmer environment.
#[derive(Debug, Clone)]
pub struct Env {
    cfg: TaskConfig,
    model: Model,
    sim: SimState,
    rng: ChaCha8Rng,
    beat: u64,
    phase: Phase,
    last_break: Option<f64>,
    last_reattach: Option<f64>,
    /// The episode's domain factors (σ, r, mass; 1 unless `[domain]` varies them).
    factors: [f64; 3],
    /// The last commanded q (for `[actuation] q_rate_max`) and the last measured observation
    /// (for `[sensing] obs_delay`).
    prev_q: f64,
    prev_obs: [f32; OBS_DIM],
    /// [`fingerprint`] of the resolved config: a state carries it, so it restores only here.
    fingerprint: u64,
}

/// FNV-1a (64 bit) of a config's TOML text: the same in every process and on every machine.
pub fn fingerprint(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// How far from its region (in units of H) a stored height may lie and still count as in it.
const REGION_SLACK: f64 = 1e-6;

impl Env {
    pub fn new(cfg: TaskConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let model = Model::new(cfg.physics.clone());
        let mut env = Env {
            cfg,
            model,
            sim: SimState {
                t: 0.0,
                u: [0.0; 5],
                mode: Mode::Airborne,
                fast: false,
                h: 0.0,
                h_stretch: [0.0; 2],
            },
            rng: ChaCha8Rng::seed_from_u64(0),
            beat: 0,
            phase: Phase::NeedsReset,
            last_break: None,
            last_reattach: None,
            factors: [1.0; 3],
            prev_q: 0.0,
            prev_obs: [0.0; OBS_DIM],
            fingerprint: 0,
        };
        env.fingerprint = fingerprint(&env.cfg.to_toml_string());
        // Until the first reset the claw sits at rest, attached.
        let rest = [0.0, 0.0, env.model.rest_height(), 0.0];
        env.sim = SimState::new(&env.model, &env.idle_wing(), 0.0, rest, true)
            .map_err(|e| ConfigError::Parse(e.to_string()))?;
        Ok(env)
    }

    pub fn config(&self) -> &TaskConfig {
        &self.cfg
    }
    pub fn model(&self) -> &Model {
        &self.model
    }
    pub fn state(&self) -> &SimState {
        &self.sim
    }
    pub fn phase(&self) -> Phase {
        self.phase
    }
    /// The info that goes with the current state when no wingbeat led to it (after a reset).
    pub fn reset_info(&self) -> StepInfo {
        StepInfo::of_state(&self.sim)
    }

    /// The wing with no lift (used to classify a start state).
    fn idle_wing(&self) -> Wing {
        Wing {
            lift: 0.0,
            p: 0.0,
            r: self.model.params.r,
            phi: 0.0,
        }
    }

    /// Starts an episode. `seed` reseeds the env's random stream; `start` fixes parts of the
    /// start state (the rest are drawn from the task's ranges). On error nothing changes.
    pub fn reset(
        &mut self,
        seed: Option<u64>,
        start: &StartState,
    ) -> Result<[f32; OBS_DIM], SimError> {
        let mut rng = match seed {
            Some(s) => ChaCha8Rng::seed_from_u64(s),
            None => self.rng.clone(),
        };
        let r = self.cfg.task.start();
        let mut draw = |range: [f64; 2]| range[0] + (range[1] - range[0]) * rng.random::<f64>();
        let (uy, uydot, uxdot) = (draw(r.y), draw(r.ydot), draw(r.xdot));
        // The episode's physics: the config's, or drawn around it (after the start, so a level
        // without [domain] draws exactly what the plain task draws).
        let factors = self.cfg.domain.draw(&mut rng);
        let episode_model = (factors != self.factors)
            .then(|| Model::new(Domain::apply(&self.cfg.physics, factors)));
        let m = episode_model.as_ref().unwrap_or(&self.model);
        let y_drawn = m.rest_height() + m.h_max * uy;
        let ydot_drawn = m.ydot_scale() * uydot;
        let xdot_drawn = m.params.c_min * uxdot;
        let y = start.y.unwrap_or(y_drawn);
        let ydot = start.ydot.unwrap_or(ydot_drawn);
        let xdot = start.xdot.unwrap_or(xdot_drawn);
        let x = start.x.unwrap_or(0.0);
        if y > m.h_max && !m.params.wetted {
            return Err(SimError::Input(format!(
                "start y = {y} m is above the meniscus height H = {} m",
                m.h_max
            )));
        }
        for (name, v, limit, unit) in [
            ("y", y, START_Y_LIMIT_H * m.h_max, "100 H"),
            (
                "ydot",
                ydot,
                START_SPEED_LIMIT * m.ydot_scale(),
                "100 (2 pi f H)",
            ),
            (
                "xdot",
                xdot,
                START_SPEED_LIMIT * m.params.c_min,
                "100 c_min",
            ),
            ("x", x, START_X_LIMIT_M, "1000 m"),
        ] {
            if v.is_nan() || v.abs() > limit {
                return Err(SimError::Input(format!(
                    "start {name} = {v:?} is outside [-{limit:e}, {limit:e}] (|{name}| <= {unit})"
                )));
            }
        }
        let idle = Wing {
            lift: 0.0,
            p: 0.0,
            r: m.params.r,
            phi: 0.0,
        };
        let sim = SimState::new(m, &idle, 0.0, [x, xdot, y, ydot], true)?;
        if let Some(m) = episode_model {
            self.model = m;
        }
        self.factors = factors;
        self.sim = sim;
        self.rng = rng;
        self.beat = 0;
        self.phase = Phase::Running;
        self.last_break = None;
        self.last_reattach = None;
        self.prev_q = 0.0;
        let obs = self.measure();
        self.prev_obs = obs;
        Ok(obs)
    }

    /// The true state as an observation (no sensing noise, no delay).
    pub fn observe(&self) -> [f32; OBS_DIM] {
        observation(&self.model, &self.sim)
    }

    /// What the policy sees of the current state: [`Env::observe`] with `[sensing]` applied
    /// (noise drawn from the env's stream, velocities hidden); the delay is the caller's.
    fn measure(&mut self) -> [f32; OBS_DIM] {
        let mut obs = self.observe();
        let s = &self.cfg.sensing;
        if s.obs_noise > 0.0 {
            let rng = &mut self.rng;
            for v in obs.iter_mut().take(3) {
                *v =
                    (f64::from(*v) + s.obs_noise * normal(rng)).clamp(-OBS_LIMIT, OBS_LIMIT) as f32;
            }
        }
        if s.partial {
            obs[1] = 0.0;
            obs[2] = 0.0;
        }
        obs
    }

    /// (q, p) after `[actuation]`: the rate limit on the commanded q, then multiplicative
    /// noise on both, then the force cap again.
    fn actuate(&mut self, q: f64, p: f64) -> (f64, f64) {
        let a = &self.cfg.actuation;
        let mut q = q;
        if a.q_rate_max > 0.0 {
            q = q.clamp(self.prev_q - a.q_rate_max, self.prev_q + a.q_rate_max);
        }
        self.prev_q = q;
        let mut p = p;
        if a.q_noise > 0.0 || a.p_noise > 0.0 {
            q *= (1.0 + a.q_noise * normal(&mut self.rng)).max(0.0);
            p *= (1.0 + a.p_noise * normal(&mut self.rng)).max(0.0);
            p = p.min(MAX_P);
            q = self.cfg.action.cap_force(q, p);
        }
        (q, p)
    }

    /// Maps an action in [-1, 1]² (clipped) to (q, p), then caps q·√(1+p²) at `force_max`.
    pub fn action_to_qp(&self, action: [f64; 2]) -> Result<(f64, f64), SimError> {
        self.cfg.action.to_qp(action)
    }

    /// Wing effort of a whole wingbeat that starts a downstroke: ∫|F| dt / (m g / f).
    pub fn effort(&self, q: f64, p: f64) -> f64 {
        q * (1.0 + p * p).sqrt() * (1.0 + self.model.params.r) / std::f64::consts::PI
    }

    /// Advances one wingbeat. Bad actions and calls outside an episode are errors that leave the
    /// env unchanged.
    pub fn step(&mut self, action: [f64; 2]) -> Result<StepResult, SimError> {
        self.step_until(action, &Never)
    }

    /// [`Env::step`], stopping with [`SimError::Interrupted`] when `stop` says so at one of the
    /// integrator's polls; the env is then as it was before the call (its random stream and
    /// rate-limit memory included), so the step can be retried.
    pub fn step_until(
        &mut self,
        action: [f64; 2],
        stop: &dyn Stop,
    ) -> Result<StepResult, SimError> {
        // The draws of the actuation noise and the ripples come before the integration. The
        // stream's position is enough to rewind it (seed and stream do not change), and is far
        // less to keep on every step than a copy of the generator's buffer.
        let (pos, prev_q) = (self.rng.get_word_pos(), self.prev_q);
        let r = self.step_inner(action, stop);
        if r.is_err() {
            self.rng.set_word_pos(pos);
            self.prev_q = prev_q;
        }
        r
    }

    /// One wingbeat, phase by phase. The phases draw from the env's random stream in this order
    /// (actuation noise, the ripple, then the sensing noise of the report), which fixes every
    /// seeded trajectory: reordering them changes the trajectories.
    fn step_inner(&mut self, action: [f64; 2], stop: &dyn Stop) -> Result<StepResult, SimError> {
        self.check_running()?;
        let (q, p) = self.command(action)?;
        let kick = self.disturb();
        let beat = self.integrate(q, p, kick, stop)?;
        let judged = self.judge(&beat);
        Ok(self.report(&beat, &judged))
    }

    /// Steps are taken only inside an episode.
    fn check_running(&self) -> Result<(), SimError> {
        match self.phase {
            Phase::NeedsReset => Err(SimError::State("step() called before reset()".into())),
            Phase::Ended => Err(SimError::State(
                "step() called after the episode ended; call reset()".into(),
            )),
            Phase::Running => Ok(()),
        }
    }

    /// The (q, p) the wing applies: the action mapped and capped, then `[actuation]`.
    fn command(&mut self, action: [f64; 2]) -> Result<(f64, f64), SimError> {
        let (q, p) = self.action_to_qp(action)?;
        Ok(self.actuate(q, p))
    }

    /// A ripple's kick to ẏ this wingbeat (units of 2πfH), drawn where `[disturbance]` has
    /// ripples and the claw is on the water.
    fn disturb(&mut self) -> Option<f64> {
        let d = &self.cfg.disturbance;
        let rng = &mut self.rng;
        (d.kick_prob > 0.0 && self.sim.attached() && rng.random::<f64>() < d.kick_prob)
            .then(|| d.kick_ydot * normal(rng))
    }

    /// Integrates one wingbeat under (q, p) and the kick, and applies the failure policy: any
    /// integrator failure discards the wingbeat (the state stays the last good one, no event
    /// counts) and is reported, so the env stays usable and no NaN leaves it. Other errors (an
    /// interrupt, a state the kick makes impossible) are the step's error, the env unchanged.
    fn integrate(
        &mut self,
        q: f64,
        p: f64,
        kick: Option<f64>,
        stop: &dyn Stop,
    ) -> Result<Beat, SimError> {
        let m = &self.model;
        let wing = Wing {
            lift: q * m.weight,
            p,
            r: m.params.r,
            phi: 0.0,
        };
        let t_end = (self.beat + 1) as f64 * m.period();
        let before = self.sim;
        let mut ev = BeatEvents::new(stop);
        let mut sim = self.sim;
        if let Some(k) = kick {
            // A ripple changes ẏ at the wingbeat's start; the mode is classified anew (a claw
            // resting on a switch is knocked off it).
            let u = sim.u;
            let kicked = [u[X], u[XDOT], u[Y], u[YDOT] + k * m.ydot_scale()];
            sim = SimState::new(m, &wing, sim.t, kicked, true)?.with_control_of(&sim);
        }
        sim.u[WORK] = 0.0;
        let result = advance(m, &self.cfg.solver, &wing, &mut sim, t_end, &mut ev);
        let (failure, stats) = match result {
            Ok(stats) => (Failure::None, stats),
            Err(e) => (Failure::of(&e).ok_or(e)?, Stats::default()),
        };
        self.beat += 1;
        if failure != Failure::None {
            sim = before;
            sim.u[WORK] = 0.0;
            ev = BeatEvents::new(stop);
        }
        self.sim = sim;
        if let Some(t) = ev.last_break {
            self.last_break = Some(t);
        }
        if let Some(t) = ev.last_reattach {
            self.last_reattach = Some(t);
        }
        Ok(Beat {
            q,
            p,
            before,
            breaks: ev.breaks,
            reattaches: ev.reattaches,
            failure,
            stats,
        })
    }

    /// The task's verdict on the wingbeat: reward, ending, success. Ends the episode where the
    /// wingbeat terminates or truncates it.
    fn judge(&mut self, beat: &Beat) -> Judged {
        let (m, s) = (&self.model, &self.sim);
        let period = m.period();
        let airborne_time = match (s.attached(), self.last_break) {
            (false, Some(tb)) => s.t - tb,
            _ => 0.0,
        };
        let effort = self.effort(beat.q, beat.p);
        let summary = BeatSummary {
            x: s.u[X],
            xdot: s.u[XDOT],
            y: s.u[Y],
            ydot: s.u[YDOT],
            attached: s.attached(),
            scales: Scales {
                h: m.h_max,
                ydot: m.ydot_scale(),
                c_min: m.params.c_min,
                period,
            },
            effort,
            dx: s.u[X] - beat.before.u[X],
            broke: beat.breaks > 0,
            airborne_time,
        };
        let task = &self.cfg.task;
        let outcome = task.outcome(&summary);
        let failed = beat.failure != Failure::None;
        let truncated = !outcome.terminated && (failed || self.beat >= task.horizon());
        let success = if task.survival_is_success() {
            truncated && !failed && !outcome.terminated
        } else {
            outcome.success
        };
        if outcome.terminated || truncated {
            self.phase = Phase::Ended;
        }
        Judged {
            reward: outcome.reward,
            terminated: outcome.terminated,
            truncated,
            success,
            effort,
            airborne_time,
        }
    }

    /// The step's result: the info of the new state and the wingbeat, and what the policy sees
    /// (measured, and on a delayed level the previous measurement).
    fn report(&mut self, beat: &Beat, judged: &Judged) -> StepResult {
        let (m, s) = (&self.model, &self.sim);
        let info = StepInfo {
            q: beat.q,
            p: beat.p,
            wing_work: s.u[WORK],
            wing_energy: judged.effort * m.weight * m.period() * m.params.wingtip_speed,
            effort: judged.effort,
            breaks: beat.breaks,
            reattaches: beat.reattaches,
            last_break_time: self.last_break.unwrap_or(NO_EVENT_YET),
            last_reattach_time: self.last_reattach.unwrap_or(NO_EVENT_YET),
            airborne_time: judged.airborne_time,
            success: judged.success,
            budget_exceeded: beat.failure != Failure::None,
            failure: beat.failure,
            beat: self.beat,
            stats: beat.stats,
            ..StepInfo::of_state(s)
        };
        let measured = self.measure();
        let obs = if self.cfg.sensing.obs_delay > 0 {
            std::mem::replace(&mut self.prev_obs, measured)
        } else {
            measured
        };
        StepResult {
            obs,
            reward: judged.reward,
            terminated: judged.terminated,
            truncated: judged.truncated,
            info,
        }
    }

    /// Everything needed to replay the env exactly from here.
    pub fn snapshot(&self) -> EnvSnapshot {
        EnvSnapshot {
            fingerprint: self.fingerprint,
            factors: self.factors,
            prev_q: self.prev_q,
            prev_obs: self.prev_obs,
            sim: self.sim,
            rng: self.rng.clone(),
            beat: self.beat,
            phase: self.phase,
            last_break: self.last_break,
            last_reattach: self.last_reattach,
        }
    }

    /// Whether `s` is a state this env could have produced: the same config (fingerprint), a
    /// time on the wingbeat grid of its beat counter, a mode that matches the height, events in
    /// the past. An error names what is off.
    pub fn check_snapshot(&self, s: &EnvSnapshot) -> Result<(), SimError> {
        let bad = |why: String| Err(SimError::Input(format!("impossible env state: {why}")));
        if s.fingerprint != self.fingerprint {
            return bad(format!(
                "it comes from an env with another config (fingerprint {:016x}, this env's {:016x}: \
                 a different task, physics, solver or action setting)",
                s.fingerprint, self.fingerprint
            ));
        }
        let d = &self.cfg.domain;
        let spreads = [d.sigma_spread, d.r_spread, d.mass_spread];
        if s.factors
            .iter()
            .zip(spreads)
            .any(|(f, sp)| f.is_nan() || (f - 1.0).abs() > sp)
        {
            return bad(format!(
                "domain factors {:?} outside the config's spreads {spreads:?}",
                s.factors
            ));
        }
        if !(s.prev_q.is_finite() && s.prev_q >= 0.0 && s.prev_q <= self.cfg.action.q_max)
            || s.prev_obs
                .iter()
                .any(|v| v.is_nan() || v.abs() > OBS_LIMIT as f32)
        {
            return bad("the last command or observation is out of range".into());
        }
        let episode = Model::new(Domain::apply(&self.cfg.physics, s.factors));
        let m = &episode;
        let period = m.period();
        let (t, beat) = (s.sim.t, s.beat);
        let horizon = self.cfg.task.horizon();
        let on_grid = |b: u64| t == b as f64 * period;
        match s.phase {
            Phase::NeedsReset if beat != 0 || t != 0.0 => {
                return bad(format!("before any reset, but t = {t} s and beat = {beat}"))
            }
            Phase::Running if beat >= horizon || !on_grid(beat) => {
                return bad(format!(
                    "running at beat {beat} (horizon {horizon}) with t = {t} s (expected beat / f)"
                ))
            }
            Phase::Ended
                if beat == 0 || beat > horizon || !(on_grid(beat) || on_grid(beat - 1)) =>
            {
                return bad(format!(
                    "ended at beat {beat} (horizon {horizon}) with t = {t} s"
                ))
            }
            _ => {}
        }
        let reach = Reach::new(m, &self.cfg.action, &self.cfg.disturbance, t, beat);
        if let Err(why) = reach.check(&s.sim.u) {
            return bad(why);
        }
        if let Err(why) = self.check_last_observation(m, s) {
            return bad(why);
        }
        if let Err(why) = contact::consistent(m, s.sim.mode, &s.sim.u, REGION_SLACK) {
            return bad(why);
        }
        // The wave-drag flag matters (and is kept current) only on the water: airborne it keeps
        // its value from the break until the re-attachment sets it again.
        let (c, xdot) = (m.params.c_min, s.sim.u[XDOT].abs());
        if s.sim.attached()
            && ((s.sim.fast && xdot < c * (1.0 - REGION_SLACK))
                || (!s.sim.fast && xdot > c * (1.0 + REGION_SLACK)))
        {
            return bad(format!(
                "|xdot| = {xdot} m/s does not match the wave-drag branch flag"
            ));
        }
        if !(s.sim.h >= 0.0 && s.sim.h <= 100.0 * period) {
            return bad(format!("step-size suggestion h = {} s", s.sim.h));
        }
        for h in s.sim.h_stretch {
            if !(h >= 0.0 && h <= 100.0 * period) {
                return bad(format!("remembered half-stroke step h = {h} s"));
            }
        }
        for (name, v) in [
            ("last break", s.last_break),
            ("last re-attachment", s.last_reattach),
        ] {
            if let Some(te) = v {
                if !(te >= 0.0 && te <= t) || s.phase == Phase::NeedsReset {
                    return bad(format!(
                        "{name} at t = {te} s, but the state is at t = {t} s"
                    ));
                }
            }
        }
        Ok(())
    }

    /// The last observation of a snapshot. On a delayed level it is what the next step hands
    /// out, the measurement of the current state, so it must be one: that state's contact flag,
    /// the velocities 0 when they are hidden, and each value exactly the true one without noise
    /// (within the largest draw of it with noise). Elsewhere it is the episode's first
    /// measurement, of which only the flag and the hidden velocities are known.
    fn check_last_observation(&self, m: &Model, s: &EnvSnapshot) -> Result<(), String> {
        let (o, sensing) = (s.prev_obs, &self.cfg.sensing);
        let shown = |o: [f32; OBS_DIM]| format!("{o:?}");
        if o[3] != 0.0 && o[3] != 1.0 {
            return Err(format!(
                "the last observation {} has a contact flag other than 0 or 1",
                shown(o)
            ));
        }
        if sensing.partial && (o[1] != 0.0 || o[2] != 0.0) {
            return Err(format!(
                "the last observation {} shows velocities the level hides",
                shown(o)
            ));
        }
        if sensing.obs_delay == 0 || s.phase == Phase::NeedsReset {
            return Ok(());
        }
        let truth = observation(m, &s.sim);
        let tol = if sensing.obs_noise > 0.0 {
            // The noise's largest draw, plus the float32 rounding of a value within ±OBS_LIMIT.
            sensing.obs_noise * normal_max() * (1.0 + 1e-9) + 1e-4
        } else {
            0.0
        };
        let off = (0..OBS_DIM).any(|i| {
            let hidden = sensing.partial && (i == 1 || i == 2);
            let gap = (f64::from(o[i]) - f64::from(truth[i])).abs();
            !hidden && if i == 3 { gap != 0.0 } else { gap > tol }
        });
        if off {
            return Err(format!(
                "the last observation {} is not a measurement of the state (true: {})",
                shown(o),
                shown(truth)
            ));
        }
        Ok(())
    }

    /// Restores a [`Env::snapshot`] after [`Env::check_snapshot`]; on error nothing changes.
    pub fn restore(&mut self, s: &EnvSnapshot) -> Result<(), SimError> {
        self.check_snapshot(s)?;
        if s.factors != self.factors {
            self.model = Model::new(Domain::apply(&self.cfg.physics, s.factors));
        }
        self.factors = s.factors;
        self.prev_q = s.prev_q;
        self.prev_obs = s.prev_obs;
        self.sim = s.sim;
        self.rng = s.rng.clone();
        self.beat = s.beat;
        self.phase = s.phase;
        self.last_break = s.last_break;
        self.last_reattach = s.last_reattach;
        Ok(())
    }
}
