//! `tomstar plan`: one path, a summary or one JSON object, optionally a picture.

use super::Failure;
use super::options::*;
use anyhow::anyhow;
use std::path::{Path, PathBuf};
use tomstar::compare;
use tomstar::io;
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::options::Chosen;
use tomstar::planner::{Outcome, PlannerKind, PlannerSpec};
use tomstar::schema::PlanRecord;

/// Arguments of `tomstar plan`.
#[derive(clap::Args)]
pub(super) struct PlanArgs {
    /// The map file (any supported format, detected by content; at most 8192x8192 cells).
    map: PathBuf,
    /// The planner.
    #[arg(long, value_enum, default_value = "astar")]
    planner: Lib<PlannerKind>,
    /// A* heuristic [default: octile].
    #[arg(long, value_enum)]
    heuristic: Option<Lib<Heuristic>>,
    #[command(flatten)]
    opts: PlanOpts,
    /// Print exactly one JSON object (the README's "JSON" section).
    #[arg(long)]
    json: bool,
    /// The same as --json with json (text: the summary, the default).
    #[arg(long, value_enum, conflicts_with = "json")]
    format: Option<TextOrJson>,
    /// Also write a PNG picture of the result.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Also write the path's waypoints (in cells and, where the map has a
    /// world frame, metres) to FILE.csv or FILE.json.
    #[arg(long, value_name = "FILE")]
    path_out: Option<PathBuf>,
}

pub(super) fn exec(a: &PlanArgs) -> Result<u8, Failure> {
    let json = a.json || matches!(a.format, Some(TextOrJson::Json));
    cmd_plan(
        &a.map,
        a.planner.0,
        a.heuristic,
        &a.opts,
        json,
        (a.png.as_deref(), a.path_out.as_deref()),
    )
}

fn cmd_plan(
    path: &Path,
    planner: PlannerKind,
    heuristic: Option<Lib<Heuristic>>,
    opts: &PlanOpts,
    json: bool,
    (png, path_out): (Option<&Path>, Option<&Path>),
) -> Result<u8, Failure> {
    if let Some(p) = png {
        png_name(p)?;
    }
    if let Some(p) = path_out {
        path_out_format(p)?;
    }
    let h = heuristic.map_or(Heuristic::Octile, |h| h.0);
    let spec = PlannerSpec::of(planner, astar_params(opts, h), &tom_params(opts));
    opts.refuse_unread(&[Chosen::new(spec.clone())], heuristic)?;
    let (problem, frame) = load_problem(path, opts, std::slice::from_ref(&spec))?;
    let (result, times) = compare::run_repeated(&problem, &spec, opts.repeat)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    if let Some(png_path) = png {
        let overlay = io::image::Overlay {
            path: &result.path,
            density: result.tom.as_ref().map(|t| t.density.as_slice()),
            marks: None,
        };
        let bytes = io::image::write_png(&problem.map, &overlay)
            .map_err(|e| anyhow!("{}: {e}", png_path.display()))?;
        io::write_atomic(png_path, &bytes)?;
        statusln!(
            "wrote {} ({}x{})",
            png_path.display(),
            problem.map.rows(),
            problem.map.cols()
        );
    }
    if let Some(p) = path_out {
        let paths = [tomstar::schema::PathOut::new(
            &spec.label(),
            None,
            &result.path,
            frame.as_ref(),
        )];
        write_paths(p, &paths)?;
    }
    let time_ms = compare::median(&times);
    if json {
        let row = compare::Row::new(&spec, result.clone(), times.clone(), None);
        let record = PlanRecord::new(
            &path.display().to_string(),
            &problem,
            &spec,
            &row,
            frame.as_ref(),
        );
        outln!("{}", to_json(&record)?);
        return Ok(exit_status(result.outcome));
    }
    let name = match result.heuristic {
        Some(h) => format!("{} ({})", result.planner.name(), h.name()),
        None => result.planner.name().to_string(),
    };
    let work = match (result.expanded, result.iterations) {
        (Some(e), _) => format!("{e} expanded"),
        (None, Some(i)) => format!("{i} iterations"),
        (None, None) => String::new(),
    };
    match result.outcome {
        Outcome::Found => outln!(
            "{name}: path found, length {:.4}{}{}, {} {}, {work}, {:.3} ms (median of {})",
            result.length.unwrap_or(0.0),
            match frame.as_ref() {
                Some(f) => format!(" cells ({:.3} m)", f.metres(result.length.unwrap_or(0.0))),
                None => String::new(),
            },
            match result.cost {
                Some(c) if !problem.map.terrain().is_plain() => format!(", cost {c:.4}"),
                _ => String::new(),
            },
            result.path.len(),
            if result.planner == PlannerKind::Theta {
                "waypoints"
            } else {
                "cells"
            },
            time_ms,
            times.len()
        ),
        Outcome::NoPath => outln!(
            "{name}: no path exists: {} ({work}, {:.3} ms)",
            result.message.as_deref().unwrap_or("none found"),
            time_ms
        ),
        Outcome::PlannerFailed => outln!(
            "{name}: failed: {} ({work}, {:.3} ms)",
            result.message.as_deref().unwrap_or("no path found"),
            time_ms
        ),
    }
    if result.segments.len() > 1 {
        for s in &result.segments {
            match s.length {
                Some(l) => outln!(
                    "  leg {:?} -> {:?}: length {l:.4}{}",
                    s.from,
                    s.to,
                    match frame.as_ref() {
                        Some(f) => format!(" cells ({:.3} m)", f.metres(l)),
                        None => String::new(),
                    }
                ),
                None => outln!("  leg {:?} -> {:?}: no path", s.from, s.to),
            }
        }
    }
    if !result.admissible && result.planner == PlannerKind::AStar {
        outln!("  note: this heuristic is not admissible here; the length may not be optimal");
    }
    if let Some(h) = result
        .hybrid
        .as_ref()
        .filter(|_| !result.segments.is_empty())
    {
        outln!(
            "  hybrid: TOM {:.3} ms ({} iterations{}), corridor {} cells ({:.3} ms), {} widenings, {}, A* {:.3} ms; {}",
            h.tom_ms,
            h.tom_iterations,
            if h.coarsening > 1 {
                format!(
                    ", on the map coarsened by {}{}",
                    h.coarsening,
                    if h.coarse_copy == tomstar::planner::hybrid::CoarseCopy::Pieces {
                        ", doors kept"
                    } else {
                        ""
                    }
                )
            } else {
                String::new()
            },
            h.corridor_cells,
            h.corridor_ms,
            h.widenings,
            if h.fallback {
                "fell back to A* on the whole map"
            } else {
                "no fallback"
            },
            h.astar_ms,
            if h.proven_optimal {
                "proven optimal".to_string()
            } else {
                format!(
                    "not proven optimal: no path is cheaper than {:.4}",
                    h.lower_bound
                )
            }
        );
    }
    if let Some(t) = result.tom.as_ref().filter(|_| !result.segments.is_empty()) {
        outln!(
            "  TOM: mass {} Mmin {}, objective {:.4}, volume {:.4}, {} material cells off the path, {}, {} mass restarts",
            t.mass_mode.name(),
            // The bound the last round used: mass restarts raise the one
            // given, and a reader who gave --mmin should see it was raised.
            match opts.mmin {
                Some(given) if (t.mmin - given).abs() > 1e-12 * given => format!(
                    "{} (--mmin {} raised by the mass restarts)",
                    tomstar::planner::tom::mass_text(t.mmin),
                    tomstar::planner::tom::mass_text(given)
                ),
                _ => tomstar::planner::tom::mass_text(t.mmin),
            },
            t.objective,
            t.volume,
            t.side_cells,
            match (t.converged, t.mass_met) {
                (true, true) => "converged",
                (true, false) => "settled before the mass schedule reached Mmin",
                (false, _) => "stopped at the iteration cap",
            },
            t.rounds
        );
        let tm = &t.timing;
        outln!(
            "  time: assembly {:.1} ms, factor {:.1} ms ({}x), solve {:.1} ms ({} CG its), filter {:.1} ms, OC {:.1} ms, extract {:.1} ms",
            tm.assembly_ms,
            tm.factor_ms,
            tm.factorisations,
            tm.solve_ms,
            tm.cg_iterations,
            tm.filter_ms,
            tm.oc_ms,
            tm.extract_ms
        );
    }
    Ok(exit_status(result.outcome))
}
