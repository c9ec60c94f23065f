//! Comparing planners: repeated runs, the study's results table, and its formats.

use crate::map::Problem;
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::heuristic::Heuristic;
use crate::planner::tom::{MassMode, TomParams};
use crate::planner::{AStarParams, NoObserver, PlanError, PlanResult, PlannerSpec, plan};
use serde::Serialize;

/// Parses one planner name: `dijkstra`, `euclidean`, `manhattan`, `octile`
/// (or `diagonal`, `astar`), `tom` (auto mass), `tom-seed`, `tom-euclidean`.
/// A* names take the given connectivity and corner rule; TOM names take `tom`'s
/// other settings.
pub fn parse_planner(name: &str, astar: AStarParams, tom: &TomParams) -> Option<PlannerSpec> {
    let n = name.trim().to_ascii_lowercase();
    let n = n.strip_prefix("astar-").unwrap_or(&n);
    if n == "astar" {
        return Some(PlannerSpec::AStar(AStarParams {
            heuristic: Heuristic::Octile,
            ..astar
        }));
    }
    if let Some(h) = Heuristic::parse(n) {
        return Some(PlannerSpec::AStar(AStarParams {
            heuristic: h,
            ..astar
        }));
    }
    let mass = match n {
        "tom" | "topopt" => tom.mass,
        _ => MassMode::parse(n.strip_prefix("tom-")?)?,
    };
    Some(PlannerSpec::Tom(TomParams {
        mass,
        ..tom.clone()
    }))
}

/// Parses a comma-separated planner list.
pub fn parse_planners(
    list: &str,
    astar: AStarParams,
    tom: &TomParams,
) -> Result<Vec<PlannerSpec>, String> {
    list.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            parse_planner(s, astar, tom).ok_or_else(|| {
                format!(
                    "unknown planner '{}' (expected dijkstra, euclidean, manhattan, octile, astar, tom, tom-seed, tom-euclidean)",
                    s.trim()
                )
            })
        })
        .collect()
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
    /// The optimal length (from Dijkstra), when known.
    pub optimal: Option<f64>,
}

impl Row {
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
    /// Relative gap of the length to the optimum (0.01 = 1 % longer).
    pub fn gap(&self) -> Option<f64> {
        match (self.result.length, self.optimal) {
            (Some(l), Some(o)) if o > 0.0 => Some(l / o - 1.0),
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

/// Runs `spec` `repeat` times and keeps the last result and every time.
pub fn run_repeated(
    problem: &Problem,
    spec: &PlannerSpec,
    repeat: usize,
) -> Result<(PlanResult, Vec<f64>), PlanError> {
    let mut times = Vec::with_capacity(repeat.max(1));
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let r = plan(problem, spec, &mut NoObserver)?;
        times.push(r.time_ms);
        last = Some(r);
    }
    match last {
        Some(r) => Ok((r, times)),
        None => Err(PlanError::Cancelled),
    }
}

/// The optimal length with the given rules (Dijkstra through the stops).
pub fn optimal_length(
    problem: &Problem,
    connectivity: Connectivity,
    corners: Corners,
) -> Option<f64> {
    let spec = PlannerSpec::AStar(AStarParams {
        heuristic: Heuristic::Dijkstra,
        connectivity,
        corners,
    });
    plan(problem, &spec, &mut NoObserver)
        .ok()
        .and_then(|r| r.length)
}

/// Runs every planner and builds the results table.
pub fn compare(
    problem: &Problem,
    specs: &[PlannerSpec],
    repeat: usize,
    corners: Corners,
) -> Result<Vec<Row>, PlanError> {
    let optimal = optimal_length(problem, Connectivity::Eight, corners);
    specs
        .iter()
        .map(|spec| {
            let (result, times_ms) = run_repeated(problem, spec, repeat)?;
            Ok(Row {
                method: spec.label(),
                result,
                times_ms,
                optimal,
            })
        })
        .collect()
}

/// Output formats of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableFormat {
    /// Aligned text.
    Table,
    /// Comma-separated values.
    Csv,
    /// Markdown.
    Markdown,
    /// A JSON array.
    Json,
}

const HEADER: [&str; 10] = [
    "method",
    "found",
    "length",
    "optimal",
    "gap_%",
    "time_mean_ms",
    "time_min_ms",
    "time_max_ms",
    "iterations",
    "mmin",
];

fn cells(row: &Row) -> [String; 10] {
    let f = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |x| format!("{x:.d$}"));
    [
        row.method.clone(),
        if row.result.found {
            "yes".into()
        } else {
            "no".into()
        },
        f(row.result.length, 4),
        f(row.optimal, 4),
        f(row.gap().map(|g| g * 100.0), 2),
        format!("{:.3}", row.mean_ms()),
        format!("{:.3}", row.min_ms()),
        format!("{:.3}", row.max_ms()),
        row.result.iterations.to_string(),
        f(row.result.tom.as_ref().map(|t| t.mmin), 5),
    ]
}

/// Formats the table.
pub fn format_table(rows: &[Row], format: TableFormat) -> String {
    let body: Vec<[String; 10]> = rows.iter().map(cells).collect();
    match format {
        TableFormat::Json => serde_json::to_string_pretty(
            &rows
                .iter()
                .map(|r| {
                    serde_json::json!({
                        "method": r.method, "found": r.result.found, "length": r.result.length,
                        "optimal": r.optimal, "gap": r.gap(), "time_mean_ms": r.mean_ms(),
                        "time_min_ms": r.min_ms(), "time_max_ms": r.max_ms(), "times_ms": r.times_ms,
                        "iterations": r.result.iterations, "expanded": r.result.expanded,
                        "mmin": r.result.tom.as_ref().map(|t| t.mmin), "message": r.result.message,
                    })
                })
                .collect::<Vec<_>>(),
        )
        .unwrap_or_default(),
        TableFormat::Csv => {
            let mut s = HEADER.join(",") + "\n";
            for r in &body {
                s += &(r.join(",") + "\n");
            }
            s
        }
        TableFormat::Markdown => {
            let mut s = format!("| {} |\n|{}\n", HEADER.join(" | "), "---|".repeat(HEADER.len()));
            for r in &body {
                s += &format!("| {} |\n", r.join(" | "));
            }
            s
        }
        TableFormat::Table => {
            let mut w: Vec<usize> = HEADER.iter().map(|h| h.len()).collect();
            for r in &body {
                for (i, c) in r.iter().enumerate() {
                    w[i] = w[i].max(c.len());
                }
            }
            let line = |r: &[String]| {
                r.iter()
                    .enumerate()
                    .map(|(i, c)| if i == 0 { format!("{c:<0$}", w[i]) } else { format!("{c:>0$}", w[i]) })
                    .collect::<Vec<_>>()
                    .join("  ")
                    .trim_end()
                    .to_string()
            };
            let mut s = line(&HEADER.map(String::from)) + "\n";
            for r in &body {
                s += &(line(r) + "\n");
            }
            s
        }
    }
}
