//! Arbitrary bytes as a task file (and as an override value): parsing must never panic, and a
//! config that parses must write itself out and read back the same. The body is shared with the
//! stable corpus pass of `cargo test` (`tests/fuzz_corpus.rs`): see `fuzz/targets.rs`.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../targets.rs"]
mod targets;

fuzz_target!(|data: &[u8]| {
    targets::config_parse(data);
});
