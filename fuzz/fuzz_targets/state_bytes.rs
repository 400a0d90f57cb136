//! Arbitrary and mutated state bytes (`set_state`): decoding and restoring must never panic, a
//! refused state must change nothing, and a restored one must step like any other. The body is
//! shared with `tests/fuzz_corpus.rs`.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../targets.rs"]
mod targets;

fuzz_target!(|data: &[u8]| {
    targets::state_bytes(data);
});
