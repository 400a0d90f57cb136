//! Quick measurement of simple Takeoff policies (exploration aid; the real evaluation is train/).
use skimmer::env::{Env, StartState};
use skimmer::TaskConfig;

type Policy = Box<dyn Fn(&[f32; 4], u64) -> [f64; 2]>;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let task = args.get(1).map(String::as_str).unwrap_or("takeoff");
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(64);
    let mut over = toml::Table::new();
    for kv in args.iter().skip(3) {
        let (k, v) = kv.split_once('=').unwrap();
        let val: toml::Value = format!("v = {v}").parse::<toml::Table>().unwrap()["v"].clone();
        over.insert(k.into(), val);
    }
    let cfg = TaskConfig::builtin(task, &over).unwrap();
    let policies: Vec<(&str, Policy)> = vec![
        ("const max q, p=0", Box::new(|_o, _k| [1.0, -1.0])),
        ("const q=0.75 range", Box::new(|_o, _k| [0.5, -1.0])),
        (
            "feedback ydot>0|air",
            Box::new(|o, _k| {
                if o[1] > 0.0 || o[3] < 0.5 {
                    [1.0, -1.0]
                } else {
                    [-1.0, -1.0]
                }
            }),
        ),
        (
            "alternate",
            Box::new(|_o, k| {
                if k % 2 == 0 {
                    [1.0, -1.0]
                } else {
                    [-1.0, -1.0]
                }
            }),
        ),
        ("skim q=2.5 p=2", Box::new(|_o, _k| [2.5 / 2.0 - 1.0, 1.0])),
        ("skim q=3.0 p=2", Box::new(|_o, _k| [3.0 / 2.0 - 1.0, 1.0])),
    ];
    for (name, pol) in &policies {
        let mut env = Env::new(cfg.clone()).unwrap();
        let mut succ = 0;
        let mut times = vec![];
        let mut effort = 0.0;
        let mut dist = 0.0;
        let mut speed = 0.0;
        let mut breaks = 0;
        let t0 = std::time::Instant::now();
        let mut beats = 0u64;
        for ep in 0..n {
            let mut o = env.reset(Some(1000 + ep), &StartState::default()).unwrap();
            let mut k = 0;
            loop {
                let r = env.step(pol(&o, k)).unwrap();
                k += 1;
                beats += 1;
                o = r.obs;
                effort += r.info.effort;
                if r.info.breaks > 0 {
                    breaks += 1;
                }
                if r.terminated || r.truncated {
                    if r.info.success {
                        succ += 1;
                        times.push(k);
                    }
                    dist += r.info.x;
                    speed += r.info.x / r.info.t;
                    break;
                }
            }
        }
        times.sort();
        let med = if times.is_empty() {
            f64::NAN
        } else {
            times[times.len() / 2] as f64
        };
        println!("{name:24} success {succ}/{n}  median beats {med}  effort/ep {:.1}  dist {:.1} mm  speed {:.3} m/s  eps-with-break {breaks}  ({:.0} beats/s)",
            effort / n as f64, dist / n as f64 * 1e3, speed / n as f64, beats as f64 / t0.elapsed().as_secs_f64());
    }
}
