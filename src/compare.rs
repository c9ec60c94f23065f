//! Comparing planners: repeated runs, the study's results table, and its formats.

use crate::map::Problem;
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::heuristic::Heuristic;
use crate::planner::options::{Chosen, PlanOption};
use crate::planner::tom::{MassMode, TomParams};
use crate::planner::{
    AStarParams, NoObserver, Observer, Outcome, PlanError, PlanResult, PlannerKind, PlannerSpec,
    plan,
};
use crate::table::{self, Column, Value};
use serde::Serialize;

/// Parses one planner name: `dijkstra`, `euclidean`, `manhattan`, `octile`
/// (or `diagonal`, `astar`), `tom` (auto mass), `tom-seed`, `tom-euclidean`,
/// `jps`, `theta` (both 8-connected without corner cutting, whatever `astar` says),
/// `hybrid` (TOM's corridor, then A*; see [`crate::planner::hybrid`]).
/// A* names and `hybrid` take the given connectivity and corner rule; TOM names
/// take `tom`'s other settings.
pub fn parse_planner(name: &str, astar: AStarParams, tom: &TomParams) -> Option<PlannerSpec> {
    parse_chosen(name, astar, tom).map(|c| c.spec)
}

/// [`parse_planner`], with the options the name fixes (an A* name its
/// heuristic, `tom-seed` and `tom-euclidean` their mass), for
/// [`crate::planner::options::refuse_unread`].
pub fn parse_chosen(name: &str, astar: AStarParams, tom: &TomParams) -> Option<Chosen> {
    let n = name.trim().to_ascii_lowercase();
    let n = n.strip_prefix("astar-").unwrap_or(&n);
    let heuristic = if n == "astar" {
        Some(Heuristic::Octile)
    } else {
        Heuristic::parse(n)
    };
    if let Some(heuristic) = heuristic {
        return Some(Chosen {
            spec: PlannerSpec::AStar(AStarParams { heuristic, ..astar }),
            named: &[PlanOption::Heuristic],
        });
    }
    match PlannerKind::parse(n) {
        // TOM's name may carry its mass mode, below.
        Some(PlannerKind::Tom) | None => {}
        Some(kind) => return Some(Chosen::new(PlannerSpec::of(kind, astar, tom))),
    }
    let (mass, named): (MassMode, &'static [PlanOption]) = match n {
        "tom" | "topopt" => (tom.mass, &[]),
        _ => (
            MassMode::parse(n.strip_prefix("tom-")?)?,
            &[PlanOption::Mass],
        ),
    };
    Some(Chosen {
        spec: PlannerSpec::Tom(TomParams {
            mass,
            ..tom.clone()
        }),
        named,
    })
}

/// The names a planner list takes, comma-separated, for messages: the
/// heuristics (A* with each), every planner's own name and TOM's mass modes
/// (the aliases [`parse_planner`] also reads, `diagonal`, `topopt`, `theta*`,
/// `astar-<heuristic>`, left out).
pub fn planner_names() -> String {
    let mut names: Vec<String> = Heuristic::ALL
        .iter()
        .map(|h| h.name().to_string())
        .collect();
    for kind in PlannerKind::ALL {
        names.push(kind.name().to_string());
        if kind == PlannerKind::Tom {
            names.extend(
                [MassMode::Seed, MassMode::Euclidean]
                    .iter()
                    .map(|m| format!("tom-{}", m.name())),
            );
        }
    }
    names.join(", ")
}

/// Parses a comma-separated planner list.
pub fn parse_planners(
    list: &str,
    astar: AStarParams,
    tom: &TomParams,
) -> Result<Vec<PlannerSpec>, String> {
    Ok(parse_chosen_list(list, astar, tom)?
        .into_iter()
        .map(|c| c.spec)
        .collect())
}

/// Parses a comma-separated planner list, keeping what each name fixes.
/// Two names that plan the same (`tom,tom-seed` under `--mass seed`) are
/// refused: their rows would be one planner twice.
pub fn parse_chosen_list(
    list: &str,
    astar: AStarParams,
    tom: &TomParams,
) -> Result<Vec<Chosen>, String> {
    let mut chosen: Vec<(String, Chosen)> = Vec::new();
    for s in list.split(',').filter(|s| !s.trim().is_empty()) {
        let c = parse_chosen(s, astar, tom).ok_or_else(|| {
            format!(
                "unknown planner '{}' (expected {})",
                s.trim(),
                planner_names()
            )
        })?;
        if let Some((first, _)) = chosen.iter().find(|(_, o)| o.spec == c.spec) {
            return Err(format!(
                "'{first}' and '{}' are the same planner here ({}): give it once",
                s.trim(),
                c.spec.label()
            ));
        }
        chosen.push((s.trim().to_string(), c));
    }
    Ok(chosen.into_iter().map(|(_, c)| c).collect())
}

/// The study's comparison set: every A* heuristic and TOM.
pub fn default_planners(connectivity: Connectivity, corners: Corners) -> Vec<PlannerSpec> {
    let mut v: Vec<PlannerSpec> = Heuristic::ALL
        .iter()
        .map(|&heuristic| {
            PlannerSpec::AStar(AStarParams {
                heuristic,
                connectivity,
                corners,
            })
        })
        .collect();
    v.push(PlannerSpec::Tom(TomParams::default()));
    v
}

/// One planner's result over several runs.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// The planner's label ("A* Diagonal", "TOM (auto)").
    pub method: String,
    /// The result of the last run.
    pub result: PlanResult,
    /// Every run's time in milliseconds.
    pub times_ms: Vec<f64>,
    /// The optimal cost (from Dijkstra; on uniform ground, the optimal
    /// length), when known. The gap is on cost.
    pub optimal: Option<f64>,
    /// The moves the planner used.
    pub connectivity: Connectivity,
    /// The corner rule the planner used.
    pub corners: Corners,
}

impl Row {
    /// A row for `spec`'s runs, labelled and with the rules it plans under.
    pub fn new(
        spec: &PlannerSpec,
        result: PlanResult,
        times_ms: Vec<f64>,
        optimal: Option<f64>,
    ) -> Row {
        let (connectivity, corners) = spec.rules();
        Row {
            method: spec.label(),
            result,
            times_ms,
            optimal,
            connectivity,
            corners,
        }
    }

    /// Mean time over the runs.
    pub fn mean_ms(&self) -> f64 {
        self.times_ms.iter().sum::<f64>() / self.times_ms.len().max(1) as f64
    }
    /// Fastest run.
    pub fn min_ms(&self) -> f64 {
        self.times_ms.iter().copied().fold(f64::INFINITY, f64::min)
    }
    /// Slowest run.
    pub fn max_ms(&self) -> f64 {
        self.times_ms.iter().copied().fold(0.0, f64::max)
    }
    /// Median time.
    pub fn median_ms(&self) -> f64 {
        median(&self.times_ms)
    }
    /// Relative gap of the cost to the optimum (0.01 = 1 % dearer; on uniform
    /// ground cost is length). Costs equal to 1e-9 relative (sums of sqrt 2 in
    /// another order) count as equal.
    pub fn gap(&self) -> Option<f64> {
        match (self.result.cost, self.optimal) {
            (Some(l), Some(o)) if o > 0.0 && (l - o).abs() > 1e-9 * o => Some(l / o - 1.0),
            (Some(_), Some(_)) => Some(0.0),
            _ => None,
        }
    }
}

/// The median of a list (0 when empty).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    }
}

/// The result of a planner whose numerics failed: no path, outcome
/// `planner_failed` (a free path may exist; the planner could not tell),
/// the reason as its message.
pub fn failed_result(spec: &PlannerSpec, message: String, time_ms: f64) -> PlanResult {
    PlanResult {
        planner: spec.kind(),
        heuristic: match spec {
            PlannerSpec::AStar(p) => Some(p.heuristic),
            _ => None,
        },
        found: false,
        outcome: Outcome::PlannerFailed,
        length: None,
        cost: None,
        path: Vec::new(),
        segments: Vec::new(),
        expanded: None,
        generated: None,
        iterations: None,
        time_ms,
        admissible: false,
        message: Some(message),
        tom: None,
        hybrid: None,
    }
}

/// How a row's planner is called: [`plan`] with no observer in the library;
/// a test passes one that fails, to see what a failure does to the table.
type PlanFn<'a> = dyn FnMut(&Problem, &PlannerSpec) -> Result<PlanResult, PlanError> + 'a;

/// [`plan`] with no observer.
fn plan_quietly(problem: &Problem, spec: &PlannerSpec) -> Result<PlanResult, PlanError> {
    plan(problem, spec, &mut NoObserver)
}

/// [`plan`] with no observer, a numerical failure returned as the
/// planner's failure ([`failed_result`]) rather than an error, so that the
/// rows of other planners stand.
pub fn plan_or_fail(problem: &Problem, spec: &PlannerSpec) -> Result<PlanResult, PlanError> {
    plan_or_fail_by(problem, spec, &mut plan_quietly)
}

fn plan_or_fail_by(
    problem: &Problem,
    spec: &PlannerSpec,
    run: &mut PlanFn<'_>,
) -> Result<PlanResult, PlanError> {
    let t0 = std::time::Instant::now();
    match run(problem, spec) {
        Err(PlanError::Numerical(m)) => Ok(failed_result(
            spec,
            format!("the planner failed: numerical failure: {m}"),
            t0.elapsed().as_secs_f64() * 1e3,
        )),
        r => r,
    }
}

/// [`run_repeated`] watched by `observer` (a front end's cancel flag, see
/// [`crate::planner::CancelOnly`]): the Python package's planners.
pub fn run_repeated_observed<O: Observer + ?Sized>(
    problem: &Problem,
    spec: &PlannerSpec,
    repeat: usize,
    observer: &mut O,
) -> Result<(PlanResult, Vec<f64>), PlanError> {
    run_repeated_by(problem, spec, repeat, &mut |p, s| plan(p, s, observer))
}

/// Runs `spec` `repeat` times and keeps the last result and every time (a
/// numerical failure is the planner's failure, see [`plan_or_fail`]).
pub fn run_repeated(
    problem: &Problem,
    spec: &PlannerSpec,
    repeat: usize,
) -> Result<(PlanResult, Vec<f64>), PlanError> {
    run_repeated_by(problem, spec, repeat, &mut plan_quietly)
}

fn run_repeated_by(
    problem: &Problem,
    spec: &PlannerSpec,
    repeat: usize,
    run: &mut PlanFn<'_>,
) -> Result<(PlanResult, Vec<f64>), PlanError> {
    let mut times = Vec::with_capacity(repeat.max(1));
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let r = plan_or_fail_by(problem, spec, run)?;
        times.push(r.time_ms);
        last = Some(r);
    }
    match last {
        Some(r) => Ok((r, times)),
        None => Err(PlanError::Cancelled),
    }
}

/// The length of Dijkstra's path with the given rules, through the stops (on
/// uniform ground the optimal length; with costs, the cheapest path's length).
pub fn optimal_length(
    problem: &Problem,
    connectivity: Connectivity,
    corners: Corners,
) -> Option<f64> {
    dijkstra(problem, connectivity, corners).and_then(|r| r.length)
}

/// The optimal cost with the given rules (Dijkstra through the stops; on
/// uniform ground, the optimal length): what the results table's gap is on.
pub fn optimal_cost(
    problem: &Problem,
    connectivity: Connectivity,
    corners: Corners,
) -> Option<f64> {
    dijkstra(problem, connectivity, corners).and_then(|r| r.cost)
}

fn dijkstra(problem: &Problem, connectivity: Connectivity, corners: Corners) -> Option<PlanResult> {
    let spec = PlannerSpec::AStar(AStarParams {
        heuristic: Heuristic::Dijkstra,
        connectivity,
        corners,
    });
    plan(problem, &spec, &mut NoObserver).ok()
}

/// The optimal costs (on uniform ground, lengths) of one problem under each
/// rule set some planners plan with (Dijkstra through the stops), so that each
/// planner's gap is measured under its own rules.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Optima(Vec<((Connectivity, Corners), Option<f64>)>);

impl Optima {
    /// The optima for every rule set of `specs`, computed once each (in
    /// parallel: nothing here is timed).
    pub fn of(problem: &Problem, specs: &[PlannerSpec]) -> Optima {
        let mut rules: Vec<(Connectivity, Corners)> = Vec::new();
        for s in specs {
            if !rules.contains(&s.rules()) {
                rules.push(s.rules());
            }
        }
        use rayon::prelude::*;
        Optima(
            rules
                .into_par_iter()
                .map(|r| (r, optimal_cost(problem, r.0, r.1)))
                .collect(),
        )
    }

    /// The optimal cost (length on uniform ground) under `spec`'s rules:
    /// `None` when unknown or when no path exists.
    pub fn length(&self, spec: &PlannerSpec) -> Option<f64> {
        let rules = spec.rules();
        self.0.iter().find(|o| o.0 == rules).and_then(|o| o.1)
    }
}

/// Runs every planner and builds the results table. Each row's optimum is
/// Dijkstra's cost (length on uniform ground) under that planner's own rules (connectivity and corner
/// rule), so an optimal planner's gap is zero under any rule.
pub fn compare(
    problem: &Problem,
    specs: &[PlannerSpec],
    repeat: usize,
) -> Result<Vec<Row>, PlanError> {
    compare_by(problem, specs, repeat, &mut plan_quietly)
}

fn compare_by(
    problem: &Problem,
    specs: &[PlannerSpec],
    repeat: usize,
    run: &mut PlanFn<'_>,
) -> Result<Vec<Row>, PlanError> {
    let optima = Optima::of(problem, specs);
    specs
        .iter()
        .map(|spec| {
            let (result, times_ms) = run_repeated_by(problem, spec, repeat, run)?;
            Ok(Row::new(spec, result, times_ms, optima.length(spec)))
        })
        .collect()
}

/// Output formats of the table.
pub use crate::table::Format as TableFormat;

/// TOM's mass bound, when a leg ran (none for A*, none before iterating).
fn opt_mmin(r: &Row) -> Option<f64> {
    r.result
        .tom
        .as_ref()
        .filter(|_| !r.result.segments.is_empty())
        .map(|t| t.mmin)
}

/// The results table's columns, the one definition every front end renders
/// (the CLI's `compare`, the editor's results grid and its Copy buttons, the
/// benchmark's per-case tables). Keys, units and meanings are those of
/// `plan --json`: lengths in cells, times in ms, `gap_pct` in percent (on
/// cost; `optimal` is the optimal cost, which is the length on uniform ground).
pub const COLUMNS: [Column<Row>; 25] = [
    Column::new("method", "", 0, |r| Value::Text(Some(r.method.clone()))),
    Column::json("planner", "", |r| {
        Value::Text(Some(r.result.planner.name().into()))
    }),
    Column::json("heuristic", "", |r| {
        Value::Text(r.result.heuristic.map(|h| h.name().into()))
    }),
    Column::new("found", "", 0, |r| Value::Bool(r.result.found)),
    Column::json("outcome", "", |r| {
        Value::Text(Some(r.result.outcome.name().into()))
    }),
    Column::new("length", "cells", 4, |r| Value::Num(r.result.length)),
    Column::new("cost", "", 4, |r| Value::Num(r.result.cost)),
    Column::new("optimal", "cells", 4, |r| Value::Num(r.optimal)),
    Column::new("gap_pct", "%", 2, |r| {
        Value::Num(r.gap().map(|g| g * 100.0))
    }),
    Column::json("time_ms", "ms", |r| Value::Num(Some(r.median_ms()))),
    Column::new("time_mean_ms", "ms", 3, |r| Value::Num(Some(r.mean_ms()))),
    Column::new("time_min_ms", "ms", 3, |r| Value::Num(Some(r.min_ms()))),
    Column::new("time_max_ms", "ms", 3, |r| Value::Num(Some(r.max_ms()))),
    Column::json("times_ms", "ms", |r| Value::Nums(r.times_ms.clone())),
    Column::new("expanded", "", 0, |r| Value::Count(r.result.expanded)),
    Column::new("iterations", "", 0, |r| Value::Count(r.result.iterations)),
    Column::new("mmin", "fraction", 5, |r| Value::Num(opt_mmin(r))),
    Column::new("connectivity", "", 0, |r| {
        Value::Count(Some(u64::from(r.connectivity.neighbours())))
    }),
    // 4-connected moves have no diagonals, so no corner rule.
    Column::new("corners", "", 0, |r| {
        Value::Text((r.connectivity == Connectivity::Eight).then(|| r.corners.name().into()))
    }),
    Column::json("message", "", |r| Value::Text(r.result.message.clone())),
    Column::json("tom_ms", "ms", |r| {
        Value::Num(r.result.hybrid.as_ref().map(|h| h.tom_ms))
    }),
    Column::json("astar_ms", "ms", |r| {
        Value::Num(r.result.hybrid.as_ref().map(|h| h.astar_ms))
    }),
    Column::json("corridor_cells", "cells", |r| {
        Value::Count(r.result.hybrid.as_ref().map(|h| h.corridor_cells as u64))
    }),
    Column::json("widenings", "", |r| {
        Value::Count(r.result.hybrid.as_ref().map(|h| h.widenings as u64))
    }),
    Column::json("fallback", "", |r| match r.result.hybrid.as_ref() {
        Some(h) => Value::Bool(h.fallback),
        None => Value::Text(None),
    }),
];

/// Formats the table.
pub fn format_table(rows: &[Row], format: TableFormat) -> String {
    let mut out = table::render(&COLUMNS, rows, format);
    if format == TableFormat::Table && rows.iter().any(Row::any_angle) {
        out.push_str(ANY_ANGLE_GAP);
        out.push('\n');
    }
    out
}

/// What an any-angle row's gap is against, said under the text table and in
/// the editor's results (CSV and JSON keep the number alone).
pub const ANY_ANGLE_GAP: &str = "gap_pct of an any-angle planner (Theta*) is against the 8-connected optimum without corner cutting: its straight segments may be shorter, a negative gap";

impl Row {
    /// Whether the row's planner moves at any angle (Theta*): its gap is
    /// against the 8-connected optimum, which it may beat.
    pub fn any_angle(&self) -> bool {
        self.result.planner == crate::planner::PlannerKind::Theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A planner whose numerics fail is that row's failure: the A* row stands,
    /// the failed row is `PlannerFailed` with its reason in words, and the
    /// table prints both. Costs are bounded where they are read, so no input
    /// makes TOM's factorisation fail any more; the failure is injected here,
    /// where the table calls its planners, with the message TOM's Cholesky
    /// gives.
    #[test]
    fn a_numerical_failure_is_the_rows_failure() {
        let problem = crate::map::Map::reset(12, 12).problem().unwrap();
        let specs = [
            PlannerSpec::AStar(AStarParams::default()),
            PlannerSpec::Tom(TomParams::default()),
        ];
        let mut calls = 0;
        let mut failing = |p: &Problem, s: &PlannerSpec| {
            calls += 1;
            match s {
                PlannerSpec::Tom(_) => Err(PlanError::Numerical(
                    "the conductivity matrix is not positive definite".into(),
                )),
                _ => plan_quietly(p, s),
            }
        };
        let rows = compare_by(&problem, &specs, 2, &mut failing).unwrap();
        assert_eq!(calls, 4, "every row ran every repeat");
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].result.outcome, Outcome::Found);
        assert_eq!(rows[0].result.length, rows[0].optimal);
        let failed = &rows[1].result;
        assert_eq!(failed.outcome, Outcome::PlannerFailed);
        assert!(failed.path.is_empty() && failed.length.is_none());
        let message = failed.message.as_deref().unwrap_or_default();
        assert!(message.contains("numerical failure"), "{message}");
        for debug in ["{", "Some(", "NonPositivePivot"] {
            assert!(!message.contains(debug), "{message}");
        }
        for format in [TableFormat::Table, TableFormat::Csv, TableFormat::Markdown] {
            let text = format_table(&rows, format);
            assert!(
                text.contains("A* Diagonal") && text.contains("TOM (auto)"),
                "{text}"
            );
            assert!(!text.contains("Some(") && !text.contains("{ "), "{text}");
        }
        // A cancellation is not a row's failure: the table is abandoned.
        let mut cancelled = |_: &Problem, _: &PlannerSpec| Err(PlanError::Cancelled);
        assert!(matches!(
            compare_by(&problem, &specs, 1, &mut cancelled),
            Err(PlanError::Cancelled)
        ));
    }
}
