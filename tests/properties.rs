//! Property-based tests (proptest) of the core: arbitrary actions and parameters never give a
//! non-finite state or an impossible contact state; arbitrary config text never panics.

use proptest::prelude::*;
use skimmer::env::{Env, StartState};
use skimmer::TaskConfig;

fn config(n_legs: i64, r: f64, f: f64, sigma: f64, wetted: bool) -> TaskConfig {
    let mut t = toml::Table::new();
    t.insert("n_legs".into(), n_legs.into());
    t.insert("r".into(), r.into());
    t.insert("frequency".into(), f.into());
    t.insert("sigma".into(), sigma.into());
    t.insert("wetted".into(), wetted.into());
    t.insert("horizon".into(), 500i64.into());
    TaskConfig::builtin("takeoff", &t).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_actions_keep_the_state_finite_and_consistent(
        legs in prop::sample::select(vec![2i64, 4]),
        r in 0.0f64..=1.0,
        f in 10.0f64..500.0,
        sigma in 0.035f64..0.2,
        wetted in any::<bool>(),
        seed in any::<u64>(),
        actions in prop::collection::vec((-1e6f64..1e6, -1e6f64..1e6), 1..30),
    ) {
        let cfg = config(legs, r, f, sigma, wetted);
        let mut env = Env::new(cfg).unwrap();
        env.reset(Some(seed), &StartState::default()).unwrap();
        let h = env.model().h_max;
        for (a0, a1) in actions {
            let res = env.step([a0, a1]).unwrap();
            prop_assert!(res.obs.iter().all(|v| v.is_finite()));
            prop_assert!(res.reward.is_finite());
            let s = env.state();
            prop_assert!(s.u.iter().all(|v| v.is_finite()));
            if s.attached() {
                prop_assert!(s.u[2] <= h * (1.0 + 1e-9) || wetted);
            } else {
                prop_assert!(s.u[2] >= -1e-12);
            }
            if res.terminated || res.truncated {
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
