//! Table 4.7 extended: case 2 refined to larger meshes, A* and TOM timed at
//! each size against the study's, exponents fitted, a log-log plot.

use super::report::Summary;
use super::study::{self, StudyRefinement};
use super::{Bench, BenchConfig, BenchError, astar, plot, tom};
use crate::compare::{Row, optimal_length};
use crate::planner::PlannerSpec;
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::heuristic::Heuristic;
use crate::planner::tom::fe::LinearSolver;
use crate::planner::tom::{MassMode, TomParams};
use crate::table::{self, Column, Format, Value};

/// Measurements per size: A*, TOM auto and seed, each with the default solver
/// and the other one.
pub const MEASUREMENTS: u64 = 5;

/// TOM with an explicit linear solver.
fn tom_with(mass: MassMode, solver: LinearSolver) -> PlannerSpec {
    PlannerSpec::Tom(TomParams {
        mass,
        solver,
        ..TomParams::default()
    })
}

/// Above this side TOM runs once per size and seed mode is skipped.
pub const TOM_REPEAT_LIMIT: usize = 240;

/// One size of the series.
pub struct SizeRow {
    /// Side length in cells.
    pub side: usize,
    /// The optimal length.
    pub optimal: Option<f64>,
    /// A* octile.
    pub astar: Row,
    /// TOM auto (the default solver: multigrid on these maps).
    pub tom_auto: Row,
    /// TOM auto with the direct solver (the reference).
    pub tom_auto_direct: Row,
    /// TOM seed (up to [`TOM_REPEAT_LIMIT`]; default solver: multigrid).
    pub tom_seed: Option<Row>,
    /// TOM seed with the direct solver.
    pub tom_seed_direct: Option<Row>,
    /// The study's figures at this size, if it measured it.
    pub study: Option<StudyRefinement>,
}

impl SizeRow {
    /// A* time per expanded node, in ns.
    pub fn ns_per_expansion(&self) -> f64 {
        self.astar.mean_ms() * 1e6 / self.astar.result.expanded.unwrap_or(0).max(1) as f64
    }

    /// The share of TOM auto's time in the linear solver (0..1).
    pub fn solver_share(&self) -> f64 {
        self.tom_auto
            .result
            .tom
            .as_ref()
            .map_or(0.0, |r| r.timing.solver_share())
    }
}

/// The series' columns: CSV and the report's Markdown are rendered from this list.
pub const COLUMNS: [Column<SizeRow>; 19] = [
    Column::new("side", "cells", 0, |r| Value::Count(Some(r.side as u64))),
    Column::new("cells", "cells", 0, |r| {
        Value::Count(Some((r.side * r.side) as u64))
    }),
    Column::new("astar_ms", "ms", 4, |r| Value::Num(Some(r.astar.mean_ms()))),
    Column::new("astar_expanded", "", 0, |r| {
        Value::Count(r.astar.result.expanded)
    }),
    Column::new("astar_ns_per_expansion", "ns", 1, |r| {
        Value::Num(Some(r.ns_per_expansion()))
    }),
    Column::new("astar_length", "cells", 6, |r| {
        Value::Num(r.astar.result.length)
    }),
    Column::new("optimal", "cells", 6, |r| Value::Num(r.optimal)),
    Column::new("tom_auto_ms", "ms", 4, |r| {
        Value::Num(Some(r.tom_auto.mean_ms()))
    }),
    Column::new("tom_auto_found", "", 0, |r| {
        Value::Bool(r.tom_auto.result.found)
    }),
    Column::new("tom_auto_length", "cells", 6, |r| {
        Value::Num(r.tom_auto.result.length)
    }),
    Column::new("tom_auto_iterations", "", 0, |r| {
        Value::Count(r.tom_auto.result.iterations)
    }),
    Column::new("tom_solver_share", "fraction", 3, |r| {
        Value::Num(Some(r.solver_share()))
    }),
    Column::new("tom_auto_direct_ms", "ms", 4, |r| {
        Value::Num(Some(r.tom_auto_direct.mean_ms()))
    }),
    Column::new("tom_auto_direct_length", "cells", 6, |r| {
        Value::Num(r.tom_auto_direct.result.length)
    }),
    Column::new("tom_seed_ms", "ms", 4, |r| {
        Value::Num(r.tom_seed.as_ref().map(Row::mean_ms))
    }),
    Column::new("tom_seed_found", "", 0, |r| match &r.tom_seed {
        Some(s) => Value::Bool(s.result.found),
        None => Value::Text(None),
    }),
    Column::new("tom_seed_direct_ms", "ms", 4, |r| {
        Value::Num(r.tom_seed_direct.as_ref().map(Row::mean_ms))
    }),
    Column::new("study_astar_s", "s", 2, |r| {
        Value::Num(r.study.map(|s| s.astar_s))
    }),
    Column::new("study_tom_s", "s", 2, |r| {
        Value::Num(r.study.map(|s| s.tom_s))
    }),
];

pub(super) fn series(
    b: &mut Bench,
    config: &BenchConfig,
    sizes: &[usize],
    summary: &mut Summary,
) -> Result<(), BenchError> {
    let case = study::REFINED_CASE;
    let base = super::cases::load(config, case)?;
    let mut rows: Vec<SizeRow> = Vec::new();
    for &side in sizes {
        let map = base
            .refine(side / 40)
            .map_err(|e| BenchError::Run(format!("refine: {e}")))?;
        let problem = map
            .problem()
            .map_err(|e| BenchError::Run(format!("refined {side}: {e}")))?;
        let optimal = optimal_length(&problem, Connectivity::Eight, Corners::Cut);
        let repeat = b.repeat;
        let a = b.measure(
            &format!("refined {side}: A*"),
            &problem,
            &astar(Heuristic::Octile, Corners::Cut),
            repeat,
            optimal,
        )?;
        let tom_repeat = if side <= TOM_REPEAT_LIMIT { repeat } else { 1 };
        let t = b.measure(
            &format!("refined {side}: TOM auto"),
            &problem,
            &tom(MassMode::Auto, None),
            tom_repeat,
            optimal,
        )?;
        let t_direct = b.measure(
            &format!("refined {side}: TOM auto, direct"),
            &problem,
            &tom_with(MassMode::Auto, LinearSolver::Direct),
            tom_repeat,
            optimal,
        )?;
        let (s, s_direct) = if side <= TOM_REPEAT_LIMIT {
            (
                Some(b.measure(
                    &format!("refined {side}: TOM seed"),
                    &problem,
                    &tom(MassMode::Seed, None),
                    tom_repeat,
                    optimal,
                )?),
                Some(b.measure(
                    &format!("refined {side}: TOM seed, direct"),
                    &problem,
                    &tom_with(MassMode::Seed, LinearSolver::Direct),
                    tom_repeat,
                    optimal,
                )?),
            )
        } else {
            b.tick(&format!("refined {side}: TOM seed skipped"), 2);
            (None, None)
        };
        rows.push(SizeRow {
            side,
            optimal,
            astar: a,
            tom_auto: t,
            tom_auto_direct: t_direct,
            tom_seed: s,
            tom_seed_direct: s_direct,
            study: study::REFINEMENT.iter().find(|x| x.side == side).copied(),
        });
    }
    if let Some(r) = rows.iter().find(|r| r.side == 240) {
        let its = r.tom_auto.result.iterations.unwrap_or(0).max(1) as f64;
        summary.tom_iter = Some((240, r.tom_auto.mean_ms() / its, r.solver_share()));
        summary
            .expansion_ns
            .push(("refined 240".into(), r.ns_per_expansion()));
    }
    if let Some(r) = rows.last() {
        summary.largest = Some((r.side, r.astar.mean_ms(), r.tom_auto.mean_ms()));
    }
    let csv = table::render(&COLUMNS, &rows, Format::Csv);
    b.write("table_4_7_refinement.csv", csv.as_bytes())?;
    let cells = |r: &SizeRow| (r.side * r.side) as f64;
    let ours_a: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (cells(r), r.astar.mean_ms() / 1e3))
        .collect();
    let ours_t: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (cells(r), r.tom_auto.mean_ms() / 1e3))
        .collect();
    let ours_s: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((cells(r), r.tom_seed.as_ref()?.mean_ms() / 1e3)))
        .collect();
    let ours_t_direct: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (cells(r), r.tom_auto_direct.mean_ms() / 1e3))
        .collect();
    let ours_s_direct: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((cells(r), r.tom_seed_direct.as_ref()?.mean_ms() / 1e3)))
        .collect();
    let st_a: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((cells(r), r.study?.astar_s)))
        .collect();
    let st_t: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((cells(r), r.study?.tom_s)))
        .collect();
    let mut exps = String::new();
    for (name, pts) in [
        ("our A* (octile)", &ours_a),
        ("our TOM auto (default)", &ours_t),
        ("our TOM auto (direct)", &ours_t_direct),
        ("our TOM seed (default)", &ours_s),
        ("our TOM seed (direct)", &ours_s_direct),
        ("study A* (MATLAB)", &st_a),
        ("study TOM (MATLAB)", &st_t),
    ] {
        if let Some(e) = plot::fit_exponent(pts) {
            exps += &format!("- {name}: time ~ cells^{e:.2} (over {} sizes)\n", pts.len());
            summary.exponents.push((name.into(), e));
        }
    }
    let named = |name: &str, points: Vec<(f64, f64)>| plot::Series {
        name: name.into(),
        points,
        scatter: false,
    };
    let series = vec![
        named("study A*", st_a),
        named("study TOM", st_t),
        named("our A*", ours_a),
        named("our TOM auto (default)", ours_t),
        named("our TOM auto (direct)", ours_t_direct),
        named("our TOM seed (default)", ours_s),
        named("our TOM seed (direct)", ours_s_direct),
    ];
    b.write_plot(
        "refinement_loglog.png",
        ("Time vs cells (refined case 2)", "cells", "time [s]"),
        &series,
    )?;
    b.report += &format!(
        "## Table 4.7: mesh refinement of case 2, extended\n\nCase 2 refined by side/40 (the study's editor rule). Times in ms here, in s for the study. \
         TOM with each linear solver: the default (`auto`: multigrid CG where at least half the map conducts, as on all of these maps; the direct Cholesky where most of it is walled off) and `direct`. \
         TOM runs once per size above {TOM_REPEAT_LIMIT}. ![time against cells](refinement_loglog.png)\n\n{}\nFitted exponents (least squares of log time on log cells):\n\n{exps}\n",
        table::render(&COLUMNS, &rows, Format::Markdown)
    );
    Ok(())
}
