//! Every force function of `src/model/forces.rs` against the check values of docs/model.md#check-values and its branch rules.

use skimmer::model::forces::{
    self, air_drag, capillary_wave_drag, capillary_wave_drag_branch, gravity, max_capillary_force,
    meniscus_height, sech, stroke, surface_tension, surface_tension_at, water_drag, wing_lift,
    wing_thrust, Branch,
};
use skimmer::{Meniscus, Model, Params};

fn model(n_legs: u32, meniscus: Meniscus, wetted: bool) -> Model {
    Model::new(Params {
        n_legs,
        meniscus,
        wetted,
        ..Params::default()
    })
}

fn four() -> Model {
    model(4, Meniscus::Literal, false)
}

/// |a − b| ≤ rel·|b|.
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[track_caller]
fn assert_close(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        close(got, want, rel),
        "{what}: got {got:e}, want {want:e} (rel tol {rel:e})"
    );
}

#[test]
fn meniscus_height_is_259_6_um() {
    let p = Params::default();
    let h = meniscus_height(&p);
    assert_close("H", h, 259.6e-6, 5e-4);
    assert_eq!(four().h_max, h);
    // H does not depend on the number of legs.
    assert_eq!(model(2, Meniscus::Literal, false).h_max, h);
    // Its formula, R ln(2κ⁻¹/R).
    assert_close(
        "H formula",
        h,
        p.r_claw * (2.0 * p.capillary_length / p.r_claw).ln(),
        1e-15,
    );
}

#[test]
fn capillary_force_4_legs_is_103_1_un_and_2_legs_half() {
    let m4 = four();
    let m2 = model(2, Meniscus::Literal, false);
    assert_close("F(4)", m4.f_max, 103.1e-6, 5e-4);
    assert_close("F(4) fn", max_capillary_force(&m4.params), m4.f_max, 1e-15);
    assert_close("F(2)", m2.f_max, 0.5 * m4.f_max, 1e-15);
    // ≈ 4.8 m g.
    assert_close("F(4)/mg", m4.f_max / m4.weight, 4.8, 0.01);
}

#[test]
fn weight_is_21_58_un() {
    let m = four();
    assert_close("m g", gravity(&m), 21.58e-6, 2e-4);
    assert_eq!(gravity(&m), m.weight);
    assert_eq!(m.weight, 2.2e-6 * 9.81);
}

#[test]
fn static_takeoff_thresholds() {
    assert_close("q_static(4)", four().q_static(), 5.78, 1e-3);
    let m2 = model(2, Meniscus::Literal, false);
    assert_close("q_static(2)", m2.q_static(), 3.39, 1e-3);
    // L_max(2 legs) = 2·2πσR + m g = 73.2 µN, i.e. q_static(2) m g.
    let l_max = m2.f_max + m2.weight;
    assert_close("L_max(2)", l_max, 73.2e-6, 1e-3);
    assert_close("L_max = q m g", m2.q_static() * m2.weight, l_max, 1e-14);
}

#[test]
fn period_is_8_62_ms() {
    let m = four();
    assert_close("period", m.period(), 8.62e-3, 5e-4);
    assert_eq!(m.period(), 1.0 / 116.0);
    assert_close("omega", m.omega, 2.0 * std::f64::consts::PI * 116.0, 1e-15);
    assert_close("ydot scale", m.ydot_scale(), m.omega * m.h_max, 1e-15);
}

#[test]
fn drags_at_0_3_m_per_s() {
    let m = four();
    let a = air_drag(&m, 0.3);
    let c = capillary_wave_drag(&m, 0.3);
    assert_close("A_x(0.3)", a, 6.1e-6, 0.01);
    assert_close("C_x(0.3)", c, 36.1e-6, 0.01);
    // ≈ 7× the airborne drag (the specification says "C_x ≈ 36.1 µN (≈ 7× airborne drag)"; 5.9× exactly; docs/model.md#check-values).
    assert!(c / a > 5.5 && c / a < 7.5, "C_x/A_x = {}", c / a);
    // Air drag is independent of the legs; wave drag scales with them.
    let m2 = model(2, Meniscus::Literal, false);
    assert_eq!(air_drag(&m2, 0.3), a);
    assert_close("C_x(2 legs)", capillary_wave_drag(&m2, 0.3), 0.5 * c, 1e-15);
}

#[test]
fn air_drag_equals_capillary_drag_near_1_5_m_per_s() {
    let m = four();
    let g = |v: f64| air_drag(&m, v) - capillary_wave_drag(&m, v);
    // Wave drag dominates at 0.5 m/s, air drag at 3 m/s.
    let (mut lo, mut hi) = (0.5, 3.0);
    assert!(g(lo) < 0.0 && g(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    let v = 0.5 * (lo + hi);
    eprintln!("air drag = capillary drag at xdot = {v} m/s");
    assert!((1.4..=1.6).contains(&v), "crossover at {v} m/s");
}

#[test]
fn wave_drag_vanishes_below_c_min_and_is_odd() {
    let m = four();
    let c = m.params.c_min;
    for v in [0.0, 1e-6, 0.1, 0.2, 0.229_999, c] {
        assert_eq!(capillary_wave_drag(&m, v), 0.0, "C_x({v})");
        assert_eq!(capillary_wave_drag(&m, -v), 0.0, "C_x(-{v})");
        assert_eq!(capillary_wave_drag_branch(&m, v, false), 0.0);
    }
    // Just above c_min it is on, positive for positive speed, √-shaped.
    let just = capillary_wave_drag(&m, c * (1.0 + 1e-6));
    assert!(just > 0.0);
    assert_close(
        "sqrt onset",
        just,
        m.k_wave * 1e-3,
        1e-6, // √(1e-6) = 1e-3
    );
    for v in [0.231, 0.3, 0.5, 1.0, 2.0, 10.0] {
        let f = capillary_wave_drag(&m, v);
        assert!(f > 0.0);
        assert_eq!(capillary_wave_drag(&m, -v), -f, "odd at {v}");
        assert_close("formula", f, m.k_wave * (v / c - 1.0).sqrt(), 1e-14);
        // On the fast branch the continued form equals the true one.
        assert_eq!(capillary_wave_drag_branch(&m, v, true), f);
        assert_eq!(capillary_wave_drag_branch(&m, -v, true), -f);
    }
    // The continued fast branch is 0 (not NaN) when it strays below c_min.
    assert_eq!(capillary_wave_drag_branch(&m, 0.1, true), 0.0);
    assert!(!capillary_wave_drag_branch(&m, 0.0, true).is_nan());
}

#[test]
fn water_and_air_drag_are_odd_and_quadratic() {
    let m = four();
    let p = &m.params;
    let k_water = 4.0 * 0.5 * p.rho_water * p.cd_leg * std::f64::consts::PI * p.r_claw.powi(2);
    let k_air = 0.5 * p.rho_air * p.cd_body * std::f64::consts::PI * p.body_a * p.body_b;
    assert_eq!(water_drag(&m, 0.0), 0.0);
    assert_eq!(air_drag(&m, 0.0), 0.0);
    for v in [1e-5, 0.01, 0.1, 0.3, 1.0, 5.0] {
        let w = water_drag(&m, v);
        assert!(w > 0.0);
        assert_eq!(water_drag(&m, -v), -w, "water drag odd at {v}");
        assert_close("water quadratic", w, k_water * v * v, 1e-14);
        assert_close("water ×2 → ×4", water_drag(&m, 2.0 * v), 4.0 * w, 1e-14);
        let a = air_drag(&m, v);
        assert_eq!(air_drag(&m, -v), -a, "air drag odd at {v}");
        assert_close("air quadratic", a, k_air * v * v, 1e-14);
    }
    // Half the legs, half the water drag.
    let m2 = model(2, Meniscus::Literal, false);
    assert_close(
        "water drag 2 legs",
        water_drag(&m2, 0.2),
        0.5 * water_drag(&m, 0.2),
        1e-15,
    );
}

#[test]
fn wing_lift_downstroke_full_upstroke_r() {
    let l = 3.0e-5;
    let r = 0.15;
    for s in [0.0, 0.1, 0.5, 1.0] {
        assert_eq!(wing_lift(l, r, s), l * s, "downstroke s = {s}");
    }
    for s in [-1e-9, -0.1, -0.5, -1.0] {
        assert_eq!(wing_lift(l, r, s), r * l * s, "upstroke s = {s}");
        assert!(wing_lift(l, r, s) < 0.0);
    }
    // Continuous at the reversal, slope jumps from r L to L.
    assert_eq!(wing_lift(l, r, 0.0), 0.0);
    assert_eq!(wing_lift(l, r, -0.0), 0.0);
    let e = 1e-8;
    assert_close("slope below", -wing_lift(l, r, -e) / e, r * l, 1e-12);
    assert_close("slope above", wing_lift(l, r, e) / e, l, 1e-12);
    // With r = 1 it is symmetric.
    assert_eq!(wing_lift(l, 1.0, -0.3), -wing_lift(l, 1.0, 0.3));
}

#[test]
fn wing_thrust_is_p_times_lift() {
    for (p, ly) in [(0.0, 1e-5), (1.0, 2e-5), (2.0, -3e-6), (0.5, 0.0)] {
        assert_eq!(wing_thrust(p, ly), p * ly);
    }
}

#[test]
fn stroke_signal_starts_at_phi() {
    let m = four();
    let phi = std::f64::consts::FRAC_PI_2;
    assert_eq!(stroke(&m, 0.0, phi), 1.0);
    assert_eq!(stroke(&m, 0.0, 0.0), 0.0);
    // Quarter period later, phase 0 → s = 1.
    assert_close("quarter", stroke(&m, 0.25 * m.period(), 0.0), 1.0, 1e-14);
    assert!(stroke(&m, 0.75 * m.period(), 0.0) < -0.999_999);
}

#[test]
fn sech_has_no_overflow_or_nan() {
    assert_eq!(sech(0.0), 1.0);
    for z in [0.1, 1.0, 5.0, 20.0] {
        assert_close("sech", sech(z), 1.0 / z.cosh(), 1e-14);
        assert_eq!(sech(-z), sech(z), "even at {z}");
    }
    // Subnormal but finite just past cosh's overflow point.
    assert!(sech(710.0) >= 0.0 && sech(710.0) < 1e-300);
    assert!(sech(-710.0) >= 0.0 && sech(-710.0) < 1e-300);
    for z in [
        800.0,
        1e5,
        1e300,
        f64::MAX,
        f64::INFINITY,
        -1e300,
        f64::NEG_INFINITY,
    ] {
        let s = sech(z);
        assert!(s.is_finite(), "sech({z}) = {s}");
        assert_eq!(s, 0.0, "sech({z}) underflows to 0");
    }
    // Tiny but nonzero in the subnormal-free range.
    assert!(sech(700.0) > 0.0);
    // The force functions built on it stay finite far from the meniscus.
    let m = four();
    for y in [-1.0, -1e3, 1.0, 1e3] {
        for b in [Branch::Below, Branch::Lower, Branch::Upper, Branch::Above] {
            assert!(surface_tension(&m, y, b).is_finite(), "S({y}, {b:?})");
        }
    }
}

#[test]
fn branch_at_and_intervals() {
    let m = four();
    let h = m.h_max;
    assert_eq!(Branch::at(&m, -2.0 * h), Branch::Below);
    assert_eq!(Branch::at(&m, -h), Branch::Lower);
    assert_eq!(Branch::at(&m, -0.5 * h), Branch::Lower);
    assert_eq!(Branch::at(&m, 0.0), Branch::Upper);
    assert_eq!(Branch::at(&m, h), Branch::Upper);
    assert_eq!(Branch::at(&m, 1.0001 * h), Branch::Above);
    assert_eq!(Branch::Below.interval(&m), (f64::NEG_INFINITY, -h));
    assert_eq!(Branch::Lower.interval(&m), (-h, 0.0));
    assert_eq!(Branch::Upper.interval(&m), (0.0, h));
    assert_eq!(Branch::Above.interval(&m), (h, f64::INFINITY));
}

#[test]
fn surface_tension_literal_branches() {
    let m = four();
    let f = m.f_max;
    let h = m.h_max;
    // Below −H: the full upward pull.
    for y in [-10.0 * h, -1.5 * h, -h * (1.0 + 1e-12)] {
        assert_eq!(surface_tension(&m, y, Branch::Below), f);
        assert_eq!(surface_tension_at(&m, y), f, "S_at({y})");
    }
    // Lower, literal: F sech((y − H)/R) — tiny, ≈ 0.02 F near y = 0⁻, smaller still at −H⁺.
    let near0 = surface_tension(&m, -1e-12, Branch::Lower);
    assert_close("S(0-)/F", near0 / f, 0.021, 0.01);
    assert_close("S(0-) formula", near0 / f, sech(h / m.params.r_claw), 1e-7);
    let at_minus_h = surface_tension(&m, -h, Branch::Lower);
    assert!(
        at_minus_h > 0.0 && at_minus_h < 1e-3 * f,
        "S(-H+) = {at_minus_h:e}"
    );
    assert_eq!(surface_tension_at(&m, -h), at_minus_h);
    // Increasing towards y = 0 on the literal lower branch.
    let mut last = 0.0;
    for i in 0..=20 {
        let y = -h + h * i as f64 / 20.0 * (1.0 - 1e-12);
        let s = surface_tension(&m, y, Branch::Lower);
        assert!(s > last, "literal lower branch increases: S({y}) = {s}");
        last = s;
    }
    // Upper: −F sech((y − H)/R), pulling down, −F at y = H, ≈ −0.02 F at y = 0.
    assert_eq!(surface_tension(&m, h, Branch::Upper), -f);
    assert_eq!(surface_tension_at(&m, h), -f);
    assert_close(
        "S(0+)",
        surface_tension(&m, 0.0, Branch::Upper),
        -f * sech(h / m.params.r_claw),
        1e-14,
    );
    assert_eq!(
        surface_tension_at(&m, 0.0),
        surface_tension(&m, 0.0, Branch::Upper)
    );
    // The jump at y = 0: from +0.021 F to −0.021 F.
    assert_close(
        "jump at 0",
        near0 - surface_tension_at(&m, 0.0),
        2.0 * near0,
        1e-7,
    );
    // Above H: not wetted, the meniscus is gone.
    for y in [h * (1.0 + 1e-12), 2.0 * h, 1.0] {
        assert_eq!(surface_tension_at(&m, y), 0.0, "S_at({y}) unwetted");
    }
    // The Above branch itself is −F (used only when wetted).
    assert_eq!(surface_tension(&m, 2.0 * h, Branch::Above), -f);
}

#[test]
fn surface_tension_symmetric_branches() {
    let m = model(4, Meniscus::Symmetric, false);
    let lit = four();
    let f = m.f_max;
    let h = m.h_max;
    // Symmetric lower branch: +F sech((|y| − H)/R): +F at y = −H⁺ (no jump at −H).
    assert_eq!(surface_tension(&m, -h, Branch::Lower), f);
    assert_eq!(surface_tension_at(&m, -h), f);
    assert_eq!(surface_tension_at(&m, -h * (1.0 + 1e-12)), f);
    // Mirror image of the upper branch.
    for y in [0.0, 0.1 * h, 0.5 * h, 0.9 * h, h] {
        assert_close(
            "mirror",
            surface_tension(&m, -y, Branch::Lower),
            -surface_tension(&m, y, Branch::Upper),
            1e-14,
        );
    }
    // Near y = 0⁻ the two readings agree (sech is even).
    assert_close(
        "0- agree",
        surface_tension(&m, -1e-12, Branch::Lower),
        surface_tension(&lit, -1e-12, Branch::Lower),
        1e-7,
    );
    // Decreasing from −H up to 0 (the opposite of the literal reading).
    let mut last = f64::INFINITY;
    for i in 0..=20 {
        let y = -h + h * i as f64 / 20.0 * (1.0 - 1e-12);
        let s = surface_tension(&m, y, Branch::Lower);
        assert!(
            s < last || i == 0,
            "symmetric lower branch decreases at {y}"
        );
        last = s;
    }
    // Other branches are the same in both readings.
    for (y, b) in [
        (-2.0 * h, Branch::Below),
        (0.3 * h, Branch::Upper),
        (2.0 * h, Branch::Above),
    ] {
        assert_eq!(surface_tension(&m, y, b), surface_tension(&lit, y, b));
    }
}

#[test]
fn surface_tension_wetted_above_is_minus_f() {
    for men in [Meniscus::Literal, Meniscus::Symmetric] {
        let m = model(4, men, true);
        let h = m.h_max;
        for y in [h * (1.0 + 1e-12), 1.5 * h, 10.0 * h] {
            assert_eq!(surface_tension(&m, y, Branch::Above), -m.f_max);
            assert_eq!(surface_tension_at(&m, y), -m.f_max, "wetted S_at({y})");
        }
        // Continuous at +H when wetted.
        assert_eq!(surface_tension_at(&m, h), -m.f_max);
    }
}

#[test]
fn surface_tension_two_legs_is_half() {
    let m4 = four();
    let m2 = model(2, Meniscus::Literal, false);
    let h = m4.h_max;
    for (y, b) in [
        (-2.0 * h, Branch::Below),
        (-0.5 * h, Branch::Lower),
        (0.5 * h, Branch::Upper),
    ] {
        assert_close(
            "S(2 legs)",
            surface_tension(&m2, y, b),
            0.5 * surface_tension(&m4, y, b),
            1e-15,
        );
    }
}

#[test]
fn rest_height_literal_is_minus_h() {
    for legs in [2, 4] {
        let m = model(legs, Meniscus::Literal, false);
        assert_eq!(m.rest_height(), -m.h_max);
        // Resting there is consistent: below, S − m g > 0; above, S − m g < 0.
        assert!(surface_tension(&m, -m.h_max, Branch::Below) > m.weight);
        assert!(surface_tension(&m, -m.h_max, Branch::Lower) < m.weight);
    }
}

#[test]
fn rest_height_symmetric_balances_weight() {
    for legs in [2, 4] {
        let m = model(legs, Meniscus::Symmetric, false);
        let y = m.rest_height();
        assert!(y > -m.h_max && y < 0.0, "rest height {y} in (-H, 0)");
        assert_eq!(Branch::at(&m, y), Branch::Lower);
        let s = surface_tension_at(&m, y);
        assert_close("S(y_rest) = m g", s, m.weight, 1e-12);
        // Stable: S decreases through m g as y rises.
        assert!(surface_tension_at(&m, y + 1e-7) < m.weight);
        assert!(surface_tension_at(&m, y - 1e-7) > m.weight);
    }
    // Closed form for 4 legs: −H + R acosh(F / m g).
    let m = model(4, Meniscus::Symmetric, false);
    assert_close(
        "closed form",
        m.rest_height(),
        -m.h_max + m.params.r_claw * (m.f_max / m.weight).acosh(),
        1e-14,
    );
}

#[test]
fn rest_height_symmetric_weak_meniscus_sinks_to_minus_h() {
    // F < m g: the meniscus cannot carry the weight.
    let m = Model::new(Params {
        mass: 2e-5,
        meniscus: Meniscus::Symmetric,
        ..Params::default()
    });
    assert!(m.f_max < m.weight);
    assert_eq!(m.rest_height(), -m.h_max);
}

#[test]
fn model_prefactors_match_the_force_functions() {
    let m = four();
    assert_eq!(forces::air_drag(&m, 1.0), m.k_air);
    assert_eq!(forces::water_drag(&m, 1.0), m.k_water);
    assert_close(
        "k_wave",
        capillary_wave_drag(&m, 2.0 * m.params.c_min),
        m.k_wave,
        1e-15,
    );
    assert_close("inv_r", m.inv_r * m.params.r_claw, 1.0, 1e-15);
}

/// The equations of motion of docs/model.md (`rhs::rhs`), term by term from the force
/// functions: in every mode, at a state with both velocities non-zero and the wing mid-stroke.
#[test]
fn the_right_hand_side_is_the_documented_sum_of_forces() {
    use skimmer::model::contact::{Level, Mode};
    use skimmer::model::rhs::{rhs, rhs_given_lift};
    use skimmer::model::state::Wing;

    let m = four();
    let mass = m.params.mass;
    let wing = Wing {
        lift: 2.0 * gravity(&m),
        p: 0.5,
        r: 0.15,
        phi: 0.3,
    };
    let h = meniscus_height(&m.params);
    let u = [0.01, 0.3, -0.4 * h, 0.02, 1e-7];
    let t = 1e-3;
    // the same sums in the code's order of operations, up to rounding
    let same = |got: [f64; 5], want: [f64; 5], what: &str| {
        for (k, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - w).abs() <= 1e-13 * w.abs(),
                "{what}: component {k}: {g:e} vs {w:e}"
            );
        }
    };
    for down in [true, false] {
        let ly = wing.lift_y(&m, t, down);
        assert!(ly != 0.0);
        let tx = wing_thrust(wing.p, ly);
        let fx_air = tx - air_drag(&m, u[1]);
        for fast in [false, true] {
            let fx = fx_air - water_drag(&m, u[1]) - capillary_wave_drag_branch(&m, u[1], fast);
            let free = rhs(&m, &wing, Mode::Free(Branch::Lower), fast, down, t, &u);
            let fy =
                ly - gravity(&m) - water_drag(&m, u[3]) + surface_tension(&m, u[2], Branch::Lower);
            let power = ly * u[3] + tx * u[1];
            same(free, [u[1], fx / mass, u[3], fy / mass, power], "free");
            let slide = rhs(&m, &wing, Mode::Sliding(Level::Zero), fast, down, t, &u);
            same(
                slide,
                [u[1], fx / mass, 0.0, 0.0, tx * u[1]],
                "sliding: y held",
            );
            // airborne: no water, no surface; only the air drags
            let air = rhs(&m, &wing, Mode::Airborne, fast, down, t, &u);
            let want = [u[1], fx_air / mass, u[3], (ly - gravity(&m)) / mass, power];
            same(air, want, "airborne");
            let given = rhs_given_lift(&m, &wing, Mode::Airborne, fast, ly, &u);
            assert_eq!(air, given, "rhs is rhs_given_lift at the wing's L_y(t)");
        }
    }
}

/// `Wing::lift_y_at` takes the half-stroke from the sign of sin(ωt + φ): the downstroke
/// formula where it is positive, the upstroke's (r times) where negative, at any phase.
#[test]
fn lift_at_a_time_takes_the_half_stroke_from_the_phase() {
    use skimmer::model::state::Wing;

    let m = four();
    let wing = Wing {
        lift: 3.0 * gravity(&m),
        p: 0.0,
        r: 0.15,
        phi: 0.7,
    };
    let mut seen = [false, false];
    for k in 0..40 {
        let t = k as f64 * m.period() / 37.0;
        let s = (m.omega * t + wing.phi).sin();
        let got = wing.lift_y_at(&m, t);
        assert_eq!(got, wing_lift(wing.lift, wing.r, s), "t = {t}");
        assert_eq!(
            got,
            wing.lift_y(&m, t, s > 0.0),
            "t = {t}: the half-stroke of the sign"
        );
        seen[usize::from(s > 0.0)] = true;
    }
    assert_eq!(seen, [true, true], "both half-strokes sampled");
}
