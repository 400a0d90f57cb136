//! The RL environment: determinism, bad actions, clipping and the force cap, the episode life
//! cycle, the wingbeat phase at step boundaries, the two tasks' outcomes and snapshot/restore.

use skimmer::env::{Env, Phase, StartState, StepResult, OBS_DIM};
use skimmer::integrate::{advance, Quiet};
use skimmer::model::contact::{Level, Mode};
use skimmer::model::state::{Wing, WORK};
use skimmer::{AnyTask, SimError, TaskConfig};

fn env(task: &str) -> Env {
    Env::new(TaskConfig::builtin(task, &toml::Table::new()).unwrap()).unwrap()
}

fn env_with(task: &str, pairs: &[(&str, toml::Value)]) -> Env {
    let over: toml::Table = pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    Env::new(TaskConfig::builtin(task, &over).unwrap()).unwrap()
}

/// A deterministic, varied action sequence in (and a little outside) [-1, 1]².
fn action_at(k: usize) -> [f64; 2] {
    let a = (0.37 * k as f64).sin() * 1.1;
    let b = (0.91 * k as f64 + 0.5).cos();
    [a, b]
}

/// Bit-exact fingerprint of a step result (Debug prints f64s round-trip exactly; it also
/// compares NaNs, which `==` would not).
fn fingerprint(r: &StepResult) -> String {
    let obs: Vec<u32> = r.obs.iter().map(|v| v.to_bits()).collect();
    format!(
        "{obs:?} {} {} {} {:?}",
        r.reward.to_bits(),
        r.terminated,
        r.truncated,
        r.info
    )
}

/// Runs up to `n` steps of `action_at`, stopping at the episode's end.
fn episode(e: &mut Env, n: usize) -> Vec<String> {
    let mut out = Vec::new();
    for k in 0..n {
        let r = e.step(action_at(k)).unwrap();
        out.push(fingerprint(&r));
        if r.terminated || r.truncated {
            break;
        }
    }
    out
}

/// Starts an episode (seed 0) attached at `y` H above the water line, rising at `ydot` 2πfH;
/// the rest of the start is drawn as usual.
fn reset_rising(e: &mut Env, y: f64, ydot: f64) {
    let (h, vs) = (e.model().h_max, e.model().ydot_scale());
    let start = StartState {
        y: Some(y * h),
        ydot: Some(ydot * vs),
        ..Default::default()
    };
    e.reset(Some(0), &start).unwrap();
}

fn obs_bits(o: &[f32; OBS_DIM]) -> [u32; OBS_DIM] {
    o.map(f32::to_bits)
}

#[test]
fn same_seed_same_episode_bit_for_bit() {
    for task in ["takeoff", "skim"] {
        let mut a = env(task);
        let mut b = env(task);
        let oa = a.reset(Some(12345), &StartState::default()).unwrap();
        let ob = b.reset(Some(12345), &StartState::default()).unwrap();
        assert_eq!(obs_bits(&oa), obs_bits(&ob));
        assert_eq!(a.state(), b.state());
        let ea = episode(&mut a, 100);
        let eb = episode(&mut b, 100);
        assert!(!ea.is_empty());
        assert_eq!(ea, eb, "{task}: episodes differ");
        assert_eq!(a.snapshot(), b.snapshot());
        // A second unseeded reset continues the same random stream in both.
        let oa = a.reset(None, &StartState::default()).unwrap();
        let ob = b.reset(None, &StartState::default()).unwrap();
        assert_eq!(obs_bits(&oa), obs_bits(&ob));
        assert_eq!(episode(&mut a, 100), episode(&mut b, 100));
    }
}

#[test]
fn different_seeds_different_starts() {
    let mut e = env("takeoff");
    let mut starts = Vec::new();
    for seed in 0..16u64 {
        let o = e.reset(Some(seed), &StartState::default()).unwrap();
        starts.push((e.state().u[2], e.state().u[3]));
        // The start lies in the configured ranges: y = rest + H·[0, 0.2], ydot = ±0.1·2πfH.
        let m = e.model();
        let y = e.state().u[2];
        assert!(y >= m.rest_height() && y <= m.rest_height() + 0.2 * m.h_max);
        assert!(e.state().u[3].abs() <= 0.1 * m.ydot_scale());
        assert_eq!(o[3], 1.0, "starts attached");
        assert_eq!(e.state().t, 0.0);
    }
    for i in 0..starts.len() {
        for j in 0..i {
            assert_ne!(starts[i], starts[j], "seeds {i} and {j} start alike");
        }
    }
    // An unseeded reset moves on in the stream.
    e.reset(Some(3), &StartState::default()).unwrap();
    let first = *e.state();
    e.reset(None, &StartState::default()).unwrap();
    assert_ne!(e.state().u, first.u);
}

#[test]
fn explicit_start_state() {
    let mut e = env("skim");
    let h = e.model().h_max;
    let o = e
        .reset(
            Some(1),
            &StartState {
                y: Some(-h),
                ydot: Some(0.0),
                xdot: Some(0.0),
                x: Some(0.0),
            },
        )
        .unwrap();
    assert_eq!(o, [-1.0, 0.0, 0.0, 1.0]);
    // Above the meniscus height: an error that leaves the env as it was.
    let before = e.snapshot();
    let err = e.reset(
        Some(2),
        &StartState {
            y: Some(1.5 * h),
            ..Default::default()
        },
    );
    assert!(matches!(err, Err(SimError::Input(_))), "{err:?}");
    assert_eq!(e.snapshot(), before);
    let err = e.reset(
        Some(2),
        &StartState {
            ydot: Some(f64::NAN),
            ..Default::default()
        },
    );
    assert!(err.is_err());
    assert_eq!(e.snapshot(), before);
}

#[test]
fn non_finite_action_is_an_error_and_changes_nothing() {
    let mut e = env("takeoff");
    e.reset(Some(7), &StartState::default()).unwrap();
    for k in 0..5 {
        e.step(action_at(k)).unwrap();
    }
    let mut twin = e.clone();
    let state = *e.state();
    let snap = e.snapshot();
    for bad in [
        [f64::NAN, 0.0],
        [0.0, f64::NAN],
        [f64::INFINITY, 0.0],
        [0.0, f64::NEG_INFINITY],
        [f64::NAN, f64::INFINITY],
    ] {
        let r = e.step(bad);
        assert!(matches!(r, Err(SimError::Action(_))), "{bad:?}: {r:?}");
        assert!(e.action_to_qp(bad).is_err());
        assert_eq!(*e.state(), state);
        assert_eq!(e.snapshot(), snap);
        assert_eq!(e.phase(), Phase::Running);
    }
    // The next valid step works and is what it would have been without the bad ones.
    let r = e.step([0.5, 0.0]).unwrap();
    let t = twin.step([0.5, 0.0]).unwrap();
    assert_eq!(fingerprint(&r), fingerprint(&t));
    assert_eq!(r.info.beat, 6);
}

#[test]
fn out_of_range_actions_are_clipped() {
    for task in ["takeoff", "skim"] {
        let e = env(task);
        assert_eq!(
            e.action_to_qp([5.0, -7.0]).unwrap(),
            e.action_to_qp([1.0, -1.0]).unwrap()
        );
        assert_eq!(
            e.action_to_qp([-1e300, 1e300]).unwrap(),
            e.action_to_qp([-1.0, 1.0]).unwrap()
        );
        let lim = &e.config().action;
        let (q, p) = e.action_to_qp([-1.0, -1.0]).unwrap();
        assert_eq!((q, p), (lim.q_min, lim.p_min));
        let (q, p) = e.action_to_qp([0.0, 0.0]).unwrap();
        assert!((q - 0.5 * (lim.q_min + lim.q_max)).abs() < 1e-12);
        assert!((p - 0.5 * (lim.p_min + lim.p_max)).abs() < 1e-12);
    }
    // The step reports the clipped values.
    let mut e = env("skim");
    e.reset(Some(0), &StartState::default()).unwrap();
    let r = e.step([5.0, -7.0]).unwrap();
    let (q, p) = e.action_to_qp([1.0, -1.0]).unwrap();
    assert_eq!((r.info.q, r.info.p), (q, p));
}

#[test]
fn force_cap_holds() {
    for (task, pairs) in [
        ("takeoff", vec![]),
        ("skim", vec![]),
        ("skim", vec![("force_max", 5.0.into())]),
    ] {
        let e = env_with(task, &pairs);
        let fmax = e.config().action.force_max;
        for i in 0..=20 {
            for j in 0..=20 {
                let a = [-1.0 + 0.1 * i as f64, -1.0 + 0.1 * j as f64];
                let (q, p) = e.action_to_qp(a).unwrap();
                assert!(q >= 0.0);
                assert!(
                    q * (1.0 + p * p).sqrt() <= fmax * (1.0 + 1e-12),
                    "{task}: a = {a:?} gives q = {q}, p = {p}"
                );
            }
        }
    }
    // Takeoff (q_max = 4, p_max = 1, force_max = 4): full lift at full thrust is capped.
    let e = env("takeoff");
    let (q, p) = e.action_to_qp([1.0, 1.0]).unwrap();
    assert_eq!(p, 1.0);
    assert!((q - 4.0 / 2f64.sqrt()).abs() < 1e-12, "q = {q}");
    let (q, p) = e.action_to_qp([1.0, -1.0]).unwrap();
    assert_eq!((q, p), (4.0, 0.0));
}

#[test]
fn step_outside_an_episode_is_an_error() {
    let mut e = env("takeoff");
    assert_eq!(e.phase(), Phase::NeedsReset);
    assert!(matches!(e.step([0.0, 0.0]), Err(SimError::State(_))));
    assert_eq!(e.phase(), Phase::NeedsReset);

    let mut e = env_with("takeoff", &[("horizon", 3.into())]);
    e.reset(Some(0), &StartState::default()).unwrap();
    for k in 1..=3 {
        let r = e.step([-1.0, -1.0]).unwrap();
        assert_eq!(r.truncated, k == 3);
        assert!(!r.terminated);
    }
    assert_eq!(e.phase(), Phase::Ended);
    let snap = e.snapshot();
    assert!(matches!(e.step([0.0, 0.0]), Err(SimError::State(_))));
    assert_eq!(e.snapshot(), snap);
    // reset starts a new episode.
    e.reset(None, &StartState::default()).unwrap();
    assert_eq!(e.phase(), Phase::Running);
    assert_eq!(e.step([0.0, 0.0]).unwrap().info.beat, 1);
}

#[test]
fn steps_end_on_wingbeat_boundaries_with_zero_wing_force() {
    let mut e = env("takeoff");
    e.reset(Some(11), &StartState::default()).unwrap();
    let m = e.model().clone();
    let solver = e.config().solver.clone();
    let f = m.params.frequency;
    let mut phase_sensitive = 0;
    for k in 1..=200usize {
        let before = *e.state();
        let r = e.step(action_at(k)).unwrap();
        let t = e.state().t;
        assert_eq!(r.info.t, t);
        assert_eq!(r.info.beat, k as u64);
        assert!(!r.info.budget_exceeded);
        assert!(
            (t - k as f64 / f).abs() < 1e-12,
            "step {k} ends at t = {t}, not k/f = {}",
            k as f64 / f
        );
        // The env's own stroke phase, read from what it did: the wingbeat it just ran is, bit
        // for bit, the integration of the wing with phase 0 at t = 0 (so 0, L_y = 0, at every
        // boundary k/f) from the state it started in, and not that of a wing shifted by π/2.
        let replay = |phi: f64| {
            let wing = Wing {
                lift: r.info.q * m.weight,
                p: r.info.p,
                r: m.params.r,
                phi,
            };
            let mut s = before;
            s.u[WORK] = 0.0;
            advance(
                &m,
                &solver,
                &wing,
                &mut s,
                k as f64 * m.period(),
                &mut Quiet,
            )
            .unwrap();
            (s, wing)
        };
        let (s0, wing) = replay(0.0);
        assert_eq!(*e.state(), s0, "step {k} is not the phase-0 wingbeat");
        assert!(wing.lift_y_at(&m, t).abs() < 1e-9 * wing.lift.max(1e-30));
        if r.info.q > 0.0 {
            let (s90, _) = replay(std::f64::consts::FRAC_PI_2);
            assert_ne!(s90.u, s0.u, "step {k}: the phase does not matter?");
            phase_sensitive += 1;
        }
        if r.terminated || r.truncated {
            break;
        }
    }
    assert!(phase_sensitive > 20, "{phase_sensitive} steps with lift");
}

/// The bang-bang feedback controller: full lift while rising or airborne, none otherwise.
fn feedback(obs: &[f32; OBS_DIM]) -> [f64; 2] {
    if obs[1] > 0.0 || obs[3] < 0.5 {
        [1.0, -1.0]
    } else {
        [-1.0, -1.0]
    }
}

#[test]
fn takeoff_feedback_controller_succeeds_from_32_seeds() {
    let mut e = env("takeoff");
    let f = e.model().params.frequency;
    let skimmer::AnyTask::Takeoff(task) = &e.config().task else {
        panic!("a takeoff env")
    };
    let success_beats = task.success_beats as f64;
    let horizon = task.horizon;
    let mut lengths = Vec::new();
    for seed in 0..32u64 {
        let mut obs = e.reset(Some(seed), &StartState::default()).unwrap();
        let mut done = None;
        for k in 1..=horizon {
            let r = e.step(feedback(&obs)).unwrap();
            obs = r.obs;
            assert!(!r.info.budget_exceeded, "seed {seed}: budget at beat {k}");
            // terminated exactly on success, never together with truncation.
            assert_eq!(r.terminated, r.info.success, "seed {seed} beat {k}");
            assert!(!(r.terminated && r.truncated));
            if r.info.success {
                assert!(
                    r.info.airborne_time >= success_beats / f - 1e-9,
                    "seed {seed}: success after {} s airborne",
                    r.info.airborne_time
                );
                assert!(!r.info.attached);
                assert!(r.info.last_break_time.is_finite());
                assert!((r.info.t - r.info.last_break_time - r.info.airborne_time).abs() < 1e-12);
                assert!(r.reward > 0.0, "the success bonus dominates");
                done = Some(k);
                break;
            }
            // Not yet a take-off: either attached or airborne for less than the success time.
            assert!(r.info.airborne_time < success_beats / f);
            assert!(!r.truncated, "seed {seed}: truncated at beat {k}");
        }
        let k = done.unwrap_or_else(|| panic!("seed {seed}: no take-off in {horizon} beats"));
        assert_eq!(e.phase(), Phase::Ended);
        lengths.push(k);
    }
    eprintln!("feedback take-off lengths (wingbeats): {lengths:?}");
}

#[test]
fn takeoff_without_lift_never_succeeds_and_truncates_at_horizon() {
    let mut e = env("takeoff");
    for seed in 0..4u64 {
        e.reset(Some(seed), &StartState::default()).unwrap();
        let mut last = None;
        for k in 1..=200u64 {
            let r = e.step([-1.0, -1.0]).unwrap();
            assert_eq!(r.info.q, 0.0);
            assert!(!r.terminated && !r.info.success, "seed {seed} beat {k}");
            assert!(r.info.attached);
            assert_eq!(r.info.breaks, 0);
            assert_eq!(r.truncated, k == 200, "seed {seed} beat {k}");
            assert!(r.reward < 0.0);
            last = Some(r);
            if r.truncated {
                break;
            }
        }
        let r = last.unwrap();
        assert!(r.truncated && !r.info.budget_exceeded);
        assert_eq!(r.info.beat, 200);
        assert_eq!(e.phase(), Phase::Ended);
    }
}

#[test]
fn skim_constant_thrust_never_breaks_and_earns() {
    let mut e = env("skim");
    let lim = e.config().action.clone();
    // q = 2.5, p = 2 as actions in [-1, 1].
    let a = [
        2.0 * (2.5 - lim.q_min) / (lim.q_max - lim.q_min) - 1.0,
        2.0 * (2.0 - lim.p_min) / (lim.p_max - lim.p_min) - 1.0,
    ];
    let (q, p) = e.action_to_qp(a).unwrap();
    assert!((q - 2.5).abs() < 1e-12 && (p - 2.0).abs() < 1e-12);
    for seed in 0..4u64 {
        e.reset(Some(seed), &StartState::default()).unwrap();
        let mut x_last = e.state().u[0];
        for k in 1..=100 {
            let r = e.step(a).unwrap();
            assert_eq!(r.info.breaks, 0, "seed {seed}: break at beat {k}");
            assert!(r.info.attached);
            assert!(!r.terminated && !r.truncated);
            assert!(r.reward > 0.0, "seed {seed} beat {k}: reward {}", r.reward);
            assert!(r.info.x > x_last, "moves forward");
            x_last = r.info.x;
        }
    }
}

#[test]
fn snapshot_restore_replays_bit_for_bit() {
    for task in ["takeoff", "skim"] {
        let mut e = env(task);
        e.reset(Some(99), &StartState::default()).unwrap();
        for k in 0..10 {
            e.step(action_at(k)).unwrap();
        }
        let snap = e.snapshot();
        let run = |e: &mut Env| -> Vec<String> {
            (10..40)
                .map_while(|k| {
                    let r = e.step(action_at(k)).ok()?;
                    Some(fingerprint(&r))
                })
                .collect()
        };
        let first = run(&mut e);
        let after_first = e.snapshot();
        e.restore(&snap).unwrap();
        assert_eq!(e.snapshot(), snap);
        let second = run(&mut e);
        assert!(!first.is_empty());
        assert_eq!(first, second, "{task}: replay differs");
        assert_eq!(e.snapshot(), after_first);
        // Restoring into a fresh env (same config) replays too.
        let mut other = env(task);
        other.restore(&snap).unwrap();
        assert_eq!(run(&mut other), first);
    }
}

// Regression: when the integrator's budget is exceeded the step rolls the state back to the
// wingbeat's start, so the events the discarded integration saw (a break here) must not leak into
// the outcome: the step is truncated, not terminated with a break penalty.
#[test]
fn budget_exceeded_step_reports_no_events_of_the_discarded_trajectory() {
    let mut e = env_with("skim", &[("max_steps_per_beat", 10.into())]);
    // Rising fast from 0.5 H under full lift: the meniscus breaks early in the first wingbeat.
    reset_rising(&mut e, 0.5, 0.5);
    let r = e.step([1.0, -1.0]).unwrap();
    assert!(
        r.info.budget_exceeded,
        "budget not exceeded: pick a smaller budget"
    );
    assert_eq!(r.info.failure, skimmer::env::Failure::Budget);
    // The state was rolled back...
    assert_eq!(r.info.t, 0.0);
    assert!(r.info.attached);
    // ...so the outcome must not describe the discarded trajectory.
    assert_eq!(r.info.breaks, 0, "breaks of a discarded trajectory");
    assert!(
        r.info.last_break_time == skimmer::env::info::NO_EVENT_YET,
        "last break at {} s, after the state's t = {} s",
        r.info.last_break_time,
        r.info.t
    );
    assert!(r.truncated && !r.terminated, "a budget overrun truncates");
}

/// State bytes round-trip and replay exactly (moved from src/env/snapshot.rs).
mod snapshot_bytes {
    use skimmer::env::snapshot::LEN;
    use skimmer::env::EnvSnapshot;
    use skimmer::env::{Env, StartState};
    use skimmer::TaskConfig;

    #[test]
    fn bytes_round_trip_replays_exactly() {
        let cfg = TaskConfig::builtin("takeoff", &toml::Table::new()).unwrap();
        let mut a = Env::new(cfg.clone()).unwrap();
        a.reset(Some(5), &StartState::default()).unwrap();
        for _ in 0..7 {
            a.step([0.9, -0.3]).unwrap();
        }
        let bytes = a.snapshot().to_bytes();
        assert_eq!(bytes.len(), LEN);
        let mut b = Env::new(cfg).unwrap();
        b.restore(&EnvSnapshot::from_bytes(&bytes).unwrap())
            .unwrap();
        for _ in 0..30 {
            let (ra, rb) = (a.step([1.0, -1.0]), b.step([1.0, -1.0]));
            match (ra, rb) {
                (Ok(x), Ok(y)) => assert_eq!(format!("{x:?}"), format!("{y:?}")),
                (Err(_), Err(_)) => break,
                _ => panic!("diverged"),
            }
        }
        // The random stream continues identically too.
        let (oa, ob) = (
            a.reset(None, &StartState::default()).unwrap(),
            b.reset(None, &StartState::default()).unwrap(),
        );
        assert_eq!(oa, ob);
        assert!(EnvSnapshot::from_bytes(&bytes[..10]).is_err());
    }
}

// ---------------------------------------------------------------------------------------------
// The reward terms, the airborne wingbeat in closed form, re-landing, the horizon's last
// wingbeat, sliding and capture on y = 0, and the force cap inside the shipped tasks.

/// The Takeoff section of a takeoff env's config.
fn takeoff_section(e: &Env) -> skimmer::env::tasks::takeoff::Takeoff {
    match &e.config().task {
        AnyTask::Takeoff(t) => t.clone(),
        other => panic!("not a takeoff env: {other:?}"),
    }
}

fn skim_section(e: &Env) -> skimmer::env::tasks::skim::Skim {
    match &e.config().task {
        AnyTask::Skim(t) => t.clone(),
        other => panic!("not a skim env: {other:?}"),
    }
}

/// ∫|F_wing| dt over one wingbeat of phase 0, in units of m g / f, by composite Simpson on each
/// half-stroke (written from docs/model.md#wing-force, not from `Env::effort`).
fn effort_by_quadrature(q: f64, p: f64, r: f64) -> f64 {
    let n = 2000; // panels per half-stroke (even)
    let half = |scale: f64, from: f64| {
        let h = std::f64::consts::PI / n as f64;
        let g = |k: usize| scale * (from + k as f64 * h).sin().abs();
        let mut s = g(0) + g(n);
        for k in 1..n {
            s += if k % 2 == 1 { 4.0 } else { 2.0 } * g(k);
        }
        s * h / 3.0
    };
    // θ = 2πft runs over [0, 2π]; ∫ dt = ∫ dθ / (2πf), and the unit m g / f makes it / (2π).
    let theta_integral = half(1.0, 0.0) + half(r, std::f64::consts::PI);
    q * (1.0 + p * p).sqrt() * theta_integral / (2.0 * std::f64::consts::PI)
}

#[test]
fn takeoff_reward_is_beat_cost_plus_energy_cost_times_effort() {
    let mut e = env("takeoff");
    let task = takeoff_section(&e);
    let m = e.model().clone();
    let lim = e.config().action.clone();
    e.reset(Some(4), &StartState::default()).unwrap();
    let mut checked = 0;
    for k in 0..60 {
        let a = action_at(k);
        let r = e.step(a).unwrap();
        // (q, p) from the documented map: clip, linear, cap q·√(1+p²) at force_max.
        let u = a.map(|v| 0.5 * (v.clamp(-1.0, 1.0) + 1.0));
        let p = lim.p_min + u[1] * (lim.p_max - lim.p_min);
        let q =
            (lim.q_min + u[0] * (lim.q_max - lim.q_min)).min(lim.force_max / (1.0 + p * p).sqrt());
        assert!(
            (r.info.q - q).abs() < 1e-12 && (r.info.p - p).abs() < 1e-12,
            "beat {k}"
        );
        let effort = effort_by_quadrature(q, p, m.params.r);
        let closed = q * (1.0 + p * p).sqrt() * (1.0 + m.params.r) / std::f64::consts::PI;
        assert!(
            (effort - closed).abs() < 1e-9 * closed.max(1.0),
            "{effort} vs {closed}"
        );
        assert!(
            (r.info.effort - effort).abs() < 1e-9 * effort.max(1.0),
            "beat {k}"
        );
        let energy = effort * m.weight * m.period() * m.params.wingtip_speed;
        assert!((r.info.wing_energy - energy).abs() <= 1e-9 * energy.max(1e-30));
        let mut want = -task.beat_cost - task.energy_cost * effort;
        if r.info.success {
            want += task.success_bonus;
        }
        assert!(
            (r.reward - want).abs() < 1e-9,
            "beat {k}: reward {} vs {want}",
            r.reward
        );
        checked += 1;
        if r.terminated || r.truncated {
            break;
        }
    }
    assert!(checked > 10);
    // The success bonus, on the feedback controller's take-off.
    let mut obs = e.reset(Some(0), &StartState::default()).unwrap();
    loop {
        let r = e.step(feedback(&obs)).unwrap();
        obs = r.obs;
        let base = -task.beat_cost - task.energy_cost * r.info.effort;
        if r.info.success {
            assert!((r.reward - (base + task.success_bonus)).abs() < 1e-9);
            break;
        }
        assert!((r.reward - base).abs() < 1e-9);
        assert!(!r.terminated && !r.truncated, "no take-off");
    }
}

#[test]
fn skim_reward_is_distance_in_c_min_over_f_minus_effort_and_break_penalty() {
    let mut e = env("skim");
    let task = skim_section(&e);
    let m = e.model().clone();
    let unit = m.params.c_min / m.params.frequency;
    // Whether full lift without thrust breaks the meniscus within the horizon is a chaotic
    // outcome, not a guarantee (v0: 2 of seeds 0-11 never broke; v1: 4): the penalty's path
    // must be exercised by some seed, not by each.
    let mut seeds_broken = 0;
    for seed in 0..6u64 {
        e.reset(Some(seed), &StartState::default()).unwrap();
        let mut x = e.state().u[0];
        let mut broke = false;
        for k in 0..200 {
            // Varied gaits, then full lift without thrust, which usually breaks the meniscus.
            let a = if k < 20 { action_at(k) } else { [1.0, -1.0] };
            let r = e.step(a).unwrap();
            let effort = effort_by_quadrature(r.info.q, r.info.p, m.params.r);
            let mut want = (r.info.x - x) / unit - task.energy_cost * effort;
            if r.info.breaks > 0 {
                want -= task.break_penalty;
                broke = true;
                assert!(r.terminated && !r.truncated && !r.info.success);
            }
            assert!(
                (r.reward - want).abs() < 1e-9 * want.abs().max(1.0),
                "seed {seed} beat {k}: reward {} vs {want}",
                r.reward
            );
            x = r.info.x;
            if r.terminated || r.truncated {
                break;
            }
        }
        seeds_broken += broke as u32;
    }
    assert!(
        seeds_broken >= 3,
        "full lift broke the meniscus on {seeds_broken} of 6 seeds"
    );
}

#[test]
fn airborne_wingbeat_matches_the_closed_form_of_a_phase_0_stroke() {
    // Airborne and without air drag, m ẍ = T_x and m ÿ = L_y − m g exactly, so over a wingbeat of
    // phase 0 (downstroke on [0, T/2], upstroke on [T/2, T]), ω = 2πf:
    //   Δẏ = q g (1 − r)·2/ω − g T,   Δy = ẏ₀ T − g T²/2 + q g T (3 − r)/(2ω),
    //   Δẋ = p q g (1 − r)·2/ω,       Δx = ẋ₀ T + p q g T (3 − r)/(2ω),
    // and the wing work is the whole change of kinetic + potential energy. A wing of phase π/2
    // would change Δy by ~q g T/ω ≈ 2 H at q = 4: this reads the env's phase independently.
    let mut e = env_with(
        "takeoff",
        &[
            ("rho_air", 0.0.into()),
            ("rtol", 1e-10.into()),
            ("success_beats", 1000.into()),
            ("horizon", 40.into()),
        ],
    );
    let m = e.model().clone();
    let (h, vs) = (m.h_max, m.ydot_scale());
    let g = m.params.gravity;
    let (r_ratio, tp) = (m.params.r, m.period());
    let w = 2.0 * std::f64::consts::PI * m.params.frequency;
    e.reset(
        Some(0),
        &StartState {
            y: Some(0.9 * h),
            ydot: Some(0.5 * vs),
            xdot: Some(0.1),
            x: Some(0.0),
        },
    )
    .unwrap();
    let first = e.step([1.0, -1.0]).unwrap();
    assert_eq!(first.info.breaks, 1, "no break in the first wingbeat");
    let mut checked = 0;
    for k in 0..39 {
        let s0 = *e.state();
        let a = [1.0, -1.0 + 0.1 * (k % 7) as f64];
        let r = e.step(a).unwrap();
        if s0.attached() || r.info.attached || r.info.breaks + r.info.reattaches > 0 {
            break;
        }
        let (q, p) = (r.info.q, r.info.p);
        let [x0, xd0, y0, yd0, _] = s0.u;
        let dyd = q * g * (1.0 - r_ratio) * 2.0 / w - g * tp;
        let dy = yd0 * tp - 0.5 * g * tp * tp + q * g * tp * (3.0 - r_ratio) / (2.0 * w);
        let dxd = p * q * g * (1.0 - r_ratio) * 2.0 / w;
        let dx = xd0 * tp + p * q * g * tp * (3.0 - r_ratio) / (2.0 * w);
        assert!((r.info.y - y0 - dy).abs() < 1e-8 * h, "beat {k}: Δy");
        assert!((r.info.ydot - yd0 - dyd).abs() < 1e-8 * vs, "beat {k}: Δẏ");
        assert!((r.info.x - x0 - dx).abs() < 1e-9, "beat {k}: Δx");
        assert!(
            (r.info.xdot - xd0 - dxd).abs() < 1e-8 * m.params.c_min,
            "beat {k}: Δẋ"
        );
        let mass = m.params.mass;
        let de = 0.5 * mass * (r.info.xdot.powi(2) - xd0 * xd0 + r.info.ydot.powi(2) - yd0 * yd0)
            + m.weight * (r.info.y - y0);
        assert!(
            (r.info.wing_work - de).abs() < 1e-7 * m.weight * h,
            "beat {k}: wing work {} vs energy gained {de}",
            r.info.wing_work
        );
        // The airborne time runs from the break.
        assert!((r.info.airborne_time - (r.info.t - r.info.last_break_time)).abs() < 1e-15);
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} airborne wingbeats");
}

#[test]
fn re_landing_inside_an_episode_resets_the_airborne_time() {
    let mut e = env("takeoff");
    let task = takeoff_section(&e);
    let m = e.model().clone();
    let tp = m.period();
    reset_rising(&mut e, 0.9, 0.5);
    // Full lift: the meniscus breaks in the first wingbeat.
    let r = e.step([1.0, -1.0]).unwrap();
    assert_eq!((r.info.breaks, r.info.reattaches), (1, 0));
    assert!(!r.info.attached && !r.terminated && !r.truncated);
    let first_break = r.info.last_break_time;
    assert!(first_break > 0.0 && first_break < tp);
    assert_eq!(r.info.last_reattach_time, skimmer::env::info::NO_EVENT_YET);
    assert!((r.info.airborne_time - (r.info.t - first_break)).abs() < 1e-15);
    // No lift: the beetle falls back onto the water, and the episode goes on.
    let mut landed = None;
    for k in 2..=20u64 {
        let r = e.step([-1.0, -1.0]).unwrap();
        assert_eq!(r.info.beat, k);
        assert!(!r.terminated && !r.truncated && !r.info.success, "beat {k}");
        if r.info.reattaches > 0 {
            assert_eq!(r.info.reattaches, 1);
            assert!(r.info.attached, "re-attached and still airborne?");
            assert_eq!(r.info.airborne_time, 0.0, "airborne time not reset");
            let tr = r.info.last_reattach_time;
            assert!(tr > r.info.t - tp && tr <= r.info.t, "re-landing at {tr} s");
            assert!(tr > first_break);
            assert_eq!(r.info.last_break_time, first_break);
            landed = Some(tr);
            break;
        }
        assert!(!r.info.attached);
        assert!((r.info.airborne_time - (r.info.t - first_break)).abs() < 1e-15);
        assert!(r.info.airborne_time < task.success_beats as f64 * tp);
    }
    let landed = landed.expect("the beetle never landed again");
    // Take off again with the feedback rule: the success counts from the *second* break.
    let mut obs = e.observe();
    let mut second_break = None;
    loop {
        let r = e.step(feedback(&obs)).unwrap();
        obs = r.obs;
        assert!(!r.truncated, "no second take-off within the horizon");
        if r.info.breaks > 0 {
            second_break = Some(r.info.last_break_time);
        }
        assert!(r.info.last_reattach_time >= landed);
        if r.info.success {
            let tb = second_break.expect("success without a second break");
            assert!(tb > landed);
            assert_eq!(r.info.last_break_time, tb);
            assert!(r.info.airborne_time >= task.success_beats as f64 * tp - 1e-9);
            assert!((r.info.airborne_time - (r.info.t - tb)).abs() < 1e-15);
            assert!(r.terminated);
            break;
        }
    }
}

#[test]
fn success_and_break_on_the_horizons_last_wingbeat_terminate() {
    // Takeoff: find the wingbeat k of the feedback rule's take-off, then make it the last one.
    let mut e = env("takeoff");
    let run = |e: &mut Env| -> Vec<StepResult> {
        let mut obs = e.reset(Some(3), &StartState::default()).unwrap();
        let mut out = Vec::new();
        loop {
            let r = e.step(feedback(&obs)).unwrap();
            obs = r.obs;
            out.push(r);
            if r.terminated || r.truncated {
                return out;
            }
        }
    };
    let full = run(&mut e);
    let k = full.len();
    assert!(full[k - 1].info.success && k > 1);
    for (horizon, success) in [(k, true), (k - 1, false)] {
        let mut short = env_with("takeoff", &[("horizon", (horizon as i64).into())]);
        let rs = run(&mut short);
        assert_eq!(rs.len(), horizon);
        let last = rs[horizon - 1];
        // terminated wins over truncated; success says whether the take-off happened.
        assert_eq!(last.terminated, success, "horizon {horizon}");
        assert_eq!(last.truncated, !success, "horizon {horizon}");
        assert_eq!(last.info.success, success);
        assert_eq!(
            fingerprint(&last) == fingerprint(&full[horizon - 1]),
            success
        );
        assert_eq!(short.phase(), Phase::Ended);
    }

    // Skim: full lift breaks the meniscus at some wingbeat k; as the last wingbeat it still
    // terminates with the penalty, and is no success (the survival task's success needs the
    // horizon reached without termination).
    let break_run = |e: &mut Env| -> Vec<StepResult> {
        e.reset(Some(1), &StartState::default()).unwrap();
        let mut out = Vec::new();
        loop {
            let r = e.step([1.0, -1.0]).unwrap();
            out.push(r);
            if r.terminated || r.truncated {
                return out;
            }
        }
    };
    let mut e = env("skim");
    let penalty = skim_section(&e).break_penalty;
    let full = break_run(&mut e);
    let k = full.len();
    assert!(full[k - 1].info.breaks > 0 && full[k - 1].terminated);
    let mut short = env_with("skim", &[("horizon", (k as i64).into())]);
    let rs = break_run(&mut short);
    let last = rs[k - 1];
    assert!(last.terminated && !last.truncated && !last.info.success);
    assert!(last.reward < -0.5 * penalty);
    assert_eq!(fingerprint(&last), fingerprint(&full[k - 1]));
    // One wingbeat fewer: truncated without a break, which is the survival task's success.
    if k > 1 {
        let mut shorter = env_with("skim", &[("horizon", (k as i64 - 1).into())]);
        let rs = break_run(&mut shorter);
        let last = rs[k - 2];
        assert!(!last.terminated && last.truncated && last.info.success);
        assert_eq!(last.info.breaks, 0);
    }
}

/// A takeoff env whose menisci are strong enough (σ = 1 N/m: F·sech(H/R) = 1.39 m g) that with
/// no lift the claw can rest on y = 0: a_below = +0.39 g, a_above = −2.39 g push into it.
fn strong_meniscus_env(capture_speed: Option<f64>) -> Env {
    let mut pairs = vec![("sigma", 1.0.into()), ("rtol", 1e-9.into())];
    if let Some(c) = capture_speed {
        pairs.push(("capture_speed", c.into()));
    }
    env_with("takeoff", &pairs)
}

/// Starts at y = 0 moving down at `v`, steps one wingbeat without lift; the final mode.
fn arrival_at_zero(e: &mut Env, v: f64) -> Mode {
    e.reset(
        Some(0),
        &StartState {
            y: Some(0.0),
            ydot: Some(-v),
            xdot: Some(0.0),
            x: Some(0.0),
        },
    )
    .unwrap();
    // It dips onto the lower branch, is pulled back up and reaches y = 0 again at ≈ v.
    let r = e.step([-1.0, -1.0]).unwrap();
    assert_eq!(r.info.q, 0.0);
    assert!(r.info.attached && !r.info.budget_exceeded);
    e.state().mode
}

#[test]
fn capture_speed_decides_between_sliding_on_zero_and_crossing() {
    let default_capture = skimmer::SolverOptions::default().capture_speed;
    let mut e = strong_meniscus_env(None);
    assert_eq!(e.config().solver.capture_speed, default_capture);
    // A slow arrival (half the capture speed) is captured: it rests exactly on y = 0.
    assert_eq!(
        arrival_at_zero(&mut e, 0.5 * default_capture),
        Mode::Sliding(Level::Zero)
    );
    assert_eq!((e.state().u[2], e.state().u[3]), (0.0, 0.0));
    // …and stays there, bit for bit, while |L_y − m g| < F sech(H/R) (q = 0.3 here).
    let a_small = [2.0 * 0.3 / 4.0 - 1.0, -1.0];
    for _ in 0..5 {
        let r = e.step(a_small).unwrap();
        assert!((r.info.q - 0.3).abs() < 1e-12);
        assert_eq!((r.info.y, r.info.ydot), (0.0, 0.0));
        assert_eq!(e.state().mode, Mode::Sliding(Level::Zero));
    }
    // Full lift pushes L_y − m g past F sech(H/R): it leaves the switch upward.
    let r = e.step([1.0, -1.0]).unwrap();
    assert!(
        r.info.y != 0.0 || r.info.breaks > 0,
        "still on y = 0 under full lift"
    );
    assert_ne!(e.state().mode, Mode::Sliding(Level::Zero));

    // A fast arrival (ten times the capture speed) crosses and bounces on.
    let mut e = strong_meniscus_env(None);
    let mode = arrival_at_zero(&mut e, 10.0 * default_capture);
    assert!(!matches!(mode, Mode::Sliding(_)), "{mode:?}");
    assert!(e.state().u[2] != 0.0 || e.state().u[3] != 0.0);
    // The threshold is the config's: capture_speed = 0 lets the slow one cross too, and a
    // capture speed of 1e-2 m/s catches the fast one.
    let mut e = strong_meniscus_env(Some(0.0));
    let mode = arrival_at_zero(&mut e, 0.5 * default_capture);
    assert!(!matches!(mode, Mode::Sliding(_)), "{mode:?}");
    let mut e = strong_meniscus_env(Some(1e-2));
    assert_eq!(
        arrival_at_zero(&mut e, 10.0 * default_capture),
        Mode::Sliding(Level::Zero)
    );
    // Without the strong meniscus the claw cannot rest on y = 0 with no lift (m g > F sech(H/R)):
    // even a slow arrival is not captured.
    let mut e = env("takeoff");
    let mode = arrival_at_zero(&mut e, 0.5 * default_capture);
    assert_ne!(mode, Mode::Sliding(Level::Zero));
}

#[test]
fn force_cap_inside_the_shipped_tasks() {
    let linear = |e: &Env, a: [f64; 2]| {
        let l = &e.config().action;
        let u = a.map(|v| 0.5 * (v.clamp(-1.0, 1.0) + 1.0));
        (
            l.q_min + u[0] * (l.q_max - l.q_min),
            l.p_min + u[1] * (l.p_max - l.p_min),
        )
    };
    let grid = |n: usize| {
        (0..=n).flat_map(move |i| {
            (0..=n).map(move |j| {
                [
                    -1.0 + 2.0 * i as f64 / n as f64,
                    -1.0 + 2.0 * j as f64 / n as f64,
                ]
            })
        })
    };
    // Skim-v1 as shipped: q_max·√(1 + p_max²) = 4√5 ≈ 8.94 < force_max = 9, so the cap never binds.
    let skim = env("skim");
    let l = skim.config().action.clone();
    assert!(l.q_max * (1.0 + l.p_max * l.p_max).sqrt() < l.force_max);
    for a in grid(40) {
        assert_eq!(skim.action_to_qp(a).unwrap(), linear(&skim, a), "{a:?}");
    }
    // The cap itself, through an override: it binds exactly where the request exceeds it, lowers
    // q to force_max/√(1+p²) and keeps p.
    let capped = env_with("skim", &[("force_max", 5.0.into())]);
    let mut bound = 0;
    for a in grid(40) {
        let (q, p) = capped.action_to_qp(a).unwrap();
        let (ql, pl) = linear(&capped, a);
        assert_eq!(p, pl);
        if ql * (1.0 + pl * pl).sqrt() > 5.0 {
            assert!((q * (1.0 + p * p).sqrt() - 5.0).abs() < 1e-12, "{a:?}");
            assert!(q < ql);
            bound += 1;
        } else {
            assert_eq!(q, ql);
        }
    }
    assert!(bound > 100, "the cap bound only {bound} times");
    // Takeoff-v1 as shipped: q_max = force_max = 4, so full lift is capped for every p > 0 …
    let mut e = env("takeoff");
    for j in 1..=20 {
        let a1 = -1.0 + 0.1 * j as f64;
        let (q, p) = e.action_to_qp([1.0, a1]).unwrap();
        assert!(p > 0.0);
        assert!(
            (q - 4.0 / (1.0 + p * p).sqrt()).abs() < 1e-12 && q < 4.0,
            "p = {p}"
        );
    }
    assert_eq!(e.action_to_qp([1.0, -1.0]).unwrap(), (4.0, 0.0));
    // … and the wingbeat runs with the capped q: the same as asking for that q directly.
    let (qc, pc) = e.action_to_qp([1.0, 1.0]).unwrap();
    let direct = e.config().action.to_action(qc, pc);
    let mut twin = e.clone();
    e.reset(Some(8), &StartState::default()).unwrap();
    twin.reset(Some(8), &StartState::default()).unwrap();
    let (r1, r2) = (e.step([1.0, 1.0]).unwrap(), twin.step(direct).unwrap());
    assert!((r1.info.q - r2.info.q).abs() < 1e-12 && r1.info.p == r2.info.p);
    assert!(
        (r1.info.effort - 4.0 * (1.0 + e.model().params.r) / std::f64::consts::PI).abs() < 1e-12
    );
    let h = e.model().h_max;
    assert!(
        (r1.info.y - r2.info.y).abs() < 1e-9 * h,
        "{} vs {}",
        r1.info.y,
        r2.info.y
    );
}

/// Unseeded resets continue the env's stream: each starts anew, none repeats the seeded start
/// (every unseeded reset repeating seed 0's start once passed all but the golden file).
#[test]
fn unseeded_resets_continue_the_stream() {
    for task in ["takeoff", "skim"] {
        let mut e = env(task);
        e.reset(Some(0), &StartState::default()).unwrap();
        let mut seen = vec![e.state().u];
        for _ in 0..6 {
            e.reset(None, &StartState::default()).unwrap();
            let u = e.state().u;
            assert!(
                !seen.contains(&u),
                "{task}: an unseeded reset repeated a start"
            );
            seen.push(u);
        }
        // A fresh env's unseeded resets differ from each other too.
        let mut fresh = env(task);
        fresh.reset(None, &StartState::default()).unwrap();
        let first = fresh.state().u;
        fresh.reset(None, &StartState::default()).unwrap();
        assert_ne!(fresh.state().u, first, "{task}");
    }
}

/// Issue 25.4: `budget_exceeded` means any integrator failure; `failure` says which, as a number
/// of the info table (0 when the wingbeat was integrated). Errors that are not the integrator
/// failing (an interrupt, bad input) are not failures: the step stays an error.
#[test]
fn an_integrator_failure_names_its_reason() {
    use skimmer::env::info::{Getter, FIELDS};
    use skimmer::env::Failure;

    let cases = [
        (
            SimError::Budget {
                t: 0.0,
                what: "steps",
            },
            Some(Failure::Budget),
        ),
        (
            SimError::StepUnderflow { t: 0.0, h: 1e-20 },
            Some(Failure::StepUnderflow),
        ),
        (SimError::NonFinite { t: 0.0 }, Some(Failure::NonFinite)),
        (SimError::Interrupted, None),
        (SimError::Input("x".into()), None),
    ];
    for (e, want) in cases {
        assert_eq!(Failure::of(&e), want, "{e}");
    }
    let numbers = [
        Failure::None,
        Failure::Budget,
        Failure::StepUnderflow,
        Failure::NonFinite,
    ]
    .map(|f| f as i64);
    assert_eq!(numbers, [0, 1, 2, 3]);
    let field = FIELDS
        .iter()
        .find(|f| f.key == "failure")
        .expect("an info key");
    let info = skimmer::env::StepInfo {
        failure: Failure::StepUnderflow,
        ..Default::default()
    };
    match field.get {
        Getter::I64(get) => assert_eq!(get(&info), 2),
        _ => panic!("failure is an integer"),
    }
    let mut e = env_with("takeoff", &[]);
    e.reset(Some(0), &StartState::default()).unwrap();
    let r = e.step([0.3, 0.3]).unwrap();
    assert_eq!(r.info.failure, Failure::None);
}

/// A survival task's success is the horizon reached: no step before it reports one.
#[test]
fn a_skim_success_is_the_horizon_reached_and_nothing_before() {
    let mut over = toml::Table::new();
    over.insert("horizon".into(), toml::Value::Integer(5));
    let mut env = Env::new(TaskConfig::builtin("skim", &over).unwrap()).unwrap();
    env.reset(Some(0), &StartState::default()).unwrap();
    for beat in 1..=5 {
        // No lift: the claw stays on the water, so only the horizon ends the episode.
        let r = env.step([-1.0, -1.0]).unwrap();
        assert!(!r.terminated && !r.info.budget_exceeded, "{r:?}");
        assert_eq!(r.truncated, beat == 5, "beat {beat}");
        assert_eq!(r.info.success, beat == 5, "beat {beat}");
    }
}

/// A task without noise or ripples draws nothing from the env's random stream in a step, so a
/// level that adds one kind of noise draws what the plain task would have, plus that noise.
#[test]
fn a_step_without_noise_or_ripples_draws_nothing() {
    let mut env = Env::new(TaskConfig::builtin("takeoff", &toml::Table::new()).unwrap()).unwrap();
    env.reset(Some(3), &StartState::default()).unwrap();
    for _ in 0..3 {
        let before = env.snapshot().rng;
        env.step([0.2, 0.1]).unwrap();
        assert_eq!(env.snapshot().rng, before);
    }
}
