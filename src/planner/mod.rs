//! Planners and the one interface the GUI, the CLI and the tests all use.
//!
//! [`plan`] takes a validated [`Problem`], a [`PlannerSpec`] and an [`Observer`]
//! and returns a [`PlanResult`]. "No path" is an ordinary result (`found: false`),
//! never an error; errors are cancellation and numerical failure.

pub mod astar;
pub mod check;
pub mod grid;
pub mod heuristic;
pub mod stopover;
pub mod tom;

use crate::map::{Pos, Problem};
use astar::{Search, SearchState, Step};
use grid::{Connectivity, Corners, Moves};
use heuristic::Heuristic;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use thiserror::Error;

/// What an observer tells a running planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep going.
    Continue,
    /// Stop now: the run ends with [`PlanError::Cancelled`].
    Stop,
}

/// Receives progress from a running planner. Every method has a no-op default,
/// and [`NoObserver`] compiles to nothing in the search loop.
pub trait Observer {
    /// How many A* expansions between snapshots; `None` means never.
    fn astar_every(&self) -> Option<u64> {
        None
    }
    /// A snapshot of the search: read its marks (see [`astar::OPEN`],
    /// [`astar::CLOSED`]) with [`astar::SearchState::marks_into`] when drawing.
    fn astar_snapshot(&mut self, _state: &SearchState) -> Flow {
        Flow::Continue
    }
    /// The final A* marks of a search (always called once when snapshots are on).
    fn astar_finished(&mut self, _state: &SearchState) {}
    /// One TOM iteration has finished.
    fn tom_iteration(&mut self, _it: &tom::TomIteration<'_>) -> Flow {
        Flow::Continue
    }
    /// Polled between expensive phases (TOM factorisation and solve).
    fn cancelled(&self) -> bool {
        false
    }
}

/// The observer that watches nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

/// An observer that draws nothing and only asks whether to stop (polled every
/// 4096 A* expansions, every TOM iteration and between TOM phases). A trait
/// object, so that recursive planners instantiate one type.
pub struct CancelOnly<'a>(pub &'a dyn Fn() -> bool);

impl Observer for CancelOnly<'_> {
    fn astar_every(&self) -> Option<u64> {
        Some(4096)
    }
    fn astar_snapshot(&mut self, _: &SearchState) -> Flow {
        if (self.0)() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
    fn tom_iteration(&mut self, _: &tom::TomIteration<'_>) -> Flow {
        if (self.0)() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
    fn cancelled(&self) -> bool {
        (self.0)()
    }
}

/// Why a planner did not return a result.
#[derive(Debug, Error)]
pub enum PlanError {
    /// The observer asked to stop.
    #[error("cancelled")]
    Cancelled,
    /// The numerics failed (factorisation, NaN).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Settings of the A* family.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AStarParams {
    /// The heuristic (Dijkstra = zero).
    pub heuristic: Heuristic,
    /// 8- or 4-connected moves.
    pub connectivity: Connectivity,
    /// The diagonal rule.
    pub corners: Corners,
}

impl Default for AStarParams {
    fn default() -> Self {
        AStarParams {
            heuristic: Heuristic::Octile,
            connectivity: Connectivity::Eight,
            corners: Corners::Cut,
        }
    }
}

/// A planner and its settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PlannerSpec {
    /// A* with a heuristic.
    AStar(AStarParams),
    /// The Topology Optimization Method.
    Tom(tom::TomParams),
}

impl PlannerSpec {
    /// A short label: "A* Diagonal", "TOM".
    pub fn label(&self) -> String {
        match self {
            PlannerSpec::AStar(p) => format!("A* {}", p.heuristic.label()),
            PlannerSpec::Tom(p) => format!("TOM ({})", p.mass.name()),
        }
    }
}

/// One leg of a path: start -> stop, stop -> stop, or stop -> goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Where the leg starts.
    pub from: Pos,
    /// Where it ends.
    pub to: Pos,
    /// Whether the leg was found.
    pub found: bool,
    /// Its length (0 when not found).
    pub length: f64,
    /// Nodes expanded (A*) or iterations (TOM) for the leg.
    pub work: u64,
}

/// Extra numbers a TOM run reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TomReport {
    /// The mass bound used (last one, after any continuation).
    pub mmin: f64,
    /// "seed" or "auto" (or "geodesic").
    pub mass_mode: String,
    /// Final objective (compliance), summed over segments.
    pub objective: f64,
    /// Final volume fraction (mean density), of the last segment.
    pub volume: f64,
    /// Cells with density >= 0.5 that are not on the reported path.
    pub side_cells: usize,
    /// Cells with density >= 0.5 in all.
    pub material_cells: usize,
    /// Time spent per phase, summed over the run.
    pub timing: tom::Timing,
    /// The final density field of the last segment, row-major.
    #[serde(skip)]
    pub density: Vec<f64>,
}

/// What a planner returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    /// "astar" or "tom".
    pub planner: String,
    /// The heuristic's name, for A*.
    pub heuristic: Option<String>,
    /// Whether a complete path start -> stops -> goal was found.
    pub found: bool,
    /// Its length, if found.
    pub length: Option<f64>,
    /// The path's cells, start first (empty when not found).
    pub path: Vec<Pos>,
    /// The legs in visiting order.
    pub segments: Vec<Segment>,
    /// Nodes expanded (A*).
    pub expanded: Option<u64>,
    /// Nodes generated (A*).
    pub generated: Option<u64>,
    /// Study-style iteration count: A* expansions, TOM iterations.
    pub iterations: u64,
    /// Planning time in milliseconds (search only, not parsing).
    pub time_ms: f64,
    /// Whether the result is guaranteed optimal.
    pub admissible: bool,
    /// Why no path was found, or other notes.
    pub message: Option<String>,
    /// TOM's extra numbers.
    pub tom: Option<TomReport>,
}

/// Runs a planner on a validated problem.
pub fn plan<O: Observer + ?Sized>(
    problem: &Problem,
    spec: &PlannerSpec,
    observer: &mut O,
) -> Result<PlanResult, PlanError> {
    match spec {
        PlannerSpec::AStar(p) => plan_astar(problem, p, observer),
        PlannerSpec::Tom(p) => tom::plan_tom(problem, p, observer),
    }
}

/// Shortest distances from `from` to every cell (Dijkstra, full expansion).
pub fn distances_from(
    state: &mut SearchState,
    passable: &[bool],
    moves: &Moves,
    from: usize,
) -> Vec<f64> {
    // An unreachable goal index makes Dijkstra expand everything it can reach.
    let mut s = Search::new(
        state,
        passable,
        moves,
        from,
        usize::MAX,
        Heuristic::Dijkstra,
    );
    s.finish();
    (0..passable.len()).map(|i| s.state().g(i)).collect()
}

/// Picks the visiting order of the stops: the points in visiting order, start
/// first and goal last, or the first stop that cannot be reached.
pub fn visiting_points(
    problem: &Problem,
    passable: &[bool],
    moves: &Moves,
    state: &mut SearchState,
) -> Result<Vec<Pos>, Pos> {
    let map = &problem.map;
    let stops = &problem.stops;
    if stops.len() <= 1 {
        let mut pts = vec![problem.start];
        pts.extend(stops.iter().copied());
        pts.push(problem.goal);
        return Ok(pts);
    }
    let mut points = vec![problem.start];
    points.extend(stops.iter().copied());
    points.push(problem.goal);
    let mut dist = vec![vec![f64::INFINITY; points.len()]; points.len()];
    for (i, &p) in points.iter().enumerate().take(points.len() - 1) {
        let d = distances_from(state, passable, moves, map.index(p));
        for (j, &q) in points.iter().enumerate() {
            dist[i][j] = d[map.index(q)];
            if j < points.len() - 1 {
                dist[j][i] = dist[i][j];
            }
        }
    }
    match stopover::visiting_order(&dist) {
        Some(order) => {
            let mut pts = vec![problem.start];
            pts.extend(order.iter().map(|&i| points[i]));
            pts.push(problem.goal);
            Ok(pts)
        }
        None => {
            let bad = (1..points.len())
                .find(|&j| !dist[0][j].is_finite())
                .unwrap_or(1);
            Err(points[bad])
        }
    }
}

thread_local! {
    /// Search memory kept per thread between runs (repeats, the editor's jobs,
    /// benchmark loops): a new run only resets the cells the last one touched.
    static ASTAR_STATE: std::cell::RefCell<SearchState> = std::cell::RefCell::new(SearchState::default());
}

fn plan_astar<O: Observer + ?Sized>(
    problem: &Problem,
    params: &AStarParams,
    observer: &mut O,
) -> Result<PlanResult, PlanError> {
    ASTAR_STATE.with(|cell| match cell.try_borrow_mut() {
        Ok(mut state) => plan_astar_with(problem, params, observer, &mut state),
        // Re-entered from an observer: use fresh memory.
        Err(_) => plan_astar_with(problem, params, observer, &mut SearchState::default()),
    })
}

fn plan_astar_with<O: Observer + ?Sized>(
    problem: &Problem,
    params: &AStarParams,
    observer: &mut O,
    state: &mut SearchState,
) -> Result<PlanResult, PlanError> {
    let t0 = Instant::now();
    let map = &problem.map;
    let passable = problem.passable();
    let moves = Moves::new(map.rows(), map.cols(), params.connectivity, params.corners);
    let mut result = PlanResult {
        planner: "astar".into(),
        heuristic: Some(params.heuristic.name().into()),
        found: false,
        length: None,
        path: Vec::new(),
        segments: Vec::new(),
        expanded: Some(0),
        generated: Some(0),
        iterations: 0,
        time_ms: 0.0,
        admissible: params.heuristic.admissible(params.connectivity),
        message: None,
        tom: None,
    };
    let points = match visiting_points(problem, &passable, &moves, state) {
        Ok(p) => p,
        Err(bad) => {
            result.message = Some(format!("stopover {bad:?} cannot be reached"));
            result.time_ms = t0.elapsed().as_secs_f64() * 1e3;
            return Ok(result);
        }
    };
    let (mut expanded, mut generated) = (0, 0);
    let mut path: Vec<Pos> = Vec::new();
    let mut length = 0.0;
    let mut all_found = true;
    for leg in points.windows(2) {
        let (a, b) = (map.index(leg[0]), map.index(leg[1]));
        let mut s = Search::new(state, &passable, &moves, a, b, params.heuristic);
        let end = s.run(observer).ok_or(PlanError::Cancelled)?;
        let work = s.state().expanded;
        expanded += work;
        generated += s.state().generated;
        let found = end == Step::Found;
        let mut seg_len = 0.0;
        if let Some((cells, len)) = s.path() {
            seg_len = len;
            length += len;
            let skip = usize::from(!path.is_empty());
            path.extend(cells.iter().skip(skip).map(|&i| map.pos(i)));
        }
        result.segments.push(Segment {
            from: leg[0],
            to: leg[1],
            found,
            length: seg_len,
            work,
        });
        if !found {
            all_found = false;
            result.message = Some(if leg[1] == problem.goal && points.len() == 2 {
                "no path to the goal exists".into()
            } else {
                format!("no path from {:?} to {:?}", leg[0], leg[1])
            });
            break;
        }
    }
    result.found = all_found;
    if all_found {
        result.length = Some(length);
        result.path = path;
    }
    result.expanded = Some(expanded);
    result.generated = Some(generated);
    result.iterations = expanded;
    result.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(result)
}
