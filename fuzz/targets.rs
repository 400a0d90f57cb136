//! The bodies of skimmer's fuzz targets, shared by cargo-fuzz (`fuzz/fuzz_targets/*.rs`:
//! nightly, open-ended) and by the fixed-budget pass that `cargo test` runs on stable
//! (`tests/fuzz_corpus.rs`: the same functions over a deterministic pseudo-random corpus), plus
//! the per-wingbeat invariants [`check_step`], which `tests/properties.rs` uses as well.
//!
//! Each target takes arbitrary bytes, must never panic (every `assert!` here is a finding), and
//! returns a [`Reach`]: how far its input got (configs accepted, steps taken, states restored),
//! so that a corpus pass can show it went past the parsers. Only `skimmer`, `toml` and `std`
//! are used, so the file compiles in both crates (`#[path]`-included, hence the `allow`).
#![allow(dead_code)]

use std::sync::OnceLock;

use skimmer::batch::{AutoReset, BatchEnv, Record};
use skimmer::env::reach::{wing_force_max, Reach as StateBounds};
use skimmer::env::snapshot::LEN as STATE_LEN;
use skimmer::env::task::{BeatSummary, Scales, MAX_REWARD_WEIGHT};
use skimmer::env::{observation, AnyTask, Env, EnvSnapshot, Phase, StartState, StepResult, TASKS};
use skimmer::integrate::SimState;
use skimmer::model::params::RANGES;
use skimmer::{Params, SimError, TaskConfig};

/// Per-wingbeat work caps the targets impose (through the solver keys), so that one input costs
/// at most a few milliseconds: the budget overrun they provoke is itself a path under test.
pub const MAX_STEPS: u64 = 4_000;
pub const MAX_EVENTS: u64 = 1_000;
/// Wingbeats one input may step.
pub const MAX_BEATS: usize = 24;

/// Defines [`Reach`] from its counter names, so the struct and its sum list each name once.
macro_rules! counters {
    ($($name:ident),* $(,)?) => {
        /// How far inputs got (summed over a corpus).
        #[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
        pub struct Reach {
            $(pub $name: u64,)*
        }

        impl std::ops::AddAssign for Reach {
            fn add_assign(&mut self, o: Reach) {
                $(self.$name += o.$name;)*
            }
        }
    };
}

counters!(
    inputs,
    configs_ok,
    configs_err,
    resets_ok,
    resets_err,
    steps_ok,
    steps_err,
    budget,
    breaks,
    states_decoded,
    states_refused,
    states_restored,
);

impl Reach {
    /// The reach of one input before it has got anywhere.
    fn input() -> Self {
        Reach {
            inputs: 1,
            ..Default::default()
        }
    }
}

/// Reads the input as a stream of choices; past its end every read is 0.
pub struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, at: 0 }
    }
    pub fn exhausted(&self) -> bool {
        self.at >= self.data.len()
    }
    pub fn u8(&mut self) -> u8 {
        let v = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        v
    }
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    pub fn u64(&mut self) -> u64 {
        let mut b = [0u8; 8];
        for slot in &mut b {
            *slot = self.u8();
        }
        u64::from_le_bytes(b)
    }
    /// Any f64 bit pattern: NaN, ±inf, subnormals, huge values.
    pub fn raw_f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
    /// A number in [0, 1].
    pub fn unit(&mut self) -> f64 {
        f64::from(self.u16()) / f64::from(u16::MAX)
    }
    pub fn bool(&mut self) -> bool {
        self.u8() & 1 == 1
    }
    pub fn rest(&self) -> &'a [u8] {
        &self.data[self.at.min(self.data.len())..]
    }
}

/// A value no config or action may hold, or any bit pattern: NaN, ±inf, ±1e300, raw bits.
pub fn wild(b: &mut Bytes) -> f64 {
    let sign = if b.bool() { 1.0 } else { -1.0 };
    match b.u8() % 4 {
        0 => f64::NAN,
        1 => sign * f64::INFINITY,
        2 => sign * 1e300,
        _ => b.raw_f64(),
    }
}

/// A value for a key whose valid range is [lo, hi] (`dflt` its default): mostly near the
/// default or anywhere in the range (log-uniformly where lo > 0), sometimes just outside it or
/// any bit pattern (which the config must refuse, naming the key). `None`: keep the default.
fn ranged(b: &mut Bytes, lo: f64, hi: f64, dflt: f64) -> Option<f64> {
    let u = b.unit();
    Some(match b.u8() % 16 {
        0 => wild(b),
        1 => {
            if b.bool() {
                hi * (1.0 + u) + u
            } else if lo > 0.0 {
                lo * (1.0 - 0.5 * u.max(1e-3))
            } else {
                -(1e-300 + u)
            }
        }
        2..=6 => return None,
        7..=11 => {
            // Within a factor 4 of the default, kept inside the range.
            let v = if dflt > 0.0 {
                dflt * 4f64.powf(2.0 * u - 1.0)
            } else {
                u
            };
            v.clamp(lo, hi)
        }
        _ => {
            if lo > 0.0 {
                (lo.ln() + u * (hi.ln() - lo.ln())).exp().clamp(lo, hi)
            } else {
                lo + u * (hi - lo)
            }
        }
    })
}

/// A per-wingbeat budget in [0, max]: sometimes 0 (refused) or tiny (soon overrun).
fn budget(b: &mut Bytes, max: u64) -> u64 {
    match b.u8() % 8 {
        0 => 0,
        1 => 1 + u64::from(b.u8() % 8),
        _ => 1 + b.u64() % max,
    }
}

fn float(v: f64) -> toml::Value {
    toml::Value::Float(v)
}

/// Config overrides for every physical parameter (params::RANGES), n_legs, meniscus, wetted,
/// the solver keys, the action limits and a few task keys, all drawn from `b`.
pub fn overrides(b: &mut Bytes, task: &str) -> toml::Table {
    let mut t = toml::Table::new();
    let defaults = toml::Table::try_from(Params::default()).expect("params serialise");
    for (key, lo, hi) in RANGES.iter() {
        let dflt = defaults
            .get(*key)
            .and_then(toml::Value::as_float)
            .unwrap_or(1.0);
        if let Some(v) = ranged(b, *lo, *hi, dflt) {
            t.insert(format!("physics.{key}"), float(v));
        }
    }
    match b.u8() % 8 {
        0 => {}
        1 => {
            t.insert(
                "physics.n_legs".into(),
                toml::Value::Integer(i64::from(b.u8())),
            );
        }
        k => {
            let legs = if k.is_multiple_of(2) { 2 } else { 4 };
            t.insert("physics.n_legs".into(), toml::Value::Integer(legs));
        }
    }
    match b.u8() % 5 {
        0 => {}
        1 => {
            t.insert("physics.meniscus".into(), "sideways".into());
        }
        k => {
            let m = if k.is_multiple_of(2) {
                "literal"
            } else {
                "symmetric"
            };
            t.insert("physics.meniscus".into(), m.into());
        }
    }
    if !b.u8().is_multiple_of(3) {
        t.insert("physics.wetted".into(), toml::Value::Boolean(b.bool()));
    }
    // Solver keys: rtol, capture_speed and the two budgets (capped so an input stays cheap).
    if let Some(v) = ranged(b, 1e-12, 1e-2, 1e-6) {
        t.insert("solver.rtol".into(), float(v));
    }
    if let Some(v) = ranged(b, 0.0, 1.0, 1e-4) {
        t.insert("solver.capture_speed".into(), float(v));
    }
    for (key, max) in [
        ("solver.max_steps_per_beat", MAX_STEPS),
        ("solver.max_events_per_beat", MAX_EVENTS),
    ] {
        t.insert(key.into(), toml::Value::Integer(budget(b, max) as i64));
    }
    // Action limits.
    for (key, hi, dflt) in [
        ("q_max", 100.0, 4.0),
        ("p_max", 100.0, 1.0),
        ("force_max", 1000.0, 4.0),
    ] {
        if b.u8().is_multiple_of(4) {
            if let Some(v) = ranged(b, 0.0, hi, dflt) {
                t.insert(format!("action.{key}"), float(v));
            }
        }
    }
    // Task keys: short horizons reach the horizon's last wingbeat.
    t.insert(
        format!("{task}.horizon"),
        toml::Value::Integer(i64::from(b.u8() % 40)),
    );
    if task == "takeoff" && b.bool() {
        t.insert(
            "takeoff.success_beats".into(),
            toml::Value::Integer(i64::from(b.u8() % 8)),
        );
    }
    t
}

/// An action: mostly in [-1, 1] (where the behaviour is), some out of range (clipped), some any
/// bit pattern (NaN / inf: refused).
pub fn action(b: &mut Bytes) -> [f64; 2] {
    let one = |b: &mut Bytes| match b.u8() % 16 {
        0 => wild(b),
        1 => (1.0 + 1e3 * b.unit()) * if b.bool() { 1.0 } else { -1.0 },
        2 => [-1.0, 0.0, 1.0][usize::from(b.u8() % 3)],
        _ => 2.0 * b.unit() - 1.0,
    };
    [one(b), one(b)]
}

/// A start state: each component unset, in a physical range or any bit pattern.
fn start(b: &mut Bytes, env: &Env) -> StartState {
    let m = env.model();
    let (h, vs, c) = (m.h_max, m.ydot_scale(), m.params.c_min);
    let pick = |b: &mut Bytes, lo: f64, hi: f64| match b.u8() % 8 {
        0 => Some(wild(b)),
        1..=3 => None,
        _ => Some(lo + (hi - lo) * b.unit()),
    };
    StartState {
        y: pick(b, m.rest_height() - 0.5 * h, 1.2 * h),
        ydot: pick(b, -3.0 * vs, 3.0 * vs),
        xdot: pick(b, -c, 3.0 * c),
        x: pick(b, -1e-3, 1e-3),
    }
}

/// The invariants of one wingbeat `r`, stepped from `before` with `action`, that must hold for
/// any parameters and any start (docs/model.md):
/// - everything finite, the observation the clipped scaling of the unclipped state, the info
///   that state;
/// - t advanced by exactly one period onto the wingbeat grid (or, on an integrator failure,
///   the whole state kept);
/// - the contact state possible: attached and unwetted at or below +H, airborne above the
///   water;
/// - speeds and displacements within what the non-dissipative forces allow over one period
///   (the drags only oppose the motion): |ẋ| grows by at most p·q·g·T, |ẏ| by (q + 1)·g·T +
///   (F/m)·T, give or take one tolerance unit (rtol times the component's scale);
/// - (q, p) those of the action (clipped, capped) and the effort and wing energy theirs.
pub fn check_step(
    env: &Env,
    before: &SimState,
    action: [f64; 2],
    r: &StepResult,
) -> Result<(), String> {
    let m = env.model();
    let s = env.state();
    let i = &r.info;
    let err = |what: String| {
        Err(format!(
            "{what}\n  before {before:?}\n  after {s:?}\n  {r:?}"
        ))
    };
    let (h, vs, c) = (m.h_max, m.ydot_scale(), m.params.c_min);
    let period = m.period();
    if !(r.obs.iter().all(|v| v.is_finite()) && r.reward.is_finite()) {
        return err("non-finite observation or reward".into());
    }
    if !(s.t.is_finite() && s.u.iter().all(|v| v.is_finite()) && s.h.is_finite()) {
        return err("non-finite state".into());
    }
    for v in [
        i.wing_work,
        i.wing_energy,
        i.effort,
        i.airborne_time,
        i.q,
        i.p,
    ] {
        if !v.is_finite() {
            return err(format!("non-finite info value {v}"));
        }
    }
    let state_of_info = [i.t, i.x, i.xdot, i.y, i.ydot];
    let state = [s.t, s.u[0], s.u[1], s.u[2], s.u[3]];
    if state_of_info != state || i.attached != s.attached() {
        return err("the info is not the state".into());
    }
    let want = observation(m, s);
    if r.obs.map(f32::to_bits) != want.map(f32::to_bits) {
        return err(format!("observation {:?}, the state gives {want:?}", r.obs));
    }
    if let Ok((q, p)) = env.action_to_qp(action) {
        if (q, p) != (i.q, i.p) {
            return err(format!(
                "(q, p) = ({}, {}), the action gives ({q}, {p})",
                i.q, i.p
            ));
        }
    }
    let effort = i.q * (1.0 + i.p * i.p).sqrt() * (1.0 + m.params.r) / std::f64::consts::PI;
    if (i.effort - effort).abs() > 1e-12 * effort.max(1e-300) {
        return err(format!("effort {} for q = {}, p = {}", i.effort, i.q, i.p));
    }
    if i.budget_exceeded {
        // The wingbeat is discarded: the state as it was (the work counter restarted).
        let same = s.t == before.t && s.u[..4] == before.u[..4] && s.mode == before.mode;
        if !same || s.u[4] != 0.0 || !r.truncated || r.terminated {
            return err("an integrator failure changed the state or did not truncate".into());
        }
        return Ok(());
    }
    if s.t != i.beat as f64 * period {
        return err(format!("t = {} s is not beat {} × {period} s", s.t, i.beat));
    }
    if (s.t - before.t - period).abs() > 1e-9 * period + 8.0 * f64::EPSILON * s.t.abs() {
        return err(format!(
            "t advanced by {} s, not one period {period} s",
            s.t - before.t
        ));
    }
    let (y, wetted) = (s.u[2], m.params.wetted);
    if s.attached() && !wetted && y > h * (1.0 + 1e-9) {
        return err(format!("attached and unwetted at y = {} H", y / h));
    }
    if !s.attached() && y < -1e-9 * h {
        return err(format!("airborne below the water line, y = {} H", y / h));
    }
    if (i.breaks > 0 || !s.attached()) && (wetted || i.last_break_time > s.t) {
        return err("a break of a wetted claw, or one in the future".into());
    }
    let g = m.params.gravity;
    // The bounds hold for the exact solution, and with room to spare: they take the peak force
    // over the whole period. The integrator keeps each step's error to about its tolerance
    // (atol = rtol × the component's scale), so the slack is one such unit, rtol scales, plus
    // rounding (up to MAX_STEPS steps of values of a few scales: ~1e-11, so 1e-10 scales). The
    // corpora of tests/fuzz_corpus.rs and the proptests of tests/properties.rs run every step
    // through this, at every rtol from 1e-12 to 1e-2.
    let slack = env.config().solver.rtol + 1e-10;
    let ax = i.p * i.q * g;
    let ay = (i.q + 1.0) * g + m.f_max / m.params.mass;
    let [x0, xd0, y0, yd0, _] = before.u;
    let [x1, xd1, y1, yd1, _] = s.u;
    if xd1.abs() > xd0.abs() + ax * period + slack * c {
        return err(format!(
            "|ẋ| grew from {xd0} to {xd1} m/s, more than the thrust allows"
        ));
    }
    if yd1.abs() > yd0.abs() + ay * period + slack * vs {
        return err(format!(
            "|ẏ| grew from {yd0} to {yd1} m/s, more than the forces allow"
        ));
    }
    if (x1 - x0).abs() > xd0.abs() * period + 0.5 * ax * period * period + slack * 1e-3 {
        return err(format!("x moved {} m in one wingbeat", x1 - x0));
    }
    if (y1 - y0).abs() > yd0.abs() * period + 0.5 * ay * period * period + slack * h {
        return err(format!("y moved {} H in one wingbeat", (y1 - y0) / h));
    }
    Ok(())
}

/// Every registered task twice: at its built-in config, and with every float key of its
/// section at the largest reward weight a config accepts (where that config is valid).
fn judges() -> &'static [AnyTask] {
    static JUDGES: OnceLock<Vec<AnyTask>> = OnceLock::new();
    JUDGES.get_or_init(|| {
        let mut out = Vec::new();
        for t in TASKS {
            let cfg = TaskConfig::builtin(t.name, &toml::Table::new()).expect("a built-in config");
            let mut heavy = toml::Table::new();
            if let Some(toml::Value::Table(section)) = cfg.to_table().get(t.name) {
                for (k, v) in section {
                    if v.is_float() {
                        heavy.insert(format!("{}.{k}", t.name), float(MAX_REWARD_WEIGHT));
                    }
                }
            }
            out.push(cfg.task);
            if let Ok(cfg) = TaskConfig::builtin(t.name, &heavy) {
                out.push(cfg.task);
            }
        }
        out
    })
}

/// The rule every task keeps (src/env/task.rs): a reward is finite for every restorable state.
/// The env's state, as the end of a wingbeat with the largest effort its actions allow, a
/// break or none, and the whole x as the wingbeat's distance, is judged by every registered
/// task ([`judges`]).
pub fn check_rewards_finite(env: &Env) -> Result<(), String> {
    let (m, s) = (env.model(), env.state());
    let effort = wing_force_max(&env.config().action) * (1.0 + m.params.r) / std::f64::consts::PI;
    for task in judges() {
        for broke in [false, true] {
            let beat = BeatSummary {
                x: s.u[0],
                xdot: s.u[1],
                y: s.u[2],
                ydot: s.u[3],
                attached: s.attached(),
                scales: Scales {
                    h: m.h_max,
                    ydot: m.ydot_scale(),
                    c_min: m.params.c_min,
                    period: m.period(),
                },
                effort,
                dx: s.u[0],
                broke,
                airborne_time: s.t,
            };
            let reward = task.outcome(&beat).reward;
            if !reward.is_finite() {
                return Err(format!(
                    "task {} gives the reward {reward} at the restorable state {s:?}",
                    task.name()
                ));
            }
        }
    }
    Ok(())
}

fn task_of(b: &mut Bytes) -> &'static str {
    TASKS[usize::from(b.u8()) % TASKS.len()].name
}

/// The built-in `task` with a short `horizon` and the work caps `caps` (solver key, cap).
fn short_task(task: &str, horizon: i64, caps: &[(&str, u64)]) -> TaskConfig {
    let mut over = toml::Table::new();
    over.insert("horizon".into(), toml::Value::Integer(horizon));
    for &(key, cap) in caps {
        over.insert(key.into(), toml::Value::Integer(cap as i64));
    }
    TaskConfig::builtin(task, &over).expect("a valid config")
}

/// Steps `env` with `a`, counting the outcome in `reach`: an accepted step must satisfy
/// [`check_step`] (a failure is reported with `context`), a refused one must change nothing.
/// Returns the accepted step's result.
fn checked_step(
    env: &mut Env,
    a: [f64; 2],
    reach: &mut Reach,
    context: std::fmt::Arguments,
) -> Option<StepResult> {
    let before = *env.state();
    let snap = env.snapshot();
    match env.step(a) {
        Ok(r) => {
            reach.steps_ok += 1;
            reach.budget += u64::from(r.info.budget_exceeded);
            if let Err(why) = check_step(env, &before, a, &r) {
                panic!("{why}\n  {context}");
            }
            Some(r)
        }
        Err(_) => {
            reach.steps_err += 1;
            assert_eq!(env.snapshot(), snap, "a refused step changed the env");
            None
        }
    }
}

/// Arbitrary parameters (every physical one, the solver keys, action limits, short horizons),
/// start states and action sequences: configs are accepted or refused with an error, resets
/// and steps never panic, every step satisfies [`check_step`], a refused action or reset
/// changes nothing, and the state bytes of any reached state restore into a fresh env that then
/// steps bit-identically.
pub fn step_actions(data: &[u8]) -> Reach {
    let mut reach = Reach::input();
    let mut b = Bytes::new(data);
    let task = task_of(&mut b);
    let over = overrides(&mut b, task);
    let cfg = match TaskConfig::builtin(task, &over) {
        Ok(cfg) => cfg,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            reach.configs_err += 1;
            return reach;
        }
    };
    let Ok(mut env) = Env::new(cfg.clone()) else {
        reach.configs_err += 1;
        return reach;
    };
    reach.configs_ok += 1;
    let replay_at = usize::from(b.u8()) % MAX_BEATS;
    let mut resets = 0;
    let mut running = false;
    for k in 0..MAX_BEATS {
        if !running {
            if resets == 2 || b.exhausted() {
                break;
            }
            resets += 1;
            let st = start(&mut b, &env);
            let seed = b.u64();
            let snap = env.snapshot();
            match env.reset(Some(seed), &st) {
                Ok(obs) => {
                    assert!(obs.iter().all(|v| v.is_finite()));
                    reach.resets_ok += 1;
                    running = true;
                }
                Err(_) => {
                    assert_eq!(env.snapshot(), snap, "a refused reset changed the env");
                    reach.resets_err += 1;
                    continue;
                }
            }
        }
        if b.exhausted() {
            break;
        }
        let a = action(&mut b);
        if k == replay_at {
            // The state bytes round-trip: a fresh env restored from them steps identically.
            let snap = env.snapshot();
            let bytes = snap.to_bytes();
            assert_eq!(bytes.len(), STATE_LEN);
            let decoded = EnvSnapshot::from_bytes(&bytes).expect("own state bytes decode");
            assert_eq!(decoded, snap);
            let mut twin = Env::new(cfg.clone()).expect("the same config");
            // The env's own bytes always restore (this once caught airborne states refused for
            // a stale wave-drag flag, which only matters on the water).
            match twin.restore(&decoded) {
                Ok(()) => {
                    let (ra, rb) = (env.clone().step(a), twin.step(a));
                    assert_eq!(
                        format!("{ra:?}"),
                        format!("{rb:?}"),
                        "replay from bytes differs"
                    );
                }
                Err(e) => panic!("the env's own state is refused: {e}\n  {snap:?}\n  {over:?}"),
            }
        }
        if let Some(r) = checked_step(&mut env, a, &mut reach, format_args!("config {over:?}")) {
            reach.breaks += u64::from(r.info.breaks);
            if r.terminated || r.truncated {
                assert_eq!(env.phase(), Phase::Ended);
                running = false;
            }
        }
    }
    reach
}

/// Special values to write into a state field.
const SPECIALS: [f64; 12] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    1e300,
    -1e300,
    5e-324,
    1.0,
    -1.0,
    1e-3,
    f64::MAX,
];

/// State bytes that are arbitrary, or a real state's bytes mutated (flipped bits, a field set
/// to a special value, truncated or extended): decoding and restoring either succeed or fail
/// with an error that leaves the env as it was, never panic; a restored state steps like any
/// other ([`check_step`]).
pub fn state_bytes(data: &[u8]) -> Reach {
    let mut reach = Reach::input();
    let mut b = Bytes::new(data);
    let task = task_of(&mut b);
    let horizon = 1 + i64::from(b.u8() % 30);
    let caps = [
        ("max_steps_per_beat", MAX_STEPS),
        ("max_events_per_beat", MAX_EVENTS),
    ];
    let mut env = Env::new(short_task(task, horizon, &caps)).expect("a valid env");
    // A real state to start from: before any reset, or some wingbeats into an episode.
    if !b.u8().is_multiple_of(8) {
        env.reset(Some(b.u64()), &StartState::default())
            .expect("a default reset");
        for _ in 0..b.u8() % 12 {
            let a = [2.0 * b.unit() - 1.0, 2.0 * b.unit() - 1.0];
            if env.step(a).is_err() {
                break;
            }
        }
    }
    let mut bytes = env.snapshot().to_bytes();
    match b.u8() % 6 {
        0 => bytes = b.rest().to_vec(),
        1 | 2 => {
            for _ in 0..1 + b.u8() % 4 {
                let at = usize::from(b.u16()) % bytes.len();
                bytes[at] ^= 1 << (b.u8() % 8);
            }
        }
        3 | 4 => {
            // One field: an f64 among t, u, h, the half-strokes' steps, last break /
            // re-attachment, the domain factors and the last q; or a code byte; or one value
            // of the last observation.
            use skimmer::env::snapshot::at;
            let f64_fields = [
                at::T,
                at::U,
                at::U + 8,
                at::U + 16,
                at::U + 24,
                at::U + 32,
                at::H,
                at::H_STRETCH,
                at::H_STRETCH + 8,
                at::LAST_BREAK,
                at::LAST_REATTACH,
                at::FACTORS,
                at::FACTORS + 8,
                at::FACTORS + 16,
                at::PREV_Q,
            ];
            if b.bool() {
                let i = usize::from(b.u8()) % f64_fields.len();
                let at = f64_fields[i];
                let v = if b.bool() {
                    SPECIALS[usize::from(b.u8()) % SPECIALS.len()]
                } else if (1..=4).contains(&i) && b.bool() {
                    // x, ẋ, y or ẏ at the edge of what reset and step can reach by then: the
                    // most extreme states a restore accepts.
                    let s = env.snapshot();
                    let bounds = StateBounds::new(
                        env.model(),
                        &env.config().action,
                        &env.config().disturbance,
                        s.sim.t,
                        s.beat,
                    );
                    let sign = if b.bool() { 1.0 } else { -1.0 };
                    sign * bounds.bound[i - 1] * (1.0 - 1e-12)
                } else {
                    let old = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
                    old * (1.0 + (2.0 * b.unit() - 1.0) * 1e-3) + (2.0 * b.unit() - 1.0) * 1e-6
                };
                bytes[at..at + 8].copy_from_slice(&v.to_le_bytes());
            } else if b.bool() {
                // mode, fast, the beat counter's low byte, phase
                let at = [at::MODE, at::FAST, at::BEAT, at::PHASE][usize::from(b.u8()) % 4];
                bytes[at] = b.u8();
            } else {
                let at = at::PREV_OBS + 4 * (usize::from(b.u8()) % 4);
                let old = f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
                let v = match b.u8() % 4 {
                    0 => f32::NAN,
                    1 => 0.5,
                    2 => -old,
                    _ => old + (2.0 * b.unit() as f32 - 1.0) * 1e-3,
                };
                bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
        _ => {
            let n = usize::from(b.u16()) % (2 * STATE_LEN + 1);
            bytes.resize(n, b.u8());
        }
    }
    let before = env.snapshot();
    let snap = match EnvSnapshot::from_bytes(&bytes) {
        Ok(s) => s,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            reach.states_refused += 1;
            return reach;
        }
    };
    reach.states_decoded += 1;
    if env.restore(&snap).is_err() {
        assert_eq!(env.snapshot(), before, "a refused state changed the env");
        reach.states_refused += 1;
        return reach;
    }
    assert_eq!(env.snapshot(), snap);
    reach.states_restored += 1;
    if let Err(why) = check_rewards_finite(&env) {
        panic!("{why}\n  restored from {bytes:?}");
    }
    for _ in 0..4 {
        let a = action(&mut b);
        let context = format_args!("restored from {bytes:?}");
        if checked_step(&mut env, a, &mut reach, context)
            .is_some_and(|r| r.terminated || r.truncated)
        {
            break;
        }
    }
    reach
}

/// What a batch of `n` envs must do, composed from `n` single envs (`Env::new` each, env i
/// seeded `seed + i`) and written from `BatchEnv`'s documentation, not its code: every call is
/// all or nothing, and every env is reset or stepped by every call that succeeds.
struct Singles {
    envs: Vec<Env>,
    records: Vec<Record>,
    mode: AutoReset,
}

impl Singles {
    fn new(cfg: &TaskConfig, n: usize, mode: AutoReset) -> Self {
        let envs = (0..n)
            .map(|_| Env::new(cfg.clone()).expect("the config of a batch that was made"))
            .collect();
        Singles {
            envs,
            records: vec![Record::default(); n],
            mode,
        }
    }

    /// Runs `f` on copies of every env; keeps the copies and their records only if every call
    /// succeeded.
    fn all_or_nothing(
        &mut self,
        f: impl Fn(usize, &mut Env) -> Result<Record, SimError>,
    ) -> Result<(), SimError> {
        let mut envs = self.envs.clone();
        let records = envs
            .iter_mut()
            .enumerate()
            .map(|(i, env)| f(i, env))
            .collect::<Result<Vec<_>, _>>()?;
        (self.envs, self.records) = (envs, records);
        Ok(())
    }

    fn reset(&mut self, seed: Option<u64>, starts: Option<&[StartState]>) -> Result<(), SimError> {
        if starts.is_some_and(|s| s.len() != self.envs.len()) {
            return Err(SimError::Input("start states: wrong count".into()));
        }
        self.all_or_nothing(|i, env| {
            let start = starts.map_or(StartState::default(), |s| s[i]);
            let obs = env.reset(seed.map(|s| s.wrapping_add(i as u64)), &start)?;
            Ok(Record {
                obs,
                reset: true,
                info: env.reset_info(),
                ..Default::default()
            })
        })
    }

    fn step(&mut self, actions: &[f64]) -> Result<(), SimError> {
        let refused = |why: &str| Err(SimError::Action(why.into()));
        if actions.len() != 2 * self.envs.len() || actions.iter().any(|a| !a.is_finite()) {
            return refused("bad actions");
        }
        for env in &self.envs {
            let ended = env.phase() == Phase::Ended && self.mode != AutoReset::NextStep;
            if env.phase() == Phase::NeedsReset || ended {
                return refused("an env that cannot step");
            }
        }
        let mode = self.mode;
        self.all_or_nothing(|i, env| {
            if env.phase() == Phase::Ended {
                // NextStep: this step resets the env instead of stepping it.
                let obs = env.reset(None, &StartState::default())?;
                return Ok(Record {
                    obs,
                    reset: true,
                    info: env.reset_info(),
                    ..Default::default()
                });
            }
            let r = env.step([actions[2 * i], actions[2 * i + 1]])?;
            let mut rec = Record {
                obs: r.obs,
                reward: r.reward,
                terminated: r.terminated,
                truncated: r.truncated,
                info: r.info,
                ..Default::default()
            };
            if mode == AutoReset::SameStep && (r.terminated || r.truncated) {
                (rec.final_obs, rec.final_info) = (r.obs, r.info);
                rec.obs = env.reset(None, &StartState::default())?;
                rec.info = env.reset_info();
                rec.reset = true;
            }
            Ok(rec)
        })
    }
}

/// Batches of 0–8 envs on 1–3 threads (and all cores) in every autoreset mode, with resets
/// (sometimes with start states, of the right or the wrong count) and steps (sometimes with
/// the wrong number of action values or a NaN): a refused call changes no env, the records
/// are finite, and every call gives the records and states of [`Singles`], `n` independent
/// single envs, bit for bit (so a skipped, doubled or wrongly seeded env is a finding).
pub fn batch_sizes(data: &[u8]) -> Reach {
    let mut reach = Reach::input();
    let mut b = Bytes::new(data);
    let task = task_of(&mut b);
    let n = usize::from(b.u8() % 9);
    let threads = match b.u8() % 4 {
        0 => None,
        k => Some(usize::from(k)),
    };
    let mode = [
        AutoReset::NextStep,
        AutoReset::SameStep,
        AutoReset::Disabled,
    ][usize::from(b.u8()) % 3];
    let horizon = 1 + i64::from(b.u8() % 12);
    let cfg = short_task(task, horizon, &[("max_steps_per_beat", MAX_STEPS)]);
    let mut batch = match BatchEnv::new(cfg.clone(), n, threads, mode) {
        Ok(batch) => batch,
        Err(e) => {
            assert!(n == 0, "n = {n}: {e:?}");
            reach.configs_err += 1;
            return reach;
        }
    };
    assert!(n > 0, "a batch of no envs was made");
    let mut one = Singles::new(&cfg, n, mode);
    reach.configs_ok += 1;
    let fp = |envs: &[Env]| -> Vec<EnvSnapshot> { envs.iter().map(Env::snapshot).collect() };
    for k in 0..MAX_BEATS {
        if b.exhausted() {
            break;
        }
        let before = fp(batch.envs());
        let (res_a, res_b) = if k == 0 || b.u8().is_multiple_of(6) {
            let seed = if b.bool() { Some(b.u64()) } else { None };
            let len = if b.u8().is_multiple_of(8) {
                usize::from(b.u8() % 10)
            } else {
                n
            };
            let starts: Vec<StartState> = (0..len)
                .map(|_| StartState {
                    y: b.bool().then(|| -b.unit() * 2.5e-4),
                    ..Default::default()
                })
                .collect();
            let starts = if b.bool() {
                Some(starts.as_slice())
            } else {
                None
            };
            (batch.reset(seed, starts), one.reset(seed, starts))
        } else {
            let mut acts = Vec::with_capacity(2 * n + 1);
            for _ in 0..n {
                let [a0, a1] = action(&mut b);
                acts.push(a0);
                acts.push(a1);
            }
            if b.u8().is_multiple_of(16) {
                if b.bool() || acts.is_empty() {
                    acts.push(0.0);
                } else {
                    acts.pop();
                }
            }
            (batch.step(&acts), one.step(&acts))
        };
        assert_eq!(
            res_a.is_ok(),
            res_b.is_ok(),
            "the batch and single envs differ: {res_a:?}, {res_b:?}"
        );
        match res_a {
            Ok(()) => {
                reach.steps_ok += 1;
                assert_eq!(batch.records().len(), n);
                for rec in batch.records() {
                    assert!(rec.obs.iter().all(|v| v.is_finite()) && rec.reward.is_finite());
                    reach.budget += u64::from(rec.info.budget_exceeded);
                }
                for (i, (a, b)) in batch.records().iter().zip(&one.records).enumerate() {
                    assert_eq!(
                        format!("{a:?}"),
                        format!("{b:?}"),
                        "env {i}'s record differs"
                    );
                }
            }
            Err(_) => {
                reach.steps_err += 1;
                assert_eq!(
                    fp(batch.envs()),
                    before,
                    "a refused batch call changed an env"
                );
            }
        }
        assert_eq!(
            fp(batch.envs()),
            fp(&one.envs),
            "the batch's states differ from single envs'"
        );
    }
    reach
}

/// Arbitrary text as a task file, and as the value of an override: parsing never panics, and a
/// config that parses writes itself out as a file that parses back to the same config.
pub fn config_parse(data: &[u8]) -> Reach {
    let mut reach = Reach::input();
    let Ok(text) = std::str::from_utf8(data) else {
        return reach;
    };
    let none = toml::Table::new();
    match TaskConfig::from_toml_str(text, &none) {
        Ok(cfg) => {
            reach.configs_ok += 1;
            let again = TaskConfig::from_toml_str(&cfg.to_toml_string(), &none);
            assert_eq!(
                again.as_ref(),
                Ok(&cfg),
                "the written config reads back differently"
            );
            assert!(Env::new(cfg).is_ok(), "a valid config makes no env");
        }
        Err(e) => {
            assert!(!e.to_string().is_empty());
            reach.configs_err += 1;
        }
    }
    // The same text as the value of an override of the built-in task.
    if let Ok(v) = format!("v = {text}").parse::<toml::Table>() {
        if let Some(val) = v.get("v") {
            for key in ["q_max", "rtol", "physics.frequency", "horizon", "wetted"] {
                let mut t = toml::Table::new();
                t.insert(key.into(), val.clone());
                let _ = TaskConfig::builtin("takeoff", &t);
            }
        }
    }
    reach
}
