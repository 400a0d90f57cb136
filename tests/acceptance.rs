//! Issue 2's acceptance behaviours (4 legs, f = 116 Hz, r = 0.15, φ = π/2, from rest, p = 1).

use skimmer::{simulate, Model, Params, SimSetup};

fn run(q: f64, n: usize) -> skimmer::SimResult {
    let setup = SimSetup::new(Params::default());
    simulate(&setup, &[q], &[1.0], n).unwrap()
}

#[test]
fn q_0_8_rests_on_minus_h_period_one() {
    let res = run(0.8, 200);
    let m = Model::new(Params::default());
    // Lift never beats weight: the claw stays on the switch y = -H, exactly.
    for k in 0..=200 {
        assert_eq!(res.beats.y[k], -m.h_max);
        assert_eq!(res.beats.ydot[k], 0.0);
        assert!(res.beats.attached[k]);
    }
    assert!(res.takeoff_times.is_empty());
}

#[test]
fn q_1_5_stays_aperiodic_and_attached_for_300_beats() {
    let res = run(1.5, 300);
    let m = Model::new(Params::default());
    assert!(res.beats.attached.iter().all(|&a| a));
    assert!(res.takeoff_times.is_empty());
    // Aperiodic: after transients the stroboscopic y never repeats with any period up to 20.
    let tail: Vec<f64> = res.beats.y[100..].to_vec();
    for period in 1..=20 {
        let mut max_gap: f64 = 0.0;
        for k in period..tail.len() {
            max_gap = max_gap.max((tail[k] - tail[k - period]).abs());
        }
        assert!(
            max_gap > 0.05 * m.h_max,
            "looks periodic with period {period}: gap {max_gap:e}"
        );
    }
    // It explores the meniscus: the band visited is a sizeable part of [-H, H].
    let lo = tail.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = tail.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    eprintln!("q=1.5: y/H in [{}, {}]", lo / m.h_max, hi / m.h_max);
    assert!(hi - lo > 0.3 * m.h_max);
}

#[test]
fn q_6_5_breaks_in_the_second_downstroke() {
    let res = run(6.5, 4);
    let f = Params::default().frequency;
    eprintln!(
        "q=6.5 takeoff times {:?} (x f: {:?})",
        res.takeoff_times,
        res.takeoff_times.iter().map(|t| t * f).collect::<Vec<_>>()
    );
    let t0 = res.takeoff_times[0];
    assert!(t0 > 1.0 / f && t0 < 2.0 / f, "first break at {t0}");
    // The claw is thrown up by the second downstroke (t f in [0.75, 1.25]) and crosses +H just
    // after it ends (the model of docs/model.md gives t f = 1.267).
    assert!(
        t0 * f > 0.75 && t0 * f < 1.3,
        "first break at t f = {}",
        t0 * f
    );
    assert!(res.beats.attached[1] && !res.beats.attached[2]);
}
