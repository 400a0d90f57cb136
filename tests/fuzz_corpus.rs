//! The fuzz targets (`fuzz/targets.rs`, the same bodies cargo-fuzz runs) over a fixed,
//! deterministic pseudo-random corpus, on stable and without cargo-fuzz: a few thousand inputs
//! per target, a few seconds in all. Inputs are random bytes of every length and mutations
//! (bit flips, interesting bytes, insertions, deletions, splices, truncations) of seed inputs.
//! Each test also checks that the corpus got past the parsers (configs accepted, steps taken,
//! states restored), so a change that made every input bounce off would fail here.
//!
//! A failing input is printed as a byte list: save it as `fuzz/corpus/<target>/<name>` to
//! replay it under cargo-fuzz (`cargo +nightly fuzz run <target> fuzz/corpus/<target>/<name>`).

#[path = "../fuzz/targets.rs"]
mod targets;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

use skimmer::env::TASKS;
use targets::Reach;

/// splitmix64: a tiny, fixed, portable generator (the corpus must not depend on a crate version).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
}

/// Mutates `input` with 1–8 random edits.
fn mutate(rng: &mut Rng, input: &[u8]) -> Vec<u8> {
    const INTERESTING: [u8; 8] = [0, 1, 0x7f, 0x80, 0xff, b'0', b'"', b'\n'];
    let mut v = input.to_vec();
    for _ in 0..1 + rng.below(8) {
        let at = rng.below(v.len() + 1);
        match rng.below(7) {
            0 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] ^= 1 << rng.below(8);
            }
            1 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] = INTERESTING[rng.below(INTERESTING.len())];
            }
            2 => v.insert(at, rng.next() as u8),
            3 if !v.is_empty() => {
                v.remove(at.min(v.len() - 1));
            }
            4 => {
                // Splice a copy of a chunk somewhere else.
                let from = rng.below(v.len() + 1);
                let len = rng.below(16).min(v.len() - from);
                let chunk = v[from..from + len].to_vec();
                v.splice(at..at, chunk);
            }
            5 => v.truncate(at),
            _ => {
                let i = at.min(v.len());
                let len = rng.below(8);
                let extra = rng.bytes(len);
                v.splice(i..i, extra);
            }
        }
    }
    v
}

/// `n` inputs: a quarter random bytes of length 0..`max_len`, the rest mutations of `seeds`
/// (or of random inputs when there are none).
fn corpus(seed: u64, n: usize, max_len: usize, seeds: &[Vec<u8>]) -> Vec<Vec<u8>> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|i| {
            if seeds.is_empty() || i.is_multiple_of(4) {
                let len = rng.below(max_len + 1);
                rng.bytes(len)
            } else {
                let s = &seeds[rng.below(seeds.len())];
                mutate(&mut rng, s)
            }
        })
        .collect()
}

/// Runs `target` over `inputs`; a panic fails with the input that caused it.
fn run(name: &str, target: fn(&[u8]) -> Reach, inputs: &[Vec<u8>]) -> Reach {
    let t0 = Instant::now();
    let mut total = Reach::default();
    for input in inputs {
        match catch_unwind(AssertUnwindSafe(|| target(input))) {
            Ok(r) => total += r,
            Err(_) => panic!("fuzz target {name} panicked on the input {input:?}"),
        }
    }
    eprintln!(
        "{name}: {} inputs in {:.2} s: {total:?}",
        inputs.len(),
        t0.elapsed().as_secs_f64()
    );
    total
}

/// Asserts that a corpus reached at least `min` of `what` (a count of [`Reach`]).
#[track_caller]
fn at_least(count: u64, min: u64, what: &str) {
    assert!(count >= min, "only {count} {what}");
}

/// Task files that are the built-in ones with a few `key = value` lines given another value
/// (numbers at and past the ranges' ends, other types), dropped, or doubled: mostly valid
/// TOML, so the checks past the parser are what they exercise.
fn config_variants(seed: u64, n: usize) -> Vec<Vec<u8>> {
    const VALUES: [&str; 24] = [
        "0",
        "-1",
        "1",
        "2",
        "4",
        "1e-3",
        "0.5",
        "1e-15",
        "1e300",
        "-1e300",
        "nan",
        "inf",
        "-inf",
        "1e4",
        "1e5",
        "9999999999",
        "true",
        "\"literal\"",
        "\"symmetric\"",
        "\"x\"",
        "[0.0, 0.1]",
        "[0.2, 0.1]",
        "{}",
        "0.072",
    ];
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| {
            let t = &TASKS[rng.below(TASKS.len())];
            let mut lines: Vec<String> = t.toml.lines().map(str::to_string).collect();
            for _ in 0..1 + rng.below(3) {
                let i = rng.below(lines.len());
                let Some((key, _)) = lines[i].split_once(" = ") else {
                    continue;
                };
                let key = key.to_string();
                match rng.below(8) {
                    0 => {
                        lines.remove(i);
                    }
                    1 => {
                        let dup = lines[i].clone();
                        lines.insert(i, dup);
                    }
                    _ => lines[i] = format!("{key} = {}", VALUES[rng.below(VALUES.len())]),
                }
            }
            lines.join("\n").into_bytes()
        })
        .collect()
}

#[test]
fn config_parse_corpus() {
    let mut seeds: Vec<Vec<u8>> = TASKS.iter().map(|t| t.toml.as_bytes().to_vec()).collect();
    for t in TASKS {
        let cfg = skimmer::TaskConfig::builtin(t.name, &toml::Table::new()).unwrap();
        seeds.push(cfg.to_toml_string().into_bytes());
    }
    for s in [
        "task = \"takeoff\"\n[takeoff]\nhorizon = 5\n",
        "task = \"skim\"\n[physics]\nsigma = 0.1\nwetted = true\n[skim]\n",
        "1e300",
        "[1, 2.5, \"x\"]",
        "{ a = 1 }",
        "nan",
        "-inf",
    ] {
        seeds.push(s.as_bytes().to_vec());
    }
    let mut inputs = corpus(0xC0_FF_EE, 3000, 200, &seeds);
    inputs.extend(config_variants(0xF11E, 3000));
    let r = run("config_parse", targets::config_parse, &inputs);
    at_least(r.configs_ok, 100, "configs parsed");
    at_least(r.configs_err, 1000, "configs refused");
}

#[test]
fn step_actions_corpus() {
    // Random bytes are already structured inputs (each byte a choice); a few hand-made seeds
    // keep every key at its default (selector 2) so that long action sequences are reached.
    let mut quiet = vec![0u8];
    quiet.extend(std::iter::repeat_n(2u8, 3 * 15 + 20));
    quiet.extend(Rng(7).bytes(200));
    let seeds = vec![quiet, Rng(8).bytes(300)];
    let inputs = corpus(0x5EED, 10_000, 400, &seeds);
    let r = run("step_actions", targets::step_actions, &inputs);
    at_least(r.configs_ok, 300, "configs accepted");
    at_least(r.configs_err, 300, "configs refused");
    assert!(r.resets_ok >= 300 && r.resets_err >= 20, "{r:?}");
    assert!(r.steps_ok >= 2000 && r.steps_err >= 20, "{r:?}");
    assert!(r.budget >= 10 && r.breaks >= 10, "{r:?}");
}

#[test]
fn state_bytes_corpus() {
    let inputs = corpus(0x57A7E, 10_000, 300, &[]);
    let r = run("state_bytes", targets::state_bytes, &inputs);
    at_least(r.states_restored, 300, "states restored");
    at_least(r.states_refused, 300, "states refused");
    assert!(r.steps_ok >= 300, "{r:?}");
}

#[test]
fn batch_sizes_corpus() {
    let inputs = corpus(0xBA7C4, 1000, 300, &[]);
    let r = run("batch_sizes", targets::batch_sizes, &inputs);
    assert!(r.configs_ok >= 200 && r.configs_err >= 10, "{r:?}");
    assert!(r.steps_ok >= 2000 && r.steps_err >= 50, "{r:?}");
}
