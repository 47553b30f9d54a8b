//! Long work off the interpreter's thread, interruptible: the core's loops run on a worker thread while the
//! calling thread waits with the GIL released and wakes every [`POLL`] to run Python's signal handlers
//! (`check_signals`: a Ctrl-C raises `KeyboardInterrupt` there) and the caller's `on_tick` (a progress
//! callback, chunks to hand to Python). When either raises, the worker is told to stop through its
//! [`Cancel`] flag, which the core's loops poll before every step, and is joined before the exception
//! propagates: no thread outlives the call, and nothing the user holds is left half-written.
//!
//! The worker never touches Python. A panic in it (a bug) becomes a `RuntimeError`, never a panic in the
//! interpreter.
//!
//! Measured on the project's 2-vCPU shared VM: `KeyboardInterrupt` arrives 12–22 ms (median) and at most 54 ms
//! after the signal (docs/RELIABILITY.md §5).

use nnftsmc_core::cancel::Cancel;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, Thread};
use std::time::Duration;

/// How long the waiting thread sleeps between checks for signals: the bound on the interrupt latency (plus
/// one step of the core's loop), and 50 wake-ups a second of negligible cost.
pub(crate) const POLL: Duration = Duration::from_millis(20);

/// Lets the worker wake the waiting thread before its next [`POLL`] (a chunk of samples is ready).
pub(crate) struct Waker {
    waiting: Thread,
    /// Set when `work` returned: the thread may take a little longer to end, the waiting need not.
    returned: AtomicBool,
}

impl Waker {
    pub(crate) fn wake(&self) {
        self.waiting.unpark();
    }
}

/// Runs `work` on a worker thread and waits for it as the module docs say: `on_tick` runs with the GIL at
/// every wake-up and once more after `work` returned (so it sees everything the worker produced). Returns
/// `work`'s value, or the first exception of `check_signals` or `on_tick` after `cancel` stopped `work`
/// (which must poll `cancel` to stop early). `on_tick` is dropped before the worker is joined: a channel it
/// owns closes, so a worker blocked on sending to it wakes up.
pub(crate) fn run<T, W, K>(py: Python<'_>, cancel: &Cancel, work: W, mut on_tick: K) -> PyResult<T>
where
    T: Send,
    W: FnOnce(&Waker) -> T + Send,
    K: FnMut(Python<'_>) -> PyResult<()>,
{
    let waker = Waker {
        waiting: thread::current(),
        returned: AtomicBool::new(false),
    };
    let waker = &waker;
    thread::scope(|scope| {
        let worker = thread::Builder::new()
            .name("nnftsmc-run".into())
            .spawn_scoped(scope, move || {
                let value = work(waker);
                waker.returned.store(true, Ordering::Release);
                waker.wake();
                value
            })
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
        let mut failure = None;
        // `is_finished` too: a worker that panicked never sets `returned`
        while !waker.returned.load(Ordering::Acquire) && !worker.is_finished() {
            py.detach(|| thread::park_timeout(POLL));
            if let Err(e) = py.check_signals().and_then(|()| on_tick(py)) {
                failure = Some(e);
                break;
            }
        }
        if let Some(e) = failure {
            cancel.cancel();
            drop(on_tick);
            // the worker stops within one step; its result (or panic) is of no interest now
            let _ = py.detach(|| worker.join());
            return Err(e);
        }
        let value = py.detach(|| worker.join()).map_err(|panic| {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            PyRuntimeError::new_err(format!(
                "nnftsmc: internal error in the worker thread (please report it): {message}"
            ))
        })?;
        on_tick(py)?;
        Ok(value)
    })
}
