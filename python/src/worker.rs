//! Running a planner with the GIL released (other Python threads, and other
//! planners, go on meanwhile) and Ctrl+C stopping it.
//!
//! The planner runs on the calling thread, detached from the interpreter.
//! Python runs signal handlers only on the main thread, and only while it
//! holds the GIL: so on the main thread the planner's cancel poll (the
//! library's `CancelOnly` observer: every 4096 A* expansions, every TOM
//! iteration and between TOM's phases) takes the GIL back at most every
//! [`POLL`] to run `check_signals`. When that raises (KeyboardInterrupt, or
//! whatever a handler raised), the poll answers "stop", the planner returns
//! at once, and the exception goes up. On other threads nothing is taken
//! back (Python would not run a handler there).
//!
//! An earlier version ran the planner on a worker thread while the caller
//! woke every 50 ms to check signals: it stopped no sooner (a planner stops
//! only where it polls either way), and the hop between threads cost 5 to
//! 15 % of a 240x240 A* search on a busy machine.

use pyo3::prelude::*;
use std::panic::AssertUnwindSafe;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How often a running planner checks for signals, at most.
const POLL: Duration = Duration::from_millis(50);

/// Whether the calling thread is the interpreter's main thread (the one
/// signal handlers run on).
fn on_main_thread(py: Python<'_>) -> PyResult<bool> {
    let threading = py.import("threading")?;
    let main = threading.call_method0("main_thread")?;
    let current = threading.call_method0("current_thread")?;
    Ok(main.is(&current))
}

/// Runs `work` with the GIL released; `work` is handed the cancel poll
/// (for [`tomstar::planner::CancelOnly`]). Returns its value, or the
/// exception a signal handler raised meanwhile (the work was told to stop
/// and has returned by then).
pub fn run<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&dyn Fn() -> bool) -> T + Send,
{
    let main = on_main_thread(py)?;
    let raised: Mutex<Option<PyErr>> = Mutex::new(None);
    let t0 = Instant::now();
    // Nanoseconds after t0 of the last check.
    let last = AtomicU64::new(0);
    let out = py.detach(|| {
        let stop = || {
            if raised.lock().map(|r| r.is_some()).unwrap_or(true) {
                return true;
            }
            if !main {
                return false;
            }
            let now = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
            if now.saturating_sub(last.load(Ordering::Relaxed)) < POLL.as_nanos() as u64 {
                return false;
            }
            last.store(now, Ordering::Relaxed);
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => false,
                Err(e) => {
                    if let Ok(mut r) = raised.lock() {
                        *r = Some(e);
                    }
                    true
                }
            }
        };
        // A panic in the library must not take the interpreter down: it
        // comes back as an error.
        std::panic::catch_unwind(AssertUnwindSafe(|| work(&stop)))
    });
    if let Some(e) = raised.lock().ok().and_then(|mut r| r.take()) {
        return Err(e);
    }
    out.map_err(|_| crate::error("internal error: the planner panicked".into()))
}
