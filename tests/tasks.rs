//! What every registered task declares: its metrics (for the Python side's evaluation) and the
//! meaning of each key of its section (the Arguments table); and that a task written in its
//! own file, here a throwaway "hover", needs nothing from the env but [`Task`].

use serde::{Deserialize, Serialize};

use skimmer::env::task::{
    self, arguments, Aggregate, BeatSummary, Metric, Outcome, Over, Range, Scales, StartRanges,
    Task, EPISODE_VALUES, METRIC_SCALES, RETURN,
};
use skimmer::env::{env_spec, env_specs, TASKS};
use skimmer::{ConfigError, Model, Params, TaskConfig};

#[test]
fn every_task_declares_metrics_an_evaluation_can_compute() {
    for t in TASKS {
        let headlines = t.metrics.iter().filter(|m| m.headline).count();
        assert_eq!(headlines, 1, "{}: exactly one headline metric", t.name);
        for (i, m) in t.metrics.iter().enumerate() {
            let at = format!("{} metric {}", t.name, m.name);
            assert!(
                EPISODE_VALUES.iter().any(|(name, _)| *name == m.of),
                "{at}: {:?} is no per-episode value",
                m.of
            );
            assert!(m.per.is_none_or(|p| METRIC_SCALES.contains(&p)), "{at}");
            assert!(m.factor.is_finite() && m.factor > 0.0, "{at}");
            assert!(!m.meaning.is_empty(), "{at}");
            // A rate counts a yes/no value.
            let yes_no = matches!(m.of, "success" | "broke");
            assert_eq!(m.aggregate == Aggregate::Rate, yes_no, "{at}");
            assert!(
                t.metrics[..i].iter().all(|o| o.name != m.name),
                "{at}: named twice"
            );
        }
        assert!(
            t.metrics.contains(&RETURN),
            "{}: reports its return",
            t.name
        );
    }
}

#[test]
fn the_names_python_reads_are_the_documented_ones() {
    let aggregates = [
        Aggregate::Mean,
        Aggregate::Rate,
        Aggregate::Median,
        Aggregate::P90,
    ];
    let names: Vec<&str> = aggregates.iter().map(|a| a.name()).collect();
    assert_eq!(names, ["mean", "rate", "median", "p90"]);
    assert_eq!(
        (Over::All.name(), Over::Successes.name()),
        ("all", "successes")
    );
}

#[test]
fn every_key_of_a_task_section_has_its_meaning() {
    for t in TASKS {
        let cfg = TaskConfig::builtin(t.name, &toml::Table::new()).unwrap();
        let table = cfg.to_table();
        let section = table[t.name].as_table().unwrap();
        let args = arguments(t.toml, t.name);
        let mut keys: Vec<&str> = args.iter().map(|a| a.key.as_str()).collect();
        keys.sort_unstable();
        let mut want: Vec<&str> = section.keys().map(String::as_str).collect();
        want.sort_unstable();
        assert_eq!(keys, want, "{}", t.name);
        for a in &args {
            assert!(!a.meaning.is_empty(), "{}.{} has no meaning", t.name, a.key);
        }
    }
}

#[test]
fn an_env_argument_defaults_are_its_own_a_level_changes_included() {
    let mut specs = env_specs();
    // No level changes a task key yet: one that does.
    let mut level = env_spec("takeoff-noisy").unwrap();
    level
        .changes
        .insert("takeoff.horizon".into(), toml::Value::Integer(50));
    specs.push(level);
    let mut changed = 0;
    for spec in specs {
        let args = spec.arguments().unwrap();
        assert_eq!(args.len(), arguments(spec.task.toml, spec.task.name).len());
        let plain = TaskConfig::builtin(spec.task.name, &toml::Table::new()).unwrap();
        let plain = plain.to_table()[spec.task.name].clone();
        for (a, default) in &args {
            let key = format!("{}.{}", spec.task.name, a.key);
            match spec.changes.get(&key) {
                Some(v) => {
                    assert_eq!(default, v, "{} {key}", spec.name);
                    changed += 1;
                }
                None => assert_eq!(default, &plain[&a.key], "{} {key}", spec.name),
            }
        }
    }
    assert_eq!(changed, 1);
}

#[test]
fn arguments_read_the_trailing_comments_of_one_section() {
    let text = "task = \"x\"\n[action]\nq_max = 4.0 # not this one\n[x]\n# a comment line\n\
                horizon = 200   # wingbeats\nstart_y = [0.0, 0.2]\nbare = 1\n[other]\nk = 2 # no\n";
    let args = arguments(text, "x");
    let got: Vec<(&str, &str)> = args
        .iter()
        .map(|a| (a.key.as_str(), a.meaning.as_str()))
        .collect();
    assert_eq!(
        got,
        [("horizon", "wingbeats"), ("start_y", ""), ("bare", "")]
    );
}

/// A task whose reward is written from the end-of-beat state alone: keep y near 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Hover {
    horizon: u64,
    height_cost: f64,
    start_y: Range,
    start_ydot: Range,
    start_xdot: Range,
}

impl Task for Hover {
    const NAME: &'static str = "hover";
    const ID: &'static str = "skimmer/Hover-v0";
    const TOML: &'static str = "";
    const DOC: &'static str = "keep y near 0";
    const METRICS: &'static [Metric] = &[RETURN];

    fn horizon(&self) -> u64 {
        self.horizon
    }
    fn start(&self) -> StartRanges {
        StartRanges::of(self.start_y, self.start_ydot, self.start_xdot)
    }
    fn validate_keys(&self) -> Result<(), ConfigError> {
        task::check_non_negative("height_cost", self.height_cost)
    }
    fn outcome(&self, b: &BeatSummary) -> Outcome {
        // |y| / H, bounded before it is squared: finite for every restorable state.
        let u = (b.y / b.scales.h).abs().min(1e6);
        Outcome {
            reward: -self.height_cost * u * u,
            terminated: !b.attached,
            success: false,
        }
    }
}

#[test]
fn a_task_in_its_own_file_reads_its_section_and_the_end_of_the_beat() {
    let section: toml::Value = toml::from_str(
        "horizon = 10\nheight_cost = 2.0\nstart_y = [0.0, 0.1]\nstart_ydot = [0.0, 0.0]\n\
         start_xdot = [0.0, 0.0]",
    )
    .unwrap();
    let hover: Hover = task::parse("hover", section.clone()).unwrap();
    assert_eq!(task::section(&hover), section);
    let model = Model::new(Params::default());
    task::validate(&hover, &model).unwrap();
    let unknown: toml::Value = toml::from_str("horizon = 10\nheight = 1").unwrap();
    assert!(task::parse::<Hover>("hover", unknown).is_err());
    let h = model.h_max;
    let beat = |y: f64| BeatSummary {
        x: 0.0,
        xdot: 0.0,
        y,
        ydot: 0.0,
        attached: true,
        scales: Scales {
            h,
            ydot: model.ydot_scale(),
            c_min: model.params.c_min,
            period: model.period(),
        },
        effort: 0.0,
        dx: 0.0,
        broke: false,
        airborne_time: 0.0,
    };
    assert_eq!(hover.outcome(&beat(-h)).reward, -2.0);
    assert!(hover.outcome(&beat(-1e300)).reward.is_finite());
}
