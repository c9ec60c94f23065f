//! Command-line interface over the core library (clap at the edge, anyhow for errors).

use anyhow::{Context, anyhow};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tomstar::compare::{self, TableFormat};
use tomstar::io::{self, ReadOptions};
use tomstar::map::{Map, Pos, Problem};
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::tom::fe::LinearSolver;
use tomstar::planner::tom::{MassMode, TomParams};
use tomstar::planner::{AStarParams, PlannerSpec};

/// Prints to stdout, ignoring a closed pipe (`tomstar ... | head`) instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

#[derive(Parser)]
#[command(
    name = "tomstar",
    version,
    about = "A lab for 2D robot path planning: A* versus the Topology Optimization Method.\nWithout a subcommand, opens the map editor."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Clone, Copy, ValueEnum)]
enum CornersArg {
    Cut,
    NoCut,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Table,
    Csv,
    Json,
    Markdown,
}

#[derive(Clone, Copy, ValueEnum)]
enum MassArg {
    Auto,
    Seed,
    Euclidean,
}

#[derive(Clone, Copy, ValueEnum)]
enum SolverArg {
    Direct,
    Recycled,
    Mg,
}

/// How a map file is read: endpoints given from outside, unknown cells.
#[derive(clap::Args, Clone)]
struct MapInput {
    /// Start cell R,C (replaces the map's start; needed for ROS and image maps).
    #[arg(long, value_parser = parse_pos)]
    start: Option<Pos>,
    /// Goal cell R,C.
    #[arg(long, value_parser = parse_pos)]
    goal: Option<Pos>,
    /// Treat unknown cells of ROS maps as free (default: obstacles).
    #[arg(long)]
    unknown_free: bool,
}

impl MapInput {
    fn read(&self, path: &Path) -> Result<Map, io::FileError> {
        io::read_map(
            path,
            ReadOptions {
                unknown_free: self.unknown_free,
                ..Default::default()
            },
        )
    }

    /// Places `--start` / `--goal`; a flag given alone keeps the map's other endpoint.
    fn place(&self, m: Map, path: &Path) -> anyhow::Result<Map> {
        if self.start.is_none() && self.goal.is_none() {
            return Ok(m);
        }
        let own = |kind: tomstar::map::Cell, need: &str| {
            m.find(kind)
                .first()
                .copied()
                .ok_or_else(|| anyhow!("{}: {need}", path.display()))
        };
        let s = match self.start {
            Some(s) => s,
            None => own(
                tomstar::map::Cell::Start,
                "--goal needs --start (the map has no start)",
            )?,
        };
        let g = match self.goal {
            Some(g) => g,
            None => own(
                tomstar::map::Cell::Goal,
                "--start needs --goal (the map has no goal)",
            )?,
        };
        m.with_endpoints(s, g)
            .map_err(|e| anyhow!("{}: {e}", path.display()))
    }
}

/// Options shared by the commands that plan.
#[derive(clap::Args, Clone)]
struct PlanOpts {
    /// 8- or 4-connected moves.
    #[arg(long, default_value_t = 8, value_parser = parse_connectivity)]
    connectivity: u8,
    /// Diagonal rule: cut (the study) or no-cut (both side cells free).
    #[arg(long, value_enum, default_value = "cut")]
    corners: CornersArg,
    /// Runs per planner (times are the median / mean over them).
    #[arg(long, default_value_t = 1)]
    repeat: usize,
    #[command(flatten)]
    input: MapInput,
    /// TOM: minimum mass fraction Mmin (default: from the mass mode).
    #[arg(long)]
    mmin: Option<f64>,
    /// TOM: how Mmin is chosen.
    #[arg(long, value_enum, default_value = "auto")]
    mass: MassArg,
    /// TOM, auto mass: first Mmin as a multiple of the geodesic distance.
    #[arg(long, default_value_t = 1.5)]
    mass_factor: f64,
    /// TOM: iteration cap per leg.
    #[arg(long, default_value_t = 300)]
    max_iter: usize,
    /// TOM: linear solver.
    #[arg(long, value_enum, default_value = "direct")]
    solver: SolverArg,
}

#[derive(Subcommand)]
enum Command {
    /// Plan one path and print a summary (or one JSON object).
    Plan {
        /// The map file (any supported format).
        map: PathBuf,
        /// astar or tom.
        #[arg(long, default_value = "astar")]
        planner: String,
        /// A* heuristic: dijkstra, euclidean, manhattan, octile.
        #[arg(long, default_value = "octile")]
        heuristic: String,
        #[command(flatten)]
        opts: PlanOpts,
        /// Print exactly one JSON object.
        #[arg(long)]
        json: bool,
        /// Also write a PNG picture of the result.
        #[arg(long)]
        png: Option<PathBuf>,
    },
    /// The study's results table for several planners.
    Compare {
        /// The map file.
        map: PathBuf,
        /// Comma-separated: dijkstra,euclidean,manhattan,octile,tom,tom-seed (default: all four A* and tom).
        #[arg(long)]
        planners: Option<String>,
        #[command(flatten)]
        opts: PlanOpts,
        /// Output format.
        #[arg(long, value_enum, default_value = "table")]
        format: FormatArg,
    },
    /// Convert any readable map to the study's .map or to PNG (by OUT's extension).
    Convert {
        /// Input map.
        input: PathBuf,
        /// Output file (.png for a picture, anything else: the study's format).
        output: PathBuf,
        #[command(flatten)]
        map_input: MapInput,
        /// Coarsen by this factor first (start and goal are then placed on the result).
        #[arg(long)]
        coarsen: Option<usize>,
        /// Place start and goal far apart by the benchmark's rule (ends of a
        /// double sweep over the largest free region).
        #[arg(long, conflicts_with_all = ["start", "goal"])]
        far_apart: bool,
    },
    /// Mesh refinement by an integer factor (as the study's editor), or coarsening.
    Refine {
        /// Input map.
        input: PathBuf,
        /// Output map.
        output: PathBuf,
        /// Refinement factor k: obstacles become k x k blocks.
        #[arg(long, conflicts_with = "coarsen", required_unless_present = "coarsen")]
        factor: Option<usize>,
        /// Coarsening factor k: a block is an obstacle if any cell is.
        #[arg(long)]
        coarsen: Option<usize>,
    },
    /// Run a MovingAI scenario file and check every optimal length.
    Scen {
        /// The .scen file.
        scen: PathBuf,
        /// Folder of the maps (default: the scenario's folder).
        #[arg(long)]
        maps: Option<PathBuf>,
        /// Print a line per problem.
        #[arg(long)]
        verbose: bool,
    },
    /// Reproduce the study's tables (writes report.md, CSVs and plots).
    Bench(tomstar::bench::BenchArgs),
    /// Open the map editor, optionally on a file.
    Gui(crate::app::GuiArgs),
}

fn parse_connectivity(s: &str) -> Result<u8, String> {
    match s {
        "8" => Ok(8),
        "4" => Ok(4),
        _ => Err(format!("'{s}' is not 8 or 4")),
    }
}

fn parse_pos(s: &str) -> Result<Pos, String> {
    let (r, c) = s
        .split_once(',')
        .ok_or_else(|| format!("'{s}' is not R,C"))?;
    let r = r
        .trim()
        .parse()
        .map_err(|_| format!("'{r}' is not a row number"))?;
    let c = c
        .trim()
        .parse()
        .map_err(|_| format!("'{c}' is not a column number"))?;
    Ok((r, c))
}

/// An error that maps to an exit status.
struct Failure {
    status: u8,
    error: anyhow::Error,
}

impl From<io::FileError> for Failure {
    fn from(error: io::FileError) -> Self {
        Failure {
            status: 2,
            error: error.into(),
        }
    }
}

impl From<anyhow::Error> for Failure {
    fn from(error: anyhow::Error) -> Self {
        Failure { status: 2, error }
    }
}

/// Runs the CLI; never panics on user input.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            eprintln!("tomstar: {:#}", f.error);
            ExitCode::from(f.status)
        }
    }
}

fn run(cli: Cli) -> Result<u8, Failure> {
    match cli.command {
        None => crate::app::run(crate::app::GuiArgs::default()).map_err(Failure::from),
        Some(Command::Gui(args)) => crate::app::run(args).map_err(Failure::from),
        Some(Command::Plan {
            map,
            planner,
            heuristic,
            opts,
            json,
            png,
        }) => cmd_plan(&map, &planner, &heuristic, &opts, json, png.as_deref()),
        Some(Command::Compare {
            map,
            planners,
            opts,
            format,
        }) => cmd_compare(&map, planners.as_deref(), &opts, format),
        Some(Command::Convert {
            input,
            output,
            map_input,
            coarsen,
            far_apart,
        }) => {
            let mut m = map_input.read(&input)?;
            if let Some(k) = coarsen {
                m = m
                    .coarsen(k)
                    .map_err(|e| anyhow!("{}: {e}", input.display()))?;
            }
            m = map_input.place(m, &input)?;
            if far_apart {
                m = tomstar::bench::realmap::place_far_apart(&m).ok_or_else(|| {
                    anyhow!(
                        "{}: no free region to place start and goal in",
                        input.display()
                    )
                })?;
            }
            io::save_map(&output, &m)?;
            outln!("wrote {} ({}x{})", output.display(), m.rows(), m.cols());
            Ok(0)
        }
        Some(Command::Refine {
            input,
            output,
            factor,
            coarsen,
        }) => {
            let m = io::read_map(&input, ReadOptions::default())?;
            let out = match (factor, coarsen) {
                (Some(k), _) => m.refine(k),
                (None, Some(k)) => m.coarsen(k),
                (None, None) => return Err(anyhow!("give --factor K or --coarsen K").into()),
            }
            .map_err(|e| anyhow!("{}: {e}", input.display()))?;
            io::save_map(&output, &out)?;
            outln!("wrote {} ({}x{})", output.display(), out.rows(), out.cols());
            Ok(0)
        }
        Some(Command::Scen {
            scen,
            maps,
            verbose,
        }) => {
            let summary = tomstar::bench::run_scen(&scen, maps.as_deref(), verbose)?;
            out!("{}", summary.report());
            Ok(if summary.mismatches.is_empty() { 0 } else { 1 })
        }
        Some(Command::Bench(args)) => {
            tomstar::bench::run_bench(&args)?;
            Ok(0)
        }
    }
}

fn load_problem(path: &Path, opts: &PlanOpts) -> anyhow::Result<Problem> {
    let m = opts.input.place(opts.input.read(path)?, path)?;
    m.problem().map_err(|e| anyhow!("{}: {e}", path.display()))
}

fn astar_params(opts: &PlanOpts, heuristic: Heuristic) -> AStarParams {
    AStarParams {
        heuristic,
        connectivity: if opts.connectivity == 4 {
            Connectivity::Four
        } else {
            Connectivity::Eight
        },
        corners: match opts.corners {
            CornersArg::Cut => Corners::Cut,
            CornersArg::NoCut => Corners::NoCut,
        },
    }
}

fn tom_params(opts: &PlanOpts) -> TomParams {
    TomParams {
        mmin: opts.mmin,
        mass: match opts.mass {
            MassArg::Auto => MassMode::Auto,
            MassArg::Seed => MassMode::Seed,
            MassArg::Euclidean => MassMode::Euclidean,
        },
        max_iterations: opts.max_iter.max(1),
        auto_mass_factor: opts.mass_factor,
        solver: match opts.solver {
            SolverArg::Direct => LinearSolver::Direct,
            SolverArg::Recycled => LinearSolver::Recycled,
            SolverArg::Mg => LinearSolver::Mg,
        },
        ..TomParams::default()
    }
}

fn cmd_plan(
    path: &Path,
    planner: &str,
    heuristic: &str,
    opts: &PlanOpts,
    json: bool,
    png: Option<&Path>,
) -> Result<u8, Failure> {
    let h = Heuristic::parse(heuristic).ok_or_else(|| {
        anyhow!("unknown heuristic '{heuristic}' (expected dijkstra, euclidean, manhattan, octile)")
    })?;
    let spec = match planner {
        "astar" => PlannerSpec::AStar(astar_params(opts, h)),
        "tom" => PlannerSpec::Tom(tom_params(opts)),
        other => return Err(anyhow!("unknown planner '{other}' (expected astar or tom)").into()),
    };
    let problem = load_problem(path, opts)?;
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
    }
    let time_ms = compare::median(&times);
    if json {
        let mut v = serde_json::json!({
            "planner": result.planner,
            "heuristic": result.heuristic,
            "found": result.found,
            "length": result.length,
            "expanded": result.expanded,
            "generated": result.generated,
            "iterations": result.iterations,
            "time_ms": time_ms,
            "times_ms": times,
            "path": result.path.iter().map(|&(r, c)| [r, c]).collect::<Vec<_>>(),
            "segments": result.segments,
            "admissible": result.admissible,
            "message": result.message,
        });
        if let (Some(t), Some(obj)) = (&result.tom, v.as_object_mut()) {
            obj.insert("mmin".into(), t.mmin.into());
            obj.insert("mass_mode".into(), t.mass_mode.clone().into());
            obj.insert("objective".into(), t.objective.into());
            obj.insert("volume".into(), t.volume.into());
            obj.insert("side_cells".into(), t.side_cells.into());
            obj.insert(
                "timing".into(),
                serde_json::to_value(t.timing).context("timing")?,
            );
        }
        outln!("{v}");
    } else {
        let name = match &result.heuristic {
            Some(h) => format!("{} ({h})", result.planner),
            None => result.planner.clone(),
        };
        if result.found {
            outln!(
                "{name}: path found, length {:.4}, {} cells, {} iterations, {:.3} ms (median of {})",
                result.length.unwrap_or(0.0),
                result.path.len(),
                result.iterations,
                time_ms,
                times.len()
            );
        } else {
            outln!(
                "{name}: no path: {} ({} iterations, {:.3} ms)",
                result.message.as_deref().unwrap_or("none found"),
                result.iterations,
                time_ms
            );
        }
        if result.segments.len() > 1 {
            for s in &result.segments {
                outln!("  leg {:?} -> {:?}: length {:.4}", s.from, s.to, s.length);
            }
        }
        if !result.admissible && result.planner == "astar" {
            outln!("  note: this heuristic is not admissible here; the length may not be optimal");
        }
        if let Some(t) = result.tom.as_ref().filter(|_| result.iterations > 0) {
            outln!(
                "  TOM: mass {} Mmin {:.5}, objective {:.4}, volume {:.4}, {} material cells off the path",
                t.mass_mode,
                t.mmin,
                t.objective,
                t.volume,
                t.side_cells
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
    }
    Ok(if result.found { 0 } else { 1 })
}

fn cmd_compare(
    path: &Path,
    planners: Option<&str>,
    opts: &PlanOpts,
    format: FormatArg,
) -> Result<u8, Failure> {
    let astar = astar_params(opts, Heuristic::Octile);
    let tom = tom_params(opts);
    let specs = match planners {
        Some(list) => compare::parse_planners(list, astar, &tom).map_err(|e| anyhow!(e))?,
        None => {
            let mut v = compare::default_planners(astar.connectivity, astar.corners);
            if let Some(PlannerSpec::Tom(t)) = v.last_mut() {
                *t = tom.clone();
            }
            v
        }
    };
    if specs.is_empty() {
        return Err(anyhow!("no planners given").into());
    }
    let problem = load_problem(path, opts)?;
    let rows = compare::compare(&problem, &specs, opts.repeat, astar.corners)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let f = match format {
        FormatArg::Table => TableFormat::Table,
        FormatArg::Csv => TableFormat::Csv,
        FormatArg::Json => TableFormat::Json,
        FormatArg::Markdown => TableFormat::Markdown,
    };
    out!("{}", compare::format_table(&rows, f));
    if f == TableFormat::Json {
        outln!("");
    }
    Ok(if rows.iter().any(|r| r.result.found) {
        0
    } else {
        1
    })
}
