//! Running planners off the UI thread: one named worker thread per planner, a
//! bounded progress channel, throttled snapshots, pause/step and cancellation.
//!
//! The front end only starts a [`Run`], drains its events without blocking, and
//! flips its flags. Nothing here knows about egui.

use crate::map::Problem;
use crate::planner::astar::SearchState;
use crate::planner::tom::TomIteration;
use crate::planner::{CancelOnly, Flow, Observer, PlanError, PlanResult, PlannerSpec, plan};
use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::time::{Duration, Instant};

/// What a worker reports.
#[derive(Debug)]
pub enum Event {
    /// A* open/closed marks (see [`crate::planner::astar::OPEN`]).
    AStar {
        /// Which job.
        job: usize,
        /// One mark per cell.
        marks: Vec<u8>,
    },
    /// A TOM iteration.
    Tom {
        /// Which job.
        job: usize,
        /// Leg index.
        segment: usize,
        /// Iteration within the leg.
        iteration: usize,
        /// Density, row-major.
        density: Vec<f64>,
        /// Objective.
        objective: f64,
        /// Volume fraction.
        volume: f64,
    },
    /// A job ended.
    Finished {
        /// Which job.
        job: usize,
        /// The last run's result and every run's time, or why it failed.
        outcome: Result<Box<(PlanResult, Vec<f64>)>, String>,
    },
}

/// How a run is shown.
#[derive(Debug, Clone, Copy)]
pub struct Animation {
    /// Send snapshots at all (the editor's "Quick" off).
    pub animate: bool,
    /// At most this many snapshots per second and job.
    pub snapshots_per_second: f64,
}

/// Flags shared by the UI and the workers.
#[derive(Default)]
pub struct Control {
    cancel: AtomicBool,
    pause: AtomicBool,
    steps: AtomicU32,
}

impl Control {
    /// Asks every job to stop.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
    /// Whether a cancel was asked for.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
    /// Pauses or resumes.
    pub fn set_paused(&self, paused: bool) {
        self.pause.store(paused, Ordering::Relaxed);
    }
    /// Whether paused.
    pub fn is_paused(&self) -> bool {
        self.pause.load(Ordering::Relaxed)
    }
    /// While paused: let each job do one more expansion / iteration.
    pub fn step(&self) {
        self.steps.fetch_add(1, Ordering::Relaxed);
    }
}

/// A live run of several jobs.
pub struct Run {
    /// Progress events, in order per job.
    pub events: Receiver<Event>,
    /// Cancel, pause, step.
    pub control: Arc<Control>,
    /// How many jobs were started.
    pub jobs: usize,
}

struct ChannelObserver {
    job: usize,
    tx: SyncSender<Event>,
    control: Arc<Control>,
    animation: Animation,
    /// Least time between snapshots, from `animation` (checked every expansion).
    interval: Duration,
    last: Option<Instant>,
    steps_seen: u32,
    wake: Arc<dyn Fn() + Send + Sync>,
}

impl ChannelObserver {
    /// Blocks while paused (unless a step is granted); `false` if cancelled.
    fn gate(&mut self) -> bool {
        loop {
            if self.control.is_cancelled() {
                return false;
            }
            if !self.control.is_paused() {
                return true;
            }
            let granted = self.control.steps.load(Ordering::Relaxed);
            if granted > self.steps_seen {
                self.steps_seen = granted;
                self.last = None; // always show a step
                return true;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    fn due(&mut self) -> bool {
        match self.last {
            Some(t) if t.elapsed() < self.interval => false,
            _ => {
                self.last = Some(Instant::now());
                true
            }
        }
    }

    fn send(&self, e: Event) {
        // Never block a worker for a snapshot: a full channel drops it.
        match self.tx.try_send(e) {
            Ok(()) => (self.wake)(),
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {}
        }
    }
}

impl Observer for ChannelObserver {
    fn astar_every(&self) -> Option<u64> {
        Some(if self.animation.animate { 1 } else { 1024 })
    }

    fn astar_snapshot(&mut self, state: &SearchState) -> Flow {
        if !self.gate() {
            return Flow::Stop;
        }
        if self.animation.animate && self.due() {
            self.send(Event::AStar {
                job: self.job,
                marks: state.marks(),
            });
        }
        Flow::Continue
    }

    fn astar_finished(&mut self, state: &SearchState) {
        if self.animation.animate {
            // The end state must arrive: block briefly rather than drop it.
            let _ = self.tx.send(Event::AStar {
                job: self.job,
                marks: state.marks(),
            });
            (self.wake)();
        }
    }

    fn tom_iteration(&mut self, it: &TomIteration<'_>) -> Flow {
        if !self.gate() {
            return Flow::Stop;
        }
        // TOM iterations are few: send each (the plots need them), animated or not.
        self.send(Event::Tom {
            job: self.job,
            segment: it.segment,
            iteration: it.iteration,
            density: if self.animation.animate {
                it.density.to_vec()
            } else {
                Vec::new()
            },
            objective: it.objective,
            volume: it.volume,
        });
        Flow::Continue
    }

    fn cancelled(&self) -> bool {
        self.control.is_cancelled()
    }
}

/// Starts one worker thread per planner on a snapshot of the problem. Each runs
/// `repeat` times (the first animated); `wake` is called when an event is sent.
pub fn start(
    problem: Problem,
    specs: Vec<PlannerSpec>,
    repeat: usize,
    animation: Animation,
    wake: Arc<dyn Fn() + Send + Sync>,
) -> Run {
    let (tx, rx) = sync_channel(256);
    let control = Arc::new(Control::default());
    let problem = Arc::new(problem);
    let jobs = specs.len();
    for (job, spec) in specs.into_iter().enumerate() {
        let job_tx = tx.clone();
        let control = control.clone();
        let problem = problem.clone();
        let wake = wake.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("tomstar-job-{job}"))
            .spawn(move || {
                let tx = job_tx;
                let mut observer = ChannelObserver {
                    job,
                    tx: tx.clone(),
                    control: control.clone(),
                    animation,
                    interval: Duration::from_secs_f64(
                        1.0 / animation.snapshots_per_second.max(0.1),
                    ),
                    last: None,
                    steps_seen: 0,
                    wake: wake.clone(),
                };
                let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
                    run_job(&problem, &spec, repeat, &mut observer, &control)
                }))
                .unwrap_or_else(|p| {
                    let msg = p
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| p.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "unknown panic".into());
                    Err(format!("the planner crashed: {msg}"))
                });
                // The result must arrive: a blocking send (the UI drains every frame).
                let _ = tx.send(Event::Finished { job, outcome });
                wake();
            });
        if let Err(e) = spawned {
            let _ = tx.send(Event::Finished {
                job,
                outcome: Err(format!("could not start a worker thread: {e}")),
            });
        }
    }
    Run {
        events: rx,
        control,
        jobs,
    }
}

fn run_job(
    problem: &Problem,
    spec: &PlannerSpec,
    repeat: usize,
    observer: &mut ChannelObserver,
    control: &Arc<Control>,
) -> Result<Box<(PlanResult, Vec<f64>)>, String> {
    let msg = |e: PlanError| e.to_string();
    let first = plan(problem, spec, observer).map_err(msg)?;
    let mut times = vec![first.time_ms];
    let check = || control.is_cancelled();
    let mut quiet = CancelOnly(&check);
    for _ in 1..repeat.max(1) {
        let r = plan(problem, spec, &mut quiet).map_err(msg)?;
        times.push(r.time_ms);
    }
    Ok(Box::new((first, times)))
}
