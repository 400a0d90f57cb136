//! The integrator: DOPRI5's order (step and dense output), event times converging with rtol,
//! energy decay without forcing, exact rest on the switch y = −H, capture, the Zeno/budget guard
//! and the stroke-reversal schedule.

use std::f64::consts::{FRAC_PI_2, PI};

use skimmer::integrate::{
    advance, dopri5, next_phase_point, Observer, Quiet, SimState, SolverOptions, Stats,
};
use skimmer::model::contact::Mode;
use skimmer::model::forces::{surface_tension_at, Branch};
use skimmer::model::state::Wing;
use skimmer::{simulate, Meniscus, Model, Params, SimError, SimSetup};

type U = [f64; 5];

// ---------------------------------------------------------------------------------------------
// Convergence order of the bare DOPRI5 step on smooth problems with known solutions.

/// Integrates `f` from 0 to `t_end` in `n` fixed steps from `u0`.
fn fixed_steps<F: FnMut(f64, &U) -> U>(f: &mut F, u0: U, t_end: f64, n: usize) -> U {
    let h = t_end / n as f64;
    let mut u = u0;
    for i in 0..n {
        let t = i as f64 * h;
        let k1 = f(t, &u);
        u = dopri5::step(f, t, &u, &k1, h).u1;
    }
    u
}

/// Euclidean norm of the difference over the components `idx`.
fn err_norm(a: &U, b: &U, idx: &[usize]) -> f64 {
    idx.iter()
        .map(|&i| (a[i] - b[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

struct Problem {
    name: &'static str,
    f: fn(f64, &U) -> U,
    exact: fn(f64) -> U,
    idx: &'static [usize],
}

fn problems() -> [Problem; 3] {
    [
        Problem {
            // u' = cos t: pure quadrature.
            name: "u' = cos t",
            f: |t, _| [t.cos(), 0.0, 0.0, 0.0, 0.0],
            exact: |t| [t.sin(), 0.0, 0.0, 0.0, 0.0],
            idx: &[0],
        },
        Problem {
            // Harmonic oscillator x'' = −x (error measured as the phase-space distance).
            name: "harmonic oscillator",
            f: |_, u| [0.0, u[2], -u[1], 0.0, 0.0],
            exact: |t| [0.0, t.cos(), -t.sin(), 0.0, 0.0],
            idx: &[1, 2],
        },
        Problem {
            // Nonlinear, non-autonomous: u' = u cos t, u = exp(sin t).
            name: "u' = u cos t",
            f: |t, u| [0.0, 0.0, 0.0, 0.0, u[4] * t.cos()],
            exact: |t| [0.0, 0.0, 0.0, 0.0, t.sin().exp()],
            idx: &[4],
        },
    ]
}

#[test]
fn dopri5_global_order_is_five() {
    let t_end = 2.0;
    for p in problems() {
        let mut f = p.f;
        let want = (p.exact)(t_end);
        let mut prev: Option<f64> = None;
        // h from 0.2 down to 0.025 (errors stay far above rounding).
        for n in [10usize, 20, 40, 80] {
            let got = fixed_steps(&mut f, (p.exact)(0.0), t_end, n);
            let e = err_norm(&got, &want, p.idx);
            assert!(
                e > 1e-14,
                "{}: error {e:e} at n = {n} is at rounding",
                p.name
            );
            if let Some(ep) = prev {
                let order = (ep / e).log2();
                eprintln!(
                    "{}: n = {n}, error {e:e}, observed order {order:.3}",
                    p.name
                );
                assert!(
                    (4.5..=5.6).contains(&order),
                    "{}: observed global order {order} at n = {n}",
                    p.name
                );
            }
            prev = Some(e);
        }
    }
}

/// The default model and a wing at q = 1.5, p = 1 (the chaotic belt).
fn belt_model_and_wing() -> (Model, Wing) {
    let m = Model::new(Params::default());
    let wing = Wing {
        lift: 1.5 * m.weight,
        p: 1.0,
        r: m.params.r,
        phi: 0.0,
    };
    (m, wing)
}

#[test]
fn dense_reach_bounds_the_interpolant() {
    // The event search skips a step whose interpolant provably stays inside its region, so
    // `reach` must bound |u(θ) − u(0)| on all of [0, 1]: checked on a fine grid, over the test
    // problems and many step sizes, and on steps of the model itself (the chaotic belt).
    let mut checked = 0;
    let mut check = |s: &dopri5::Step| {
        for i in 0..5 {
            let poly = s.dense_poly(i);
            let reach = poly.reach();
            for j in 0..=1000 {
                let th = j as f64 / 1000.0;
                let d = (poly.at(th) - s.u0[i]).abs();
                assert!(
                    d <= reach,
                    "component {i}: |u({th}) - u0| = {d:e} > reach {reach:e}"
                );
                assert_eq!(poly.at(th), s.dense_component(i, th));
            }
            checked += 1;
        }
    };
    for p in problems() {
        let mut f = p.f;
        for h in [1.0, 0.5, 0.2, 0.05, 0.01] {
            for t0 in [0.0, 0.3, 1.7] {
                let u0 = (p.exact)(t0);
                let k1 = f(t0, &u0);
                check(&dopri5::step(&mut f, t0, &u0, &k1, h));
            }
        }
    }
    struct Steps<'a, F: FnMut(&dopri5::Step)>(&'a mut F);
    impl<F: FnMut(&dopri5::Step)> skimmer::integrate::Observer for Steps<'_, F> {
        fn wants_steps(&self) -> bool {
            true
        }
        fn on_step(&mut self, step: &dopri5::Step, _t1: f64, _mode: Mode) {
            (self.0)(step)
        }
    }
    let (m, wing) = belt_model_and_wing();
    let mut st = SimState::new(&m, &wing, 0.0, [0.0, 0.0, -0.5 * m.h_max, 0.0], true).unwrap();
    let opts = SolverOptions::with_rtol(1e-6);
    advance(
        &m,
        &opts,
        &wing,
        &mut st,
        20.0 * m.period(),
        &mut Steps(&mut check),
    )
    .unwrap();
    assert!(checked > 1000, "{checked}");
}

#[test]
fn dopri5_dense_output_is_fourth_order() {
    // Local error of the continuous extension at θ = 0.5 from an exact start: a 4th-order dense
    // output has local error O(h⁵), so halving h divides it by ≈ 2⁵ (exponent 5 = order + 1).
    let t0 = 0.3;
    for p in problems() {
        let mut f = p.f;
        let mut prev: Option<f64> = None;
        for h in [0.2, 0.1, 0.05, 0.025, 0.0125] {
            let u0 = (p.exact)(t0);
            let k1 = f(t0, &u0);
            let s = dopri5::step(&mut f, t0, &u0, &k1, h);
            // The extension interpolates the step's ends.
            let d0 = s.dense(0.0);
            let d1 = s.dense(1.0);
            for i in 0..5 {
                assert_eq!(d0[i], u0[i]);
                assert!((d1[i] - s.u1[i]).abs() <= 1e-15 * (1.0 + s.u1[i].abs()));
                assert_eq!(s.dense_component(i, 0.5), s.dense(0.5)[i]);
            }
            let e = err_norm(&s.dense(0.5), &(p.exact)(t0 + 0.5 * h), p.idx);
            if let Some(ep) = prev {
                let exponent = (ep / e).log2();
                eprintln!(
                    "{}: h = {h}, dense error {e:e}, local exponent {exponent:.3} (order {:.3})",
                    p.name,
                    exponent - 1.0
                );
                assert!(
                    (4.7..=5.6).contains(&exponent),
                    "{}: dense local error exponent {exponent} at h = {h} (order {} < 4?)",
                    p.name,
                    exponent - 1.0
                );
            }
            prev = Some(e);
        }
    }
}

#[test]
fn dopri5_error_estimate_scales_like_h5() {
    let mut f = |_: f64, u: &U| [0.0, u[2], -u[1], 0.0, 0.0];
    let u0 = [0.0, 1.0, 0.0, 0.0, 0.0];
    let k1 = f(0.0, &u0);
    let est = |h: f64, f: &mut dyn FnMut(f64, &U) -> U| {
        let mut g = |t: f64, u: &U| f(t, u);
        let e = dopri5::step(&mut g, 0.0, &u0, &k1, h).error();
        (e[1] * e[1] + e[2] * e[2]).sqrt()
    };
    let mut prev = est(0.2, &mut f);
    for h in [0.1, 0.05, 0.025] {
        let e = est(h, &mut f);
        let exponent = (prev / e).log2();
        assert!(
            (4.6..=5.6).contains(&exponent),
            "estimate exponent {exponent}"
        );
        prev = e;
    }
}

#[test]
fn dopri5_is_exact_on_quartic_quadrature() {
    // u' = polynomial of degree 4 in t: a 5th-order method integrates it exactly.
    let mut f = |t: f64, _: &U| [1.0 + t - 3.0 * t * t + 2.0 * t.powi(3) - 5.0 * t.powi(4); 5];
    let exact = |t: f64| t + t * t / 2.0 - t.powi(3) + t.powi(4) / 2.0 - t.powi(5);
    let (t0, h) = (0.25, 0.7);
    let u0 = [exact(t0); 5];
    let k1 = f(t0, &u0);
    let s = dopri5::step(&mut f, t0, &u0, &k1, h);
    assert!(
        (s.u1[0] - exact(t0 + h)).abs() < 1e-14,
        "{}",
        s.u1[0] - exact(t0 + h)
    );
    // FSAL: k7 is f at the new point.
    assert_eq!(s.k7, f(t0 + h, &s.u1));
}

// ---------------------------------------------------------------------------------------------
// Event times converge as rtol → 0.

fn with_rtol(rtol: f64) -> SimSetup {
    let mut s = SimSetup::new(Params::default());
    s.solver = SolverOptions::with_rtol(rtol);
    s
}

/// Asserts the successive differences of `ts` shrink and the last one is below `tol`.
#[track_caller]
fn assert_converging(what: &str, ts: &[f64], tol: f64) {
    let d: Vec<f64> = ts.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    eprintln!("{what}: times {ts:?}, successive differences {d:?}");
    for w in d.windows(2) {
        assert!(w[1] < w[0], "{what}: differences do not shrink: {d:?}");
    }
    assert!(*d.last().unwrap() < tol, "{what}: last difference {d:?}");
}

const RTOLS: [f64; 4] = [1e-6, 1e-8, 1e-10, 1e-12];

#[test]
fn takeoff_time_converges_with_rtol() {
    let f = Params::default().frequency;
    let ts: Vec<f64> = RTOLS
        .iter()
        .map(|&rtol| {
            let r = simulate(&with_rtol(rtol), &[6.5], &[1.0], 4).unwrap();
            assert!(!r.takeoff_times.is_empty(), "no break at rtol {rtol}");
            r.takeoff_times[0]
        })
        .collect();
    assert_converging("first take-off (q = 6.5)", &ts, 1e-9);
    // The tightest two agree far better than the loosest (a rate, not a fluke).
    assert!((ts[3] - ts[2]).abs() < 1e-3 * (ts[1] - ts[0]).abs());
    assert!(ts[3] * f > 1.0 && ts[3] * f < 1.3);
}

#[test]
fn reattach_time_converges_with_rtol() {
    // Two wingbeats at q = 6.5 throw the claw off the water, then q = 0: it falls back,
    // re-attaches at y = 0, rebounds off the meniscus and breaks it again.
    let n = 8;
    let mut q = vec![6.5, 6.5];
    q.resize(n, 0.0);
    let runs: Vec<_> = RTOLS
        .iter()
        .map(|&rtol| simulate(&with_rtol(rtol), &q, &[1.0], n).unwrap())
        .collect();
    for r in &runs {
        assert_eq!(r.takeoff_times.len(), 2, "breaks {:?}", r.takeoff_times);
        assert_eq!(
            r.reattach_times.len(),
            1,
            "reattaches {:?}",
            r.reattach_times
        );
        assert!(r.takeoff_times[0] < r.reattach_times[0]);
        assert!(r.reattach_times[0] < r.takeoff_times[1]);
        // Re-attachment happens after the forcing stopped (t > 2/f).
        assert!(r.reattach_times[0] > 2.0 / 116.0);
    }
    let re: Vec<f64> = runs.iter().map(|r| r.reattach_times[0]).collect();
    assert_converging("re-attachment", &re, 1e-9);
    let second: Vec<f64> = runs.iter().map(|r| r.takeoff_times[1]).collect();
    assert_converging("second break", &second, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Energy decays with no forcing.

/// 8-point Gauss–Legendre nodes and weights on [−1, 1].
const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// ∫_a^b S(y) dy with S smooth on [a, b], by composite 8-point Gauss–Legendre (panels ≤ R/4).
fn integrate_smooth(m: &Model, a: f64, b: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    let panels = (((b - a).abs() / (0.25 * m.params.r_claw)).ceil() as usize).max(1);
    let w = (b - a) / panels as f64;
    let mut s = 0.0;
    for k in 0..panels {
        let mid = a + (k as f64 + 0.5) * w;
        for j in 0..4 {
            let dy = 0.5 * w * GL_X[j];
            s += GL_W[j] * (surface_tension_at(m, mid - dy) + surface_tension_at(m, mid + dy));
        }
    }
    0.5 * w * s
}

/// P(y) = ∫₀^y S(y') dy', integrated piecewise between the switches of S (−H, 0, +H) so no
/// quadrature panel straddles a jump.
fn potential(m: &Model, y: f64) -> f64 {
    let h = m.h_max;
    let mut cuts = vec![0.0, y];
    for c in [-h, h] {
        if (y.min(0.0)..=y.max(0.0)).contains(&c) {
            cuts.push(c);
        }
    }
    cuts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    cuts.dedup();
    let mut total = 0.0;
    for w in cuts.windows(2) {
        total += integrate_smooth(m, w[0], w[1]);
    }
    if y < 0.0 {
        -total
    } else {
        total
    }
}

/// gd(z) = ∫₀^z sech = 2 atan(tanh(z/2)).
fn gd(z: f64) -> f64 {
    2.0 * (0.5 * z).tanh().atan()
}

#[test]
fn potential_quadrature_matches_closed_form() {
    // Validates the test's own quadrature against ∫ sech = gd, on both readings.
    for men in [Meniscus::Literal, Meniscus::Symmetric] {
        let m = Model::new(Params {
            meniscus: men,
            ..Params::default()
        });
        let (f, h, r) = (m.f_max, m.h_max, m.params.r_claw);
        // ∫_y^0 of the lower branch.
        let lower = |y: f64| match men {
            Meniscus::Literal => f * r * (gd(-h / r) - gd((y - h) / r)),
            Meniscus::Symmetric => f * r * (gd((-y - h) / r) - gd(-h / r)),
        };
        let upper = |y: f64| -f * r * (gd((y - h) / r) - gd(-h / r));
        for frac in [0.1, 0.5, 0.9, 1.0] {
            let y = frac * h;
            let want = upper(y);
            assert!(
                (potential(&m, y) - want).abs() < 1e-12 * f * h,
                "{men:?} P({y})"
            );
            let want = -lower(-y);
            assert!(
                (potential(&m, -y) - want).abs() < 1e-12 * f * h,
                "{men:?} P({}): {} vs {want}",
                -y,
                potential(&m, -y)
            );
        }
        // Below −H: + F (y + H) more (S = F there, integrated downward).
        let y = -1.3 * h;
        let want = -lower(-h) + f * (y + h);
        assert!(
            (potential(&m, y) - want).abs() < 1e-12 * f * h,
            "{men:?} P(-1.3H)"
        );
    }
}

fn energy_run(meniscus: Meniscus, ydot0: f64, beats: usize) {
    let params = Params {
        meniscus,
        ..Params::default()
    };
    let m = Model::new(params.clone());
    let mut setup = SimSetup::new(params);
    setup.y0 = Some(-0.5 * m.h_max);
    setup.ydot0 = ydot0;
    setup.dense_per_beat = 64;
    let res = simulate(&setup, &[0.0], &[0.0], beats).unwrap();
    let d = res.dense.as_ref().unwrap();
    // One sample every period/64, both ends included, strictly increasing.
    assert_eq!(d.t.len(), 64 * beats + 1, "{} samples", d.t.len());
    assert!(d.t.windows(2).all(|w| w[1] > w[0]));
    assert!((d.t[64 * beats] - beats as f64 * m.period()).abs() < 1e-15);
    assert!(d.attached.iter().all(|&a| a), "the claw left the water");
    let mass = m.params.mass;
    let energy = |y: f64, v: f64| 0.5 * mass * v * v + m.weight * y - potential(&m, y);
    let tol = 1e-6 * m.f_max * m.h_max;
    let e0 = energy(d.y[0], d.ydot[0]);
    let mut lowest = e0;
    let mut worst_rise: f64 = 0.0;
    let (mut y_lo, mut y_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..d.t.len() {
        let e = energy(d.y[k], d.ydot[k]);
        worst_rise = worst_rise.max(e - lowest);
        assert!(
            e <= lowest + tol,
            "{meniscus:?}, ydot0 = {ydot0}: energy rose by {:e} J (> {tol:e}) at t = {} s",
            e - lowest,
            d.t[k]
        );
        lowest = lowest.min(e);
        y_lo = y_lo.min(d.y[k]);
        y_hi = y_hi.max(d.y[k]);
    }
    // The per-wingbeat states agree with the same energy.
    for k in 0..=beats {
        assert!(energy(res.beats.y[k], res.beats.ydot[k]) <= e0 + tol);
    }
    eprintln!(
        "{meniscus:?}, ydot0 = {ydot0}: E0 = {e0:e} J, E_end = {lowest:e} J, largest rise \
         {worst_rise:e} J (tol {tol:e}); y/H in [{}, {}]",
        y_lo / m.h_max,
        y_hi / m.h_max
    );
    // Energy balance, not just its sign: with no forcing and ẋ = 0 the only loss is the claws'
    // water drag, n·½ρ_w C_D,leg πR²·|ẏ|³ (docs/model.md#water-drag), so what the energy fell
    // by must be the time integral of that power (trapezoid on the dense samples; the captures
    // on −H remove at most ½m·capture_speed² each). A missing or mis-scaled drag, or an energy
    // leak elsewhere, breaks this; `lowest <= e0` could not fail.
    let p = &m.params;
    let k_drag =
        p.n_legs as f64 * 0.5 * p.rho_water * p.cd_leg * std::f64::consts::PI * p.r_claw * p.r_claw;
    let power = |v: f64| k_drag * v.abs().powi(3);
    let dissipated: f64 = (1..d.t.len())
        .map(|k| 0.5 * (power(d.ydot[k]) + power(d.ydot[k - 1])) * (d.t[k] - d.t[k - 1]))
        .sum();
    let last = d.t.len() - 1;
    let e_end = energy(d.y[last], d.ydot[last]);
    let lost = e0 - e_end;
    eprintln!("    lost {lost:e} J, water-drag work {dissipated:e} J");
    assert!(
        (lost - dissipated).abs() <= 0.01 * dissipated + 10.0 * tol,
        "{meniscus:?}, ydot0 = {ydot0}: energy fell by {lost:e} J, the water drag did {dissipated:e} J"
    );
}

#[test]
fn energy_never_increases_without_forcing_literal() {
    energy_run(Meniscus::Literal, 0.0, 50);
    energy_run(Meniscus::Literal, 0.05, 50);
}

#[test]
fn energy_never_increases_without_forcing_symmetric() {
    energy_run(Meniscus::Symmetric, 0.0, 50);
    energy_run(Meniscus::Symmetric, 0.05, 50);
}

// ---------------------------------------------------------------------------------------------
// The rest state and capture on y = −H.

#[test]
fn rest_on_minus_h_is_exact_for_500_beats() {
    let m = Model::new(Params::default());
    for (q, p) in [(0.0, 0.0), (0.8, 0.0), (0.8, 1.0)] {
        let setup = SimSetup::new(Params::default());
        let res = simulate(&setup, &[q], &[p], 500).unwrap();
        for k in 0..=500 {
            assert_eq!(res.beats.y[k], -m.h_max, "q = {q}: y at beat {k}");
            assert_eq!(res.beats.ydot[k], 0.0, "q = {q}: ydot at beat {k}");
            assert!(res.beats.attached[k]);
        }
        assert!(res.takeoff_times.is_empty() && res.reattach_times.is_empty());
        if p > 0.0 {
            // Thrust still drives the body forward while the claw rests.
            assert!(res.beats.x[500] > 0.0);
        } else {
            assert_eq!(res.beats.x[500], 0.0);
        }
    }
}

#[test]
fn rest_state_is_sliding_and_advance_keeps_it() {
    let m = Model::new(Params::default());
    let opts = SolverOptions::with_rtol(1e-10);
    for q in [0.0, 0.8] {
        let wing = Wing {
            lift: q * m.weight,
            p: 0.0,
            r: m.params.r,
            phi: FRAC_PI_2,
        };
        let mut st = SimState::new(&m, &wing, 0.0, [0.0, 0.0, -m.h_max, 0.0], true).unwrap();
        assert!(matches!(st.mode, Mode::Sliding(_)), "{:?}", st.mode);
        for k in 1..=50 {
            advance(&m, &opts, &wing, &mut st, k as f64 * m.period(), &mut Quiet).unwrap();
            assert_eq!(st.u[2], -m.h_max);
            assert_eq!(st.u[3], 0.0);
            assert!(matches!(st.mode, Mode::Sliding(_)));
        }
    }
}

#[test]
fn slow_landing_on_minus_h_is_captured_and_stays() {
    // y0 = −H + 1e-10 m: the claw lands at √(2 g·1e-10) ≈ 4.4e-5 m/s < the 1e-4 m/s capture
    // speed, and both sides of y = −H push into it: it must come to rest on −H exactly.
    let m = Model::new(Params::default());
    for q in [0.0, 0.8] {
        let mut setup = SimSetup::new(Params::default());
        setup.y0 = Some(-m.h_max + 1e-10);
        setup.dense_per_beat = 16;
        let res = simulate(&setup, &[q], &[0.0], 50).unwrap();
        for k in 1..=50 {
            assert_eq!(
                res.beats.y[k], -m.h_max,
                "q = {q}: not captured at beat {k}"
            );
            assert_eq!(res.beats.ydot[k], 0.0);
            assert!(res.beats.attached[k]);
        }
        // Once on −H, the dense samples never leave it.
        let d = res.dense.unwrap();
        let first = d.y.iter().position(|&y| y == -m.h_max).unwrap();
        assert!(d.t[first] < 0.1 * m.period());
        assert!(d.y[first..].iter().all(|&y| y == -m.h_max));
        assert!(d.ydot[first..].iter().all(|&v| v == 0.0));
    }
}

#[test]
fn fast_landing_on_minus_h_chatters_with_decaying_bounces() {
    // From −0.9H the claw reaches −H at ≈ √(2 g·0.1H) ≈ 0.023 m/s ≫ the capture speed: it is
    // not captured but bounces on the switch (S = +F below, ≈ 0 above), losing energy only to
    // the quadratic water drag, so the bounces decay slowly (not within 50 wingbeats).
    let m = Model::new(Params::default());
    let h = m.h_max;
    let mut setup = SimSetup::new(Params::default());
    setup.y0 = Some(-0.9 * h);
    let res = simulate(&setup, &[0.0], &[0.0], 50).unwrap();
    assert!(res.beats.attached.iter().all(|&a| a));
    // Confined near −H: never above the start, never deep below.
    for &y in &res.beats.y {
        assert!(y <= -0.9 * h + 1e-12 && y > -1.1 * h, "y/H = {}", y / h);
    }
    // Still bouncing after 50 wingbeats (documents the chatter of docs/model.md#sliding).
    assert!(res.beats.ydot[40..].iter().any(|&v| v != 0.0));
    eprintln!(
        "from -0.9H: {} events in 50 wingbeats, final y/H = {}, ydot = {} m/s",
        res.stats.events,
        res.beats.y[50] / h,
        res.beats.ydot[50]
    );
}

// ---------------------------------------------------------------------------------------------
// The budget (Zeno) guard.

#[test]
fn event_budget_error_leaves_state_unchanged() {
    let m = Model::new(Params::default());
    let wing = Wing {
        lift: 0.0,
        p: 0.0,
        r: m.params.r,
        phi: FRAC_PI_2,
    };
    // The chattering start: bounces on −H, a few events per wingbeat.
    let st0 = SimState::new(&m, &wing, 0.0, [0.0, 0.0, -0.9 * m.h_max, 0.0], true).unwrap();
    assert_eq!(st0.mode, Mode::Free(Branch::Lower));
    let t_end = m.period();

    // With the default budget the wingbeat goes through, with more than one event.
    let mut ok = st0;
    let stats = advance(
        &m,
        &SolverOptions::default(),
        &wing,
        &mut ok,
        t_end,
        &mut Quiet,
    )
    .unwrap();
    assert!(stats.events >= 2, "only {} events", stats.events);
    assert_eq!(ok.t, t_end);

    let tight = SolverOptions {
        max_events_per_beat: 1,
        ..SolverOptions::default()
    };
    let mut st = st0;
    match advance(&m, &tight, &wing, &mut st, t_end, &mut Quiet) {
        Err(SimError::Budget { t, what }) => {
            assert!(t > 0.0 && t < t_end, "t = {t}");
            assert!(what.contains("event"), "{what}");
        }
        other => panic!("expected a budget error, got {other:?}"),
    }
    assert_eq!(st, st0, "state changed by a failed advance");

    let few_steps = SolverOptions {
        max_steps_per_beat: 1,
        ..SolverOptions::default()
    };
    let mut st = st0;
    match advance(&m, &few_steps, &wing, &mut st, t_end, &mut Quiet) {
        Err(SimError::Budget { what, .. }) => assert!(what.contains("step"), "{what}"),
        other => panic!("expected a budget error, got {other:?}"),
    }
    assert_eq!(st, st0, "state changed by a failed advance");

    // The failed state still integrates normally afterwards, to the same result.
    let mut again = st;
    advance(
        &m,
        &SolverOptions::default(),
        &wing,
        &mut again,
        t_end,
        &mut Quiet,
    )
    .unwrap();
    assert_eq!(again, ok);
}

#[test]
fn simulate_reports_budget_error() {
    let m = Model::new(Params::default());
    let mut setup = SimSetup::new(Params::default());
    setup.y0 = Some(-0.9 * m.h_max);
    setup.solver.max_events_per_beat = 1;
    assert!(matches!(
        simulate(&setup, &[0.0], &[0.0], 5),
        Err(SimError::Budget { .. })
    ));
}

// ---------------------------------------------------------------------------------------------
// Stroke reversals.

#[test]
fn next_phase_point_gives_reversals_half_a_period_apart() {
    let m = Model::new(Params::default());
    let half = 0.5 * m.period();
    for phi in [0.0, FRAC_PI_2, 1.0, PI, -2.5] {
        let wing = Wing {
            lift: 1e-5,
            p: 0.0,
            r: m.params.r,
            phi,
        };
        let mut t = 0.0;
        let mut prev: Option<f64> = None;
        for _ in 0..400 {
            let tn = next_phase_point(&m, &wing, t, 0.0);
            assert!(tn > t, "phi = {phi}: {tn} after {t}");
            // On a reversal: s = sin(ωt + φ) = 0.
            let s = (m.omega * tn + phi).sin();
            assert!(s.abs() < 1e-9, "phi = {phi}: s = {s} at {tn}");
            if let Some(p) = prev {
                assert!(
                    ((tn - p) - half).abs() < 1e-12 * half.max(tn),
                    "phi = {phi}: spacing {} vs {half}",
                    tn - p
                );
            } else {
                assert!(tn <= half * (1.0 + 1e-12), "first reversal {tn} too late");
            }
            prev = Some(tn);
            t = tn;
        }
        // From a point strictly between reversals it returns the next one.
        let p = prev.unwrap();
        let mid = p - 0.3 * half;
        assert_eq!(next_phase_point(&m, &wing, mid, 0.0), p);
        // Offset π/2: the force extrema, a quarter period away from reversals.
        let e = next_phase_point(&m, &wing, p, FRAC_PI_2);
        assert!(((e - p) - 0.5 * half).abs() < 1e-12 * e);
        assert!(((m.omega * e + phi).sin().abs() - 1.0).abs() < 1e-9);
    }
    // From each force extremum the next one, half a stroke later (each call starts on a phase
    // point, where rounding may leave the first candidate at the start itself).
    for phi in [0.0, 1.0, -2.5] {
        let wing = Wing {
            lift: 1e-5,
            p: 0.0,
            r: m.params.r,
            phi,
        };
        let mut e = next_phase_point(&m, &wing, 0.0, FRAC_PI_2);
        for _ in 0..200 {
            let en = next_phase_point(&m, &wing, e, FRAC_PI_2);
            assert!(
                ((en - e) - half).abs() < 1e-12 * half.max(en),
                "phi = {phi}: extrema {e} then {en}"
            );
            let s = (m.omega * en + phi).sin();
            assert!((s.abs() - 1.0).abs() < 1e-9, "phi = {phi}: s = {s} at {en}");
            e = en;
        }
    }
    // φ = π/2 (the default): reversals at (k + ½)/(2f)... i.e. t f = 1/4, 3/4, 5/4, ...
    let wing = Wing {
        lift: 0.0,
        p: 0.0,
        r: 0.15,
        phi: FRAC_PI_2,
    };
    let t1 = next_phase_point(&m, &wing, 0.0, 0.0);
    assert!((t1 * m.params.frequency - 0.25).abs() < 1e-12);
    let t2 = next_phase_point(&m, &wing, t1, 0.0);
    assert!((t2 * m.params.frequency - 0.75).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Energy balance with forcing: the wing-work quadrature W closes the budget.

/// Per wingbeat: E − W, E = ½ m (ẋ² + ẏ²) + m g y − P(y), W the wing work (all attached).
fn energy_minus_work(setup: &SimSetup, q: f64, p: f64, beats: usize) -> (Vec<f64>, Model) {
    let m = Model::new(setup.params.clone());
    let res = simulate(setup, &[q], &[p], beats).unwrap();
    assert!(res.beats.attached.iter().all(|&a| a), "left the water");
    let out = (0..=beats)
        .map(|k| {
            let (v, u, y) = (res.beats.ydot[k], res.beats.xdot[k], res.beats.y[k]);
            0.5 * m.params.mass * (u * u + v * v) + m.weight * y
                - potential(&m, y)
                - res.wing_work[k]
        })
        .collect();
    (out, m)
}

#[test]
fn energy_balance_is_exact_without_dissipation() {
    // No drag at all (cd_leg = 0, rho_air = 0, xdot stays 0 < c_min) and a wetted meniscus that
    // never breaks: the wing work must account for every change of mechanical energy.
    for (men, q) in [
        (Meniscus::Symmetric, 1.5),
        (Meniscus::Symmetric, 3.0),
        (Meniscus::Literal, 1.5),
        (Meniscus::Literal, 3.0),
        (Meniscus::Literal, 0.8),
    ] {
        let params = Params {
            meniscus: men,
            wetted: true,
            cd_leg: 0.0,
            rho_air: 0.0,
            ..Params::default()
        };
        let mut setup = SimSetup::new(params);
        setup.y0 = Some(-0.5 * Model::new(setup.params.clone()).h_max);
        let (ew, m) = energy_minus_work(&setup, q, 0.0, 100);
        let tol = 1e-6 * m.f_max * m.h_max;
        let worst = ew.iter().map(|e| (e - ew[0]).abs()).fold(0.0, f64::max);
        eprintln!("{men:?} q = {q}: |Δ(E − W)| ≤ {worst:e} J (tol {tol:e})");
        assert!(
            worst < tol,
            "{men:?} q = {q}: energy budget off by {worst:e} J"
        );
    }
}

#[test]
fn energy_minus_work_never_increases_with_drag() {
    // With the drags on, E − W can only decrease (q = 1.5: the chaotic belt, attached).
    for men in [Meniscus::Literal, Meniscus::Symmetric] {
        let setup = SimSetup::new(Params {
            meniscus: men,
            ..Params::default()
        });
        let (ew, m) = energy_minus_work(&setup, 1.5, 1.0, 100);
        let tol = 1e-6 * m.f_max * m.h_max;
        for k in 1..ew.len() {
            assert!(
                ew[k] <= ew[k - 1] + tol,
                "{men:?}: E − W rose by {:e} J at beat {k}",
                ew[k] - ew[k - 1]
            );
        }
        assert!(ew[100] < ew[0]);
    }
}

// ---------------------------------------------------------------------------------------------
// States converge with rtol across the |ẋ| = c_min switch (√ onset of the wave drag).

#[test]
fn states_converge_with_rtol_across_the_wave_drag_onset() {
    // q = 0.8 keeps the claw resting on −H (y exact), p = 3 drives ẋ back and forth over
    // c_min every wingbeat (≈ 50 switch events in 30 beats): a non-chaotic, event-rich x-motion.
    let m = Model::new(Params::default());
    let run = |rtol: f64| simulate(&with_rtol(rtol), &[0.8], &[3.0], 30).unwrap();
    let reference = run(1e-13);
    assert!(
        reference.stats.events >= 30,
        "{} events",
        reference.stats.events
    );
    let vmax = reference.beats.xdot.iter().cloned().fold(0.0, f64::max);
    let vmin = reference.beats.xdot[5..]
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    assert!(
        vmax > m.params.c_min && vmin < m.params.c_min,
        "{vmin} .. {vmax}"
    );
    let devs: Vec<f64> = [1e-6, 1e-8, 1e-10]
        .iter()
        .map(|&rtol| {
            let r = run(rtol);
            assert_eq!(r.stats.events, reference.stats.events, "rtol {rtol}");
            (0..=30)
                .map(|k| {
                    ((r.beats.x[k] - reference.beats.x[k]).abs() / 1e-3)
                        .max((r.beats.xdot[k] - reference.beats.xdot[k]).abs() / m.params.c_min)
                        .max((r.beats.y[k] - reference.beats.y[k]).abs() / m.h_max)
                })
                .fold(0.0, f64::max)
        })
        .collect();
    eprintln!("scaled deviations from rtol 1e-13 at rtol 1e-6, 1e-8, 1e-10: {devs:?}");
    assert!(devs[0] > devs[1] && devs[1] > devs[2], "{devs:?}");
    assert!(devs[2] < 1e-6, "{devs:?}");
}

// ---------------------------------------------------------------------------------------------
// The v1 step sequence: the first step after the wave drag's onset, one step size per half-stroke.

#[test]
fn sqrt_onset_error_is_the_tableaus() {
    // f = K√t from t = 0: every stage's value is K√(c_j h), so the embedded error estimate is
    // exactly K h^{3/2} Σ E_j √c_j, whatever the step.
    let k = 3.7;
    for h in [1e-6, 1e-3, 0.5] {
        let mut f = |t: f64, _u: &[f64; 1]| [k * t.max(0.0).sqrt()];
        let step = dopri5::step(&mut f, 0.0, &[0.0], &[0.0], h);
        let per = step.error()[0].abs() / (k * h.powf(1.5));
        assert!(
            (per / skimmer::integrate::SQRT_ONSET_ERROR - 1.0).abs() < 1e-9,
            "h {h}: {per:e}"
        );
    }
}

/// Work counters of `beats` wingbeats of open-loop flight at (q, p) and rtol 1e-6.
fn belt_work(q: f64, p: f64, beats: usize) -> skimmer::integrate::Stats {
    simulate(&with_rtol(1e-6), &[q], &[p], beats).unwrap().stats
}

#[test]
fn few_steps_are_rejected_in_the_belt() {
    // Counts, not times. At q = 1.5 the per-half-stroke step memory and the onset sizing each
    // save more than 1.5 rejections a wingbeat: without either, over 2 are rejected.
    for (q, p, most) in [(1.5, 1.0, 0.8), (2.5, 1.0, 3.0), (0.8, 1.0, 0.05)] {
        let s = belt_work(q, p, 2000);
        let per = s.rejected as f64 / 2000.0;
        eprintln!(
            "q {q}: {per} rejected and {} evaluations a wingbeat",
            s.rhs_evals as f64 / 2000.0
        );
        assert!(per < most, "q {q}: {per} rejected a wingbeat");
    }
}

#[test]
fn each_half_stroke_remembers_its_first_step() {
    let (m, wing) = belt_model_and_wing();
    let opts = SolverOptions::with_rtol(1e-6);
    let mut st = SimState::new(&m, &wing, 0.0, [0.0, 0.0, -0.5 * m.h_max, 0.0], true).unwrap();
    assert_eq!(st.h_stretch, [0.0; 2]);
    let mut last = [0.0; 2];
    for k in 1..=20 {
        advance(&m, &opts, &wing, &mut st, k as f64 * m.period(), &mut Quiet).unwrap();
        for (i, h) in st.h_stretch.iter().enumerate() {
            assert!(
                *h > 0.0 && *h < 0.5 * m.period(),
                "beat {k}: {:?}",
                st.h_stretch
            );
            if last[i] > 0.0 {
                assert!(
                    *h <= 1.2 * last[i] * (1.0 + 1e-12),
                    "beat {k}: {last:?} -> {:?}",
                    st.h_stretch
                );
            }
        }
        last = st.h_stretch;
    }
    // The two half-strokes differ: one memory for both would be the carried step again.
    assert_ne!(st.h_stretch[0], st.h_stretch[1]);
    // A copy with the memory continues exactly as the original; one without it does not.
    let (mut a, mut b) = (st, st);
    b.h_stretch = [0.0; 2];
    let t = 21.0 * m.period();
    advance(&m, &opts, &wing, &mut a, t, &mut Quiet).unwrap();
    advance(&m, &opts, &wing, &mut b, t, &mut Quiet).unwrap();
    let mut c = SimState::new(&m, &wing, st.t, [st.u[0], st.u[1], st.u[2], st.u[3]], true)
        .unwrap()
        .with_control_of(&st);
    c.u = st.u;
    c.mode = st.mode;
    advance(&m, &opts, &wing, &mut c, t, &mut Quiet).unwrap();
    assert_eq!(a, c);
    assert_ne!(a.u, b.u);
}

// ---------------------------------------------------------------------------------------------
// Input checks.

#[test]
fn simulate_rejects_bad_inputs() {
    let s = SimSetup::new(Params::default());
    assert!(matches!(
        simulate(&s, &[1.0, 2.0], &[0.0], 3),
        Err(SimError::Input(_))
    ));
    assert!(matches!(
        simulate(&s, &[f64::NAN], &[0.0], 3),
        Err(SimError::Input(_))
    ));
    assert!(matches!(
        simulate(&s, &[1.0], &[f64::INFINITY], 3),
        Err(SimError::Input(_))
    ));
    let mut bad = s.clone();
    bad.phi = f64::NAN;
    assert!(simulate(&bad, &[1.0], &[0.0], 3).is_err());
    let mut bad = s.clone();
    bad.y0 = Some(2.0 * Model::new(Params::default()).h_max);
    assert!(matches!(
        simulate(&bad, &[1.0], &[0.0], 3),
        Err(SimError::State(_))
    ));
    let mut bad = s.clone();
    bad.solver.rtol = 0.1;
    assert!(matches!(
        simulate(&bad, &[1.0], &[0.0], 3),
        Err(SimError::Config(_))
    ));
    // A per-beat schedule of the right length is fine; zero wingbeats give the start alone.
    assert_eq!(
        simulate(&s, &[1.0, 2.0, 0.5], &[0.0], 3)
            .unwrap()
            .beats
            .t
            .len(),
        4
    );
    assert_eq!(simulate(&s, &[1.0], &[0.0], 0).unwrap().beats.y.len(), 1);
}

#[test]
fn advance_to_the_present_is_a_no_op() {
    let m = Model::new(Params::default());
    let wing = Wing {
        lift: m.weight,
        p: 1.0,
        r: m.params.r,
        phi: FRAC_PI_2,
    };
    let st0 = SimState::new(&m, &wing, 0.0, [0.0, 0.1, -0.5 * m.h_max, 0.01], true).unwrap();
    let mut st = st0;
    let stats = advance(
        &m,
        &SolverOptions::default(),
        &wing,
        &mut st,
        0.0,
        &mut Quiet,
    )
    .unwrap();
    assert_eq!(stats.steps, 0);
    // Only the suggested step size may be filled in.
    assert_eq!(
        (st.t, st.u, st.mode, st.fast),
        (st0.t, st0.u, st0.mode, st0.fast)
    );
    // Splitting an interval at a wingbeat boundary changes nothing.
    let opts = SolverOptions::with_rtol(1e-10);
    let mut whole = st0;
    advance(&m, &opts, &wing, &mut whole, 2.0 * m.period(), &mut Quiet).unwrap();
    let mut parts = st0;
    advance(&m, &opts, &wing, &mut parts, m.period(), &mut Quiet).unwrap();
    advance(&m, &opts, &wing, &mut parts, 2.0 * m.period(), &mut Quiet).unwrap();
    assert_eq!(whole.t, parts.t);
    for i in 0..4 {
        let scale = [1e-3, m.params.c_min, m.h_max, m.ydot_scale()][i];
        assert!(
            (whole.u[i] - parts.u[i]).abs() < 1e-7 * scale,
            "component {i}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The observer's defaults and the work counters.

/// An observer that overrides nothing asks for no steps and never interrupts: [`Quiet`] is
/// every caller's default, and a `true` from either would make each `advance` call `on_step`
/// or stop at its first poll.
#[test]
fn the_default_observer_wants_no_steps_and_never_interrupts() {
    let mut q = Quiet;
    assert!(!q.wants_steps());
    assert!(!q.interrupted());
}

/// Counters of two calls add component by component.
#[test]
fn work_counters_add_up() {
    let mut a = Stats {
        steps: 3,
        rejected: 1,
        events: 2,
        rhs_evals: 20,
    };
    a += Stats {
        steps: 5,
        rejected: 4,
        events: 7,
        rhs_evals: 11,
    };
    assert_eq!(
        a,
        Stats {
            steps: 8,
            rejected: 5,
            events: 9,
            rhs_evals: 31,
        }
    );
}

/// Records the size of each accepted step.
struct StepSizes(Vec<f64>);
impl Observer for StepSizes {
    fn wants_steps(&self) -> bool {
        true
    }
    fn on_step(&mut self, step: &dopri5::Step, _t1: f64, _mode: Mode) {
        self.0.push(step.h);
    }
}

/// A call that starts between two stroke reversals goes on with the state's own next step; one
/// that starts on a reversal begins the new half-stroke from the step remembered for its kind
/// (docs/physics.md). Both sizes are far below any error-controlled step, so the first attempt
/// is accepted as it is.
#[test]
fn only_a_call_that_starts_on_a_reversal_takes_the_half_strokes_remembered_step() {
    let m = Model::new(Params::default());
    let wing = Wing {
        lift: 2.0 * m.weight,
        p: 0.3,
        r: m.params.r,
        phi: FRAC_PI_2,
    };
    let opts = SolverOptions::default();
    let (own, remembered) = (1e-7, 3e-7);
    let first_step = |t0: f64| {
        let mut st = SimState::new(&m, &wing, t0, [0.0, 0.1, -0.5 * m.h_max, 0.0], true).unwrap();
        st.h = own;
        st.h_stretch = [remembered, remembered];
        let mut obs = StepSizes(Vec::new());
        advance(&m, &opts, &wing, &mut st, t0 + 20.0 * remembered, &mut obs).unwrap();
        obs.0[0]
    };
    let reversal = next_phase_point(&m, &wing, 0.0, 0.0);
    // a time far past rounding from a reversal (here over 10^5 ulps after one) is between reversals
    for t0 in [
        0.0,
        0.5 * reversal,
        reversal + 0.25 * m.period(),
        reversal + 1e-13,
    ] {
        assert_eq!(first_step(t0), own, "t0 = {t0}: between reversals");
    }
    for t0 in [
        reversal,
        reversal + 0.5 * m.period(),
        reversal + 7.5 * m.period(),
    ] {
        assert_eq!(first_step(t0), remembered, "t0 = {t0}: on a reversal");
    }
}
