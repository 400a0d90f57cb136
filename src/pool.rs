//! The one kind of worker pool, shared by the batch env, `simulate_batch` and the Lyapunov scan.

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
