//! Inputs that used to hang, abort, jam a batch or restore an impossible state (the core's side
//! of the reliability guarantees; the Python side is tests/test_limits_*.py).

use skimmer::batch::{AutoReset, BatchEnv, MAX_ENVS};
use skimmer::env::{Env, EnvSnapshot, Phase, StartState};
use skimmer::model::contact::{Level, Mode};
use skimmer::model::state::Y;
use skimmer::pool::{Cancel, Pool};
use skimmer::sim::{simulate_until, MAX_PHI};
use skimmer::{simulate, ConfigError, Params, SimError, SimSetup, TaskConfig};

fn over(pairs: &[(&str, toml::Value)]) -> toml::Table {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

fn cfg(task: &str, pairs: &[(&str, toml::Value)]) -> TaskConfig {
    TaskConfig::builtin(task, &over(pairs)).unwrap()
}

fn running_env(task: &str) -> Env {
    let mut e = Env::new(cfg(task, &[])).unwrap();
    e.reset(Some(3), &StartState::default()).unwrap();
    for _ in 0..5 {
        e.step([0.4, 0.1]).unwrap();
    }
    e
}

#[track_caller]
fn rejects(e: &Env, s: &EnvSnapshot, needle: &str) {
    let err = e.check_snapshot(s).unwrap_err().to_string();
    assert!(err.contains(needle), "`{err}` does not mention `{needle}`");
    // The round trip through bytes is rejected the same way.
    let back = EnvSnapshot::from_bytes(&s.to_bytes()).unwrap();
    assert!(e.check_snapshot(&back).is_err());
}

#[test]
fn huge_phases_and_times_are_refused_not_looped() {
    let mut setup = SimSetup::new(Params::default());
    for phi in [3e16, -1e300, MAX_PHI * 1.0001] {
        setup.phi = phi;
        let e = simulate(&setup, &[1.0], &[0.0], 1).unwrap_err();
        assert!(e.to_string().contains("phi"), "{e}");
    }
    setup.phi = MAX_PHI; // the largest accepted phase still integrates
    assert_eq!(
        simulate(&setup, &[1.0], &[0.0], 3).unwrap().beats.t.len(),
        4
    );
    // A restored time far off the wingbeat grid (1e17 s) is refused before any step.
    let e = running_env("takeoff");
    let mut s = e.snapshot();
    s.sim.t = 1e17;
    rejects(&e, &s, "t = ");
}

#[test]
fn sizes_are_checked_up_front() {
    let setup = SimSetup::new(Params::default());
    let e = simulate(&setup, &[1.5], &[1.0], 1_000_000_000).unwrap_err();
    assert!(matches!(e, SimError::TooLarge(_)), "{e}");
    let mut dense = setup.clone();
    dense.dense_per_beat = u32::MAX;
    assert!(matches!(
        simulate(&dense, &[1.5], &[1.0], 10),
        Err(SimError::TooLarge(_))
    ));
    let c = cfg("takeoff", &[]);
    for n in [0, MAX_ENVS + 1, 10_000_000, 1 << 62] {
        let e = BatchEnv::new(c.clone(), n, Some(1), AutoReset::NextStep)
            .err()
            .unwrap();
        assert!(e.to_string().contains("n_envs"), "{e}");
    }
    for t in [0, 100_000] {
        assert!(BatchEnv::new(c.clone(), 2, Some(t), AutoReset::NextStep).is_err());
        assert!(Pool::new(Some(t)).is_err());
    }
}

#[test]
fn a_cancelled_run_stops_at_the_next_wingbeat() {
    let setup = SimSetup::new(Params::default());
    let cancel = Cancel::new();
    cancel.cancel();
    let e = simulate_until(&setup, &[1.5], &[1.0], 1_000_000, &cancel).unwrap_err();
    assert_eq!(e, SimError::Interrupted);
}

#[test]
fn start_ranges_are_checked_against_the_physics() {
    // rest height −H plus 2.5 H reaches above H: refused when the config is made, not at a reset.
    for task in ["takeoff", "skim"] {
        let e = TaskConfig::builtin(
            task,
            &over(&[("start_y", toml::Value::Array(vec![0.0.into(), 2.5.into()]))]),
        )
        .unwrap_err();
        assert!(e.to_string().contains("start_y"), "{e}");
        // up to exactly H is fine; wetted claws may start higher
        cfg(
            task,
            &[("start_y", toml::Value::Array(vec![0.0.into(), 2.0.into()]))],
        );
        cfg(
            task,
            &[
                ("start_y", toml::Value::Array(vec![0.0.into(), 2.5.into()])),
                ("wetted", true.into()),
            ],
        );
        let e = TaskConfig::builtin(
            task,
            &over(&[(
                "start_ydot",
                toml::Value::Array(vec![0.0.into(), 1e3.into()]),
            )]),
        )
        .unwrap_err();
        assert!(e.to_string().contains("start_ydot"), "{e}");
    }
}

#[test]
fn every_config_value_is_bounded() {
    for (key, v) in [
        ("p_max", toml::Value::Float(1e155)),
        ("q_max", toml::Value::Float(1e3)),
        ("force_max", toml::Value::Float(1e9)),
        ("c_min", toml::Value::Float(5e-324)),
        ("mass", toml::Value::Float(1.0)),
        ("frequency", toml::Value::Float(1e9)),
        ("rtol", toml::Value::Float(1e-20)),
        ("capture_speed", toml::Value::Float(1e9)),
        ("max_steps_per_beat", toml::Value::Integer(i64::MAX)),
        ("energy_cost", toml::Value::Float(1e300)),
        ("horizon", toml::Value::Integer(i64::MAX)),
    ] {
        let task = if key == "horizon" || key == "energy_cost" {
            "skim"
        } else {
            "takeoff"
        };
        let e: ConfigError = TaskConfig::builtin(task, &over(&[(key, v.clone())])).unwrap_err();
        assert!(e.to_string().contains(key), "{key}: {e}");
    }
}

#[test]
fn a_failed_batch_reset_changes_no_env() {
    let mut b = BatchEnv::new(cfg("takeoff", &[]), 4, Some(2), AutoReset::NextStep).unwrap();
    b.reset(Some(1), None).unwrap();
    b.step(&[0.5; 8]).unwrap();
    let before: Vec<Vec<u8>> = b.envs().iter().map(|e| e.snapshot().to_bytes()).collect();
    let h = b.envs()[0].model().h_max;
    let mut starts = vec![StartState::default(); 4];
    starts[2].y = Some(2.0 * h); // above H: this env cannot start
    assert!(b.reset(Some(9), Some(&starts)).is_err());
    let after: Vec<Vec<u8>> = b.envs().iter().map(|e| e.snapshot().to_bytes()).collect();
    assert_eq!(before, after, "a failed reset moved some envs");
    b.step(&[0.5; 8]).unwrap(); // and the batch is still usable
}

#[test]
fn foreign_and_impossible_states_are_refused() {
    let e = running_env("takeoff");
    let good = e.snapshot();
    e.check_snapshot(&good).unwrap();
    // A state of a 50 Hz env does not restore into a 116 Hz one.
    let other = running_env_with("takeoff", &[("frequency", 50.0.into())]);
    rejects(&e, &other.snapshot(), "config");
    let h = e.model().h_max;
    // An attached claw at 50 H.
    let mut s = good.clone();
    s.sim.u[2] = 50.0 * h;
    rejects(&e, &s, "branch");
    // Sliding off its switch.
    let mut s = good.clone();
    s.sim.mode = Mode::Sliding(Level::Zero);
    s.sim.u[2] = -0.5 * h;
    rejects(&e, &s, "sliding");
    // An infinite last break, a break in the future.
    let mut s = good.clone();
    s.last_break = Some(f64::INFINITY);
    rejects(&e, &s, "last break");
    // A beat counter that wrapped (or ran past the horizon).
    let mut s = good.clone();
    s.beat = u64::MAX;
    rejects(&e, &s, "beat");
    // An unreset env with a time.
    let mut s = good.clone();
    s.phase = Phase::NeedsReset;
    rejects(&e, &s, "before any reset");
    // The wave-drag flag must match the speed.
    let mut s = good;
    s.sim.u[1] = 3.0 * e.model().params.c_min;
    s.sim.fast = false;
    rejects(&e, &s, "xdot");
}

fn running_env_with(task: &str, pairs: &[(&str, toml::Value)]) -> Env {
    let mut e = Env::new(cfg(task, pairs)).unwrap();
    e.reset(Some(3), &StartState::default()).unwrap();
    e.step([0.4, 0.1]).unwrap();
    e
}

#[test]
fn states_an_env_produces_always_restore() {
    // Every state along episodes of both tasks (including ended ones, budget overruns and
    // take-offs) passes the checks: they reject only what an env could not have produced.
    for task in ["takeoff", "skim"] {
        for (seed, a) in [
            (1u64, [1.0, 1.0]),
            (2, [0.2, -0.5]),
            (3, [-1.0, 1.0]),
            (4, [0.9, 0.3]),
        ] {
            let mut e = Env::new(cfg(task, &[("horizon", 60.into())])).unwrap();
            let fresh = Env::new(cfg(task, &[("horizon", 60.into())])).unwrap();
            fresh.check_snapshot(&e.snapshot()).unwrap();
            every_state_restores(&mut e, &fresh, task, seed, a);
        }
    }
}

/// Runs `e` from a reset with `seed` to the end of its episode with the action `a`, checking
/// that every state on the way, the reset's and the last included, restores into `fresh`.
fn every_state_restores(e: &mut Env, fresh: &Env, what: &str, seed: u64, a: [f64; 2]) {
    let check = |e: &Env| {
        if let Err(why) = fresh.check_snapshot(&e.snapshot()) {
            panic!("{what} seed {seed}: {why}");
        }
    };
    e.reset(Some(seed), &StartState::default()).unwrap();
    loop {
        check(e);
        let r = e.step(a).unwrap();
        if r.terminated || r.truncated {
            check(e);
            break;
        }
    }
}

/// Issue 23.8: restored states beyond what reset and step can reach (a ẏ or x near the largest
/// double, a wingbeat's work of 1e308) were accepted; the next step then truncated or lost the
/// distance reward to rounding.
#[test]
fn states_beyond_reach_are_refused() {
    let e = running_env("takeoff");
    let good = e.snapshot();
    for (i, v, name) in [
        (3, 1e300, "ydot"),
        (3, -1e300, "ydot"),
        (1, -1e300, "xdot"),
        (0, 1.7e308, "x"),
        (2, 1e200, "y"),
        (4, 1e308, "work"),
    ] {
        let mut s = good.clone();
        s.sim.u[i] = v;
        rejects(&e, &s, &format!("{name} = "));
        rejects(&e, &s, "what reset and step can reach");
    }
    // The bound on x, written out independently of the code that computes it: the start's 1000 m
    // plus the most 100 c_min and the largest wing force can add by t.
    let m = e.model();
    let a = &e.config().action;
    let wing = a.force_max.max(a.q_max * (1.0 + a.p_max * a.p_max).sqrt()) * m.weight;
    let t = good.sim.t;
    let run = (100.0 * m.params.c_min + wing / m.params.mass * t) * t;
    for (factor, ok) in [(0.999, true), (1.001, false)] {
        for sign in [1.0, -1.0] {
            let mut s = good.clone();
            s.sim.u[0] = sign * (1000.0 + factor * run);
            assert_eq!(
                e.check_snapshot(&s).is_ok(),
                ok,
                "x = ±(1000 m + {factor} x run)"
            );
        }
    }
    // The bound on ẏ, on a level with ripples: 100 (2πfH), plus what the wing, gravity and F can
    // add, plus the largest kick (8.57 standard deviations, the Box–Muller radius at 2⁻⁵³) per
    // wingbeat.
    let rippled = running_env_with(
        "takeoff",
        &[("kick_prob", 1.0.into()), ("kick_ydot", 2.0.into())],
    );
    let mut e = rippled;
    for _ in 0..4 {
        e.step([0.0, 0.0]).unwrap();
    }
    let good = e.snapshot();
    let m = e.model();
    let (t, beats) = (good.sim.t, good.beat as f64);
    let ay = (wing + m.weight + m.f_max) / m.params.mass;
    let kick = 2.0 * (-2.0 * (2f64.powi(-53)).ln()).sqrt() * m.ydot_scale();
    let bound = 100.0 * m.ydot_scale() + ay * t + beats * kick;
    for (factor, ok) in [(0.999, true), (1.001, false)] {
        for sign in [1.0, -1.0] {
            let mut s = good.clone();
            s.sim.u[3] = sign * factor * bound;
            let r = e.check_snapshot(&s);
            assert_eq!(r.is_ok(), ok, "ydot = {} x bound: {r:?}", sign * factor);
        }
    }
    // At t = 0 the bounds are the explicit-start limits.
    let mut fresh = Env::new(cfg("takeoff", &[])).unwrap();
    let at = |x: f64| StartState {
        x: Some(x),
        ..Default::default()
    };
    fresh.reset(Some(0), &at(999.0)).unwrap();
    let mut s = fresh.snapshot();
    fresh.check_snapshot(&s).unwrap();
    s.sim.u[0] = 1000.01;
    rejects(&fresh, &s, "x = ");
}

/// The published byte offsets are where the encoder writes each field.
#[test]
fn snapshot_offsets_are_the_layout() {
    use skimmer::env::snapshot::{at, LEN};
    let e = running_env_with("takeoff", &[("obs_delay", 1.into())]);
    let s = e.snapshot();
    let b = s.to_bytes();
    assert_eq!(b.len(), LEN);
    let f64_at = |i: usize| f64::from_le_bytes(b[i..i + 8].try_into().unwrap());
    let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap());
    assert_eq!(u64_at(at::FINGERPRINT), s.fingerprint);
    assert_eq!(f64_at(at::T), s.sim.t);
    for i in 0..5 {
        assert_eq!(f64_at(at::U + 8 * i), s.sim.u[i]);
    }
    assert_eq!(f64_at(at::H), s.sim.h);
    assert_eq!(f64_at(at::H_STRETCH), s.sim.h_stretch[0]);
    assert_eq!(f64_at(at::H_STRETCH + 8), s.sim.h_stretch[1]);
    assert_eq!(b[at::FAST], s.sim.fast as u8);
    assert_eq!(u64_at(at::BEAT), s.beat);
    assert_eq!(b[at::PHASE], 1);
    assert_eq!(
        f64_at(at::LAST_BREAK).to_bits(),
        s.last_break.unwrap_or(f64::NAN).to_bits()
    );
    assert_eq!(b[at::RNG_SEED..at::RNG_SEED + 32], s.rng.get_seed());
    assert_eq!(u64_at(at::RNG_STREAM), s.rng.get_stream());
    for i in 0..3 {
        assert_eq!(f64_at(at::FACTORS + 8 * i), s.factors[i]);
    }
    assert_eq!(f64_at(at::PREV_Q), s.prev_q);
    for i in 0..4 {
        let o = f32::from_le_bytes(b[at::PREV_OBS + 4 * i..][..4].try_into().unwrap());
        assert_eq!(o, s.prev_obs[i]);
    }
    assert_eq!(at::PREV_OBS + 16, LEN);
}

/// Issue 23.8: a delayed level handed out a restored last observation such as
/// [99, -99, 55, 0.5]. It is the measurement of the current state, so it must be one.
#[test]
fn a_restored_last_observation_is_a_measurement() {
    let delayed = running_env_with("takeoff", &[("obs_delay", 1.into())]);
    let good = delayed.snapshot();
    delayed.check_snapshot(&good).unwrap();
    let mut s = good.clone();
    s.prev_obs = [99.0, -99.0, 55.0, 0.5];
    rejects(&delayed, &s, "contact flag");
    let mut s = good.clone();
    s.prev_obs[0] += 0.01;
    rejects(&delayed, &s, "not a measurement");
    let mut s = good.clone();
    s.prev_obs[3] = 1.0 - s.prev_obs[3];
    rejects(&delayed, &s, "not a measurement");
    // With noise, within the largest draw of it (0.1 x 8.57) and not beyond.
    let noisy = running_env_with(
        "takeoff",
        &[("obs_delay", 1.into()), ("obs_noise", 0.1.into())],
    );
    let truth = skimmer::env::observation(noisy.model(), noisy.state());
    for (gap, ok) in [(0.8, true), (-0.8, true), (0.9, false), (-0.9, false)] {
        let mut s = noisy.snapshot();
        s.prev_obs = truth;
        s.prev_obs[1] += gap;
        assert_eq!(noisy.check_snapshot(&s).is_ok(), ok, "a gap of {gap}");
    }
    // Hidden velocities are 0 on a partial level, delayed or not.
    for delay in [0, 1] {
        let partial = running_env_with(
            "takeoff",
            &[("partial", true.into()), ("obs_delay", delay.into())],
        );
        let mut s = partial.snapshot();
        partial.check_snapshot(&s).unwrap();
        s.prev_obs[2] = 0.5;
        rejects(&partial, &s, "hides");
    }
    // Without a delay the last observation is never handed out: only its flag is checked.
    let plain = running_env("takeoff");
    let mut s = plain.snapshot();
    s.prev_obs[0] += 0.01;
    plain.check_snapshot(&s).unwrap();
    s.prev_obs[3] = 0.5;
    rejects(&plain, &s, "contact flag");
}

/// Every state along seeded episodes of every level restores: the level checks (delay, noise,
/// partial observation, ripples, domain factors) reject only what an env could not produce.
#[test]
fn states_of_every_level_restore() {
    for spec in skimmer::env::env_specs() {
        let horizon = ("horizon", toml::Value::from(40));
        let load = || {
            let mut over = toml::Table::new();
            over.insert(horizon.0.into(), horizon.1.clone());
            Env::new(TaskConfig::load(spec.name, None, &over).unwrap()).unwrap()
        };
        let (mut e, fresh) = (load(), load());
        for (seed, a) in [(1u64, [1.0, 1.0]), (2, [0.2, -0.5]), (3, [0.9, 0.3])] {
            every_state_restores(&mut e, &fresh, spec.name, seed, a);
        }
    }
}

#[test]
fn levels_load() {
    for spec in skimmer::env::env_specs() {
        let cfg = TaskConfig::load(spec.name, None, &toml::Table::new()).unwrap();
        assert_eq!(cfg.task.name(), spec.task.name);
    }
}

/// Issue 23.11: `config_path = "/dev/zero"` (or `/dev/urandom`, or a huge file) was read until
/// memory ran out; the read now stops past `MAX_CONFIG_BYTES` with an error saying so.
#[test]
fn config_files_are_read_to_a_bound() {
    let big = std::env::temp_dir().join(format!("skimmer-big-{}.toml", std::process::id()));
    std::fs::write(&big, "# padding\n".repeat(200_000)).unwrap(); // 2 MB of valid TOML
    let mut paths = vec![big.clone()];
    for dev in ["/dev/zero", "/dev/urandom"] {
        if std::path::Path::new(dev).exists() {
            paths.push(dev.into());
        }
    }
    for path in &paths {
        let e = TaskConfig::load("takeoff", Some(path), &toml::Table::new())
            .err()
            .unwrap_or_else(|| panic!("{} was accepted", path.display()));
        assert!(
            matches!(e, ConfigError::Io { .. })
                && e.to_string().contains("larger than 1048576 bytes"),
            "{}: {e}",
            path.display()
        );
    }
    std::fs::remove_file(&big).unwrap();
    // a task file of the usual size is still read
    let ok = std::env::temp_dir().join(format!("skimmer-ok-{}.toml", std::process::id()));
    std::fs::write(&ok, skimmer::env::task_info("takeoff").unwrap().toml).unwrap();
    assert!(TaskConfig::load("takeoff", Some(&ok), &toml::Table::new()).is_ok());
    std::fs::remove_file(&ok).unwrap();
}

/// A [`skimmer::pool::Stop`] that says stop from its `after`-th question on, counting them.
struct StopAfter {
    after: usize,
    asked: std::sync::atomic::AtomicUsize,
}

impl StopAfter {
    fn new(after: usize) -> Self {
        StopAfter {
            after,
            asked: 0.into(),
        }
    }
    fn asked(&self) -> usize {
        self.asked.load(std::sync::atomic::Ordering::SeqCst)
    }
}

impl skimmer::pool::Stop for StopAfter {
    fn stop(&self) -> bool {
        self.asked.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 >= self.after
    }
}

/// Issue 23.5: a long step (1 Hz wingbeats at rtol 1e-14: tens of thousands of integrator
/// steps) is asked whether to stop every POLL_STEPS steps; a stop leaves the env as it was, its
/// random stream and rate-limit memory included, so the step can be retried.
#[test]
fn a_long_step_stops_when_asked_and_changes_nothing() {
    let slow = [
        ("frequency", toml::Value::from(1.0)),
        ("rtol", 1e-14.into()),
        ("q_noise", 0.2.into()),
        ("q_rate_max", 0.5.into()),
    ];
    let mut e = Env::new(cfg("takeoff", &slow)).unwrap();
    e.reset(Some(5), &StartState::default()).unwrap();
    e.step([0.2, 0.0]).unwrap();
    let before = e.snapshot();
    let mut twin = e.clone();
    let stop = StopAfter::new(3);
    let err = e.step_until([1.0, 0.5], &stop).unwrap_err();
    assert_eq!(err, SimError::Interrupted);
    assert_eq!(stop.asked(), 3);
    assert_eq!(e.snapshot(), before);
    // Retried, the step is the one an uninterrupted env takes.
    let again = e.step([1.0, 0.5]).unwrap();
    let plain = twin.step([1.0, 0.5]).unwrap();
    assert_eq!(format!("{again:?}"), format!("{plain:?}"));
    assert!(again.info.stats.steps > 3 * skimmer::integrate::POLL_STEPS);
    // An ordinary wingbeat takes far fewer steps than a poll needs: it is never asked.
    let mut fast = running_env("takeoff");
    let never = StopAfter::new(1);
    fast.step_until([1.0, 0.5], &never).unwrap();
    assert_eq!(never.asked(), 0);
}

/// A batch is asked before each env's step; a stop anywhere leaves every env as it was.
#[test]
fn a_batch_step_stops_when_asked_and_changes_no_env() {
    for threads in [1, 2] {
        let mut b =
            BatchEnv::new(cfg("takeoff", &[]), 16, Some(threads), AutoReset::NextStep).unwrap();
        b.reset(Some(1), None).unwrap();
        b.step(&[0.5; 32]).unwrap();
        let snaps =
            |b: &BatchEnv| -> Vec<EnvSnapshot> { b.envs().iter().map(|e| e.snapshot()).collect() };
        let before = snaps(&b);
        let records = format!("{:?}", b.records());
        let stop = StopAfter::new(9);
        assert_eq!(b.step_until(&[1.0; 32], &stop), Err(SimError::Interrupted));
        assert!(stop.asked() >= 9);
        assert_eq!(snaps(&b), before);
        assert_eq!(format!("{:?}", b.records()), records);
        b.step_until(&[1.0; 32], &skimmer::pool::Never).unwrap();
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 24's table: each mutation that once passed every test fails one of these.

/// The ranges docs/reliability.md publishes for the physics are the code's, and each bound is
/// where the code starts refusing (the σ bound loosened 1 → 1e6 passed every test once).
#[test]
fn the_documented_physics_ranges_are_where_the_code_refuses() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/reliability.md");
    let text = std::fs::read_to_string(path).unwrap();
    let mut documented = std::collections::HashMap::new();
    let mut in_physics = false;
    for line in text.lines() {
        if line.starts_with("| physics (SI) |") {
            in_physics = true;
        } else if !line.starts_with("| |") {
            in_physics = false;
        }
        if !in_physics {
            continue;
        }
        let cells: Vec<&str> = line.split('|').collect();
        let (keys, ranges): (Vec<&str>, Vec<&str>) =
            (cells[2].split(';').collect(), cells[3].split(';').collect());
        assert_eq!(keys.len(), ranges.len(), "{line}");
        for (k, r) in keys.iter().zip(ranges) {
            let Some(inner) = r.split('[').nth(1).and_then(|s| s.split(']').next()) else {
                continue; // n_legs: "2 or 4"
            };
            let (lo, hi) = inner.split_once(',').unwrap();
            let bounds: (f64, f64) = (lo.trim().parse().unwrap(), hi.trim().parse().unwrap());
            for key in k.split(',') {
                documented.insert(key.trim().to_string(), bounds);
            }
        }
    }
    for (key, lo, hi) in skimmer::model::params::RANGES {
        assert_eq!(
            documented.get(key),
            Some(&(lo, hi)),
            "{key}: docs against code"
        );
        let refused = |v: f64| TaskConfig::builtin("takeoff", &over(&[(key, v.into())])).is_err();
        assert!(refused(hi * (1.0 + 1e-9)), "{key} above {hi}");
        assert!(
            refused(if lo > 0.0 { lo * (1.0 - 1e-9) } else { -1e-12 }),
            "{key} below {lo}"
        );
    }
    assert_eq!(documented.len(), skimmer::model::params::RANGES.len());
}

/// A level's [domain] scales σ, r and the mass of each episode by its drawn factors, each
/// within its spread (the mass factor once went missing and no test saw it).
#[test]
fn domain_randomization_scales_sigma_r_and_mass() {
    let spreads = [
        ("sigma_spread", toml::Value::from(0.2)),
        ("r_spread", 0.3.into()),
        ("mass_spread", 0.4.into()),
    ];
    let mut e = Env::new(cfg("takeoff", &spreads)).unwrap();
    let base = e.config().physics.clone();
    let mut wide = [false; 3];
    for seed in 0..64 {
        e.reset(Some(seed), &StartState::default()).unwrap();
        let f = e.snapshot().factors;
        let p = &e.model().params;
        assert_eq!(p.sigma, base.sigma * f[0]);
        assert_eq!(p.r, (base.r * f[1]).clamp(0.0, 1.0));
        assert_eq!(p.mass, base.mass * f[2]);
        assert_eq!(e.model().weight, p.mass * p.gravity);
        for (i, s) in [0.2, 0.3, 0.4].into_iter().enumerate() {
            assert!((f[i] - 1.0).abs() <= s, "factor {i} = {}", f[i]);
            wide[i] |= (f[i] - 1.0).abs() > 0.5 * s;
        }
    }
    assert_eq!(wide, [true; 3], "64 episodes should span each spread");
}

/// A ripple kick changes ẏ by kick_ydot · N(0, 1) · 2πfH at the wingbeat's start: the kicked
/// env steps as an unkicked one started with that ẏ (a kick 3× too strong passed every test).
#[test]
fn a_ripple_kick_is_its_documented_size() {
    use rand::Rng;
    let ripples = [
        ("kick_prob", toml::Value::from(1.0)),
        ("kick_ydot", 0.5.into()),
    ];
    for seed in 0..8u64 {
        let mut kicked = Env::new(cfg("skim", &ripples)).unwrap();
        kicked.reset(Some(seed), &StartState::default()).unwrap();
        let start = *kicked.state();
        // The kick the step will draw: its probability test, then the normal (the env's stream).
        let mut rng = kicked.snapshot().rng;
        assert!(rng.random::<f64>() < 1.0);
        let k = 0.5 * skimmer::env::variation::normal(&mut rng);
        let m = kicked.model().clone();
        let mut plain = Env::new(cfg("skim", &[])).unwrap();
        plain
            .reset(
                Some(seed),
                &StartState {
                    y: Some(start.u[2]),
                    ydot: Some(start.u[3] + k * m.ydot_scale()),
                    xdot: Some(start.u[1]),
                    x: Some(start.u[0]),
                },
            )
            .unwrap();
        let (a, b) = (
            kicked.step([0.2, 0.1]).unwrap(),
            plain.step([0.2, 0.1]).unwrap(),
        );
        assert!(k.abs() > 1e-3, "seed {seed}: kick {k}");
        for (name, va, vb, scale) in [
            ("y", a.info.y, b.info.y, m.h_max),
            ("ydot", a.info.ydot, b.info.ydot, m.ydot_scale()),
        ] {
            assert!(
                (va - vb).abs() <= 1e-6 * scale,
                "seed {seed}: {name} {va} against {vb}"
            );
        }
    }
}

/// The snapshot check refuses an out-of-range last command and observation, and events in the
/// future (both once passed every test).
#[test]
fn last_command_observation_and_future_events_are_checked() {
    let e = running_env("takeoff");
    let good = e.snapshot();
    let q_max = e.config().action.q_max;
    for q in [-0.1, q_max * 1.001, f64::NAN] {
        let mut s = good.clone();
        s.prev_q = q;
        rejects(&e, &s, "last command or observation");
    }
    for v in [100.5f32, -100.5, f32::NAN] {
        let mut s = good.clone();
        s.prev_obs[1] = v;
        rejects(&e, &s, "last command or observation");
    }
    let period = e.model().period();
    for (which, dt) in [(0, period), (0, 1e-9), (1, period), (1, 1e-9)] {
        let mut s = good.clone();
        let future = Some(s.sim.t + dt);
        if which == 0 {
            s.last_break = future;
            rejects(&e, &s, "last break");
        } else {
            s.last_reattach = future;
            rejects(&e, &s, "last re-attachment");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 24.4: guarantees of docs/reliability.md that had weak tests or none.

/// What docs/reliability.md's table of ranges says of a key.
#[derive(Debug, Clone, PartialEq)]
enum Documented {
    /// `[lo, hi]`, `(lo, hi]`, ...: the flags say whether each end is included.
    Interval(f64, bool, f64, bool),
    /// `2 or 4`: these values and no others.
    OneOf(Vec<f64>),
    /// Anything else (the start ranges: `tests/hardening.rs` checks them on their own).
    Other(String),
}

fn parse_documented(range: &str) -> Documented {
    let r = range.trim().replace('−', "-");
    let open = r.find(['[', '(']);
    let close = r.find([']', ')']);
    if let (Some(a), Some(b)) = (open, close) {
        let inner = &r[a + 1..b];
        if let Some((lo, hi)) = inner.split_once(',') {
            if let (Ok(lo), Ok(hi)) = (lo.trim().parse(), hi.trim().parse()) {
                return Documented::Interval(lo, &r[a..=a] == "[", hi, &r[b..=b] == "]");
            }
        }
    }
    let words: Vec<&str> = r.split(" or ").collect();
    if let Ok(values) = words.iter().map(|w| w.trim().parse()).collect() {
        return Documented::OneOf(values);
    }
    Documented::Other(r)
}

/// The config rows of the table under "## The ranges" of docs/reliability.md (not those of the
/// reset options and the science calls): each key (or key pattern: a `*_suffix`, or the plural
/// words `bonuses`, `costs`, `penalties`) with what it documents.
fn documented_ranges() -> Vec<(String, Documented)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/reliability.md");
    let text = std::fs::read_to_string(path).unwrap();
    let table = text
        .split("## The ranges")
        .nth(1)
        .expect("a section `## The ranges`");
    let (mut out, mut what) = (Vec::new(), String::new());
    for line in table.lines().skip_while(|l| !l.starts_with('|')) {
        if !line.starts_with('|') {
            break;
        }
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells[1] == "what" || cells[1].starts_with("---") {
            continue;
        }
        if !cells[1].is_empty() {
            what = cells[1].to_string();
        }
        if what.starts_with("explicit starts") || what == "science calls" {
            continue;
        }
        let (keys, ranges): (Vec<&str>, Vec<&str>) =
            (cells[2].split(';').collect(), cells[3].split(';').collect());
        assert_eq!(keys.len(), ranges.len(), "a key group per range: {line}");
        for (group, range) in keys.iter().zip(ranges) {
            for key in group.split(',') {
                out.push((key.trim().to_string(), parse_documented(range)));
            }
        }
    }
    out
}

/// What the table says of `key`: its own row, else a pattern that matches it.
fn documented_for<'a>(table: &'a [(String, Documented)], key: &str) -> Option<&'a Documented> {
    let matches = |pattern: &str| match pattern {
        "bonuses" => key.ends_with("_bonus"),
        "costs" => key.ends_with("_cost"),
        "penalties" => key.ends_with("_penalty"),
        p => p
            .strip_prefix('*')
            .map_or(p == key, |suffix| key.ends_with(suffix)),
    };
    table
        .iter()
        .find(|(k, _)| k == key)
        .or_else(|| table.iter().find(|(k, _)| matches(k)))
        .map(|(_, d)| d)
}

/// Issue 24.4: "every config value has a finite range" sampled 11 keys and never compared the
/// table with the code. Every numeric key of every section of both tasks' resolved configs
/// (physics, solver, action, the task's own, and the four level sections) has a row in the
/// table, its range is finite, the code accepts each documented end and refuses just past it;
/// every row of the config sections names a key that exists. (This found `success_beats`
/// accepted above its documented 10⁷: `Takeoff::validate_keys` checked only `> 0`.)
#[test]
fn every_config_key_has_a_finite_documented_range_the_code_enforces() {
    let table = documented_ranges();
    // Keys whose documented end is reachable only with a companion setting (q_min = 100 needs
    // q_max >= 100, a capillary length of 1e-5 m needs r_claw < 2e-5 m).
    let companion = |key: &str| -> Vec<(&'static str, toml::Value)> {
        match key {
            "q_min" => vec![("action.q_max", 100.0.into())],
            "p_min" => vec![("action.p_max", 100.0.into())],
            "capillary_length" => vec![("physics.r_claw", 1e-7.into())],
            _ => vec![],
        }
    };
    let mut seen = std::collections::HashSet::new();
    for task in ["takeoff", "skim"] {
        let accepted = |dotted: &str, v: toml::Value, with: &[(&str, toml::Value)]| {
            let mut pairs = with.to_vec();
            pairs.push((dotted, v.clone()));
            TaskConfig::builtin(task, &over(&pairs)).map_err(|e| format!("{dotted} = {v}: {e}"))
        };
        for (section, keys) in cfg(task, &[]).to_table() {
            let Some(keys) = keys.as_table() else {
                continue; // task = "..."
            };
            for (key, value) in keys {
                let dotted = format!("{section}.{key}");
                let doc = documented_for(&table, key);
                match value {
                    toml::Value::Boolean(_) | toml::Value::String(_) => continue, // no range
                    toml::Value::Array(_) => {
                        // start_y, start_ydot, start_xdot: their own row (and test below).
                        assert!(doc.is_some(), "{dotted} is not documented");
                        seen.insert(key.clone());
                        continue;
                    }
                    _ => {}
                }
                seen.insert(key.clone());
                let int = value.is_integer();
                let val = |x: f64| -> toml::Value {
                    if int {
                        (x as i64).into()
                    } else {
                        x.into()
                    }
                };
                let with = companion(key);
                let ok = |x: f64| accepted(&dotted, val(x), &with);
                let refused = |x: f64| {
                    assert!(
                        ok(x).is_err(),
                        "{task}: {dotted} = {x} is accepted, but the docs say {doc:?}"
                    );
                };
                match doc {
                    Some(Documented::Interval(lo, lo_in, hi, hi_in)) => {
                        assert!(lo.is_finite() && hi.is_finite() && lo < hi, "{dotted}");
                        let (below, above) = if int {
                            (lo - 1.0, hi + 1.0)
                        } else {
                            (
                                if *lo > 0.0 {
                                    lo * (1.0 - 1e-9)
                                } else {
                                    lo - 1e-12
                                },
                                hi * (1.0 + 1e-9),
                            )
                        };
                        for (end, included, past) in [(*lo, *lo_in, below), (*hi, *hi_in, above)] {
                            if included {
                                ok(end).unwrap();
                            } else {
                                refused(end);
                            }
                            refused(past);
                        }
                        if !int {
                            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                                refused(bad);
                            }
                        }
                    }
                    Some(Documented::OneOf(values)) => {
                        for v in values {
                            ok(*v).unwrap();
                        }
                        let (lo, hi) = (values[0], values[values.len() - 1]);
                        for v in (lo as i64 - 1..=hi as i64 + 2).map(|v| v as f64) {
                            if !values.contains(&v) && v >= 0.0 {
                                refused(v);
                            }
                        }
                    }
                    other => panic!("{task}: {dotted} has no finite documented range: {other:?}"),
                }
            }
        }
    }
    // No row names a key the configs lack.
    for (k, _) in &table {
        let hit = seen.contains(k.as_str())
            || seen.iter().any(|s| {
                documented_for(&[(k.clone(), Documented::Other(String::new()))], s).is_some()
            });
        assert!(
            hit,
            "docs/reliability.md documents `{k}`, which no config has"
        );
    }
}

/// Issue 24.4: the start ranges' lower bound and `start_xdot` were never tried at their edges.
/// y = rest + H·U(start_y) must lie in [-100 H, H] (100 H wetted) and the speeds within 100 of
/// their scales: a range reaching past an end is refused when the config is made, one reaching
/// exactly to it is accepted and its episodes start there (both tasks, both readings, wetted
/// both ways).
#[test]
fn start_ranges_are_refused_past_their_edges_and_start_at_them() {
    let range = |a: f64, b: f64| toml::Value::Array(vec![a.into(), b.into()]);
    for task in ["takeoff", "skim"] {
        for meniscus in ["literal", "symmetric"] {
            for wetted in [false, true] {
                let physics = [("meniscus", meniscus.into()), ("wetted", wetted.into())];
                let make = |key: &str, a: f64, b: f64| {
                    let mut pairs = physics.to_vec();
                    pairs.push((key, range(a, b)));
                    TaskConfig::builtin(task, &over(&pairs))
                };
                let m = Env::new(cfg(task, &physics)).unwrap().model().clone();
                let (h, rest) = (m.h_max, m.rest_height());
                let top = if wetted { 100.0 * h } else { h };
                let (lo, hi) = ((-100.0 * h - rest) / h, (top - rest) / h);
                let what = format!("{task}, {meniscus}, wetted {wetted}");
                // Each end is accepted; a range a hair inside it (1e-9 of its unit) starts there.
                for (key, end, inward, want) in [
                    ("start_y", lo, 1.0, -100.0 * h),
                    ("start_y", hi, -1.0, top),
                    ("start_ydot", -100.0, 1.0, -100.0 * m.ydot_scale()),
                    ("start_ydot", 100.0, -1.0, 100.0 * m.ydot_scale()),
                    ("start_xdot", -100.0, 1.0, -100.0 * m.params.c_min),
                    ("start_xdot", 100.0, -1.0, 100.0 * m.params.c_min),
                ] {
                    // An end of start_y in units of H may land an ulp past its limit in metres,
                    // and is then refused (an_accepted_start_range_end_starts_to_the_last_bit).
                    let y_end = rest + h * end;
                    let beyond = key == "start_y" && !(-100.0 * h..=top).contains(&y_end);
                    if !beyond {
                        make(key, end, end).unwrap_or_else(|e| panic!("{what}: {key}: {e}"));
                    }
                    let a = end + inward * 1e-9;
                    let mut e = Env::new(make(key, a, a).unwrap()).unwrap();
                    e.reset(Some(1), &StartState::default())
                        .unwrap_or_else(|err| panic!("{what}: {key} = [{a}, {a}]: {err}"));
                    let got = match key {
                        "start_y" => e.state().u[2],
                        "start_ydot" => e.state().u[3],
                        _ => e.state().u[1],
                    };
                    assert!(
                        (got - want).abs() <= 1e-8 * want.abs(),
                        "{what}: {key}: {got} against {want}"
                    );
                }
                let past = 1e-6;
                for (key, a, b) in [
                    ("start_y", lo - past, 0.0),
                    ("start_y", 0.0, hi + past),
                    ("start_y", lo - 1.0, hi + 1.0),
                    ("start_ydot", -100.0 - past, 0.0),
                    ("start_ydot", 0.0, 100.0 + past),
                    ("start_xdot", -100.0 - past, 0.0),
                    ("start_xdot", 0.0, 100.0 + past),
                    ("start_xdot", 0.5, 0.2),
                    ("start_xdot", f64::NAN, 0.0),
                    ("start_ydot", 0.0, f64::INFINITY),
                ] {
                    let e = make(key, a, b).expect_err(&format!("{what}: {key} = [{a}, {b}]"));
                    assert!(e.to_string().contains(key), "{what}: {e}");
                }
            }
        }
    }
}

/// Issue 24.4, a finding: with the symmetric reading, `start_y = [lo, lo]` at the lower end the
/// config accepted (lo = (-100 H - rest) / H, in units of H) started at rest + H·lo, which
/// rounds to 1 ulp below -100 H, and every reset was refused ("start y = -0.025960255302419803
/// is outside [-2.59602553024198e-2, ...]"). The check now takes the ends as a reset computes
/// them: an end whose start lands below -100 H is refused at make, and every end it accepts
/// starts. Tried at the ends a few ulps around the limit, both readings, both tasks.
#[test]
fn an_accepted_start_range_end_starts_to_the_last_bit() {
    for task in ["takeoff", "skim"] {
        for meniscus in ["literal", "symmetric"] {
            let mut pairs = vec![("meniscus", toml::Value::from(meniscus))];
            let m = Env::new(cfg(task, &pairs)).unwrap().model().clone();
            let limit = (-100.0 * m.h_max - m.rest_height()) / m.h_max;
            let (mut accepted, mut refused) = (0, 0);
            let mut u = limit;
            for _ in 0..3 {
                u = u.next_down();
            }
            for _ in 0..7 {
                pairs.truncate(1);
                pairs.push(("start_y", toml::Value::Array(vec![u.into(), u.into()])));
                match TaskConfig::builtin(task, &over(&pairs)).and_then(Env::new) {
                    Ok(mut e) => {
                        accepted += 1;
                        e.reset(Some(1), &StartState::default())
                            .unwrap_or_else(|err| panic!("{task} {meniscus} u = {u:e}: {err}"));
                        assert!(e.state().u[Y] >= -100.0 * m.h_max);
                    }
                    Err(err) => {
                        refused += 1;
                        assert!(err.to_string().contains("start_y"), "{err}");
                    }
                }
                u = u.next_up();
            }
            assert!(
                accepted > 0 && refused > 0,
                "{task} {meniscus}: the limit is inside the 7 ends"
            );
        }
    }
}

/// Issue 24.4: a ripple kicks only an attached claw ("a vertical kick while attached"). On the
/// water a step draws from the env's stream and depends on it; in the air it draws nothing and
/// two envs whose streams differ step alike.
#[test]
fn ripples_kick_only_an_attached_claw() {
    let ripples = [
        ("kick_prob", toml::Value::from(1.0)),
        ("kick_ydot", 0.5.into()),
    ];
    let mut e = Env::new(cfg("takeoff", &ripples)).unwrap();
    e.reset(Some(4), &StartState::default()).unwrap();
    let (mut on_water, mut in_air) = (None, None);
    for _ in 0..100 {
        if e.state().attached() {
            on_water.get_or_insert(e.snapshot());
        } else {
            in_air = Some(e.snapshot());
            break;
        }
        let r = e.step([1.0, -1.0]).unwrap();
        assert!(!r.terminated && !r.truncated);
    }
    for (s, attached) in [
        (on_water.unwrap(), true),
        (in_air.expect("a take-off"), false),
    ] {
        let mut other = s.clone();
        other.rng.set_word_pos(s.rng.get_word_pos() + 4096); // another stretch of the stream
        let step = |s: &EnvSnapshot| {
            let mut e = Env::new(cfg("takeoff", &ripples)).unwrap();
            e.restore(s).unwrap();
            let r = e.step([0.3, 0.0]).unwrap();
            (r, e.snapshot().rng.get_word_pos() - s.rng.get_word_pos())
        };
        let ((a, drawn), (b, _)) = (step(&s), step(&other));
        if attached {
            assert!(drawn > 0, "an attached claw's step drew nothing");
            assert_ne!(
                a.info.ydot, b.info.ydot,
                "the kick did not depend on the stream"
            );
        } else {
            assert_eq!(drawn, 0, "an airborne claw's step drew from the stream");
            assert_eq!(
                format!("{a:?}"),
                format!("{b:?}"),
                "an airborne claw was kicked"
            );
        }
    }
}

/// Issue 24.4: `[actuation]` noise scales q and p each by its own draw, q·max(0, 1 +
/// q_noise·N(0, 1)) and p·max(0, 1 + p_noise·N(0, 1)), then caps the force again; p's noise was
/// never checked (the level test looks at q only, and both levels use one value for both).
#[test]
fn actuation_noise_scales_q_and_p_by_their_own_draws() {
    use skimmer::env::variation::normal;
    let shaky = [("q_noise", toml::Value::from(0.1)), ("p_noise", 0.3.into())];
    let mut e = Env::new(cfg("takeoff", &shaky)).unwrap();
    let force_max = e.config().action.force_max;
    let (mut moved, mut capped) = (0, 0);
    for seed in 0..4 {
        e.reset(Some(seed), &StartState::default()).unwrap();
        for k in 0..30 {
            let action = [0.5 * (k as f64 * 0.7).sin(), 0.8 * (k as f64 * 0.3).cos()];
            let (q0, p0) = e.action_to_qp(action).unwrap();
            let mut rng = e.snapshot().rng;
            let (nq, np) = (normal(&mut rng), normal(&mut rng));
            let p = p0 * (1.0 + 0.3 * np).max(0.0);
            let mut q = q0 * (1.0 + 0.1 * nq).max(0.0);
            if q * (1.0 + p * p).sqrt() > force_max {
                q = force_max / (1.0 + p * p).sqrt();
                capped += 1;
            }
            let r = e.step(action).unwrap();
            assert_eq!((r.info.q, r.info.p), (q, p), "seed {seed}, wingbeat {k}");
            moved += usize::from(p != p0);
            if r.terminated || r.truncated {
                break;
            }
        }
    }
    assert!(moved > 20 && capped > 0, "{moved} noisy p, {capped} capped");
}

/// Issue 24.4: a restored state's domain factors must lie within the level's spreads (all 1
/// without a `[domain]`): a state drawn under other physics is refused.
#[test]
fn domain_factors_outside_the_spreads_are_refused() {
    let plain = running_env("takeoff");
    for (i, f) in [(0, 1.1), (1, 0.9), (2, 1.0 + 1e-9), (2, f64::NAN)] {
        let mut s = plain.snapshot();
        s.factors[i] = f;
        rejects(&plain, &s, "domain factors");
    }
    let random = running_env_with(
        "takeoff",
        &[
            ("sigma_spread", 0.2.into()),
            ("r_spread", 0.2.into()),
            ("mass_spread", 0.2.into()),
        ],
    );
    let good = random.snapshot();
    for (i, f, ok) in [
        (0, 1.19, true),
        (0, 1.21, false),
        (1, 0.81, true),
        (1, 0.79, false),
        (2, 1.2, true),
        (2, 0.7, false),
    ] {
        let mut s = good.clone();
        s.factors[i] = f;
        let r = random.check_snapshot(&s);
        assert_eq!(r.is_ok(), ok, "factor {i} = {f}: {r:?}");
    }
}

/// Issue 24.4: the 2·10⁹-wingbeat work bound was untested. It counts every run of a call
/// (`lyapunov` runs two trajectories per q, of transient + beats wingbeats each, and has no
/// output to bound it otherwise). A call within the bound is accepted (cancelled beforehand
/// here, so it stops at its first wingbeat), one wingbeat more is refused before any work.
#[test]
fn a_call_of_more_than_two_billion_wingbeats_is_refused() {
    use skimmer::analysis::lyapunov_batch;
    use skimmer::sim::{check_work, MAX_WINGBEATS};
    assert_eq!(MAX_WINGBEATS, 2e9);
    check_work(1, 2_000_000_000).unwrap();
    check_work(4, 500_000_000).unwrap();
    for (runs, n) in [
        (1, 2_000_000_001),
        (4, 500_000_001),
        (usize::MAX, usize::MAX),
    ] {
        let e = check_work(runs, n).unwrap_err();
        assert!(
            matches!(e, SimError::TooLarge(_)) && e.to_string().contains("2e9"),
            "{e}"
        );
    }
    let setup = SimSetup::new(Params::default());
    let cancel = Cancel::new();
    cancel.cancel();
    for (qs, transient, beats, refused) in [
        (&[1.5][..], 0, 1_000_000_000, false),
        (&[1.5], 0, 1_000_000_001, true),
        (&[1.5], 500_000_000, 500_000_000, false),
        (&[1.5], 500_000_000, 500_000_001, true),
        (&[1.0, 2.0], 250_000_000, 250_000_000, false),
        (&[1.0, 2.0], 250_000_000, 250_000_001, true),
    ] {
        let t0 = std::time::Instant::now();
        let e =
            lyapunov_batch(&setup, qs, 0.5, transient, beats, 1e-6, Some(1), &cancel).unwrap_err();
        let want = if refused { "TooLarge" } else { "Interrupted" };
        assert!(
            format!("{e:?}").starts_with(want),
            "{} q, {transient} + {beats} wingbeats: {e:?}",
            qs.len()
        );
        assert!(t0.elapsed().as_secs_f64() < 5.0);
    }
}
