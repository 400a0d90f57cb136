//! Arbitrary values of every physical parameter, solver key and action limit, start states and
//! action sequences (mostly in [-1, 1], some out of range, some NaN / inf): stepping must never
//! panic, and every wingbeat must keep the unclipped state finite and physical
//! (`targets::check_step`). The body is shared with `tests/fuzz_corpus.rs`.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../targets.rs"]
mod targets;

fuzz_target!(|data: &[u8]| {
    targets::step_actions(data);
});
