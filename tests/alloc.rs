//! "No heap allocation inside a step": a batch step, on 1 thread and on the pool's 2, allocates
//! nothing once the batch exists, on any thread (counted by a global allocator).
//!
//! The binary has no libtest harness (`harness = false` in Cargo.toml): libtest's main thread
//! allocates as a test starts (4 allocations of 48–608 bytes, seen here), and on a loaded machine
//! it did so while the steps were being counted, which failed the test about once in six runs
//! beside a busy core. Here the only threads are this one and the pool's workers.

use skimmer::batch::{AutoReset, BatchEnv};
use skimmer::TaskConfig;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    a_batch_step_allocates_nothing();
    println!("alloc: a batch step allocates nothing (takeoff, skim; 1 and 2 threads): ok");
}

fn a_batch_step_allocates_nothing() {
    for task in ["takeoff", "skim"] {
        for threads in [1, 2] {
            let cfg = TaskConfig::builtin(task, &toml::Table::new()).unwrap();
            let mut b = BatchEnv::new(cfg, 64, Some(threads), AutoReset::NextStep).unwrap();
            b.reset(Some(0), None).unwrap();
            // Random-looking actions in [-1, 1] (episodes end and autoreset inside the steps).
            let actions: Vec<Vec<f64>> = (0..300)
                .map(|k| {
                    (0..128)
                        .map(|i| (((k * 131 + i * 71) % 200) as f64) / 100.0 - 1.0)
                        .collect()
                })
                .collect();
            b.step(&actions[0]).unwrap();
            let before = ALLOCS.load(Ordering::Relaxed);
            for a in &actions[1..] {
                b.step(a).unwrap();
            }
            let n = ALLOCS.load(Ordering::Relaxed) - before;
            assert_eq!(
                n, 0,
                "{task}, {threads} thread(s): {n} allocations in 299 batch steps"
            );
        }
    }
}
