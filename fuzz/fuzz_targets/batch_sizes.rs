//! Batches of 0–8 envs on 1–3 threads in every autoreset mode, with malformed resets and steps:
//! never a panic, a refused call changes no env, and the records do not depend on the thread
//! count. The body is shared with `tests/fuzz_corpus.rs`.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../targets.rs"]
mod targets;

fuzz_target!(|data: &[u8]| {
    targets::batch_sizes(data);
});
