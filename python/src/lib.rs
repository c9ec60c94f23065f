//! `tomstar._tomstar`: the planners of the `tomstar` library on NumPy grids.
//!
//! A thin layer: it turns Python values into the library's `Problem` and
//! `PlannerSpec` (the CLI's checks and messages), runs the library's
//! planners with the GIL released ([`worker`]), and hands back the
//! library's own records (`schema::PlanRecord`, `schema::ReplanStep`), so
//! that `Plan.to_dict()` is `tomstar plan --json`'s object, key for key. No
//! planner logic lives here.

mod input;
mod worker;

use input::{RawSettings, Settings, TerrainArgs};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use tomstar::compare as library;
use tomstar::compare::{Optima, Row};
use tomstar::map::{Cell, Pos, Problem};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::options::{Chosen, PlanOption, refuse_unread};
use tomstar::planner::replan::{Repair, Replanner as DStar, Scratch, StepReport};
use tomstar::planner::{CancelOnly, Outcome, PlanError, PlannerKind, PlannerSpec};
use tomstar::schema::{PlanRecord, ReplanStep};

create_exception!(
    tomstar,
    Error,
    PyValueError,
    "Bad input to a tomstar function: the one-line reason the CLI gives (a ValueError)."
);

/// A `tomstar.Error` with `message`.
pub(crate) fn error(message: String) -> PyErr {
    Error::new_err(message)
}

/// What `map.file` says in a plan's record: the grid came from memory.
const ARRAY_FILE: &str = "<array>";

/// The record behind a [`Plan`].
enum Record {
    /// A planner's run (`plan --json`'s object; a `compare --json` row).
    Plan(Box<PlanRecord>),
    /// A re-planning step (`replan --json`'s object); `scratch` says whether
    /// A* from scratch ran beside it.
    Step(Box<ReplanStep>, bool),
}

/// The result of a plan: whether and how a path was found, the path, and
/// what it cost to find.
///
/// `path` is an `(N, 2)` int64 array of `(row, col)` cells, start first
/// (Theta*'s: its waypoints); empty when no path was found. Lengths count 1
/// per straight step and sqrt 2 per diagonal; times are in milliseconds.
#[pyclass(frozen, module = "tomstar", name = "Plan")]
struct Plan {
    record: Record,
    /// TOM's final density field (of the last leg), row-major.
    density: Option<Vec<f64>>,
    shape: (usize, usize),
}

fn path_array(py: Python<'_>, path: &[Pos]) -> Py<PyAny> {
    let flat: Vec<i64> = path
        .iter()
        .flat_map(|&(r, c)| [r as i64, c as i64])
        .collect();
    match Array2::from_shape_vec((path.len(), 2), flat) {
        Ok(a) => a.into_pyarray(py).into_any().unbind(),
        // Unreachable (the length is 2 N by construction); an empty path
        // rather than a panic all the same.
        Err(_) => Array2::<i64>::zeros((0, 2))
            .into_pyarray(py)
            .into_any()
            .unbind(),
    }
}

#[pymethods]
impl Plan {
    /// Whether a complete path start -> stops -> goal was found.
    #[getter]
    fn found(&self) -> bool {
        match &self.record {
            Record::Plan(r) => r.found,
            Record::Step(s, _) => s.found,
        }
    }

    /// "found", "no_path" (no free path exists) or "planner_failed" (one
    /// exists, but this planner did not find it: TOM's field did not connect).
    #[getter]
    fn outcome(&self) -> &'static str {
        let o = match &self.record {
            Record::Plan(r) => r.outcome,
            Record::Step(s, _) => s.outcome,
        };
        o.unwrap_or(Outcome::NoPath).name()
    }

    /// The path's length in cells, or None.
    #[getter]
    fn length(&self) -> Option<f64> {
        match &self.record {
            Record::Plan(r) => r.length,
            Record::Step(s, _) => s.length,
        }
    }

    /// The path's cost (per step its length times the mean of its two
    /// cells' costs; the length on uniform ground), or None.
    #[getter]
    fn cost(&self) -> Option<f64> {
        match &self.record {
            Record::Plan(r) => r.cost,
            Record::Step(s, _) => s.cost,
        }
    }

    /// The path, an (N, 2) int64 array of (row, col), start first.
    #[getter]
    fn path(&self, py: Python<'_>) -> Py<PyAny> {
        match &self.record {
            Record::Plan(r) => path_array(py, &r.path),
            Record::Step(s, _) => path_array(py, &s.path),
        }
    }

    /// Nodes expanded (the A* family, D* Lite), or None (TOM).
    #[getter]
    fn expanded(&self) -> Option<u64> {
        match &self.record {
            Record::Plan(r) => r.expanded,
            Record::Step(s, _) => Some(s.expanded),
        }
    }

    /// TOM's optimisation iterations summed over the legs, or None.
    #[getter]
    fn iterations(&self) -> Option<u64> {
        match &self.record {
            Record::Plan(r) => r.iterations,
            Record::Step(..) => None,
        }
    }

    /// The planner's own time in ms (the median over `repeat` runs).
    #[getter]
    fn time_ms(&self) -> f64 {
        match &self.record {
            Record::Plan(r) => r.time_ms,
            Record::Step(s, _) => s.time_ms,
        }
    }

    /// Every run's time in ms (one per repeat).
    #[getter]
    fn times_ms(&self) -> Vec<f64> {
        match &self.record {
            Record::Plan(r) => r.times_ms.clone(),
            Record::Step(s, _) => vec![s.time_ms],
        }
    }

    /// Why there is no path (None when found).
    #[getter]
    fn message(&self) -> Option<String> {
        match &self.record {
            Record::Plan(r) => r.message.clone(),
            Record::Step(s, _) => s.message.clone(),
        }
    }

    /// TOM's final material density, a float array shaped like the grid
    /// (0 void .. 1 solid; of the last leg), or None for other planners.
    /// A new array at each access.
    #[getter]
    fn density(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        let d = self.density.as_ref()?;
        let a = Array2::from_shape_vec(self.shape, d.clone()).ok()?;
        Some(a.into_pyarray(py).into_any().unbind())
    }

    /// TOM's mass bound at the end (a fraction of the cells), or None.
    #[getter]
    fn mmin(&self) -> Option<f64> {
        match &self.record {
            Record::Plan(r) => r.mmin,
            Record::Step(..) => None,
        }
    }

    /// The planner's label ("A* Diagonal", "TOM (auto)", "D* Lite").
    #[getter]
    fn method(&self) -> String {
        match &self.record {
            Record::Plan(r) => r.method.clone(),
            Record::Step(..) => "D* Lite".into(),
        }
    }

    /// "astar", "tom", "jps", "theta", "hybrid" ("dstar" for a Replanner's).
    #[getter]
    fn planner(&self) -> &'static str {
        match &self.record {
            Record::Plan(r) => r.planner.map_or("", PlannerKind::name),
            Record::Step(..) => "dstar",
        }
    }

    /// In `compare`: Dijkstra's cost under this planner's move rules, or None.
    #[getter]
    fn optimal(&self) -> Option<f64> {
        match &self.record {
            Record::Plan(r) => r.optimal,
            Record::Step(..) => None,
        }
    }

    /// In `compare`: how much dearer than `optimal`, in percent, or None.
    #[getter]
    fn gap_pct(&self) -> Option<f64> {
        match &self.record {
            Record::Plan(r) => r.gap_pct,
            Record::Step(..) => None,
        }
    }

    /// The record as a dict: exactly `tomstar plan --json`'s keys and values
    /// (a Replanner's plan: `tomstar replan --json`'s step, whose `scratch_*`
    /// keys are None unless `plan(scratch=True)` ran A* beside it).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        // Written as the CLI writes it (serde_json straight from the record,
        // in the record's key order), then read by Python's json.
        let (text, scratch) = match &self.record {
            Record::Plan(r) => (serde_json::to_string(r.as_ref()), true),
            Record::Step(s, scratch) => (serde_json::to_string(s.as_ref()), *scratch),
        };
        let text = text.map_err(|e| error(format!("cannot write the record: {e}")))?;
        let dict = py.import("json")?.call_method1("loads", (text,))?;
        if !scratch {
            let d = dict.cast::<pyo3::types::PyDict>()?;
            for key in d.keys() {
                if key.extract::<String>()?.starts_with("scratch_") {
                    d.set_item(key, py.None())?;
                }
            }
        }
        Ok(dict.unbind())
    }

    fn __repr__(&self) -> String {
        let num = |x: Option<f64>| x.map_or("None".to_string(), |v| format!("{v:.4}"));
        format!(
            "Plan(planner='{}', outcome='{}', length={}, cost={}, expanded={}, iterations={}, time_ms={:.3})",
            self.planner(),
            self.outcome(),
            num(self.length()),
            num(self.cost()),
            self.expanded()
                .map_or("None".to_string(), |v| v.to_string()),
            self.iterations()
                .map_or("None".to_string(), |v| v.to_string()),
            self.time_ms()
        )
    }
}

impl Plan {
    /// The Plan of a compare row or a plan.
    fn of_row(problem: &Problem, spec: &PlannerSpec, mut row: Row) -> Plan {
        // The density is handed over, not copied into the record (which
        // does not hold it).
        let density = row
            .result
            .tom
            .as_mut()
            .map(|t| std::mem::take(&mut t.density))
            .filter(|d| d.len() == problem.rows() * problem.cols());
        let record = PlanRecord::new(ARRAY_FILE, problem, spec, &row, None);
        Plan {
            record: Record::Plan(Box::new(record)),
            density,
            shape: (problem.rows(), problem.cols()),
        }
    }
}

/// The keyword arguments every planning function shares.
struct Common<'py> {
    terrain_costs: Option<Bound<'py, PyAny>>,
    clearance: f64,
    inflation: Option<(f64, f64)>,
    stops: Option<Bound<'py, PyAny>>,
}

impl Common<'_> {
    fn problem(
        &self,
        grid: &Bound<'_, PyAny>,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
    ) -> PyResult<Problem> {
        let empty = pyo3::types::PyTuple::empty(grid.py()).into_any();
        let stops = self.stops.as_ref().unwrap_or(&empty);
        input::problem(
            grid,
            start,
            goal,
            stops,
            &TerrainArgs {
                costs: self.terrain_costs.as_ref(),
                clearance: self.clearance,
                inflation: self.inflation,
            },
        )
    }
}

/// One planner by name: every name `tomstar compare --planners` takes
/// (`astar` with the `heuristic` given, as `tomstar plan --planner astar
/// --heuristic H`).
fn chosen(name: &str, s: &Settings) -> PyResult<Chosen> {
    let n = name.trim().to_ascii_lowercase();
    if n == "astar" {
        return Ok(Chosen::new(PlannerSpec::AStar(s.astar(s.heuristic))));
    }
    if n.contains(',') {
        return Err(error(format!(
            "planner={name:?} is one name: give a list to compare() for several"
        )));
    }
    // The library's list parser, for its words on an unknown name.
    let mut list =
        library::parse_chosen_list(&n, s.astar(Heuristic::Octile), &s.tom).map_err(error)?;
    match list.pop() {
        Some(c) if list.is_empty() => Ok(c),
        _ => Err(error(format!("planner={name:?} is not a planner name"))),
    }
}

/// The library's error of a run, as Python's.
fn plan_error(e: PlanError) -> PyErr {
    match e {
        PlanError::Cancelled => error("cancelled".into()),
        e => error(e.to_string()),
    }
}

fn repeat_count(repeat: i64) -> PyResult<usize> {
    usize::try_from(repeat)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| {
            error(format!(
                "repeat={repeat} is not a whole number of at least 1"
            ))
        })
}

/// Plans a path on an occupancy grid.
///
/// grid: any 2-D array (bool, int or float, any memory layout), non-zero
/// (True) = obstacle. start, goal, stops: (row, col); the planner chooses
/// the stops' visiting order. planner: "astar" (with `heuristic`),
/// "dijkstra", "euclidean", "manhattan", "octile", "jps", "theta" (both
/// 8-connected without corner cutting), "hybrid", "tom" (auto mass),
/// "tom-seed", "tom-euclidean". corners: "cut" (a diagonal needs its
/// target free, the study's rule) or "no-cut" (both side cells free too).
/// costs: per-cell costs from 1 to 1e6, the grid's shape (ignored on
/// obstacles). clearance: the robot's radius in cells (cells within it of
/// an obstacle are blocked). inflation: (radius, scale), Nav2-style soft
/// costs near obstacles. mass, mmin, mass_factor, max_iter, solver: TOM's
/// settings. repeat: runs (times are the median).
///
/// heuristic, corners, connectivity, mass, solver: None is the default
/// ("octile", "cut", 8, "auto", "auto") without giving the option; an
/// option given that the planner does not read is refused (as the CLI
/// refuses it), never ignored. Raises tomstar.Error on bad input. The GIL
/// is released while the planner runs; Ctrl+C stops it (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (grid, start, goal, *, planner="astar", heuristic=None, corners=None,
    connectivity=None, stops=None, costs=None, clearance=0.0, inflation=None, mass=None,
    mmin=None, mass_factor=None, max_iter=None, solver=None, repeat=1))]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    grid: &Bound<'py, PyAny>,
    start: &Bound<'py, PyAny>,
    goal: &Bound<'py, PyAny>,
    planner: &str,
    heuristic: Option<&str>,
    corners: Option<&str>,
    connectivity: Option<i64>,
    stops: Option<Bound<'py, PyAny>>,
    costs: Option<Bound<'py, PyAny>>,
    clearance: f64,
    inflation: Option<(f64, f64)>,
    mass: Option<&str>,
    mmin: Option<f64>,
    mass_factor: Option<f64>,
    max_iter: Option<i64>,
    solver: Option<&str>,
    repeat: i64,
) -> PyResult<Plan> {
    let settings = Settings::new(&RawSettings {
        heuristic,
        corners,
        connectivity,
        mass,
        mmin,
        mass_factor,
        max_iter,
        solver,
    })?;
    let repeat = repeat_count(repeat)?;
    let chosen = chosen(planner, &settings)?;
    refuse_unread(std::slice::from_ref(&chosen), &settings.given)
        .map_err(|m| error(input::pythonic(&m, &settings.given)))?;
    let common = Common {
        terrain_costs: costs,
        clearance,
        inflation,
        stops,
    };
    let problem = common.problem(grid, start, goal)?;
    let spec = chosen.spec;
    let out = worker::run(py, |stop| {
        library::run_repeated_observed(&problem, &spec, repeat, &mut CancelOnly(stop))
    })?;
    let (result, times) = out.map_err(plan_error)?;
    let row = Row::new(&spec, result, times, None);
    Ok(Plan::of_row(&problem, &spec, row))
}

/// Runs several planners on one problem, as `tomstar compare`: a list of
/// Plans in the order given, each with `optimal` (Dijkstra's cost under its
/// move rules) and `gap_pct`. planners: names as for plan() (default: every
/// A* heuristic and TOM, the study's set).
#[pyfunction]
#[pyo3(signature = (grid, start, goal, planners=None, *, repeat=1, corners=None,
    connectivity=None, stops=None, costs=None, clearance=0.0, inflation=None, mass=None,
    mmin=None, mass_factor=None, max_iter=None, solver=None))]
#[allow(clippy::too_many_arguments)]
fn compare<'py>(
    py: Python<'py>,
    grid: &Bound<'py, PyAny>,
    start: &Bound<'py, PyAny>,
    goal: &Bound<'py, PyAny>,
    planners: Option<Vec<String>>,
    repeat: i64,
    corners: Option<&str>,
    connectivity: Option<i64>,
    stops: Option<Bound<'py, PyAny>>,
    costs: Option<Bound<'py, PyAny>>,
    clearance: f64,
    inflation: Option<(f64, f64)>,
    mass: Option<&str>,
    mmin: Option<f64>,
    mass_factor: Option<f64>,
    max_iter: Option<i64>,
    solver: Option<&str>,
) -> PyResult<Vec<Plan>> {
    let settings = Settings::new(&RawSettings {
        heuristic: None,
        corners,
        connectivity,
        mass,
        mmin,
        mass_factor,
        max_iter,
        solver,
    })?;
    let repeat = repeat_count(repeat)?;
    let astar = settings.astar(Heuristic::Octile);
    let chosen: Vec<Chosen> = match planners {
        Some(names) => {
            if let Some(n) = names.iter().find(|n| n.contains(',')) {
                return Err(error(format!(
                    "planner name {n:?} holds a comma: give one name per list item"
                )));
            }
            library::parse_chosen_list(&names.join(","), astar, &settings.tom).map_err(error)?
        }
        // The CLI's default set: the heuristics fixed by their names, TOM
        // with the settings given.
        None => library::default_planners(astar.connectivity, astar.corners)
            .into_iter()
            .map(|spec| match spec {
                PlannerSpec::Tom(_) => Chosen::new(PlannerSpec::Tom(settings.tom.clone())),
                spec => Chosen {
                    spec,
                    named: &[PlanOption::Heuristic],
                },
            })
            .collect(),
    };
    if chosen.is_empty() {
        return Err(error("no planners given".into()));
    }
    refuse_unread(&chosen, &settings.given)
        .map_err(|m| error(input::pythonic(&m, &settings.given)))?;
    let common = Common {
        terrain_costs: costs,
        clearance,
        inflation,
        stops,
    };
    let problem = common.problem(grid, start, goal)?;
    let specs: Vec<PlannerSpec> = chosen.into_iter().map(|c| c.spec).collect();
    let rows = worker::run(py, |stop| {
        let optima = Optima::of(&problem, &specs);
        let mut observer = CancelOnly(stop);
        let rows: Result<Vec<Row>, PlanError> = specs
            .iter()
            .map(|spec| {
                let (result, times) =
                    library::run_repeated_observed(&problem, spec, repeat, &mut observer)?;
                Ok(Row::new(spec, result, times, optima.length(spec)))
            })
            .collect();
        rows
    })?;
    let rows = rows.map_err(plan_error)?;
    Ok(rows
        .into_iter()
        .zip(&specs)
        .map(|(row, spec)| Plan::of_row(&problem, spec, row))
        .collect())
}

/// Reads a map file of any format the CLI reads (the study's .map, MovingAI
/// .map, ROS map_server YAML + PGM, PGM, PNG, tomstar terrain maps), detected
/// by content. Returns (grid, start, goal, stops): a bool array (True =
/// obstacle), the start and goal as (row, col) or None where the file has
/// none (ROS maps, pictures), and the stopovers as a list of (row, col).
/// With terrain=True a fifth item: the map's terrain as plan()'s keywords,
/// {"costs": array or None, "clearance": float, "inflation": (radius,
/// scale) or None}; a map with terrain read without it is refused (its
/// costs would be lost without a word).
#[pyfunction]
#[pyo3(signature = (path, *, terrain=false, unknown_free=false, grey_costs=None))]
fn read_map<'py>(
    py: Python<'py>,
    path: PathBuf,
    terrain: bool,
    unknown_free: bool,
    grey_costs: Option<f32>,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    let shown = path.display().to_string();
    let map = py.detach(move || {
        let bytes = tomstar::io::read_bytes(&path).map_err(|e| e.to_string())?;
        // The occupancy options mean something only for ROS maps and
        // PGMs: refused elsewhere rather than ignored (as the CLI does).
        let ros_only = [
            (unknown_free, "unknown_free"),
            (grey_costs.is_some(), "grey_costs"),
        ];
        if let Some((_, name)) = ros_only.iter().find(|(given, _)| *given)
            && !matches!(
                tomstar::io::detect_for(&path, &bytes),
                tomstar::io::Format::RosYaml | tomstar::io::Format::Pgm
            )
        {
            return Err(format!(
                "{}: {name} applies to ROS maps (YAML + PGM) and PGM images only",
                path.display()
            ));
        }
        if let Some(g) = grey_costs
            && !tomstar::terrain::valid_cost(g)
        {
            return Err(format!(
                "grey_costs={g} is not a cost: a number from 1 to {}",
                tomstar::terrain::MAX_COST
            ));
        }
        let opts = tomstar::io::ReadOptions {
            unknown_free,
            grey_costs,
            ..Default::default()
        };
        tomstar::io::parse_map(&path, &bytes, opts).map_err(|e| e.to_string())
    });
    let map = map.map_err(|m| error(m.replace('\n', " ")))?;
    let shape = (map.rows(), map.cols());
    let grid: Vec<bool> = map.cells().iter().map(|&c| c == Cell::Obstacle).collect();
    let grid = Array2::from_shape_vec(shape, grid)
        .map_err(|e| error(format!("cannot shape the grid: {e}")))?;
    let first = |kind: Cell| map.find(kind).first().copied();
    let mut items: Vec<Bound<'py, PyAny>> = vec![
        grid.into_pyarray(py).into_any(),
        first(Cell::Start).into_pyobject(py)?.into_any(),
        first(Cell::Goal).into_pyobject(py)?.into_any(),
        map.find(Cell::Stopover).into_pyobject(py)?.into_any(),
    ];
    let t = map.terrain();
    if terrain {
        let costs = match &t.costs {
            Some(c) => {
                let c: Vec<f64> = c.iter().map(|&x| f64::from(x)).collect();
                let a = Array2::from_shape_vec(shape, c)
                    .map_err(|e| error(format!("cannot shape the costs: {e}")))?;
                a.into_pyarray(py).into_any()
            }
            None => py.None().into_bound(py),
        };
        let d = pyo3::types::PyDict::new(py);
        d.set_item("costs", costs)?;
        d.set_item("clearance", t.clearance)?;
        d.set_item("inflation", t.inflation.map(|i| (i.radius, i.scale)))?;
        items.push(d.into_any());
    } else if !t.is_plain() {
        return Err(error(format!(
            "{shown}: the map has terrain (costs, clearance or inflation) that the grid cannot hold: read it with terrain=True and pass the terrain to plan(**terrain)"
        )));
    }
    pyo3::types::PyTuple::new(py, items)
}

/// D* Lite re-planning for simulation loops: plan once, change cells, move
/// the start as the robot drives, and repair the path (the library's
/// `planner::replan::Replanner`, one D* Lite search per leg).
///
/// Replanner(grid, start, goal, *, stops=(), connectivity=8, corners="cut",
/// costs=None, clearance=0.0, inflation=None).
#[pyclass(module = "tomstar", name = "Replanner")]
struct Replanner {
    inner: DStar,
    step: usize,
    shape: (usize, usize),
}

#[pymethods]
impl Replanner {
    #[new]
    #[pyo3(signature = (grid, start, goal, *, stops=None, connectivity=None, corners=None,
        costs=None, clearance=0.0, inflation=None))]
    #[allow(clippy::too_many_arguments)]
    fn new<'py>(
        grid: &Bound<'py, PyAny>,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
        stops: Option<Bound<'py, PyAny>>,
        connectivity: Option<i64>,
        corners: Option<&str>,
        costs: Option<Bound<'py, PyAny>>,
        clearance: f64,
        inflation: Option<(f64, f64)>,
    ) -> PyResult<Replanner> {
        let settings = Settings::new(&RawSettings {
            heuristic: None,
            corners,
            connectivity,
            mass: None,
            mmin: None,
            mass_factor: None,
            max_iter: None,
            solver: None,
        })?;
        // D* Lite reads the move options as A* does: the one table decides
        // (corners on 4-connected moves are refused).
        let dstar = Chosen {
            spec: PlannerSpec::AStar(settings.astar(Heuristic::Octile)),
            named: &[PlanOption::Heuristic],
        };
        refuse_unread(std::slice::from_ref(&dstar), &settings.given)
            .map_err(|m| error(input::pythonic(&m, &settings.given)))?;
        let (connectivity, corners) = (settings.connectivity, settings.corners);
        let common = Common {
            terrain_costs: costs,
            clearance,
            inflation,
            stops,
        };
        let problem = common.problem(grid, start, goal)?;
        let shape = (problem.rows(), problem.cols());
        let inner = grid
            .py()
            .detach(move || DStar::new(&problem, connectivity, corners))
            .map_err(|e| error(e.to_string()))?;
        Ok(Replanner {
            inner,
            step: 0,
            shape,
        })
    }

    /// Changes cells at once: `cells` an iterable of (row, col) (or an (K, 2)
    /// array), `value` truthy = obstacle, falsy = free. The next plan()
    /// repairs the path. A refused batch (a cell outside the grid, or
    /// blocking the start, a stop or the goal) changes nothing.
    fn set_cells(&mut self, cells: &Bound<'_, PyAny>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let passable = !value.is_truthy()?;
        let (rows, cols) = self.shape;
        let mut batch = Vec::new();
        let it = cells
            .try_iter()
            .map_err(|_| error("cells must be an iterable of (row, col)".into()))?;
        for c in it {
            let (r, c) = input::cell(&c?, "cell")?;
            match (usize::try_from(r), usize::try_from(c)) {
                (Ok(r), Ok(c)) if r < rows && c < cols => batch.push(((r, c), passable)),
                _ => {
                    return Err(error(format!(
                        "cell ({r}, {c}) is outside the {rows}x{cols} map"
                    )));
                }
            }
        }
        self.inner.apply(&batch).map_err(|e| error(e.to_string()))
    }

    /// Moves the start to `cell` (the robot drove there); reaching a stop
    /// ends its leg.
    fn move_start(&mut self, cell: &Bound<'_, PyAny>) -> PyResult<()> {
        let (r, c) = input::cell(cell, "start")?;
        let (rows, cols) = self.shape;
        let pos = match (usize::try_from(r), usize::try_from(c)) {
            (Ok(r), Ok(c)) if r < rows && c < cols => (r, c),
            _ => {
                return Err(error(format!(
                    "the start ({r}, {c}) is outside the {rows}x{cols} map"
                )));
            }
        };
        self.inner.move_start(pos).map_err(|e| error(e.to_string()))
    }

    /// The current start (row, col).
    #[getter]
    fn start(&self) -> Pos {
        self.inner.start()
    }

    /// Plans (the first time) or repairs the path after the edits since.
    /// With scratch=True, A* from scratch also runs on the same map and its
    /// numbers fill the `scratch_*` keys of to_dict().
    #[pyo3(signature = (*, scratch=false))]
    fn plan(&mut self, py: Python<'_>, scratch: bool) -> Plan {
        let inner = &mut self.inner;
        let (repair, beside): (Repair, Option<Scratch>) = py.detach(|| {
            let r = inner.plan();
            let s = scratch.then(|| inner.scratch());
            (r, s)
        });
        let report = StepReport {
            step: self.step,
            repair,
            scratch: beside.unwrap_or(Scratch {
                length: None,
                cost: None,
                expanded: 0,
                time_ms: 0.0,
            }),
        };
        self.step += 1;
        Plan {
            record: Record::Step(Box::new(ReplanStep::new(&report, None)), scratch),
            density: None,
            shape: self.shape,
        }
    }
}

/// The keys of a record type's JSON object in the order the CLI writes
/// them (serde_json straight from the type's default value; the library's
/// `schema::keys` goes through a map, which may sort them).
fn record_keys<T: serde::Serialize + Default>(py: Python<'_>) -> PyResult<Vec<String>> {
    let text = serde_json::to_string(&T::default())
        .map_err(|e| error(format!("cannot write the record: {e}")))?;
    let dict = py.import("json")?.call_method1("loads", (text,))?;
    let keys: Vec<String> = dict.cast::<pyo3::types::PyDict>()?.keys().extract()?;
    // The same set as the library's list, whatever the order.
    let mut sorted = keys.clone();
    sorted.sort();
    let mut library = tomstar::schema::keys::<T>();
    library.sort();
    if sorted != library {
        return Err(error("the record's keys disagree with schema::keys".into()));
    }
    Ok(keys)
}

/// The keys of `tomstar plan --json`'s object, in its order, from the
/// library's record type (for the tests).
#[pyfunction]
fn _plan_record_keys(py: Python<'_>) -> PyResult<Vec<String>> {
    record_keys::<PlanRecord>(py)
}

/// The keys of `tomstar replan --json`'s step, in its order.
#[pyfunction]
fn _replan_step_keys(py: Python<'_>) -> PyResult<Vec<String>> {
    record_keys::<ReplanStep>(py)
}

/// The native module.
#[pymodule]
fn _tomstar(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_class::<Plan>()?;
    m.add_class::<Replanner>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(read_map, m)?)?;
    m.add_function(wrap_pyfunction!(_plan_record_keys, m)?)?;
    m.add_function(wrap_pyfunction!(_replan_step_keys, m)?)?;
    Ok(())
}
