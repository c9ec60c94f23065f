//! The JSON records the CLI prints, one type per kind of record, written
//! once: `plan --json` prints one [`PlanRecord`], `compare --json` an array
//! of them, `replan --json` one [`ReplanStep`] per line, `scen --json` one
//! [`ScenRecord`]. Every key is always present (`null` where it does not
//! apply); the README's key tables are checked against these types, and
//! `tests/suite/cli_schema.rs` checks every command's output against them.

use crate::compare::Row;
use crate::map::{Pos, Problem};
use crate::planner::grid::Connectivity;
use crate::planner::heuristic::Heuristic;
use crate::planner::replan::StepReport;
use crate::planner::tom::{MassMode, Timing};
use crate::planner::{Outcome, PlannerKind, PlannerSpec, Segment};
use crate::world::WorldFrame;
use serde::{Deserialize, Serialize};

/// The map planned on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MapInfo {
    /// The file as given on the command line.
    pub file: String,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
}

/// The conventions, in words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// How a cell is written.
    pub cells: String,
    /// What a length counts.
    pub length: String,
    /// What a cost counts.
    pub cost: String,
    /// Times.
    pub time: String,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            cells: "[row, col], 0-based, row 0 at the top".into(),
            length: "cells: 1 per straight step, sqrt 2 per diagonal".into(),
            cost: "per step its length x the mean of its two cells' costs (= length on uniform ground)"
                .into(),
            time: "ms".into(),
        }
    }
}

/// One planner's result on one problem: `plan --json`'s object, and each
/// row of `compare --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PlanRecord {
    /// The map planned on.
    pub map: MapInfo,
    /// The conventions in words.
    pub units: Units,
    /// The start `[row, col]`.
    pub start: Pos,
    /// The goal.
    pub goal: Pos,
    /// The stopovers, in the map's row-major order.
    pub stops: Vec<Pos>,
    /// The start's centre `[x, y]` in metres in the map's world frame
    /// (`null` when the map has none: only ROS maps do).
    pub start_m: Option<[f64; 2]>,
    /// The goal's, in metres.
    pub goal_m: Option<[f64; 2]>,
    /// The stops' centres, in metres, in the order of `stops`.
    pub stops_m: Option<Vec<[f64; 2]>>,
    /// 8 or 4.
    pub connectivity: u8,
    /// `"cut"` or `"no-cut"`; `null` 4-connected (no diagonals).
    pub corners: Option<String>,
    /// The table's label ("A* Diagonal", "TOM (auto)").
    pub method: String,
    /// `"astar"`, `"tom"`, `"jps"`, `"theta"`, `"hybrid"`.
    pub planner: Option<PlannerKind>,
    /// The heuristic the search used (JPS octile, Theta* Euclidean, the
    /// hybrid's A* octile or Manhattan); `null` for TOM.
    pub heuristic: Option<Heuristic>,
    /// `"found"`, `"no_path"`, `"planner_failed"`.
    pub outcome: Option<Outcome>,
    /// `outcome == "found"`.
    pub found: bool,
    /// Length in cells.
    pub length: Option<f64>,
    /// Cost under the terrain rule.
    pub cost: Option<f64>,
    /// Dijkstra's cost under the row's rules (`compare`; `null` in `plan`).
    pub optimal: Option<f64>,
    /// The excess of the cost over `optimal`, in percent.
    pub gap_pct: Option<f64>,
    /// Nodes expanded.
    pub expanded: Option<u64>,
    /// Nodes pushed.
    pub generated: Option<u64>,
    /// TOM's iterations.
    pub iterations: Option<u64>,
    /// The median time over the runs.
    pub time_ms: f64,
    /// Every run's time.
    pub times_ms: Vec<f64>,
    /// Their mean.
    pub time_mean_ms: f64,
    /// The fastest.
    pub time_min_ms: f64,
    /// The slowest.
    pub time_max_ms: f64,
    /// `[[row, col], ...]` start to goal through the stops; empty when not found.
    pub path: Vec<Pos>,
    /// The path's cell centres `[[x, y], ...]` in metres (`null` without a
    /// world frame).
    pub path_m: Option<Vec<[f64; 2]>>,
    /// The length in metres (`null` without a world frame or a path).
    pub length_m: Option<f64>,
    /// One per leg.
    pub segments: Vec<Segment>,
    /// Whether the length is guaranteed optimal: by the planner (A* with an
    /// admissible heuristic, JPS), or for the hybrid by this run's
    /// certificate (`proven_optimal`).
    pub admissible: bool,
    /// Why there is no path.
    pub message: Option<String>,
    /// TOM's mass bound at the end.
    pub mmin: Option<f64>,
    /// How TOM chose it.
    pub mass_mode: Option<MassMode>,
    /// TOM's final compliance.
    pub objective: Option<f64>,
    /// TOM's final volume fraction.
    pub volume: Option<f64>,
    /// TOM's material off the path.
    pub side_cells: Option<usize>,
    /// TOM's material in all.
    pub material_cells: Option<usize>,
    /// Whether TOM's loop ended by a convergence test on every leg.
    pub converged: Option<bool>,
    /// TOM auto's mass restarts.
    pub rounds: Option<usize>,
    /// TOM's time per phase.
    pub timing: Option<Timing>,
    /// The hybrid's time in TOM.
    pub tom_ms: Option<f64>,
    /// The hybrid's time building corridors.
    pub corridor_ms: Option<f64>,
    /// The hybrid's time in A*.
    pub astar_ms: Option<f64>,
    /// The hybrid's corridor cells.
    pub corridor_cells: Option<usize>,
    /// How often a corridor was widened.
    pub widenings: Option<usize>,
    /// Whether a leg fell back to A* on the whole map.
    pub fallback: Option<bool>,
    /// The factor TOM's copy of the map was coarsened by for the hybrid.
    pub coarsening: Option<usize>,
    /// The coarse copy the hybrid's TOM last ran on.
    pub coarse_copy: Option<crate::planner::hybrid::CoarseCopy>,
    /// Whether the hybrid's path is proven a cheapest one for its order of
    /// stops (every way out of its corridors costs at least as much).
    pub proven_optimal: Option<bool>,
    /// The hybrid's lower bound on the cost of any path for its order of
    /// stops (its own cost when proven optimal).
    pub lower_bound: Option<f64>,
}

/// The heuristic a planner's search uses (`None` for TOM).
pub fn heuristic_of(spec: &PlannerSpec) -> Option<Heuristic> {
    match spec {
        PlannerSpec::AStar(p) => Some(p.heuristic),
        PlannerSpec::Tom(_) => None,
        PlannerSpec::Jps => Some(Heuristic::Octile),
        PlannerSpec::Theta => Some(Heuristic::Euclidean),
        PlannerSpec::Hybrid(p) => Some(match p.connectivity {
            Connectivity::Eight => Heuristic::Octile,
            Connectivity::Four => Heuristic::Manhattan,
        }),
    }
}

impl PlanRecord {
    /// The record of `row` (a planner's runs, see [`Row`]) planned by `spec`
    /// on `problem`, read from `file`.
    pub fn new(
        file: &str,
        problem: &Problem,
        spec: &PlannerSpec,
        row: &Row,
        frame: Option<&WorldFrame>,
    ) -> PlanRecord {
        let (connectivity, corners) = crate::planner::options::reported_rules(spec);
        let r = &row.result;
        let tom = r.tom.as_ref();
        let hybrid = r.hybrid.as_ref();
        // TOM's numbers exist only once a leg has run.
        let ran = tom.filter(|_| !r.segments.is_empty());
        PlanRecord {
            map: MapInfo {
                file: file.to_string(),
                rows: problem.rows(),
                cols: problem.cols(),
            },
            units: Units::default(),
            start: problem.start,
            goal: problem.goal,
            stops: problem.stops.clone(),
            start_m: frame.map(|f| f.cell_to_world(problem.start)),
            goal_m: frame.map(|f| f.cell_to_world(problem.goal)),
            stops_m: frame.map(|f| problem.stops.iter().map(|&p| f.cell_to_world(p)).collect()),
            connectivity: connectivity.neighbours(),
            corners: corners.map(|k| k.name().to_string()),
            method: row.method.clone(),
            planner: Some(r.planner),
            heuristic: heuristic_of(spec),
            outcome: Some(r.outcome),
            found: r.found,
            length: r.length,
            cost: r.cost,
            optimal: row.optimal,
            gap_pct: row.gap().map(|g| g * 100.0),
            expanded: r.expanded,
            generated: r.generated,
            iterations: r.iterations,
            time_ms: row.median_ms(),
            times_ms: row.times_ms.clone(),
            time_mean_ms: row.mean_ms(),
            time_min_ms: row.min_ms(),
            time_max_ms: row.max_ms(),
            path: r.path.clone(),
            path_m: frame.map(|f| r.path.iter().map(|&p| f.cell_to_world(p)).collect()),
            length_m: frame.zip(r.length).map(|(f, l)| f.metres(l)),
            segments: r.segments.clone(),
            admissible: r.admissible,
            message: r.message.clone(),
            mmin: ran.map(|t| t.mmin),
            mass_mode: tom.map(|t| t.mass_mode),
            objective: ran.map(|t| t.objective),
            volume: ran.map(|t| t.volume),
            side_cells: ran.map(|t| t.side_cells),
            material_cells: ran.map(|t| t.material_cells),
            converged: ran.map(|t| t.converged),
            rounds: ran.map(|t| t.rounds),
            timing: tom.map(|t| t.timing),
            tom_ms: hybrid.map(|h| h.tom_ms),
            corridor_ms: hybrid.map(|h| h.corridor_ms),
            astar_ms: hybrid.map(|h| h.astar_ms),
            corridor_cells: hybrid.map(|h| h.corridor_cells),
            widenings: hybrid.map(|h| h.widenings),
            fallback: hybrid.map(|h| h.fallback),
            coarsening: hybrid.map(|h| h.coarsening),
            coarse_copy: hybrid.map(|h| h.coarse_copy),
            proven_optimal: hybrid.map(|h| h.proven_optimal),
            lower_bound: hybrid.map(|h| h.lower_bound),
        }
    }
}

/// One step of `replan --json`: D* Lite's repair beside A* from scratch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ReplanStep {
    /// The step (0: the first plan).
    pub step: usize,
    /// Whether the repair found a path.
    pub found: bool,
    /// `"found"` or `"no_path"` (D* Lite is complete: it never fails where
    /// a path exists).
    pub outcome: Option<Outcome>,
    /// Why there is no path, else `null`.
    pub message: Option<String>,
    /// The repair's geometric length in cells.
    pub length: Option<f64>,
    /// The repair's cost (the length on uniform ground).
    pub cost: Option<f64>,
    /// The repaired path, `[[row, col], ...]`.
    pub path: Vec<Pos>,
    /// Its cell centres in metres (`null` without a world frame).
    pub path_m: Option<Vec<[f64; 2]>>,
    /// Its length in metres (`null` without a world frame or a path).
    pub length_m: Option<f64>,
    /// Cells D* Lite expanded for this step.
    pub expanded: u64,
    /// The repair's time.
    pub time_ms: f64,
    /// A* from scratch: length.
    pub scratch_length: Option<f64>,
    /// A* from scratch: cost.
    pub scratch_cost: Option<f64>,
    /// A* from scratch: cells expanded.
    pub scratch_expanded: u64,
    /// A* from scratch: time.
    pub scratch_time_ms: f64,
}

impl ReplanStep {
    /// The record of one step, in metres too where the map has a frame.
    pub fn new(r: &StepReport, frame: Option<&WorldFrame>) -> Self {
        ReplanStep {
            step: r.step,
            found: r.repair.found,
            outcome: Some(if r.repair.found {
                Outcome::Found
            } else {
                Outcome::NoPath
            }),
            message: r.repair.message.clone(),
            length: r.repair.length,
            cost: r.repair.cost,
            path: r.repair.path.clone(),
            path_m: frame.map(|f| r.repair.path.iter().map(|&p| f.cell_to_world(p)).collect()),
            length_m: frame.zip(r.repair.length).map(|(f, l)| f.metres(l)),
            expanded: r.repair.expanded,
            time_ms: r.repair.time_ms,
            scratch_length: r.scratch.length,
            scratch_cost: r.scratch.cost,
            scratch_expanded: r.scratch.expanded,
            scratch_time_ms: r.scratch.time_ms,
        }
    }
}

/// `scen --json`: a MovingAI scenario run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ScenRecord {
    /// The scenario file.
    pub file: String,
    /// `"astar"` or `"jps"`.
    pub planner: String,
    /// Problems run.
    pub problems: usize,
    /// Problems whose length matched the optimum within 1e-4.
    pub matched: usize,
    /// The others.
    pub mismatched: usize,
    /// Summed search time (each problem timed on its thread).
    pub search_ms: f64,
    /// Wall time of the run.
    pub wall_ms: f64,
    /// Threads used.
    pub jobs: usize,
    /// With `--baseline`: the one-thread wall time over this run's; else `null`.
    pub speedup: Option<f64>,
    /// The summed search time over the wall time (how many searches ran at
    /// once, on average).
    pub search_over_wall: f64,
    /// With `--baseline`: the one-thread run's wall time; else `null`.
    pub wall_one_ms: Option<f64>,
    /// Per-map set-up before the searches.
    pub precompute_ms: f64,
    /// Nodes expanded in all.
    pub expanded: u64,
}

/// The keys of a record type's JSON object, in order (every key is always
/// present): what the README's key tables are checked against.
pub fn keys<T: Serialize + Default>() -> Vec<String> {
    match serde_json::to_value(T::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// One path of `--path-out`: a plan, a compare row, or a replan step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PathOut {
    /// The planner's label ("A* Diagonal"; replan: "D* Lite").
    pub method: String,
    /// The replan step (`null` for plan and compare).
    pub step: Option<usize>,
    /// The waypoints `[[row, col], ...]` (every cell; Theta*: its waypoints).
    pub path: Vec<Pos>,
    /// The waypoints' centres `[[x, y], ...]` in metres (`null` without a
    /// world frame).
    pub path_m: Option<Vec<[f64; 2]>>,
}

impl PathOut {
    /// A path, in metres too where there is a frame.
    pub fn new(
        method: &str,
        step: Option<usize>,
        path: &[Pos],
        frame: Option<&WorldFrame>,
    ) -> PathOut {
        PathOut {
            method: method.to_string(),
            step,
            path: path.to_vec(),
            path_m: frame.map(|f| path.iter().map(|&p| f.cell_to_world(p)).collect()),
        }
    }
}

/// The header of `--path-out`'s CSV.
pub const PATH_CSV_HEADER: &str = "method,step,waypoint,row,col,x_m,y_m";

/// `--path-out`'s bytes: a JSON array of [`PathOut`], or a CSV of one line
/// per waypoint ([`PATH_CSV_HEADER`]; `step`, `x_m`, `y_m` empty where they
/// do not apply), by `json`.
pub fn paths_out(paths: &[PathOut], json: bool) -> Result<Vec<u8>, serde_json::Error> {
    if json {
        let mut v = serde_json::to_vec(paths)?;
        v.push(b'\n');
        return Ok(v);
    }
    let mut s = String::from(PATH_CSV_HEADER);
    s.push('\n');
    for p in paths {
        // A label with a comma or a quote is quoted, as CSV does.
        let method = if p.method.contains([',', '"']) {
            format!("\"{}\"", p.method.replace('"', "\"\""))
        } else {
            p.method.clone()
        };
        let step = p.step.map_or(String::new(), |s| s.to_string());
        for (i, &(r, c)) in p.path.iter().enumerate() {
            let (x, y) = match p.path_m.as_ref().and_then(|m| m.get(i)) {
                Some([x, y]) => (format!("{x}"), format!("{y}")),
                None => (String::new(), String::new()),
            };
            s += &format!("{method},{step},{i},{r},{c},{x},{y}\n");
        }
    }
    Ok(s.into_bytes())
}
