//! The batched env (`skimmer::batch`): bit-identical results for any thread count and any
//! partition of the batch (env i of a batch seeded s is a single env seeded s + i), the three
//! auto-reset modes, and bad actions that leave every env unchanged.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skimmer::batch::{AutoReset, BatchEnv, Record};
use skimmer::env::{Env, EnvSnapshot, Phase, StartState, StepResult, OBS_DIM};
use skimmer::{SimError, TaskConfig};

const STEPS: usize = 100;
const SEED: u64 = 20_240_611;

/// The built-in `task` with a short horizon, so 100 steps cross several episode boundaries.
fn cfg(task: &str, horizon: i64) -> TaskConfig {
    let mut over = toml::Table::new();
    over.insert("horizon".into(), toml::Value::Integer(horizon));
    TaskConfig::builtin(task, &over).unwrap()
}

fn batch(task: &str, horizon: i64, n: usize, threads: usize, mode: AutoReset) -> BatchEnv {
    BatchEnv::new(cfg(task, horizon), n, Some(threads), mode).unwrap()
}

fn single(task: &str, horizon: i64) -> Env {
    Env::new(cfg(task, horizon)).unwrap()
}

/// The single env that env `i` of a batch reset with `SEED` must equal: reset with `SEED + i`.
fn twin(task: &str, horizon: i64, i: usize) -> Env {
    let mut e = single(task, horizon);
    e.reset(Some(SEED + i as u64), &StartState::default())
        .unwrap();
    e
}

/// A batch reset with `SEED` and its `n` twins ([`twin`]), to step side by side.
fn batch_and_twins(
    task: &str,
    horizon: i64,
    n: usize,
    threads: usize,
    mode: AutoReset,
) -> (BatchEnv, Vec<Env>) {
    let mut b = batch(task, horizon, n, threads, mode);
    b.reset(Some(SEED), None).unwrap();
    (b, (0..n).map(|i| twin(task, horizon, i)).collect())
}

/// A batch of `n` envs on one thread, reset with `SEED` and stepped once: every env running.
fn running_batch(task: &str, horizon: i64, n: usize, mode: AutoReset) -> BatchEnv {
    let mut b = batch(task, horizon, n, 1, mode);
    b.reset(Some(SEED), None).unwrap();
    b.step(&vec![0.1; 2 * n]).unwrap();
    b
}

/// `steps` rows of `n` random actions (a little outside [-1, 1]², exercising the clip) from a
/// fixed ChaCha8 stream; row k is the flat (n × 2) action array of step k.
fn action_stream(n: usize, steps: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    (0..steps)
        .map(|_| (0..2 * n).map(|_| rng.random_range(-1.2..1.2)).collect())
        .collect()
}

fn bits(o: &[f32; OBS_DIM]) -> [u32; OBS_DIM] {
    o.map(f32::to_bits)
}

/// Bit-exact fingerprint of a record: obs and final obs as bits, reward as bits, the flags, and
/// the info by Debug (f64 Debug round-trips exactly and prints NaN, which `==` cannot compare).
fn fp(r: &Record) -> String {
    format!(
        "obs={:?} rew={} term={} trunc={} reset={} final={:?} info={:?} final_info={:?}",
        bits(&r.obs),
        r.reward.to_bits(),
        r.terminated,
        r.truncated,
        r.reset,
        bits(&r.final_obs),
        r.info,
        r.final_info
    )
}

/// The same fingerprint for a single env's step (no reset, no final obs).
fn fp_step(r: &StepResult) -> String {
    fp(&Record {
        obs: r.obs,
        reward: r.reward,
        terminated: r.terminated,
        truncated: r.truncated,
        reset: false,
        final_obs: [0.0; OBS_DIM],
        info: r.info,
        final_info: Default::default(),
    })
}

fn snaps(b: &BatchEnv) -> Vec<EnvSnapshot> {
    b.envs().iter().map(Env::snapshot).collect()
}

/// Debug of snapshots: bit-exact, NaN-safe.
fn snaps_fp(b: &BatchEnv) -> String {
    format!("{:?}", snaps(b))
}

/// Resets `b` with `seed` and runs the action stream; returns per-step fingerprints of every
/// env (outer: step, inner: env) and the final snapshots.
fn run(b: &mut BatchEnv, seed: u64, actions: &[Vec<f64>]) -> (Vec<Vec<String>>, String) {
    b.reset(Some(seed), None).unwrap();
    let mut out = vec![b.records().iter().map(fp).collect()];
    for a in actions {
        b.step(a).unwrap();
        out.push(b.records().iter().map(fp).collect());
    }
    (out, snaps_fp(b))
}

/// Envs in the batches of [`for_each_case`].
const N: usize = 7;

/// `check(task, horizon, mode, actions)` for both tasks, with horizons that the action stream
/// (of `N` envs) crosses several times, in both auto-reset modes.
fn for_each_case(mut check: impl FnMut(&str, i64, AutoReset, &[Vec<f64>])) {
    let actions = action_stream(N, STEPS);
    for (task, horizon) in [("takeoff", 30), ("skim", 40)] {
        for mode in [AutoReset::NextStep, AutoReset::SameStep] {
            check(task, horizon, mode, &actions);
        }
    }
}

fn count_ends(trace: &[Vec<String>]) -> usize {
    trace
        .iter()
        .flatten()
        .filter(|s| s.contains("term=true") || s.contains("trunc=true"))
        .count()
}

#[test]
fn thread_count_does_not_change_a_bit() {
    for_each_case(|task, horizon, mode, actions| {
        let mut b1 = batch(task, horizon, N, 1, mode);
        let reference = run(&mut b1, SEED, actions);
        assert!(
            count_ends(&reference.0) >= N,
            "{task} {mode:?}: the stream should cross episode boundaries"
        );
        for threads in [2, 3] {
            let mut b = batch(task, horizon, N, threads, mode);
            assert_eq!(b.threads(), threads);
            let got = run(&mut b, SEED, actions);
            assert_eq!(got, reference, "{task} {mode:?}: threads={threads} differs");
        }
    });
}

#[test]
fn env_i_of_a_batch_is_a_single_env_seeded_s_plus_i() {
    for_each_case(|task, horizon, mode, actions| {
        let mut big = batch(task, horizon, N, 3, mode);
        let (trace, _) = run(&mut big, SEED, actions);
        for i in 0..N {
            // A batch of one seeded s + i, fed row i.
            let rows: Vec<Vec<f64>> = actions
                .iter()
                .map(|a| a[2 * i..2 * i + 2].to_vec())
                .collect();
            let mut one = batch(task, horizon, 1, 1, mode);
            let (t1, _) = run(&mut one, SEED + i as u64, &rows);
            let col: Vec<&String> = trace.iter().map(|r| &r[i]).collect();
            let col1: Vec<&String> = t1.iter().map(|r| &r[0]).collect();
            assert_eq!(col, col1, "{task} {mode:?}: env {i} of 7 != batch of 1");
            assert_eq!(
                format!("{:?}", big.envs()[i].snapshot()),
                format!("{:?}", one.envs()[0].snapshot())
            );

            // A bare Env seeded s + i, auto-reset by hand.
            let mut e = single(task, horizon);
            let o = e
                .reset(Some(SEED + i as u64), &StartState::default())
                .unwrap();
            assert!(
                trace[0][i].starts_with(&format!("obs={:?} ", bits(&o))),
                "{task} env {i}: reset obs differs"
            );
            let mut ended = false;
            for (k, a) in rows.iter().enumerate() {
                let want = &trace[k + 1][i];
                if ended && mode == AutoReset::NextStep {
                    let o = e.reset(None, &StartState::default()).unwrap();
                    // The whole record: its obs, the reset flag and the reset info.
                    let rec = Record {
                        obs: o,
                        reset: true,
                        info: e.reset_info(),
                        ..Default::default()
                    };
                    assert_eq!(want, &fp(&rec), "{task} env {i} step {k}: NextStep reset");
                    ended = false;
                    continue;
                }
                let r = e.step([a[0], a[1]]).unwrap();
                let done = r.terminated || r.truncated;
                if mode == AutoReset::SameStep && done {
                    let o = e.reset(None, &StartState::default()).unwrap();
                    let rec = Record {
                        obs: o,
                        reward: r.reward,
                        terminated: r.terminated,
                        truncated: r.truncated,
                        reset: true,
                        final_obs: r.obs,
                        info: e.reset_info(),
                        final_info: r.info,
                    };
                    assert_eq!(want, &fp(&rec), "{task} env {i} step {k} (same-step)");
                } else {
                    assert_eq!(want, &fp_step(&r), "{task} env {i} step {k}");
                    ended = done;
                }
            }
        }
    });
}

#[test]
fn next_step_reset_after_done() {
    let (task, horizon) = ("takeoff", 6);
    let n = 3;
    let (mut b, mut twins) = batch_and_twins(task, horizon, n, 2, AutoReset::NextStep);
    let act = vec![0.3; 2 * n];
    for k in 0..horizon as usize {
        b.step(&act).unwrap();
        let last = k + 1 == horizon as usize;
        for (i, r) in b.records().iter().enumerate() {
            assert!(!r.reset);
            assert_eq!(r.info.beat, k as u64 + 1);
            assert_eq!(r.truncated || r.terminated, last, "step {k}: {r:?}");
            assert_eq!(fp(r), fp_step(&twins[i].step([0.3, 0.3]).unwrap()));
        }
    }
    assert!(b.envs().iter().all(|e| e.phase() == Phase::Ended));
    // The next step resets instead of stepping; its action (here: out of range) is ignored.
    let mut other = batch(task, horizon, n, 1, AutoReset::NextStep);
    other.reset(Some(SEED), None).unwrap();
    for _ in 0..horizon {
        other.step(&act).unwrap();
    }
    b.step(&vec![0.9; 2 * n]).unwrap();
    other.step(&vec![-5.0; 2 * n]).unwrap();
    for (i, r) in b.records().iter().enumerate() {
        assert!(r.reset);
        assert_eq!(r.reward.to_bits(), 0.0f64.to_bits());
        assert!(!r.terminated && !r.truncated);
        assert_eq!(r.info.beat, 0);
        assert_eq!(r.info.t, 0.0);
        assert_eq!(bits(&r.final_obs), [0; OBS_DIM]);
        let o = twins[i].reset(None, &StartState::default()).unwrap();
        assert_eq!(bits(&r.obs), bits(&o), "env {i}: reset obs != single env's");
        assert_eq!(bits(&r.obs), bits(&b.envs()[i].observe()));
        assert_eq!(
            fp(r),
            fp(&other.records()[i]),
            "the ignored action mattered"
        );
    }
    assert!(b.envs().iter().all(|e| e.phase() == Phase::Running));
    // And then the new episode runs normally.
    b.step(&act).unwrap();
    for (i, r) in b.records().iter().enumerate() {
        assert!(!r.reset);
        assert_eq!(r.info.beat, 1);
        assert_eq!(fp(r), fp_step(&twins[i].step([0.3, 0.3]).unwrap()));
    }
}

#[test]
fn same_step_reset_reports_final_obs() {
    let (task, horizon) = ("takeoff", 5);
    let n = 4;
    let (mut b, mut twins) = batch_and_twins(task, horizon, n, 3, AutoReset::SameStep);
    let act = [-0.2, 0.4];
    let flat: Vec<f64> = (0..n).flat_map(|_| act).collect();
    for episode in 0..2 {
        for k in 0..horizon as usize {
            b.step(&flat).unwrap();
            let last = k + 1 == horizon as usize;
            for (i, r) in b.records().iter().enumerate() {
                let s = twins[i].step(act).unwrap();
                // A done env's info is that of its reset state; the step's is in final_info.
                let step_info = if last { &r.final_info } else { &r.info };
                assert_eq!(step_info.beat, k as u64 + 1);
                assert_eq!(r.reward.to_bits(), s.reward.to_bits());
                assert_eq!((r.terminated, r.truncated), (s.terminated, s.truncated));
                assert_eq!(format!("{:?}", step_info), format!("{:?}", s.info));
                if last {
                    assert!(
                        r.truncated,
                        "episode {episode}: horizon {horizon} truncates"
                    );
                    assert!(r.reset);
                    assert_eq!(
                        bits(&r.final_obs),
                        bits(&s.obs),
                        "final_obs is the last obs"
                    );
                    let o = twins[i].reset(None, &StartState::default()).unwrap();
                    assert_eq!(bits(&r.obs), bits(&o), "obs is a fresh reset");
                    assert_ne!(bits(&r.obs), bits(&r.final_obs));
                    assert_eq!(b.envs()[i].phase(), Phase::Running);
                    assert_eq!(b.envs()[i].state().t, 0.0);
                } else {
                    assert!(!r.reset && !r.terminated && !r.truncated);
                    assert_eq!(bits(&r.obs), bits(&s.obs));
                }
            }
        }
    }
}

#[test]
fn non_finite_action_in_one_env_changes_no_env() {
    let n = 5;
    let actions = action_stream(n, 40);
    for mode in [
        AutoReset::NextStep,
        AutoReset::SameStep,
        AutoReset::Disabled,
    ] {
        // Horizon 12: some steps of the stream meet an env that has just ended (NextStep).
        let horizon = if mode == AutoReset::Disabled { 200 } else { 12 };
        let mut b = batch("takeoff", horizon, n, 2, mode);
        let mut twin = batch("takeoff", horizon, n, 1, mode);
        b.reset(Some(SEED), None).unwrap();
        twin.reset(Some(SEED), None).unwrap();
        for (k, a) in actions.iter().enumerate() {
            if k % 3 == 0 {
                let before = snaps_fp(&b);
                let recs_before: Vec<String> = b.records().iter().map(fp).collect();
                for (bad_env, comp, v) in [
                    (k % n, 0, f64::NAN),
                    ((k + 2) % n, 1, f64::INFINITY),
                    (n - 1, 0, f64::NEG_INFINITY),
                ] {
                    let mut bad = a.clone();
                    bad[2 * bad_env + comp] = v;
                    let err = b.step(&bad).unwrap_err();
                    assert!(matches!(err, SimError::Action(_)), "{mode:?}: {err:?}");
                    assert!(
                        err.to_string()
                            .contains(&format!("actions[{bad_env}, {comp}]")),
                        "the error names the env: {err}"
                    );
                    assert_eq!(snaps_fp(&b), before, "{mode:?} step {k}: an env changed");
                }
                // Wrong length.
                assert!(matches!(b.step(&a[..2 * n - 1]), Err(SimError::Action(_))));
                assert!(b.step(&[a.clone(), vec![0.0, 0.0]].concat()).is_err());
                assert_eq!(snaps_fp(&b), before);
                let recs_after: Vec<String> = b.records().iter().map(fp).collect();
                assert_eq!(recs_after, recs_before, "{mode:?}: records changed");
            }
            b.step(a).unwrap();
            twin.step(a).unwrap();
            let got: Vec<String> = b.records().iter().map(fp).collect();
            let want: Vec<String> = twin.records().iter().map(fp).collect();
            assert_eq!(got, want, "{mode:?} step {k}: differs from the twin");
        }
        assert_eq!(snaps_fp(&b), snaps_fp(&twin));
    }
}

#[test]
fn disabled_mode_refuses_to_step_an_ended_env() {
    let n = 3;
    let horizon = 4;
    let mut b = batch("skim", horizon, n, 2, AutoReset::Disabled);
    assert_eq!(b.autoreset(), AutoReset::Disabled);
    // Before any reset: an error for every mode.
    for mode in [
        AutoReset::NextStep,
        AutoReset::SameStep,
        AutoReset::Disabled,
    ] {
        let mut fresh = batch("skim", horizon, n, 1, mode);
        let err = fresh.step(&vec![0.0; 2 * n]).unwrap_err();
        assert!(matches!(err, SimError::State(_)), "{mode:?}: {err:?}");
    }
    b.reset(Some(SEED), None).unwrap();
    let act = vec![-0.5; 2 * n];
    for k in 0..horizon {
        b.step(&act).unwrap();
        let done = k + 1 == horizon;
        for r in b.records() {
            assert!(!r.reset);
            assert_eq!(r.truncated || r.terminated, done);
        }
    }
    assert!(b.envs().iter().all(|e| e.phase() == Phase::Ended));
    let before = snaps_fp(&b);
    let err = b.step(&act).unwrap_err();
    assert!(matches!(err, SimError::State(_)), "{err:?}");
    assert!(err.to_string().contains("env 0"), "{err}");
    assert_eq!(snaps_fp(&b), before);

    // Only one env ended (the others were reset with a later start): still an error, and the
    // running envs do not move.
    b.reset(Some(SEED), None).unwrap();
    b.step(&act).unwrap();
    let mut snaps: Vec<EnvSnapshot> = b.envs().iter().map(|e| e.snapshot()).collect();
    snaps[1].phase = Phase::Ended;
    b.restore(&snaps).unwrap();
    let before = snaps_fp(&b);
    let err = b.step(&act).unwrap_err();
    assert!(err.to_string().contains("env 1"), "{err}");
    assert_eq!(snaps_fp(&b), before);

    // A reset makes it usable again, the same as a fresh batch.
    b.reset(Some(SEED), None).unwrap();
    let mut c = batch("skim", horizon, n, 1, AutoReset::Disabled);
    c.reset(Some(SEED), None).unwrap();
    b.step(&act).unwrap();
    c.step(&act).unwrap();
    let rb: Vec<String> = b.records().iter().map(fp).collect();
    let rc: Vec<String> = c.records().iter().map(fp).collect();
    assert_eq!(rb, rc);
}

#[test]
fn reset_seeds_starts_and_bad_sizes() {
    assert!(BatchEnv::new(cfg("takeoff", 10), 0, Some(1), AutoReset::NextStep).is_err());
    assert!(BatchEnv::new(cfg("takeoff", 10), 2, Some(0), AutoReset::NextStep).is_err());
    let n = 4;
    let mut b = batch("takeoff", 10, n, 2, AutoReset::NextStep);
    assert_eq!(b.len(), n);
    assert!(!b.is_empty());
    b.reset(Some(SEED), None).unwrap();
    for (i, env) in b.envs().iter().enumerate() {
        let e = twin("takeoff", 10, i);
        assert_eq!(
            format!("{:?}", env.snapshot()),
            format!("{:?}", e.snapshot())
        );
    }
    // Explicit start states, per env.
    let starts: Vec<StartState> = (0..n)
        .map(|i| StartState {
            ydot: Some(0.01 * i as f64),
            x: Some(i as f64 * 1e-3),
            ..Default::default()
        })
        .collect();
    b.reset(Some(SEED), Some(&starts)).unwrap();
    for (i, env) in b.envs().iter().enumerate() {
        assert_eq!(env.state().u[3], 0.01 * i as f64);
        assert_eq!(env.state().u[0], i as f64 * 1e-3);
    }
    // Wrong number of starts, or an impossible start in one env: an error, nothing changes.
    let before = snaps_fp(&b);
    assert!(matches!(
        b.reset(Some(1), Some(&starts[..n - 1])),
        Err(SimError::Input(_))
    ));
    let mut bad = starts.clone();
    bad[2].y = Some(1.0); // far above the meniscus height
    assert!(b.reset(Some(1), Some(&bad)).is_err());
    assert_eq!(snaps_fp(&b), before);
    // An unseeded reset continues every env's own stream.
    let mut e0 = single("takeoff", 10);
    e0.reset(Some(SEED), &StartState::default()).unwrap();
    let mut b2 = batch("takeoff", 10, 1, 1, AutoReset::NextStep);
    b2.reset(Some(SEED), None).unwrap();
    b2.reset(None, None).unwrap();
    let o = e0.reset(None, &StartState::default()).unwrap();
    assert_eq!(bits(&b2.records()[0].obs), bits(&o));
}

/// Regression: a failed reset (one impossible start) changes neither the envs nor `records()`.
#[test]
fn failed_reset_keeps_the_records() {
    let n = 4;
    let mut b = running_batch("takeoff", 10, n, AutoReset::NextStep);
    let before: Vec<String> = b.records().iter().map(fp).collect();
    let mut bad = vec![StartState::default(); n];
    bad[2].y = Some(1.0); // env 2 above the meniscus: the reset fails
    assert!(b.reset(Some(1), Some(&bad)).is_err());
    let after: Vec<String> = b.records().iter().map(fp).collect();
    assert_eq!(before, after);
}

/// What one env costs a batch: the env and its record, twice (the staging buffers that make a
/// step all or nothing). Pinned, so that it cannot grow unnoticed (docs/reliability.md).
#[test]
fn an_env_costs_a_batch_under_3_kib() {
    use skimmer::batch::{BatchEnv, Record};
    let per_env = skimmer::batch::bytes_per_env();
    assert_eq!(
        per_env,
        2 * (std::mem::size_of::<skimmer::env::Env>() + std::mem::size_of::<Record>())
    );
    assert!(per_env <= 3 * 1024, "{per_env} bytes per env");
    let _ = BatchEnv::new; // the type it is about
}

/// A batch of at most one chunk's worth of envs (8) runs on the calling thread alone:
/// handing a few envs to another thread costs more than stepping them.
#[test]
fn a_small_batch_steps_on_the_calling_thread_alone() {
    let cfg = || TaskConfig::builtin("takeoff", &toml::Table::new()).unwrap();
    for (n, alone) in [(1, true), (4, true), (8, true), (9, false), (256, false)] {
        let mut b = BatchEnv::new(cfg(), n, Some(2), AutoReset::NextStep).unwrap();
        b.reset(Some(0), None).unwrap();
        for _ in 0..5 {
            b.step(&vec![0.3; 2 * n]).unwrap();
            assert_eq!(b.chunks() == 1, alone, "n = {n}: {} chunks", b.chunks());
            if alone {
                assert_eq!(b.helpers_of_last_job(), 0, "n = {n}");
            } else {
                assert!(b.helpers_of_last_job() <= 1, "n = {n}");
            }
        }
    }
}

/// Envs of a batch split into several chunks: [`N`] fits one chunk, so the other tests never
/// copy a chunk that starts past env 0 into the staging buffer.
const MANY: usize = 35;

/// A batch of several chunks is its envs, each a batch of one seeded s + i fed its row, for any
/// thread count (a staging copy taken from the wrong offset once passed every Rust test).
#[test]
fn a_batch_of_several_chunks_is_its_envs_one_by_one() {
    let actions = action_stream(MANY, 40);
    for (task, horizon) in [("takeoff", 30), ("skim", 40)] {
        let mut b1 = batch(task, horizon, MANY, 1, AutoReset::NextStep);
        assert!(b1.chunks() > 2, "{} chunks", b1.chunks());
        let (trace, _) = run(&mut b1, SEED, &actions);
        for threads in [2, 3] {
            let mut b = batch(task, horizon, MANY, threads, AutoReset::NextStep);
            assert_eq!(
                run(&mut b, SEED, &actions).0,
                trace,
                "{task}: threads = {threads}"
            );
        }
        for i in 0..MANY {
            let rows: Vec<Vec<f64>> = actions
                .iter()
                .map(|a| a[2 * i..2 * i + 2].to_vec())
                .collect();
            let mut one = batch(task, horizon, 1, 1, AutoReset::NextStep);
            let (t1, _) = run(&mut one, SEED + i as u64, &rows);
            let col: Vec<&String> = trace.iter().map(|r| &r[i]).collect();
            let col1: Vec<&String> = t1.iter().map(|r| &r[0]).collect();
            assert_eq!(col, col1, "{task}: env {i} of {MANY}");
        }
    }
}

/// A reset's record of env i is a single env's reset seeded s + i: its observation, its
/// reset info, and `reset` set (so a caller knows the episode is new).
#[test]
fn a_reset_record_is_the_single_envs_reset() {
    for task in ["takeoff", "skim"] {
        let (b, twins) = batch_and_twins(task, 30, MANY, 2, AutoReset::NextStep);
        for (i, (rec, e)) in b.records().iter().zip(&twins).enumerate() {
            let mut fresh = single(task, 30);
            let obs = fresh
                .reset(Some(SEED + i as u64), &StartState::default())
                .unwrap();
            let want = Record {
                obs,
                reset: true,
                info: e.reset_info(),
                ..Default::default()
            };
            assert_eq!(fp(rec), fp(&want), "{task}: env {i}");
        }
    }
}

/// `steps()` counts the successful steps, and only those.
#[test]
fn the_step_counter_counts_successful_steps() {
    let n = 3;
    let mut b = batch("takeoff", 30, n, 1, AutoReset::NextStep);
    assert_eq!(b.steps(), 0);
    b.reset(Some(SEED), None).unwrap();
    for k in 1..=4 {
        b.step(&vec![0.2; 2 * n]).unwrap();
        assert_eq!(b.steps(), k);
    }
    assert!(b.step(&[f64::NAN; 6]).is_err());
    assert_eq!(b.steps(), 4, "a refused step is not counted");
    b.reset(Some(SEED), None).unwrap();
    assert_eq!(b.steps(), 4, "a reset is not a step");
}

/// The modes' names are gymnasium's, and each maps back to its mode.
#[test]
fn autoreset_modes_are_named_as_in_gymnasium() {
    for (mode, name) in [
        (AutoReset::NextStep, "next_step"),
        (AutoReset::SameStep, "same_step"),
        (AutoReset::Disabled, "disabled"),
    ] {
        assert_eq!(mode.name(), name);
        assert_eq!(AutoReset::from_name(name), Some(mode));
    }
    for bad in ["", "NextStep", "next-step", "same"] {
        assert_eq!(AutoReset::from_name(bad), None, "{bad:?}");
    }
}

/// A same-step batch never holds an ended env, so it refuses to restore one, naming it, and
/// changes nothing; a state of a running env restores.
#[test]
fn a_same_step_batch_refuses_an_ended_state_and_takes_a_running_one() {
    let n = 3;
    let mut b = running_batch("skim", 40, n, AutoReset::SameStep);
    let running = snaps(&b);
    let mut ended = running.clone();
    ended[2].phase = Phase::Ended;
    let before = snaps_fp(&b);
    let err = b.restore(&ended).unwrap_err();
    assert!(
        err.to_string().contains("state 2") && err.to_string().contains("ended"),
        "{err}"
    );
    assert_eq!(snaps_fp(&b), before);
    b.step(&vec![0.1; 2 * n]).unwrap();
    b.restore(&running).unwrap();
    assert_eq!(snaps_fp(&b), before, "a running env's state restores");
}

/// A batch of several chunks on two threads times its first step spread over the workers and
/// its second on the calling thread alone (`src/spread.rs`), then goes the cheaper way; which way
/// a step went moves no bit (the steps above are the same for any thread count), and a step on
/// the calling thread alone had no helper. A batch with no choice (one thread, or one chunk)
/// times nothing.
#[test]
fn a_batch_times_both_ways_of_stepping_before_it_chooses() {
    let n = 64;
    let mut b = batch("takeoff", 200, n, 2, AutoReset::NextStep);
    b.reset(Some(0), None).unwrap();
    assert_eq!(b.step_costs(), (None, None), "a reset is not timed");
    let t0 = std::time::Instant::now();
    b.step(&vec![0.3; 2 * n]).unwrap();
    let outside = t0.elapsed().as_nanos() as f64 / n as f64; // ns per env, timed around the step
    let (alone, spread) = b.step_costs();
    assert!(alone.is_none(), "{:?}", b.step_costs());
    // The cost is per env and timed inside the step: at most what the step took per env seen
    // from outside, and at least what an env step takes on any machine (tens of evaluations).
    let spread = spread.expect("timed");
    assert!(
        (100.0..=outside).contains(&spread),
        "{spread} ns per env, {outside} outside"
    );
    b.step(&vec![0.3; 2 * n]).unwrap();
    assert_eq!(
        b.helpers_of_last_job(),
        0,
        "the second step runs on the calling thread"
    );
    assert!(b.step_costs().0.is_some_and(|a| a > 0.0));
    let twin = {
        let mut t = batch("takeoff", 200, n, 1, AutoReset::NextStep);
        t.reset(Some(0), None).unwrap();
        for _ in 0..2 {
            t.step(&vec![0.3; 2 * n]).unwrap();
        }
        assert_eq!(
            t.step_costs(),
            (None, None),
            "one thread: no choice, nothing timed"
        );
        t
    };
    let fps = |x: &BatchEnv| x.records().iter().map(fp).collect::<Vec<_>>();
    assert_eq!(fps(&b), fps(&twin));
    let mut small = batch("takeoff", 200, 8, 2, AutoReset::NextStep);
    small.reset(Some(0), None).unwrap();
    small.step(&[0.3; 16]).unwrap();
    assert_eq!(small.step_costs(), (None, None), "one chunk: no choice");
}
