//! Property-based tests (proptest) of the core: arbitrary parameters (the whole physical class
//! around the beetle, both tasks, both readings, wetted or not), starts and actions where the
//! behaviour is (mostly inside [-1, 1], some out of range) keep the unclipped state finite and
//! physical (`check_step`, shared with the fuzz targets); arbitrary config text never panics.

#[path = "../fuzz/targets.rs"]
mod targets;

use proptest::prelude::*;
use skimmer::env::{Env, StartState};
use skimmer::TaskConfig;

/// One physical parameter set: every key of the class the env is meant for, drawn as a whole
/// (a factor ~2–4 around the beetle's values), not one value at a time.
#[derive(Debug, Clone)]
struct Physics {
    task: &'static str,
    n_legs: i64,
    r: f64,
    frequency: f64,
    sigma: f64,
    mass: f64,
    r_claw: f64,
    capillary_length: f64,
    c_min: f64,
    rho_air: f64,
    cd_leg: f64,
    meniscus: &'static str,
    wetted: bool,
    rtol: f64,
    gravity: f64,
    rho_water: f64,
    cd_body: f64,
    body_a: f64,
    body_b: f64,
    wingtip_speed: f64,
}

fn physics() -> impl Strategy<Value = Physics> {
    (
        (
            prop::sample::select(vec!["takeoff", "skim"]),
            prop::sample::select(vec![2i64, 4]),
            0.0f64..=1.0,
            10.0f64..500.0,
            0.035f64..0.2,
            1e-6f64..5e-6,
            25e-6f64..120e-6,
        ),
        (
            1.5e-3f64..4e-3,
            0.1f64..0.4,
            0.0f64..2.4,
            0.0f64..6.0,
            prop::sample::select(vec!["literal", "symmetric"]),
            any::<bool>(),
            prop::sample::select(vec![1e-8, 1e-6, 1e-4]),
        ),
        (
            5.0f64..20.0,
            500.0f64..2000.0,
            0.0f64..3.0,
            3e-3f64..9e-3,
            2e-3f64..6e-3,
            0.0f64..5.0,
        ),
    )
        .prop_map(|(a, b, c)| {
            let (task, n_legs, r, frequency, sigma, mass, r_claw) = a;
            let (capillary_length, c_min, rho_air, cd_leg, meniscus, wetted, rtol) = b;
            let (gravity, rho_water, cd_body, body_a, body_b, wingtip_speed) = c;
            Physics {
                task,
                n_legs,
                r,
                frequency,
                sigma,
                mass,
                r_claw,
                capillary_length,
                c_min,
                rho_air,
                cd_leg,
                meniscus,
                wetted,
                rtol,
                gravity,
                rho_water,
                cd_body,
                body_a,
                body_b,
                wingtip_speed,
            }
        })
}

fn config(p: &Physics) -> TaskConfig {
    let mut t = toml::Table::new();
    t.insert("n_legs".into(), p.n_legs.into());
    for (k, v) in [
        ("r", p.r),
        ("frequency", p.frequency),
        ("sigma", p.sigma),
        ("mass", p.mass),
        ("r_claw", p.r_claw),
        ("capillary_length", p.capillary_length),
        ("c_min", p.c_min),
        ("rho_air", p.rho_air),
        ("cd_leg", p.cd_leg),
        ("rtol", p.rtol),
        ("gravity", p.gravity),
        ("rho_water", p.rho_water),
        ("cd_body", p.cd_body),
        ("body_a", p.body_a),
        ("body_b", p.body_b),
        ("wingtip_speed", p.wingtip_speed),
    ] {
        t.insert(k.into(), v.into());
    }
    t.insert("meniscus".into(), p.meniscus.into());
    t.insert("wetted".into(), p.wetted.into());
    t.insert("horizon".into(), 500i64.into());
    // Bounds the work of a wingbeat; an overrun is a (checked) truncation.
    t.insert("max_steps_per_beat".into(), 20_000i64.into());
    TaskConfig::builtin(p.task, &t).unwrap()
}

/// An action component where the behaviour is: mostly the interior of [-1, 1] (the chaotic
/// belt lives at q ≈ 1–2.8, i.e. a[0] ≈ −0.5…0.4 for q_max = 4), sometimes a corner or the
/// centre, sometimes out of range (clipped: must act as the nearest corner).
fn component() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -1.0f64..=1.0,
        1 => prop::sample::select(vec![-1.0, 0.0, 1.0]),
        1 => prop_oneof![-1e6f64..-1.0, 1.0f64..1e6],
    ]
}

/// A start near the rest state (the task's own draw), or anywhere from −1.5 H to H with up to
/// ±2 (2πfH) vertical and [−1, 2] c_min horizontal speed (in units of the env's scales).
fn start() -> impl Strategy<Value = Option<(f64, f64, f64)>> {
    prop_oneof![
        1 => Just(None),
        2 => (-1.5f64..1.0, -2.0f64..2.0, -1.0f64..2.0).prop_map(Some),
    ]
}

/// In CI (`CI` set), as the Python suite does with hypothesis: the same cases on every run and no
/// regression file, so a case found once cannot make one machine fail every later run (issue
/// 24.1); elsewhere fresh random cases on every run, proptest's default.
fn runner_config() -> ProptestConfig {
    runner_config_for(std::env::var_os("CI").is_some())
}

fn runner_config_for(ci: bool) -> ProptestConfig {
    let mut c = ProptestConfig {
        cases: 96,
        ..ProptestConfig::default()
    };
    if ci {
        c.rng_seed = proptest::test_runner::RngSeed::Fixed(20_261_221);
        c.failure_persistence = None;
    }
    c
}

#[test]
fn in_ci_the_properties_run_fixed_cases_and_persist_none() {
    use proptest::test_runner::RngSeed;
    let ci = runner_config_for(true);
    assert_eq!(ci.rng_seed, RngSeed::Fixed(20_261_221));
    assert!(ci.failure_persistence.is_none());
    assert_eq!(runner_config_for(false).rng_seed, RngSeed::Random);
}

proptest! {
    #![proptest_config(runner_config())]

    #[test]
    fn arbitrary_actions_keep_the_state_finite_and_consistent(
        phys in physics(),
        st in start(),
        seed in any::<u64>(),
        actions in prop::collection::vec((component(), component()), 1..40),
    ) {
        let mut env = Env::new(config(&phys)).unwrap();
        let m = env.model().clone();
        let start = st.map_or(StartState::default(), |(y, yd, xd)| StartState {
            y: Some(y * m.h_max),
            ydot: Some(yd * m.ydot_scale()),
            xdot: Some(xd * m.params.c_min),
            x: None,
        });
        env.reset(Some(seed), &start).unwrap();
        for a in actions {
            let before = *env.state();
            let r = env.step([a.0, a.1]).unwrap();
            // Finite is not enough (the observation clips ±inf to ±100): check_step checks the
            // unclipped state, the time grid, the contact state and the force bounds.
            if let Err(why) = targets::check_step(&env, &before, [a.0, a.1], &r) {
                return Err(TestCaseError::fail(format!("{why}\n  {phys:?}")));
            }
            // Clipped actions act as the nearest point of the box.
            let clipped = [a.0.clamp(-1.0, 1.0), a.1.clamp(-1.0, 1.0)];
            prop_assert_eq!(env.action_to_qp([a.0, a.1]).unwrap(), env.action_to_qp(clipped).unwrap());
            if r.terminated || r.truncated {
                break;
            }
        }
    }

    #[test]
    fn non_finite_actions_are_refused_and_change_nothing(bad in prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY]), slot in 0usize..2) {
        let mut env = Env::new(TaskConfig::builtin("skim", &toml::Table::new()).unwrap()).unwrap();
        env.reset(Some(1), &StartState::default()).unwrap();
        let before = env.snapshot();
        let mut a = [0.1, 0.2];
        a[slot] = bad;
        prop_assert!(env.step(a).is_err());
        prop_assert_eq!(env.snapshot(), before);
    }

    #[test]
    fn arbitrary_config_text_never_panics(text in "\\PC{0,200}") {
        let _ = TaskConfig::from_toml_str(&text, &toml::Table::new());
    }

    #[test]
    fn arbitrary_overrides_never_panic(key in "[a-z_.]{1,20}", v in -1e9f64..1e9) {
        let mut t = toml::Table::new();
        t.insert(key, v.into());
        let _ = TaskConfig::builtin("takeoff", &t);
    }
}
