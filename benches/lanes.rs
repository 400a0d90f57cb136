//! Is a wingbeat bound by its work or by the latency of its stage chain? (a script, not a test):
//! `cargo bench --bench lanes`. The same fixed-step DOPRI5 work on 1, 2 and 4 independent
//! states side by side, stepped by one `dopri5::step`, on one core (docs/notes/integrator.md).

use skimmer::Params;
use std::time::Instant;

/// Each stage of one state waits for the previous stage; states in lockstep give the core
/// independent chains to overlap. If a lane-step gets cheaper with more lanes, a wingbeat is
/// bound by that chain's latency, and stepping several envs together makes the batch faster.
fn main() {
    println!(
        "{:>6} {:>18} {:>12}",
        "lanes", "ns per lane-step", "vs 1 lane"
    );
    let m = skimmer::Model::new(Params::default());
    let mut best = [f64::INFINITY; 3];
    for _ in 0..5 {
        best[0] = best[0].min(lockstep::<1, 5>(&m));
        best[1] = best[1].min(lockstep::<2, 10>(&m));
        best[2] = best[2].min(lockstep::<4, 20>(&m));
    }
    for (ns, lanes) in best.iter().zip([1, 2, 4]) {
        println!("{lanes:>6} {ns:>18.1} {:>11.2}x", best[0] / ns);
    }
}

/// Nanoseconds per lane-step of `L` states (x, ẋ, y, ẏ, W; `M` = 5L components side by side)
/// stepped by one `dopri5::step`: attached on the lower meniscus branch, wave drag on, the stroke
/// phase shifted per lane (no shared sines).
fn lockstep<const L: usize, const M: usize>(m: &skimmer::Model) -> f64 {
    use skimmer::integrate::dopri5;
    use skimmer::model::contact::Mode;
    use skimmer::model::forces::Branch;
    use skimmer::model::rhs::rhs;
    use skimmer::model::state::{State, Wing, N};
    assert_eq!(M, N * L);
    let wings: [Wing; L] = std::array::from_fn(|l| Wing {
        lift: 1.5 * m.weight,
        p: 1.0,
        r: m.params.r,
        phi: 0.1 * l as f64,
    });
    let mode = Mode::Free(Branch::Lower);
    let mut f = |t: f64, u: &[f64; M]| -> [f64; M] {
        let mut du = [0.0; M];
        for l in 0..L {
            let ul: State = u[N * l..N * (l + 1)].try_into().unwrap();
            du[N * l..N * (l + 1)].copy_from_slice(&rhs(m, &wings[l], mode, true, true, t, &ul));
        }
        du
    };
    let h = m.period() / 20.0;
    let steps = 200_000 / L;
    let mut u = [0.0; M];
    for l in 0..L {
        u[N * l + 1] = 1.05 * m.params.c_min;
        u[N * l + 2] = (-0.5 - 0.01 * l as f64) * m.h_max;
    }
    let t0 = Instant::now();
    let mut t = 0.0;
    let mut k1 = f(t, &u);
    for _ in 0..steps {
        let s = dopri5::step(&mut f, t, &u, &k1, h);
        (u, k1) = (s.u1, s.k7);
        t += h;
    }
    let ns = t0.elapsed().as_secs_f64() * 1e9 / (steps * L) as f64;
    assert!(
        u.iter().all(|v| v.is_finite()),
        "a lane left the finite range"
    );
    std::hint::black_box(u);
    ns
}
