//! Arbitrary parameters, start states and action sequences (bit patterns, so NaN, inf and
//! huge values too): stepping must never panic, never yield a non-finite observation, and
//! refused actions must leave the env unchanged.
#![no_main]
use libfuzzer_sys::fuzz_target;
use skimmer::env::{Env, StartState};
use skimmer::TaskConfig;

fn f64_at(data: &[u8], i: usize) -> f64 {
    let mut b = [0u8; 8];
    for (k, slot) in b.iter_mut().enumerate() {
        *slot = *data.get(i * 8 + k).unwrap_or(&0);
    }
    f64::from_le_bytes(b)
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let task = if data[0] & 1 == 0 { "takeoff" } else { "skim" };
    let mut over = toml::Table::new();
    over.insert("n_legs".into(), toml::Value::Integer(if data[1] & 1 == 0 { 2 } else { 4 }));
    over.insert("r".into(), toml::Value::Float(f64::from(data[2]) / 255.0));
    over.insert("frequency".into(), toml::Value::Float(10.0 + f64::from(data[3]) * 2.0));
    over.insert("wetted".into(), toml::Value::Boolean(data[1] & 2 != 0));
    over.insert("max_steps_per_beat".into(), toml::Value::Integer(20_000));
    let Ok(cfg) = TaskConfig::builtin(task, &over) else { return };
    let mut env = Env::new(cfg).unwrap();
    let h = env.model().h_max;
    let y = f64_at(data, 1);
    let start = StartState {
        y: (y.is_finite() && y.abs() < 1.0).then_some(y.clamp(-3.0 * h, h)),
        ..Default::default()
    };
    if env.reset(Some(u64::from(data[0])), &start).is_err() {
        return;
    }
    for k in 0..32 {
        let a = [f64_at(data, 2 + 2 * k), f64_at(data, 3 + 2 * k)];
        let before = env.snapshot();
        match env.step(a) {
            Ok(r) => {
                assert!(r.obs.iter().all(|v| v.is_finite()));
                assert!(r.reward.is_finite());
                if r.terminated || r.truncated {
                    break;
                }
            }
            Err(_) => assert_eq!(env.snapshot(), before),
        }
    }
});
