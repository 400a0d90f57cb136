//! Releasing the GIL safely: Ctrl-C reaches long calls, and interpreter exit never unwinds
//! through Rust frames.
//!
//! **Exit.** Below Python 3.14, a thread that re-takes the GIL while the interpreter finalizes is
//! ended with `pthread_exit`, a forced unwind (CPython gh-87135). Run through the
//! `catch_unwind` and `thread::scope` frames of a call, it aborts the process ("FATAL: exception
//! not rethrown"): a daemon thread inside `simulate` or `env.step` at exit killed the whole
//! process. So every GIL round trip of this binding goes through [`detach`] and [`reattach`],
//! which count the threads on their way back to the GIL; an `atexit` hook ([`_at_exit`]) sets
//! [`EXITING`] and waits until none is on its way. From then on a thread that would re-take the
//! GIL parks instead (the process is ending, so it never needs to run again).
//!
//! **Ctrl-C.** Python runs signal handlers only on its main thread, with the GIL. A long step
//! polls a [`SignalStop`] (between the envs of a batch, and every few thousand integrator steps
//! inside a wingbeat); on the calling thread, at most every [`SIGNAL_POLL`], it re-takes the GIL
//! and runs them. A pending KeyboardInterrupt stops the step, which leaves the env or batch as it
//! was, and is raised when the call returns.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::sync::{Mutex, OnceLock};
use std::thread::ThreadId;
use std::time::{Duration, Instant};

use pyo3::prelude::*;

use super::errors::{internal, panic_message, sim_err};
use crate::error::SimError;
use crate::pool::{Cancel, Stop};

/// Set by the `atexit` hook: the interpreter is finalizing.
static EXITING: AtomicBool = AtomicBool::new(false);
/// The thread that ran the hook: it goes on finalizing (later atexit callbacks, `__del__`) and
/// may still call skimmer, so it never parks.
static FINALIZING: OnceLock<ThreadId> = OnceLock::new();
/// Threads between the end of their GIL-free work and holding the GIL again.
static RETURNING: AtomicUsize = AtomicUsize::new(0);

/// How often the calling thread of a long step runs Python's signal handlers.
pub(crate) const SIGNAL_POLL: Duration = Duration::from_millis(50);
/// How long the exit hook waits for threads on their way back to the GIL: each is a few
/// instructions from it, so this is only a bound.
const EXIT_WAIT: Duration = Duration::from_secs(2);

fn park_forever() -> ! {
    loop {
        std::thread::park();
    }
}

/// Counts this thread as on its way back to the GIL, unless the interpreter is exiting: then it
/// parks for good. The count and the flag are read in opposite orders here and in the hook
/// (SeqCst), so either the hook waits for this thread or this thread sees the flag.
fn returning() {
    RETURNING.fetch_add(1, SeqCst);
    if exiting_elsewhere() {
        RETURNING.fetch_sub(1, SeqCst);
        park_forever();
    }
}

/// The interpreter is exiting and this is not the thread finalizing it.
fn exiting_elsewhere() -> bool {
    EXITING.load(SeqCst) && FINALIZING.get() != Some(&std::thread::current().id())
}

fn returned() {
    RETURNING.fetch_sub(1, SeqCst);
}

/// `py.detach(f)`: runs `f` with the GIL released, then re-takes it, or parks for good if the
/// interpreter began to exit meanwhile. A panic in `f` resumes after the GIL is back.
pub(crate) fn detach<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> T {
    if exiting_elsewhere() {
        py.detach(|| park_forever());
    }
    let r = py.detach(|| {
        let r = catch_unwind(AssertUnwindSafe(f));
        returning();
        r
    });
    returned();
    r.unwrap_or_else(|payload| resume_unwind(payload))
}

/// `Python::attach(f)` from a thread that released the GIL through [`detach`], with the same
/// care at exit.
fn reattach<T>(f: impl for<'py> FnOnce(Python<'py>) -> T) -> T {
    returning();
    let r = Python::attach(f);
    returned();
    r
}

/// The `atexit` hook: no thread re-takes the GIL from a skimmer frame after this returns.
#[pyfunction]
pub(crate) fn _at_exit(py: Python<'_>) {
    let _ = FINALIZING.set(std::thread::current().id());
    EXITING.store(true, SeqCst);
    let t0 = Instant::now();
    while RETURNING.load(SeqCst) > 0 && t0.elapsed() < EXIT_WAIT {
        py.detach(|| std::thread::sleep(Duration::from_micros(200)));
    }
}

/// A [`Stop`] for a call made from Python: it stops once a signal handler raised (Ctrl-C's
/// KeyboardInterrupt), which the calling thread learns by running the handlers now and then.
pub(crate) struct SignalStop {
    cancel: Cancel,
    caller: ThreadId,
    t0: Instant,
    /// Nanoseconds since `t0` at which the caller next runs the signal handlers.
    next_poll: AtomicU64,
    raised: Mutex<Option<PyErr>>,
}

impl SignalStop {
    pub(crate) fn new() -> Self {
        SignalStop {
            cancel: Cancel::new(),
            caller: std::thread::current().id(),
            t0: Instant::now(),
            next_poll: AtomicU64::new(SIGNAL_POLL.as_nanos() as u64),
            raised: Mutex::new(None),
        }
    }

    /// The call's error: the handler's exception if one raised, else `e` mapped as usual.
    pub(crate) fn error(&self, e: SimError) -> PyErr {
        let raised = self.raised.lock().unwrap_or_else(|p| p.into_inner()).take();
        // A handler's exception wins: the step stopped for it, even where another env's error
        // came first in the batch's order.
        match raised {
            Some(err) => err,
            None => sim_err(e),
        }
    }
}

impl Stop for SignalStop {
    fn stop(&self) -> bool {
        if self.cancel.is_cancelled() {
            return true;
        }
        if std::thread::current().id() != self.caller {
            return false;
        }
        let now = self.t0.elapsed().as_nanos() as u64;
        if now < self.next_poll.load(SeqCst) {
            return false;
        }
        self.next_poll
            .store(now + SIGNAL_POLL.as_nanos() as u64, SeqCst);
        if let Err(e) = reattach(|py| py.check_signals()) {
            *self.raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            self.cancel.cancel();
            return true;
        }
        false
    }
}

/// Runs `work` on a helper thread with the GIL released while this (the calling) thread
/// checks for signals every [`SIGNAL_POLL`]: on Ctrl-C it cancels the work (which stops at its
/// next wingbeat) and raises the signal's exception (KeyboardInterrupt) at once. For the long
/// science calls; a panic in `work` becomes a `RuntimeError`.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&Cancel) -> Result<T, SimError> + Send,
) -> PyResult<T> {
    let cancel = Cancel::new();
    let done = AtomicBool::new(false);
    let caller = std::thread::current();
    std::thread::scope(|s| {
        let handle = s.spawn(|| {
            let r = catch_unwind(AssertUnwindSafe(|| work(&cancel)));
            done.store(true, SeqCst);
            caller.unpark();
            r
        });
        loop {
            let finished = detach(py, || {
                if !done.load(SeqCst) {
                    std::thread::park_timeout(SIGNAL_POLL);
                }
                done.load(SeqCst)
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                cancel.cancel();
                let _ = detach(py, || handle.join());
                return Err(e);
            }
        }
        match handle.join() {
            Ok(Ok(Ok(v))) => Ok(v),
            Ok(Ok(Err(e))) => Err(sim_err(e)),
            Ok(Err(payload)) | Err(payload) => Err(internal(panic_message(payload.as_ref()))),
        }
    })
}
