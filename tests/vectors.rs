//! The public test vectors of `tests/data/public_vectors.json`: per-wingbeat states from an
//! independent scipy DOP853 implementation at rtol 1e-12 (docs/model.md#test-vectors).

use skimmer::{simulate, Meniscus, Params, SimSetup, SolverOptions};

fn vectors() -> serde_json::Value {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = here.join("tests/data/public_vectors.json");
    let text = std::fs::read_to_string(&path).expect("tests/data/public_vectors.json");
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Largest scaled deviation from every vector at tolerance `rtol`.
fn max_deviation(rtol: f64) -> f64 {
    let all = vectors();
    let mut worst: f64 = 0.0;
    for case in all["vectors"].as_array().unwrap() {
        let params = Params {
            n_legs: case["legs"].as_u64().unwrap() as u32,
            meniscus: match case["meniscus"].as_str().unwrap() {
                "literal" => Meniscus::Literal,
                _ => Meniscus::Symmetric,
            },
            ..Params::default()
        };
        let mut setup = SimSetup::new(params);
        setup.solver = SolverOptions::with_rtol(rtol);
        setup.y0 = Some(case["y0"].as_f64().unwrap());
        let t = floats(&case["t"]);
        let n = t.len();
        let q = case["q"].as_f64().unwrap();
        let p = case["p"].as_f64().unwrap();
        let res = simulate(&setup, &[q], &[p], n).unwrap();
        let m = skimmer::Model::new(setup.params.clone());
        let scales = [
            ("x", 1e-3),
            ("xdot", m.params.c_min),
            ("y", m.h_max),
            ("ydot", m.ydot_scale()),
        ];
        for (key, scale) in scales {
            let want = floats(&case[key]);
            let got = match key {
                "x" => &res.beats.x,
                "xdot" => &res.beats.xdot,
                "y" => &res.beats.y,
                _ => &res.beats.ydot,
            };
            for k in 0..n {
                let d = (got[k + 1] - want[k]).abs() / scale;
                worst = worst.max(d);
            }
        }
        let attached: Vec<bool> = case["attached"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b.as_bool().unwrap())
            .collect();
        assert_eq!(&res.beats.attached[1..], &attached[..]);
        assert_eq!(
            res.takeoff_times.len(),
            case["takeoff_times"].as_array().unwrap().len()
        );
        for (got, want) in res.beats.t[1..].iter().zip(&t) {
            assert!((got - want).abs() < 1e-15);
        }
    }
    worst
}

#[test]
fn public_vectors_match_at_rtol_1e_10() {
    let d = max_deviation(1e-10);
    eprintln!("max scaled deviation at rtol 1e-10: {d:e}");
    assert!(d < 1e-6, "scaled deviation {d:e}");
}

#[test]
fn public_vectors_converge_with_rtol() {
    // Tightening the tolerance brings the core closer to the rtol-1e-12 reference.
    let loose = max_deviation(1e-6);
    let tight = max_deviation(1e-9);
    eprintln!("max scaled deviation: rtol 1e-6 {loose:e}, rtol 1e-9 {tight:e}");
    assert!(tight < loose);
    assert!(loose < 1e-2);
}
