//! The one kind of worker pool, shared by the batch env, `simulate_batch` and the Lyapunov scan.
//!
//! A job is a set of items `0..n` that the workers *and the calling thread* claim one at a time
//! from a shared counter, so the result of item i never depends on which thread ran it.
//!
//! Why not rayon: a batch step at N = 256 takes ~0.8 ms on 2 threads, and there a parked rayon
//! worker started its first chunk 25–45 µs late, and the caller, blocked on a latch, resumed
//! 30–40 µs after the last chunk (futex wake-ups): ~10 % of the step (docs/performance.md).
//! Here a worker that has finished a job spins for up to [`SPIN`] before it parks, so a caller
//! that posts the next job within that time finds it awake, and the caller spins on the last
//! items instead of sleeping. A worker that spins in vain costs at most [`SPIN`] of a core per job.
//!
//! A job has a helper slot per item but the caller's (at most one per worker), and a worker
//! takes part only after taking one: a job of 4 items on 1024 threads wakes 3 workers, not 1023,
//! and waits for none of the others. Once the caller has claimed the last item it withdraws the
//! slots nobody took, so it never waits for a worker that the OS did not schedule in time (on a
//! machine where another process keeps a core busy).
//!
//! Threads do not survive `fork()`: a forked child (Linux's default start method of
//! `multiprocessing`) that hands work to its parent's workers would wait forever. [`Pool`]
//! remembers the process that built it and builds fresh workers, the first time it is used, in
//! any other.

use std::any::Any;
use std::cell::UnsafeCell;
use std::marker::PhantomData;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, LockResult, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle worker, or a caller waiting on the last items, spins before it parks (or
/// yields): longer than the Python side of a batch step, far shorter than a policy's forward pass.
pub const SPIN: Duration = Duration::from_micros(200);

/// The most worker threads one pool may start.
pub const MAX_THREADS: usize = 1024;

/// The cores this process may use.
pub fn available_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Spins until `cond` holds (true) or [`SPIN`] has passed (false).
fn spin_until(cond: impl Fn() -> bool) -> bool {
    let t0 = Instant::now();
    let mut k: u32 = 0;
    while !cond() {
        k = k.wrapping_add(1);
        if k.is_multiple_of(64) && t0.elapsed() >= SPIN {
            return false;
        }
        std::hint::spin_loop();
    }
    true
}

/// What `Pool::for_chunks` calls: the chunk's index and its pieces of the two slices.
pub type ChunkFn<'a, A, B> = dyn Fn(usize, &mut [A], &mut [B]) + Sync + 'a;

/// A posted job's items, as the workers see it: its lifetime is erased, which is sound because
/// the caller does not return before every worker has finished the job (`busy == 0`).
type Task = *const (dyn Fn(usize) + Sync + 'static);

/// The job word's low half: the helper slots of the posted job no worker has taken yet.
const SLOTS: u64 = 0xFFFF_FFFF;

/// The job number in a job word (its high half).
fn job_of(word: u64) -> u64 {
    word >> 32
}

/// What the caller and the workers share.
struct Shared {
    /// The job word: the posted job's number (high half, bumped by the caller to post a job and
    /// once more to shut down) and its helper slots left (low half). A worker helps with a job
    /// only after taking one of its slots, so a job wakes and waits for as many workers as it
    /// has items for (the caller takes part too), not for every worker of the pool; and the
    /// caller withdraws the slots no worker has taken once it has claimed the last item, so it
    /// never waits for a worker that was not scheduled in time (a busy neighbour).
    epoch: AtomicU64,
    /// The posted job's item count, and the next item to claim.
    len: AtomicUsize,
    next: AtomicUsize,
    /// Helper slots of the posted job not yet given back: taken ones whose worker has not
    /// finished, and untaken ones the caller has not withdrawn.
    busy: AtomicUsize,
    /// Parked workers: the caller signals `wake` only when there is one.
    sleeping: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
    shutdown: AtomicBool,
    /// Workers that have started running (see `Workers::start`).
    started: AtomicUsize,
    /// Written by the caller only while no worker is busy; read by a worker only after it took
    /// a slot of the job (the job word's release/acquire orders the write before the read).
    task: UnsafeCell<Option<Task>>,
    /// The first panic of an item of the posted job, re-raised on the caller's thread.
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

// SAFETY: `task` is the only field that is not Sync; the epoch protocol above keeps its writes
// (caller, no worker busy) and reads (busy workers) apart, and the job it points to is Sync.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// A lock's guard, poisoned or not (a panicking item is re-raised on the caller; the data stays valid).
fn relock<T>(r: LockResult<MutexGuard<'_, T>>) -> MutexGuard<'_, T> {
    r.unwrap_or_else(|p| p.into_inner())
}

impl Shared {
    fn new() -> Self {
        Shared {
            epoch: AtomicU64::new(0),
            len: AtomicUsize::new(0),
            next: AtomicUsize::new(0),
            busy: AtomicUsize::new(0),
            sleeping: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
            shutdown: AtomicBool::new(false),
            started: AtomicUsize::new(0),
            task: UnsafeCell::new(None),
            panic: Mutex::new(None),
        }
    }

    /// Claims and runs items of the posted job until none is left; a panicking item is recorded
    /// (the first one) and the others still run, so the caller always gets to its wait.
    fn drain(&self, task: &(dyn Fn(usize) + Sync)) {
        let n = self.len.load(Ordering::Acquire);
        loop {
            let i = self.next.fetch_add(1, Ordering::AcqRel);
            if i >= n {
                return;
            }
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| task(i))) {
                let mut first = relock(self.panic.lock());
                if first.is_none() {
                    *first = Some(p);
                }
            }
        }
    }

    /// Waits until the job number differs from `seen`: spinning for up to [`SPIN`], then parked.
    fn wait_past(&self, seen: u64) -> u64 {
        if spin_until(|| job_of(self.epoch.load(Ordering::Acquire)) != seen) {
            return job_of(self.epoch.load(Ordering::Acquire));
        }
        let mut g = relock(self.lock.lock());
        // SeqCst with the caller's epoch store and `sleeping` load: either the caller sees this
        // worker asleep and signals (under the lock, so after the wait has begun), or this
        // worker sees the new epoch here and never waits.
        self.sleeping.fetch_add(1, Ordering::SeqCst);
        loop {
            let e = job_of(self.epoch.load(Ordering::SeqCst));
            // Shutdown too: after 2³² jobs the job number could read as `seen` again.
            if e != seen || self.shutdown.load(Ordering::SeqCst) {
                self.sleeping.fetch_sub(1, Ordering::SeqCst);
                return e;
            }
            g = relock(self.wake.wait(g));
        }
    }

    /// Takes a helper slot of job `job`, if that job is still the posted one and has one left.
    fn take_slot(&self, job: u64) -> bool {
        let mut w = self.epoch.load(Ordering::Acquire);
        loop {
            if job_of(w) != job || w & SLOTS == 0 {
                return false;
            }
            match self
                .epoch
                .compare_exchange_weak(w, w - 1, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => return true,
                Err(now) => w = now,
            }
        }
    }

    fn worker(&self) {
        self.started.fetch_add(1, Ordering::Release);
        let mut seen = 0;
        loop {
            seen = self.wait_past(seen);
            if self.shutdown.load(Ordering::Acquire) {
                return;
            }
            if !self.take_slot(seen) {
                // Enough helpers (or the caller finished alone): this worker is not needed.
                continue;
            }
            // SAFETY: the caller wrote the task before posting the job, and keeps it alive and
            // unchanged until this worker has given its slot back (`busy`).
            if let Some(task) = unsafe { *self.task.get() } {
                self.drain(unsafe { &*task });
            }
            self.busy.fetch_sub(1, Ordering::Release);
        }
    }

    /// Wakes up to `k` parked workers (the ones spinning see the job by themselves).
    fn signal(&self, k: usize) {
        if self.sleeping.load(Ordering::SeqCst) > 0 {
            let _g = relock(self.lock.lock());
            for _ in 0..k.min(self.sleeping.load(Ordering::SeqCst)) {
                self.wake.notify_one();
            }
        }
    }
}

/// Workers that are this pool's, in the process that started them.
struct Workers {
    shared: Arc<Shared>,
    handles: Vec<JoinHandle<()>>,
}

impl Workers {
    fn start(threads: usize) -> Result<Self, String> {
        let shared = Arc::new(Shared::new());
        let mut w = Workers {
            shared,
            handles: Vec::new(),
        };
        // The calling thread is the pool's first thread: start the others.
        for i in 1..threads {
            let sh = Arc::clone(&w.shared);
            match std::thread::Builder::new()
                .name(format!("skimmer-{i}"))
                .spawn(move || sh.worker())
            {
                Ok(h) => w.handles.push(h),
                Err(e) => {
                    w.stop(); // the ones already started would otherwise wait forever
                    return Err(format!("cannot start {threads} threads: {e}"));
                }
            }
        }
        // Wait until every worker runs: a job no longer waits for workers that have not joined
        // it, so a thread still starting (its start-up allocates) would otherwise do so during
        // some later step, which must allocate nothing (tests/alloc.rs).
        while w.shared.started.load(Ordering::Acquire) < w.handles.len() {
            std::thread::yield_now();
        }
        Ok(w)
    }

    fn stop(&mut self) {
        self.shared.shutdown.store(true, Ordering::Release);
        self.shared.epoch.fetch_add(1 << 32, Ordering::SeqCst);
        drop(relock(self.shared.lock.lock())); // a worker between its epoch check and its wait
        self.shared.wake.notify_all();
        for h in self.handles.drain(..) {
            let _ = h.join();
        }
    }
}

/// A pool of `threads` threads, the calling one included (`None`: all available cores), that is
/// rebuilt in a process other than the one that built it (after `fork`).
pub struct Pool {
    workers: Workers,
    pid: u32,
    /// The workers that took part in the last job (for the tests of the job protocol).
    helped: usize,
}

impl Pool {
    /// `threads` threads, the caller's included (`None`: all available cores).
    pub fn new(threads: Option<usize>) -> Result<Self, String> {
        if let Some(t) = threads {
            if t == 0 || t > MAX_THREADS {
                return Err(format!("threads = {t} must lie in [1, {MAX_THREADS}]"));
            }
        }
        let threads = threads.unwrap_or_else(available_threads).min(MAX_THREADS);
        Ok(Pool {
            workers: Workers::start(threads)?,
            pid: std::process::id(),
            helped: 0,
        })
    }

    /// The threads, the caller's included: the started workers and the caller.
    pub fn threads(&self) -> usize {
        self.workers.handles.len() + 1
    }

    /// How many workers took part in the last job run on other threads: at most one fewer than
    /// its items (the caller takes part too), and none that came too late to find an item.
    pub fn helpers_of_last_job(&self) -> usize {
        self.helped
    }

    /// The workers, started afresh first if this is a forked child of the process that built them.
    fn shared(&mut self) -> Result<&Shared, String> {
        let pid = std::process::id();
        if pid != self.pid {
            let fresh = Workers::start(self.threads())?;
            // The parent's workers do not exist here: joining them would wait forever, so leak them.
            std::mem::forget(std::mem::replace(&mut self.workers, fresh));
            self.pid = pid;
        }
        Ok(&self.workers.shared)
    }

    /// Calls `f(i)` once for every `i` in `0..n`, on the pool's threads (the caller's included),
    /// and returns when all have returned. A panic in `f` is re-raised here, after every item ran.
    pub fn for_each(&mut self, n: usize, f: &(dyn Fn(usize) + Sync)) -> Result<(), String> {
        if self.workers.handles.is_empty() || n <= 1 {
            // Handing work to another thread costs a wake-up; alone, the caller is as fast.
            (0..n).for_each(f);
            self.helped = 0;
            return Ok(());
        }
        // Helpers beyond one per item but the caller's would find nothing to do.
        let slots = self.workers.handles.len().min(n - 1);
        let sh = self.shared()?;
        // SAFETY (lifetime erased): this function does not return, or unwind, before `busy` is
        // back to 0, i.e. before every worker is done with `f`.
        let task: Task =
            unsafe { std::mem::transmute::<*const (dyn Fn(usize) + Sync + '_), Task>(f) };
        // SAFETY: no worker is busy (the previous job ended with busy == 0), so none reads it.
        unsafe { *sh.task.get() = Some(task) };
        sh.len.store(n, Ordering::Relaxed);
        sh.next.store(0, Ordering::Relaxed);
        sh.busy.store(slots, Ordering::Relaxed);
        // Only the caller changes the job number (the workers take slots), and the previous
        // job's slots were withdrawn, so the low half is 0 here.
        let job = job_of(sh.epoch.load(Ordering::Relaxed)).wrapping_add(1) & SLOTS;
        sh.epoch.store(job << 32 | slots as u64, Ordering::SeqCst);
        sh.signal(slots);
        sh.drain(f);
        // Every item is claimed: a worker that has not taken its slot yet would find nothing,
        // so withdraw the slots left and wait only for the workers that took one.
        let untaken = (sh.epoch.fetch_and(!SLOTS, Ordering::AcqRel) & SLOTS) as usize;
        if untaken > 0 {
            sh.busy.fetch_sub(untaken, Ordering::AcqRel);
        }
        let helped = slots - untaken;
        let done = || sh.busy.load(Ordering::Acquire) == 0;
        if !spin_until(done) {
            // A worker was descheduled mid-item: let it have the core.
            while !done() {
                std::thread::yield_now();
            }
        }
        // SAFETY: no worker is busy.
        unsafe { *sh.task.get() = None };
        let panic = relock(sh.panic.lock()).take();
        self.helped = helped;
        if let Some(p) = panic {
            resume_unwind(p);
        }
        Ok(())
    }

    /// `f` of every chunk of `chunk` items of `a` and `b` together (the last may be shorter),
    /// with the chunk's index; each chunk is handed to exactly one thread.
    pub fn for_chunks<A: Send, B: Send>(
        &mut self,
        a: &mut [A],
        b: &mut [B],
        chunk: usize,
        f: &ChunkFn<'_, A, B>,
    ) -> Result<(), String> {
        assert_eq!(a.len(), b.len(), "for_chunks: slices of different lengths");
        let chunk = chunk.max(1);
        let (sa, sb) = (SharedSlice::new(a), SharedSlice::new(b));
        let count = sa.len.div_ceil(chunk);
        self.for_each(count, &|c| {
            let lo = c * chunk;
            let hi = (lo + chunk).min(sa.len);
            // SAFETY: for_each calls each c once, and chunks of distinct c are disjoint.
            let (ca, cb) = unsafe { (sa.range(lo, hi), sb.range(lo, hi)) };
            f(c, ca, cb)
        })
    }

    /// `f` of every item, in parallel; result i belongs to `items[i]` whatever the thread count.
    pub fn map<I: Sync, R: Send>(
        &mut self,
        items: &[I],
        f: &(dyn Fn(&I) -> R + Sync),
    ) -> Result<Vec<R>, String> {
        let mut out: Vec<Option<R>> = Vec::new();
        out.try_reserve_exact(items.len())
            .map_err(|_| format!("cannot allocate {} results", items.len()))?;
        out.resize_with(items.len(), || None);
        let slots = SharedSlice::new(&mut out);
        self.for_each(items.len(), &|i| {
            // SAFETY: for_each calls each i once.
            unsafe { slots.range(i, i + 1)[0] = Some(f(&items[i])) };
        })?;
        // Every slot is filled: for_each returned (a panicking item re-raised before this).
        Ok(out.into_iter().flatten().collect())
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        if std::process::id() == self.pid {
            self.workers.stop();
        } else {
            // A forked child never started these workers (see `shared`).
            std::mem::forget(std::mem::take(&mut self.workers.handles));
        }
    }
}

/// A slice handed out to the threads of one job in disjoint ranges.
struct SharedSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// SAFETY: the ranges handed out are disjoint (the caller of `range` promises it), and T: Send
// lets each range move to the thread that works on it.
unsafe impl<T: Send> Sync for SharedSlice<'_, T> {}

impl<'a, T> SharedSlice<'a, T> {
    fn new(s: &'a mut [T]) -> Self {
        SharedSlice {
            ptr: s.as_mut_ptr(),
            len: s.len(),
            _borrow: PhantomData,
        }
    }

    /// Items `lo..hi`.
    ///
    /// # Safety
    /// No two live ranges of one `SharedSlice` may overlap.
    #[allow(clippy::mut_from_ref)] // the point of the type: disjoint &mut ranges from a shared handle
    unsafe fn range(&self, lo: usize, hi: usize) -> &mut [T] {
        assert!(lo <= hi && hi <= self.len);
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(lo), hi - lo) }
    }
}

/// What a long computation asks now and then (between wingbeats, between the envs of a batch,
/// and every [`crate::integrate::POLL_STEPS`] integrator steps inside one wingbeat): whether
/// to stop, because the caller was interrupted (Ctrl-C). Shared by the threads of a batch.
pub trait Stop: Sync {
    fn stop(&self) -> bool;
}

/// Never stops (the plain, uninterruptible calls).
pub struct Never;

impl Stop for Never {
    #[inline]
    fn stop(&self) -> bool {
        false
    }
}

impl Stop for Cancel {
    fn stop(&self) -> bool {
        self.is_cancelled()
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
