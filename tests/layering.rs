//! The core is one-way: every file of `src/` may use only files listed before it in [`ORDER`]
//! (so there are no import cycles either), and every file of `src/` is listed.
//!
//! The order is the layering `error → model → integrate → pool → spread → exclusive → sim → analysis →
//! env → batch → lib (re-exports) → python`, and within a layer the order its files build on each other. A
//! reference is any `crate::…` or `super::…` path in the file (imports and inline paths), resolved
//! to the deepest file it names; core files therefore name the defining file, not a re-export.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const ORDER: &[&str] = &[
    "error.rs",
    // model: parameters → force terms → state → contact rules → right-hand side
    "model/params.rs",
    "model/forces.rs",
    "model/state.rs",
    "model/contact.rs",
    "model/rhs.rs",
    "model/mod.rs",
    // integrate
    "integrate/dopri5.rs",
    "integrate/events.rs",
    "integrate/mod.rs",
    // the one thread pool, then what runs on it
    "pool.rs",
    "spread.rs",
    "exclusive.rs",
    "sim.rs",
    "analysis.rs",
    // env: the Task trait → the tasks → their registry → config → env pieces → the env → levels
    "env/task.rs",
    // (task files: every file of src/env/tasks/ but its mod.rs ranks here without being listed)
    "env/tasks/mod.rs",
    "env/variation.rs",
    "env/config.rs",
    "env/obs.rs",
    "env/reach.rs",
    "env/info.rs",
    "env/snapshot.rs",
    "env/environment.rs",
    "env/mod.rs",
    "batch.rs",
    "lib.rs",
    // the binding: errors → conversions → env → batch → science → module
    "python/errors.rs",
    "python/interrupt.rs",
    "python/convert.rs",
    "python/env.rs",
    "python/batch.rs",
    "python/science.rs",
    "python/mod.rs",
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            let rel = p
                .strip_prefix(src())
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            out.push(rel);
        }
    }
}

/// The module path of a file: `env/mod.rs` → [env], `env/task.rs` → [env, task], `lib.rs` → [].
fn module_of(file: &str) -> Vec<String> {
    let mut segs: Vec<String> = file
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if segs.last().is_some_and(|s| s == "mod" || s == "lib") {
        segs.pop();
    }
    segs
}

/// The deepest file of `src/` that the module path `segs` names.
fn file_of(segs: &[String]) -> String {
    let mut best = "lib.rs".to_string();
    let mut dir = String::new();
    for s in segs {
        let as_file = format!("{dir}{s}.rs");
        let as_dir = format!("{dir}{s}/mod.rs");
        if src().join(&as_file).exists() {
            best = as_file;
            break; // a leaf file has no submodules here
        } else if src().join(&as_dir).exists() {
            best = as_dir;
            dir = format!("{dir}{s}/");
        } else {
            break;
        }
    }
    best
}

/// Every `crate::…` / `super::…` path in `text` (comments stripped), as module paths.
fn references(file: &str, text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(pos) = rest.find(['c', 's']) {
            let tail = &rest[pos..];
            let boundary = pos == 0
                || !rest[..pos]
                    .chars()
                    .last()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_');
            let (mut path, after) = if boundary && tail.starts_with("crate::") {
                (Vec::new(), &tail["crate::".len()..])
            } else if boundary && tail.starts_with("super::") {
                let mut m = module_of(file);
                let mut t = tail;
                while let Some(r) = t.strip_prefix("super::") {
                    m.pop();
                    t = r;
                }
                (m, t)
            } else {
                rest = &tail[1..];
                continue;
            };
            let mut t = after;
            loop {
                let end = t
                    .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .unwrap_or(t.len());
                if end == 0 {
                    break;
                }
                path.push(t[..end].to_string());
                match t[end..].strip_prefix("::") {
                    Some(r) => t = r,
                    None => break,
                }
            }
            out.push(path);
            rest = t;
        }
    }
    out
}

#[test]
fn every_file_uses_only_earlier_layers() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let listed: BTreeSet<&str> = ORDER.iter().copied().collect();
    // A task file takes its place right after env/task.rs by itself, so adding a task needs no
    // line here.
    let is_task = |f: &str| f.starts_with("env/tasks/") && f != "env/tasks/mod.rs";
    for f in &files {
        assert!(
            listed.contains(f.as_str()) || is_task(f),
            "src/{f} is not in tests/layering.rs ORDER: give it its place in the layering"
        );
    }
    let task_rank = ORDER.iter().position(|o| *o == "env/task.rs").unwrap();
    let rank = |f: &str| match ORDER.iter().position(|o| *o == f) {
        Some(r) => r as f64,
        None => task_rank as f64 + 0.5,
    };
    let mut violations = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(src().join(f)).unwrap();
        for path in references(f, &text) {
            let dep = file_of(&path);
            if dep != *f && rank(&dep) > rank(f) {
                violations.push(format!(
                    "src/{f} uses src/{dep} (crate::{})",
                    path.join("::")
                ));
            }
        }
    }
    assert!(
        violations.is_empty(),
        "files using later layers:\n{}",
        violations.join("\n")
    );
}

#[test]
fn the_checker_sees_a_violation() {
    // A model file naming the env, and a core file using a crate-root re-export, are caught.
    let refs = references(
        "model/forces.rs",
        "use crate::env::task::Task;\nlet x = super::rhs::rhs;",
    );
    let deps: Vec<String> = refs.iter().map(|p| file_of(p)).collect();
    assert_eq!(deps, ["env/task.rs", "model/rhs.rs"]);
    assert_eq!(
        file_of(&references("sim.rs", "use crate::{Model};")[0]),
        "lib.rs"
    );
}
