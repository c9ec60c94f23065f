//! `tomstar replan`: D* Lite repairs after each step of edits, beside A* from scratch.

use super::Failure;
use super::options::*;
use anyhow::anyhow;
use std::path::PathBuf;
use tomstar::io;
use tomstar::map::MapError;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::options::{self, Chosen, PlanOption};
use tomstar::planner::{AStarParams, PlannerSpec};
use tomstar::schema::ReplanStep;

/// Arguments of `tomstar replan`.
#[derive(clap::Args)]
pub(super) struct ReplanArgs {
    /// The map file (start, stopovers in the order plan visits them, goal:
    /// one D* Lite per leg).
    map: PathBuf,
    /// The edits: a header `step,row,col,value`, one edit per line (value
    /// 0 free, 1 obstacle); the edits of one step apply together.
    #[arg(long)]
    edits: PathBuf,
    /// 8- or 4-connected moves [default: 8].
    #[arg(long, value_parser = parse_connectivity)]
    connectivity: Option<Connectivity>,
    /// Diagonal rule, cut (the study) or no-cut (both side cells free) [default: cut].
    #[arg(long, value_enum)]
    corners: Option<Lib<Corners>>,
    #[command(flatten)]
    input: MapInput,
    #[command(flatten)]
    terrain: TerrainArgs,
    /// One JSON object per step, one per line: step, found, outcome, message,
    /// length (geometric), cost, path, expanded, time_ms, scratch_length,
    /// scratch_cost, scratch_expanded, scratch_time_ms.
    #[arg(long)]
    json: bool,
    /// Output format (json: as --json).
    #[arg(long, value_enum, default_value = "table", conflicts_with = "json")]
    format: Lib<tomstar::table::Format>,
    /// Also write a PNG of one step: its map (the edits up to it applied)
    /// and D* Lite's path (the last step, or --png-step's).
    #[arg(long)]
    png: Option<PathBuf>,
    /// The step --png draws [default: the last].
    #[arg(long, requires = "png")]
    png_step: Option<usize>,
    /// Also write every step's path (cells and, where the map has a world
    /// frame, metres; the step column names the step) to FILE.csv or FILE.json.
    #[arg(long, value_name = "FILE")]
    path_out: Option<PathBuf>,
}

pub(super) fn exec(a: &ReplanArgs) -> Result<u8, Failure> {
    use tomstar::planner::replan;
    if let Some(p) = &a.png {
        png_name(p)?;
    }
    if let Some(p) = &a.path_out {
        path_out_format(p)?;
    }
    let format = if a.json {
        tomstar::table::Format::Json
    } else {
        a.format.0
    };
    let map = &a.map;
    let (mut m, frame) = a.input.read(map)?;
    a.terrain.apply(&mut m, map)?;
    let corners = a.corners.map_or_else(Corners::default, |k| k.0);
    let connectivity = a.connectivity.unwrap_or_default();
    // D* Lite reads the move options as A* does: the one table decides.
    let dstar = Chosen {
        spec: PlannerSpec::AStar(AStarParams {
            connectivity,
            corners,
            ..AStarParams::default()
        }),
        named: &[PlanOption::Heuristic],
    };
    let mut given = Vec::new();
    if let Some(k) = a.corners {
        given.push((PlanOption::Corners, value_name(&k)));
    }
    // D* Lite is checked as the A* it repairs; the message names it.
    let label = dstar.spec.label();
    options::refuse_unread(&[dstar], &given).map_err(|e| anyhow!(e.replace(&label, "D* Lite")))?;
    let m = a
        .input
        .place(m, map, (connectivity, corners), frame.as_ref())?;
    let problem = m.problem().map_err(|e| match e {
        MapError::NoStart | MapError::NoGoal => anyhow!(
            "{}: {e}: give --start R,C and --goal R,C (row, column from 0), or --far-apart",
            map.display()
        ),
        e => anyhow!("{}: {e}", map.display()),
    })?;
    let edits = io::edits::read(&a.edits, &problem)?;
    // A --png-step the edits do not have is refused before anything runs
    // (not after the table and the paths were written).
    if let Some(step) = a.png_step {
        let mut steps: Vec<usize> = std::iter::once(0)
            .chain(edits.iter().map(|e| e.step))
            .collect();
        steps.sort_unstable();
        steps.dedup();
        if !steps.contains(&step) {
            return Err(anyhow!(
                "{}: --png-step {step}: the edits have no such step (steps {})",
                a.edits.display(),
                steps
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
            .into());
        }
    }
    let mut rows = Vec::new();
    let mut failed = None;
    replan::run(&problem, &edits, connectivity, corners, |step| {
        if format == tomstar::table::Format::Json {
            match to_json(&ReplanStep::new(step, frame.as_ref())) {
                Ok(line) => outln!("{line}"),
                Err(e) => failed = Some(e),
            }
        }
        rows.push(step.clone());
    })
    .map_err(|e| anyhow!("{}: {e}", map.display()))?;
    if let Some(e) = failed {
        return Err(e.into());
    }
    if format != tomstar::table::Format::Json {
        out!(
            "{}",
            tomstar::table::render(&replan::STEP_COLUMNS, &rows, format)
        );
        // The table says "no" for a step without a path; the text and
        // Markdown formats say why under it, CSV on stderr (its stdout stays
        // one table; JSON: `message`), each reason once for the steps in a
        // row that share it.
        let mut last: Option<&str> = None;
        for r in &rows {
            let why = r.repair.message.as_deref().filter(|_| !r.repair.found);
            if why.is_some() && why != last {
                let why = why.unwrap_or_default();
                if format == tomstar::table::Format::Csv {
                    statusln!("tomstar: note: step {}: {why}", r.step);
                } else {
                    outln!("step {}: {why}", r.step);
                }
            }
            last = why;
        }
    }
    if let Some(p) = &a.path_out {
        let paths: Vec<tomstar::schema::PathOut> = rows
            .iter()
            .map(|r| {
                tomstar::schema::PathOut::new(
                    "D* Lite",
                    Some(r.step),
                    &r.repair.path,
                    frame.as_ref(),
                )
            })
            .collect();
        write_paths(p, &paths)?;
    }
    if let Some(p) = &a.png {
        // The map as that step saw it: every edit up to the step applied.
        let last = rows.last().map_or(0, |r| r.step);
        let step = a.png_step.unwrap_or(last);
        let row = rows.iter().find(|r| r.step == step).ok_or_else(|| {
            anyhow!(
                "--png-step {step}: the edits have no such step (steps {})",
                rows.iter()
                    .map(|r| r.step.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        let mut seen = problem.map.clone();
        for e in edits.iter().filter(|e| e.step <= step) {
            let cell = if e.obstacle {
                tomstar::map::Cell::Obstacle
            } else {
                tomstar::map::Cell::Free
            };
            seen.set(e.pos, cell);
        }
        let overlay = io::image::Overlay {
            path: &row.repair.path,
            ..Default::default()
        };
        let bytes =
            io::image::write_png(&seen, &overlay).map_err(|e| anyhow!("{}: {e}", p.display()))?;
        io::write_atomic(p, &bytes)?;
        statusln!("wrote {} (step {step})", p.display());
    }
    Ok(0)
}
