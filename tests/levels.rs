//! Benchmark levels: each loads, its variation does what it says and nothing else, and its
//! states replay exactly.

use skimmer::env::{env_spec, env_specs, Env, EnvSnapshot, StartState, LEVELS};
use skimmer::TaskConfig;

fn load(name: &str, pairs: &[(&str, toml::Value)]) -> TaskConfig {
    let over: toml::Table = pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    TaskConfig::load(name, None, &over).unwrap()
}

fn run(
    env: &mut Env,
    seed: u64,
    beats: usize,
    action: impl Fn(usize) -> [f64; 2],
) -> Vec<skimmer::env::StepResult> {
    env.reset(Some(seed), &StartState::default()).unwrap();
    let mut out = Vec::new();
    for k in 0..beats {
        let r = env.step(action(k)).unwrap();
        let end = r.terminated || r.truncated;
        out.push(r);
        if end {
            break;
        }
    }
    out
}

#[test]
fn every_level_loads_and_differs_from_its_task_only_where_it_says() {
    assert!(LEVELS.len() >= 10);
    for spec in env_specs() {
        let cfg = load(spec.name, &[]);
        assert_eq!(cfg.task.name(), spec.task.name);
        let base = load(spec.task.name, &[]);
        let (a, b) = (cfg.to_table(), base.to_table());
        let changed: Vec<String> = a
            .iter()
            .flat_map(|(sec, v)| {
                let w = &b[sec];
                v.as_table()
                    .map(|t| {
                        t.iter()
                            .filter(|(k, x)| w.get(k.as_str()) != Some(*x))
                            .map(|(k, _)| format!("{sec}.{k}"))
                            .collect::<Vec<_>>()
                    })
                    .unwrap_or_default()
            })
            .collect();
        let mut expected: Vec<String> = spec.changes.keys().cloned().collect();
        let mut changed_sorted = changed.clone();
        changed_sorted.sort();
        expected.sort();
        assert_eq!(changed_sorted, expected, "{}", spec.name);
        if !spec.description.is_empty() {
            assert!(spec.doc().contains(&spec.description));
        }
    }
    // User overrides go on top of the level's, bare or dotted.
    let c = load("takeoff-noisy", &[("obs_noise", 0.05.into())]);
    assert_eq!(c.sensing.obs_noise, 0.05);
    let c = load("takeoff-2legs", &[("action.force_max", 2.5.into())]);
    assert_eq!((c.physics.n_legs, c.action.force_max), (2, 2.5));
    assert!(env_spec("takeoff-bogus").is_err());
}

#[test]
fn sensing_changes_what_is_seen_not_the_physics() {
    let a = |k: usize| [((k % 7) as f64) / 3.5 - 1.0, 0.2];
    let mut plain = Env::new(load("takeoff", &[])).unwrap();
    let reference = run(&mut plain, 5, 60, a);
    for level in ["takeoff-noisy", "takeoff-partial", "takeoff-delayed"] {
        let mut e = Env::new(load(level, &[])).unwrap();
        let got = run(&mut e, 5, 60, a);
        assert_eq!(got.len(), reference.len(), "{level}");
        let mut noise = Vec::new();
        for (k, (g, r)) in got.iter().zip(&reference).enumerate() {
            assert_eq!(g.info, r.info, "{level}: the physics moved at step {k}");
            assert_eq!(g.reward, r.reward);
            match level {
                "takeoff-partial" => {
                    assert_eq!([g.obs[0], g.obs[3]], [r.obs[0], r.obs[3]]);
                    assert_eq!([g.obs[1], g.obs[2]], [0.0, 0.0]);
                }
                "takeoff-delayed" if k > 0 => assert_eq!(g.obs, reference[k - 1].obs),
                "takeoff-noisy" => noise.extend((0..3).map(|i| f64::from(g.obs[i] - r.obs[i]))),
                _ => {}
            }
        }
        if level == "takeoff-noisy" {
            let n = noise.len() as f64;
            let mean = noise.iter().sum::<f64>() / n;
            let sd = (noise.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
            assert!(
                mean.abs() < 0.05 && (sd - 0.2).abs() < 0.04,
                "mean {mean}, sd {sd}"
            );
        }
    }
}

#[test]
fn actuation_limits_and_noise_act_on_q_and_p() {
    let mut e = Env::new(load("takeoff-sluggish", &[])).unwrap();
    let steps = run(&mut e, 1, 40, |k| {
        if k % 10 < 5 {
            [1.0, -1.0]
        } else {
            [-1.0, -1.0]
        }
    });
    let mut prev = 0.0;
    for s in &steps {
        assert!(
            (s.info.q - prev).abs() <= 0.5 + 1e-12,
            "{} -> {}",
            prev,
            s.info.q
        );
        prev = s.info.q;
    }
    // q = 4 asked for 5 wingbeats ramps up to 2.5, then down again by 0.5 per wingbeat
    assert_eq!(steps[4].info.q, 2.5);
    assert_eq!(steps[9].info.q, 0.0);
    let mut e = Env::new(load("takeoff-shaky", &[])).unwrap();
    let steps = run(&mut e, 1, 40, |_| [0.0, 0.0]); // q = 2, p = 0.5 asked
    let qs: Vec<f64> = steps.iter().map(|s| s.info.q).collect();
    assert!(qs.iter().any(|&q| q != 2.0) && qs.iter().all(|&q| q >= 0.0));
    for s in &steps {
        assert!(
            s.info.q * (1.0 + s.info.p * s.info.p).sqrt() <= 4.0 + 1e-12,
            "force cap"
        );
    }
}

#[test]
fn ripples_kick_an_attached_claw() {
    let mut plain = Env::new(load("skim", &[])).unwrap();
    let mut e = Env::new(load(
        "skim-ripples",
        &[("kick_prob", 1.0.into()), ("kick_ydot", 0.05.into())],
    ))
    .unwrap();
    let a = |_| [0.0, 0.0];
    let (r0, r1) = (run(&mut plain, 2, 30, a), run(&mut e, 2, 30, a));
    assert_ne!(
        r0[0].info.ydot, r1[0].info.ydot,
        "a kick at every wingbeat moves the claw"
    );
}

#[test]
fn the_domain_varies_per_episode_and_replays() {
    let mut e = Env::new(load("takeoff-random", &[])).unwrap();
    let mut rests = Vec::new();
    for seed in 0..6 {
        let r = run(&mut e, seed, 3, |_| [0.5, 0.0]);
        rests.push(r[0].info.y);
        assert!((e.model().params.sigma / 0.072 - 1.0).abs() <= 0.2 + 1e-12);
    }
    rests.dedup();
    assert!(rests.len() > 1, "every episode had the same physics");
    // A snapshot carries the episode's physics.
    let snap = e.snapshot();
    let mut twin = Env::new(load("takeoff-random", &[])).unwrap();
    twin.restore(&EnvSnapshot::from_bytes(&snap.to_bytes()).unwrap())
        .unwrap();
    assert_eq!(twin.model(), e.model());
    for _ in 0..5 {
        assert_eq!(
            format!("{:?}", e.step([0.7, 0.1])),
            format!("{:?}", twin.step([0.7, 0.1]))
        );
    }
}

#[test]
fn every_level_replays_through_its_state_bytes() {
    for spec in env_specs() {
        let mut a = Env::new(load(spec.name, &[])).unwrap();
        run(&mut a, 9, 7, |k| {
            [(k as f64 * 0.37).sin(), (k as f64 * 0.11).cos()]
        });
        let bytes = a.snapshot().to_bytes();
        let mut b = Env::new(load(spec.name, &[])).unwrap();
        b.restore(&EnvSnapshot::from_bytes(&bytes).unwrap())
            .unwrap();
        for k in 0..20 {
            let act = [(k as f64 * 0.3).cos(), 0.1];
            match (a.step(act), b.step(act)) {
                (Ok(x), Ok(y)) => assert_eq!(format!("{x:?}"), format!("{y:?}"), "{}", spec.name),
                (Err(_), Err(_)) => break,
                other => panic!("{}: diverged {other:?}", spec.name),
            }
        }
    }
}
