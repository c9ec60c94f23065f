//! Python values into the library's: the grid, the costs, cells, and the
//! planner settings, each checked with the CLI's one-line messages (the
//! library's own where it has them: `MapError`, `TerrainError`, the planner
//! names of `compare::parse_chosen`, the option table of
//! `planner::options`).

use crate::error;
use numpy::{PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use tomstar::map::{Cell, Map, MapError, Pos, Problem};
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::options::PlanOption;
use tomstar::planner::tom::{MassMode, TomParams};
use tomstar::planner::{AStarParams, LinearSolver};
use tomstar::terrain::{Inflation, MAX_COST, Terrain};

/// `obj` as a NumPy array (any array-like goes through `numpy.asarray`).
fn as_array<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if obj.cast::<PyUntypedArray>().is_ok() {
        return Ok(obj.clone());
    }
    let np = obj.py().import("numpy")?;
    np.call_method1("asarray", (obj,))
        .map_err(|e| error(format!("the {} is not an array: {e}", "grid")))
}

/// The shape of a 2-D array, or the error naming `what`.
fn shape2(arr: &Bound<'_, PyAny>, what: &str) -> PyResult<(usize, usize)> {
    let a = arr
        .cast::<PyUntypedArray>()
        .map_err(|_| error(format!("the {what} is not a NumPy array")))?;
    match a.shape() {
        [r, c] => Ok((*r, *c)),
        s => Err(error(format!(
            "the {what} must be 2-D (rows x columns), got shape {s:?}"
        ))),
    }
}

/// A grid value's meaning: non-zero (True) is an obstacle; NaN is neither.
trait Occupancy: Copy {
    fn obstacle(self) -> bool;
    fn is_nan(self) -> bool {
        false
    }
}

macro_rules! occupancy_int {
    ($($t:ty),*) => {$(
        impl Occupancy for $t {
            fn obstacle(self) -> bool {
                self != 0
            }
        }
    )*};
}
occupancy_int!(u8, u16, u32, u64, i8, i16, i32, i64);

impl Occupancy for bool {
    fn obstacle(self) -> bool {
        self
    }
}
impl Occupancy for f32 {
    fn obstacle(self) -> bool {
        self != 0.0
    }
    fn is_nan(self) -> bool {
        self.is_nan()
    }
}
impl Occupancy for f64 {
    fn obstacle(self) -> bool {
        self != 0.0
    }
    fn is_nan(self) -> bool {
        self.is_nan()
    }
}

fn cell_of<T: Occupancy>(x: T) -> Cell {
    if x.obstacle() {
        Cell::Obstacle
    } else {
        Cell::Free
    }
}

/// The cells of a typed 2-D array in row-major order, whatever its strides.
fn cells_of<T: Occupancy + numpy::Element>(
    a: &Bound<'_, PyArray2<T>>,
    cols: usize,
) -> PyResult<Vec<Cell>> {
    let ro = a
        .try_readonly()
        .map_err(|e| error(format!("the grid cannot be read: {e}")))?;
    let view = ro.as_array();
    // NaN first (a separate pass, so the conversion below stays a plain
    // map the compiler vectorises: this is most of the call's overhead).
    if let Some(i) = view.iter().position(|x| x.is_nan()) {
        return Err(error(format!(
            "the grid is NaN at ({}, {}): give 0 for a free cell and non-zero for an obstacle",
            i / cols.max(1),
            i % cols.max(1)
        )));
    }
    // A C-contiguous array (the usual case) is read as one slice.
    Ok(match view.as_slice() {
        Some(s) => s.iter().map(|&x| cell_of(x)).collect(),
        None => view.iter().map(|&x| cell_of(x)).collect(),
    })
}

/// The occupancy grid: any 2-D array of bools, integers or floats, non-zero
/// (True) an obstacle.
pub fn grid_map(obj: &Bound<'_, PyAny>) -> PyResult<Map> {
    let arr = as_array(obj)?;
    let (rows, cols) = shape2(&arr, "grid")?;
    Map::validate_size(rows, cols).map_err(|e| error(e.to_string()))?;
    macro_rules! by_dtype {
        ($($t:ty),*) => {
            $(
                if let Ok(a) = arr.cast::<PyArray2<$t>>() {
                    Some(cells_of(a, cols)?)
                } else
            )* {
                None
            }
        };
    }
    let cells = by_dtype!(bool, u8, i64, i32, f64, f32, u16, u32, u64, i8, i16);
    let cells = match cells {
        Some(c) => c,
        None => {
            // Another dtype (float16, big-endian, object): as float64, the
            // one conversion NumPy defines for every number.
            let np = arr.py().import("numpy")?;
            let f = np
                .call_method1("asarray", (&arr, np.getattr("float64")?))
                .map_err(|_| {
                    let dtype = arr
                        .getattr("dtype")
                        .map(|d| d.to_string())
                        .unwrap_or_default();
                    error(format!(
                        "the grid's dtype {dtype} is not a number: give bools, integers or floats"
                    ))
                })?;
            let a = f
                .cast::<PyArray2<f64>>()
                .map_err(|_| error("the grid cannot be read as numbers".into()))?;
            cells_of(a, cols)?
        }
    };
    Map::from_cells(rows, cols, cells).ok_or_else(|| error("the grid cannot be read".into()))
}

/// The costs array: the grid's shape, each value from 1 to `MAX_COST` on
/// free cells (those on obstacles are ignored, as the CLI's cost files'
/// are), checked as given before they are stored as `f32`.
pub fn costs(obj: &Bound<'_, PyAny>, map: &Map) -> PyResult<Vec<f32>> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj, np.getattr("float64")?))
        .map_err(|e| error(format!("the costs are not numbers: {e}")))?;
    let (rows, cols) = shape2(&arr, "costs")?;
    if (rows, cols) != (map.rows(), map.cols()) {
        return Err(error(format!(
            "the costs have shape ({rows}, {cols}), the grid ({}, {}): give one cost per cell",
            map.rows(),
            map.cols()
        )));
    }
    let a = arr
        .cast::<PyArray2<f64>>()
        .map_err(|_| error("the costs cannot be read as numbers".into()))?;
    let ro = a
        .try_readonly()
        .map_err(|e| error(format!("the costs cannot be read: {e}")))?;
    let view = ro.as_array();
    let mut out = Vec::with_capacity(rows * cols);
    for (i, &x) in view.iter().enumerate() {
        let c = x as f32;
        let valid = x.is_finite() && (1.0..=f64::from(MAX_COST)).contains(&x) && c.is_finite();
        if map.cells()[i] == Cell::Obstacle {
            out.push(if valid { c } else { 1.0 });
        } else if !valid {
            return Err(error(format!(
                "the cost {x} at ({}, {}) is not a number from 1 to {MAX_COST} (the limit: dearer is as good as a wall)",
                i / cols,
                i % cols
            )));
        } else {
            out.push(c);
        }
    }
    Ok(out)
}

/// A cell `(row, col)` from any pair of integers; negative ones are outside.
pub fn cell(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(i64, i64)> {
    let bad = || {
        error(format!(
            "the {what} {} is not a cell (row, col): give two integers",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(bad());
    }
    let mut it = obj.try_iter().map_err(|_| bad())?;
    let mut next = || -> PyResult<i64> {
        let v = it.next().ok_or_else(bad)?.map_err(|_| bad())?;
        // Integers only (3.0 or True would be a silent guess).
        if v.is_instance_of::<pyo3::types::PyBool>() || v.is_instance_of::<pyo3::types::PyFloat>() {
            return Err(bad());
        }
        v.call_method0("__index__")
            .and_then(|i| i.extract::<i64>())
            .map_err(|_| bad())
    };
    let (r, c) = (next()?, next()?);
    if it.next().is_some() {
        return Err(bad());
    }
    Ok((r, c))
}

/// A cell that must lie on the map: the library's out-of-bounds message for
/// negative coordinates too.
pub fn cell_on(obj: &Bound<'_, PyAny>, what: &'static str, map: &Map) -> PyResult<Pos> {
    let (r, c) = cell(obj, what)?;
    let (rows, cols) = (map.rows(), map.cols());
    match (usize::try_from(r), usize::try_from(c)) {
        (Ok(r), Ok(c)) if r < rows && c < cols => Ok((r, c)),
        _ => Err(error(format!(
            "the {what} ({r}, {c}) is outside the {rows}x{cols} map (rows 0..{rows}, columns 0..{cols})"
        ))),
    }
}

/// The terrain options, checked as the CLI checks its flags.
pub struct TerrainArgs<'a, 'py> {
    /// The costs array, if any.
    pub costs: Option<&'a Bound<'py, PyAny>>,
    /// The robot's radius in cells.
    pub clearance: f64,
    /// Inflation `(radius, scale)`.
    pub inflation: Option<(f64, f64)>,
}

/// The problem: the grid, its terrain, start, goal and stops, validated
/// (the checks and messages of the library's `Map::with_endpoints`).
pub fn problem(
    grid: &Bound<'_, PyAny>,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    stops: &Bound<'_, PyAny>,
    terrain: &TerrainArgs<'_, '_>,
) -> PyResult<Problem> {
    let mut map = grid_map(grid)?;
    let costs = terrain.costs.map(|c| costs(c, &map)).transpose()?;
    if !(terrain.clearance.is_finite() && terrain.clearance >= 0.0) {
        return Err(error(format!(
            "clearance={} is not a clearance: a finite number of cells >= 0",
            terrain.clearance
        )));
    }
    let inflation = match terrain.inflation {
        None => None,
        Some((radius, scale)) => {
            let ok = |x: f64| x.is_finite() && x >= 0.0;
            if !(ok(radius) && ok(scale)) {
                return Err(error(format!(
                    "inflation=({radius}, {scale}) is not (radius, scale): two finite numbers >= 0, e.g. (5, 0.8)"
                )));
            }
            Some(Inflation { radius, scale })
        }
    };
    map.set_terrain(Terrain {
        costs,
        clearance: terrain.clearance,
        inflation,
    })
    .map_err(|e| error(e.to_string()))?;
    let s = cell_on(start, "start", &map)?;
    let g = cell_on(goal, "goal", &map)?;
    // The checks of `Map::with_endpoints`, in its words, without its scans
    // of the whole map for an old start and goal (a grid has none): on a
    // 240x240 map they and `Map::problem`'s scans were a tenth of an A*
    // search.
    if s == g {
        return Err(error(MapError::SameStartGoal(s).to_string()));
    }
    for (what, p) in [("start", s), ("goal", g)] {
        if map.get(p) == Some(Cell::Obstacle) {
            return Err(error(MapError::OnObstacle { what, pos: p }.to_string()));
        }
    }
    map.set(s, Cell::Start);
    map.set(g, Cell::Goal);
    let stop_cells = match stops.try_iter() {
        Ok(it) => it.collect::<PyResult<Vec<_>>>()?,
        Err(_) => return Err(error("stops must be a sequence of cells (row, col)".into())),
    };
    let mut placed: Vec<Pos> = Vec::new();
    for obj in &stop_cells {
        let p = cell_on(obj, "stop", &map)?;
        let why = match map.get(p) {
            Some(Cell::Obstacle) => Some("is on an obstacle"),
            Some(Cell::Start) => Some("is the start"),
            Some(Cell::Goal) => Some("is the goal"),
            Some(Cell::Stopover) => Some("is given twice"),
            _ => None,
        };
        if let Some(why) = why {
            return Err(error(format!("the stop ({}, {}) {why}", p.0, p.1)));
        }
        map.set(p, Cell::Stopover);
        placed.push(p);
    }
    // `Map::problem` lists the stops in row-major order.
    placed.sort_unstable();
    Ok(Problem {
        map,
        start: s,
        goal: g,
        stops: placed,
    })
}

/// The planner settings of `plan`, `compare` and the `Replanner`, as given,
/// with the options that differ from their defaults (what the CLI would have
/// been given as flags, for the library's table of which planner reads what).
pub struct Settings {
    /// The moves.
    pub connectivity: Connectivity,
    /// The diagonal rule.
    pub corners: Corners,
    /// A*'s heuristic.
    pub heuristic: Heuristic,
    /// TOM's settings.
    pub tom: TomParams,
    /// The options given, each with its value as written.
    pub given: Vec<(PlanOption, String)>,
}

/// The raw keyword arguments.
pub struct RawSettings<'a> {
    /// `heuristic=`.
    pub heuristic: Option<&'a str>,
    /// `corners=`.
    pub corners: Option<&'a str>,
    /// `connectivity=`.
    pub connectivity: Option<i64>,
    /// `mass=`.
    pub mass: Option<&'a str>,
    /// `mmin=`.
    pub mmin: Option<f64>,
    /// `mass_factor=`.
    pub mass_factor: Option<f64>,
    /// `max_iter=`.
    pub max_iter: Option<i64>,
    /// `solver=`.
    pub solver: Option<&'a str>,
}

fn one_of<T: Copy>(
    what: &str,
    given: &str,
    all: &[T],
    name: impl Fn(T) -> &'static str,
) -> PyResult<T> {
    all.iter()
        .copied()
        .find(|&v| name(v) == given.trim().to_ascii_lowercase())
        .ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|&v| name(v)).collect();
            error(format!(
                "{what}={given:?} is not one of {}",
                names.join(", ")
            ))
        })
}

impl Settings {
    /// Checks the keyword arguments.
    pub fn new(raw: &RawSettings<'_>) -> PyResult<Settings> {
        // An option left at None takes its default and counts as not given;
        // one given, even with the default's value, is checked against the
        // planners that read it (as a flag on the command line is).
        let mut given = Vec::new();
        let heuristic = match raw.heuristic {
            None => Heuristic::Octile,
            Some(h) => {
                let v = Heuristic::parse(h.trim()).ok_or_else(|| {
                    error(format!(
                        "heuristic={h:?} is not one of dijkstra, euclidean, manhattan, octile"
                    ))
                })?;
                given.push((PlanOption::Heuristic, v.name().to_string()));
                v
            }
        };
        let connectivity = match raw.connectivity {
            None => Connectivity::Eight,
            Some(n) => {
                let v = match n {
                    8 => Connectivity::Eight,
                    4 => Connectivity::Four,
                    n => return Err(error(format!("connectivity={n} is not 8 or 4"))),
                };
                given.push((PlanOption::Connectivity, v.neighbours().to_string()));
                v
            }
        };
        let corners = match raw.corners {
            None => Corners::Cut,
            Some(k) => {
                let v = one_of("corners", k, &[Corners::Cut, Corners::NoCut], Corners::name)?;
                given.push((PlanOption::Corners, v.name().into()));
                v
            }
        };
        let d = TomParams::default();
        let mass = match raw.mass {
            None => d.mass,
            Some(m) => {
                let modes = [MassMode::Auto, MassMode::Seed, MassMode::Euclidean];
                let v = one_of("mass", m, &modes, MassMode::name)?;
                given.push((PlanOption::Mass, v.name().into()));
                v
            }
        };
        if let Some(m) = raw.mmin {
            if !(m > 0.0 && m <= 1.0) {
                return Err(error(format!(
                    "mmin={m} is not a mass fraction in (0, 1] (above 0, at most 1)"
                )));
            }
            given.push((PlanOption::Mmin, m.to_string()));
        }
        if let Some(f) = raw.mass_factor {
            if !(f > 0.0 && f.is_finite()) {
                return Err(error(format!("mass_factor={f} is not a positive number")));
            }
            given.push((PlanOption::MassFactor, f.to_string()));
        }
        let max_iter = match raw.max_iter {
            None => None,
            Some(n) if n >= 1 => {
                given.push((PlanOption::MaxIter, n.to_string()));
                Some(usize::try_from(n).unwrap_or(usize::MAX))
            }
            Some(n) => {
                return Err(error(format!(
                    "max_iter={n} is not a whole number of at least 1"
                )));
            }
        };
        let solver = match raw.solver {
            None => d.solver,
            Some(x) => {
                let solvers = [
                    LinearSolver::Auto,
                    LinearSolver::Direct,
                    LinearSolver::Recycled,
                    LinearSolver::Mg,
                ];
                let v = one_of("solver", x, &solvers, LinearSolver::name)?;
                given.push((PlanOption::Solver, v.name().into()));
                v
            }
        };
        let tom = TomParams {
            mmin: raw.mmin,
            mass,
            max_iterations: max_iter.unwrap_or(d.max_iterations),
            auto_mass_factor: raw.mass_factor.unwrap_or(d.auto_mass_factor),
            solver,
            ..d
        };
        Ok(Settings {
            connectivity,
            corners,
            heuristic,
            tom,
            given,
        })
    }

    /// A*'s settings with `heuristic`.
    pub fn astar(&self, heuristic: Heuristic) -> AStarParams {
        AStarParams {
            heuristic,
            connectivity: self.connectivity,
            corners: self.corners,
        }
    }
}

/// The library's refusal of an option no chosen planner reads, in Python's
/// words: `connectivity=4` where the CLI says `--connectivity 4`.
pub fn pythonic(message: &str, given: &[(PlanOption, String)]) -> String {
    let mut m = message.to_string();
    for (option, value) in given {
        let flag = option.flag();
        let kwarg = flag.trim_start_matches("--").replace('-', "_");
        let quoted = if value.parse::<f64>().is_ok() {
            value.clone()
        } else {
            format!("{value:?}")
        };
        m = m.replace(&format!("{flag} {value}"), &format!("{kwarg}={quoted}"));
    }
    for option in PlanOption::ALL {
        let flag = option.flag();
        m = m.replace(flag, &flag.trim_start_matches("--").replace('-', "_"));
    }
    m
}
