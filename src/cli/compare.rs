//! `tomstar compare`: the study's results table for several planners.

use super::Failure;
use super::options::*;
use anyhow::anyhow;
use std::path::{Path, PathBuf};
use tomstar::compare::{self, TableFormat};
use tomstar::io;
use tomstar::planner::PlannerKind;
use tomstar::planner::PlannerSpec;
use tomstar::planner::grid::Connectivity;
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::options::{Chosen, PlanOption};
use tomstar::schema::PlanRecord;

/// Arguments of `tomstar compare`.
#[derive(clap::Args)]
pub(super) struct CompareArgs {
    /// The map file.
    map: PathBuf,
    /// Comma-separated: dijkstra,euclidean,manhattan,octile,jps,theta,hybrid,tom,tom-seed,tom-euclidean (default: all four A* and tom).
    #[arg(long)]
    planners: Option<String>,
    #[command(flatten)]
    opts: PlanOpts,
    /// Output format (json: an array of `plan --json`'s records).
    #[arg(long, value_enum, default_value = "table")]
    format: Lib<TableFormat>,
    /// The same as --format json.
    #[arg(long)]
    json: bool,
    /// Also write a PNG of every row's path (and TOM's field), tiles left
    /// to right in the rows' order.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Also write every row's waypoints (cells and, where the map has a world
    /// frame, metres; the method column names the row) to FILE.csv or FILE.json.
    #[arg(long, value_name = "FILE")]
    path_out: Option<PathBuf>,
}

pub(super) fn exec(a: &CompareArgs) -> Result<u8, Failure> {
    let format = if a.json {
        TableFormat::Json
    } else {
        a.format.0
    };
    if let Some(p) = &a.png {
        png_name(p)?;
    }
    if let Some(p) = &a.path_out {
        path_out_format(p)?;
    }
    cmd_compare(
        &a.map,
        a.planners.as_deref(),
        &a.opts,
        format,
        (a.png.as_deref(), a.path_out.as_deref()),
    )
}

fn cmd_compare(
    path: &Path,
    planners: Option<&str>,
    opts: &PlanOpts,
    format: TableFormat,
    (png, path_out): (Option<&Path>, Option<&Path>),
) -> Result<u8, Failure> {
    let astar = astar_params(opts, Heuristic::Octile);
    let tom = tom_params(opts);
    let chosen = match planners {
        Some(list) => compare::parse_chosen_list(list, astar, &tom).map_err(|e| anyhow!(e))?,
        None => {
            let mut v: Vec<Chosen> = compare::default_planners(astar.connectivity, astar.corners)
                .into_iter()
                .map(|spec| Chosen {
                    named: if spec.kind() == PlannerKind::AStar {
                        &[PlanOption::Heuristic]
                    } else {
                        &[]
                    },
                    spec,
                })
                .collect();
            if let Some(PlannerSpec::Tom(t)) = v.last_mut().map(|c| &mut c.spec) {
                *t = tom.clone();
            }
            v
        }
    };
    if chosen.is_empty() {
        return Err(anyhow!("no planners given").into());
    }
    opts.refuse_unread(&chosen, None)?;
    let specs: Vec<PlannerSpec> = chosen.into_iter().map(|c| c.spec).collect();
    // Rows under different move rules are compared as they are, but said.
    if specs.iter().any(|s| s.rules() != specs[0].rules()) {
        let rules: Vec<String> = specs
            .iter()
            .map(|s| match s.rules() {
                (Connectivity::Four, _) => format!("{}: 4-connected", s.label()),
                (Connectivity::Eight, k) => format!("{}: 8-connected {}", s.label(), k.name()),
            })
            .collect();
        statusln!(
            "tomstar: note: the planners move under different rules ({}); see the connectivity and corners columns",
            rules.join(", ")
        );
    }
    let (problem, frame) = load_problem(path, opts, &specs)?;
    let rows = compare::compare(&problem, &specs, opts.repeat)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    if let Some(p) = png {
        let tiles: Vec<(Vec<tomstar::map::Pos>, Option<Vec<f64>>)> = rows
            .iter()
            .map(|r| {
                (
                    r.result.path.clone(),
                    r.result.tom.as_ref().map(|t| t.density.clone()),
                )
            })
            .collect();
        let bytes = io::image::write_tiles(&problem.map, &tiles)
            .map_err(|e| anyhow!("{}: {e}", p.display()))?;
        io::write_atomic(p, &bytes)?;
        statusln!(
            "wrote {} (left to right: {})",
            p.display(),
            rows.iter()
                .map(|r| r.method.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(p) = path_out {
        let paths: Vec<tomstar::schema::PathOut> = rows
            .iter()
            .map(|r| tomstar::schema::PathOut::new(&r.method, None, &r.result.path, frame.as_ref()))
            .collect();
        write_paths(p, &paths)?;
    }
    let f = format;
    if f == TableFormat::Json {
        // The rows as `plan --json`'s records, one schema.
        let file = path.display().to_string();
        let records: Vec<PlanRecord> = rows
            .iter()
            .zip(&specs)
            .map(|(row, spec)| PlanRecord::new(&file, &problem, spec, row, frame.as_ref()))
            .collect();
        outln!("{}", to_json(&records)?);
    } else {
        out!("{}", compare::format_table(&rows, f));
        // The table's lengths are in cells (one column set for every map);
        // on a map with a world frame the metres follow, as plan's summary
        // gives them beside the cells (CSV and JSON readers: `length_m`).
        if let Some(frame) = frame.as_ref().filter(|_| f == TableFormat::Table) {
            let metres: Vec<String> = rows
                .iter()
                .map(|r| match r.result.length {
                    Some(l) => format!("{} {:.3} m", r.method, frame.metres(l)),
                    None => format!("{} -", r.method),
                })
                .collect();
            outln!(
                "lengths in metres ({} m per cell): {}",
                frame.resolution,
                metres.join(", ")
            );
        }
    }
    // The best outcome of any planner: 0 if one found a path, 1 if no path
    // exists, 3 if a path exists but none of them found it.
    let status = rows
        .iter()
        .map(|r| exit_status(r.result.outcome))
        .min_by_key(|&s| match s {
            0 => 0,
            3 => 1,
            _ => 2,
        })
        .unwrap_or(1);
    Ok(status)
}
