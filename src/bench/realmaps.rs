//! Tables 4.8 and 4.9 on real occupancy maps: start and goal far apart, then
//! the same with a wall across the found path.

use super::report::Summary;
use super::study::{self, REAL_MAP};
use super::{Bench, BenchConfig, BenchError, astar, realmap, tom};
use crate::compare::{self, Row, optimal_length};
use crate::io::{self, FileError, ReadOptions};
use crate::map::Map;
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::heuristic::Heuristic;
use crate::planner::tom::MassMode;
use crate::table::{self, Format};
use std::path::{Path, PathBuf};

/// Measurements per map: A*, Dijkstra and TOM, as scanned and blocked.
pub const MEASUREMENTS: u64 = 6;

/// The shipped Nav2 conversions (file under `maps/`, metres per cell, and the
/// file compiled in, so that `tomstar bench` has them from any folder).
pub const SHIPPED: [(&str, f64, &str); 2] = [
    (
        "nav2_tb3_sandbox.map",
        0.05,
        include_str!("../../maps/nav2_tb3_sandbox.map"),
    ),
    (
        "nav2_depot.map",
        0.05,
        include_str!("../../maps/nav2_depot.map"),
    ),
];

/// Named real maps to run, and the files that could not be used (with why).
pub type Sources = (Vec<(String, Map)>, Vec<String>);

/// The maps to run, named, with the folders or files that could not be used.
/// With `--realmaps`, a folder that does not exist or holds no readable ROS
/// map is an error, not a silent omission; without it, the shipped
/// conversions are used: from `--maps` when it has them, else the compiled-in
/// copies.
pub fn sources(config: &BenchConfig) -> Result<Sources, BenchError> {
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    if config.skip_realmaps {
        return Ok((out, skipped));
    }
    let Some(dir) = &config.realmaps else {
        for (name, res, text) in SHIPPED {
            let read = match &config.maps {
                Some(maps) if maps.join(name).exists() => {
                    io::read_map(&maps.join(name), ReadOptions::default())
                }
                _ => io::study::parse(text.as_bytes())
                    .map_err(|e| FileError::parse(Path::new(name), e)),
            };
            match read {
                Ok(mut m) => {
                    // The conversions carry the start and goal they were made
                    // with; coarsening ranks those above obstacles, which
                    // would free the blocks they share with a wall. Free
                    // cells they were, so the grid is the YAML's.
                    m.clear_special();
                    out.push((format!("{name} (shipped)"), coarsen_for(&m, res)));
                }
                Err(e) => skipped.push(format!("{e} (its real-map rows left out)")),
            }
        }
        return Ok((out, skipped));
    };
    let entries = std::fs::read_dir(dir).map_err(|source| FileError::Io {
        path: dir.clone(),
        source,
    })?;
    let mut yamls: Vec<PathBuf> = Vec::new();
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "yaml") {
            yamls.push(p);
        } else if let Ok(inner) = std::fs::read_dir(&p) {
            yamls.extend(
                inner
                    .flatten()
                    .map(|f| f.path())
                    .filter(|f| f.extension().is_some_and(|x| x == "yaml")),
            );
        }
    }
    yamls.sort();
    for y in &yamls {
        match read_ros(y) {
            Ok(m) => out.push(m),
            Err(e) => skipped.push(e.to_string()),
        }
    }
    if out.is_empty() {
        return Err(BenchError::Config(format!(
            "{}: --realmaps: no readable ROS map (a .yaml with its image) in the folder or its subfolders{}",
            dir.display(),
            skipped
                .first()
                .map_or(String::new(), |s| format!("; first problem: {s}"))
        )));
    }
    Ok((out, skipped))
}

fn read_ros(y: &Path) -> Result<(String, Map), FileError> {
    let bytes = std::fs::read(y).map_err(|source| FileError::Io {
        path: y.to_path_buf(),
        source,
    })?;
    let meta = io::ros::parse_yaml(&bytes).map_err(|error| FileError::Parse {
        path: y.to_path_buf(),
        error,
    })?;
    let m = io::read_map(y, ReadOptions::default())?;
    let name = y
        .parent()
        .and_then(|p| p.file_name())
        .map_or("map".into(), |n| n.to_string_lossy().into_owned());
    Ok((name, coarsen_for(&m, meta.resolution)))
}

/// Downsample to about the study's 0.075 m cells (0.025 m maps by 3, 0.05 m by 2).
pub fn coarsen_for(m: &Map, resolution: f64) -> Map {
    // 0.075 / 0.05 is 1.4999... in floating point: nudge before rounding.
    let k = ((0.075 / resolution + 1e-9).round() as usize).max(1);
    m.coarsen(k).unwrap_or_else(|_| m.clone())
}

/// The report's columns for these tables.
const REPORT_KEYS: [&str; 9] = super::cases::REPORT_KEYS;

pub(super) fn bench(
    b: &mut Bench,
    name: &str,
    map: &Map,
    summary: &mut Summary,
) -> Result<(), BenchError> {
    let Some(placed) = realmap::place_far_apart(map) else {
        b.tick(&format!("{name}: no free region"), MEASUREMENTS);
        b.report += &format!("## {name}: no free region large enough\n\n");
        return Ok(());
    };
    let side = (placed.rows().max(placed.cols()) / 4).max(3);
    let blocked = realmap::block_path(&placed, side);
    let mut md = String::new();
    for (variant, m) in [
        (&REAL_MAP[0], Some(&placed)),
        (&REAL_MAP[1], blocked.as_ref().map(|b| &b.0)),
    ] {
        let title = if variant.table == "4.8" {
            "as scanned (Table 4.8)"
        } else {
            "blocked on the path (Table 4.9)"
        };
        let Some(m) = m else {
            b.tick(&format!("{name}: {title}: no block"), 3);
            md += &format!("\n{title}: no block keeps a path open\n\n");
            continue;
        };
        let problem = m
            .problem()
            .map_err(|e| BenchError::Run(format!("{name}: {e}")))?;
        let optimal = optimal_length(&problem, Connectivity::Eight, Corners::Cut);
        let rep = b.repeat.min(3);
        let rows: Vec<Row> = vec![
            b.measure(
                &format!("{name} A*"),
                &problem,
                &astar(Heuristic::Octile, Corners::Cut),
                rep,
                optimal,
            )?,
            b.measure(
                &format!("{name} Dijkstra"),
                &problem,
                &astar(Heuristic::Dijkstra, Corners::Cut),
                rep,
                optimal,
            )?,
            b.measure(
                &format!("{name} TOM auto"),
                &problem,
                &tom(MassMode::Auto, None),
                1,
                optimal,
            )?,
        ];
        let short = if variant.table == "4.8" {
            "as scanned"
        } else {
            "blocked"
        };
        summary.expansion_ns.push((
            format!("{name}, {short}"),
            rows[0].mean_ms() * 1e6 / rows[0].result.expanded.unwrap_or(1).max(1) as f64,
        ));
        summary.tom_auto_complete.push(super::cases::report_run(
            &format!("{name} {title}"),
            &rows[2],
        ));
        md += &format!(
            "\n{title}: start {:?}, goal {:?}\n\n{}",
            problem.start,
            problem.goal,
            table::render(
                &table::select(&compare::COLUMNS, &REPORT_KEYS),
                &rows,
                Format::Markdown
            )
        );
        let csv = table::render(
            &table::select(&compare::COLUMNS, &super::cases::CSV_KEYS),
            &rows,
            Format::Csv,
        );
        b.write(
            &format!(
                "real_{}_{}.csv",
                sanitize(name),
                variant.table.replace('.', "_")
            ),
            csv.as_bytes(),
        )?;
    }
    b.report += &format!(
        "## Tables 4.8 and 4.9 on {name} ({}x{} cells after downsampling)\n\nThe study (its @Home arena at 0.075 m): A* {}, TOM {} (Mmin {}); \
         blocked: A* {}, TOM {} (Mmin {}). Start and goal by the rule in `realmap::place_far_apart` \
         (the two ends of a double sweep over the largest free region); the block is a wall 3 cells thick across the middle of the A* path, up to {side} cells to each side, shortened until a path exists.\n{md}\n",
        placed.rows(),
        placed.cols(),
        study::describe(&REAL_MAP[0].astar),
        study::describe(&REAL_MAP[0].tom),
        REAL_MAP[0].mmin,
        study::describe(&REAL_MAP[1].astar),
        study::describe(&REAL_MAP[1].tom),
        REAL_MAP[1].mmin,
    );
    Ok(())
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}
