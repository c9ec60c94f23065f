//! Tables 4.1-4.6: every A* heuristic under both corner rules and TOM in its
//! modes on the study's six cases, and our time against the study's per case.

use super::report::Summary;
use super::study::{self, StudyCase};
use super::{Bench, BenchConfig, BenchError, astar, plot, tom};
use crate::compare::{self, Row, optimal_length};
use crate::io::{self, ReadOptions};
use crate::map::Map;
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::heuristic::Heuristic;
use crate::planner::tom::MassMode;
use crate::table::{self, Format};

/// Measurements per case: four heuristics under two rules, three TOM runs.
pub const MEASUREMENTS: u64 = 11;

/// The per-case CSV's columns (the results table's, with the corner rule and
/// the expansions).
pub const CSV_KEYS: [&str; 12] = [
    "method",
    "corners",
    "found",
    "length",
    "optimal",
    "gap_pct",
    "time_mean_ms",
    "time_min_ms",
    "time_max_ms",
    "iterations",
    "expanded",
    "mmin",
];

/// The per-case Markdown columns in `report.md`.
pub const REPORT_KEYS: [&str; 9] = [
    "method",
    "corners",
    "found",
    "length",
    "optimal",
    "gap_pct",
    "time_mean_ms",
    "iterations",
    "mmin",
];

/// The case's map: from `--maps` when given, else the compiled-in copy.
pub(super) fn load(config: &BenchConfig, case: &StudyCase) -> Result<Map, BenchError> {
    match &config.maps {
        Some(dir) => Ok(io::read_map(&dir.join(case.file), ReadOptions::default())?),
        None => io::study::parse(case.map.as_bytes())
            .map_err(|e| BenchError::Run(format!("{} (compiled in): {e}", case.file))),
    }
}

pub(super) fn study_case(
    b: &mut Bench,
    config: &BenchConfig,
    case: &StudyCase,
    summary: &mut Summary,
) -> Result<(), BenchError> {
    let map = load(config, case)?;
    let problem = map
        .problem()
        .map_err(|e| BenchError::Run(format!("{}: {e}", case.file)))?;
    let mut rows: Vec<Row> = Vec::new();
    for corners in [Corners::Cut, Corners::NoCut] {
        let optimal = optimal_length(&problem, Connectivity::Eight, corners);
        for h in Heuristic::ALL {
            let r = b.measure(
                &format!("table {} {} {}", case.table, h.label(), corners.name()),
                &problem,
                &astar(h, corners),
                b.repeat,
                optimal,
            )?;
            if let Some(g) = r.gap() {
                if h.admissible(Connectivity::Eight) {
                    summary.admissible_gaps.push(g);
                } else {
                    summary.manhattan_gaps.push(g);
                }
            }
            rows.push(r);
        }
    }
    let optimal = optimal_length(&problem, Connectivity::Eight, Corners::Cut);
    let repeat = b.repeat;
    let mut seed_study = b.measure(
        &format!("table {} TOM seed", case.table),
        &problem,
        &tom(MassMode::Seed, Some(case.mmin)),
        repeat,
        optimal,
    )?;
    let mut seed_formula = b.measure(
        &format!("table {} TOM seed formula", case.table),
        &problem,
        &tom(MassMode::Seed, None),
        repeat,
        optimal,
    )?;
    let auto = b.measure(
        &format!("table {} TOM auto", case.table),
        &problem,
        &tom(MassMode::Auto, None),
        repeat,
        optimal,
    )?;
    summary
        .tom_seed_complete
        .push((case.file.into(), seed_study.result.found));
    summary.tom_auto_complete.push(report_run(case.file, &auto));
    let our_astar = rows
        .iter()
        .find(|r| r.corners == Corners::Cut && r.result.heuristic == Some(Heuristic::Octile))
        .map_or(0.0, |r| r.mean_ms() / 1e3);
    summary.case_times.push(super::report::CaseTimes {
        study_astar_s: case.astar.seconds,
        astar_s: our_astar,
        study_tom_s: case.tom.seconds,
        tom_s: auto.mean_ms() / 1e3,
    });
    seed_study.method = format!("TOM seed, study Mmin {}", case.mmin);
    seed_formula.method = "TOM seed, seed Mmin formula".into();
    rows.extend([seed_study, seed_formula, auto]);
    let csv = table::render(
        &table::select(&compare::COLUMNS, &CSV_KEYS),
        &rows,
        Format::Csv,
    );
    b.write(
        &format!("table_{}.csv", case.table.replace('.', "_")),
        csv.as_bytes(),
    )?;
    b.report += &format!(
        "## Table {}: {} ({}x{}, {} stops)\n\nThe study: A* {}; TOM {} with Mmin {}.\n\n{}\n",
        case.table,
        case.file,
        map.rows(),
        map.cols(),
        problem.stops.len(),
        study::describe(&case.astar),
        study::describe(&case.tom),
        case.mmin,
        table::render(
            &table::select(&compare::COLUMNS, &REPORT_KEYS),
            &rows,
            Format::Markdown
        )
    );
    Ok(())
}

/// One TOM auto run for the closing summary.
pub(super) fn report_run(name: &str, r: &Row) -> super::report::TomRun {
    super::report::TomRun {
        name: name.to_string(),
        found: r.result.found,
        length: r.result.length,
        optimal: r.optimal,
    }
}

/// Our time against the study's, per case (log-log): the distance below the
/// diagonal is the speed-up.
pub(super) fn plot(b: &mut Bench, s: &Summary) -> Result<(), BenchError> {
    let pts = |f: fn(&super::report::CaseTimes) -> (f64, f64)| {
        let mut v: Vec<(f64, f64)> = s.case_times.iter().map(f).collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    let series = vec![
        plot::Series {
            name: "same speed".into(),
            points: vec![(0.1, 0.1), (1.1, 1.1)],
            scatter: false,
        },
        plot::Series {
            name: "A* Diagonal".into(),
            points: pts(|t| (t.study_astar_s, t.astar_s)),
            scatter: true,
        },
        plot::Series {
            name: "TOM auto".into(),
            points: pts(|t| (t.study_tom_s, t.tom_s)),
            scatter: true,
        },
    ];
    b.write_plot(
        "cases_vs_study.png",
        (
            "Our time vs the study's (cases 4.1-4.6)",
            "study [s]",
            "ours [s]",
        ),
        &series,
    )?;
    b.report += "## Our times against the study's

![per case, log-log](cases_vs_study.png)

Each point is one case of Tables 4.1-4.6: the study's time across, ours up (A* Diagonal, TOM auto).

";
    Ok(())
}
