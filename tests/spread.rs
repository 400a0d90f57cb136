//! The choice between a batch step spread over the workers and one on the calling thread alone
//! (`src/spread.rs`), from injected costs: no clock, so no test here depends on the machine.

use skimmer::spread::{Chooser, Way, PROBE_EVERY};

/// A chooser that has timed one step spread (cost `spread`) and one alone (cost `alone`).
fn timed(spread: f64, alone: f64) -> Chooser {
    let mut c = Chooser::default();
    c.record(Way::Spread, spread);
    c.record(Way::Alone, alone);
    c
}

#[test]
fn each_way_is_timed_once_then_the_cheaper_is_taken_and_the_other_probed() {
    let mut c = Chooser::default();
    assert_eq!(c.choose(), Way::Spread);
    c.record(Way::Spread, 100.0);
    assert_eq!(c.choose(), Way::Alone);
    c.record(Way::Alone, 60.0); // a busy neighbour: alone is cheaper
    let ways: Vec<Way> = (3..=2 * PROBE_EVERY).map(|_| c.choose()).collect();
    for (k, w) in (3..=2 * PROBE_EVERY).zip(&ways) {
        let want = if k % PROBE_EVERY == 0 {
            Way::Spread
        } else {
            Way::Alone
        };
        assert_eq!(*w, want, "step {k}");
    }
    assert_eq!(c.best(), Way::Alone);
}

#[test]
fn the_running_cost_follows_a_neighbour_that_leaves() {
    let mut c = timed(100.0, 60.0);
    assert_eq!(c.best(), Way::Alone);
    // the neighbour leaves: spread steps now cost 30; a few probes bring the average under 60
    let mut probes = 0;
    while c.best() == Way::Alone {
        c.record(Way::Spread, 30.0);
        probes += 1;
        assert!(probes < 10, "the average never moved");
    }
    assert_eq!(probes, 3); // 100 → 82.5 → 69.4 → 59.5 with weight 1/4
    let (alone, spread) = c.costs();
    assert_eq!(alone, Some(60.0));
    assert!((spread.unwrap() - 59.53125).abs() < 1e-12);
}

#[test]
fn a_cost_that_is_not_a_time_is_ignored() {
    let mut c = Chooser::default();
    c.record(Way::Spread, f64::NAN);
    c.record(Way::Spread, -1.0);
    c.record(Way::Alone, f64::INFINITY);
    assert_eq!(c.costs(), (None, None));
    assert_eq!(c.best(), Way::Spread);
}

#[test]
fn a_tie_goes_to_the_workers() {
    // Equal costs: spread (the way a batch starts with, and the one that scales with cores).
    let mut c = timed(50.0, 50.0);
    assert_eq!(c.best(), Way::Spread);
    c.choose(); // step 1 of the count: not a probe
    assert_eq!(c.choose(), Way::Spread);
}
