//! Running a planner off the interpreter's thread: the GIL is released while
//! it runs (other Python threads, and other planners, go on), and Ctrl+C
//! stops it.
//!
//! Python runs signal handlers only on the main thread and only when the
//! thread holds the GIL, so the calling thread cannot sit inside the planner:
//! the planner runs on a worker thread and the caller waits for it, waking
//! every [`POLL`] to take the GIL back and run `check_signals`. When that
//! raises (KeyboardInterrupt, or any exception a handler raised), the cancel
//! flag the planner's observer polls is set, the caller waits for the planner
//! to stop, and the exception goes up.
//!
//! The workers are kept (an idle list), so a thread is not spawned per call
//! and each worker's thread-local search memory is reused between calls, as
//! the CLI's repeats reuse it.

use pyo3::prelude::*;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How often a waiting caller checks for signals.
const POLL: Duration = Duration::from_millis(50);

/// The stack of a worker: the main thread's usual 8 MiB, which the CLI's
/// planners run on.
const STACK: usize = 8 << 20;

type Job = Box<dyn FnOnce() + Send + 'static>;

/// Idle workers, each the sending end of its job queue.
static IDLE: Mutex<Vec<Sender<Job>>> = Mutex::new(Vec::new());

/// An idle worker, or a new one.
fn take_worker() -> PyResult<Sender<Job>> {
    if let Some(w) = IDLE.lock().ok().and_then(|mut idle| idle.pop()) {
        return Ok(w);
    }
    let (tx, rx): (Sender<Job>, Receiver<Job>) = mpsc::channel();
    std::thread::Builder::new()
        .name("tomstar-planner".into())
        .stack_size(STACK)
        .spawn(move || {
            while let Ok(job) = rx.recv() {
                job();
            }
        })
        .map_err(|e| crate::error(format!("cannot start a planner thread: {e}")))?;
    Ok(tx)
}

/// Gives a worker back for the next call.
fn give_back(w: Sender<Job>) {
    if let Ok(mut idle) = IDLE.lock() {
        idle.push(w);
    }
}

/// Runs `work` on a worker with the GIL released; `work` is handed the
/// cancel flag's reader (for [`tomstar::planner::CancelOnly`]). Returns its
/// value, or the exception a signal handler raised meanwhile (the work was
/// cancelled and has stopped by then).
pub fn run<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce(&dyn Fn() -> bool) -> T + Send + 'static,
{
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    let (done_tx, done_rx) = mpsc::sync_channel(1);
    let job: Job = Box::new(move || {
        let stop = move || flag.load(Ordering::Relaxed);
        // A panic in the library must not take the worker (or the
        // interpreter) down: it comes back as an error.
        let out = std::panic::catch_unwind(AssertUnwindSafe(|| work(&stop)));
        let _ = done_tx.send(out);
    });
    let worker = take_worker()?;
    if worker.send(job).is_err() {
        return Err(crate::error("the planner thread has stopped".into()));
    }
    let finished = |out: std::thread::Result<T>| {
        out.map_err(|_| crate::error("internal error: the planner panicked".into()))
    };
    // The receiver is moved into each wait and back (it is not Sync, so
    // the closure cannot borrow it).
    let mut rx = done_rx;
    loop {
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(POLL);
            (rx, got)
        });
        rx = back;
        match got {
            Ok(out) => {
                give_back(worker);
                return finished(out);
            }
            Err(RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    // The planner polls the flag between steps: wait until
                    // it has let go of everything it was given.
                    let stopped = py.detach(move || rx.recv());
                    if stopped.is_ok() {
                        give_back(worker);
                    }
                    return Err(e);
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(crate::error("the planner thread has stopped".into()));
            }
        }
    }
}
