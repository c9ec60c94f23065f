//! A run as the editor sees it, without egui: the problem snapshot the jobs
//! plan on, each job's state and record, the replay positions, the optimum,
//! and the results table. Worker events come in through [`Session::apply`];
//! tests drive a session directly.

use super::replay::{Playback, Record};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tomstar::compare::{Optima, Row};
use tomstar::map::{Map, Pos, Problem};
use tomstar::planner::PlannerSpec;
use tomstar::run::{self, Event, JobError, JobResult, Run, RunOptions, TomFrame};

/// How serious a message is (its colour in the status bar).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Done, saved, loaded.
    Info,
    /// Something the user may want to know (a stale result, a cancelled run).
    Warning,
    /// Something failed (a file, a planner).
    Error,
}

/// A line for the status bar.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// Its seriousness.
    pub level: Level,
    /// What it says.
    pub text: String,
}

impl Message {
    /// An informational message.
    pub fn info(text: impl Into<String>) -> Message {
        Message {
            level: Level::Info,
            text: text.into(),
        }
    }
    /// A warning.
    pub fn warning(text: impl Into<String>) -> Message {
        Message {
            level: Level::Warning,
            text: text.into(),
        }
    }
    /// An error.
    pub fn error(text: impl Into<String>) -> Message {
        Message {
            level: Level::Error,
            text: text.into(),
        }
    }
}

/// Where a job is.
#[derive(Debug, Clone)]
pub enum Phase {
    /// Waiting for the worker (jobs run one after another).
    Waiting,
    /// The planner is computing (its record grows).
    Computing,
    /// Finished with a result.
    Done(Box<JobResult>),
    /// Ended without one.
    Failed(JobError),
}

/// One planner of a run.
pub struct JobState {
    /// The planner and its settings.
    pub spec: PlannerSpec,
    /// What it did so far, for the replay.
    pub record: Record,
    /// The replay position, in the record's unit (fractional while playing).
    pub position: f64,
    /// Where the job is.
    pub phase: Phase,
    /// TOM: (iteration across legs, objective, volume) per recorded iteration.
    pub history: Vec<(f64, f64, f64)>,
    /// The map has been edited since the run started.
    pub stale: bool,
}

impl JobState {
    /// The result, once finished.
    pub fn result(&self) -> Option<&JobResult> {
        match &self.phase {
            Phase::Done(r) => Some(r),
            _ => None,
        }
    }

    /// Whether the job will not change any more.
    pub fn ended(&self) -> bool {
        matches!(self.phase, Phase::Done(_) | Phase::Failed(_))
    }

    /// Whether the replay has reached the end of a finished job (the path is shown then).
    pub fn at_end(&self) -> bool {
        self.ended() && self.position as usize >= self.record.len()
    }

    /// The path to draw: the result's, once the replay has reached the end.
    pub fn shown_path(&self) -> &[Pos] {
        match (&self.phase, self.at_end()) {
            (Phase::Done(r), true) => &r.result.path,
            _ => &[],
        }
    }

    /// The hybrid's corridor (the cells A* was confined to), once finished.
    pub fn corridor(&self) -> Option<&[bool]> {
        self.result()
            .and_then(|r| r.result.hybrid.as_ref())
            .map(|h| h.corridor.as_slice())
            .filter(|c| !c.is_empty())
    }

    /// TOM's final field is the replay's last picture, also when the record
    /// has none (Quick, or past the memory budget).
    fn keep_final_field(&mut self, r: &JobResult) {
        let Some(tom) = &r.result.tom else { return };
        if tom.density.is_empty() {
            return;
        }
        let density: Vec<u8> = tom.density.iter().map(|&x| run::quantise(x)).collect();
        match &mut self.record {
            Record::Tom(frames) => {
                if let Some(last) = frames.last_mut()
                    && last.density.is_empty()
                {
                    last.density = density;
                }
            }
            r => {
                *r = Record::Tom(vec![TomFrame {
                    leg: 0,
                    iteration: 0,
                    density,
                    objective: tom.objective,
                    volume: tom.volume,
                }]);
            }
        }
    }

    fn pace(&self, playback: &Playback) -> f64 {
        playback.pace(self.spec.kind())
    }
}

/// The editor's current (or last) run.
pub struct Session {
    /// The jobs, in the table's order.
    pub jobs: Vec<JobState>,
    /// The snapshot every job plans on (the map may be edited meanwhile).
    pub problem: Option<Arc<Problem>>,
    /// The optima of the snapshot (Dijkstra under each job's rules), once known.
    pub optimum: Option<Optima>,
    /// The replay clock.
    pub playback: Playback,
    /// Show results at once, no replay.
    pub quick: bool,
    /// Bumped when a run starts or is forgotten: what the canvas drew for an
    /// older run is thrown away, even when the new run looks the same (as
    /// many jobs, records of the same length).
    pub run_id: u64,
    run: Option<Run>,
    started: Option<Instant>,
    /// The results table, one entry per job (`None` until it has a result),
    /// built when a job finishes or the optimum arrives, not per frame: each
    /// row holds a copy of the result without TOM's density field and the
    /// hybrid's corridor (the table shows neither; at 4080x4080 the field
    /// alone is 133 MB, and copying it each frame made frames of 185 ms).
    rows: Vec<Option<Row>>,
    /// The editor's map when the run started (with its stops, whatever
    /// Stop Over says): an undo back to it makes the results current again.
    pub source: Option<Map>,
}

impl Session {
    /// No run yet.
    pub fn new(playback: Playback) -> Session {
        Session {
            jobs: Vec::new(),
            problem: None,
            optimum: None,
            playback,
            quick: false,
            run_id: 0,
            run: None,
            started: None,
            rows: Vec::new(),
            source: None,
        }
    }

    /// Starts the jobs on the worker; `wake` asks the window for a frame.
    pub fn start(
        &mut self,
        problem: Problem,
        specs: Vec<PlannerSpec>,
        repeat: usize,
        quick: bool,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) {
        self.cancel();
        self.run_id += 1;
        self.source = None;
        let options = RunOptions {
            repeat: repeat.max(1),
            record: !quick,
            optimum: true,
        };
        self.quick = quick;
        self.jobs = specs
            .iter()
            .map(|spec| JobState {
                spec: spec.clone(),
                record: Record::Empty,
                position: 0.0,
                phase: Phase::Waiting,
                history: Vec::new(),
                stale: false,
            })
            .collect();
        self.optimum = None;
        self.rows = vec![None; self.jobs.len()];
        self.playback.playing = !quick;
        self.problem = Some(Arc::new(problem.clone()));
        self.run = Some(run::start(problem, specs, options, wake));
        self.started = Some(Instant::now());
    }

    /// Whether the worker is still computing.
    pub fn running(&self) -> bool {
        self.run.is_some()
    }

    /// Asks the worker to stop; the replay of what was recorded stays.
    pub fn cancel(&mut self) {
        if let Some(r) = &self.run {
            r.control.cancel();
        }
    }

    /// Takes the worker's pending events (within a small time budget, never
    /// blocking). Returns a message when the run has just ended.
    pub fn poll(&mut self) -> Option<Message> {
        let run = self.run.as_ref()?;
        let budget = Instant::now() + Duration::from_millis(4);
        let mut events = Vec::new();
        while Instant::now() < budget {
            match run.events.try_recv() {
                Ok(e) => events.push(e),
                Err(_) => break,
            }
        }
        let mut ended = false;
        for e in events {
            ended |= self.apply(e);
        }
        ended.then(|| self.end_message())
    }

    /// Applies one worker event; `true` when it was the run's last.
    pub fn apply(&mut self, event: Event) -> bool {
        match event {
            Event::Started { job } => {
                if let Some(j) = self.jobs.get_mut(job) {
                    j.phase = Phase::Computing;
                }
            }
            Event::SearchLeg { job, leg } => {
                if let Some(j) = self.jobs.get_mut(job) {
                    match &mut j.record {
                        Record::Search(legs) => legs.push(leg),
                        r => *r = Record::Search(vec![leg]),
                    }
                }
            }
            Event::TomFrame { job, frame } => {
                if let Some(j) = self.jobs.get_mut(job) {
                    // Numbered across legs, so a stopover run plots as one curve.
                    let x = j.history.len() as f64 + 1.0;
                    j.history.push((x, frame.objective, frame.volume));
                    match &mut j.record {
                        Record::Tom(frames) => frames.push(frame),
                        r => *r = Record::Tom(vec![frame]),
                    }
                }
            }
            Event::Finished { job, outcome } => {
                if let Some(j) = self.jobs.get_mut(job) {
                    if let Ok(r) = &outcome {
                        j.keep_final_field(r);
                    }
                    j.phase = match outcome {
                        Ok(r) => Phase::Done(r),
                        Err(e) => Phase::Failed(e),
                    };
                }
                self.refresh_rows();
            }
            Event::Optimum { optima } => {
                self.optimum = Some(optima);
                self.refresh_rows();
                self.run = None;
                if self.quick {
                    self.skip_to_end();
                }
                return true;
            }
        }
        if self.quick {
            self.skip_to_end();
        }
        false
    }

    fn end_message(&self) -> Message {
        let secs = self.started.map_or(0.0, |t| t.elapsed().as_secs_f64());
        let failed = self.jobs.iter().find_map(|j| match &j.phase {
            Phase::Failed(e) if *e != JobError::Cancelled => Some((j.spec.label(), e.clone())),
            _ => None,
        });
        let cancelled = self
            .jobs
            .iter()
            .any(|j| matches!(j.phase, Phase::Failed(JobError::Cancelled)));
        if let Some((label, e)) = failed {
            Message::error(format!("{label} failed: {e}"))
        } else if cancelled {
            Message::warning("cancelled")
        } else {
            Message::info(format!("done in {secs:.2} s"))
        }
    }

    /// Advances every replay by `dt` of playing time; stops at the end. The
    /// replay starts when every planner has finished, so that they play side
    /// by side from the same moment (and the window draws little while they
    /// compute).
    pub fn advance(&mut self, dt: f64) {
        if !self.playback.playing || self.running() {
            return;
        }
        let playback = self.playback;
        let mut all_done = true;
        for j in &mut self.jobs {
            let len = j.record.len() as f64;
            j.position = (j.position + dt * j.pace(&playback)).min(len);
            all_done &= j.ended() && j.position >= len;
        }
        if all_done && !self.running() {
            self.playback.playing = false;
        }
    }

    /// Moves A* replays by `expansions` (negative: back), TOM replays by
    /// `iterations`, and pauses.
    pub fn step(&mut self, expansions: i64, iterations: i64) {
        self.playback.playing = false;
        for j in &mut self.jobs {
            let by = match j.spec {
                PlannerSpec::Tom(_) => iterations,
                _ => expansions,
            };
            let len = j.record.len() as f64;
            j.position = (j.position.floor() + by as f64).clamp(0.0, len);
        }
    }

    /// The timeline as one number: seconds of playing time to the furthest job.
    pub fn time(&self) -> f64 {
        self.jobs
            .iter()
            .map(|j| j.position / j.pace(&self.playback))
            .fold(0.0, f64::max)
    }

    /// The timeline's length in seconds of playing time (what is recorded so far).
    pub fn duration(&self) -> f64 {
        self.jobs
            .iter()
            .map(|j| j.record.len() as f64 / j.pace(&self.playback))
            .fold(0.0, f64::max)
    }

    /// Puts every replay at `t` seconds of playing time (the timeline slider).
    pub fn seek_time(&mut self, t: f64) {
        let playback = self.playback;
        for j in &mut self.jobs {
            j.position = (t * j.pace(&playback)).clamp(0.0, j.record.len() as f64);
        }
    }

    /// Every replay to its end (Quick, or the end button).
    pub fn skip_to_end(&mut self) {
        for j in &mut self.jobs {
            j.position = j.record.len() as f64;
        }
    }

    /// Marks every result as computed on an older map.
    pub fn mark_stale(&mut self) {
        for j in &mut self.jobs {
            j.stale = true;
        }
    }

    /// After an undo or a redo: the results are stale unless `map` is again
    /// the one the run started from (an edit taken back makes them current).
    pub fn restale(&mut self, map: &Map) {
        let stale = self.source.as_ref() != Some(map);
        for j in &mut self.jobs {
            j.stale = stale;
        }
    }

    /// Forgets the run (a new map was loaded).
    pub fn clear(&mut self) {
        self.cancel();
        self.run_id += 1;
        self.run = None;
        self.jobs.clear();
        self.rows.clear();
        self.problem = None;
        self.optimum = None;
        self.source = None;
    }

    /// The results table: one row per finished job, with the snapshot's optimum.
    pub fn rows(&self) -> Vec<Row> {
        self.row_refs().into_iter().cloned().collect()
    }

    /// The same rows, borrowed (what a frame draws; [`Session::rows`] copies).
    pub fn row_refs(&self) -> Vec<&Row> {
        self.rows.iter().flatten().collect()
    }

    /// Job `k`'s row, once it has a result.
    pub fn row(&self, k: usize) -> Option<&Row> {
        self.rows.get(k).and_then(Option::as_ref)
    }

    /// Rebuilds the table's rows from the jobs' results and the optimum.
    fn refresh_rows(&mut self) {
        self.rows = self
            .jobs
            .iter()
            .map(|j| {
                j.result().map(|r| {
                    let result = r.result.without_cell_fields();
                    Row::new(&j.spec, result, r.times_ms.clone(), self.optimal(&j.spec))
                })
            })
            .collect();
    }

    /// The snapshot's optimal length under a planner's rules, once known.
    pub fn optimal(&self, spec: &PlannerSpec) -> Option<f64> {
        self.optimum.as_ref().and_then(|o| o.length(spec))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tomstar::planner::AStarParams;
    use tomstar::planner::tom::TomParams;

    fn case2() -> Problem {
        let map = tomstar::io::study::parse(include_bytes!("../../maps/ryu2_multipath.map"))
            .unwrap_or_else(|e| panic!("{e}"));
        map.problem().unwrap_or_else(|e| panic!("{e}"))
    }

    fn finish(s: &mut Session) -> Message {
        for _ in 0..6000 {
            if let Some(m) = s.poll() {
                return m;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        panic!("the run did not end");
    }

    #[test]
    fn a_run_records_replays_and_reports_on_its_snapshot() {
        let mut s = Session::new(Playback {
            playing: false,
            astar_pace: 300.0,
            tom_pace: 12.0,
        });
        let specs = vec![
            PlannerSpec::AStar(AStarParams::default()),
            PlannerSpec::Tom(TomParams::default()),
        ];
        s.start(case2(), specs, 1, false, Arc::new(|| {}));
        let m = finish(&mut s);
        assert_eq!(m.level, Level::Info, "{m:?}");
        let optimum = s
            .optimal(&PlannerSpec::Tom(TomParams::default()))
            .unwrap_or(0.0);
        assert!((optimum - 61.2132).abs() < 1e-4, "{optimum}");
        // The replay starts at the beginning and shows no path yet.
        assert!(s.playback.playing);
        assert!(s.jobs.iter().all(|j| j.shown_path().is_empty()));
        let expansions = s.jobs[0].record.len();
        assert_eq!(
            expansions as u64,
            s.jobs[0]
                .result()
                .and_then(|r| r.result.expanded)
                .unwrap_or(0)
        );
        // Case 2 at the default paces takes 2 to 4 seconds.
        assert!((2.0..=4.0).contains(&s.duration()), "{}", s.duration());
        s.advance(1.0);
        assert_eq!(s.jobs[0].position, 300.0);
        s.step(10, 1);
        assert!(!s.playback.playing);
        assert_eq!(s.jobs[0].position, 310.0);
        s.step(-1000, -1000);
        assert_eq!(s.jobs[0].position, 0.0);
        s.seek_time(1e9);
        assert!(s.jobs.iter().all(|j| !j.shown_path().is_empty()));
        let rows = s.rows();
        assert_eq!(rows.len(), 2);
        assert!(
            rows.iter().all(|r| r.gap() == Some(0.0)),
            "both optimal on case 2"
        );
    }
}
