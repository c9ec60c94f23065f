//! Re-planning as the map changes: a [`Replanner`] keeps one D* Lite search
//! ([`super::dstar`]) of a problem, applies batches of cell edits, repairs the
//! path, and can plan the same map with A* from scratch for comparison. The
//! CLI's `replan` command, the benchmark and the editor's Live mode use it.
//!
//! ```
//! use tomstar::map::{Cell, Map};
//! use tomstar::planner::grid::{Connectivity, Corners};
//! use tomstar::planner::replan::Replanner;
//!
//! let mut map = Map::new(5, 7);
//! map.set((2, 0), Cell::Start);
//! map.set((2, 6), Cell::Goal);
//! let mut r = Replanner::new(&map.problem()?, Connectivity::Eight, Corners::NoCut)?;
//! assert_eq!(r.plan().length, Some(6.0));
//! // A wall across column 3, open at the bottom row.
//! let wall: Vec<_> = (0..4).map(|row| ((row, 3), false)).collect();
//! r.apply(&wall)?;
//! let repaired = r.plan();
//! let scratch = r.scratch();
//! assert_eq!(repaired.length.map(|l| (l * 1e9).round()), scratch.length.map(|l| (l * 1e9).round()));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::astar::{self, Step};
use super::dstar::{DStarError, DStarLite};
use super::grid::{Connectivity, Corners, Grid};
use crate::io::edits::Edit;
use crate::map::{Pos, Problem};
use crate::table::{Column, Value};
use std::time::Instant;
use thiserror::Error;

/// Why re-planning could not start or go on.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ReplanError {
    /// Stopovers are not re-planned.
    #[error(
        "the map has {0} stopover(s): replan plans start to goal only (remove the stopovers, or plan them with `tomstar plan`)"
    )]
    Stopovers(usize),
    /// A robot's clearance or inflation would have to be recomputed around
    /// every edited cell; re-planning keeps per-cell costs only.
    #[error(
        "the map's terrain has a clearance or an inflation: replan plans on per-cell costs only (an edit would change the cells around it)"
    )]
    Clearance,
    /// D* Lite refused a cell.
    #[error(transparent)]
    Cell(#[from] DStarError),
}

/// What one plan or repair found and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Repair {
    /// Whether a path connects the start and the goal.
    pub found: bool,
    /// Its geometric length (cells; 1 per straight step, sqrt 2 per diagonal).
    pub length: Option<f64>,
    /// Its cost: what D* Lite minimises (a step: its length times the mean of
    /// its two cells' costs); the length on uniform ground.
    pub cost: Option<f64>,
    /// The path, start first (empty when none).
    pub path: Vec<Pos>,
    /// Cells D* Lite expanded for this plan or repair.
    pub expanded: u64,
    /// Time of the repair: applying the edits, the search, reading the path (ms).
    pub time_ms: f64,
}

/// A* from scratch on the same map, for comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Scratch {
    /// Its geometric length, if found.
    pub length: Option<f64>,
    /// Its cost, if found (the length on uniform ground).
    pub cost: Option<f64>,
    /// Cells A* expanded.
    pub expanded: u64,
    /// The search's time (ms).
    pub time_ms: f64,
}

/// One D* Lite search of a problem, kept up to date as cells change.
#[derive(Debug, Clone)]
pub struct Replanner {
    planner: DStarLite,
    /// The same grid for the A* comparison, edited alongside.
    scratch_grid: Grid,
    /// Time spent applying edits since the last plan (ms).
    pending_ms: f64,
}

impl Replanner {
    /// A re-planner for a problem without stopovers, under these move rules.
    pub fn new(
        problem: &Problem,
        connectivity: Connectivity,
        corners: Corners,
    ) -> Result<Replanner, ReplanError> {
        if !problem.stops.is_empty() {
            return Err(ReplanError::Stopovers(problem.stops.len()));
        }
        let terrain = problem.map.terrain();
        if terrain.clearance > 0.0 || terrain.inflation.is_some() {
            return Err(ReplanError::Clearance);
        }
        let grid = Grid::new(&problem.map, connectivity, corners);
        Ok(Replanner {
            planner: DStarLite::new(grid.clone(), problem.start, problem.goal)?,
            scratch_grid: grid,
            pending_ms: 0.0,
        })
    }

    /// The D* Lite search.
    pub fn planner(&self) -> &DStarLite {
        &self.planner
    }

    /// Changes cells at once (`(cell, passable)`); the next [`Replanner::plan`]
    /// repairs the path. A refused batch (a cell outside, or blocking the start
    /// or goal) changes nothing.
    pub fn apply(&mut self, cells: &[(Pos, bool)]) -> Result<(), ReplanError> {
        let t0 = Instant::now();
        self.planner.update_cells(cells)?;
        for &(pos, passable) in cells {
            self.scratch_grid.set_passable(pos, passable);
        }
        self.pending_ms += t0.elapsed().as_secs_f64() * 1e3;
        Ok(())
    }

    /// Moves the start (a robot drove there); the next plan starts from it.
    pub fn move_start(&mut self, pos: Pos) -> Result<(), ReplanError> {
        Ok(self.planner.move_start(pos)?)
    }

    /// Plans (the first time) or repairs the path after the edits applied since.
    pub fn plan(&mut self) -> Repair {
        let t0 = Instant::now();
        let expanded = self.planner.compute();
        let path = self.planner.path();
        let time_ms = self.pending_ms + t0.elapsed().as_secs_f64() * 1e3;
        self.pending_ms = 0.0;
        let (path, cost) = match path {
            Some((p, c)) => (p, Some(c)),
            None => (Vec::new(), None),
        };
        Repair {
            found: cost.is_some(),
            length: cost.map(|_| super::grid::path_length(&path)),
            cost,
            path,
            expanded,
            time_ms,
        }
    }

    /// A* (octile, or Manhattan 4-connected) from scratch on the current map,
    /// from the current start; only the search is timed.
    pub fn scratch(&self) -> Scratch {
        let grid = &self.scratch_grid;
        let (s, g) = (
            grid.index(self.planner.start()),
            grid.index(self.planner.goal()),
        );
        astar::with_state(|state| {
            let t0 = Instant::now();
            let mut search = grid.search(state, s, g, grid.heuristic());
            let end = search.finish();
            let found = (end == Step::Found).then(|| search.path()).flatten();
            let time_ms = t0.elapsed().as_secs_f64() * 1e3;
            let cost = found.as_ref().map(|f| f.1);
            let length = found.map(|(cells, _)| {
                let cols = grid.cols();
                let path: Vec<Pos> = cells.iter().map(|&i| (i / cols, i % cols)).collect();
                super::grid::path_length(&path)
            });
            Scratch {
                length,
                cost,
                expanded: search.state().expanded,
                time_ms,
            }
        })
    }
}

/// One step of a re-planning run: the repair and, for comparison, A* from scratch.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// The step (0: the first plan).
    pub step: usize,
    /// What D* Lite found.
    pub repair: Repair,
    /// What A* from scratch found on the same map.
    pub scratch: Scratch,
}

/// Runs an edit file's steps: step 0 plans, then the edits of each step (in
/// increasing step order, as many steps as the file names) are applied
/// together and the path repaired. `on_step` receives every step's report.
pub fn run(
    problem: &Problem,
    edits: &[Edit],
    connectivity: Connectivity,
    corners: Corners,
    mut on_step: impl FnMut(&StepReport),
) -> Result<(), ReplanError> {
    let mut replanner = Replanner::new(problem, connectivity, corners)?;
    let mut steps: Vec<usize> = edits.iter().map(|e| e.step).collect();
    steps.sort_unstable();
    steps.dedup();
    let mut sorted = edits.to_vec();
    sorted.sort_by_key(|e| e.step);
    let mut rest = &sorted[..];
    for step in std::iter::once(0).chain(steps) {
        let n = rest.iter().take_while(|e| e.step == step).count();
        let (now, later) = rest.split_at(n);
        rest = later;
        let cells: Vec<(Pos, bool)> = now.iter().map(|e| (e.pos, !e.obstacle)).collect();
        replanner.apply(&cells)?;
        let repair = replanner.plan();
        let scratch = replanner.scratch();
        on_step(&StepReport {
            step,
            repair,
            scratch,
        });
    }
    Ok(())
}

/// The columns of a re-planning run, one row per step: the one definition the
/// CLI's table and its `--json` lines are rendered from (JSON adds `path`, see
/// [`step_json`]). Lengths in cells, times in ms.
pub const STEP_COLUMNS: [Column<StepReport>; 10] = [
    Column::new("step", "", 0, |r| Value::Count(Some(r.step as u64))),
    Column::new("found", "", 0, |r| Value::Bool(r.repair.found)),
    Column::new("length", "cells", 3, |r| Value::Num(r.repair.length)),
    Column::new("cost", "", 3, |r| Value::Num(r.repair.cost)),
    Column::new("expanded", "cells", 0, |r| {
        Value::Count(Some(r.repair.expanded))
    }),
    Column::new("time_ms", "ms", 3, |r| Value::Num(Some(r.repair.time_ms))),
    Column::new("scratch_length", "cells", 3, |r| {
        Value::Num(r.scratch.length)
    }),
    Column::new("scratch_cost", "", 3, |r| Value::Num(r.scratch.cost)),
    Column::new("scratch_expanded", "cells", 0, |r| {
        Value::Count(Some(r.scratch.expanded))
    }),
    Column::new("scratch_time_ms", "ms", 3, |r| {
        Value::Num(Some(r.scratch.time_ms))
    }),
];

/// One step as a JSON object: the [`STEP_COLUMNS`] and `path` (`[[row, col], ...]`).
pub fn step_json(r: &StepReport) -> serde_json::Value {
    let mut obj: serde_json::Map<String, serde_json::Value> = STEP_COLUMNS
        .iter()
        .map(|c| (c.key.to_string(), c.json_value(r)))
        .collect();
    let path: Vec<[usize; 2]> = r.repair.path.iter().map(|&(a, b)| [a, b]).collect();
    obj.insert("path".into(), serde_json::json!(path));
    serde_json::Value::Object(obj)
}
