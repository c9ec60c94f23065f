//! Live re-planning in the editor, without egui: in **Live** mode the path
//! follows the map as it is painted (D* Lite repairs its search, a little
//! after each change, on the UI thread: a repair takes well under a frame);
//! in **Drive** mode a robot drives along the path at a set speed, sees the
//! cells painted ahead of it only once they come within its sensor radius,
//! and re-plans from its own cell (D* Lite's moving start). Stopovers (with
//! *Stop Over* on) are legs: one D* Lite per leg, and the robot visits them in
//! order.
//!
//! TOM re-plans too, on a worker thread ([`tomstar::run::start_tom`]): after
//! every repair a job gets a snapshot of the map as the planner knows it and
//! TOM's last density fields, re-plans warm, then times a cold start on the
//! same map for comparison; a newer change drops (cancels) the running job.
//! When a change blocks the path, the path before it is kept as a ghost, so
//! that the canvas shows which detour each planner found. Tests drive a
//! [`Live`] directly with a map and a clock.

use std::sync::Arc;
use std::time::{Duration, Instant};
use tomstar::map::{Cell, Map, Pos, Problem};
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::replan::{Repair, Replanner, Scratch};
use tomstar::planner::tom::{LegFields, TomParams};
use tomstar::run::{JobError, TomJob, TomPlanned, TomRun, TomStart};

/// What the live planner does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LiveMode {
    /// Nothing: paths come from Go.
    #[default]
    Off,
    /// The path is repaired as the map is painted.
    Live,
    /// A robot drives along the path and re-plans from where it is.
    Drive,
}

/// How long after a change the path is repaired (a stroke repairs at this
/// pace while it goes on).
pub const DEBOUNCE: Duration = Duration::from_millis(40);

/// Changes closer together than this are one change for the ghost: the path
/// ghosted is the one before the first of them (a wall drawn in one stroke,
/// or seen cell by cell as the robot drives up to it).
pub const BURST: Duration = Duration::from_millis(1000);

/// How many of TOM's re-plans the Live row lists.
pub const TOM_HISTORY: usize = 10;

/// Largest map Live and Drive run on (500x500): they plan on the UI thread,
/// and D* Lite's first plan expands up to every cell (86-110 ms for the
/// 175 000 cells of the depot map from its far-apart pair, under load 6-7);
/// repairs afterwards take microseconds to a millisecond.
pub const MAX_CELLS: usize = 250_000;

/// What one TOM plan of a live job found and cost.
#[derive(Debug, Clone, PartialEq)]
pub struct TomStat {
    /// Warm (a re-plan) or cold (the first plan, or the comparison).
    pub start: TomStart,
    /// Its length, when it found a path.
    pub length: Option<f64>,
    /// Iterations, summed over the legs.
    pub iterations: u64,
    /// Its time (ms), on the worker.
    pub time_ms: f64,
    /// Why there is no path, when there is none.
    pub message: Option<String>,
}

impl TomStat {
    fn of(p: &TomPlanned) -> TomStat {
        TomStat {
            start: p.start,
            length: p.result.length,
            iterations: p.result.iterations.unwrap_or(0),
            time_ms: p.result.time_ms,
            message: p.result.message.clone(),
        }
    }
}

/// What the user sets (the editor's controls write these directly).
#[derive(Debug, Clone, PartialEq)]
pub struct LiveConfig {
    /// The mode.
    pub mode: LiveMode,
    /// The robot's speed in cells per second (Drive).
    pub speed: f64,
    /// How far the robot sees, in cells (Drive; a square window).
    pub sensor: usize,
    /// TOM re-plans too (on a worker thread).
    pub tom: bool,
    /// TOM's settings (the editor's, set every frame).
    pub tom_params: TomParams,
}

impl Default for LiveConfig {
    fn default() -> LiveConfig {
        LiveConfig {
            mode: LiveMode::Off,
            speed: 8.0,
            sensor: 4,
            tom: true,
            tom_params: TomParams::default(),
        }
    }
}

/// D* Lite's part: the repairing search, what it knows of the map, its path.
#[derive(Default)]
pub struct DStarPart {
    replanner: Option<Replanner>,
    /// Passability as the planner knows it (Drive: as the robot has seen it).
    known: Vec<bool>,
    /// The map's size, start, goal and stops the planner was built for.
    built_for: Option<(usize, usize, Pos, Pos, Vec<Pos>)>,
    /// The move rules and whether stopovers are planned.
    rules: (Connectivity, Corners, bool),
    /// The current path, from the start (Live) or the robot (Drive).
    pub path: Vec<Pos>,
    /// The last plan or repair.
    pub last: Option<Repair>,
    /// A* from scratch on the same map, for comparison.
    pub scratch: Option<Scratch>,
    /// Repairs since the mode was switched on.
    pub repairs: usize,
    /// A change is waiting to be planned since then.
    pending: Option<Instant>,
}

impl DStarPart {
    /// Whether its moves may cut obstacle corners (TOM's path always may).
    pub fn cuts_corners(&self) -> bool {
        self.rules.1 == Corners::Cut
    }
}

/// The path before the last change that blocked it, so that the canvas shows
/// which detour each planner found.
#[derive(Debug, Clone, Default)]
pub struct Ghost {
    /// Its cells (empty: none).
    pub path: Vec<Pos>,
    /// Its length.
    pub length: Option<f64>,
    /// When it was taken (later blocks within [`BURST`] keep it).
    at: Option<Instant>,
}

/// Drive's robot.
#[derive(Debug, Clone, Default)]
pub struct Robot {
    /// Its cell.
    pub cell: Option<Pos>,
    /// How far it has gone towards the next cell of the path (cells).
    travelled: f64,
    /// The last frame's time.
    last_frame: Option<Instant>,
}

/// TOM's part: the running re-plan, the fields it warm-starts from, what it found.
pub struct TomPart {
    /// The running job, if any (dropping it cancels it).
    run: Option<TomRun>,
    /// The fields after its last plan on the current map: the next warm start.
    fields: LegFields,
    /// The running job's first plan (the re-plan) has not arrived yet.
    awaiting: bool,
    /// Its path on the map as it is now (empty while it re-plans, or none found).
    pub path: Vec<Pos>,
    /// Its last re-plan (warm, or the cold first plan).
    pub last: Option<TomStat>,
    /// The cold start timed after it on the same map (a re-plan's comparison).
    pub cold: Option<TomStat>,
    /// Its finished re-plans, oldest first (at most [`TOM_HISTORY`]): each
    /// warm re-plan with the cold start timed after it on the same map.
    pub history: Vec<(TomStat, Option<TomStat>)>,
    /// Whether TOM was on last frame (switching it on plans at once).
    was_on: bool,
    /// Jobs started, and how many of them a newer change cancelled.
    pub jobs: usize,
    /// See [`TomPart::jobs`].
    pub superseded: usize,
    /// What TOM's line says.
    pub status: String,
}

impl Default for TomPart {
    fn default() -> TomPart {
        TomPart {
            run: None,
            fields: LegFields::default(),
            awaiting: false,
            path: Vec::new(),
            last: None,
            cold: None,
            history: Vec::new(),
            was_on: true,
            jobs: 0,
            superseded: 0,
            status: String::new(),
        }
    }
}

/// The live planner's state, in its parts.
pub struct Live {
    /// What the user set.
    pub config: LiveConfig,
    /// D* Lite's search and path.
    pub dstar: DStarPart,
    /// The path before the last blocking change.
    pub ghost: Ghost,
    /// Drive's robot.
    pub robot: Robot,
    /// TOM's re-plans.
    pub tom: TomPart,
    /// What the status line says.
    pub status: String,
    /// Called by TOM's worker after each result (the app asks for a repaint).
    wake: Arc<dyn Fn() + Send + Sync>,
}

impl Default for Live {
    fn default() -> Live {
        Live {
            config: LiveConfig::default(),
            dstar: DStarPart {
                rules: (Connectivity::Eight, Corners::Cut, false),
                ..DStarPart::default()
            },
            ghost: Ghost::default(),
            robot: Robot::default(),
            tom: TomPart::default(),
            status: String::new(),
            wake: Arc::new(|| {}),
        }
    }
}

impl Live {
    /// Switches the mode or the rules (the corner rule, whether stopovers
    /// are planned); the next [`Live::update`] plans afresh on the map.
    /// Nothing happens when neither changed (the app calls it every frame).
    pub fn set_mode(&mut self, mode: LiveMode, corners: Corners, stopovers: bool) {
        let rules = (Connectivity::Eight, corners, stopovers);
        if mode == self.config.mode && rules == self.dstar.rules {
            return;
        }
        *self = Live {
            config: LiveConfig {
                mode,
                ..self.config.clone()
            },
            dstar: DStarPart {
                rules,
                pending: Some(Instant::now() - DEBOUNCE),
                ..DStarPart::default()
            },
            tom: TomPart {
                was_on: self.config.tom,
                ..TomPart::default()
            },
            wake: self.wake.clone(),
            ..Live::default()
        };
        if mode == LiveMode::Off {
            self.dstar.pending = None;
        }
    }

    /// What TOM's worker calls after each result (the app: a repaint).
    pub fn set_wake(&mut self, wake: Arc<dyn Fn() + Send + Sync>) {
        self.wake = wake;
    }

    /// The running TOM job's cancellation flag (tests watch it).
    #[cfg(test)]
    pub fn tom_control(&self) -> Option<Arc<tomstar::run::Control>> {
        self.tom.run.as_ref().map(|r| r.control.clone())
    }

    /// Whether TOM is computing a re-plan (or its cold comparison).
    pub fn tom_running(&self) -> bool {
        self.tom.run.is_some()
    }

    /// Whether the window must keep redrawing (a robot is driving, or a change
    /// waits for its repair). TOM's worker wakes the window itself.
    pub fn busy(&self) -> bool {
        match self.config.mode {
            LiveMode::Off => false,
            LiveMode::Live => self.dstar.pending.is_some(),
            LiveMode::Drive => {
                self.dstar.pending.is_some()
                    || (self.robot.cell.is_some() && self.dstar.path.len() > 1)
            }
        }
    }

    /// The map changed (a stroke, undo, a load): plan again soon.
    pub fn map_changed(&mut self, now: Instant) {
        if self.config.mode != LiveMode::Off && self.dstar.pending.is_none() {
            self.dstar.pending = Some(now);
        }
    }

    /// One frame at `now`: takes TOM's results; plans or repairs when a
    /// change has waited [`DEBOUNCE`]; in Drive mode moves the robot by the
    /// time since the last frame (at most 0.1 s: a stalled window does not
    /// teleport it), senses and re-plans.
    pub fn update(&mut self, map: &Map, now: Instant) {
        let dt = self
            .robot
            .last_frame
            .map_or(0.0, |t| now.saturating_duration_since(t).as_secs_f64())
            .min(0.1);
        self.robot.last_frame = Some(now);
        if self.config.mode == LiveMode::Off {
            return;
        }
        self.poll_tom();
        if self.config.tom != self.tom.was_on {
            self.tom.was_on = self.config.tom;
            if self.config.tom {
                // Switched on: TOM plans the map as it is now.
                self.start_tom(map);
            } else {
                // Switched off: its job is dropped and its path, now stale, hidden.
                self.tom.run = None;
                self.tom.awaiting = false;
                self.tom.path.clear();
                self.tom.status.clear();
            }
        }
        let due = self.dstar.pending.is_some_and(|t| now >= t + DEBOUNCE);
        if self.config.mode == LiveMode::Live && due {
            self.dstar.pending = None;
            self.sync(map, None, now);
        }
        if self.config.mode == LiveMode::Drive {
            if self.dstar.replanner.is_none() || due {
                self.dstar.pending = None;
                if self.dstar.replanner.is_none() {
                    self.sync(map, None, now);
                } else if self.stale(map) {
                    // A new start, goal, stops (or size): drive again from the start.
                    self.dstar.replanner = None;
                    self.sync(map, None, now);
                }
            }
            self.drive(map, dt, now);
        }
    }

    /// The problem Live plans: with the stopovers or without them.
    fn problem(&self, map: &Map) -> Result<Problem, tomstar::map::MapError> {
        let p = map.problem()?;
        Ok(if self.dstar.rules.2 {
            p
        } else {
            p.without_stops()
        })
    }

    /// Whether the planner was built for another size, start, goal or stops.
    fn stale(&self, map: &Map) -> bool {
        let Ok(problem) = self.problem(map) else {
            return true;
        };
        self.dstar.built_for
            != Some((
                map.rows(),
                map.cols(),
                problem.start,
                problem.goal,
                problem.stops,
            ))
    }

    /// Brings the planner up to date with `map`: every cell (Live), or only
    /// those within the sensor window around `seen_from` (Drive). Rebuilds it
    /// when the size, start, goal or stops changed.
    fn sync(&mut self, map: &Map, seen_from: Option<Pos>, now: Instant) {
        let problem = match self.problem(map) {
            Ok(p) => p,
            Err(e) => {
                self.status = format!("{e}: nothing to plan");
                self.dstar.replanner = None;
                self.clear_paths();
                return;
            }
        };
        if map.rows() * map.cols() > MAX_CELLS {
            self.status = format!(
                "{}x{} is over the {MAX_CELLS} cells Live and Drive plan on",
                map.rows(),
                map.cols()
            );
            self.clear_paths();
            return;
        }
        let key = (
            map.rows(),
            map.cols(),
            problem.start,
            problem.goal,
            problem.stops.clone(),
        );
        if self.dstar.replanner.is_none() || self.dstar.built_for.as_ref() != Some(&key) {
            match Replanner::new(&problem, self.dstar.rules.0, self.dstar.rules.1) {
                Ok(r) => self.dstar.replanner = Some(r),
                Err(e) => {
                    self.status = e.to_string();
                    self.clear_paths();
                    return;
                }
            }
            self.dstar.known = problem.passable();
            self.dstar.built_for = Some(key);
            self.robot.cell = (self.config.mode == LiveMode::Drive).then_some(problem.start);
            self.robot.travelled = 0.0;
            self.dstar.repairs = 0;
            self.ghost.path.clear();
            self.ghost.length = None;
            // Another problem: TOM starts cold.
            self.tom.fields = LegFields::default();
        } else {
            let cols = map.cols();
            let cells = map.cells();
            let robot = self.robot.cell;
            let mut edits = Vec::new();
            let mut consider = |i: usize, known: &mut Vec<bool>| {
                let passable = cells[i].passable();
                let pos = (i / cols, i % cols);
                // The robot stands on its cell: paint there is not an obstacle to it.
                if known[i] != passable && Some(pos) != robot {
                    known[i] = passable;
                    edits.push((pos, passable));
                }
            };
            match seen_from {
                None => (0..cells.len()).for_each(|i| consider(i, &mut self.dstar.known)),
                Some((r, c)) => {
                    let s = self.config.sensor;
                    for row in r.saturating_sub(s)..=(r + s).min(map.rows() - 1) {
                        for col in c.saturating_sub(s)..=(c + s).min(cols - 1) {
                            consider(row * cols + col, &mut self.dstar.known);
                        }
                    }
                }
            }
            if edits.is_empty() && self.dstar.last.is_some() {
                return;
            }
            let Some(r) = self.dstar.replanner.as_mut() else {
                return;
            };
            if let Err(e) = r.apply(&edits) {
                self.status = e.to_string();
                return;
            }
            // Blocked as the planner sees it: painted over, or (with a
            // clearance) too close to new paint for the robot.
            let blocks = r
                .legs()
                .first()
                .is_some_and(|leg| self.dstar.path.iter().any(|&p| !leg.grid().is_passable(p)));
            if blocks {
                // The path before this change is the ghost, unless a block of
                // the same burst took it already.
                if self.ghost.at.is_none_or(|t| now > t + BURST) || self.ghost.path.is_empty() {
                    self.ghost.path = self.dstar.path.clone();
                    // Drive: the path from the robot, as drawn (not as last planned).
                    self.ghost.length = (self.ghost.path.len() > 1)
                        .then(|| tomstar::planner::grid::path_length(&self.ghost.path));
                }
                self.ghost.at = Some(now);
            } else if self.ghost.at.is_none_or(|t| now > t + BURST) {
                self.ghost.path.clear();
                self.ghost.length = None;
            }
        }
        self.plan();
        self.start_tom(map);
    }

    fn clear_paths(&mut self) {
        self.dstar.path.clear();
        self.ghost.path.clear();
        self.ghost.length = None;
        self.tom.run = None;
        self.tom.path.clear();
    }

    /// Plans or repairs, and says what it cost.
    fn plan(&mut self) {
        let Some(r) = self.dstar.replanner.as_mut() else {
            return;
        };
        let repair = r.plan();
        let scratch = r.scratch();
        self.dstar.repairs += 1;
        self.dstar.path = repair.path.clone();
        self.status = match repair.length {
            Some(len) => format!(
                "D* Lite: length {len:.3}, {} expanded in {:.3} ms (A* from scratch: {} expanded, {:.3} ms)",
                repair.expanded, repair.time_ms, scratch.expanded, scratch.time_ms
            ),
            None => format!(
                "D* Lite: no path{} ({} expanded in {:.3} ms)",
                if self.robot.cell.is_some() {
                    " from the robot"
                } else {
                    ""
                },
                repair.expanded,
                repair.time_ms
            ),
        };
        self.dstar.last = Some(repair);
        self.dstar.scratch = Some(scratch);
    }

    /// Starts TOM's job on the map as the planner knows it now, from the
    /// robot (Drive) through the stops still ahead; a running job is dropped
    /// (cancelled).
    fn start_tom(&mut self, map: &Map) {
        if !self.config.tom {
            return;
        }
        let Some(r) = self.dstar.replanner.as_ref() else {
            return;
        };
        let points = r.points();
        let (Some(&start), Some(&goal)) = (points.first(), points.last()) else {
            return;
        };
        let mut known = map.clone();
        for (i, (&k, c)) in self.dstar.known.iter().zip(map.cells()).enumerate() {
            if k != c.passable() {
                known.set(map.pos(i), if k { Cell::Free } else { Cell::Obstacle });
            }
        }
        let job = TomJob {
            problem: Problem {
                map: known,
                start,
                goal,
                stops: points[1..points.len() - 1].to_vec(),
            },
            params: self.config.tom_params.clone(),
            fields: self.tom.fields.clone(),
            compare_cold: true,
        };
        if self.tom.run.is_some() {
            self.tom.superseded += 1;
        }
        let warm = !self.tom.fields.fields.is_empty();
        // Replacing the running job drops it: it is cancelled.
        self.tom.run = Some(tomstar::run::start_tom(job, self.wake.clone()));
        self.tom.jobs += 1;
        self.tom.awaiting = true;
        self.tom.path.clear();
        self.tom.status = if warm {
            "TOM: re-planning, warm from its last field...".into()
        } else {
            "TOM: planning (cold)...".into()
        };
    }

    /// Takes what TOM's worker has sent.
    fn poll_tom(&mut self) {
        let Some(run) = self.tom.run.as_ref() else {
            return;
        };
        let mut finished = false;
        let mut got = Vec::new();
        loop {
            match run.events.try_recv() {
                Ok(e) => got.push(e),
                Err(std::sync::mpsc::TryRecvError::Empty) => break,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    finished = true;
                    break;
                }
            }
        }
        let mut error = None;
        for e in got {
            match e {
                Ok(p) if self.tom.awaiting => {
                    // The re-plan itself (or the first, cold plan).
                    self.tom.awaiting = false;
                    self.tom.path = if p.result.found {
                        p.result.path.clone()
                    } else {
                        Vec::new()
                    };
                    self.tom.fields = p.fields.clone();
                    self.tom.last = Some(TomStat::of(&p));
                    self.tom.cold = None;
                }
                Ok(p) => self.tom.cold = Some(TomStat::of(&p)),
                // Only a dropped job is cancelled, and its events are not read.
                Err(JobError::Cancelled) => {}
                Err(e) => error = Some(e),
            }
        }
        if let Some(e) = error {
            self.tom.status = format!("TOM: {e}");
            finished = true;
        } else if let Some(t) = self.tom.last.as_ref().filter(|_| !self.tom.awaiting) {
            self.tom.status = tom_line(t, self.tom.cold.as_ref(), !finished);
        }
        if finished {
            self.tom.run = None;
            self.tom.awaiting = false;
            if let Some(t) = self.tom.last.clone().filter(|t| t.start == TomStart::Warm) {
                self.tom.history.push((t, self.tom.cold.clone()));
                let extra = self.tom.history.len().saturating_sub(TOM_HISTORY);
                self.tom.history.drain(..extra);
            }
        }
    }

    /// Moves the robot along the path by `dt` seconds at its speed; at each
    /// new cell it senses and, if it saw a change, re-plans from there.
    fn drive(&mut self, map: &Map, dt: f64, now: Instant) {
        let Some(mut robot) = self.robot.cell else {
            return;
        };
        self.robot.travelled += self.config.speed.max(0.0) * dt;
        // Sense before moving too: paint may have appeared since the last frame.
        self.sync(map, Some(robot), now);
        while self.dstar.path.len() > 1 {
            let next = self.dstar.path[1];
            let step = if next.0 != robot.0 && next.1 != robot.1 {
                std::f64::consts::SQRT_2
            } else {
                1.0
            };
            if self.robot.travelled < step {
                break;
            }
            self.robot.travelled -= step;
            robot = next;
            self.robot.cell = Some(robot);
            if let Some(r) = self.dstar.replanner.as_mut()
                && r.move_start(robot).is_ok()
            {
                self.dstar.path.remove(0);
                // Senses at the new cell; re-plans from it only if it saw a change.
                self.sync(map, Some(robot), now);
            }
        }
        if self.dstar.path.len() <= 1 {
            self.robot.travelled = 0.0;
            if self.dstar.last.as_ref().is_some_and(|l| l.found) && self.dstar.path.len() == 1 {
                self.status = format!("arrived after {} plans", self.dstar.repairs);
            }
        }
    }
}

/// TOM's line: the re-plan against the cold start on the same map.
fn tom_line(t: &TomStat, cold: Option<&TomStat>, running: bool) -> String {
    let what = |s: &TomStat| match s.length {
        Some(l) => format!(
            "length {l:.3}, {} iterations, {:.1} ms",
            s.iterations, s.time_ms
        ),
        None => format!(
            "no path ({}), {} iterations, {:.1} ms",
            s.message.as_deref().unwrap_or("none found"),
            s.iterations,
            s.time_ms
        ),
    };
    match (t.start, cold) {
        (TomStart::Cold, _) => format!("TOM (cold, first plan): {}", what(t)),
        (TomStart::Warm, Some(c)) => format!(
            "TOM warm from its last field: {}; cold start on the same map (run after it on the worker): {}",
            what(t),
            what(c)
        ),
        (TomStart::Warm, None) if running => format!(
            "TOM warm from its last field: {}; cold start on the same map: running...",
            what(t)
        ),
        (TomStart::Warm, None) => format!("TOM warm from its last field: {}", what(t)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tomstar::planner::check::check_path;
    use tomstar::planner::grid::Grid;

    fn optimum(map: &Map) -> Option<f64> {
        let p = map.problem().ok()?;
        Grid::new(map, Connectivity::Eight, Corners::Cut)
            .shortest(p.start, p.goal)
            .map(|(_, l)| l)
    }

    #[test]
    fn live_repairs_the_path_a_little_after_painting() {
        let mut map = Map::reset(10, 10);
        let mut live = Live {
            config: LiveConfig {
                tom: false,
                ..LiveConfig::default()
            },
            ..Live::default()
        };
        live.set_mode(LiveMode::Live, Corners::Cut, false);
        let t0 = Instant::now();
        live.update(&map, t0);
        assert_eq!(live.dstar.path.first(), Some(&(0, 0)));
        assert_eq!(live.dstar.path.last(), Some(&(9, 9)));
        // A wall down column 5, open at the bottom.
        for r in 0..9 {
            map.set((r, 5), Cell::Obstacle);
        }
        let t1 = t0 + Duration::from_secs(1);
        live.map_changed(t1);
        live.update(&map, t1);
        assert!(live.busy(), "debounced: not yet repaired");
        assert!(live.dstar.path.contains(&(5, 5)), "{:?}", live.dstar.path);
        live.update(&map, t1 + DEBOUNCE);
        assert!(!live.busy());
        assert!(
            live.dstar
                .path
                .iter()
                .all(|&p| map.get(p) != Some(Cell::Obstacle))
        );
        let len = live.dstar.last.as_ref().and_then(|r| r.length);
        assert!((len.unwrap() - optimum(&map).unwrap()).abs() < 1e-9);
        assert_eq!(live.dstar.repairs, 2);
        assert!(
            live.status.starts_with("D* Lite: length"),
            "{}",
            live.status
        );
        // Walled off: no path, said so.
        map.set((9, 5), Cell::Obstacle);
        live.map_changed(t1);
        live.update(&map, t1 + 2 * DEBOUNCE);
        assert!(live.dstar.path.is_empty());
        assert!(live.status.contains("no path"), "{}", live.status);
    }

    #[test]
    fn drive_sees_a_wall_only_within_the_sensor_and_drives_around_it() {
        let mut map = Map::reset(6, 24);
        let mut live = Live {
            config: LiveConfig {
                tom: false,
                ..LiveConfig::default()
            },
            ..Live::default()
        };
        live.set_mode(LiveMode::Drive, Corners::Cut, false);
        live.config.speed = 10.0;
        live.config.sensor = 2;
        let mut t = Instant::now();
        live.update(&map, t);
        assert_eq!(live.robot.cell, Some((0, 0)));
        // Painted after the robot set off: a wall across column 12, open at row 5.
        for r in 0..5 {
            map.set((r, 12), Cell::Obstacle);
        }
        live.map_changed(t);
        let mut saw_it_late = false;
        for _ in 0..400 {
            t += Duration::from_millis(100);
            live.update(&map, t);
            let robot = live.robot.cell.unwrap();
            assert_ne!(map.get(robot), Some(Cell::Obstacle));
            let far = robot.1 + 2 < 12;
            if far
                && live
                    .dstar
                    .path
                    .iter()
                    .any(|&p| map.get(p) == Some(Cell::Obstacle))
            {
                // Out of sensor range the wall is unknown: the plan crosses it.
                saw_it_late = true;
            }
            if robot == (5, 23) {
                break;
            }
        }
        assert!(saw_it_late);
        assert_eq!(live.robot.cell, Some((5, 23)), "{}", live.status);
        assert!(live.status.starts_with("arrived"), "{}", live.status);
        assert!(!live.busy());
    }

    fn case(name: &str) -> Map {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("maps")
            .join(name);
        tomstar::io::read_map(&path, Default::default()).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Frames (10 ms apart, in real time: TOM computes on its worker) until
    /// TOM's job has ended.
    fn until_tom_settles(live: &mut Live, map: &Map, t: &mut Instant) {
        for _ in 0..12_000 {
            if !live.tom_running() && !live.busy() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
            *t += Duration::from_millis(10);
            live.update(map, *t);
        }
        panic!("TOM did not finish: {}", live.tom.status);
    }

    /// Live mode switched on over `map`, its first plans (TOM's too) done.
    fn settled_live(map: &Map) -> (Live, Instant) {
        let mut live = Live::default();
        live.set_mode(LiveMode::Live, Corners::Cut, false);
        let mut t = Instant::now();
        live.update(map, t);
        until_tom_settles(&mut live, map, &mut t);
        (live, t)
    }

    fn valid(map: &Map, path: &[Pos]) -> f64 {
        let p = map.problem().unwrap_or_else(|e| panic!("{e}"));
        check_path(&p, path, Connectivity::Eight, Corners::Cut)
            .unwrap_or_else(|e| panic!("invalid path: {e}"))
    }

    #[test]
    fn a_wall_across_the_path_shows_both_detours_and_toms_warm_and_cold_numbers() {
        let map = case("ryu2_multipath.map");
        let (mut live, mut t) = settled_live(&map);
        let before = live.dstar.path.clone();
        assert_eq!(
            live.tom.last.as_ref().map(|s| s.start),
            Some(TomStart::Cold)
        );
        assert!(live.ghost.path.is_empty());
        valid(&map, &live.tom.path);
        // The study's blocked arena: a wall 3 thick across the path's middle.
        let (blocked, _) = tomstar::bench::realmap::block_path(&map, 6)
            .unwrap_or_else(|| panic!("no wall keeps a path open"));
        assert!(
            before
                .iter()
                .any(|&p| blocked.get(p) == Some(Cell::Obstacle))
        );
        live.map_changed(t);
        t += DEBOUNCE;
        live.update(&blocked, t);
        assert_eq!(live.ghost.path, before, "the blocked path is ghosted");
        assert!(live.tom_running());
        assert!(
            live.tom.path.is_empty(),
            "TOM's old path is not shown as current"
        );
        until_tom_settles(&mut live, &blocked, &mut t);
        // D* Lite's detour: valid and optimal.
        let d = valid(&blocked, &live.dstar.path);
        assert!((d - optimum(&blocked).unwrap_or(0.0)).abs() < 1e-9);
        assert!(d > live.ghost.length.unwrap_or(f64::INFINITY) - 1e-9);
        // TOM's detour: valid (start to goal, free cells, legal steps), warm,
        // with the cold start on the same map beside it.
        let tl = valid(&blocked, &live.tom.path);
        let warm = live
            .tom
            .last
            .clone()
            .unwrap_or_else(|| panic!("no TOM result"));
        assert_eq!(warm.start, TomStart::Warm);
        assert!((warm.length.unwrap_or(0.0) - tl).abs() < 1e-9);
        assert!(tl >= d - 1e-9, "TOM is never shorter than the optimum");
        let cold = live
            .tom
            .cold
            .clone()
            .unwrap_or_else(|| panic!("no cold start"));
        assert_eq!(cold.start, TomStart::Cold);
        assert!(warm.iterations > 0 && cold.iterations > 0);
        assert!(warm.time_ms > 0.0 && cold.time_ms > 0.0);
        assert!(
            live.tom
                .status
                .starts_with("TOM warm from its last field: length"),
            "{}",
            live.tom.status
        );
        assert!(
            live.tom.status.contains("cold start on the same map"),
            "{}",
            live.tom.status
        );
        assert_eq!(live.tom.history, vec![(warm.clone(), Some(cold.clone()))]);
        // TOM switched off: its path is hidden; on again: it plans at once (warm).
        live.config.tom = false;
        live.update(&blocked, t);
        assert!(live.tom.path.is_empty() && !live.tom_running());
        live.config.tom = true;
        live.update(&blocked, t);
        assert!(live.tom_running());
        until_tom_settles(&mut live, &blocked, &mut t);
        assert!(valid(&blocked, &live.tom.path) >= d - 1e-9);
        assert_eq!(live.tom.history.len(), 2);
        // The legend names both detours with their lengths.
        let o = crate::app::ui::live::Overlay::of(&live).unwrap_or_else(|| panic!("no overlay"));
        let texts: Vec<_> = o.legend.iter().map(|l| l.text.as_str()).collect();
        assert_eq!(texts.len(), 3, "{texts:?}");
        assert!(texts[0].starts_with("before the change: "), "{texts:?}");
        assert!(texts[1].contains(&format!("detour: {d:.3}")), "{texts:?}");
        assert!(
            texts[2].contains(&format!("TOM detour: {tl:.3}")),
            "{texts:?}"
        );
    }

    #[test]
    fn a_newer_change_cancels_the_running_tom_job() {
        // 240x240: TOM's plan takes long enough to be overtaken.
        let mut map = case("ryu2_refined_240.map");
        let mut live = Live::default();
        live.set_mode(LiveMode::Live, Corners::Cut, false);
        let mut t = Instant::now();
        live.update(&map, t);
        let first = live.tom_control().unwrap_or_else(|| panic!("no TOM job"));
        assert!(!first.is_cancelled());
        // A change at once: the first job is superseded and cancelled.
        let mid = live.dstar.path[live.dstar.path.len() / 2];
        map.set(mid, Cell::Obstacle);
        live.map_changed(t);
        t += DEBOUNCE;
        live.update(&map, t);
        assert!(first.is_cancelled());
        assert_eq!((live.tom.jobs, live.tom.superseded), (2, 1));
        let second = live.tom_control().unwrap_or_else(|| panic!("no TOM job"));
        assert!(!second.is_cancelled());
        // Switching Live off drops the second one too.
        live.set_mode(LiveMode::Off, Corners::Cut, false);
        assert!(second.is_cancelled());
        assert!(!live.tom_running());
    }

    #[test]
    fn stopovers_are_legs_for_both_planners_and_drive_visits_them_in_order() {
        let mut map = Map::reset(12, 12);
        map.set((0, 11), Cell::Stopover);
        map.set((11, 0), Cell::Stopover);
        let problem = map.problem().unwrap_or_else(|e| panic!("{e}"));
        // Without Stop Over the stops are ignored.
        let mut live = Live::default();
        live.set_mode(LiveMode::Live, Corners::Cut, false);
        let mut t = Instant::now();
        live.update(&map, t);
        assert!(
            (live
                .dstar
                .last
                .as_ref()
                .and_then(|l| l.length)
                .unwrap_or(0.0)
                - 11.0 * 2f64.sqrt())
            .abs()
                < 1e-9
        );
        until_tom_settles(&mut live, &map, &mut t);
        live.set_mode(LiveMode::Live, Corners::Cut, true);
        live.update(&map, t);
        until_tom_settles(&mut live, &map, &mut t);
        let check = |path: &[Pos]| {
            check_path(&problem, path, Connectivity::Eight, Corners::Cut)
                .unwrap_or_else(|e| panic!("{e}"))
        };
        // (0, 0) -> one corner (11) -> the other (diagonally, 11 sqrt 2) -> (11, 11) (11).
        let tour = 22.0 + 11.0 * 2f64.sqrt();
        assert!((check(&live.dstar.path) - tour).abs() < 1e-9);
        assert!(check(&live.tom.path) >= tour - 1e-9);
        // Drive visits the stops in the leg order, then arrives.
        let mut live = Live {
            config: LiveConfig {
                tom: false,
                // Under a cell a frame: every cell it passes is seen below.
                speed: 10.0,
                ..LiveConfig::default()
            },
            ..Live::default()
        };
        live.set_mode(LiveMode::Drive, Corners::Cut, true);
        live.update(&map, t);
        let order = live.dstar.path.clone();
        let first_stop = order.iter().position(|p| problem.stops.contains(p));
        let mut visited = Vec::new();
        for _ in 0..2000 {
            t += Duration::from_millis(50);
            live.update(&map, t);
            if let Some(r) = live.robot.cell
                && problem.stops.contains(&r)
                && !visited.contains(&r)
            {
                visited.push(r);
            }
            if live.robot.cell == Some(problem.goal) {
                break;
            }
        }
        assert_eq!(
            visited.len(),
            2,
            "{visited:?} {:?} {} {:?}",
            live.robot.cell,
            live.status,
            live.dstar.path
        );
        assert_eq!(first_stop.map(|k| order[k]), Some(visited[0]));
        assert!(live.status.starts_with("arrived"), "{}", live.status);
    }

    #[test]
    fn with_a_clearance_the_cleared_zone_follows_the_paint_for_both_planners() {
        let mut map = Map::reset(12, 12);
        let terrain = tomstar::terrain::Terrain {
            clearance: 1.0,
            ..Default::default()
        };
        map.set_terrain(terrain).unwrap_or_else(|e| panic!("{e}"));
        let (mut live, mut t) = settled_live(&map);
        let before = live.dstar.path.clone();
        // A wall down column 6, open at the bottom: the robot keeps a cell
        // away from it (columns 5 and 7 are cleared).
        for r in 0..9 {
            map.set((r, 6), Cell::Obstacle);
        }
        live.map_changed(t);
        t += DEBOUNCE;
        live.update(&map, t);
        assert_eq!(live.ghost.path, before);
        until_tom_settles(&mut live, &map, &mut t);
        let grid = Grid::new(&map, Connectivity::Eight, Corners::Cut);
        assert!(!grid.is_passable((4, 5)) && !grid.is_passable((4, 7)));
        let d = valid(&map, &live.dstar.path);
        let want = grid.shortest((0, 0), (11, 11)).map(|(_, l)| l);
        assert!((d - want.unwrap_or(0.0)).abs() < 1e-9);
        let tl = valid(&map, &live.tom.path);
        assert!(tl >= d - 1e-9);
        assert!(
            live.status.starts_with("D* Lite: length"),
            "{}",
            live.status
        );
    }

    /// The pace of a stroke in the README's figures: the pointer crosses a
    /// cell a frame, at 60 frames a second.
    const STROKE_FRAME: Duration = Duration::from_millis(16);

    /// How often the window redraws while Live waits to repair (no pointer
    /// moving): `root_ui`'s repaint while [`Live::busy`].
    const IDLE_FRAME: Duration = Duration::from_millis(30);

    /// Polls TOM's worker with the clock held at `t` until its job has ended:
    /// TOM keeps up with the editor, so that every job runs to its end and
    /// the next starts warm from its field (each figure then the same on
    /// every run, whatever the machine's speed).
    fn tom_keeps_up(live: &mut Live, map: &Map, t: Instant) {
        for _ in 0..120_000 {
            if !live.tom_running() {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
            live.update(map, t);
        }
        panic!("TOM did not finish: {}", live.tom.status);
    }

    /// One of the window's frames at `t`, as `TomstarApp::live_frame` runs
    /// it: the cells the editor painted since the last frame tell Live the
    /// map changed, then Live updates; TOM keeps up.
    fn frame(live: &mut Live, editor: &mut crate::app::editor::Editor, t: Instant) {
        if !editor.changed.is_empty() {
            live.map_changed(t);
        }
        editor.changed.clear();
        live.update(&editor.map, t);
        tom_keeps_up(live, &editor.map, t);
    }

    /// A wall painted with the 1-cell obstacle brush from `cells[0]` to its
    /// last cell, as the editor paints it (`Editor::begin_stroke`, then
    /// `stroke_to` each cell), a cell a frame ([`STROKE_FRAME`] apart); in
    /// Live mode, then frames [`IDLE_FRAME`] apart until the last repair.
    fn stroke(
        live: &mut Live,
        editor: &mut crate::app::editor::Editor,
        cells: &[Pos],
        t: &mut Instant,
    ) {
        let Some((&first, rest)) = cells.split_first() else {
            return;
        };
        editor.begin_stroke(first, Cell::Obstacle, 1);
        frame(live, editor, *t);
        for &c in rest {
            *t += STROKE_FRAME;
            editor.stroke_to(c);
            frame(live, editor, *t);
        }
        editor.end_stroke();
        while live.config.mode == LiveMode::Live && live.dstar.pending.is_some() {
            *t += IDLE_FRAME;
            frame(live, editor, *t);
        }
    }

    /// What a row of the README's table "Live and Drive: which detour each
    /// planner finds" says, lengths with 3 decimals as it prints them.
    #[derive(Debug, PartialEq)]
    struct Detours {
        /// D* Lite's last repair: expanded, length.
        dstar: (u64, String),
        /// A* from scratch on the same map: expanded.
        astar: u64,
        /// TOM's warm re-plan after that repair: iterations, length.
        warm: (u64, String),
        /// The cold start timed after it on the same map.
        cold: (u64, String),
    }

    impl Detours {
        /// What Live shows after its last repair and TOM's job for it.
        fn of(live: &Live) -> Detours {
            let len = |l: Option<f64>| l.map_or("no path".into(), |l| format!("{l:.3}"));
            let repair = live.dstar.last.as_ref();
            let tom = |s: Option<&TomStat>, start: TomStart| {
                let s = s.unwrap_or_else(|| panic!("no TOM result: {}", live.tom.status));
                assert_eq!(s.start, start, "{}", live.tom.status);
                (s.iterations, len(s.length))
            };
            Detours {
                dstar: (
                    repair.map_or(0, |r| r.expanded),
                    len(repair.and_then(|r| r.length)),
                ),
                astar: live.dstar.scratch.as_ref().map_or(0, |s| s.expanded),
                warm: tom(live.tom.last.as_ref(), TomStart::Warm),
                cold: tom(live.tom.cold.as_ref(), TomStart::Cold),
            }
        }

        /// The README's row that starts with `| {first} |`.
        fn in_readme(first: &str) -> Detours {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
            let readme = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{e}"));
            let head = format!("| {first} |");
            let line = readme
                .lines()
                .find(|l| l.starts_with(&head))
                .unwrap_or_else(|| panic!("no README row {head}"));
            let cells: Vec<&str> = line.trim_matches('|').split(" | ").collect();
            assert_eq!(cells.len(), 4, "{line}");
            // "4 942 expanded": digits grouped by spaces, before a marker.
            let number_before = |s: &str, marker: &str| -> u64 {
                let at = s
                    .find(marker)
                    .unwrap_or_else(|| panic!("no {marker:?} in {s:?}"));
                let digits: String = s[..at]
                    .chars()
                    .rev()
                    .take_while(|c| c.is_ascii_digit() || *c == ' ')
                    .filter(char::is_ascii_digit)
                    .collect::<Vec<_>>()
                    .into_iter()
                    .rev()
                    .collect();
                digits
                    .parse()
                    .unwrap_or_else(|e| panic!("{e}: {marker:?} in {s:?}"))
            };
            // The length is the cell's last figure ("177.971 from the robot").
            let last_length = |s: &str| -> String {
                let tail = s.rsplit(", ").next().unwrap_or(s);
                tail.split(' ').next().unwrap_or(tail).to_string()
            };
            // TOM's iterations lead its cell ("55 (the window: 42), 68-92 ms, ...").
            let tom = |s: &str| {
                let digits: String = s
                    .chars()
                    .take_while(|c| c.is_ascii_digit() || *c == ' ')
                    .filter(char::is_ascii_digit)
                    .collect();
                let iterations = digits.parse().unwrap_or_else(|e| panic!("{e}: {s:?}"));
                (iterations, last_length(s))
            };
            Detours {
                dstar: (number_before(cells[1], " expanded"), last_length(cells[1])),
                astar: {
                    let at = cells[1]
                        .find("(A*: ")
                        .unwrap_or_else(|| panic!("no A* in {line}"));
                    number_before(&cells[1][at..], ",")
                },
                warm: tom(cells[2]),
                cold: tom(cells[3]),
            }
        }
    }

    /// Live over `map` with its first plans done, a wall painted across the
    /// path in one stroke (`cells`, in stroke order): what the table shows.
    fn live_after_a_stroke(map: Map, cells: &[Pos]) -> Detours {
        let (mut live, mut t) = settled_live(&map);
        let before = live.dstar.path.clone();
        let mut editor = crate::app::editor::Editor::new(map, true);
        stroke(&mut live, &mut editor, cells, &mut t);
        assert!(
            before
                .iter()
                .any(|&p| editor.map.get(p) == Some(Cell::Obstacle)),
            "the wall crosses the path"
        );
        assert_eq!(live.ghost.path, before, "the blocked path is ghosted");
        let d = valid(&editor.map, &live.dstar.path);
        assert!((d - optimum(&editor.map).unwrap_or(0.0)).abs() < 1e-9);
        valid(&editor.map, &live.tom.path);
        Detours::of(&live)
    }

    fn row(r: usize, cols: std::ops::RangeInclusive<usize>) -> Vec<Pos> {
        cols.map(|c| (r, c)).collect()
    }

    /// The README's table of Live's detours on case 2 gives what Live gives
    /// for that stroke: D* Lite's repair and A*'s expansions, TOM's warm and
    /// cold iterations, every length.
    #[test]
    fn the_readme_gives_lives_detours_around_a_wall_across_case_2() {
        let got = live_after_a_stroke(case("ryu2_multipath.map"), &row(20, 0..=9));
        eprintln!("{got:?}");
        assert_eq!(got, Detours::in_readme("case 2, 40x40, row 20 cols 0-9"));
    }

    /// The same on case 2 refined to 240x240, a wall across its left
    /// channel (row 120, columns 0-59): there TOM's warm detour is the
    /// optimum and its cold one longer, as the README says.
    #[test]
    fn the_readme_gives_lives_detours_around_a_wall_across_the_240x240_map() {
        let got = live_after_a_stroke(case("ryu2_refined_240.map"), &row(120, 0..=59));
        eprintln!("{got:?}");
        assert_eq!(
            got,
            Detours::in_readme("case 2 refined 240x240, row 120 cols 0-59")
        );
    }

    /// The table's Drive row: on the 240x240 map with the Live row's wall
    /// (row 120, columns 0-59) the robot sets off, a second wall is painted
    /// across its path ahead of it, and it drives (frames [`IDLE_FRAME`]
    /// apart, the window's pace while a robot drives) until it arrives. The
    /// robot outpaces TOM, as in the window: each sighting of more wall
    /// supersedes the running job, so the last one re-plans warm from the
    /// field of the first plan. The row gives the last repair, when the robot
    /// last saw more of the wall, and TOM's re-plan from its cell then.
    #[test]
    fn the_readme_gives_drives_detours_around_a_wall_seen_from_the_robot() {
        let mut map = case("ryu2_refined_240.map");
        for p in row(120, 0..=59) {
            map.paint(p, Cell::Obstacle);
        }
        let problem = map.problem().unwrap_or_else(|e| panic!("{e}"));
        let mut live = Live::default();
        live.set_mode(LiveMode::Drive, Corners::Cut, false);
        let mut t = Instant::now();
        let mut editor = crate::app::editor::Editor::new(map, true);
        frame(&mut live, &mut editor, t);
        assert_eq!(live.robot.cell, Some(problem.start));
        let wall = row(150, 60..=119);
        assert!(
            live.dstar.path.iter().any(|p| wall.contains(p)),
            "the wall crosses the robot's path"
        );
        stroke(&mut live, &mut editor, &wall, &mut t);
        let (repairs, first_plan) = (live.dstar.repairs, live.tom.last.clone());
        assert_eq!(first_plan.as_ref().map(|s| s.start), Some(TomStart::Cold));
        for _ in 0..100_000 {
            if live.status.starts_with("arrived") {
                break;
            }
            // The frame without waiting for TOM: the robot drives on.
            t += IDLE_FRAME;
            let jobs = live.tom.jobs;
            live.update(&editor.map, t);
            if live.tom.jobs > jobs {
                assert_eq!(
                    live.tom.last, first_plan,
                    "a re-plan finished before the robot saw more of the wall (a stalled test thread?)"
                );
            }
            let robot = live.robot.cell.unwrap_or_else(|| panic!("no robot"));
            assert_ne!(editor.map.get(robot), Some(Cell::Obstacle));
        }
        assert_eq!(live.robot.cell, Some(problem.goal), "{}", live.status);
        assert!(live.dstar.repairs > repairs, "it saw the wall");
        assert!(live.tom.superseded > 0);
        tom_keeps_up(&mut live, &editor.map, t);
        assert_eq!(live.tom.history.len(), 1, "one re-plan finished");
        let got = Detours::of(&live);
        eprintln!("{got:?} after {} plans", live.dstar.repairs);
        assert_eq!(
            got,
            Detours::in_readme(
                "the same 240x240 in Drive, a wall at row 150 cols 60-119, seen from the robot"
            )
        );
    }
}
