//! Throughput of the Rust core: wingbeats per second of one env-like run on one core.
//! Run: `cargo bench --bench core` (a script, not a test).

use skimmer::{simulate, Params, SimSetup, SolverOptions};
use std::time::Instant;

fn main() {
    println!(
        "{:>8} {:>6} {:>14} {:>10} {:>10} {:>10}",
        "rtol", "q", "wingbeats/s", "steps/wb", "rhs/wb", "events/wb"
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
            println!(
                "{:>8.0e} {:>6} {:>14.0} {:>10.1} {:>10.1} {:>10.2}",
                rtol,
                q,
                n as f64 / dt,
                (s.steps + s.rejected) as f64 / n as f64,
                s.rhs_evals as f64 / n as f64,
                s.events as f64 / n as f64
            );
        }
    }
}
