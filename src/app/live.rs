//! Live re-planning in the editor, without egui: in **Live** mode the path
//! follows the map as it is painted (D* Lite repairs its search, a little
//! after each change, on the UI thread: a repair takes well under a frame);
//! in **Drive** mode a robot drives along the path at a set speed, sees the
//! cells painted ahead of it only once they come within its sensor radius,
//! and re-plans from its own cell (D* Lite's moving start). Tests drive a
//! [`Live`] directly with a map and a clock.

use std::time::{Duration, Instant};
use tomstar::map::{Map, Pos};
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::replan::{Repair, Replanner, Scratch};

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

/// Largest map Live and Drive run on (500x500): they plan on the UI thread,
/// and D* Lite's first plan expands up to every cell (86-110 ms for the
/// 175 000 cells of the depot map from its far-apart pair, under load 6-7);
/// repairs afterwards take microseconds to a millisecond.
pub const MAX_CELLS: usize = 250_000;

/// The live planner's state.
pub struct Live {
    /// The mode.
    pub mode: LiveMode,
    /// The robot's speed in cells per second (Drive).
    pub speed: f64,
    /// How far the robot sees, in cells (Drive; a square window).
    pub sensor: usize,
    replanner: Option<Replanner>,
    /// Passability as the planner knows it (Drive: as the robot has seen it).
    known: Vec<bool>,
    /// The map's size, start and goal the planner was built for.
    built_for: Option<(usize, usize, Pos, Pos)>,
    rules: (Connectivity, Corners),
    /// The current path, from the start (Live) or the robot (Drive).
    pub path: Vec<Pos>,
    /// The last plan or repair.
    pub last: Option<Repair>,
    /// A* from scratch on the same map, for comparison.
    pub scratch: Option<Scratch>,
    /// The robot's cell (Drive).
    pub robot: Option<Pos>,
    /// How far the robot has gone towards the next cell of the path (cells).
    travelled: f64,
    /// A change is waiting to be planned since then.
    pending: Option<Instant>,
    /// The last frame's time.
    last_frame: Option<Instant>,
    /// Repairs since the mode was switched on.
    pub repairs: usize,
    /// What the status line says.
    pub status: String,
}

impl Default for Live {
    fn default() -> Live {
        Live {
            mode: LiveMode::Off,
            speed: 8.0,
            sensor: 4,
            replanner: None,
            known: Vec::new(),
            built_for: None,
            rules: (Connectivity::Eight, Corners::Cut),
            path: Vec::new(),
            last: None,
            scratch: None,
            robot: None,
            travelled: 0.0,
            pending: None,
            last_frame: None,
            repairs: 0,
            status: String::new(),
        }
    }
}

impl Live {
    /// Switches the mode; the next [`Live::update`] plans afresh on the map.
    pub fn set_mode(&mut self, mode: LiveMode, corners: Corners) {
        if mode == self.mode && (Connectivity::Eight, corners) == self.rules {
            return;
        }
        *self = Live {
            mode,
            speed: self.speed,
            sensor: self.sensor,
            rules: (Connectivity::Eight, corners),
            pending: Some(Instant::now() - DEBOUNCE),
            ..Live::default()
        };
        if mode == LiveMode::Off {
            self.pending = None;
        }
    }

    /// Whether the window must keep redrawing (a robot is driving, or a change
    /// waits for its repair).
    pub fn busy(&self) -> bool {
        match self.mode {
            LiveMode::Off => false,
            LiveMode::Live => self.pending.is_some(),
            LiveMode::Drive => {
                self.pending.is_some() || (self.robot.is_some() && self.path.len() > 1)
            }
        }
    }

    /// The map changed (a stroke, undo, a load): plan again soon.
    pub fn map_changed(&mut self, now: Instant) {
        if self.mode != LiveMode::Off && self.pending.is_none() {
            self.pending = Some(now);
        }
    }

    /// One frame at `now`: plans or repairs when a change has waited
    /// [`DEBOUNCE`]; in Drive mode moves the robot by the time since the last
    /// frame (at most 0.1 s: a stalled window does not teleport it), senses
    /// and re-plans.
    pub fn update(&mut self, map: &Map, now: Instant) {
        let dt = self
            .last_frame
            .map_or(0.0, |t| now.saturating_duration_since(t).as_secs_f64())
            .min(0.1);
        self.last_frame = Some(now);
        if self.mode == LiveMode::Off {
            return;
        }
        let due = self.pending.is_some_and(|t| now >= t + DEBOUNCE);
        if self.mode == LiveMode::Live && due {
            self.pending = None;
            self.sync(map, None);
        }
        if self.mode == LiveMode::Drive {
            if self.replanner.is_none() || due {
                self.pending = None;
                if self.replanner.is_none() {
                    self.sync(map, None);
                } else if self.stale(map) {
                    // A new start or goal (or size): drive again from the start.
                    self.replanner = None;
                    self.sync(map, None);
                }
            }
            self.drive(map, dt);
        }
    }

    /// Whether the planner was built for another size, start or goal.
    fn stale(&self, map: &Map) -> bool {
        let Ok(problem) = map.problem() else {
            return true;
        };
        self.built_for != Some((map.rows(), map.cols(), problem.start, problem.goal))
    }

    /// Brings the planner up to date with `map`: every cell (Live), or only
    /// those within the sensor window around `seen_from` (Drive). Rebuilds it
    /// when the size, start or goal changed.
    fn sync(&mut self, map: &Map, seen_from: Option<Pos>) {
        let problem = match map.problem() {
            Ok(p) => p.without_stops(),
            Err(e) => {
                self.status = format!("{e}: nothing to plan");
                self.replanner = None;
                self.path.clear();
                return;
            }
        };
        if map.rows() * map.cols() > MAX_CELLS {
            self.status = format!(
                "{}x{} is over the {MAX_CELLS} cells Live and Drive plan on",
                map.rows(),
                map.cols()
            );
            self.path.clear();
            return;
        }
        let key = (map.rows(), map.cols(), problem.start, problem.goal);
        if self.replanner.is_none() || self.built_for != Some(key) {
            match Replanner::new(&problem, self.rules.0, self.rules.1) {
                Ok(r) => self.replanner = Some(r),
                Err(e) => {
                    self.status = e.to_string();
                    return;
                }
            }
            self.known = problem.passable();
            self.built_for = Some(key);
            self.robot = (self.mode == LiveMode::Drive).then_some(problem.start);
            self.travelled = 0.0;
            self.repairs = 0;
        } else {
            let cols = map.cols();
            let cells = map.cells();
            let robot = self.robot;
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
                None => (0..cells.len()).for_each(|i| consider(i, &mut self.known)),
                Some((r, c)) => {
                    let s = self.sensor;
                    for row in r.saturating_sub(s)..=(r + s).min(map.rows() - 1) {
                        for col in c.saturating_sub(s)..=(c + s).min(cols - 1) {
                            consider(row * cols + col, &mut self.known);
                        }
                    }
                }
            }
            if edits.is_empty() && self.last.is_some() {
                return;
            }
            let Some(r) = self.replanner.as_mut() else {
                return;
            };
            if let Err(e) = r.apply(&edits) {
                self.status = e.to_string();
                return;
            }
        }
        self.plan();
    }

    /// Plans or repairs, and says what it cost.
    fn plan(&mut self) {
        let Some(r) = self.replanner.as_mut() else {
            return;
        };
        let repair = r.plan();
        let scratch = r.scratch();
        self.repairs += 1;
        self.path = repair.path.clone();
        self.status = match repair.length {
            Some(len) => format!(
                "D* Lite: length {len:.3}, {} expanded in {:.3} ms (A* from scratch: {} expanded, {:.3} ms)",
                repair.expanded, repair.time_ms, scratch.expanded, scratch.time_ms
            ),
            None => format!(
                "D* Lite: no path{} ({} expanded in {:.3} ms)",
                if self.robot.is_some() {
                    " from the robot"
                } else {
                    ""
                },
                repair.expanded,
                repair.time_ms
            ),
        };
        self.last = Some(repair);
        self.scratch = Some(scratch);
    }

    /// Moves the robot along the path by `dt` seconds at its speed; at each
    /// new cell it senses and, if it saw a change, re-plans from there.
    fn drive(&mut self, map: &Map, dt: f64) {
        let Some(mut robot) = self.robot else {
            return;
        };
        self.travelled += self.speed.max(0.0) * dt;
        // Sense before moving too: paint may have appeared since the last frame.
        self.sync(map, Some(robot));
        while self.path.len() > 1 {
            let next = self.path[1];
            let step = if next.0 != robot.0 && next.1 != robot.1 {
                std::f64::consts::SQRT_2
            } else {
                1.0
            };
            if self.travelled < step {
                break;
            }
            self.travelled -= step;
            robot = next;
            self.robot = Some(robot);
            if let Some(r) = self.replanner.as_mut()
                && r.move_start(robot).is_ok()
            {
                self.path.remove(0);
                // Senses at the new cell; re-plans from it only if it saw a change.
                self.sync(map, Some(robot));
            }
        }
        if self.path.len() <= 1 {
            self.travelled = 0.0;
            if self.last.as_ref().is_some_and(|l| l.found) && self.path.len() == 1 {
                self.status = format!("arrived after {} plans", self.repairs);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tomstar::map::Cell;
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
        let mut live = Live::default();
        live.set_mode(LiveMode::Live, Corners::Cut);
        let t0 = Instant::now();
        live.update(&map, t0);
        assert_eq!(live.path.first(), Some(&(0, 0)));
        assert_eq!(live.path.last(), Some(&(9, 9)));
        // A wall down column 5, open at the bottom.
        for r in 0..9 {
            map.set((r, 5), Cell::Obstacle);
        }
        let t1 = t0 + Duration::from_secs(1);
        live.map_changed(t1);
        live.update(&map, t1);
        assert!(live.busy(), "debounced: not yet repaired");
        assert!(live.path.contains(&(5, 5)), "{:?}", live.path);
        live.update(&map, t1 + DEBOUNCE);
        assert!(!live.busy());
        assert!(
            live.path
                .iter()
                .all(|&p| map.get(p) != Some(Cell::Obstacle))
        );
        let len = live.last.as_ref().and_then(|r| r.length);
        assert!((len.unwrap() - optimum(&map).unwrap()).abs() < 1e-9);
        assert_eq!(live.repairs, 2);
        assert!(
            live.status.starts_with("D* Lite: length"),
            "{}",
            live.status
        );
        // Walled off: no path, said so.
        map.set((9, 5), Cell::Obstacle);
        live.map_changed(t1);
        live.update(&map, t1 + 2 * DEBOUNCE);
        assert!(live.path.is_empty());
        assert!(live.status.contains("no path"), "{}", live.status);
    }

    #[test]
    fn drive_sees_a_wall_only_within_the_sensor_and_drives_around_it() {
        let mut map = Map::reset(6, 24);
        let mut live = Live::default();
        live.set_mode(LiveMode::Drive, Corners::Cut);
        live.speed = 10.0;
        live.sensor = 2;
        let mut t = Instant::now();
        live.update(&map, t);
        assert_eq!(live.robot, Some((0, 0)));
        // Painted after the robot set off: a wall across column 12, open at row 5.
        for r in 0..5 {
            map.set((r, 12), Cell::Obstacle);
        }
        live.map_changed(t);
        let mut saw_it_late = false;
        for _ in 0..400 {
            t += Duration::from_millis(100);
            live.update(&map, t);
            let robot = live.robot.unwrap();
            assert_ne!(map.get(robot), Some(Cell::Obstacle));
            let far = robot.1 + 2 < 12;
            if far
                && live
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
        assert_eq!(live.robot, Some((5, 23)), "{}", live.status);
        assert!(live.status.starts_with("arrived"), "{}", live.status);
        assert!(!live.busy());
    }
}
