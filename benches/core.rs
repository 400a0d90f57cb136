//! Throughput of the Rust core on one core (a script, not a test): `cargo bench --bench core`.
//!
//! 1. Open-loop `simulate` at fixed q (p = 1, from y = −H/2), per tolerance: wingbeats/s and the
//!    integrator's work per wingbeat.
//! 2. One `Env` stepped in Rust at its task's default tolerance, under random and constant actions.
//! 3. The native batch in Rust alone, N = 256, 1 and 2 threads.
//!
//! `cargo bench --bench core -- batch` prints only the batch rows, for N = 32, 256 and 1024 (the
//! Rust side of `benches/batch_overhead.py`); `cargo bench --bench core -- one Q RTOL N` one
//! open-loop run (what `benches/core_ab.py --instructions` counts).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skimmer::env::{Env, StartState};
use skimmer::{simulate, Params, SimSetup, SolverOptions, TaskConfig};
use std::time::Instant;

fn open_loop() {
    println!(
        "{:>8} {:>6} {:>14} {:>10} {:>10} {:>10} {:>11}",
        "rtol", "q", "wingbeats/s", "steps/wb", "rhs/wb", "events/wb", "rejected/wb"
    );
    for &rtol in &[1e-6, 1e-8, 1e-10] {
        for &q in &[0.8, 1.5, 2.5] {
            let mut setup = SimSetup::new(Params::default());
            setup.solver = SolverOptions::with_rtol(rtol);
            setup.y0 = Some(-0.5 * skimmer::Model::new(Params::default()).h_max);
            let n = 20_000;
            let t0 = Instant::now();
            let res = simulate(&setup, &[q], &[1.0], n).unwrap();
            let dt = t0.elapsed().as_secs_f64();
            let s = res.stats;
            let per = |v: u64| v as f64 / n as f64;
            println!(
                "{:>8.0e} {:>6} {:>14.0} {:>10.1} {:>10.1} {:>10.2} {:>11.2}",
                rtol,
                q,
                n as f64 / dt,
                per(s.steps + s.rejected),
                per(s.rhs_evals),
                per(s.events),
                per(s.rejected)
            );
        }
    }
}

fn env_rows() {
    println!(
        "\n{:>8} {:>22} {:>8} {:>14} {:>10}",
        "task", "policy", "rtol", "wingbeats/s", "rhs/wb"
    );
    type Policy = fn(&mut ChaCha8Rng, &[f32; 4]) -> [f64; 2];
    let cases: [(&str, &str, Policy); 4] = [
        ("takeoff", "random", |r, _| {
            [r.random_range(-1.0..1.0), r.random_range(-1.0..1.0)]
        }),
        ("takeoff", "resonance pumping", |_, o| {
            if o[1] > 0.0 || o[3] < 0.5 {
                [1.0, -1.0]
            } else {
                [-1.0, -1.0]
            }
        }),
        ("skim", "random", |r, _| {
            [r.random_range(-1.0..1.0), r.random_range(-1.0..1.0)]
        }),
        ("skim", "q=2.5, p=2", |_, _| [0.25, 1.0]),
    ];
    for (task, name, policy) in cases {
        let cfg = TaskConfig::builtin(task, &toml::Table::new()).unwrap();
        let rtol = cfg.solver.rtol;
        let mut env = Env::new(cfg).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut obs = env.reset(Some(0), &StartState::default()).unwrap();
        let (mut beats, mut evals) = (0u64, 0u64);
        let t0 = Instant::now();
        while beats < 50_000 {
            let r = env.step(policy(&mut rng, &obs)).unwrap();
            beats += 1;
            evals += r.info.stats.rhs_evals;
            obs = r.obs;
            if r.terminated || r.truncated {
                obs = env.reset(None, &StartState::default()).unwrap();
            }
        }
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "{:>8} {:>22} {:>8.0e} {:>14.0} {:>10.1}",
            task,
            name,
            rtol,
            beats as f64 / dt,
            evals as f64 / beats as f64
        );
    }
}

/// 3. The native batch in Rust alone (no Python), random actions, N = `sizes`: the ceiling of the
///    Python-visible rate (`python -m skimmer.bench`).
fn batch_rows(sizes: &[usize]) {
    use skimmer::batch::{AutoReset, BatchEnv};
    println!(
        "\n{:>8} {:>6} {:>8} {:>14}",
        "task", "N", "threads", "env-steps/s"
    );
    for task in ["takeoff", "skim"] {
        for (&n, threads) in sizes.iter().flat_map(|n| [(n, 1), (n, 2)]) {
            let cfg = TaskConfig::builtin(task, &toml::Table::new()).unwrap();
            let mut b = BatchEnv::new(cfg, n, Some(threads), AutoReset::NextStep).unwrap();
            b.reset(Some(0), None).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let actions: Vec<Vec<f64>> = (0..64)
                .map(|_| (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect())
                .collect();
            let mut best = 0.0f64;
            for _ in 0..3 {
                let t0 = Instant::now();
                for a in &actions {
                    b.step(a).unwrap();
                }
                best = best.max((64 * n) as f64 / t0.elapsed().as_secs_f64());
            }
            println!("{task:>8} {n:>6} {threads:>8} {best:>14.0}");
        }
    }
}

/// `cargo bench --bench core -- one Q RTOL N`: one open-loop run and its row (the unit that
/// `benches/core_ab.py --instructions` counts under callgrind).
fn one(args: &[String]) {
    let num = |i: usize, d: f64| args.get(i).map_or(d, |s| s.parse().expect("a number"));
    let (q, rtol, n) = (num(0, 1.5), num(1, 1e-6), num(2, 2000.0) as usize);
    let mut setup = SimSetup::new(Params::default());
    setup.solver = SolverOptions::with_rtol(rtol);
    setup.y0 = Some(-0.5 * skimmer::Model::new(Params::default()).h_max);
    let t0 = Instant::now();
    let res = simulate(&setup, &[q], &[1.0], n).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let s = res.stats;
    let per = |v: u64| v as f64 / n as f64;
    // A digest of every wingbeat's start state: two builds whose digests differ integrate
    // different trajectories; equal digests make identical ones all but certain.
    let b = &res.beats;
    let mut digest: u64 = 0;
    for v in b.x.iter().chain(&b.xdot).chain(&b.y).chain(&b.ydot) {
        digest = digest.rotate_left(7) ^ v.to_bits();
    }
    println!(
        "q {q} rtol {rtol:e} wingbeats {n} wingbeats/s {:.0} rhs/wb {:.1} rejected/wb {:.2} \
         digest {digest:016x}",
        n as f64 / dt,
        per(s.rhs_evals),
        per(s.rejected)
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "one") {
        one(&args[i + 1..]);
        return;
    }
    if std::env::args().any(|a| a == "batch") {
        batch_rows(&[32, 256, 1024]);
        return;
    }
    open_loop();
    env_rows();
    batch_rows(&[256]);
}
