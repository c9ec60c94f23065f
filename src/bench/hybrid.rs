//! The hybrid TOM -> A* planner against A* (Diagonal) on the whole map: on
//! the study's cases, the refinement series, office floor plans and the real
//! maps, its expansions, its time in TOM, corridor and A* parts, its gap to
//! the optimum and whether it proved its path optimal; and a plot of both
//! times against the map's cells (where the hybrid starts to pay).

use super::{Bench, BenchConfig, BenchError, astar, plot, realmap, study};
use crate::compare::{Row, optimal_length};
use crate::map::{Map, Problem};
use crate::planner::PlannerSpec;
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::heuristic::Heuristic;
use crate::planner::hybrid::HybridParams;
use crate::table::{self, Column, Format, Value};

/// Measurements per map: A* and the hybrid.
pub const MEASUREMENTS: u64 = 2;

/// One map: full A* against the hybrid.
pub struct HybridRow {
    /// The map's name.
    pub map: String,
    /// Its size, `rows x cols`.
    pub size: String,
    /// Free cells of the map.
    pub free: usize,
    /// A* (Diagonal) on the whole map.
    pub astar: Row,
    /// The hybrid.
    pub hybrid: Row,
}

impl HybridRow {
    fn report(&self) -> Option<&crate::planner::hybrid::HybridReport> {
        self.hybrid.result.hybrid.as_ref()
    }

    /// The hybrid's mean time over A*'s (above 1: slower).
    pub fn time_ratio(&self) -> f64 {
        self.hybrid.mean_ms() / self.astar.mean_ms().max(1e-9)
    }

    /// The hybrid's expansions over A*'s.
    pub fn expansion_ratio(&self) -> Option<f64> {
        match (self.hybrid.result.expanded, self.astar.result.expanded) {
            (Some(h), Some(a)) if a > 0 => Some(h as f64 / a as f64),
            _ => None,
        }
    }
}

/// The table's columns (CSV and `report.md`). The parts (TOM, corridor, A*)
/// are those of the last run; the totals are means over the runs.
pub const COLUMNS: [Column<HybridRow>; 17] = [
    Column::new("map", "", 0, |r| Value::Text(Some(r.map.clone()))),
    Column::new("size", "", 0, |r| Value::Text(Some(r.size.clone()))),
    Column::new("astar_expanded", "", 0, |r| {
        Value::Count(r.astar.result.expanded)
    }),
    Column::new("hybrid_expanded", "", 0, |r| {
        Value::Count(r.hybrid.result.expanded)
    }),
    Column::new("expanded_ratio", "", 3, |r| Value::Num(r.expansion_ratio())),
    Column::new("astar_ms", "ms", 3, |r| Value::Num(Some(r.astar.mean_ms()))),
    Column::new("hybrid_ms", "ms", 3, |r| {
        Value::Num(Some(r.hybrid.mean_ms()))
    }),
    Column::new("time_ratio", "", 1, |r| Value::Num(Some(r.time_ratio()))),
    Column::new("tom_ms", "ms", 3, |r| {
        Value::Num(r.report().map(|h| h.tom_ms))
    }),
    Column::new("corridor_ms", "ms", 3, |r| {
        Value::Num(r.report().map(|h| h.corridor_ms))
    }),
    Column::new("hybrid_astar_ms", "ms", 3, |r| {
        Value::Num(r.report().map(|h| h.astar_ms))
    }),
    Column::new("coarsening", "", 0, |r| {
        Value::Count(r.report().map(|h| h.coarsening as u64))
    }),
    Column::new("corridor_pct", "%", 1, |r| {
        Value::Num(
            r.report()
                .map(|h| 100.0 * h.corridor_cells as f64 / r.free.max(1) as f64),
        )
    }),
    Column::new("widenings", "", 0, |r| {
        Value::Count(r.report().map(|h| h.widenings as u64))
    }),
    Column::new("fallback", "", 0, |r| {
        Value::Bool(r.report().is_some_and(|h| h.fallback))
    }),
    Column::new("gap_pct", "%", 2, |r| {
        Value::Num(r.hybrid.gap().map(|g| g * 100.0))
    }),
    Column::new("proven_optimal", "", 0, |r| {
        Value::Bool(r.report().is_some_and(|h| h.proven_optimal))
    }),
];

/// The office floor plans of the section: for each side of the refinement
/// series from this size up, one with rooms of 60 cells and one of 120
/// (`tomstar generate office`, seed 1).
pub const OFFICE_FROM: usize = 480;

/// The rooms of the section's office plans.
pub const OFFICE_ROOMS: [usize; 2] = [60, 120];

/// The section's office plans for these sizes: `(name, map)`.
fn offices(sizes: &[usize]) -> impl Iterator<Item = (String, Map)> + '_ {
    sizes
        .iter()
        .filter(|&&side| side >= OFFICE_FROM)
        .flat_map(|&side| {
            OFFICE_ROOMS.iter().map(move |&room| {
                (
                    format!("office {side} (room {room})"),
                    Map::office(side, side, room, 1),
                )
            })
        })
}

fn measure(
    b: &mut Bench,
    name: &str,
    problem: &Problem,
    repeat: usize,
) -> Result<HybridRow, BenchError> {
    let optimal = optimal_length(problem, Connectivity::Eight, Corners::Cut);
    let a = b.measure(
        &format!("hybrid: {name} A*"),
        problem,
        &astar(Heuristic::Octile, Corners::Cut),
        repeat,
        optimal,
    )?;
    let h = b.measure(
        &format!("hybrid: {name} hybrid"),
        problem,
        &PlannerSpec::Hybrid(HybridParams::default()),
        repeat,
        optimal,
    )?;
    Ok(HybridRow {
        map: name.to_string(),
        size: format!("{}x{}", problem.rows(), problem.cols()),
        free: problem.map.cells().iter().filter(|c| c.passable()).count(),
        astar: a,
        hybrid: h,
    })
}

/// The measurements this section makes for these real maps (each as scanned
/// and blocked).
pub fn measurements(config: &BenchConfig, real: usize) -> u64 {
    let offices = config.sizes.iter().filter(|&&s| s >= OFFICE_FROM).count() * OFFICE_ROOMS.len();
    MEASUREMENTS * (study::CASES.len() + config.sizes.len() + offices + 2 * real) as u64
}

/// Runs the comparison, writes `hybrid.csv` and the report's section.
pub(super) fn section(
    b: &mut Bench,
    config: &BenchConfig,
    real: &[(String, Map)],
) -> Result<(), BenchError> {
    let mut rows = Vec::new();
    let repeat = b.repeat;
    for case in &study::CASES {
        let map = super::cases::load(config, case)?;
        let problem = map
            .problem()
            .map_err(|e| BenchError::Run(format!("{}: {e}", case.file)))?;
        rows.push(measure(b, case.file, &problem, repeat)?);
    }
    let base = super::cases::load(config, study::REFINED_CASE)?;
    for &side in &config.sizes {
        let problem = base
            .refine(side / 40)
            .and_then(|m| m.problem())
            .map_err(|e| BenchError::Run(format!("refined {side}: {e}")))?;
        rows.push(measure(b, &format!("refined {side}"), &problem, repeat)?);
    }
    for (name, map) in offices(&config.sizes) {
        let problem = map
            .problem()
            .map_err(|e| BenchError::Run(format!("{name}: {e}")))?;
        rows.push(measure(b, &name, &problem, repeat)?);
    }
    for (name, map) in real {
        let placed = realmap::place_far_apart(map);
        let side = placed
            .as_ref()
            .map_or(3, |p| (p.rows().max(p.cols()) / 4).max(3));
        let blocked = placed
            .as_ref()
            .and_then(|p| realmap::block_path(p, side))
            .map(|b| b.0);
        for (variant, m) in [("as scanned", placed), ("blocked", blocked)] {
            let Some(problem) = m.and_then(|m| m.problem().ok()) else {
                b.tick(&format!("hybrid: {name} {variant}: none"), MEASUREMENTS);
                continue;
            };
            rows.push(measure(
                b,
                &format!("{name}, {variant}"),
                &problem,
                repeat.min(3),
            )?);
        }
    }
    let csv = table::render(&COLUMNS, &rows, Format::Csv);
    b.write("hybrid.csv", csv.as_bytes())?;
    crossover_plot(b, &rows)?;
    let d = HybridParams::default();
    let faster = rows.iter().filter(|r| r.time_ratio() < 1.0).count();
    let fewer = rows
        .iter()
        .filter(|r| r.expansion_ratio().is_some_and(|x| x < 1.0))
        .count();
    let optimal = rows
        .iter()
        .filter(|r| r.hybrid.gap().is_some_and(|g| g == 0.0))
        .count();
    let fallbacks = rows
        .iter()
        .filter(|r| r.report().is_some_and(|h| h.fallback))
        .count();
    b.report += &format!(
        "## Hybrid TOM -> A*\n\n![A* and the hybrid against the map's cells](hybrid.png)\n\nTOM ({} iterations, {} on a copy of blocks of {} cells or more; mass factor {}; on a copy coarsened to at most {} cells) marks a corridor \
         (density > {}, dilated by {} TOM cells on a map TOM sees whole and by the fewest blocks that cover {} cells on a coarsened copy, doubled up to {} times), A* (Diagonal, corner cutting) searches it, then the whole map. \
         Against A* on the whole map: fewer expansions on {fewer} of {n} maps, faster on {faster} of {n}, optimal length on {optimal} of {n}, \
         fell back to the whole map on {fallbacks}. Times in ms (means; the parts are the last run's); `corridor_pct` is the corridor's share of the free cells.\n\n{}\n",
        d.tom_iterations,
        // The cap the hybrid applies there (one rule: `tom_params`).
        d.tom_params(crate::planner::hybrid::FIELD_BLOCKS_BELOW)
            .max_iterations,
        crate::planner::hybrid::FIELD_BLOCKS_BELOW,
        d.mass_factor,
        d.tom_cells,
        d.threshold,
        d.margin,
        crate::planner::hybrid::COARSE_MARGIN_CELLS,
        d.max_widenings,
        table::render(&COLUMNS, &rows, Format::Markdown),
        n = rows.len(),
    );
    Ok(())
}

/// Both planners' times against the map's cells, log-log, for the refined
/// series and each room size of the office plans: where the hybrid's line
/// crosses under A*'s, it starts to pay (`hybrid.png`).
fn crossover_plot(b: &mut Bench, rows: &[HybridRow]) -> Result<(), BenchError> {
    let cells = |r: &HybridRow| {
        let (h, w) = r.size.split_once('x').unwrap_or(("0", "0"));
        h.parse::<f64>().unwrap_or(0.0) * w.parse::<f64>().unwrap_or(0.0)
    };
    // Each family by its rows' names: (legend, start, end).
    let mut families = vec![("case 2 refined".to_string(), "refined ", String::new())];
    for room in OFFICE_ROOMS {
        families.push((
            format!("offices, rooms {room}"),
            "office ",
            format!("(room {room})"),
        ));
    }
    let mut series = Vec::new();
    for (family, start, end) in families {
        for (planner, time) in [
            (
                "A* Diagonal",
                (|r: &HybridRow| r.astar.mean_ms()) as fn(&HybridRow) -> f64,
            ),
            ("hybrid", |r: &HybridRow| r.hybrid.mean_ms()),
        ] {
            let mut points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.map.starts_with(start) && r.map.ends_with(end.as_str()))
                .map(|r| (cells(r), time(r)))
                .filter(|p| p.0 > 0.0 && p.1 > 0.0)
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            if !points.is_empty() {
                series.push(plot::Series {
                    name: format!("{planner}, {family}"),
                    points,
                    scatter: false,
                });
            }
        }
    }
    if series.is_empty() {
        return Ok(());
    }
    b.write_plot(
        "hybrid.png",
        ("A* and the hybrid against map size", "cells", "time [ms]"),
        &series,
    )
}
