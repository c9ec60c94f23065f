//! Command-line interface over the core library (clap at the edge, anyhow for errors).

use anyhow::anyhow;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tomstar::compare::{self, TableFormat};
use tomstar::io::{self, ReadOptions};
use tomstar::map::{Map, MapError, Pos, Problem};
use tomstar::planner::LinearSolver;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::hybrid::HybridParams;
use tomstar::planner::tom::{MassMode, TomParams};
use tomstar::planner::{AStarParams, Outcome, PlanResult, PlannerKind, PlannerSpec};
use tomstar::terrain::Inflation;

/// Prints to stdout, ignoring a closed pipe (`tomstar ... | head`) instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}
/// Status lines (what was written where) go to stderr, so that a map written
/// to `/dev/stdout` stays clean for the next program in a pipe.
macro_rules! statusln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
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
enum PlannerArg {
    /// A* (Dijkstra with --heuristic dijkstra).
    Astar,
    /// The Topology Optimization Method.
    Tom,
    /// Jump Point Search (8-connected, no corner cutting; A*'s optimal lengths).
    Jps,
    /// Lazy Theta*: any-angle waypoints (8-connected, no corner cutting).
    Theta,
    /// TOM's corridor, then A* in it (complete; --connectivity and --corners apply).
    Hybrid,
}

#[derive(Clone, Copy, ValueEnum)]
enum HeuristicArg {
    /// Zero: Dijkstra's algorithm.
    #[value(alias = "zero")]
    Dijkstra,
    /// Straight-line distance.
    #[value(alias = "straight", alias = "straight-line")]
    Euclidean,
    /// |dr| + |dc| (not admissible 8-connected).
    Manhattan,
    /// Octile distance (the study's "Diagonal").
    #[value(alias = "diagonal")]
    Octile,
}

impl From<HeuristicArg> for Heuristic {
    fn from(h: HeuristicArg) -> Heuristic {
        match h {
            HeuristicArg::Dijkstra => Heuristic::Dijkstra,
            HeuristicArg::Euclidean => Heuristic::Euclidean,
            HeuristicArg::Manhattan => Heuristic::Manhattan,
            HeuristicArg::Octile => Heuristic::Octile,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ScenPlannerArg {
    Astar,
    Jps,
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
    Auto,
    Direct,
    Recycled,
    Mg,
}

/// How a map file is read: endpoints given from outside, unknown cells.
#[derive(clap::Args, Clone)]
struct MapInput {
    /// Start cell R,C: row and column from 0, row 0 at the top (replaces the
    /// map's start; needed for ROS and image maps).
    #[arg(long, value_parser = parse_pos, allow_hyphen_values = true)]
    start: Option<Pos>,
    /// Goal cell R,C.
    #[arg(long, value_parser = parse_pos, allow_hyphen_values = true)]
    goal: Option<Pos>,
    /// Place start and goal far apart by the benchmark's rule (the ends of a
    /// double sweep over the largest free region).
    #[arg(long, conflicts_with_all = ["start", "goal"])]
    far_apart: bool,
    /// Treat unknown cells of ROS maps as free (default: obstacles).
    #[arg(long)]
    unknown_free: bool,
    /// ROS maps: grey levels between the free and occupied thresholds become
    /// free cells costing 1 (light) up to MAX (dark), instead of unknown.
    #[arg(long, value_name = "MAX", value_parser = parse_cost)]
    grey_costs: Option<f32>,
}

impl MapInput {
    fn read(&self, path: &Path) -> anyhow::Result<Map> {
        // The occupancy options mean something only for ROS maps and PGMs:
        // on another format they are refused rather than ignored.
        let ros_only = [
            (self.unknown_free, "--unknown-free"),
            (self.grey_costs.is_some(), "--grey-costs"),
        ];
        let bytes = io::read_bytes(path)?;
        if let Some((_, name)) = ros_only.iter().find(|(given, _)| *given)
            && !matches!(io::detect(&bytes), io::Format::RosYaml | io::Format::Pgm)
        {
            return Err(anyhow!(
                "{}: {name} applies to ROS maps (YAML + PGM) and PGM images only",
                path.display()
            ));
        }
        Ok(io::parse_map(
            path,
            &bytes,
            ReadOptions {
                unknown_free: self.unknown_free,
                grey_costs: self.grey_costs,
                ..Default::default()
            },
        )?)
    }

    /// Places `--start` / `--goal` (a flag given alone keeps the map's other
    /// endpoint) or `--far-apart`, the latter under the planners' strictest
    /// move rule (`rules`), so that every planner of the run can connect them.
    fn place(&self, m: Map, path: &Path, rules: (Connectivity, Corners)) -> anyhow::Result<Map> {
        if self.far_apart {
            return tomstar::bench::realmap::place_far_apart_under(&m, rules).ok_or_else(|| {
                anyhow!(
                    "{}: no free region to place start and goal in",
                    path.display()
                )
            });
        }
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

/// The terrain options of the commands that plan (`plan`, `compare`,
/// `replan`): each replaces what the map file says.
#[derive(clap::Args, Clone)]
struct TerrainArgs {
    /// Cell costs: a CSV of reals >= 1, one row per map row, the map's shape
    /// (values on obstacle cells are ignored). Replaces the map file's costs.
    #[arg(long, value_name = "COSTS.csv")]
    costs: Option<PathBuf>,
    /// The robot's radius in cells (a real >= 0): cells whose centre is within
    /// it of an obstacle cell's centre are blocked. Replaces the map file's.
    #[arg(long, value_name = "R", value_parser = parse_clearance, allow_hyphen_values = true)]
    clearance: Option<f64>,
    /// Soft costs near obstacles, as Nav2's inflation layer: a cell at
    /// distance d <= RADIUS from an obstacle costs 4 exp(-SCALE (d - R)) more.
    #[arg(long, value_name = "RADIUS,SCALE", value_parser = parse_inflation, allow_hyphen_values = true)]
    inflation: Option<Inflation>,
}

impl TerrainArgs {
    /// Puts the options given into `m`'s terrain (before the endpoints are
    /// placed, so that --far-apart places them where the robot fits).
    fn apply(&self, m: &mut Map, path: &Path) -> anyhow::Result<()> {
        let mut terrain = m.terrain().clone();
        if let Some(c) = &self.costs {
            terrain.costs = Some(io::read_costs(c, m)?);
        }
        if let Some(r) = self.clearance {
            terrain.clearance = r;
        }
        if let Some(i) = self.inflation {
            terrain.inflation = Some(i);
        }
        m.set_terrain(terrain)
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        Ok(())
    }
}

/// Options shared by the commands that plan. Options a planner does not use
/// are refused when that planner runs alone (never silently ignored).
#[derive(clap::Args, Clone)]
struct PlanOpts {
    /// A*: 8- or 4-connected moves [default: 8].
    #[arg(long, value_parser = parse_connectivity)]
    connectivity: Option<Connectivity>,
    /// A*: diagonal rule, cut (the study) or no-cut (both side cells free) [default: cut].
    #[arg(long, value_enum)]
    corners: Option<CornersArg>,
    /// Runs per planner, at least 1 (times are the median / mean over them).
    #[arg(long, default_value_t = 1, value_parser = parse_repeat)]
    repeat: usize,
    #[command(flatten)]
    input: MapInput,
    #[command(flatten)]
    terrain: TerrainArgs,
    /// TOM: minimum mass fraction Mmin, in (0, 1] (default: from the mass mode).
    #[arg(long, value_parser = parse_mmin)]
    mmin: Option<f64>,
    /// TOM: how Mmin is chosen [default: auto].
    #[arg(long, value_enum)]
    mass: Option<MassArg>,
    /// TOM, auto mass: first Mmin as a multiple of the geodesic distance [default: 1.5].
    #[arg(long, value_parser = parse_positive)]
    mass_factor: Option<f64>,
    /// TOM: iteration cap per leg, at least 1 [default: 300].
    #[arg(long, value_parser = parse_repeat)]
    max_iter: Option<usize>,
    /// TOM: linear solver (auto: multigrid CG; direct in auto mode where most of the map is walled off or CG is slow) [default: auto].
    #[arg(long, value_enum)]
    solver: Option<SolverArg>,
}

impl PlanOpts {
    /// The A*-only options given on the command line.
    fn astar_only(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.connectivity.is_some_and(|c| c != Connectivity::Eight) {
            v.push("--connectivity 4");
        }
        if matches!(self.corners, Some(CornersArg::NoCut)) {
            v.push("--corners no-cut");
        }
        v
    }

    /// The TOM-only options given on the command line.
    fn tom_only(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        for (given, name) in [
            (self.mmin.is_some(), "--mmin"),
            (self.mass.is_some(), "--mass"),
            (self.mass_factor.is_some(), "--mass-factor"),
            (self.max_iter.is_some(), "--max-iter"),
            (self.solver.is_some(), "--solver"),
        ] {
            if given {
                v.push(name);
            }
        }
        v
    }
}

/// Arguments of `tomstar bench`.
#[derive(Debug, Clone, clap::Args)]
struct BenchArgs {
    /// A folder with the study's maps to use instead of the compiled-in ones.
    #[arg(long)]
    maps: Option<PathBuf>,
    /// Runs per measurement (the study averaged 10).
    #[arg(long, default_value_t = 10)]
    repeat: usize,
    /// Side lengths of the refinement series, multiples of 40 (default 40,80,...,240,480,960).
    #[arg(long, value_delimiter = ',')]
    sizes: Option<Vec<usize>>,
    /// Output folder.
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
    /// Fewer repeats (2) and sizes up to 240.
    #[arg(long)]
    quick: bool,
    /// A folder of ROS maps (a YAML and its image, in the folder or its subfolders).
    #[arg(long, conflicts_with = "no_realmaps")]
    realmaps: Option<PathBuf>,
    /// Leave out Tables 4.8-4.9 (the real maps).
    #[arg(long)]
    no_realmaps: bool,
    /// Run only these sections of the report (comma-separated; default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    only: Vec<BenchSectionArg>,
    /// The same as `--only hybrid` (kept for older scripts).
    #[arg(long, hide = true)]
    only_hybrid: bool,
}

/// A section of `tomstar bench`'s report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BenchSectionArg {
    /// The study's Tables 4.1-4.9: its cases, the refinement series, the real maps.
    Study,
    /// JPS and Theta* against A* ("More planners").
    Planners,
    /// D* Lite repairs against A* from scratch.
    Replan,
    /// Terrain costs and clearance.
    Terrain,
    /// The hybrid TOM -> A* against A*.
    Hybrid,
}

impl From<BenchSectionArg> for tomstar::bench::BenchSection {
    fn from(s: BenchSectionArg) -> Self {
        use tomstar::bench::BenchSection as S;
        match s {
            BenchSectionArg::Study => S::Study,
            BenchSectionArg::Planners => S::Planners,
            BenchSectionArg::Replan => S::Replan,
            BenchSectionArg::Terrain => S::Terrain,
            BenchSectionArg::Hybrid => S::Hybrid,
        }
    }
}

impl BenchArgs {
    fn config(&self) -> tomstar::bench::BenchConfig {
        let base = if self.quick {
            tomstar::bench::BenchConfig::quick()
        } else {
            tomstar::bench::BenchConfig::full()
        };
        tomstar::bench::BenchConfig {
            maps: self.maps.clone(),
            repeat: if self.quick { base.repeat } else { self.repeat },
            sizes: self.sizes.clone().unwrap_or(base.sizes),
            out: self.out.clone(),
            realmaps: self.realmaps.clone(),
            skip_realmaps: self.no_realmaps,
            only: self
                .only
                .iter()
                .map(|&s| s.into())
                .chain(
                    self.only_hybrid
                        .then_some(tomstar::bench::BenchSection::Hybrid),
                )
                .collect(),
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Plan one path and print a summary (or one JSON object).
    Plan {
        /// The map file (any supported format).
        map: PathBuf,
        /// The planner.
        #[arg(long, value_enum, default_value = "astar")]
        planner: PlannerArg,
        /// A* heuristic [default: octile].
        #[arg(long, value_enum)]
        heuristic: Option<HeuristicArg>,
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
        /// Comma-separated: dijkstra,euclidean,manhattan,octile,jps,theta,hybrid,tom,tom-seed,tom-euclidean (default: all four A* and tom).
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
        /// Output file (.png for a picture, anything else: the study's format,
        /// or the terrain map format when the map has costs, clearance or inflation).
        output: PathBuf,
        #[command(flatten)]
        map_input: MapInput,
        /// Coarsen by this factor first (start and goal are then placed on the result).
        #[arg(long)]
        coarsen: Option<usize>,
    },
    /// Mesh refinement by an integer factor (as the study's editor), or coarsening.
    #[command(group = clap::ArgGroup::new("how").required(true).multiple(false))]
    Refine {
        /// Input map.
        input: PathBuf,
        /// Output map.
        output: PathBuf,
        /// Refinement factor k: obstacles become k x k blocks.
        #[arg(long, group = "how")]
        factor: Option<usize>,
        /// Coarsening factor k: a block is an obstacle if any cell is (a
        /// side that k does not divide loses its last partial block).
        #[arg(long, group = "how")]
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
        /// The planner (both 8-connected without corner cutting, the benchmark's rule).
        #[arg(long, value_enum, default_value = "astar")]
        planner: ScenPlannerArg,
        /// Worker threads (default: every core); 1 for timing runs.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
        jobs: Option<u32>,
        /// Solve on one thread first and report the speed-up as the wall time
        /// on one thread over the wall time on --jobs threads.
        #[arg(long)]
        baseline: bool,
        /// Print exactly one JSON object: problems, matched, mismatched,
        /// search_ms (summed), wall_ms, jobs, speedup, wall_one_ms, precompute_ms, expanded.
        #[arg(long, conflicts_with = "verbose")]
        json: bool,
    },
    /// Plan, then repair the path after each step of cell edits (D* Lite),
    /// beside A* from scratch on the same map.
    Replan {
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
        corners: Option<CornersArg>,
        #[command(flatten)]
        input: MapInput,
        #[command(flatten)]
        terrain: TerrainArgs,
        /// One JSON object per step, one per line: step, found, length (geometric),
        /// cost, path, expanded, time_ms, scratch_length, scratch_cost,
        /// scratch_expanded, scratch_time_ms.
        #[arg(long)]
        json: bool,
    },
    /// Reproduce the study's tables (writes report.md, CSVs and plots).
    Bench(BenchArgs),
    /// Open the map editor, optionally on a file.
    Gui(crate::app::GuiArgs),
}

fn parse_connectivity(s: &str) -> Result<Connectivity, String> {
    match s {
        "8" => Ok(Connectivity::Eight),
        "4" => Ok(Connectivity::Four),
        _ => Err(format!("'{s}' is not 8 or 4")),
    }
}

fn parse_repeat(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("'{s}' is not a whole number of at least 1")),
    }
}

fn parse_mmin(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x <= 1.0 => Ok(x),
        _ => Err(format!(
            "'{s}' is not a mass fraction in (0, 1] (above 0, at most 1)"
        )),
    }
}

fn parse_cost(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(x) if x >= 1.0 && x.is_finite() => Ok(x),
        _ => Err(format!("'{s}' is not a cost: a finite number >= 1")),
    }
}

fn parse_clearance(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x >= 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!(
            "'{s}' is not a clearance: a finite number of cells >= 0"
        )),
    }
}

fn parse_inflation(s: &str) -> Result<Inflation, String> {
    let bad = || format!("'{s}' is not RADIUS,SCALE: two finite numbers >= 0, e.g. 5,0.8");
    let (r, k) = s.split_once(',').ok_or_else(bad)?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x >= 0.0)
            .ok_or_else(bad)
    };
    Ok(Inflation {
        radius: num(r)?,
        scale: num(k)?,
    })
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

/// A cell `R,C`: row and column from 0, row 0 at the top.
fn parse_pos(s: &str) -> Result<Pos, String> {
    let (r, c) = s
        .split_once(',')
        .ok_or_else(|| format!("'{s}' is not R,C (row,column from 0)"))?;
    let coordinate = |v: &str, what: &str| -> Result<usize, String> {
        let v = v.trim();
        if let Ok(n) = v.parse::<i64>()
            && n < 0
        {
            return Err(format!(
                "{what} {n} is outside the map (rows and columns count from 0)"
            ));
        }
        v.parse()
            .map_err(|_| format!("'{v}' is not a {what} number"))
    };
    Ok((coordinate(r, "row")?, coordinate(c, "column")?))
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
            eprintln!("tomstar: {}", one_line(&f.error));
            ExitCode::from(f.status)
        }
    }
}

/// The error and its causes on one line, each cause once (a file error's
/// message already ends with the OS error it wraps).
fn one_line(error: &anyhow::Error) -> String {
    let mut msg = error.to_string();
    for cause in error.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg += ": ";
            msg += &c;
        }
    }
    msg.replace('\n', " ")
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
        }) => cmd_plan(&map, planner, heuristic, &opts, json, png.as_deref()),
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
        }) => {
            refuse_other_pictures(&output)?;
            let mut m = map_input.read(&input)?;
            if let Some(k) = coarsen {
                m = m
                    .coarsen(k)
                    .map_err(|e| anyhow!("{}: {e}", input.display()))?;
            }
            // No planner runs: the study's rule.
            m = map_input.place(m, &input, (Connectivity::Eight, Corners::Cut))?;
            io::save_map(&output, &m)?;
            statusln!("wrote {} ({}x{})", output.display(), m.rows(), m.cols());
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
            statusln!("wrote {} ({}x{})", output.display(), out.rows(), out.cols());
            Ok(0)
        }
        Some(Command::Scen {
            scen,
            maps,
            verbose,
            planner,
            jobs,
            baseline,
            json,
        }) => {
            let options = tomstar::bench::ScenOptions {
                baseline,
                planner: match planner {
                    ScenPlannerArg::Astar => tomstar::bench::ScenPlanner::AStar,
                    ScenPlannerArg::Jps => tomstar::bench::ScenPlanner::Jps,
                },
                jobs: jobs.map(|j| j as usize),
            };
            let summary =
                tomstar::bench::run_scen(&scen, maps.as_deref(), &options, &mut |line| {
                    if verbose {
                        outln!("{}", line.tsv());
                    }
                })?;
            if json {
                outln!("{}", summary.json());
            } else {
                out!("{}", summary.report());
            }
            Ok(if summary.mismatches.is_empty() { 0 } else { 1 })
        }
        Some(Command::Bench(args)) => cmd_bench(&args),
        Some(Command::Replan {
            map,
            edits,
            connectivity,
            corners,
            input,
            terrain,
            json,
        }) => cmd_replan(&map, &edits, connectivity, corners, &input, &terrain, json),
    }
}

/// `tomstar replan`: every step runs (exit 0), found or not.
fn cmd_replan(
    map: &Path,
    edits: &Path,
    connectivity: Option<Connectivity>,
    corners: Option<CornersArg>,
    input: &MapInput,
    terrain: &TerrainArgs,
    json: bool,
) -> Result<u8, Failure> {
    use tomstar::planner::replan;
    let mut m = input.read(map)?;
    terrain.apply(&mut m, map)?;
    let corners = match corners {
        None | Some(CornersArg::Cut) => Corners::Cut,
        Some(CornersArg::NoCut) => Corners::NoCut,
    };
    let connectivity = connectivity.unwrap_or_default();
    let m = input.place(m, map, (connectivity, corners))?;
    let problem = m.problem().map_err(|e| match e {
        MapError::NoStart | MapError::NoGoal => anyhow!(
            "{}: {e}: give --start R,C and --goal R,C (row, column from 0), or --far-apart",
            map.display()
        ),
        e => anyhow!("{}: {e}", map.display()),
    })?;
    let edits = io::edits::read(edits, &problem)?;
    let mut rows = Vec::new();
    replan::run(&problem, &edits, connectivity, corners, |step| {
        if json {
            outln!("{}", replan::step_json(step));
        } else {
            rows.push(step.clone());
        }
    })
    .map_err(|e| anyhow!("{}: {e}", map.display()))?;
    if !json {
        out!(
            "{}",
            tomstar::table::render(&replan::STEP_COLUMNS, &rows, tomstar::table::Format::Table)
        );
    }
    Ok(0)
}

/// Pictures are written as PNG only: another picture extension is refused
/// rather than filled with PNG bytes (or the study's text format).
fn refuse_other_pictures(out: &Path) -> anyhow::Result<()> {
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("jpg" | "jpeg" | "gif" | "bmp" | "tif" | "tiff" | "webp") => Err(anyhow!(
            "{}: tomstar writes pictures as PNG only: give a name ending in .png",
            out.display()
        )),
        _ => Ok(()),
    }
}

/// Reads, prices and places the problem for `specs` (their strictest move
/// rule places `--far-apart`).
fn load_problem(path: &Path, opts: &PlanOpts, specs: &[PlannerSpec]) -> anyhow::Result<Problem> {
    let mut m = opts.input.read(path)?;
    opts.terrain.apply(&mut m, path)?;
    let rules = tomstar::bench::realmap::strictest_rules(specs.iter().map(PlannerSpec::rules));
    let m = opts.input.place(m, path, rules)?;
    m.problem().map_err(|e| match e {
        MapError::NoStart | MapError::NoGoal => anyhow!(
            "{}: {e}: give --start R,C and --goal R,C (row, column from 0), or --far-apart",
            path.display()
        ),
        e => anyhow!("{}: {e}", path.display()),
    })
}

fn astar_params(opts: &PlanOpts, heuristic: Heuristic) -> AStarParams {
    AStarParams {
        heuristic,
        connectivity: opts.connectivity.unwrap_or_default(),
        corners: match opts.corners {
            None | Some(CornersArg::Cut) => Corners::Cut,
            Some(CornersArg::NoCut) => Corners::NoCut,
        },
    }
}

fn tom_params(opts: &PlanOpts) -> TomParams {
    let d = TomParams::default();
    TomParams {
        mmin: opts.mmin,
        mass: match opts.mass {
            None | Some(MassArg::Auto) => MassMode::Auto,
            Some(MassArg::Seed) => MassMode::Seed,
            Some(MassArg::Euclidean) => MassMode::Euclidean,
        },
        max_iterations: opts.max_iter.unwrap_or(d.max_iterations),
        auto_mass_factor: opts.mass_factor.unwrap_or(d.auto_mass_factor),
        solver: match opts.solver {
            None | Some(SolverArg::Auto) => LinearSolver::Auto,
            Some(SolverArg::Direct) => LinearSolver::Direct,
            Some(SolverArg::Recycled) => LinearSolver::Recycled,
            Some(SolverArg::Mg) => LinearSolver::Mg,
        },
        ..d
    }
}

/// Refuses options that none of the chosen planners uses.
fn refuse_unused(
    opts: &PlanOpts,
    astar: bool,
    tom: bool,
    heuristic_given: bool,
) -> anyhow::Result<()> {
    if !astar {
        let mut unused = opts.astar_only();
        if heuristic_given {
            unused.push("--heuristic");
        }
        if let Some(first) = unused.first() {
            return Err(anyhow!(
                "{first} applies to A* only: TOM plans 8-connected with corner cutting (the study's rule)"
            ));
        }
    }
    if !tom && let Some(first) = opts.tom_only().first() {
        return Err(anyhow!(
            "{first} applies to TOM only, and no TOM planner runs"
        ));
    }
    Ok(())
}

/// JPS and Theta* plan 8-connected without corner cutting (MovingAI's rule):
/// `--corners cut` and `--connectivity 4` are refused rather than ignored.
/// `who` is the sentence's subject and verb ("it plans", "they plan").
fn refuse_other_moves(opts: &PlanOpts, name: &str, who: &str) -> anyhow::Result<()> {
    let rule =
        "8-connected without corner cutting (MovingAI's rule; --corners no-cut is its default)";
    if matches!(opts.corners, Some(CornersArg::Cut)) {
        return Err(anyhow!(
            "--corners cut is not supported by {name}: {who} {rule}; its pruning (JPS) and line-of-sight rule (Theta*) are only correct without corner cutting"
        ));
    }
    if opts.connectivity == Some(Connectivity::Four) {
        return Err(anyhow!(
            "--connectivity 4 is not supported by {name}: {who} {rule}"
        ));
    }
    Ok(())
}

/// [`refuse_other_moves`] for `plan --planner jps|theta`, and `--heuristic`
/// and TOM's options, which they do not take either.
fn refuse_for_no_cut(opts: &PlanOpts, name: &str, heuristic_given: bool) -> anyhow::Result<()> {
    refuse_other_moves(opts, name, "it plans")?;
    if heuristic_given {
        return Err(anyhow!(
            "--heuristic applies to A* only: {name} uses its own (octile for jps, Euclidean for theta)"
        ));
    }
    if let Some(first) = opts.tom_only().first() {
        return Err(anyhow!(
            "{first} applies to TOM only, and no TOM planner runs"
        ));
    }
    Ok(())
}

/// The hybrid plans with A*'s moves and corner rule and its own TOM settings
/// (see `planner::hybrid::HybridParams`): `--heuristic` and TOM's options are
/// refused rather than ignored.
fn refuse_for_hybrid(opts: &PlanOpts, heuristic_given: bool) -> anyhow::Result<()> {
    if heuristic_given {
        return Err(anyhow!(
            "--heuristic applies to A* only: hybrid searches its corridor with the octile (8-connected) or Manhattan (4-connected) heuristic"
        ));
    }
    if let Some(first) = opts.tom_only().first() {
        return Err(anyhow!(
            "{first} applies to TOM only: hybrid runs TOM with its own settings (a few iterations, a generous mass)"
        ));
    }
    Ok(())
}

/// The exit status of a plan: 0 found, 1 no path exists, 3 the planner
/// failed although a path exists.
fn exit_status(outcome: Outcome) -> u8 {
    match outcome {
        Outcome::Found => 0,
        Outcome::NoPath => 1,
        Outcome::PlannerFailed => 3,
    }
}

fn pos_json(p: Pos) -> serde_json::Value {
    serde_json::json!([p.0, p.1])
}

/// The one JSON object of `plan --json` (every key always present, `null`
/// where it does not apply; documented in the README).
fn plan_json(
    path: &Path,
    problem: &Problem,
    spec: &PlannerSpec,
    result: &PlanResult,
    times: &[f64],
) -> serde_json::Value {
    let (connectivity, corners) = spec.rules();
    let tom = result.tom.as_ref();
    let hybrid = result.hybrid.as_ref();
    // TOM's numbers exist only once a leg has run.
    let ran = tom.filter(|_| !result.segments.is_empty());
    serde_json::json!({
        "map": {
            "file": path.display().to_string(),
            "rows": problem.rows(),
            "cols": problem.cols(),
        },
        "units": {
            "cells": "[row, col], 0-based, row 0 at the top",
            "length": "cells: 1 per straight step, sqrt 2 per diagonal",
            "cost": "per step its length x the mean of its two cells' costs (= length on uniform ground)",
            "time": "ms",
        },
        "start": pos_json(problem.start),
        "goal": pos_json(problem.goal),
        "stops": problem.stops.iter().map(|&p| pos_json(p)).collect::<Vec<_>>(),
        "connectivity": connectivity.neighbours(),
        "corners": corners.name(),
        "planner": result.planner,
        "heuristic": result.heuristic,
        "outcome": result.outcome,
        "found": result.found,
        "length": result.length,
        "cost": result.cost,
        "expanded": result.expanded,
        "generated": result.generated,
        "iterations": result.iterations,
        "time_ms": compare::median(times),
        "times_ms": times,
        "path": result.path.iter().map(|&p| pos_json(p)).collect::<Vec<_>>(),
        "segments": result.segments.iter().map(|s| serde_json::json!({
            "from": pos_json(s.from),
            "to": pos_json(s.to),
            "found": s.found,
            "length": s.length,
            "cost": s.cost,
            "work": s.work,
        })).collect::<Vec<_>>(),
        "admissible": result.admissible,
        "message": result.message,
        "mmin": ran.map(|t| t.mmin),
        "mass_mode": tom.map(|t| t.mass_mode),
        "objective": ran.map(|t| t.objective),
        "volume": ran.map(|t| t.volume),
        "side_cells": ran.map(|t| t.side_cells),
        "material_cells": ran.map(|t| t.material_cells),
        "converged": ran.map(|t| t.converged),
        "rounds": ran.map(|t| t.rounds),
        "timing": tom.map(|t| t.timing),
        "tom_ms": hybrid.map(|h| h.tom_ms),
        "corridor_ms": hybrid.map(|h| h.corridor_ms),
        "astar_ms": hybrid.map(|h| h.astar_ms),
        "corridor_cells": hybrid.map(|h| h.corridor_cells),
        "widenings": hybrid.map(|h| h.widenings),
        "fallback": hybrid.map(|h| h.fallback),
        "coarsening": hybrid.map(|h| h.coarsening),
    })
}

fn cmd_plan(
    path: &Path,
    planner: PlannerArg,
    heuristic: Option<HeuristicArg>,
    opts: &PlanOpts,
    json: bool,
    png: Option<&Path>,
) -> Result<u8, Failure> {
    let is_tom = matches!(planner, PlannerArg::Tom);
    match planner {
        PlannerArg::Jps => refuse_for_no_cut(opts, "jps", heuristic.is_some())?,
        PlannerArg::Theta => refuse_for_no_cut(opts, "theta", heuristic.is_some())?,
        PlannerArg::Hybrid => refuse_for_hybrid(opts, heuristic.is_some())?,
        _ => refuse_unused(opts, !is_tom, is_tom, heuristic.is_some())?,
    }
    if let Some(p) = png
        && !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(anyhow!(
            "{}: --png writes PNG only: give a name ending in .png",
            p.display()
        )
        .into());
    }
    let h = heuristic.map_or(Heuristic::Octile, Heuristic::from);
    let spec = match planner {
        PlannerArg::Astar => PlannerSpec::AStar(astar_params(opts, h)),
        PlannerArg::Tom => PlannerSpec::Tom(tom_params(opts)),
        PlannerArg::Jps => PlannerSpec::Jps,
        PlannerArg::Theta => PlannerSpec::Theta,
        PlannerArg::Hybrid => {
            let a = astar_params(opts, h);
            PlannerSpec::Hybrid(HybridParams {
                connectivity: a.connectivity,
                corners: a.corners,
                ..HybridParams::default()
            })
        }
    };
    let problem = load_problem(path, opts, std::slice::from_ref(&spec))?;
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
        outln!("{}", plan_json(path, &problem, &spec, &result, &times));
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
            "{name}: path found, length {:.4}{}, {} {}, {work}, {:.3} ms (median of {})",
            result.length.unwrap_or(0.0),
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
                Some(l) => outln!("  leg {:?} -> {:?}: length {l:.4}", s.from, s.to),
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
            "  hybrid: TOM {:.3} ms ({} iterations{}), corridor {} cells ({:.3} ms), {} widenings, {}, A* {:.3} ms",
            h.tom_ms,
            h.tom_iterations,
            if h.coarsening > 1 {
                format!(", on the map coarsened by {}", h.coarsening)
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
            h.astar_ms
        );
    }
    if let Some(t) = result.tom.as_ref().filter(|_| !result.segments.is_empty()) {
        outln!(
            "  TOM: mass {} Mmin {:.5}, objective {:.4}, volume {:.4}, {} material cells off the path, {}, {} mass restarts",
            t.mass_mode.name(),
            t.mmin,
            t.objective,
            t.volume,
            t.side_cells,
            if t.converged {
                "converged"
            } else {
                "stopped at the iteration cap"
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
    // The hybrid's A* takes the connectivity and the corner rule too.
    let any_astar = specs
        .iter()
        .any(|s| matches!(s.kind(), PlannerKind::AStar | PlannerKind::Hybrid));
    let any_tom = specs.iter().any(|s| s.kind() == PlannerKind::Tom);
    let any_no_cut = specs
        .iter()
        .any(|s| matches!(s.kind(), PlannerKind::Jps | PlannerKind::Theta));
    if any_no_cut && !any_astar {
        // Nothing else takes the move options: a rule JPS and Theta* cannot
        // follow is an error, as in `plan`; their own rule is accepted.
        refuse_other_moves(opts, "JPS and Theta*", "they plan")?;
    }
    refuse_unused(opts, any_astar || any_no_cut, any_tom, false)?;
    // Rows under different move rules are compared as they are, but said.
    if specs.iter().any(|s| s.rules() != specs[0].rules()) {
        let rules: Vec<String> = specs
            .iter()
            .map(|s| match s.rules() {
                (Connectivity::Four, _) => format!("{}: 4-connected", s.label()),
                (Connectivity::Eight, k) => format!("{}: 8-connected {}", s.label(), k.name()),
            })
            .collect();
        eprintln!(
            "tomstar: note: the planners move under different rules ({}); see the connectivity and corners columns",
            rules.join(", ")
        );
    }
    let problem = load_problem(path, opts, &specs)?;
    let rows = compare::compare(&problem, &specs, opts.repeat)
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

fn cmd_bench(args: &BenchArgs) -> Result<u8, Failure> {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} {msg} (eta {eta})",
        )
        .map_err(|e| anyhow!("{e}"))?
        .progress_chars("=> "),
    );
    let outcome = tomstar::bench::run_bench(&args.config(), &mut |p| {
        bar.set_length(p.total);
        bar.set_position(p.done);
        bar.set_message(p.label.clone());
    });
    bar.finish_and_clear();
    let outcome = outcome.map_err(|e| anyhow!(e))?;
    for s in &outcome.skipped {
        eprintln!("tomstar: skipped: {s}");
    }
    outln!("wrote {}", outcome.report.display());
    Ok(0)
}
