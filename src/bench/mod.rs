//! Benchmarks: the study's tables regenerated with this implementation
//! (`tomstar bench`) and MovingAI scenarios (`tomstar scen`).
//!
//! - [`study`]: the study's published figures and its case maps;
//! - [`cases`]: Tables 4.1-4.6 and the per-case plot;
//! - [`refinement`]: Table 4.7, the mesh-refinement series;
//! - [`realmaps`]: Tables 4.8-4.9 on real occupancy maps ([`realmap`]: start,
//!   goal and block placement);
//! - [`planners`]: JPS and Theta* against A* on all of those maps;
//! - [`hybrid`]: the hybrid TOM -> A* planner against A* on all of them;
//! - [`replan`]: re-planning, D* Lite repairs against A* from scratch;
//! - [`terrain`]: A* and TOM on costly ground and with a robot's clearance;
//! - [`report`]: the closing summary of `report.md`; [`machine`]: when and
//!   where the run was (its first lines);
//! - [`plot`]: the PNG plots; [`scen`]: MovingAI scenarios.
//!
//! Nothing here prints: progress goes to a callback, results to files and
//! return values.

pub mod cases;
pub mod hybrid;
pub mod machine;
pub mod planners;
pub mod plot;
pub mod realmap;
pub mod realmaps;
pub mod refinement;
pub mod replan;
pub mod report;
pub mod scen;
pub mod study;
pub mod terrain;
pub mod tom_maps;

pub use scen::{Mismatch, ScenLine, ScenOptions, ScenPlanner, ScenSummary, run_scen};

use crate::compare::{Row, run_repeated};
use crate::io::{self, FileError};
use crate::map::Problem;
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::heuristic::Heuristic;
use crate::planner::tom::{MassMode, TomParams};
use crate::planner::{AStarParams, PlannerSpec};
use std::path::PathBuf;
use thiserror::Error;

/// What `tomstar bench` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchConfig {
    /// A folder with the study's maps to use instead of the compiled-in ones.
    pub maps: Option<PathBuf>,
    /// Runs per measurement (the study averaged 10).
    pub repeat: usize,
    /// Side lengths of the refinement series, multiples of 40.
    pub sizes: Vec<usize>,
    /// Output folder.
    pub out: PathBuf,
    /// A folder of ROS maps (YAML + PGM in subfolders); without it the shipped
    /// `maps/nav2_*.map` conversions are used when found.
    pub realmaps: Option<PathBuf>,
    /// Leave out Tables 4.8-4.9 (the real maps).
    pub skip_realmaps: bool,
    /// Run only these sections (empty: all of them).
    pub only: Vec<BenchSection>,
    /// Folders of maps for "TOM on every map" (any format `plan` reads, ROS
    /// maps in subfolders), at full resolution; empty: the shipped maps.
    pub tom_maps: Vec<PathBuf>,
    /// Whether a run of every section includes "TOM on every map" (a few
    /// minutes: the full run does, the quick one only when asked by `only`).
    pub tom_section: bool,
}

/// A section of the benchmark report, to run alone with `--only`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchSection {
    /// The study's Tables 4.1-4.9: its cases, the refinement series, the real maps.
    Study,
    /// JPS and Theta* against A* ("More planners").
    Planners,
    /// Live re-planning: D* Lite repairs against A* from scratch.
    Replan,
    /// Terrain costs and clearance.
    Terrain,
    /// The hybrid TOM -> A* against A*.
    Hybrid,
    /// TOM on every map at full resolution, start and goal far apart.
    Tom,
}

impl BenchConfig {
    /// Whether a section is to run.
    pub fn runs(&self, section: BenchSection) -> bool {
        if self.only.is_empty() {
            section != BenchSection::Tom || self.tom_section
        } else {
            self.only.contains(&section)
        }
    }

    /// The full run: 10 repeats, sides 40..240, 480 and 960.
    pub fn full() -> BenchConfig {
        BenchConfig {
            maps: None,
            repeat: 10,
            sizes: vec![40, 80, 120, 160, 200, 240, 480, 960],
            out: PathBuf::from("bench-out"),
            realmaps: None,
            skip_realmaps: false,
            only: Vec::new(),
            tom_maps: Vec::new(),
            tom_section: true,
        }
    }

    /// The quick run: 2 repeats, sides up to 240.
    pub fn quick() -> BenchConfig {
        BenchConfig {
            repeat: 2,
            sizes: vec![40, 80, 120, 160, 200, 240],
            tom_section: false,
            ..BenchConfig::full()
        }
    }
}

/// Progress of a run, for a front end's progress bar.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Measurements done.
    pub done: u64,
    /// Measurements in all.
    pub total: u64,
    /// What is being measured now.
    pub label: String,
}

/// Why a benchmark run failed.
#[derive(Debug, Error)]
pub enum BenchError {
    /// A file could not be read or written.
    #[error(transparent)]
    File(#[from] FileError),
    /// The configuration is unusable (with the reason).
    #[error("{0}")]
    Config(String),
    /// A map or a planner failed (with what it was).
    #[error("{0}")]
    Run(String),
}

/// What a finished run wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchOutcome {
    /// The report, `report.md` in the output folder.
    pub report: PathBuf,
    /// Every file written, the report last.
    pub files: Vec<PathBuf>,
    /// Real-map folders or files that could not be used, with why.
    pub skipped: Vec<String>,
}

fn astar(h: Heuristic, corners: Corners) -> PlannerSpec {
    PlannerSpec::AStar(AStarParams {
        heuristic: h,
        connectivity: Connectivity::Eight,
        corners,
    })
}

fn tom(mass: MassMode, mmin: Option<f64>) -> PlannerSpec {
    PlannerSpec::Tom(TomParams {
        mass,
        mmin,
        ..TomParams::default()
    })
}

/// A run in progress: where it writes, what it has written, its report so far.
pub(crate) struct Bench<'p> {
    out: PathBuf,
    report: String,
    repeat: usize,
    done: u64,
    total: u64,
    progress: &'p mut dyn FnMut(&Progress),
    files: Vec<PathBuf>,
}

impl Bench<'_> {
    fn tick(&mut self, label: &str, n: u64) {
        self.done += n;
        (self.progress)(&Progress {
            done: self.done,
            total: self.total,
            label: label.to_string(),
        });
    }

    fn measure(
        &mut self,
        label: &str,
        problem: &Problem,
        spec: &PlannerSpec,
        repeat: usize,
        optimal: Option<f64>,
    ) -> Result<Row, BenchError> {
        (self.progress)(&Progress {
            done: self.done,
            total: self.total,
            label: label.to_string(),
        });
        let (result, times_ms) = run_repeated(problem, spec, repeat)
            .map_err(|e| BenchError::Run(format!("{label}: {e}")))?;
        self.tick(label, 1);
        Ok(Row::new(spec, result, times_ms, optimal))
    }

    fn write(&mut self, name: &str, bytes: &[u8]) -> Result<(), BenchError> {
        let path = self.out.join(name);
        io::write_atomic(&path, bytes)?;
        self.files.push(path);
        Ok(())
    }

    /// Draws `series` as a log-log PNG ([`plot::loglog_png`]) and writes it
    /// as `name`.
    fn write_plot(
        &mut self,
        name: &str,
        (title, x_label, y_label): (&str, &str, &str),
        series: &[plot::Series],
    ) -> Result<(), BenchError> {
        let png = plot::loglog_png(title, x_label, y_label, series)
            .map_err(|e| BenchError::Run(format!("plot: {e}")))?;
        self.write(name, &png)
    }
}

/// The maps JPS and Theta* are compared on: the study's cases, case 2 refined
/// to 240x240, and the real maps with start and goal placed by Table 4.8's
/// rule, under these planners' move rule (8-connected, no corner cutting), so
/// that an end is never one they cannot leave.
fn more_planner_maps(
    config: &BenchConfig,
    real: &[(String, crate::map::Map)],
) -> Result<Vec<(String, Problem)>, BenchError> {
    let mut out = Vec::new();
    let problem = |name: &str, m: &crate::map::Map| {
        m.problem()
            .map_err(|e| BenchError::Run(format!("{name}: {e}")))
    };
    for case in &study::CASES {
        let m = cases::load(config, case)?;
        out.push((case.file.to_string(), problem(case.file, &m)?));
    }
    let refined = cases::load(config, study::REFINED_CASE)?
        .refine(6)
        .map_err(|e| BenchError::Run(format!("refine: {e}")))?;
    out.push((
        format!("{} refined to 240x240", study::REFINED_CASE.file),
        problem("refined 240", &refined)?,
    ));
    for (name, m) in real {
        let no_cut = (
            crate::planner::grid::Connectivity::Eight,
            crate::planner::grid::Corners::NoCut,
        );
        if let Some(placed) = realmap::place_far_apart_under(m, no_cut) {
            out.push((name.clone(), problem(name, &placed)?));
        }
    }
    Ok(out)
}

/// Runs the study's comparison and writes `report.md`, CSVs and plots into
/// `config.out`, telling `progress` before and after each measurement.
pub fn run_bench(
    config: &BenchConfig,
    progress: &mut dyn FnMut(&Progress),
) -> Result<BenchOutcome, BenchError> {
    let repeat = config.repeat.max(1);
    if let Some(bad) = config.sizes.iter().find(|s| **s == 0 || **s % 40 != 0) {
        return Err(BenchError::Config(format!(
            "--sizes: {bad} is not a multiple of 40 (the series refines the 40x40 case 2)"
        )));
    }
    let (real, skipped) = realmaps::sources(config)?;
    std::fs::create_dir_all(&config.out).map_err(|source| FileError::Io {
        path: config.out.clone(),
        source,
    })?;
    let more = more_planner_maps(config, &real)?;
    let tom_maps = if config.runs(BenchSection::Tom) {
        tom_maps::maps(config)?
    } else {
        Vec::new()
    };
    let runs = |section| u64::from(config.runs(section));
    let total = runs(BenchSection::Study)
        * (cases::MEASUREMENTS * study::CASES.len() as u64
            + refinement::MEASUREMENTS * config.sizes.len() as u64
            + realmaps::MEASUREMENTS * real.len() as u64)
        + runs(BenchSection::Planners) * planners::MEASUREMENTS * more.len() as u64
        + runs(BenchSection::Replan) * (1 + real.len().min(1) as u64)
        + runs(BenchSection::Terrain) * terrain::MEASUREMENTS
        + runs(BenchSection::Hybrid) * hybrid::measurements(config, real.len())
        + tom_maps::MEASUREMENTS * tom_maps.len() as u64;
    let started = machine::Machine::now();
    let mut b = Bench {
        out: config.out.clone(),
        report: String::new(),
        repeat,
        done: 0,
        total,
        progress,
        files: Vec::new(),
    };
    b.report += &format!(
        "# tomstar bench: the study's tables, regenerated\n\nRepeats per measurement: {repeat} (times are means, in ms, unless a section or column says otherwise). \
         Our maps are recreations of the study's, so compare trends and ratios, not digits. \
         `optimal` is Dijkstra's length with the same corner rule; `gap` is the excess over it.\n\n"
    );
    let mut summary = report::Summary::default();
    if config.runs(BenchSection::Study) {
        for case in &study::CASES {
            cases::study_case(&mut b, config, case, &mut summary)?;
        }
        cases::plot(&mut b, &summary)?;
        refinement::series(&mut b, config, &config.sizes, &mut summary)?;
        for (name, map) in &real {
            realmaps::bench(&mut b, name, map, &mut summary)?;
        }
    }
    if config.runs(BenchSection::Planners) {
        planners::section(&mut b, &more)?;
    }
    if config.runs(BenchSection::Replan) {
        let replan_maps = replan_maps(config, &real)?;
        replan::section(&mut b, &replan_maps)?;
    }
    if config.runs(BenchSection::Terrain) {
        terrain::section(&mut b, config, &real)?;
    }
    if config.runs(BenchSection::Hybrid) {
        hybrid::section(&mut b, config, &real)?;
    }
    if config.runs(BenchSection::Tom) {
        tom_maps::section(&mut b, &tom_maps)?;
    }
    for s in &skipped {
        b.report += &format!("Skipped: {s}\n\n");
    }
    if config.runs(BenchSection::Study) {
        b.report += &report::closing(&summary);
    }
    // When and where, under the title: the times above are this run's.
    let mut text = std::mem::take(&mut b.report);
    if let Some(at) = text.find("\n\n") {
        let when = started.describe(&machine::Machine::now());
        text.insert_str(at + 2, &format!("{when}\n\n"));
    }
    b.write("report.md", text.as_bytes())?;
    Ok(BenchOutcome {
        report: config.out.join("report.md"),
        files: b.files,
        skipped,
    })
}

/// The re-planning benchmark's maps: case 2 refined to 240x240, and the
/// largest real map with start and goal placed far apart.
fn replan_maps(
    config: &BenchConfig,
    real: &[(String, crate::map::Map)],
) -> Result<Vec<(String, Problem)>, BenchError> {
    let base = cases::load(config, study::REFINED_CASE)?;
    let refined = base
        .refine(6)
        .and_then(|m| m.problem())
        .map_err(|e| BenchError::Run(format!("refined 240: {e}")))?;
    let mut maps = vec![("case 2 refined 240".to_string(), refined)];
    if let Some((name, map)) = real.iter().max_by_key(|(_, m)| m.rows() * m.cols())
        && let Some(placed) = realmap::place_far_apart(map)
    {
        let problem = placed
            .problem()
            .map_err(|e| BenchError::Run(format!("{name}: {e}")))?;
        maps.push((name.clone(), problem));
    }
    Ok(maps)
}
