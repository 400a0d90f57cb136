//! The lock the binding's `Env` and `BatchEnv` objects keep their episode state behind: one
//! call at a time, and it knows which process the call is in.
//!
//! pyo3's borrow flag would serve but for `fork`: a thread inside a step (the GIL released)
//! while another thread forks leaves the flag set in the child, where no thread exists to clear
//! it, so the child's copy answered "busy" for good. The child's copy of that state is a
//! snapshot of a call half-way through (a swap of buffers, a `Vec` being refilled), so it is
//! neither read nor dropped there: [`Exclusive::lock`] refuses it as [`Refusal::Inherited`] and
//! [`Exclusive::lock_or_replace`] puts a freshly built value in its place, leaking the old one
//! (as the pool does with its parent's workers, `src/pool.rs`).

use std::cell::UnsafeCell;
use std::mem::ManuallyDrop;
use std::ops::{Deref, DerefMut};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

/// Why [`Exclusive::lock`] gave no access.
#[derive(Debug, PartialEq, Eq)]
pub enum Refusal {
    /// Another call of this process is inside (a step on another thread).
    Busy,
    /// A call of the parent process was inside when this process forked from it.
    Inherited,
}

/// `T`, one holder at a time, the holder's process recorded.
pub struct Exclusive<T> {
    /// 0 when free, else the id of the process whose thread holds it.
    holder: AtomicU32,
    /// This process found the lock held by its parent: the value is a half-done call's.
    inherited: AtomicBool,
    value: UnsafeCell<ManuallyDrop<T>>,
}

// SAFETY: the value is reached only through a `Held`, and `holder` admits one at a time.
unsafe impl<T: Send> Sync for Exclusive<T> {}

/// Access to an [`Exclusive`]'s value, released when dropped.
pub struct Held<'a, T> {
    cell: &'a Exclusive<T>,
}

impl<T> Exclusive<T> {
    pub fn new(value: T) -> Self {
        Exclusive {
            holder: AtomicU32::new(0),
            inherited: AtomicBool::new(false),
            value: UnsafeCell::new(ManuallyDrop::new(value)),
        }
    }

    /// Takes the lock: free, or held by another process's thread (a parent's, copied by
    /// `fork`: no thread of this process will release it). Marks the value inherited then.
    fn take(&self) -> Result<Held<'_, T>, Refusal> {
        let me = std::process::id();
        match self
            .holder
            .compare_exchange(0, me, Ordering::Acquire, Ordering::Relaxed)
        {
            Ok(_) => {}
            Err(h) if h == me => return Err(Refusal::Busy),
            Err(parent) => {
                // Another thread of this process may be taking it over at the same time.
                self.holder
                    .compare_exchange(parent, me, Ordering::Acquire, Ordering::Relaxed)
                    .map_err(|_| Refusal::Busy)?;
                self.inherited.store(true, Ordering::Relaxed);
            }
        }
        Ok(Held { cell: self })
    }

    /// The value, unless a call is inside ([`Refusal::Busy`]) or it is a half-done call's
    /// inherited through `fork` ([`Refusal::Inherited`]).
    pub fn lock(&self) -> Result<Held<'_, T>, Refusal> {
        let held = self.take()?;
        if self.inherited.load(Ordering::Relaxed) {
            return Err(Refusal::Inherited);
        }
        Ok(held)
    }

    /// The value, an inherited one first replaced by `fresh()` (the inherited one is leaked, not
    /// dropped: it may be torn). On `fresh`'s error the value stays as it was.
    pub fn lock_or_replace<E>(
        &self,
        fresh: impl FnOnce() -> Result<T, E>,
    ) -> Result<Result<Held<'_, T>, E>, Refusal> {
        let mut held = self.take()?;
        if self.inherited.load(Ordering::Relaxed) {
            match fresh() {
                // SAFETY: `held` is the only access; the old value is overwritten, never dropped.
                Ok(v) => unsafe { std::ptr::write(&mut *held as *mut T, v) },
                Err(e) => return Ok(Err(e)),
            }
            self.inherited.store(false, Ordering::Relaxed);
        }
        Ok(Ok(held))
    }
}

impl<T> Drop for Exclusive<T> {
    fn drop(&mut self) {
        let holder = *self.holder.get_mut();
        // A value inherited half-done (found so, or still held by the parent's thread) may be
        // torn: leak it rather than run its destructor.
        if !*self.inherited.get_mut() && holder == 0 {
            // SAFETY: dropped once, here; nothing holds the lock.
            unsafe { ManuallyDrop::drop(self.value.get_mut()) }
        }
    }
}

impl<T> Deref for Held<'_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        // SAFETY: this `Held` is the lock's one holder.
        unsafe { &*self.cell.value.get() }
    }
}

impl<T> DerefMut for Held<'_, T> {
    fn deref_mut(&mut self) -> &mut T {
        // SAFETY: this `Held` is the lock's one holder.
        unsafe { &mut *self.cell.value.get() }
    }
}

impl<T> Drop for Held<'_, T> {
    fn drop(&mut self) {
        self.cell.holder.store(0, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use crate::exclusive::{Exclusive, Refusal};
    use std::sync::atomic::AtomicUsize;
    use std::sync::atomic::Ordering;
    use std::sync::Arc;

    #[test]
    fn a_second_holder_is_busy_until_the_first_lets_go() {
        let cell = Exclusive::new(1);
        let held = cell.lock().unwrap();
        assert_eq!(cell.lock().err(), Some(Refusal::Busy));
        assert_eq!(
            cell.lock_or_replace(|| Ok::<_, ()>(2)).err(),
            Some(Refusal::Busy)
        );
        drop(held);
        *cell.lock().unwrap() += 1;
        assert_eq!(*cell.lock().unwrap(), 2);
    }

    /// What a forked child sees: the lock held in the name of another process.
    fn held_by_a_parent(v: i32) -> Exclusive<i32> {
        let cell = Exclusive::new(v);
        cell.holder.store(std::process::id() + 1, Ordering::Relaxed);
        cell
    }

    #[test]
    fn a_value_held_by_the_parent_is_refused_until_replaced() {
        let cell = held_by_a_parent(7);
        assert_eq!(cell.lock().err(), Some(Refusal::Inherited));
        // It stays refused, a failed rebuild included.
        assert_eq!(cell.lock().err(), Some(Refusal::Inherited));
        assert_eq!(
            cell.lock_or_replace(|| Err("no")).unwrap().err(),
            Some("no")
        );
        assert_eq!(cell.lock().err(), Some(Refusal::Inherited));
        assert_eq!(
            *cell.lock_or_replace(|| Ok::<_, ()>(9)).unwrap().unwrap(),
            9
        );
        assert_eq!(*cell.lock().unwrap(), 9); // now an ordinary value
        assert_eq!(
            *cell.lock_or_replace(|| Ok::<_, ()>(0)).unwrap().unwrap(),
            9
        );
    }

    struct Counted(Arc<AtomicUsize>);
    impl Drop for Counted {
        fn drop(&mut self) {
            self.0.fetch_add(1, Ordering::Relaxed);
        }
    }

    #[test]
    fn an_inherited_value_is_never_dropped_an_own_one_once() {
        let drops = Arc::new(AtomicUsize::new(0));
        drop(Exclusive::new(Counted(drops.clone())));
        assert_eq!(drops.load(Ordering::Relaxed), 1);

        let cell = Exclusive::new(Counted(drops.clone()));
        cell.holder.store(std::process::id() + 1, Ordering::Relaxed);
        drop(cell); // still held by the parent's thread
        let cell = Exclusive::new(Counted(drops.clone()));
        cell.holder.store(std::process::id() + 1, Ordering::Relaxed);
        assert!(cell.lock().is_err()); // found inherited
        drop(cell);
        assert_eq!(drops.load(Ordering::Relaxed), 1);

        let cell = Exclusive::new(Counted(drops.clone()));
        cell.holder.store(std::process::id() + 1, Ordering::Relaxed);
        drop(cell.lock_or_replace(|| Ok::<_, ()>(Counted(drops.clone()))));
        assert_eq!(drops.load(Ordering::Relaxed), 1); // the inherited one leaked
        drop(cell);
        assert_eq!(drops.load(Ordering::Relaxed), 2); // its replacement dropped
    }
}
