//! The one kind of worker pool, shared by the batch env, `simulate_batch` and the Lyapunov scan.
//!
//! A rayon pool's threads do not survive `fork()`: a forked child (Linux's default start method
//! of `multiprocessing`) that hands work to its parent's pool waits forever. [`Pool`] remembers
//! the process that built it and builds a fresh one, the first time it is used, in any other.

use std::sync::atomic::{AtomicBool, Ordering};

/// The cores this process may use.
pub fn available_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A worker pool of `threads` threads (`None`: all available cores).
pub fn build_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, String> {
    let threads = threads.unwrap_or_else(available_threads);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("skimmer-{i}"))
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))
}

/// The most worker threads one pool may start.
pub const MAX_THREADS: usize = 1024;

/// A pool that is rebuilt in a process other than the one that built it (after `fork`).
pub struct Pool {
    pool: rayon::ThreadPool,
    pid: u32,
    threads: usize,
}

impl Pool {
    /// `threads` workers (`None`: all available cores).
    pub fn new(threads: Option<usize>) -> Result<Self, String> {
        if let Some(t) = threads {
            if t == 0 || t > MAX_THREADS {
                return Err(format!("threads = {t} must lie in [1, {MAX_THREADS}]"));
            }
        }
        let pool = build_pool(threads)?;
        Ok(Pool {
            threads: pool.current_num_threads(),
            pool,
            pid: std::process::id(),
        })
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The pool, rebuilt first if this is a forked child of the process that built it.
    pub fn get(&mut self) -> Result<&rayon::ThreadPool, String> {
        let pid = std::process::id();
        if pid != self.pid {
            let fresh = build_pool(Some(self.threads))?;
            // The parent's pool has no threads here; dropping it would talk to them, so leak it.
            std::mem::forget(std::mem::replace(&mut self.pool, fresh));
            self.pid = pid;
        }
        Ok(&self.pool)
    }
}

/// A flag a long computation polls once per wingbeat, so a caller (e.g. on Ctrl-C) can stop it.
#[derive(Debug, Default)]
pub struct Cancel(AtomicBool);

impl Cancel {
    pub fn new() -> Self {
        Cancel(AtomicBool::new(false))
    }
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
