//! The RL environment: determinism, bad actions, clipping and the force cap, the episode life
//! cycle, the wingbeat phase at step boundaries, the two tasks' outcomes and snapshot/restore.

use skimmer::env::{Env, Phase, StartState, StepResult, OBS_DIM};
use skimmer::model::state::Wing;
use skimmer::{AnyTask, SimError, TaskConfig};

fn env(task: &str) -> Env<AnyTask> {
    Env::new(TaskConfig::builtin(task, &toml::Table::new()).unwrap()).unwrap()
}

fn env_with(task: &str, pairs: &[(&str, toml::Value)]) -> Env<AnyTask> {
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
fn episode(e: &mut Env<AnyTask>, n: usize) -> Vec<String> {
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
    let f = m.params.frequency;
    for k in 1..=200usize {
        let r = e.step(action_at(k)).unwrap();
        let t = e.state().t;
        assert_eq!(r.info.t, t);
        assert_eq!(r.info.beat, k as u64);
        assert!(
            (t - k as f64 / f).abs() < 1e-12,
            "step {k} ends at t = {t}, not k/f = {}",
            k as f64 / f
        );
        // The env's stroke phase is 0 at every boundary: L_y = 0 whatever the amplitude.
        let wing = Wing {
            lift: 4.0 * m.weight,
            p: 1.0,
            r: m.params.r,
            phi: 0.0,
        };
        let ly = wing.lift_y_at(&m, t);
        assert!(ly.abs() < 1e-9 * wing.lift, "L_y({t}) = {ly:e}");
        if r.terminated || r.truncated {
            break;
        }
    }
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
        let run = |e: &mut Env<AnyTask>| -> Vec<String> {
            (10..40)
                .map_while(|k| {
                    let r = e.step(action_at(k)).ok()?;
                    Some(fingerprint(&r))
                })
                .collect()
        };
        let first = run(&mut e);
        let after_first = e.snapshot();
        e.restore(&snap);
        assert_eq!(e.snapshot(), snap);
        let second = run(&mut e);
        assert!(!first.is_empty());
        assert_eq!(first, second, "{task}: replay differs");
        assert_eq!(e.snapshot(), after_first);
        // Restoring into a fresh env (same config) replays too.
        let mut other = env(task);
        other.restore(&snap);
        assert_eq!(run(&mut other), first);
    }
}

// Regression: when the integrator's budget is exceeded the step rolls the state back to the
// wingbeat's start, so the events the discarded integration saw (a break here) must not leak into
// the outcome: the step is truncated, not terminated with a break penalty.
#[test]
fn budget_exceeded_step_reports_no_events_of_the_discarded_trajectory() {
    let mut e = env_with("skim", &[("max_steps_per_beat", 10.into())]);
    let h = e.model().h_max;
    let vs = e.model().ydot_scale();
    // Rising fast from 0.5 H under full lift: the meniscus breaks early in the first wingbeat.
    e.reset(
        Some(0),
        &StartState {
            y: Some(0.5 * h),
            ydot: Some(0.5 * vs),
            ..Default::default()
        },
    )
    .unwrap();
    let r = e.step([1.0, -1.0]).unwrap();
    assert!(
        r.info.budget_exceeded,
        "budget not exceeded: pick a smaller budget"
    );
    // The state was rolled back...
    assert_eq!(r.info.t, 0.0);
    assert!(r.info.attached);
    // ...so the outcome must not describe the discarded trajectory.
    assert_eq!(r.info.breaks, 0, "breaks of a discarded trajectory");
    assert!(
        r.info.last_break_time.is_nan(),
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
        b.restore(&EnvSnapshot::from_bytes(&bytes).unwrap());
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
