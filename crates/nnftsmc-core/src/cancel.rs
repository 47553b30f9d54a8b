//! Stopping a long run from another thread: a flag the loops poll.
//!
//! A run that takes minutes — one long flight, a Monte Carlo batch of thousands — must stop when its caller
//! asks (a Ctrl-C in Python, a timeout, a user closing a window) without making the loops fallible or
//! allocating: [`sim::run_cancellable`](crate::sim::run_cancellable) and the batch runner's
//! [`run_watched`](crate::batch::run_watched) read a [`Cancel`] once per step (a relaxed atomic load, about
//! a nanosecond against a microsecond step) and stop within one step of it being set. The flag is
//! `core::sync::atomic`, so it works in `no_std` and shares between threads by reference.
//!
//! Ordering: the flag publishes nothing but itself (the results a stopped run wrote are read after the
//! thread that wrote them is joined), so relaxed loads and stores are enough.

use core::sync::atomic::{AtomicBool, Ordering};

/// A cancellation request shared by reference between the thread that runs and the thread that may stop it.
#[derive(Debug, Default)]
pub struct Cancel {
    requested: AtomicBool,
}

impl Cancel {
    /// A flag not (yet) set.
    pub const fn new() -> Self {
        Self {
            requested: AtomicBool::new(false),
        }
    }

    /// Asks every loop that polls this flag to stop (idempotent; there is no un-cancelling).
    pub fn cancel(&self) {
        self.requested.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.requested.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flag_stays_set() {
        let c = Cancel::new();
        assert!(!c.is_cancelled());
        c.cancel();
        c.cancel();
        assert!(c.is_cancelled());
    }
}
