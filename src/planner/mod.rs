//! Planners and the one interface the GUI, the CLI and the tests all use.
//!
//! [`plan`] takes a validated [`Problem`], a [`PlannerSpec`] and an [`Observer`]
//! and returns a [`PlanResult`]. "No path" is an ordinary result (`found: false`),
//! never an error; errors are cancellation and numerical failure.
//!
//! ```
//! use tomstar::map::Map;
//! use tomstar::planner::{plan, NoObserver, PlannerSpec, AStarParams};
//!
//! // The study's file format: one row per line, 0 free, 1 obstacle,
//! // 2 stopover, 3 start, 4 goal.
//! let map = tomstar::io::study::parse(b"3,0,1,0,0\n0,0,1,0,0\n0,0,0,0,4\n")?;
//! let problem = map.problem()?;
//! let result = plan(&problem, &PlannerSpec::AStar(AStarParams::default()), &mut NoObserver)?;
//! assert!(result.found);
//! assert_eq!(result.path.first(), Some(&(0, 0)));
//! assert_eq!(result.path.last(), Some(&(2, 4)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Adding a planner
//!
//! 1. Write it in its own file under `planner/` with one clear public function
//!    for a single start-goal search on a [`grid::Grid`].
//! 2. A search of the A* family (a steppable best-first search) implements
//!    [`search::Expand`] (its step, its memory, its path) and
//!    [`search::Family`] (how a leg starts it, its thread's kept memory);
//!    [`search::SearchLegs`] is then its leg planner, observed, cancelled and
//!    counted like A*'s. Any other planner implements [`legs::LegPlanner`]
//!    for a small struct holding its settings and counters: `plan_leg` plans
//!    one leg, `complete` says whether it finds every existing path, `finish`
//!    adds its own numbers to the result. The driver ([`legs::drive`]) does
//!    the rest: visiting order of the stops, joining legs, failure wording,
//!    timing, the result.
//! 3. Register it here: a variant of [`PlannerKind`] (in [`PlannerKind::ALL`],
//!    with its [`PlannerKind::name`], the JSON `planner` string and the CLI's
//!    name) and of [`PlannerSpec`] (its settings, [`PlannerSpec::of`]'s
//!    defaults), and one arm in [`plan`] that builds the [`grid::Grid`] with
//!    the planner's rules and calls [`legs::drive`]. The matches are
//!    exhaustive: the compiler lists every place that must know it, the
//!    editor's checkbox text among them (`app/ui/controls.rs`).
//! 4. `compare`, the CLI's `--planner`/`--planners` and the editor take it
//!    from the registry; the tests in `tests/suite/cases.rs` check every
//!    planner against an independent Dijkstra and [`check::check_path`].

pub mod astar;
pub mod bitgrid;
pub mod check;
pub mod coarse;
pub mod corners;
pub mod dstar;
pub mod goal_estimate;
pub mod grid;
pub mod heuristic;
pub mod hybrid;
pub mod jps;
pub mod jumps;
pub mod leg;
pub mod legs;
pub mod los;
pub mod memory;
pub mod open;
pub mod options;
pub mod record;
pub mod replan;
pub mod runs;
pub mod search;
pub mod stopover;
pub mod theta;
pub mod tom;

pub use astar::SearchState;
pub use grid::{Connectivity, Corners, Grid};
pub use heuristic::Heuristic;
pub use leg::{Failure, LegPlanner};
pub use search::Step;
pub use tom::fe::LinearSolver;
pub use tom::{MassMode, TomParams};

use crate::map::{Pos, Problem};
use search::SearchLegs;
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
/// and [`NoObserver`] compiles to nothing in the search loop. The searches of
/// the A* family (A*, JPS, Theta*) are all observed by one loop,
/// [`search::observe`]; TOM reports each iteration.
pub trait Observer {
    /// Whether to stop now. Polled every [`search::POLL`] expansions of a
    /// search, every TOM iteration and between TOM's expensive phases
    /// (factorisation, solve); a run that sees `true` ends with
    /// [`PlanError::Cancelled`].
    fn cancelled(&self) -> bool {
        false
    }
    /// Record up to this many expansions of each search for a replay (0:
    /// none). Recording costs two pushes per expansion; nothing else changes.
    fn record_limit(&self) -> usize {
        0
    }
    /// A search leg (A*, JPS, Theta*, the hybrid's A*) has ended: what it
    /// did, in order. Called only when [`Observer::record_limit`] is above 0.
    fn search_finished(&mut self, _record: record::SearchRecord<'_>) {}
    /// One TOM iteration has finished.
    fn tom_iteration(&mut self, _it: &tom::TomIteration<'_>) -> Flow {
        Flow::Continue
    }
}

/// Runs `f` with the search memory kept in a thread-local `key` (reused
/// between runs: repeats, legs, benchmark loops), or with fresh memory when
/// re-entered from an observer while the thread's own is in use.
pub(crate) fn with_thread_state<T: Default + 'static, R>(
    key: &'static std::thread::LocalKey<std::cell::RefCell<T>>,
    f: impl FnOnce(&mut T) -> R,
) -> R {
    key.with(|cell| match cell.try_borrow_mut() {
        Ok(mut state) => f(&mut state),
        Err(_) => f(&mut T::default()),
    })
}

/// The observer that watches nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

/// An observer that draws nothing and only asks whether to stop (polled every
/// [`search::POLL`] expansions, every TOM iteration and between TOM phases).
/// A trait object, so that recursive planners instantiate one type.
pub struct CancelOnly<'a>(pub &'a dyn Fn() -> bool);

impl Observer for CancelOnly<'_> {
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
    /// The planner cannot plan this problem honestly (JPS and Theta* on a
    /// map whose cells do not all cost the same).
    #[error("{0}")]
    Unsupported(String),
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
    /// Jump Point Search: A*'s optimal lengths, 8-connected without corner
    /// cutting only.
    Jps,
    /// Lazy Theta*: any-angle paths (waypoints), 8-connected without corner
    /// cutting, never longer than that grid's optimum.
    Theta,
    /// TOM narrows A*'s search to a corridor (complete, not always optimal).
    Hybrid(hybrid::HybridParams),
}

impl PlannerSpec {
    /// The planner `kind` with its default settings, under A*'s rules and
    /// heuristic from `astar` (A*, the hybrid) and TOM's parameters from `tom`.
    pub fn of(kind: PlannerKind, astar: AStarParams, tom: &tom::TomParams) -> PlannerSpec {
        match kind {
            PlannerKind::AStar => PlannerSpec::AStar(astar),
            PlannerKind::Tom => PlannerSpec::Tom(tom.clone()),
            PlannerKind::Jps => PlannerSpec::Jps,
            PlannerKind::Theta => PlannerSpec::Theta,
            PlannerKind::Hybrid => PlannerSpec::Hybrid(hybrid::HybridParams {
                connectivity: astar.connectivity,
                corners: astar.corners,
                ..hybrid::HybridParams::default()
            }),
        }
    }

    /// Which planner this is.
    pub fn kind(&self) -> PlannerKind {
        match self {
            PlannerSpec::AStar(_) => PlannerKind::AStar,
            PlannerSpec::Tom(_) => PlannerKind::Tom,
            PlannerSpec::Jps => PlannerKind::Jps,
            PlannerSpec::Theta => PlannerKind::Theta,
            PlannerSpec::Hybrid(_) => PlannerKind::Hybrid,
        }
    }

    /// The moves and corner rule it plans under (TOM: always 8-connected,
    /// corner cutting, the study's rule).
    pub fn rules(&self) -> (Connectivity, Corners) {
        match self {
            PlannerSpec::AStar(p) => (p.connectivity, p.corners),
            PlannerSpec::Tom(_) => (Connectivity::Eight, Corners::Cut),
            PlannerSpec::Jps | PlannerSpec::Theta => (Connectivity::Eight, Corners::NoCut),
            PlannerSpec::Hybrid(p) => (p.connectivity, p.corners),
        }
    }

    /// A short label: "A* Diagonal", "TOM".
    pub fn label(&self) -> String {
        match self {
            PlannerSpec::AStar(p) => format!("A* {}", p.heuristic.label()),
            PlannerSpec::Tom(p) => format!("TOM ({})", p.mass.name()),
            PlannerSpec::Jps => "JPS".into(),
            PlannerSpec::Theta => "Theta*".into(),
            PlannerSpec::Hybrid(_) => "Hybrid TOM->A*".into(),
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
    /// Its length in cells (`None` when not found).
    pub length: Option<f64>,
    /// Its cost under the terrain's rule (its length on uniform ground;
    /// `None` when not found).
    pub cost: Option<f64>,
    /// The planner's work on the leg: nodes expanded (A*), optimisation
    /// iterations (TOM, the coarse pre-solve's included).
    pub work: u64,
}

/// Which planner produced a result; serialised as the JSON `planner` string.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum PlannerKind {
    /// A* and its zero-heuristic case, Dijkstra.
    #[serde(rename = "astar")]
    AStar,
    /// The Topology Optimization Method.
    #[serde(rename = "tom")]
    Tom,
    /// Jump Point Search.
    #[serde(rename = "jps")]
    Jps,
    /// Lazy Theta* (any-angle).
    #[serde(rename = "theta")]
    Theta,
    /// TOM's corridor, then A* in it ([`hybrid`]).
    #[serde(rename = "hybrid")]
    Hybrid,
}

impl PlannerKind {
    /// Every planner, in the order tables and the editor run them: the
    /// study's A* first, its TOM last, the planners it did not have between.
    pub const ALL: [PlannerKind; 5] = [
        PlannerKind::AStar,
        PlannerKind::Jps,
        PlannerKind::Theta,
        PlannerKind::Hybrid,
        PlannerKind::Tom,
    ];

    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::AStar => "astar",
            PlannerKind::Tom => "tom",
            PlannerKind::Jps => "jps",
            PlannerKind::Theta => "theta",
            PlannerKind::Hybrid => "hybrid",
        }
    }

    /// The planner a name stands for: its [`PlannerKind::name`], or the
    /// study's and the paper's spellings (`topopt`, `theta*`); any case.
    ///
    /// ```
    /// use tomstar::planner::PlannerKind;
    /// assert_eq!(PlannerKind::parse("Theta*"), Some(PlannerKind::Theta));
    /// assert_eq!(PlannerKind::parse("topopt"), Some(PlannerKind::Tom));
    /// assert_eq!(PlannerKind::parse("rrt"), None);
    /// ```
    pub fn parse(name: &str) -> Option<PlannerKind> {
        let n = name.trim().to_ascii_lowercase();
        match n.as_str() {
            "topopt" => Some(PlannerKind::Tom),
            "theta*" => Some(PlannerKind::Theta),
            _ => PlannerKind::ALL.into_iter().find(|k| k.name() == n),
        }
    }
}

/// Extra numbers a TOM run reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TomReport {
    /// The mass bound used (last one, after any continuation).
    pub mmin: f64,
    /// How the mass bound was chosen (JSON: "seed", "euclidean", "auto").
    pub mass_mode: MassMode,
    /// Final objective (compliance), summed over segments.
    pub objective: f64,
    /// Final volume fraction (mean density), of the last segment.
    pub volume: f64,
    /// Whether every leg's loop was ended by a convergence test, not by the
    /// iteration cap.
    pub converged: bool,
    /// Whether every leg's field formed under its real mass bound (the mass
    /// schedule had reached `Mmin` and the volume came down to it, within
    /// 5 %); a path is reported only then.
    pub mass_met: bool,
    /// Mass restarts (auto mode), summed over the legs.
    pub rounds: usize,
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

/// How a plan ended; serialised as the JSON `outcome` string.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// A complete path start -> stops -> goal (CLI exit status 0).
    Found,
    /// No free path connects them: no planner can succeed (exit status 1).
    NoPath,
    /// A free path exists, but this planner did not find one (TOM's field did
    /// not connect, or stopped before it formed; exit status 3).
    PlannerFailed,
}

impl Outcome {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Found => "found",
            Outcome::NoPath => "no_path",
            Outcome::PlannerFailed => "planner_failed",
        }
    }
}

/// What a planner returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    /// Which planner ran (JSON: "astar", "tom").
    pub planner: PlannerKind,
    /// The heuristic, for A* (JSON: its name, e.g. "octile").
    pub heuristic: Option<Heuristic>,
    /// Whether a complete path start -> stops -> goal was found.
    pub found: bool,
    /// How the plan ended: found, no path exists, or the planner failed.
    pub outcome: Outcome,
    /// Its length (geometric, in cells), if found.
    pub length: Option<f64>,
    /// Its cost, if found: the sum over its steps of length x the mean of the
    /// two cells' costs ([`crate::terrain`]); equal to `length` on uniform ground.
    pub cost: Option<f64>,
    /// The path's cells, start first (empty when not found); for Theta*, its
    /// waypoints (consecutive ones in line of sight, see [`los`]).
    pub path: Vec<Pos>,
    /// The legs in visiting order.
    pub segments: Vec<Segment>,
    /// Nodes expanded (A*).
    pub expanded: Option<u64>,
    /// Nodes generated (A*).
    pub generated: Option<u64>,
    /// TOM's optimisation iterations, summed over the legs (`None` for A*,
    /// whose work is `expanded`).
    pub iterations: Option<u64>,
    /// Planning time in milliseconds (search only, not parsing).
    pub time_ms: f64,
    /// Whether the result is guaranteed optimal: by the planner (A* with an
    /// admissible heuristic, JPS), or for the hybrid by this run's
    /// certificate ([`hybrid::HybridReport::proven_optimal`]).
    pub admissible: bool,
    /// Why no path was found, or other notes.
    pub message: Option<String>,
    /// TOM's extra numbers.
    pub tom: Option<TomReport>,
    /// The hybrid's extra numbers (its TOM and A* parts, the corridor).
    pub hybrid: Option<hybrid::HybridReport>,
}

impl PlanResult {
    /// A copy without the per-cell fields (TOM's density field, the
    /// hybrid's corridor), for tables and summaries that keep many results:
    /// on a 4096x4096 map the field alone is 134 MB.
    pub fn without_cell_fields(&self) -> PlanResult {
        PlanResult {
            heuristic: self.heuristic,
            path: self.path.clone(),
            segments: self.segments.clone(),
            message: self.message.clone(),
            tom: self.tom.as_ref().map(|t| TomReport {
                density: Vec::new(),
                ..*t
            }),
            hybrid: self.hybrid.as_ref().map(|h| hybrid::HybridReport {
                corridor: Vec::new(),
                ..*h
            }),
            ..*self
        }
    }
}

/// Runs a planner on a validated problem.
///
/// ```
/// use tomstar::map::{Cell, Map};
/// use tomstar::planner::{plan, AStarParams, NoObserver, PlannerKind, PlannerSpec};
///
/// let mut map = Map::new(4, 6);
/// map.set((0, 0), Cell::Start);
/// map.set((3, 5), Cell::Goal);
/// for r in 0..3 {
///     map.set((r, 2), Cell::Obstacle); // a wall with a gap at the bottom
/// }
/// let problem = map.problem()?;
/// let r = plan(&problem, &PlannerSpec::AStar(AStarParams::default()), &mut NoObserver)?;
/// assert!(r.found);
/// assert_eq!(r.planner, PlannerKind::AStar);
/// // Down to the gap under the wall (two diagonals and a step), then along row 3.
/// assert_eq!(r.path.first(), Some(&(0, 0)));
/// assert_eq!(r.path.last(), Some(&(3, 5)));
/// assert!((r.length.unwrap() - (4.0 + 2.0 * std::f64::consts::SQRT_2)).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn plan<O: Observer + ?Sized>(
    problem: &Problem,
    spec: &PlannerSpec,
    observer: &mut O,
) -> Result<PlanResult, PlanError> {
    let t0 = Instant::now();
    match spec {
        PlannerSpec::AStar(p) => {
            let grid = Grid::new(&problem.map, p.connectivity, p.corners);
            legs::drive(
                problem,
                &grid,
                SearchLegs::new(astar::AStar(*p)),
                observer,
                t0,
            )
        }
        PlannerSpec::Tom(p) => {
            // TOM's field is 8-connected with corner cutting (the study's rule).
            let grid = Grid::new(&problem.map, Connectivity::Eight, Corners::Cut);
            legs::drive(problem, &grid, tom::TomLegs::new(p), observer, t0)
        }
        PlannerSpec::Jps => {
            let grid = Grid::new(&problem.map, Connectivity::Eight, Corners::NoCut);
            uniform_only(&grid, "JPS")?;
            legs::drive(
                problem,
                &grid,
                SearchLegs::new(jps::Jps::new(&grid)),
                observer,
                t0,
            )
        }
        PlannerSpec::Theta => {
            let grid = Grid::new(&problem.map, Connectivity::Eight, Corners::NoCut);
            uniform_only(&grid, "Theta*")?;
            legs::drive(
                problem,
                &grid,
                SearchLegs::new(theta::Theta::new(&grid)),
                observer,
                t0,
            )
        }
        PlannerSpec::Hybrid(p) => {
            let grid = Grid::new(&problem.map, p.connectivity, p.corners);
            legs::drive(problem, &grid, hybrid::HybridLegs::new(*p), observer, t0)
        }
    }
}

/// JPS's pruning and Theta*'s line-of-sight shortcuts assume every cell costs
/// the same: on other ground they would return a wrong cost, so they refuse.
/// (Clearance only blocks cells, which they honour.)
fn uniform_only(grid: &Grid, name: &str) -> Result<(), PlanError> {
    if grid.uniform() {
        Ok(())
    } else {
        Err(PlanError::Unsupported(format!(
            "{name} plans on uniform cost only, and this map's cells cost different amounts (terrain costs or inflation): use A* or TOM"
        )))
    }
}
