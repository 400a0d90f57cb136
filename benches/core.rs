//! Throughput of the Rust core on one core (a script, not a test): `cargo bench --bench core`.
//!
//! 1. Open-loop `simulate` at fixed q (p = 1, from y = −H/2), per tolerance: wingbeats/s and the
//!    integrator's work per wingbeat.
//! 2. One `Env` stepped in Rust at its task's default tolerance, under random and constant actions.
//! 3. The native batch in Rust alone, N = 256, 1 and 2 threads.
//!
//! `cargo bench --bench core -- batch` prints only the batch rows, for N = 32, 256 and 1024 (the
//! Rust side of `benches/batch_overhead.py`); `cargo bench --bench core -- one Q RTOL N` one
//! open-loop run (what `benches/instructions.sh` counts); `cargo bench --bench core -- lanes`
//! whether stepping several states in lockstep makes a step cheaper (the latency question).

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
/// `benches/instructions.sh` counts under callgrind).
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

/// `cargo bench --bench core -- lanes`: the same fixed-step DOPRI5 work on 1, 2 and 4
/// independent states stepped in lockstep, stage by stage, on one core. Each stage of one state
/// waits for the previous stage; states in lockstep give the core independent chains to overlap.
/// If a lane-step gets cheaper with more lanes, a wingbeat is bound by that chain's latency,
/// and stepping several envs together is the way to a faster batch (docs/physics.md).
fn lanes() {
    println!(
        "{:>6} {:>18} {:>12}",
        "lanes", "ns per lane-step", "vs 1 lane"
    );
    let m = skimmer::Model::new(Params::default());
    let mut one = 0.0;
    let mut best = [f64::INFINITY; 3];
    for _ in 0..5 {
        best[0] = best[0].min(lockstep::<1>(&m));
        best[1] = best[1].min(lockstep::<2>(&m));
        best[2] = best[2].min(lockstep::<4>(&m));
    }
    for (ns, lanes) in best.iter().zip([1, 2, 4]) {
        if lanes == 1 {
            one = *ns;
        }
        println!("{lanes:>6} {ns:>18.1} {:>11.2}x", one / ns);
    }
}

/// Nanoseconds per lane-step of `L` states (x, ẋ, y, ẏ, W) stepped together: attached on the
/// lower meniscus branch, wave drag on, the stroke phase shifted per lane (no shared sines).
fn lockstep<const L: usize>(m: &skimmer::Model) -> f64 {
    use skimmer::integrate::dopri5::{A2, A3, A4, A5, A6, B, C};
    use skimmer::model::contact::Mode;
    use skimmer::model::forces::Branch;
    use skimmer::model::rhs::rhs_given_lift;
    use skimmer::model::state::{State, Wing};
    let wings: [Wing; L] = std::array::from_fn(|l| Wing {
        lift: 1.5 * m.weight,
        p: 1.0,
        r: m.params.r,
        phi: 0.1 * l as f64,
    });
    let mode = Mode::Free(Branch::Lower);
    let f = |t: f64, u: &[State; L]| -> [State; L] {
        std::array::from_fn(|l| {
            let ly = wings[l].lift_y(m, t, true);
            rhs_given_lift(m, &wings[l], mode, true, ly, &u[l])
        })
    };
    let comb = |u: &[State; L], h: f64, a: &[f64], ks: &[&[State; L]]| -> [State; L] {
        std::array::from_fn(|l| {
            std::array::from_fn(|i| {
                let mut s = a[0] * ks[0][l][i];
                for j in 1..a.len() {
                    s += a[j] * ks[j][l][i];
                }
                u[l][i] + h * s
            })
        })
    };
    let h = m.period() / 20.0;
    let steps = 200_000 / L;
    let mut u: [State; L] = std::array::from_fn(|l| {
        [
            0.0,
            1.05 * m.params.c_min,
            (-0.5 - 0.01 * l as f64) * m.h_max,
            0.0,
            0.0,
        ]
    });
    let t0 = Instant::now();
    let mut t = 0.0;
    let mut k1 = f(t, &u);
    for _ in 0..steps {
        let k2 = f(t + C[0] * h, &comb(&u, h, &A2, &[&k1]));
        let k3 = f(t + C[1] * h, &comb(&u, h, &A3, &[&k1, &k2]));
        let k4 = f(t + C[2] * h, &comb(&u, h, &A4, &[&k1, &k2, &k3]));
        let k5 = f(t + C[3] * h, &comb(&u, h, &A5, &[&k1, &k2, &k3, &k4]));
        let k6 = f(t + h, &comb(&u, h, &A6, &[&k1, &k2, &k3, &k4, &k5]));
        u = comb(&u, h, &B, &[&k1, &k3, &k4, &k5, &k6]);
        t += h;
        k1 = f(t, &u);
    }
    let ns = t0.elapsed().as_secs_f64() * 1e9 / (steps * L) as f64;
    assert!(
        u.iter().flatten().all(|v| v.is_finite()),
        "a lane left the finite range"
    );
    std::hint::black_box(u);
    ns
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "lanes") {
        lanes();
        return;
    }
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
