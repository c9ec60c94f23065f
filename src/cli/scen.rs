//! `tomstar scen`: a MovingAI scenario file, every optimal length checked.

use super::Failure;
use super::values::Lib;
use std::path::PathBuf;
use tomstar::bench::ScenPlanner;

/// Arguments of `tomstar scen`.
#[derive(clap::Args)]
pub(super) struct ScenArgs {
    /// The .scen file.
    scen: PathBuf,
    /// Folder of the maps (default: the scenario's folder).
    #[arg(long)]
    maps: Option<PathBuf>,
    /// Print a line per problem (tab-separated, after a header line).
    #[arg(long)]
    verbose: bool,
    /// The planner (both 8-connected without corner cutting, the benchmark's rule).
    #[arg(long, value_enum, default_value = "astar")]
    planner: Lib<ScenPlanner>,
    /// Worker threads (default: every core; capped at the cores and the problems); 1 for timing runs.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    jobs: Option<u32>,
    /// Solve on one thread first and report the speed-up as the wall time
    /// on one thread over the wall time on --jobs threads.
    #[arg(long)]
    baseline: bool,
    /// Print exactly one JSON object: file, planner, problems, matched,
    /// mismatched, search_ms (summed), wall_ms, jobs, speedup (with
    /// --baseline, else null), search_over_wall, wall_one_ms, precompute_ms, expanded.
    #[arg(long, conflicts_with = "verbose")]
    json: bool,
    /// The same as --json with json (text: the report, the default).
    #[arg(long, value_enum, conflicts_with_all = ["json", "verbose"])]
    format: Option<super::options::TextOrJson>,
}

pub(super) fn exec(a: &ScenArgs) -> Result<u8, Failure> {
    let options = tomstar::bench::ScenOptions {
        baseline: a.baseline,
        planner: a.planner.0,
        jobs: a.jobs.map(|j| j as usize),
    };
    let verbose = a.verbose;
    // The header with the first line: on bad input stdout stays empty.
    let mut header = verbose;
    let summary = tomstar::bench::run_scen(&a.scen, a.maps.as_deref(), &options, &mut |line| {
        if header {
            outln!("{}", tomstar::bench::ScenLine::TSV_HEADER);
            header = false;
        }
        if verbose {
            outln!("{}", line.tsv());
        }
    })?;
    if a.json || matches!(a.format, Some(super::options::TextOrJson::Json)) {
        outln!("{}", super::options::to_json(&summary.record())?);
    } else {
        out!("{}", summary.report());
    }
    Ok(if summary.mismatches.is_empty() { 0 } else { 1 })
}
