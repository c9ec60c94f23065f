//! Re-planning as the map changes: a [`Replanner`] keeps one D* Lite search
//! ([`super::dstar`]) per leg of a problem (start, stopovers, goal), applies
//! batches of cell edits, repairs the path, and can plan the same map with A*
//! from scratch, leg by leg, for comparison. The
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
use super::legs;
use crate::io::edits::Edit;
use crate::map::{Pos, Problem};
use crate::table::{Column, Value};
use std::time::Instant;
use thiserror::Error;

/// Why re-planning could not start or go on.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ReplanError {
    /// D* Lite refused a cell.
    #[error(transparent)]
    Cell(#[from] DStarError),
}

/// What one plan or repair found and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Repair {
    /// Whether a path connects the start, the stopovers (in the leg order)
    /// and the goal.
    pub found: bool,
    /// Its geometric length (cells; 1 per straight step, sqrt 2 per
    /// diagonal), summed over the legs.
    pub length: Option<f64>,
    /// Its cost: what D* Lite minimises (a step: its length times the mean of
    /// its two cells' costs), summed over the legs; the length on uniform ground.
    pub cost: Option<f64>,
    /// The path, start first, the legs joined (empty when a leg has none).
    pub path: Vec<Pos>,
    /// Cells D* Lite expanded for this plan or repair (every leg).
    pub expanded: u64,
    /// Time of the repair: applying the edits, the searches, reading the
    /// path (ms).
    pub time_ms: f64,
    /// Why there is no path (`None` when found), in `plan`'s words.
    pub message: Option<String>,
}

/// A* from scratch on the same map, for comparison (leg by leg, in the same
/// leg order).
#[derive(Debug, Clone, PartialEq)]
pub struct Scratch {
    /// Its geometric length, if every leg was found.
    pub length: Option<f64>,
    /// Its cost, if every leg was found (the length on uniform ground).
    pub cost: Option<f64>,
    /// Cells A* expanded (every leg).
    pub expanded: u64,
    /// The searches' time (ms).
    pub time_ms: f64,
}

/// One D* Lite search per leg of a problem (start, the stopovers in the leg
/// order, goal), kept up to date as cells change.
///
/// The leg order is fixed when the re-planner is built: the order
/// [`legs::visiting_points`] gives on the first map (the one `plan` uses;
/// the stopovers as listed when one of them cannot be reached then). A leg
/// whose end is reached by [`Replanner::move_start`] is done: planning goes
/// on from the next one.
#[derive(Debug, Clone)]
pub struct Replanner {
    /// One search per leg, in the leg order.
    legs: Vec<DStarLite>,
    /// With a clearance or inflation: the map, whose terrain's field (the
    /// cleared cells, the inflated costs) is recomputed after every batch.
    derived: Option<Derived>,
    /// The first leg not yet driven to its end.
    current: usize,
    /// The same grid for the A* comparison, edited alongside.
    scratch_grid: Grid,
    /// Time spent applying edits since the last plan (ms).
    pending_ms: f64,
}

impl Replanner {
    /// A re-planner for a problem (with or without stopovers), under these
    /// move rules.
    pub fn new(
        problem: &Problem,
        connectivity: Connectivity,
        corners: Corners,
    ) -> Result<Replanner, ReplanError> {
        let terrain = problem.map.terrain();
        let mut all = vec![problem.start];
        all.extend(problem.stops.iter().copied());
        all.push(problem.goal);
        let (grid, derived, bounds) = if terrain.clearance > 0.0 || terrain.inflation.is_some() {
            let d = Derived::new(problem.map.clone(), &all);
            let grid = d.grid(connectivity, corners);
            // Costs only grow above the ground's (inflation adds, >= 0), up to
            // the ground's dearest plus the inflation's peak.
            let n = problem.rows() * problem.cols();
            let ground = (0..n).map(|i| terrain.cost(i));
            let (lo, hi) = ground.fold((f64::INFINITY, 1.0f64), |(a, b), c| (a.min(c), b.max(c)));
            let peak = terrain
                .inflation
                .map_or(0.0, |_| crate::terrain::INFLATION_PEAK);
            (grid, Some(d), Some((lo.max(1.0), hi + peak)))
        } else {
            (Grid::new(&problem.map, connectivity, corners), None, None)
        };
        let points = legs::visiting_points(problem, &grid).unwrap_or(all);
        let legs = points
            .windows(2)
            .map(|w| match bounds {
                Some((lo, hi)) => DStarLite::with_bounds(grid.clone(), w[0], w[1], lo, hi),
                None => DStarLite::new(grid.clone(), w[0], w[1]),
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Replanner {
            legs,
            derived,
            current: 0,
            scratch_grid: grid,
            pending_ms: 0.0,
        })
    }

    /// A point still to visit that the robot's clearance blocks (then no
    /// path exists, as `plan` says).
    pub fn cleared_point(&self) -> Option<Pos> {
        let d = self.derived.as_ref()?;
        self.points().into_iter().find(|&p| d.blocked(p))
    }

    /// The searches of the legs not yet driven, in the leg order.
    pub fn legs(&self) -> &[DStarLite] {
        &self.legs[self.current..]
    }

    /// The points still to go through: the current start, then the end of
    /// every leg not yet driven (the goal last).
    pub fn points(&self) -> Vec<Pos> {
        let mut points = vec![self.start()];
        points.extend(self.legs().iter().map(DStarLite::goal));
        points
    }

    /// The current start (a robot's cell once it moved).
    pub fn start(&self) -> Pos {
        self.legs[self.current].start()
    }

    /// Changes cells at once (`(cell, passable)`); the next [`Replanner::plan`]
    /// repairs the path. A refused batch (a cell outside, or blocking the
    /// start, a stopover or the goal) changes nothing.
    pub fn apply(&mut self, cells: &[(Pos, bool)]) -> Result<(), ReplanError> {
        let t0 = Instant::now();
        // Checked for every leg first, so that a refused batch changes no leg.
        let (rows, cols) = (self.scratch_grid.rows(), self.scratch_grid.cols());
        let points = self.points();
        for &(pos, passable) in cells {
            if pos.0 >= rows || pos.1 >= cols {
                return Err(DStarError::Outside { pos, rows, cols }.into());
            }
            if let Some(k) = points.iter().position(|&p| p == pos)
                && !passable
            {
                let what = match k {
                    0 => "start",
                    k if k + 1 == points.len() => "goal",
                    _ => "stopover",
                };
                return Err(DStarError::Endpoint { pos, what }.into());
            }
        }
        let Some(d) = self.derived.as_mut() else {
            for leg in &mut self.legs[self.current..] {
                leg.update_cells(cells)?;
            }
            for &(pos, passable) in cells {
                self.scratch_grid.set_passable(pos, passable);
            }
            self.pending_ms += t0.elapsed().as_secs_f64() * 1e3;
            return Ok(());
        };
        // The cells edited change the cleared zone and the inflation around
        // them: the field is recomputed (part of the repair's time, as a
        // robot's costmap update is) and its changes handed to every leg.
        let (passable, costs) = d.edit(cells, &points);
        for leg in &mut self.legs[self.current..] {
            leg.update_costs(&costs)?;
            leg.update_cells(&passable)?;
        }
        self.pending_ms += t0.elapsed().as_secs_f64() * 1e3;
        if let Some(d) = self.derived.as_ref() {
            let rules = (
                self.scratch_grid.connectivity(),
                self.scratch_grid.corners(),
            );
            self.scratch_grid = d.grid(rules.0, rules.1);
        }
        Ok(())
    }

    /// Moves the start (a robot drove there); the next plan starts from it.
    /// Reaching the end of the current leg (a stopover) ends it: planning
    /// goes on from the next leg.
    pub fn move_start(&mut self, pos: Pos) -> Result<(), ReplanError> {
        let leg = &mut self.legs[self.current];
        leg.move_start(pos)?;
        if pos == leg.goal() && self.current + 1 < self.legs.len() {
            self.current += 1;
        }
        Ok(())
    }

    /// Plans (the first time) or repairs every leg not yet driven after the
    /// edits applied since, and joins the legs.
    pub fn plan(&mut self) -> Repair {
        let t0 = Instant::now();
        let mut expanded = 0;
        let mut path: Vec<Pos> = Vec::new();
        let mut cost = Some(0.0);
        for leg in &mut self.legs[self.current..] {
            expanded += leg.compute();
            match (leg.path(), cost) {
                (Some((cells, c)), Some(total)) => {
                    let skip = usize::from(!path.is_empty());
                    path.extend(cells.into_iter().skip(skip));
                    cost = Some(total + c);
                }
                _ => cost = None,
            }
        }
        let cleared = self.cleared_point();
        if cleared.is_some() {
            cost = None;
        }
        let points = self.points();
        let message = match cleared {
            _ if cost.is_some() => None,
            Some(p) => Some(format!(
                "the {} {p:?} is within the robot's clearance of an obstacle",
                if p == points[0] {
                    "start"
                } else if Some(&p) == points.last() {
                    "goal"
                } else {
                    "stopover"
                }
            )),
            None => Some(if points.len() > 2 {
                "no free path connects start, stopovers and goal".to_string()
            } else {
                "no free path connects start and goal".to_string()
            }),
        };
        let time_ms = self.pending_ms + t0.elapsed().as_secs_f64() * 1e3;
        self.pending_ms = 0.0;
        if cost.is_none() {
            path.clear();
        }
        Repair {
            found: cost.is_some(),
            length: cost.map(|_| super::grid::path_length(&path)),
            cost,
            path,
            expanded,
            time_ms,
            message,
        }
    }

    /// A* (octile, or Manhattan 4-connected) from scratch on the current map,
    /// leg by leg from the current start; only the searches are timed.
    pub fn scratch(&self) -> Scratch {
        let grid = &self.scratch_grid;
        let points = self.points();
        let cleared = self.cleared_point().is_some();
        let mut total = Scratch {
            length: (!cleared).then_some(0.0),
            cost: (!cleared).then_some(0.0),
            expanded: 0,
            time_ms: 0.0,
        };
        if cleared {
            return total;
        }
        for w in points.windows(2) {
            let (s, g) = (grid.index(w[0]), grid.index(w[1]));
            let leg = astar::with_state(|state| {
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
            });
            total.length = total.length.zip(leg.length).map(|(a, b)| a + b);
            total.cost = total.cost.zip(leg.cost).map(|(a, b)| a + b);
            total.expanded += leg.expanded;
            total.time_ms += leg.time_ms;
        }
        total
    }
}

/// The map behind a re-planner on terrain with a clearance or inflation:
/// the cells the clearance blocks and every cell's cost, inflation included,
/// follow the map's obstacles ([`crate::terrain::Terrain::field`]).
#[derive(Debug, Clone)]
struct Derived {
    map: crate::map::Map,
    /// The cells the field blocks (obstacles and the cleared zone).
    blocked: Vec<bool>,
    /// Every cell's cost (1 where the field has none).
    costs: Vec<f32>,
    /// The problem's points: kept passable for the searches (D* Lite cannot
    /// block its ends); one of them cleared means no path.
    points: Vec<Pos>,
}

impl Derived {
    fn new(map: crate::map::Map, points: &[Pos]) -> Derived {
        let field = map.terrain().field(&map);
        let n = map.rows() * map.cols();
        Derived {
            costs: field.costs.unwrap_or_else(|| vec![1.0; n]),
            blocked: field.blocked,
            map,
            points: points.to_vec(),
        }
    }

    fn blocked(&self, p: Pos) -> bool {
        self.blocked[self.map.index(p)]
    }

    /// The searches' grid: the field, the points passable.
    fn grid(&self, connectivity: Connectivity, corners: Corners) -> Grid {
        let mut passable: Vec<bool> = self.blocked.iter().map(|&b| !b).collect();
        for &p in &self.points {
            passable[self.map.index(p)] = true;
        }
        Grid::from_mask_costs(
            self.map.rows(),
            self.map.cols(),
            passable,
            Some(self.costs.clone()),
            connectivity,
            corners,
        )
    }

    /// Applies the edits to the map and returns what changed in the field:
    /// passability (the points still to visit stay passable) and costs.
    #[allow(clippy::type_complexity)]
    fn edit(
        &mut self,
        cells: &[(Pos, bool)],
        points: &[Pos],
    ) -> (Vec<(Pos, bool)>, Vec<(Pos, f32)>) {
        use crate::map::Cell;
        for &(pos, passable) in cells {
            self.map
                .set(pos, if passable { Cell::Free } else { Cell::Obstacle });
        }
        let field = self.map.terrain().field(&self.map);
        let n = self.blocked.len();
        let mut pass = Vec::new();
        let mut cost = Vec::new();
        let old_points = std::mem::replace(&mut self.points, points.to_vec());
        for i in 0..n {
            let pos = self.map.pos(i);
            let before = !self.blocked[i] || old_points.contains(&pos);
            let after = !field.blocked[i] || points.contains(&pos);
            if before != after {
                pass.push((pos, after));
            }
            let c = field.costs.as_ref().map_or(1.0, |c| c[i]);
            if c != self.costs[i] {
                cost.push((pos, c));
                self.costs[i] = c;
            }
        }
        self.blocked = field.blocked;
        (pass, cost)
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

/// The columns of a re-planning run, one row per step, as the CLI's table
/// renders them (its `--json` lines are [`crate::schema::ReplanStep`], which
/// adds `outcome`, `message` and `path`). Lengths in cells, times in ms.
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
