//! The contact state machine of `src/model/contact.rs`, function by function: the one-sided
//! fields of the Filippov construction, capture on a switch, the classification of a start,
//! the re-check of a sliding claw and the consistency of a state with its mode — each at the
//! ties (a field exactly zero, a speed exactly the capture speed, a height exactly on a bound)
//! where a strict and a non-strict comparison part.

use skimmer::model::contact::{
    classify, consistent, cross, pushes_in, recheck_sliding, side_acceleration, sides_at, Level,
    Mode,
};
use skimmer::model::forces::{gravity, surface_tension, Branch};
use skimmer::model::state::{State, Wing, YDOT};
use skimmer::{Meniscus, Model, Params, SimError};
use std::f64::consts::FRAC_PI_2;

fn model(meniscus: Meniscus, wetted: bool) -> Model {
    Model::new(Params {
        meniscus,
        wetted,
        ..Params::default()
    })
}

fn plain() -> Model {
    model(Meniscus::Literal, false)
}

/// A model whose capillary force F equals the weight m g to the last bit, so that with no lift
/// the field on the `Below` branch (S = +F) is exactly zero: the tie that separates `>` from
/// `>=`. With the symmetric reading S is also +F on the lower branch at y = −H (sech 0 = 1),
/// so both sides of that switch are exactly zero.
fn tied(meniscus: Meniscus) -> Model {
    let mut m = model(meniscus, false);
    m.f_max = m.weight;
    m
}

/// A wing whose vertical lift at t = 0 on the downstroke is exactly `lift_y` (sin(π/2) = 1).
fn wing(lift_y: f64) -> Wing {
    Wing {
        lift: lift_y,
        p: 0.4,
        r: 0.15,
        phi: FRAC_PI_2,
    }
}

/// The lift that puts the claw at rest on `level` with both one-sided fields pointing in, at
/// equal distance: halfway between the lifts that zero each side.
fn lift_that_captures(m: &Model, level: Level) -> f64 {
    let (lo, hi) = level.sides();
    let c = level.height(m);
    let zero_below = gravity(m) - surface_tension(m, c, lo);
    let zero_above = gravity(m) - surface_tension(m, c, hi);
    assert!(
        zero_below < zero_above,
        "{level:?}: S drops across the switch"
    );
    0.5 * (zero_below + zero_above)
}

fn at(y: f64, ydot: f64) -> State {
    [0.0, 0.2, y, ydot, 0.0]
}

#[test]
fn a_side_field_is_the_net_vertical_force_over_the_mass() {
    let m = plain();
    let mass = m.params.mass;
    assert!(mass != 1.0, "a unit mass would hide a missing division");
    for (level, branch) in [
        (0.0, Branch::Lower),
        (0.0, Branch::Upper),
        (-m.h_max, Branch::Below),
    ] {
        for ly in [0.0, 0.7 * gravity(&m), 3.0 * gravity(&m)] {
            let f = ly - gravity(&m) + surface_tension(&m, level, branch);
            assert_eq!(
                side_acceleration(&m, ly, level, branch),
                f / mass,
                "y = {level}, {branch:?}, L_y = {ly}"
            );
        }
    }
    // and the pair at a switch is the two branches around it at the wing's L_y
    let w = wing(1.3 * gravity(&m));
    let (below, above) = sides_at(&m, &w, Level::Zero, 0.0, true);
    let ly = w.lift_y(&m, 0.0, true);
    assert_eq!(below, side_acceleration(&m, ly, 0.0, Branch::Lower));
    assert_eq!(above, side_acceleration(&m, ly, 0.0, Branch::Upper));
}

#[test]
fn only_two_fields_pointing_strictly_into_the_switch_push_in() {
    assert!(pushes_in(1.0, -1.0));
    assert!(pushes_in(f64::MIN_POSITIVE, -f64::MIN_POSITIVE));
    // one side pointing away, or either side exactly zero, is no capture
    for (below, above) in [
        (1.0, 1.0),
        (-1.0, -1.0),
        (-1.0, 1.0),
        (0.0, -1.0),
        (1.0, 0.0),
        (0.0, 0.0),
    ] {
        assert!(!pushes_in(below, above), "below {below}, above {above}");
    }
}

#[test]
fn a_slow_claw_is_captured_where_both_sides_push_in_and_its_speed_zeroed() {
    let m = plain();
    let cap = 1e-4;
    for level in [Level::Zero, Level::MinusH] {
        let w = wing(lift_that_captures(&m, level));
        let (below, above) = sides_at(&m, &w, level, 0.0, true);
        assert!(
            pushes_in(below, above),
            "{level:?}: the chosen lift captures"
        );
        for (ydot, up) in [(0.5 * cap, true), (-0.5 * cap, false)] {
            let mut u = at(level.height(&m), ydot);
            let mode = cross(&m, &w, level, 0.0, true, &mut u, up, cap);
            assert_eq!(mode, Mode::Sliding(level), "{level:?}, ẏ = {ydot}");
            assert_eq!(u[YDOT], 0.0, "a captured claw rests");
        }
    }
}

#[test]
fn a_claw_at_or_above_the_capture_speed_crosses_to_the_side_it_moves_to() {
    let m = plain();
    let cap = 1e-4;
    for level in [Level::Zero, Level::MinusH] {
        let (lo, hi) = level.sides();
        let w = wing(lift_that_captures(&m, level));
        // exactly the capture speed is not slower than it: the claw crosses
        for (ydot, up, want) in [(cap, true, hi), (-cap, false, lo), (2.0 * cap, true, hi)] {
            let mut u = at(level.height(&m), ydot);
            let mode = cross(&m, &w, level, 0.0, true, &mut u, up, cap);
            assert_eq!(mode, Mode::Free(want), "{level:?}, ẏ = {ydot}");
            assert_eq!(u[YDOT], ydot, "a crossing claw keeps its speed");
        }
        // slow, but a field points away: the claw crosses too
        let strong = wing(10.0 * m.f_max);
        let mut u = at(level.height(&m), 0.5 * cap);
        let mode = cross(&m, &strong, level, 0.0, true, &mut u, true, cap);
        assert_eq!(mode, Mode::Free(hi), "{level:?}: strong lift");
        assert_eq!(u[YDOT], 0.5 * cap);
    }
}

#[test]
fn a_detached_start_is_airborne_at_or_above_the_water_line_and_refused_below() {
    let m = plain();
    let w = wing(0.0);
    for y in [0.0, 1e-9, 0.5 * m.h_max, 3.0 * m.h_max] {
        let mut u = at(y, -0.01);
        assert_eq!(
            classify(&m, &w, 0.0, true, &mut u, false).unwrap(),
            Mode::Airborne,
            "y = {y}"
        );
    }
    let mut u = at(-1e-9, 0.0);
    match classify(&m, &w, 0.0, true, &mut u, false) {
        Err(SimError::State(msg)) => assert!(msg.contains("y >= 0"), "{msg}"),
        other => panic!("a detached claw below the water line: {other:?}"),
    }
}

#[test]
fn an_attached_start_above_h_is_refused_unless_wetted_and_h_itself_is_upper() {
    let w = wing(0.0);
    let m = plain();
    let mut u = at(m.h_max, 0.0);
    assert_eq!(
        classify(&m, &w, 0.0, true, &mut u, true).unwrap(),
        Mode::Free(Branch::Upper),
        "y = H exactly is still on the meniscus"
    );
    let above = m.h_max * (1.0 + 1e-12);
    let mut u = at(above, 0.0);
    match classify(&m, &w, 0.0, true, &mut u, true) {
        Err(SimError::State(msg)) => assert!(msg.contains("meniscus breaks above"), "{msg}"),
        other => panic!("attached above H, unwetted: {other:?}"),
    }
    let wet = model(Meniscus::Literal, true);
    let mut u = at(2.0 * wet.h_max, 0.0);
    assert_eq!(
        classify(&wet, &w, 0.0, true, &mut u, true).unwrap(),
        Mode::Free(Branch::Above)
    );
}

#[test]
fn a_start_on_a_switch_takes_the_side_its_speed_or_its_field_points_to() {
    let m = plain();
    for level in [Level::Zero, Level::MinusH] {
        let (lo, hi) = level.sides();
        let c = level.height(&m);
        let capture = wing(lift_that_captures(&m, level));
        // moving: the side of the motion, whatever the fields
        for (ydot, want) in [(1e-6, hi), (-1e-6, lo)] {
            let mut u = at(c, ydot);
            let mode = classify(&m, &capture, 0.0, true, &mut u, true).unwrap();
            assert_eq!(mode, Mode::Free(want), "{level:?}, ẏ = {ydot}");
        }
        // at rest: sliding where both push in, else the side the fields point to
        let mut u = at(c, 0.0);
        let mode = classify(&m, &capture, 0.0, true, &mut u, true).unwrap();
        assert_eq!(mode, Mode::Sliding(level));
        let up = wing(10.0 * m.f_max);
        let mut u = at(c, 0.0);
        let mode = classify(&m, &up, 0.0, true, &mut u, true).unwrap();
        assert_eq!(
            mode,
            Mode::Free(hi),
            "{level:?}: lift beats S on both sides"
        );
        let down = wing(-10.0 * m.f_max);
        let mut u = at(c, 0.0);
        let mode = classify(&m, &down, 0.0, true, &mut u, true).unwrap();
        assert_eq!(mode, Mode::Free(lo), "{level:?}: weight and S pull down");
    }
    // off the switches, the branch of the height
    let mut u = at(-0.5 * m.h_max, 0.0);
    let mode = classify(&m, &wing(0.0), 0.0, true, &mut u, true).unwrap();
    assert_eq!(mode, Mode::Free(Branch::Lower));
}

#[test]
fn a_start_at_rest_on_a_switch_with_a_zero_field_is_not_captured_and_goes_below() {
    let w = wing(0.0);
    // below exactly zero, above pointing down: no capture, and the field above does not
    // point up, so the claw starts below
    let m = tied(Meniscus::Literal);
    let (below, above) = sides_at(&m, &w, Level::MinusH, 0.0, true);
    assert_eq!(below, 0.0);
    assert!(above < 0.0);
    let mut u = at(-m.h_max, 0.0);
    let mode = classify(&m, &w, 0.0, true, &mut u, true).unwrap();
    assert_eq!(mode, Mode::Free(Branch::Below));
    // both exactly zero: still below (a zero field above does not lift the claw)
    let s = tied(Meniscus::Symmetric);
    assert_eq!(sides_at(&s, &w, Level::MinusH, 0.0, true), (0.0, 0.0));
    let mut u = at(-s.h_max, 0.0);
    let mode = classify(&s, &w, 0.0, true, &mut u, true).unwrap();
    assert_eq!(mode, Mode::Free(Branch::Below));
}

#[test]
fn a_sliding_claw_leaves_on_the_side_whose_field_points_strictly_away() {
    let m = plain();
    for level in [Level::Zero, Level::MinusH] {
        let (lo, hi) = level.sides();
        let sliding = Mode::Sliding(level);
        let capture = wing(lift_that_captures(&m, level));
        assert_eq!(recheck_sliding(&m, &capture, sliding, 0.0, true), sliding);
        let up = wing(10.0 * m.f_max);
        assert_eq!(recheck_sliding(&m, &up, sliding, 0.0, true), Mode::Free(hi));
        let down = wing(-10.0 * m.f_max);
        assert_eq!(
            recheck_sliding(&m, &down, sliding, 0.0, true),
            Mode::Free(lo)
        );
        // a mode that is not sliding is left alone, whatever the fields
        for mode in [Mode::Free(lo), Mode::Free(hi), Mode::Airborne] {
            assert_eq!(recheck_sliding(&m, &up, mode, 0.0, true), mode);
            assert_eq!(recheck_sliding(&m, &down, mode, 0.0, true), mode);
        }
    }
    // a field exactly zero does not point away: the claw stays
    let w = wing(0.0);
    let m = tied(Meniscus::Literal);
    let (below, above) = sides_at(&m, &w, Level::MinusH, 0.0, true);
    assert!(below == 0.0 && above < 0.0);
    let sliding = Mode::Sliding(Level::MinusH);
    assert_eq!(recheck_sliding(&m, &w, sliding, 0.0, true), sliding);
    let s = tied(Meniscus::Symmetric);
    assert_eq!(sides_at(&s, &w, Level::MinusH, 0.0, true), (0.0, 0.0));
    assert_eq!(recheck_sliding(&s, &w, sliding, 0.0, true), sliding);
}

#[test]
fn the_stroke_half_chosen_is_the_one_the_recheck_reads() {
    // on the upstroke L_y is r times the downstroke's: a lift that captures the claw on the
    // upstroke lifts it off on the downstroke
    let m = plain();
    let level = Level::Zero;
    let base = wing(0.0);
    let w = Wing {
        lift: lift_that_captures(&m, level) / base.r,
        ..base
    };
    let sliding = Mode::Sliding(level);
    assert_eq!(
        recheck_sliding(&m, &w, sliding, 0.0, true),
        Mode::Free(Branch::Upper)
    );
    let (below, above) = sides_at(&m, &w, level, 0.0, false);
    assert!(pushes_in(below, above), "upstroke: {below} {above}");
    assert_eq!(recheck_sliding(&m, &w, sliding, 0.0, false), sliding);
}

#[test]
fn a_sliding_state_sits_exactly_on_its_switch_at_rest() {
    let m = plain();
    for level in [Level::Zero, Level::MinusH] {
        let c = level.height(&m);
        let mode = Mode::Sliding(level);
        assert_eq!(consistent(&m, mode, &at(c, 0.0), 1e-6), Ok(()));
        // off by a hair in height, or moving: refused, however large the slack
        for u in [at(c + 1e-12, 0.0), at(c, 1e-9), at(c, -1e-9)] {
            let err = consistent(&m, mode, &u, 1.0).unwrap_err();
            assert!(err.contains("sliding on"), "{err}");
        }
    }
}

#[test]
fn a_free_state_lies_on_its_branch_within_the_slack() {
    let m = plain();
    let h = m.h_max;
    let slack = 1e-3;
    let tol = slack * h;
    let upper = Mode::Free(Branch::Upper);
    // its bounds and within the slack past them: accepted
    for y in [0.0, h, -0.5 * tol, h + 0.5 * tol, 0.5 * h] {
        assert_eq!(consistent(&m, upper, &at(y, 0.1), slack), Ok(()), "y = {y}");
    }
    // past the slack: refused, and with no slack, just past a bound
    for (y, s) in [
        (-2.0 * tol, slack),
        (h + 2.0 * tol, slack),
        (-1e-12, 0.0),
        (h * 1.5, 0.0),
    ] {
        let err = consistent(&m, upper, &at(y, 0.1), s).unwrap_err();
        assert!(err.contains("attached on branch Upper"), "y = {y}: {err}");
    }
    // a branch without a bound accepts any height on its side
    let below = Mode::Free(Branch::Below);
    assert_eq!(consistent(&m, below, &at(-1e3 * h, 0.0), 0.0), Ok(()));
    let err = consistent(&m, below, &at(0.0, 0.0), 0.0).unwrap_err();
    assert!(err.contains("Below"), "{err}");
    // above H only when wetted
    let above = Mode::Free(Branch::Above);
    let err = consistent(&m, above, &at(2.0 * h, 0.0), 0.0).unwrap_err();
    assert!(err.contains("not wetted"), "{err}");
    let wet = model(Meniscus::Literal, true);
    assert_eq!(consistent(&wet, above, &at(2.0 * h, 0.0), 0.0), Ok(()));
}

#[test]
fn an_airborne_state_is_at_or_above_the_water_line_within_the_slack() {
    let m = plain();
    let slack = 1e-3;
    let tol = slack * m.h_max;
    for y in [0.0, -tol, -0.5 * tol, 10.0 * m.h_max] {
        assert_eq!(
            consistent(&m, Mode::Airborne, &at(y, 1.0), slack),
            Ok(()),
            "y = {y}"
        );
    }
    for (y, s) in [(-2.0 * tol, slack), (-1e-12, 0.0)] {
        let err = consistent(&m, Mode::Airborne, &at(y, 1.0), s).unwrap_err();
        assert!(err.contains("below the water line"), "y = {y}: {err}");
    }
}

#[test]
fn a_non_finite_component_is_inconsistent_in_every_mode() {
    let m = plain();
    for mode in [
        Mode::Airborne,
        Mode::Free(Branch::Upper),
        Mode::Sliding(Level::Zero),
    ] {
        for k in 0..5 {
            for bad in [f64::NAN, f64::INFINITY] {
                let mut u = at(0.0, 0.0);
                u[k] = bad;
                let err = consistent(&m, mode, &u, 1.0).unwrap_err();
                assert!(
                    err.contains("non-finite"),
                    "{mode:?}, u[{k}] = {bad}: {err}"
                );
            }
        }
    }
}
