//! The option groups several commands share (reading a map, its terrain,
//! the planners' settings), their value parsers, and the checks that refuse
//! an option no chosen planner reads.

use anyhow::anyhow;
use clap::ValueEnum;
use std::path::{Path, PathBuf};
use tomstar::io::{self, ReadOptions};
use tomstar::map::{Map, MapError, Pos, Problem};
use tomstar::planner::LinearSolver;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::options::{self, Chosen, PlanOption};
use tomstar::planner::tom::{MassMode, TomParams};
use tomstar::planner::{AStarParams, Outcome, PlannerSpec};
use tomstar::terrain::Inflation;
use tomstar::world::WorldFrame;

pub(super) use super::values::Lib;

/// `--format` of the commands that print a summary or one JSON record.
#[derive(Clone, Copy, ValueEnum)]
pub(super) enum TextOrJson {
    /// The summary for people.
    Text,
    /// The JSON record(s), as --json.
    Json,
}

/// A value's command-line spelling.
pub(super) fn value_name<T: ValueEnum>(v: &T) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

/// Where `--path-out` writes, and whether as JSON (by the extension:
/// `.json`, else `.csv`; another is refused).
pub(super) fn path_out_format(p: &Path) -> anyhow::Result<bool> {
    match p
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
    {
        Some("json") => Ok(true),
        Some("csv") => Ok(false),
        _ => Err(anyhow!(
            "{}: --path-out writes .csv or .json: give a name ending in one of them",
            p.display()
        )),
    }
}

/// Writes `--path-out`.
pub(super) fn write_paths(p: &Path, paths: &[tomstar::schema::PathOut]) -> anyhow::Result<()> {
    let json = path_out_format(p)?;
    let bytes = tomstar::schema::paths_out(paths, json)
        .map_err(|e| anyhow!("{}: cannot write the paths: {e}", p.display()))?;
    io::write_atomic(p, &bytes)?;
    statusln!(
        "wrote {} ({} path{})",
        p.display(),
        paths.len(),
        if paths.len() == 1 { "" } else { "s" }
    );
    Ok(())
}

/// `--png` names a PNG, or is refused before anything runs.
pub(super) fn png_name(p: &Path) -> anyhow::Result<()> {
    if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        Ok(())
    } else {
        Err(anyhow!(
            "{}: --png writes PNG only: give a name ending in .png",
            p.display()
        ))
    }
}

/// Serialises a record for stdout (one line).
pub(super) fn to_json<T: serde::Serialize>(record: &T) -> anyhow::Result<String> {
    serde_json::to_string(record).map_err(|e| anyhow!("cannot write the JSON record: {e}"))
}

/// How a map file is read: endpoints given from outside, unknown cells.
#[derive(clap::Args, Clone)]
pub(super) struct MapInput {
    /// Start cell R,C: row and column from 0, row 0 at the top (replaces the
    /// map's start; needed for ROS and image maps).
    #[arg(long, value_parser = parse_pos, allow_hyphen_values = true)]
    pub(super) start: Option<Pos>,
    /// Goal cell R,C.
    #[arg(long, value_parser = parse_pos, allow_hyphen_values = true)]
    pub(super) goal: Option<Pos>,
    /// Start X,Y in metres in the map's world frame (ROS maps: their YAML's
    /// resolution and origin; map_server's convention, origin at the
    /// lower-left pixel's corner); the cell holding the point.
    #[arg(long, value_name = "X,Y", value_parser = parse_xy, allow_hyphen_values = true, conflicts_with = "start")]
    pub(super) start_m: Option<[f64; 2]>,
    /// Goal X,Y in metres (as --start-m).
    #[arg(long, value_name = "X,Y", value_parser = parse_xy, allow_hyphen_values = true, conflicts_with = "goal")]
    pub(super) goal_m: Option<[f64; 2]>,
    /// Stopovers R,C (cells, as --start), repeatable or a list `R,C;R,C`;
    /// they replace the map's stops, and the planners choose the order.
    #[arg(long = "stop", value_name = "R,C", value_parser = parse_pos, value_delimiter = ';', allow_hyphen_values = true)]
    pub(super) stops: Vec<Pos>,
    /// Stopovers X,Y in metres (as --start-m), repeatable or a list
    /// `X,Y;X,Y`; with --stop, both sets are the stops.
    #[arg(long = "stop-m", value_name = "X,Y", value_parser = parse_xy, value_delimiter = ';', allow_hyphen_values = true)]
    pub(super) stops_m: Vec<[f64; 2]>,
    /// Place start and goal far apart by the benchmark's rule (the ends of a
    /// double sweep over the largest free region).
    #[arg(long, conflicts_with_all = ["start", "goal", "start_m", "goal_m", "stops", "stops_m"])]
    pub(super) far_apart: bool,
    /// Treat unknown cells of ROS maps as free (default: obstacles). Not
    /// with --grey-costs, which makes every unknown level a free cell with
    /// a cost.
    #[arg(long, conflicts_with = "grey_costs")]
    pub(super) unknown_free: bool,
    /// ROS maps: grey levels between the free and occupied thresholds become
    /// free cells costing 1 (light) up to MAX (dark), instead of unknown.
    #[arg(long, value_name = "MAX", value_parser = parse_cost)]
    pub(super) grey_costs: Option<f32>,
}

impl MapInput {
    /// Reads the map and, where the file has them (a ROS YAML's resolution
    /// and origin), its world frame.
    pub(super) fn read(&self, path: &Path) -> anyhow::Result<(Map, Option<WorldFrame>)> {
        // The occupancy options mean something only for ROS maps and PGMs:
        // on another format they are refused rather than ignored.
        let ros_only = [
            (self.unknown_free, "--unknown-free"),
            (self.grey_costs.is_some(), "--grey-costs"),
        ];
        let bytes = io::read_bytes(path)?;
        if let Some((_, name)) = ros_only.iter().find(|(given, _)| *given)
            && !matches!(
                io::detect_for(path, &bytes),
                io::Format::RosYaml | io::Format::Pgm
            )
        {
            return Err(anyhow!(
                "{}: {name} applies to ROS maps (YAML + PGM) and PGM images only",
                path.display()
            ));
        }
        let map = io::parse_map(
            path,
            &bytes,
            ReadOptions {
                unknown_free: self.unknown_free,
                grey_costs: self.grey_costs,
                ..Default::default()
            },
        )?;
        let frame = io::world_frame(&bytes, map.rows());
        Ok((map, frame))
    }

    /// A point in metres as the cell holding it.
    fn cell_of(
        &self,
        xy: [f64; 2],
        flag: &str,
        m: &Map,
        frame: Option<&WorldFrame>,
        path: &Path,
    ) -> anyhow::Result<Pos> {
        let frame = frame.ok_or_else(|| {
            anyhow!(
                "{}: {flag} needs a map with a resolution and an origin (a ROS map's YAML); this one has cells only: give the cell with {}",
                path.display(),
                flag.trim_end_matches("-m")
            )
        })?;
        frame
            .world_to_cell(xy)
            .filter(|&(r, c)| r < m.rows() && c < m.cols())
            .ok_or_else(|| {
                let lo = frame.cell_to_world((m.rows() - 1, 0));
                let hi = frame.cell_to_world((0, m.cols() - 1));
                anyhow!(
                    "{}: {flag} {},{} is outside the map (its cell centres run from {:.3},{:.3} to {:.3},{:.3} m)",
                    path.display(),
                    xy[0],
                    xy[1],
                    lo[0],
                    lo[1],
                    hi[0],
                    hi[1]
                )
            })
    }

    /// Places `--start` / `--goal` (a flag given alone keeps the map's other
    /// endpoint) or `--far-apart`, the latter under the planners' strictest
    /// move rule (`rules`), so that every planner of the run can connect them.
    pub(super) fn place(
        &self,
        m: Map,
        path: &Path,
        rules: (Connectivity, Corners),
        frame: Option<&WorldFrame>,
    ) -> anyhow::Result<Map> {
        if self.far_apart {
            return tomstar::bench::realmap::place_far_apart_under(&m, rules).ok_or_else(|| {
                anyhow!(
                    "{}: no free region to place start and goal in",
                    path.display()
                )
            });
        }
        let start = match self.start_m {
            Some(xy) => Some(self.cell_of(xy, "--start-m", &m, frame, path)?),
            None => self.start,
        };
        let goal = match self.goal_m {
            Some(xy) => Some(self.cell_of(xy, "--goal-m", &m, frame, path)?),
            None => self.goal,
        };
        if start.is_none() && goal.is_none() {
            return self.place_stops(m, path, frame);
        }
        let own = |kind: tomstar::map::Cell, need: &str| {
            m.find(kind)
                .first()
                .copied()
                .ok_or_else(|| anyhow!("{}: {need}", path.display()))
        };
        let s = match start {
            Some(s) => s,
            None => own(
                tomstar::map::Cell::Start,
                "--goal needs --start (the map has no start)",
            )?,
        };
        let g = match goal {
            Some(g) => g,
            None => own(
                tomstar::map::Cell::Goal,
                "--start needs --goal (the map has no goal)",
            )?,
        };
        // The map's own stops, unless --stop/--stop-m replace them: an end
        // placed on one would silently drop it.
        let kept = if self.stops.is_empty() && self.stops_m.is_empty() {
            m.find(tomstar::map::Cell::Stopover)
        } else {
            Vec::new()
        };
        if let Some(p) = kept.iter().find(|&&p| p == s || p == g) {
            return Err(anyhow!(
                "{}: the {} {},{} is one of the map's stopovers: give another cell (or replace the stops with --stop)",
                path.display(),
                if *p == s { "start" } else { "goal" },
                p.0,
                p.1,
            ));
        }
        let m = m
            .with_endpoints(s, g)
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        self.place_stops(m, path, frame)
    }

    /// Replaces the map's stopovers by `--stop` and `--stop-m` (nothing
    /// changes when neither is given). A stop on an obstacle, on the map's
    /// start or goal, outside the map, or given twice is refused: each would
    /// be a stop silently not visited.
    fn place_stops(
        &self,
        mut m: Map,
        path: &Path,
        frame: Option<&WorldFrame>,
    ) -> anyhow::Result<Map> {
        if self.stops.is_empty() && self.stops_m.is_empty() {
            return Ok(m);
        }
        let mut given: Vec<(Pos, String)> = self
            .stops
            .iter()
            .map(|&(r, c)| ((r, c), format!("--stop {r},{c}")))
            .collect();
        for &xy in &self.stops_m {
            let p = self.cell_of(xy, "--stop-m", &m, frame, path)?;
            given.push((
                p,
                format!("--stop-m {},{} (cell {},{})", xy[0], xy[1], p.0, p.1),
            ));
        }
        for c in m.find(tomstar::map::Cell::Stopover) {
            m.set(c, tomstar::map::Cell::Free);
        }
        for (i, (p, what)) in given.iter().enumerate() {
            let bad = |why: String| Err(anyhow!("{}: {what} {why}", path.display()));
            match m.get(*p) {
                None => {
                    return bad(format!(
                        "is outside the {}x{} map (rows 0 to {}, columns 0 to {})",
                        m.rows(),
                        m.cols(),
                        m.rows().saturating_sub(1),
                        m.cols().saturating_sub(1)
                    ));
                }
                Some(tomstar::map::Cell::Obstacle) => return bad("is on an obstacle".into()),
                Some(tomstar::map::Cell::Start) => return bad("is the start".into()),
                Some(tomstar::map::Cell::Goal) => return bad("is the goal".into()),
                Some(tomstar::map::Cell::Stopover) => {
                    let first = given[..i].iter().find(|(q, _)| q == p).map(|(_, w)| w);
                    return bad(format!(
                        "is the same cell as {}",
                        first.map_or("another stop", String::as_str)
                    ));
                }
                Some(tomstar::map::Cell::Free) => {
                    m.set(*p, tomstar::map::Cell::Stopover);
                }
            }
        }
        Ok(m)
    }
}

/// The terrain options of the commands that plan (`plan`, `compare`,
/// `replan`): each replaces what the map file says.
#[derive(clap::Args, Clone)]
pub(super) struct TerrainArgs {
    /// Cell costs: a CSV of reals >= 1, one row per map row, the map's shape
    /// (values on obstacle cells are ignored). Replaces the map file's costs.
    #[arg(long, value_name = "COSTS.csv")]
    pub(super) costs: Option<PathBuf>,
    /// The robot's radius in cells (a real >= 0): cells whose centre is within
    /// it of an obstacle cell's centre are blocked. Replaces the map file's
    /// clearance.
    #[arg(long, value_name = "R", value_parser = parse_clearance, allow_hyphen_values = true)]
    pub(super) clearance: Option<f64>,
    /// Soft costs near obstacles, as Nav2's inflation layer: a cell whose
    /// centre is at distance d <= RADIUS cells from an obstacle cell's centre
    /// costs 4 exp(-SCALE (d - CLEARANCE)) more, where CLEARANCE is the
    /// robot's radius (--clearance, 0 without it; the cost is 4 more up to it).
    #[arg(long, value_name = "RADIUS,SCALE", value_parser = parse_inflation, allow_hyphen_values = true)]
    pub(super) inflation: Option<Inflation>,
}

impl TerrainArgs {
    /// Puts the options given into `m`'s terrain (before the endpoints are
    /// placed, so that --far-apart places them where the robot fits).
    pub(super) fn apply(&self, m: &mut Map, path: &Path) -> anyhow::Result<()> {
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
pub(super) struct PlanOpts {
    /// A*: 8- or 4-connected moves [default: 8].
    #[arg(long, value_parser = parse_connectivity)]
    pub(super) connectivity: Option<Connectivity>,
    /// A*: diagonal rule, cut (the study) or no-cut (both side cells free) [default: cut].
    #[arg(long, value_enum)]
    pub(super) corners: Option<Lib<Corners>>,
    /// Runs per planner, at least 1 (times are the median / mean over them).
    #[arg(long, default_value_t = 1, value_parser = parse_repeat)]
    pub(super) repeat: usize,
    #[command(flatten)]
    pub(super) input: MapInput,
    #[command(flatten)]
    pub(super) terrain: TerrainArgs,
    /// TOM: minimum mass fraction Mmin, in (0, 1] (default: from the mass mode).
    #[arg(long, value_parser = parse_mmin)]
    pub(super) mmin: Option<f64>,
    /// TOM: how Mmin is chosen [default: auto].
    #[arg(long, value_enum)]
    pub(super) mass: Option<Lib<MassMode>>,
    /// TOM, auto mass: first Mmin as a multiple of the geodesic distance [default: 1.5].
    #[arg(long, value_parser = parse_positive)]
    pub(super) mass_factor: Option<f64>,
    /// TOM: iteration cap per leg, at least 1 [default: 300].
    #[arg(long, value_parser = parse_repeat)]
    pub(super) max_iter: Option<usize>,
    /// TOM: linear solver (auto: multigrid CG; direct in auto mode where most of the map is walled off or CG is slow) [default: auto].
    #[arg(long, value_enum)]
    pub(super) solver: Option<Lib<LinearSolver>>,
}

impl PlanOpts {
    /// The planner options given on the command line, each with its value
    /// as written (`--heuristic` is `plan`'s own, passed in).
    pub(super) fn given(&self, heuristic: Option<Lib<Heuristic>>) -> Vec<(PlanOption, String)> {
        let mut v = Vec::new();
        if let Some(h) = heuristic {
            v.push((PlanOption::Heuristic, value_name(&h)));
        }
        if let Some(c) = self.connectivity {
            v.push((PlanOption::Connectivity, c.neighbours().to_string()));
        }
        if let Some(k) = self.corners {
            v.push((PlanOption::Corners, value_name(&k)));
        }
        if let Some(m) = self.mmin {
            v.push((PlanOption::Mmin, m.to_string()));
        }
        if let Some(m) = self.mass {
            v.push((PlanOption::Mass, value_name(&m)));
        }
        if let Some(f) = self.mass_factor {
            v.push((PlanOption::MassFactor, f.to_string()));
        }
        if let Some(n) = self.max_iter {
            v.push((PlanOption::MaxIter, n.to_string()));
        }
        if let Some(s) = self.solver {
            v.push((PlanOption::Solver, value_name(&s)));
        }
        v
    }

    /// Refuses the first option given that none of `chosen` reads (the
    /// library's table, [`options::reading`]).
    pub(super) fn refuse_unread(
        &self,
        chosen: &[Chosen],
        heuristic: Option<Lib<Heuristic>>,
    ) -> anyhow::Result<()> {
        options::refuse_unread(chosen, &self.given(heuristic)).map_err(|e| anyhow!(e))
    }
}

pub(super) fn parse_connectivity(s: &str) -> Result<Connectivity, String> {
    match s {
        "8" => Ok(Connectivity::Eight),
        "4" => Ok(Connectivity::Four),
        _ => Err(format!("'{s}' is not 8 or 4")),
    }
}

pub(super) fn parse_repeat(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("'{s}' is not a whole number of at least 1")),
    }
}

pub(super) fn parse_mmin(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x <= 1.0 => Ok(x),
        _ => Err(format!(
            "'{s}' is not a mass fraction in (0, 1] (above 0, at most 1)"
        )),
    }
}

pub(super) fn parse_cost(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(x) if tomstar::terrain::valid_cost(x) => Ok(x),
        _ => Err(format!(
            "'{s}' is not a cost: a number from 1 to {}",
            tomstar::terrain::MAX_COST
        )),
    }
}

pub(super) fn parse_clearance(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x >= 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!(
            "'{s}' is not a clearance: a finite number of cells >= 0"
        )),
    }
}

pub(super) fn parse_inflation(s: &str) -> Result<Inflation, String> {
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

pub(super) fn parse_positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

/// A point `X,Y` in metres.
pub(super) fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let bad = || format!("'{s}' is not X,Y (two numbers, metres)");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(bad)
    };
    Ok([num(x)?, num(y)?])
}

/// A size `ROWSxCOLS` (`3000x3000`).
pub(super) fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("'{s}' is not ROWSxCOLS (for example 3000x3000)");
    let (r, c) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok((
        r.trim().parse().map_err(|_| bad())?,
        c.trim().parse().map_err(|_| bad())?,
    ))
}

/// A cell `R,C`: row and column from 0, row 0 at the top.
pub(super) fn parse_pos(s: &str) -> Result<Pos, String> {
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

/// Pictures are written as PNG only: another picture extension is refused
/// rather than filled with PNG bytes (or the study's text format).
pub(super) fn refuse_other_pictures(out: &Path) -> anyhow::Result<()> {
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
pub(super) fn load_problem(
    path: &Path,
    opts: &PlanOpts,
    specs: &[PlannerSpec],
) -> anyhow::Result<(Problem, Option<WorldFrame>)> {
    let (mut m, frame) = opts.input.read(path)?;
    opts.terrain.apply(&mut m, path)?;
    let rules = tomstar::bench::realmap::strictest_rules(specs.iter().map(PlannerSpec::rules));
    let m = opts.input.place(m, path, rules, frame.as_ref())?;
    let problem = m.problem().map_err(|e| match e {
        MapError::NoStart | MapError::NoGoal => anyhow!(
            "{}: {e}: give --start R,C and --goal R,C (row, column from 0), or --far-apart",
            path.display()
        ),
        e => anyhow!("{}: {e}", path.display()),
    })?;
    Ok((problem, frame))
}

pub(super) fn astar_params(opts: &PlanOpts, heuristic: Heuristic) -> AStarParams {
    AStarParams {
        heuristic,
        connectivity: opts.connectivity.unwrap_or_default(),
        corners: opts.corners.map_or_else(Corners::default, |k| k.0),
    }
}

pub(super) fn tom_params(opts: &PlanOpts) -> TomParams {
    let d = TomParams::default();
    TomParams {
        mmin: opts.mmin,
        mass: opts.mass.map_or(d.mass, |m| m.0),
        max_iterations: opts.max_iter.unwrap_or(d.max_iterations),
        auto_mass_factor: opts.mass_factor.unwrap_or(d.auto_mass_factor),
        solver: opts.solver.map_or(d.solver, |s| s.0),
        ..d
    }
}

/// The exit status of a plan: 0 found, 1 no path exists, 3 the planner
/// failed although a path exists.
pub(super) fn exit_status(outcome: Outcome) -> u8 {
    match outcome {
        Outcome::Found => 0,
        Outcome::NoPath => 1,
        Outcome::PlannerFailed => 3,
    }
}
