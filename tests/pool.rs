//! The worker pool (src/pool.rs): every item once at any thread count, disjoint chunks, panics
//! carried to the caller, parked workers woken.

use skimmer::pool::{Pool, SPIN};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

#[test]
fn every_item_once_at_any_thread_count() {
    for threads in [1, 2, 3, 8] {
        let mut pool = Pool::new(Some(threads)).unwrap();
        for n in [0, 1, 2, 7, 1000] {
            let hits: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
            for _ in 0..3 {
                pool.for_each(n, &|i| {
                    hits[i].fetch_add(1, Ordering::Relaxed);
                })
                .unwrap();
            }
            assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 3));
        }
        let sq = pool
            .map(&(0..100u64).collect::<Vec<_>>(), &|x| x * x)
            .unwrap();
        assert_eq!(sq, (0..100u64).map(|x| x * x).collect::<Vec<_>>());
    }
}

#[test]
fn chunks_are_disjoint_and_cover() {
    let mut pool = Pool::new(Some(2)).unwrap();
    let mut a = vec![0usize; 103];
    let mut b = vec![0usize; 103];
    pool.for_chunks(&mut a, &mut b, 10, &|c, ca, cb| {
        for (j, (x, y)) in ca.iter_mut().zip(cb.iter_mut()).enumerate() {
            *x += c * 10 + j;
            *y += 1;
        }
    })
    .unwrap();
    assert_eq!(a, (0..103).collect::<Vec<_>>());
    assert!(b.iter().all(|&y| y == 1));
}

#[test]
fn a_panicking_item_reaches_the_caller_and_the_pool_stays_usable() {
    let mut pool = Pool::new(Some(2)).unwrap();
    let done = AtomicUsize::new(0);
    let r = catch_unwind(AssertUnwindSafe(|| {
        pool.for_each(64, &|i| {
            if i == 5 {
                panic!("item 5");
            }
            done.fetch_add(1, Ordering::Relaxed);
        })
    }));
    let msg = r.unwrap_err();
    assert_eq!(msg.downcast_ref::<&str>(), Some(&"item 5"));
    assert_eq!(done.load(Ordering::Relaxed), 63); // the others all ran
    let again = AtomicUsize::new(0);
    pool.for_each(64, &|_| {
        again.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(again.load(Ordering::Relaxed), 64);
}

#[test]
fn parked_workers_wake_for_the_next_job() {
    // Deterministic, not a timing margin: every item blocks until two distinct threads have each
    // taken one. A thread blocked on its item cannot claim another, so the job can only go on
    // once the parked worker has woken and claimed an item. A worker that never wakes fails the
    // test after a generous deadline (a failure, not a hang); a slow wake-up only takes longer.
    let mut pool = Pool::new(Some(2)).unwrap();
    for _ in 0..3 {
        std::thread::sleep(SPIN * 5); // long enough for the worker to park
        let seen = Mutex::new(std::collections::HashSet::new());
        let both = Condvar::new();
        let woken = AtomicBool::new(true);
        pool.for_each(200, &|_| {
            let mut s = seen.lock().unwrap();
            s.insert(std::thread::current().id());
            both.notify_all();
            let (s, t) = both
                .wait_timeout_while(s, Duration::from_secs(60), |s| {
                    s.len() < 2 && woken.load(Ordering::Relaxed)
                })
                .unwrap();
            if t.timed_out() {
                woken.store(false, Ordering::Relaxed);
            }
            drop(s);
        })
        .unwrap();
        assert!(
            woken.load(Ordering::Relaxed),
            "the parked worker never took an item"
        );
        assert_eq!(seen.lock().unwrap().len(), 2, "both threads took items");
    }
}

/// Issue 23.10: every job woke every worker and waited for each to check in, so `threads=1024`
/// with 4 envs cost 323 ms a step. A job now has one helper slot per item but the caller's, and
/// only workers that take one take part (and are waited for).
#[test]
fn a_job_engages_at_most_one_worker_per_item_but_the_callers() {
    let mut pool = Pool::new(Some(64)).unwrap();
    for n in [2usize, 3, 5, 16] {
        for round in 0..10 {
            let threads = Mutex::new(std::collections::HashSet::new());
            pool.for_each(n, &|_| {
                threads.lock().unwrap().insert(std::thread::current().id());
                // Slow items in some rounds give every woken worker time to take a slot, were
                // there more slots than items (only an extra helper could fail this test).
                if round % 2 == 1 {
                    std::thread::sleep(Duration::from_millis(2));
                }
            })
            .unwrap();
            let helped = pool.helpers_of_last_job();
            assert!(helped < n, "{helped} helpers for {n} items");
            // Every thread that ran an item is the caller or a worker that took a slot.
            assert!(threads.lock().unwrap().len() <= helped + 1);
        }
    }
    // A job that blocks until a worker has joined shows the slot was taken (no timing margin:
    // the caller's item waits for the worker's).
    let joined = (Mutex::new(0usize), Condvar::new());
    pool.for_each(2, &|_| {
        let mut k = joined.0.lock().unwrap();
        *k += 1;
        joined.1.notify_all();
        let _k = joined.1.wait_while(k, |k| *k < 2).unwrap();
    })
    .unwrap();
    assert_eq!(pool.helpers_of_last_job(), 1);
}
