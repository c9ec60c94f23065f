//! Running planners off the UI thread, honestly timed and recorded for a replay.
//!
//! One worker thread runs a [`Run`]'s jobs one after another, so that no
//! planner's time is inflated by another planner (or by the window) competing
//! for the same cores. Each job's first run is *recorded*: A*'s expansion and
//! generation order per leg, TOM's density after every iteration. The front end
//! replays the record at its own pace; the planners never wait for it. Reported
//! times are the planners' own compute time: the time spent in the recorder's
//! callbacks (copies, channel sends) is measured and taken out, and a warm-up
//! search is done before the first A* job, so a fresh thread's first-use set-up
//! (allocating and touching the search memory) is not charged to one measured
//! run.
//!
//! The front end starts a [`Run`], drains [`Event`]s without blocking and may
//! [`Control::cancel`]. Nothing here knows about egui.

use crate::compare::Optima;
use crate::map::Problem;
use crate::planner::record::SearchRecord;
use crate::planner::tom::TomIteration;
use crate::planner::{
    CancelOnly, Flow, Observer, PlanError, PlanResult, PlannerKind, PlannerSpec, plan,
};
use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Memory a job's record may take, in bytes (A*'s orders, TOM's density frames).
/// Beyond it, A* records the first expansions only and TOM keeps the curves of
/// every iteration but pictures of the first ones (and the final field).
pub const RECORD_BUDGET: usize = 256 << 20;

/// What one leg (start -> stop, ..., stop -> goal) of a search planner (A*,
/// JPS, Theta*) did, in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SearchLeg {
    /// Expanded cells (row-major indices), in expansion order: A*'s closed
    /// cells, JPS's expanded jump points.
    pub expanded: Vec<u32>,
    /// Generated cells, in the order they were first generated.
    pub generated: Vec<u32>,
    /// After each expansion in `expanded`, how many of `generated` existed.
    pub generated_after: Vec<u32>,
    /// Cells JPS's jumps passed over, in the order first scanned (empty for A*).
    pub scanned: Vec<u32>,
    /// After each expansion in `expanded`, how many of `scanned` existed.
    pub scanned_after: Vec<u32>,
    /// The search expanded more than the memory budget let it record.
    pub truncated: bool,
}

impl SearchLeg {
    fn of(r: SearchRecord<'_>) -> SearchLeg {
        SearchLeg {
            expanded: r.expanded.to_vec(),
            generated: r.generated.to_vec(),
            generated_after: r.generated_after.to_vec(),
            scanned: r.scanned.to_vec(),
            scanned_after: r.scanned_after.to_vec(),
            truncated: r.truncated,
        }
    }
}

/// One TOM iteration as recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct TomFrame {
    /// Which leg, from 0.
    pub leg: usize,
    /// Iteration within the leg, from 1.
    pub iteration: usize,
    /// The density after the iteration, row-major, quantised to 0..=255; empty
    /// once the record's memory budget is spent.
    pub density: Vec<u8>,
    /// Compliance (the objective).
    pub objective: f64,
    /// Volume fraction.
    pub volume: f64,
}

/// A finished job: the recorded run's result and every run's compute time.
#[derive(Debug, Clone)]
pub struct JobResult {
    /// The result of the recorded (first) run.
    pub result: PlanResult,
    /// Each run's own compute time in milliseconds (recording excluded).
    pub times_ms: Vec<f64>,
}

/// Why a job has no result.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum JobError {
    /// The run was cancelled before or during this job.
    #[error("cancelled")]
    Cancelled,
    /// The planner reported a failure (numerics).
    #[error("{0}")]
    Failed(String),
    /// The planner panicked; the message is the panic's.
    #[error("the planner crashed: {0}")]
    Crashed(String),
    /// No worker thread could be started.
    #[error("could not start a worker thread: {0}")]
    NoThread(String),
}

/// What the worker reports, in order.
#[derive(Debug)]
pub enum Event {
    /// A job has started computing.
    Started {
        /// Which job.
        job: usize,
    },
    /// An A* or JPS leg has ended; its record.
    SearchLeg {
        /// Which job.
        job: usize,
        /// What the leg's search did.
        leg: SearchLeg,
    },
    /// A TOM iteration has ended.
    TomFrame {
        /// Which job.
        job: usize,
        /// The iteration's record.
        frame: TomFrame,
    },
    /// A job has ended.
    Finished {
        /// Which job.
        job: usize,
        /// Its result, or why there is none.
        outcome: Result<Box<JobResult>, JobError>,
    },
    /// The optimal costs (lengths on uniform ground) of the run's problem
    /// under each job's rules (Dijkstra), computed after every job, from the same snapshot the jobs
    /// planned on; the run's last event.
    Optimum {
        /// One length per rule set (empty when the run was cancelled first).
        optima: Optima,
    },
}

/// What a run does besides planning.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Runs per planner (the first is recorded); at least 1.
    pub repeat: usize,
    /// Record the first run for a replay.
    pub record: bool,
    /// Compute the optimum under each job's rules after the jobs.
    pub optimum: bool,
}

/// The flag shared by the front end and the worker.
#[derive(Default)]
pub struct Control {
    cancel: AtomicBool,
}

impl Control {
    /// Asks the run to stop: the running job ends at its next check (every 4096
    /// A* expansions, every TOM phase), the others do not start.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
    /// Whether a cancel was asked for.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// A live run. Dropping it cancels it, as dropping a [`TomRun`] does (a new
/// run or a new map supersedes it): the worker stops at its next check and
/// its events go nowhere.
pub struct Run {
    /// Progress events.
    pub events: Receiver<Event>,
    /// Cancellation.
    pub control: Arc<Control>,
    /// How many jobs were started.
    pub jobs: usize,
}

impl Drop for Run {
    fn drop(&mut self) {
        self.control.cancel();
    }
}

/// The observer of a recorded run: copies what the planner did into events and
/// measures the time it takes doing so, to be taken out of the planner's time.
struct Recorder<'a> {
    job: usize,
    tx: &'a SyncSender<Event>,
    control: &'a Control,
    wake: &'a (dyn Fn() + Send + Sync),
    frame_bytes: usize,
    overhead: Duration,
}

impl Recorder<'_> {
    /// Sends a search leg's record (A*, JPS, Theta*), its copying booked as overhead.
    fn send_leg(&mut self, record: SearchRecord<'_>) {
        let t = Instant::now();
        let leg = SearchLeg::of(record);
        let job = self.job;
        self.send(Event::SearchLeg { job, leg });
        self.overhead += t.elapsed();
    }

    fn send(&mut self, e: Event) {
        // Blocking: a record must arrive whole. The UI drains every frame, and
        // time spent waiting here is overhead, not planning.
        let _ = self.tx.send(e);
        (self.wake)();
    }
}

impl Observer for Recorder<'_> {
    fn cancelled(&self) -> bool {
        self.control.is_cancelled()
    }

    fn record_limit(&self) -> usize {
        RECORD_BUDGET / 16
    }

    fn search_finished(&mut self, record: SearchRecord<'_>) {
        self.send_leg(record);
    }

    fn tom_iteration(&mut self, it: &TomIteration<'_>) -> Flow {
        if self.control.is_cancelled() {
            return Flow::Stop;
        }
        let t = Instant::now();
        let picture = self.frame_bytes + it.density.len() <= RECORD_BUDGET;
        let density = if picture {
            self.frame_bytes += it.density.len();
            it.density.iter().map(|&x| quantise(x)).collect()
        } else {
            Vec::new()
        };
        let frame = TomFrame {
            leg: it.segment,
            iteration: it.iteration,
            density,
            objective: it.objective,
            volume: it.volume,
        };
        let job = self.job;
        self.send(Event::TomFrame { job, frame });
        self.overhead += t.elapsed();
        Flow::Continue
    }
}

/// A density in 0..=1 as 0..=255 (what a picture of it needs).
pub fn quantise(x: f64) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Starts the worker on a snapshot of the problem; `wake` is called after each
/// event is sent (the editor asks for a repaint there).
pub fn start(
    problem: Problem,
    specs: Vec<PlannerSpec>,
    options: RunOptions,
    wake: Arc<dyn Fn() + Send + Sync>,
) -> Run {
    let (tx, rx) = sync_channel(256);
    let control = Arc::new(Control::default());
    let jobs = specs.len();
    let worker_control = control.clone();
    let worker_tx = tx.clone();
    let worker_wake = wake.clone();
    let spawned = std::thread::Builder::new()
        .name("tomstar-worker".into())
        .spawn(move || {
            work(
                &problem,
                &specs,
                options,
                &worker_tx,
                &worker_control,
                &*worker_wake,
            )
        });
    if let Err(e) = spawned {
        for job in 0..jobs {
            let _ = tx.send(Event::Finished {
                job,
                outcome: Err(JobError::NoThread(e.to_string())),
            });
        }
        wake();
    }
    Run {
        events: rx,
        control,
        jobs,
    }
}

fn work(
    problem: &Problem,
    specs: &[PlannerSpec],
    options: RunOptions,
    tx: &SyncSender<Event>,
    control: &Control,
    wake: &(dyn Fn() + Send + Sync),
) {
    let check = || control.is_cancelled();
    // Search planners keep per-thread memory (A*, JPS and Theta* each their own).
    let mut warmed: Vec<PlannerKind> = Vec::new();
    for (job, spec) in specs.iter().enumerate() {
        if control.is_cancelled() {
            let _ = tx.send(Event::Finished {
                job,
                outcome: Err(JobError::Cancelled),
            });
            continue;
        }
        let kind = spec.kind();
        if kind != PlannerKind::Tom && !warmed.contains(&kind) {
            // Untimed: allocates this thread's search memory.
            let _ = plan(problem, spec, &mut CancelOnly(&check));
            warmed.push(kind);
        }
        let _ = tx.send(Event::Started { job });
        wake();
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
            run_job(problem, spec, job, options, tx, control, wake)
        }))
        .unwrap_or_else(|p| Err(JobError::Crashed(panic_message(&*p))));
        let _ = tx.send(Event::Finished { job, outcome });
        wake();
    }
    if options.optimum {
        let optima = if control.is_cancelled() {
            Optima::default()
        } else {
            Optima::of(problem, specs)
        };
        let _ = tx.send(Event::Optimum { optima });
        wake();
    }
}

fn run_job(
    problem: &Problem,
    spec: &PlannerSpec,
    job: usize,
    options: RunOptions,
    tx: &SyncSender<Event>,
    control: &Control,
    wake: &(dyn Fn() + Send + Sync),
) -> Result<Box<JobResult>, JobError> {
    let err = |e: PlanError| match e {
        PlanError::Cancelled => JobError::Cancelled,
        other => JobError::Failed(other.to_string()),
    };
    let check = || control.is_cancelled();
    let first = if options.record {
        let mut recorder = Recorder {
            job,
            tx,
            control,
            wake,
            frame_bytes: 0,
            overhead: Duration::ZERO,
        };
        let mut r = plan(problem, spec, &mut recorder).map_err(err)?;
        r.time_ms = (r.time_ms - recorder.overhead.as_secs_f64() * 1e3).max(0.0);
        if matches!(spec, PlannerSpec::Jps) {
            // Tracing JPS's scanned cells is work inside its jumps, not in a
            // callback, so it cannot be taken out: time an untraced run instead.
            r.time_ms = plan(problem, spec, &mut CancelOnly(&check))
                .map_err(err)?
                .time_ms;
        }
        r
    } else {
        plan(problem, spec, &mut CancelOnly(&check)).map_err(err)?
    };
    let mut times_ms = vec![first.time_ms];
    for _ in 1..options.repeat.max(1) {
        let r = plan(problem, spec, &mut CancelOnly(&check)).map_err(err)?;
        times_ms.push(r.time_ms);
    }
    Ok(Box::new(JobResult {
        result: first,
        times_ms,
    }))
}

/// How a TOM re-plan started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TomStart {
    /// From the last plan's density fields ([`crate::planner::tom::plan_warm`]).
    Warm,
    /// From scratch, as `plan` does.
    Cold,
}

/// A TOM re-plan for the editor's Live and Drive modes: a snapshot of the
/// map as the live planner knows it and of the points still to visit, the
/// fields of the last plan to start from, and whether to time a cold start
/// on the same map afterwards, for comparison.
#[derive(Debug, Clone)]
pub struct TomJob {
    /// The problem as known now (Drive: the robot's cell as the start, the
    /// cells it has seen, the stops still ahead).
    pub problem: Problem,
    /// TOM's settings.
    pub params: crate::planner::tom::TomParams,
    /// The last plan's fields (empty: the first plan, cold).
    pub fields: crate::planner::tom::LegFields,
    /// After the warm re-plan, plan the same map cold too (timed the same way).
    pub compare_cold: bool,
}

/// One finished TOM plan of a [`TomJob`].
#[derive(Debug, Clone)]
pub struct TomPlanned {
    /// Warm (the re-plan) or cold (the first plan, or the comparison).
    pub start: TomStart,
    /// The result, checked as every plan's (a path connects start, stops and goal).
    pub result: PlanResult,
    /// The fields each leg ended with: what the next re-plan starts from.
    pub fields: crate::planner::tom::LegFields,
}

/// A running [`TomJob`]. Dropping it cancels the job (a newer change
/// supersedes it): the worker stops at its next check (every TOM iteration
/// and phase) and sends nothing more.
pub struct TomRun {
    /// One event per plan (the re-plan first, then the cold comparison);
    /// the channel closes when the job has ended.
    pub events: Receiver<Result<TomPlanned, JobError>>,
    /// Cancellation.
    pub control: Arc<Control>,
}

impl Drop for TomRun {
    fn drop(&mut self) {
        self.control.cancel();
    }
}

/// Starts a TOM re-plan on its own worker thread; `wake` is called after
/// each event (the editor asks for a repaint there).
pub fn start_tom(job: TomJob, wake: Arc<dyn Fn() + Send + Sync>) -> TomRun {
    let (tx, rx) = sync_channel(2);
    let control = Arc::new(Control::default());
    let worker_control = control.clone();
    let worker_wake = wake.clone();
    let failed = tx.clone();
    let spawned = std::thread::Builder::new()
        .name("tomstar-tom-replan".into())
        .spawn(move || {
            let send = |e| {
                let _ = tx.send(e);
                worker_wake();
            };
            let warm = !job.fields.fields.is_empty();
            let mut fields = job.fields.clone();
            let start = if warm { TomStart::Warm } else { TomStart::Cold };
            let first = tom_plan(&job, &mut fields, start, &worker_control);
            let ok = first.is_ok();
            send(first);
            if ok && warm && job.compare_cold && !worker_control.is_cancelled() {
                let mut cold = crate::planner::tom::LegFields::default();
                send(tom_plan(&job, &mut cold, TomStart::Cold, &worker_control));
            }
        });
    if let Err(e) = spawned {
        let _ = failed.send(Err(JobError::NoThread(e.to_string())));
        wake();
    }
    TomRun {
        events: rx,
        control,
    }
}

/// One TOM plan of a job, a panic caught as [`JobError::Crashed`].
fn tom_plan(
    job: &TomJob,
    fields: &mut crate::planner::tom::LegFields,
    start: TomStart,
    control: &Control,
) -> Result<TomPlanned, JobError> {
    let check = || control.is_cancelled();
    let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
        crate::planner::tom::plan_warm(&job.problem, &job.params, fields, &mut CancelOnly(&check))
    }));
    match outcome {
        Ok(Ok(result)) => Ok(TomPlanned {
            start,
            result,
            fields: fields.clone(),
        }),
        Ok(Err(PlanError::Cancelled)) => Err(JobError::Cancelled),
        Ok(Err(e)) => Err(JobError::Failed(e.to_string())),
        Err(p) => Err(JobError::Crashed(panic_message(&*p))),
    }
}

/// The message of a caught panic.
fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Map;
    use crate::planner::AStarParams;
    use crate::planner::tom::TomParams;

    fn drain(run: &Run) -> Vec<Event> {
        let mut v = Vec::new();
        while let Ok(e) = run.events.recv_timeout(Duration::from_secs(60)) {
            let last = matches!(e, Event::Optimum { .. });
            v.push(e);
            if last {
                break;
            }
        }
        v
    }

    #[test]
    fn a_recorded_run_replays_the_search_it_timed() {
        let map = crate::io::study::parse(include_bytes!("../maps/ryu2_multipath.map"))
            .unwrap_or_else(|e| panic!("{e}"));
        let problem = map.problem().unwrap_or_else(|e| panic!("{e}"));
        let specs = vec![
            PlannerSpec::AStar(AStarParams::default()),
            PlannerSpec::Tom(TomParams::default()),
        ];
        let options = RunOptions {
            repeat: 2,
            record: true,
            optimum: true,
        };
        let run = start(problem, specs, options, Arc::new(|| {}));
        let events = drain(&run);
        let legs: Vec<&SearchLeg> = events
            .iter()
            .filter_map(|e| match e {
                Event::SearchLeg { job: 0, leg } => Some(leg),
                _ => None,
            })
            .collect();
        let frames = events
            .iter()
            .filter(|e| matches!(e, Event::TomFrame { job: 1, .. }))
            .count();
        let results: Vec<&JobResult> = events
            .iter()
            .filter_map(|e| match e {
                Event::Finished { outcome: Ok(r), .. } => Some(&**r),
                _ => None,
            })
            .collect();
        assert_eq!(results.len(), 2);
        assert_eq!(legs.len(), 1);
        // Every expansion of the timed search is in the record, goal last.
        assert_eq!(
            Some(legs[0].expanded.len() as u64),
            results[0].result.expanded
        );
        assert_eq!(legs[0].generated_after.len(), legs[0].expanded.len());
        assert!(!legs[0].truncated);
        assert_eq!(results[0].times_ms.len(), 2);
        // One picture per TOM iteration.
        assert_eq!(Some(frames as u64), results[1].result.iterations);
        let optimum = events.iter().find_map(|e| match e {
            Event::Optimum { optima } => optima.length(&PlannerSpec::Tom(TomParams::default())),
            _ => None,
        });
        let opt = optimum.unwrap_or(0.0);
        assert!((opt - 61.2132).abs() < 1e-3, "{opt}");
    }

    #[test]
    fn cancel_ends_every_job() {
        let problem = Map::reset(300, 300)
            .problem()
            .unwrap_or_else(|e| panic!("{e}"));
        let specs = vec![
            PlannerSpec::Tom(TomParams::default()),
            PlannerSpec::AStar(AStarParams::default()),
        ];
        let options = RunOptions {
            repeat: 1,
            record: true,
            optimum: false,
        };
        let run = start(problem, specs, options, Arc::new(|| {}));
        run.control.cancel();
        let mut finished = 0;
        while let Ok(e) = run.events.recv_timeout(Duration::from_secs(30)) {
            if let Event::Finished { outcome, .. } = e {
                assert_eq!(outcome.err(), Some(JobError::Cancelled));
                finished += 1;
                if finished == 2 {
                    break;
                }
            }
        }
        assert_eq!(finished, 2);
    }

    #[test]
    fn dropping_a_run_cancels_it() {
        let problem = Map::reset(300, 300)
            .problem()
            .unwrap_or_else(|e| panic!("{e}"));
        let specs = vec![PlannerSpec::Tom(TomParams::default())];
        let options = RunOptions {
            repeat: 1,
            record: true,
            optimum: false,
        };
        let run = start(problem, specs, options, Arc::new(|| {}));
        let control = run.control.clone();
        drop(run);
        assert!(control.is_cancelled());
    }

    fn tom_job(map: Map, fields: crate::planner::tom::LegFields) -> TomJob {
        TomJob {
            problem: map.problem().unwrap_or_else(|e| panic!("{e}")),
            params: TomParams::default(),
            fields,
            compare_cold: true,
        }
    }

    #[test]
    fn a_tom_job_replans_warm_then_cold_and_checks_the_path() {
        use crate::map::Cell;
        use crate::planner::check::check_path;
        use crate::planner::{Connectivity, Corners};
        let mut map = Map::reset(16, 16);
        let first = start_tom(tom_job(map.clone(), Default::default()), Arc::new(|| {}));
        let cold: Vec<_> = first.events.iter().collect();
        assert_eq!(cold.len(), 1, "the first plan is cold only");
        let planned = cold[0].as_ref().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(planned.start, TomStart::Cold);
        // A wall across the diagonal, open at both ends.
        for r in 3..13 {
            map.set((r, 15 - r), Cell::Obstacle);
        }
        let run = start_tom(
            tom_job(map.clone(), planned.fields.clone()),
            Arc::new(|| {}),
        );
        let events: Vec<_> = run.events.iter().collect();
        let starts: Vec<_> = events
            .iter()
            .map(|e| e.as_ref().map(|p| p.start).ok())
            .collect();
        assert_eq!(starts, vec![Some(TomStart::Warm), Some(TomStart::Cold)]);
        let problem = map.problem().unwrap_or_else(|e| panic!("{e}"));
        for e in events.iter().flatten() {
            assert!(e.result.found, "{:?}", e.result.message);
            let len = check_path(&problem, &e.result.path, Connectivity::Eight, Corners::Cut)
                .unwrap_or_else(|e| panic!("{e}"));
            assert!((len - e.result.length.unwrap_or(0.0)).abs() < 1e-9);
            assert!(e.result.iterations.unwrap_or(0) > 0);
        }
    }

    #[test]
    fn dropping_a_tom_run_cancels_it() {
        let map = Map::reset(240, 240);
        let run = start_tom(tom_job(map, Default::default()), Arc::new(|| {}));
        let control = run.control.clone();
        let events = std::mem::replace(&mut { run }.events, sync_channel(1).1);
        assert!(control.is_cancelled());
        // The worker stops at its next check and sends at most the cancellation.
        let got: Vec<_> = events.iter().collect();
        assert!(
            got.iter().all(|e| matches!(e, Err(JobError::Cancelled))),
            "{got:?}"
        );
    }
}
