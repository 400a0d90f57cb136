//! Parameters, their validation and the task configuration files with keyword overrides.

use std::path::{Path, PathBuf};

use skimmer::env::task::Task;
use skimmer::env::tasks::skim::Skim;
use skimmer::env::tasks::takeoff::Takeoff;
use skimmer::{AnyTask, ConfigError, Meniscus, Params, SolverOptions, TaskConfig};

const TAKEOFF_TOML: &str = Takeoff::TOML;
const SKIM_TOML: &str = Skim::TOML;

fn takeoff(cfg: TaskConfig) -> Takeoff {
    match cfg.task {
        AnyTask::Takeoff(t) => t,
        other => panic!("not a takeoff config: {other:?}"),
    }
}

fn skim(cfg: TaskConfig) -> Skim {
    match cfg.task {
        AnyTask::Skim(t) => t,
        other => panic!("not a skim config: {other:?}"),
    }
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn over(pairs: &[(&str, toml::Value)]) -> toml::Table {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

fn none() -> toml::Table {
    toml::Table::new()
}

/// The error's Display text, asserting it contains every one of `needles`.
#[track_caller]
fn assert_mentions(err: &ConfigError, needles: &[&str]) {
    let text = err.to_string();
    for n in needles {
        assert!(text.contains(n), "error `{text}` does not mention `{n}`");
    }
}

/// The built-in `task` with the overrides `pairs`, which must be accepted.
#[track_caller]
fn builtin(task: &str, pairs: &[(&str, toml::Value)]) -> TaskConfig {
    match TaskConfig::builtin(task, &over(pairs)) {
        Ok(cfg) => cfg,
        Err(e) => panic!("{task} {pairs:?} was refused: {e}"),
    }
}

/// The error of the built-in `task` with the overrides `pairs`, asserting it mentions `needles`.
#[track_caller]
fn builtin_err(task: &str, pairs: &[(&str, toml::Value)], needles: &[&str]) -> ConfigError {
    match TaskConfig::builtin(task, &over(pairs)) {
        Ok(cfg) => panic!("{task} {pairs:?} was accepted: {cfg:?}"),
        Err(e) => {
            assert_mentions(&e, needles);
            e
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Params defaults and validation.

#[test]
fn default_params_are_the_beetle_toml_values() {
    let p = Params::default();
    // A literal with every field (no `..`), so a new parameter must be pinned here too.
    let paper = Params {
        mass: 2.2e-6,
        gravity: 9.81,
        sigma: 0.072,
        r_claw: 57e-6,
        capillary_length: 2.709e-3,
        c_min: 0.23,
        rho_water: 1000.0,
        rho_air: 1.2,
        cd_body: 1.5,
        body_a: 6e-3,
        body_b: 4e-3,
        cd_leg: 3.0,
        n_legs: 4,
        frequency: 116.0,
        r: 0.15,
        wingtip_speed: 2.7,
        meniscus: Meniscus::Literal,
        wetted: false,
    };
    assert_eq!(p, paper);
    p.validate().unwrap();

    // And the file itself, parsed independently, gives the same struct.
    let text = std::fs::read_to_string(repo().join("envs/beetle.toml")).unwrap();
    let from_file: Params = toml::from_str(&text).unwrap();
    assert_eq!(from_file, p);
    // Every key of the file is a field (and vice versa).
    let table: toml::Table = text.parse().unwrap();
    let back = toml::Table::try_from(&p).unwrap();
    let mut a: Vec<_> = table.keys().collect();
    let mut b: Vec<_> = back.keys().collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
}

#[track_caller]
fn invalid(p: Params, field: &str, value: &str) {
    let e = p.validate().expect_err("accepted an invalid parameter");
    match &e {
        ConfigError::Invalid {
            field: f, value: v, ..
        } => {
            assert_eq!(f, field);
            assert_eq!(v, value);
        }
        other => panic!("expected ConfigError::Invalid, got {other:?}"),
    }
    assert_mentions(&e, &[field, value]);
}

#[test]
fn validate_names_field_and_value() {
    let d = Params::default;
    invalid(Params { mass: -1.0, ..d() }, "mass", "-1.0");
    invalid(
        Params {
            mass: -2.5e-6,
            ..d()
        },
        "mass",
        &format!("{:?}", -2.5e-6f64),
    );
    invalid(Params { n_legs: 3, ..d() }, "n_legs", "3");
    invalid(Params { n_legs: 0, ..d() }, "n_legs", "0");
    invalid(Params { r: 2.0, ..d() }, "r", "2.0");
    invalid(Params { r: -0.1, ..d() }, "r", "-0.1");
    invalid(
        Params {
            frequency: 0.0,
            ..d()
        },
        "frequency",
        "0.0",
    );
    invalid(
        Params {
            sigma: f64::NAN,
            ..d()
        },
        "sigma",
        "NaN",
    );
    invalid(
        Params {
            gravity: f64::INFINITY,
            ..d()
        },
        "gravity",
        "inf",
    );
    invalid(
        Params {
            rho_air: -1.0,
            ..d()
        },
        "rho_air",
        "-1.0",
    );
    // H = R ln(2κ⁻¹/R) ≤ 0.
    invalid(
        Params {
            capillary_length: 1e-5,
            ..d()
        },
        "capillary_length",
        "0.00001",
    );
    // Zero air density or drag coefficients are allowed (non-negative fields).
    Params {
        rho_air: 0.0,
        cd_body: 0.0,
        cd_leg: 0.0,
        ..d()
    }
    .validate()
    .unwrap();
    // Edge values of r.
    Params { r: 0.0, ..d() }.validate().unwrap();
    Params { r: 1.0, ..d() }.validate().unwrap();
    Params { n_legs: 2, ..d() }.validate().unwrap();
}

#[test]
fn with_overrides_replaces_and_checks() {
    let p =
        Params::with_overrides(&over(&[("n_legs", 2.into()), ("frequency", 60.0.into())])).unwrap();
    assert_eq!(p.n_legs, 2);
    assert_eq!(p.frequency, 60.0);
    assert_eq!(p.mass, Params::default().mass);
    let e = Params::with_overrides(&over(&[("wings", 2.into())])).unwrap_err();
    assert!(matches!(e, ConfigError::Unknown { .. }));
    assert_mentions(&e, &["wings"]);
    let e = Params::with_overrides(&over(&[("mass", (-1.0).into())])).unwrap_err();
    assert_mentions(&e, &["mass", "-1"]);
}

// ---------------------------------------------------------------------------------------------
// Built-in task configs and overrides.

#[test]
fn builtin_configs_parse_and_match_their_files() {
    for (name, text, file) in [
        ("takeoff", Takeoff::TOML, "envs/takeoff.toml"),
        ("skim", Skim::TOML, "envs/skim.toml"),
    ] {
        let cfg = TaskConfig::builtin(name, &none()).unwrap();
        assert_eq!(cfg.task.name(), name);
        assert_eq!(cfg.physics, Params::default());
        assert_eq!(cfg.solver.rtol, 1e-6);
        assert_eq!(
            cfg.solver.capture_speed,
            SolverOptions::default().capture_speed
        );
        assert_eq!(cfg, TaskConfig::from_toml_str(text, &none()).unwrap());
        assert_eq!(
            cfg,
            TaskConfig::from_file(&repo().join(file), &none()).unwrap()
        );
        // The registry knows the same text under the same name.
        assert_eq!(skimmer::env::task_info(name).unwrap().toml, text);
    }
    let t = TaskConfig::builtin("takeoff", &none()).unwrap();
    let tk = takeoff(t.clone());
    assert_eq!(tk.horizon, 200);
    assert_eq!(tk.success_beats, 20);
    assert_eq!(t.action.q_max, 4.0);
    assert_eq!(t.action.force_max, 4.0);
    let s = TaskConfig::builtin("skim", &none()).unwrap();
    assert_eq!(skim(s.clone()).horizon, 200);
    assert_eq!(s.action.p_max, 2.0);
    let e = TaskConfig::builtin("no-such-task", &none()).unwrap_err();
    assert_mentions(&e, &["task", "no-such-task"]);
}

#[test]
fn bare_and_dotted_overrides() {
    // The same keys, bare and as `section.key`, land in the same place.
    for (task, [n_legs, rtol, q_max, horizon]) in [
        ("takeoff", ["n_legs", "rtol", "q_max", "horizon"]),
        (
            "skim",
            [
                "physics.n_legs",
                "solver.rtol",
                "action.q_max",
                "skim.horizon",
            ],
        ),
    ] {
        let cfg = builtin(
            task,
            &[
                (n_legs, 2.into()),
                (rtol, 1e-9.into()),
                (q_max, 2.5.into()),
                (horizon, 50.into()),
            ],
        );
        assert_eq!(cfg.physics.n_legs, 2, "{task}");
        assert_eq!(cfg.solver.rtol, 1e-9, "{task}");
        assert_eq!(cfg.action.q_max, 2.5, "{task}");
        assert_eq!(cfg.task.horizon(), 50, "{task}");
        // Untouched keys keep their values.
        assert_eq!(cfg.physics.mass, 2.2e-6);
        assert_eq!(cfg.action.q_min, 0.0);
    }
    let cfg = builtin(
        "skim",
        &[
            ("physics.meniscus", "symmetric".into()),
            ("wetted", true.into()),
        ],
    );
    assert_eq!(cfg.physics.meniscus, Meniscus::Symmetric);
    assert!(cfg.physics.wetted);

    // Bare `horizon` goes to whichever task section the file has.
    let cfg = builtin("skim", &[("horizon", 7.into())]);
    assert_eq!(skim(cfg).horizon, 7);
    // Arrays (start ranges) can be overridden too.
    let cfg = builtin(
        "takeoff",
        &[("start_y", toml::Value::Array(vec![0.1.into(), 0.1.into()]))],
    );
    assert_eq!(takeoff(cfg).start_y, [0.1, 0.1]);
}

#[test]
fn unknown_override_keys_are_named() {
    for task in ["takeoff", "skim"] {
        let e = builtin_err(task, &[("wingspan", 1.into())], &["wingspan"]);
        assert!(matches!(e, ConfigError::Unknown { .. }), "{e:?}");
        let e = builtin_err(
            task,
            &[("physics.wingspan", 1.into())],
            &["physics.wingspan"],
        );
        assert!(matches!(e, ConfigError::Unknown { .. }), "{e:?}");
        builtin_err(
            task,
            &[("solver.tolerance", 1e-6.into())],
            &["solver.tolerance"],
        );
        // A section that does not exist.
        builtin_err(task, &[("wings.count", 4.into())], &["wings"]);
    }
    // The other task's section.
    builtin_err("takeoff", &[("skim.horizon", 10.into())], &["skim"]);
    builtin_err("skim", &[("success_beats", 10.into())], &["success_beats"]);
}

#[test]
fn wrong_types_are_rejected_naming_the_key() {
    let e = builtin_err("takeoff", &[("n_legs", "four".into())], &["n_legs"]);
    assert!(matches!(e, ConfigError::Parse(_)), "{e:?}");
    builtin_err("takeoff", &[("n_legs", 3.5.into())], &["n_legs"]);
    builtin_err("skim", &[("horizon", 2.5.into())], &["horizon"]);
    builtin_err("skim", &[("horizon", (-1).into())], &["horizon"]);
    builtin_err("takeoff", &[("rtol", "1e-6".into())], &["rtol"]);
    builtin_err(
        "takeoff",
        &[("meniscus", "curved".into())],
        &["meniscus", "curved"],
    );
    builtin_err("takeoff", &[("wetted", 1.into())], &["wetted"]);
    builtin_err("takeoff", &[("start_y", 0.1.into())], &["start_y"]);
}

#[test]
fn unphysical_override_values_are_rejected() {
    let cases: Vec<(&str, (&str, toml::Value), &str)> = vec![
        ("takeoff", ("n_legs", 3.into()), "3"),
        ("takeoff", ("mass", (-1.0).into()), "-1"),
        ("skim", ("frequency", 0.0.into()), "0"),
        ("skim", ("r", 2.0.into()), "2"),
        ("takeoff", ("rtol", 1.0.into()), "1"),
        ("takeoff", ("rtol", 0.0.into()), "0"),
        ("takeoff", ("horizon", 0.into()), "0"),
        ("takeoff", ("success_beats", 0.into()), "0"),
        ("takeoff", ("beat_cost", (-0.1).into()), "-0.1"),
        ("skim", ("break_penalty", (-1.0).into()), "-1"),
        ("skim", ("force_max", 0.0.into()), "0"),
        ("skim", ("p_min", (-1.0).into()), "-1"),
    ];
    for (task, (k, v), shown) in cases {
        let e = builtin_err(task, &[(k, v)], &[k, shown]);
        assert!(matches!(e, ConfigError::Invalid { .. }), "{k}: {e:?}");
    }
    // A start range with a > b.
    builtin_err(
        "takeoff",
        &[("start_y", toml::Value::Array(vec![0.5.into(), 0.1.into()]))],
        &["start_y", "0.5", "0.1"],
    );
}

#[test]
fn q_max_below_q_min_is_rejected() {
    let e = builtin_err("takeoff", &[("q_min", 5.0.into())], &["q_max", "q_min"]);
    assert!(matches!(e, ConfigError::Invalid { .. }), "{e:?}");
    builtin_err(
        "skim",
        &[("q_min", 2.0.into()), ("q_max", 1.0.into())],
        &["q_max", "1", "q_min"],
    );
    builtin_err("skim", &[("p_min", 3.0.into())], &["p_max", "p_min"]);
    // Equal bounds are fine.
    builtin("skim", &[("q_min", 1.0.into()), ("q_max", 1.0.into())]);
}

// ---------------------------------------------------------------------------------------------
// Task files.

#[test]
fn malformed_toml_is_a_parse_error() {
    for text in [
        "task = \n",
        "task = \"takeoff\"\n[physics\nn_legs = 4\n",
        "task = \"takeoff\"\n[physics]\nn_legs = = 4\n",
        "this is not toml",
    ] {
        let e = TaskConfig::from_toml_str(text, &none()).unwrap_err();
        assert!(matches!(e, ConfigError::Parse(_)), "{text:?}: {e:?}");
        assert_mentions(&e, &["malformed"]);
    }
    // Well-formed TOML without a task, with an unknown task, or without its section.
    for text in [
        "[physics]\nn_legs = 4\n",
        "task = \"no-such-task\"\n",
        "task = 3\n",
        &TAKEOFF_TOML.replace("\n[takeoff]", "\n[skim]"),
    ] {
        assert!(
            TaskConfig::from_toml_str(text, &none()).is_err(),
            "{text:?}"
        );
    }
    // Sections missing from a task file are named.
    let e = TaskConfig::from_toml_str("task = \"takeoff\"\n[physics]\n", &none()).unwrap_err();
    assert_mentions(&e, &["action"]);
    // [physics] and [solver] may be left out: they default.
    let text = TAKEOFF_TOML
        .replace("\n[physics]\nn_legs = 4\n", "\n")
        .replace("\n[solver]\nrtol = 1e-6\n", "\n");
    assert!(!text
        .lines()
        .any(|l| l.trim() == "[solver]" || l.trim() == "[physics]"));
    let cfg = TaskConfig::from_toml_str(&text, &none()).unwrap();
    assert_eq!(cfg.physics, Params::default());
    assert_eq!(cfg.solver, SolverOptions::default());
    let text = TAKEOFF_TOML.replace("\n[takeoff]", "\n[unused]");
    let e = TaskConfig::from_toml_str(&text, &none()).unwrap_err();
    assert_mentions(&e, &["takeoff"]);
}

#[test]
fn unknown_keys_in_task_files_are_named() {
    let text = TAKEOFF_TOML.replace("\n[physics]\n", "\n[physics]\nwingspan = 1.0\n");
    assert_ne!(text, TAKEOFF_TOML);
    let e = TaskConfig::from_toml_str(&text, &none()).unwrap_err();
    assert!(matches!(e, ConfigError::Unknown { .. }), "{e:?}");
    assert_mentions(&e, &["physics.wingspan"]);

    let text = TAKEOFF_TOML.replace("\n[takeoff]\n", "\n[takeoff]\nbonus_beats = 3\n");
    assert_ne!(text, TAKEOFF_TOML);
    let e = TaskConfig::from_toml_str(&text, &none()).unwrap_err();
    assert_mentions(&e, &["bonus_beats"]);

    let text = SKIM_TOML.replace("\n[solver]\n", "\n[solver]\natol = 1e-9\n");
    assert_ne!(text, SKIM_TOML);
    let e = TaskConfig::from_toml_str(&text, &none()).unwrap_err();
    assert_mentions(&e, &["atol"]);

    let text = format!("{SKIM_TOML}\n[extras]\nfoo = 1\n");
    let e = TaskConfig::from_toml_str(&text, &none()).unwrap_err();
    assert_mentions(&e, &["extras"]);

    // A bad value in a file is named like an override's.
    let text = TAKEOFF_TOML.replace("\n[physics]\nn_legs = 4\n", "\n[physics]\nn_legs = 3\n");
    assert_ne!(text, TAKEOFF_TOML);
    let e = TaskConfig::from_toml_str(&text, &none()).unwrap_err();
    assert_mentions(&e, &["n_legs", "3"]);
}

#[test]
fn overrides_apply_on_top_of_files() {
    let text = TAKEOFF_TOML.replace("\n[physics]\nn_legs = 4\n", "\n[physics]\nn_legs = 2\n");
    let cfg = TaskConfig::from_toml_str(&text, &none()).unwrap();
    assert_eq!(cfg.physics.n_legs, 2);
    let cfg = TaskConfig::from_toml_str(&text, &over(&[("n_legs", 4.into())])).unwrap();
    assert_eq!(cfg.physics.n_legs, 4);
}

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let path = Path::new("/nonexistent/skimmer/takeoff-missing.toml");
    let e = TaskConfig::from_file(path, &none()).unwrap_err();
    match &e {
        ConfigError::Io { path: p, reason } => {
            assert_eq!(p, &path.display().to_string());
            assert!(!reason.is_empty());
        }
        other => panic!("expected ConfigError::Io, got {other:?}"),
    }
    assert_mentions(&e, &["/nonexistent/skimmer/takeoff-missing.toml"]);
    // A directory is not a file either.
    let e = TaskConfig::from_file(&repo().join("envs"), &none()).unwrap_err();
    assert!(matches!(e, ConfigError::Io { .. }), "{e:?}");
}

// Solver keys the task files leave to their defaults (`capture_speed`, `max_steps_per_beat`,
// `max_events_per_beat`; the files set only `rtol`) can be overridden, bare or as `solver.key`
// (this failed with `Unknown` before commit 0d33024 filled [solver] from the defaults).
#[test]
fn solver_keys_with_defaults_can_be_overridden() {
    let cfg = builtin("takeoff", &[("capture_speed", 2e-4.into())]);
    assert_eq!(cfg.solver.capture_speed, 2e-4);
    let cfg = builtin("skim", &[("solver.max_events_per_beat", 100.into())]);
    assert_eq!(cfg.solver.max_events_per_beat, 100);
    let e = builtin_err(
        "takeoff",
        &[("max_steps_per_beat", 0.into())],
        &["max_steps_per_beat", "0"],
    );
    assert!(matches!(e, ConfigError::Invalid { .. }), "{e:?}");
}

#[test]
fn a_task_reads_only_its_own_section() {
    let t = takeoff(TaskConfig::from_toml_str(Takeoff::TOML, &none()).unwrap());
    assert_eq!(t.horizon, 200);
    let section = toml::Value::Table(toml::Table::new());
    let e = skimmer::env::task::parse::<Takeoff>("skim", section).unwrap_err();
    assert_mentions(&e, &["skim", "takeoff"]);
    // A file of another task under the registry's loader, and an extra section, are errors.
    let path = repo().join("envs/skim.toml");
    let e = TaskConfig::load("takeoff", Some(&path), &none()).unwrap_err();
    assert_mentions(&e, &["skim", "takeoff"]);
    let text = format!("{}\n[extra]\nkey = 1\n", Takeoff::TOML);
    let e = TaskConfig::from_toml_str(&text, &none()).unwrap_err();
    assert_mentions(&e, &["extra"]);
}

// ---------------------------------------------------------------------------------------------
// Start ranges against the physics a level's [domain] can draw.

#[test]
fn domain_corners_span_the_box_of_factors() {
    use skimmer::env::variation::Domain;
    assert_eq!(Domain::default().corners(), vec![[1.0; 3]]);
    let d = Domain {
        sigma_spread: 0.1,
        r_spread: 0.2,
        mass_spread: 0.3,
    };
    let corners = d.corners();
    assert_eq!(corners.len(), 8);
    for (i, s) in [0.1, 0.2, 0.3].into_iter().enumerate() {
        for c in &corners {
            assert!(c[i] == 1.0 - s || c[i] == 1.0 + s, "{c:?}");
        }
        // Each factor is at its low end in half the corners and at its high end in the others.
        assert_eq!(corners.iter().filter(|c| c[i] > 1.0).count(), 4);
    }
    let mut seen = corners.clone();
    seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
    seen.dedup();
    assert_eq!(seen.len(), 8, "{corners:?}");
}

/// `1 − rest/H`: the top of `start_y` with which the claw starts at H, for `physics`.
fn top_of_start_y(cfg: &TaskConfig, factors: [f64; 3]) -> f64 {
    use skimmer::env::variation::Domain;
    let m = skimmer::Model::new(Domain::apply(&cfg.physics, factors));
    (m.h_max - m.rest_height()) / m.h_max
}

#[test]
fn start_ranges_are_checked_at_the_domain_extremes() {
    use skimmer::env::environment::{Env, StartState};
    let sym = ("meniscus", toml::Value::from("symmetric"));
    let spreads = [
        ("sigma_spread", toml::Value::from(0.2)),
        ("mass_spread", toml::Value::from(0.2)),
    ];
    let nominal = builtin("takeoff", std::slice::from_ref(&sym));
    let hi = top_of_start_y(&nominal, [1.0; 3]);
    let range = |top: f64| ("start_y", toml::Value::from(vec![0.999 * top, top]));
    // Accepted without a domain; refused with one, naming the corner where the claw would start
    // above H (the most σ and the least mass hold the claw highest at rest).
    builtin("takeoff", &[sym.clone(), range(hi)]);
    let with = |r| [sym.clone(), spreads[0].clone(), spreads[1].clone(), r];
    builtin_err(
        "takeoff",
        &with(range(hi)),
        &["start_y", "[domain]", "sigma x 1.2", "mass x 0.8"],
    );
    // The top of that corner is accepted, and then every seeded reset starts.
    let worst = top_of_start_y(&nominal, [1.2, 1.0, 0.8]);
    assert!(worst < hi);
    let cfg = builtin("takeoff", &with(range(worst)));
    let mut env = Env::new(cfg).unwrap();
    for seed in 0..2000 {
        if let Err(e) = env.reset(Some(seed), &StartState::default()) {
            panic!("seed {seed}: {e}");
        }
    }
    // The bottom of the range moves with the domain too (100 H below the water line); 1e-9 H
    // inside the nominal bound (the bound itself can start an ulp below -100 H: refused).
    let lo = -100.0 + top_of_start_y(&nominal, [1.0; 3]) - 1.0 + 1e-9;
    let low = |bottom: f64| ("start_y", toml::Value::from(vec![bottom, bottom + 1.0]));
    builtin("takeoff", &[sym.clone(), low(lo)]);
    builtin_err(
        "takeoff",
        &with(low(lo)),
        &["start_y", "sigma x 0.8", "mass x 1.2"],
    );
}

/// A refused `start_y` says the range it must lie in, in units of H: from 100 H below the water
/// line to H (100 H wetted), less the rest height (cargo-mutants found every slip of that
/// arithmetic passing: the refusal itself is checked in metres).
#[test]
fn a_refused_start_y_names_its_range_in_units_of_h() {
    use skimmer::env::environment::Env;
    for task in ["takeoff", "skim"] {
        for (meniscus, wetted) in [
            ("literal", false),
            ("symmetric", false),
            ("symmetric", true),
        ] {
            let physics = [
                ("meniscus", toml::Value::from(meniscus)),
                ("wetted", wetted.into()),
            ];
            let m = Env::new(builtin(task, &physics)).unwrap().model().clone();
            let (h, rest) = (m.h_max, m.rest_height());
            let top = if wetted { 100.0 * h } else { h };
            let (lo, hi) = ((-100.0 * h - rest) / h, (top - rest) / h);
            let mut pairs = physics.to_vec();
            pairs.push(("start_y", toml::Value::from(vec![-1000.0, 0.0])));
            builtin_err(
                task,
                &pairs,
                &["start_y", &format!("must lie in [{lo}, {hi}]")],
            );
        }
    }
}

/// The one force cap: q·√(1+p²) never above force_max, a request under it unchanged, and the
/// mapped action capped by it.
#[test]
fn the_force_cap_lowers_q_only_above_force_max() {
    let a = builtin("takeoff", &[]).action;
    let norm = |p: f64| (1.0f64 + p * p).sqrt();
    assert_eq!(a.cap_force(1.0, 0.5), 1.0);
    let q = a.cap_force(4.0, 1.0);
    assert_eq!(q, a.force_max / norm(1.0));
    assert!(q * norm(1.0) <= a.force_max * (1.0 + 1e-15));
    // Exactly at the cap: unchanged.
    assert_eq!(a.cap_force(a.force_max, 0.0), a.force_max);
    let (q, p) = a.to_qp([1.0, 1.0]).unwrap();
    assert_eq!((q, p), (a.cap_force(a.q_max, a.p_max), a.p_max));
}

/// Exactly at the cap the request is kept: where q·√(1+p²) rounds to force_max, q is not
/// replaced by force_max / √(1+p²), which can differ from it in the last bit.
#[test]
fn the_force_cap_keeps_a_request_exactly_at_it() {
    let a = builtin("takeoff", &[]).action;
    let p = 0.3;
    let norm = (1.0f64 + p * p).sqrt();
    let q = f64::from_bits((a.force_max / norm).to_bits() + 1);
    assert_eq!(
        q * norm,
        a.force_max,
        "the case needs a q exactly at the cap"
    );
    assert_ne!(q, a.force_max / norm);
    assert_eq!(a.cap_force(q, p), q);
}

/// The action map is linear from the range's low end: a range that does not start at 0 (the
/// shipped ones all do) maps the action's middle to the middle of [min, max].
#[test]
fn the_action_map_spans_ranges_that_do_not_start_at_zero() {
    let mut a = builtin("skim", &[]).action;
    (a.q_min, a.q_max, a.p_min, a.p_max, a.force_max) = (1.0, 3.0, 0.5, 1.5, 1000.0);
    assert_eq!(a.to_qp([0.0, 0.0]).unwrap(), (2.0, 1.0));
    assert_eq!(a.to_qp([-1.0, 1.0]).unwrap(), (1.0, 1.5));
}
