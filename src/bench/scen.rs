//! `tomstar scen`: every problem of a MovingAI scenario against its optimal length.

use crate::io::movingai;
use crate::io::{FileError, ParseError};
use crate::planner::astar::SearchState;
use crate::planner::bitgrid::BitGrid;
use crate::planner::grid::{Connectivity, Corners, Grid};
use crate::planner::heuristic::Heuristic;
use crate::planner::jps::{JpsSearch, JpsState};
use crate::planner::jumps::JumpTable;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A problem whose length differs from the scenario's optimum.
pub type Mismatch = ScenLine;

/// One problem of a scenario, as run.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenLine {
    /// Line in the scenario file.
    pub line: usize,
    /// Start `(row, col)`.
    pub start: (usize, usize),
    /// Goal `(row, col)`.
    pub goal: (usize, usize),
    /// The scenario's optimal length.
    pub expected: f64,
    /// Ours (`None`: no path found).
    pub got: Option<f64>,
}

impl ScenLine {
    /// The header of the [`ScenLine::tsv`] lines.
    pub const TSV_HEADER: &str = "line\tstart\tgoal\texpected\tgot";

    /// The tab-separated line `tomstar scen --verbose` prints: line, start,
    /// goal, expected length, ours (or "none").
    pub fn tsv(&self) -> String {
        format!(
            "{}\t{:?}\t{:?}\t{:.8}\t{}",
            self.line,
            self.start,
            self.goal,
            self.expected,
            self.got.map_or("none".into(), |l| format!("{l:.8}"))
        )
    }
}

/// Which planner a scenario run uses (both 8-connected without corner cutting).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ScenPlanner {
    /// A* with the octile heuristic.
    #[default]
    AStar,
    /// Jump Point Search.
    Jps,
}

impl ScenPlanner {
    /// The name the CLI and JSON use.
    pub fn name(self) -> &'static str {
        match self {
            ScenPlanner::AStar => "astar",
            ScenPlanner::Jps => "jps",
        }
    }
}

/// How a scenario is run.
#[derive(Debug, Clone, Copy, Default)]
pub struct ScenOptions {
    /// The planner.
    pub planner: ScenPlanner,
    /// Worker threads (`None`: one per core; more than the cores or the
    /// problems are capped at them). Each problem is solved and timed on one
    /// thread; use 1 for timing runs on a shared machine.
    pub jobs: Option<usize>,
    /// Solve everything on one thread first, so that the speed-up is the
    /// wall time on one thread over the wall time on `jobs` threads (without
    /// it, the summed search time stands in for the one-thread wall time).
    pub baseline: bool,
}

/// One problem as solved: its line and what the search cost.
#[derive(Debug, Clone)]
struct Solved {
    line: ScenLine,
    /// Search time in seconds, on the thread that solved it.
    time_s: f64,
    /// Nodes (A*) or jump points (JPS) expanded.
    expanded: u64,
}

/// What a scenario run measured.
#[derive(Debug, Clone, Default)]
pub struct ScenSummary {
    /// The scenario file.
    pub file: PathBuf,
    /// The planner used.
    pub planner: ScenPlanner,
    /// Problems run.
    pub problems: usize,
    /// Problems whose length matched within 1e-4.
    pub matches: usize,
    /// The others.
    pub mismatches: Vec<Mismatch>,
    /// Summed search time of all problems in seconds (each timed on its thread).
    pub total_s: f64,
    /// Wall time of the parallel solve in seconds.
    pub wall_s: f64,
    /// Wall time of the same problems on one thread, when measured
    /// ([`ScenOptions::baseline`]).
    pub wall_one_s: Option<f64>,
    /// Worker threads used.
    pub jobs: usize,
    /// Per-map set-up before the searches (reading is not counted): the
    /// passability mask, and for JPS its bit planes.
    pub precompute_s: f64,
    /// Nodes expanded in all.
    pub expanded: u64,
}

impl ScenSummary {
    /// The speed-up from the threads, when measured ([`ScenOptions::baseline`]):
    /// the one-thread wall time over this run's.
    pub fn speedup(&self) -> Option<f64> {
        self.wall_one_s.map(|w| w / self.wall_s.max(1e-12))
    }

    /// What the threads did, in words: the measured speed-up, or else the
    /// summed search time over the wall time (which counts each search's own
    /// time, inflated when the threads compete for cores or memory).
    fn threads_text(&self) -> String {
        match (self.speedup(), self.wall_one_s) {
            (Some(x), Some(w)) => format!("speed-up {x:.2}x against {w:.3} s on one thread"),
            _ => format!(
                "summed search time / wall time {:.2}x; --baseline measures the speed-up over one thread",
                self.total_s / self.wall_s.max(1e-12)
            ),
        }
    }

    /// The printed report.
    pub fn report(&self) -> String {
        let mut s = format!(
            "{} ({}): {} problems, {} matched, {} mismatched\nsearch time: total {:.3} s, mean {:.3} ms per problem, {:.1} M expansions/s ({} expanded, {:.1} ns per expansion)\nwall time {:.3} s on {} thread{}{}; set-up {:.3} ms\n",
            self.file.display(),
            self.planner.name(),
            self.problems,
            self.matches,
            self.mismatches.len(),
            self.total_s,
            1e3 * self.total_s / self.problems.max(1) as f64,
            self.expanded as f64 / self.total_s.max(1e-12) / 1e6,
            self.expanded,
            1e9 * self.total_s / self.expanded.max(1) as f64,
            self.wall_s,
            self.jobs,
            if self.jobs == 1 { "" } else { "s" },
            // One thread has no speed-up to speak of.
            if self.jobs == 1 {
                String::new()
            } else {
                format!(" ({})", self.threads_text())
            },
            1e3 * self.precompute_s,
        );
        for m in self.mismatches.iter().take(5) {
            s += &format!(
                "  mismatch at line {}: {:?} -> {:?}: expected {:.8}, got {}\n",
                m.line,
                m.start,
                m.goal,
                m.expected,
                m.got.map_or("no path".into(), |g| format!("{g:.8}"))
            );
        }
        s
    }

    /// The `scen --json` record ([`crate::schema::ScenRecord`]).
    pub fn record(&self) -> crate::schema::ScenRecord {
        crate::schema::ScenRecord {
            file: self.file.display().to_string(),
            planner: self.planner.name().to_string(),
            problems: self.problems,
            matched: self.matches,
            mismatched: self.mismatches.len(),
            search_ms: 1e3 * self.total_s,
            wall_ms: 1e3 * self.wall_s,
            jobs: self.jobs,
            speedup: self.wall_one_s.map(|w| w / self.wall_s.max(1e-12)),
            search_over_wall: self.total_s / self.wall_s.max(1e-12),
            wall_one_ms: self.wall_one_s.map(|w| 1e3 * w),
            precompute_ms: 1e3 * self.precompute_s,
            expanded: self.expanded,
        }
    }
}

/// A map as the searches read it, built once per map of the scenario.
struct Prepared {
    name: String,
    grid: Grid,
    /// JPS's reading of the map: the jump table (made once, read by every
    /// problem), or the bit planes on a map too wide for it.
    jumps: Option<Jumper>,
}

/// Where JPS's jumps on a prepared map stop.
enum Jumper {
    Table(JumpTable),
    Planes(BitGrid),
}

/// Per-thread search memory.
#[derive(Default)]
struct Memory {
    astar: SearchState,
    jps: JpsState,
}

/// Runs every problem of a MovingAI scenario with the benchmark's rules
/// (8-connected, sqrt 2 diagonals, no corner cutting): octile A* or JPS, on
/// `options.jobs` threads. Each problem's outcome goes to `on_problem`, in
/// file order, once all are solved.
pub fn run_scen(
    scen: &Path,
    maps_dir: Option<&Path>,
    options: &ScenOptions,
    on_problem: &mut dyn FnMut(&ScenLine),
) -> Result<ScenSummary, FileError> {
    let bytes = std::fs::read(scen).map_err(|source| FileError::Io {
        path: scen.to_path_buf(),
        source,
    })?;
    let problems = movingai::parse_scen(&bytes).map_err(|error| FileError::Parse {
        path: scen.to_path_buf(),
        error,
    })?;
    let dir = maps_dir
        .map(Path::to_path_buf)
        .unwrap_or_else(|| scen.parent().unwrap_or(Path::new(".")).to_path_buf());
    let mut summary = ScenSummary {
        file: scen.to_path_buf(),
        planner: options.planner,
        ..Default::default()
    };
    // Read and prepare every map first (a scenario names one map, or a few),
    // and check every problem's cells, before any search.
    let mut maps: Vec<Prepared> = Vec::new();
    let mut which = Vec::with_capacity(problems.len());
    for p in &problems {
        let k = match maps.iter().position(|m| m.name == p.map) {
            Some(k) => k,
            None => {
                // A map that cannot be read is this line's error: the
                // scenario file and line say which problem named it.
                let map =
                    crate::io::read_map(&dir.join(&p.map), Default::default()).map_err(|e| {
                        FileError::Parse {
                            path: scen.to_path_buf(),
                            error: ParseError::at(p.line, p.columns[1], format!("its map: {e}")),
                        }
                    })?;
                let t = Instant::now();
                // MovingAI's optimal lengths are octile distances over the
                // passable cells whatever their terrain (swamp `S` included),
                // so the cell costs a map carries are left out here.
                let grid = Grid::from_mask(
                    map.rows(),
                    map.cols(),
                    Grid::new(&map, Connectivity::Eight, Corners::NoCut)
                        .passable()
                        .to_vec(),
                    Connectivity::Eight,
                    Corners::NoCut,
                );
                let jumps = (options.planner == ScenPlanner::Jps).then(|| {
                    let bits = BitGrid::new(map.rows(), map.cols(), grid.passable());
                    match JumpTable::new(bits) {
                        Ok(table) => Jumper::Table(table),
                        Err(bits) => Jumper::Planes(*bits),
                    }
                });
                summary.precompute_s += t.elapsed().as_secs_f64();
                maps.push(Prepared {
                    name: p.map.clone(),
                    grid,
                    jumps,
                });
                maps.len() - 1
            }
        };
        let (rows, cols) = (maps[k].grid.rows(), maps[k].grid.cols());
        let bad_field = |field: usize, message: String| FileError::Parse {
            path: scen.to_path_buf(),
            error: ParseError::at(p.line, p.columns[field], message),
        };
        if (p.width, p.height) != (cols, rows) {
            return Err(bad_field(
                2,
                format!(
                    "the line says {} is {}x{} (width x height), but it is {cols}x{rows}",
                    p.map, p.width, p.height
                ),
            ));
        }
        // The start's x is field 5, the goal's field 7.
        for (what, q, field) in [("start", p.start, 4), ("goal", p.goal, 6)] {
            if q.0 >= rows || q.1 >= cols {
                return Err(bad_field(
                    field,
                    format!(
                        "the {what} (x {}, y {}) is outside {} (width {cols}, height {rows})",
                        q.1, q.0, p.map
                    ),
                ));
            }
            if !maps[k].grid.is_passable(q) {
                return Err(bad_field(
                    field,
                    format!(
                        "the {what} (x {}, y {}; row {}, column {}) is on a blocked cell of {}",
                        q.1, q.0, q.0, q.1, p.map
                    ),
                ));
            }
        }
        which.push(k);
    }
    let solve = |memory: &mut Memory, (p, &k): (&movingai::ScenProblem, &usize)| {
        let m = &maps[k];
        let t = Instant::now();
        // Both ends were checked passable above.
        let (got, expanded) = {
            let (s, g) = (m.grid.index(p.start), m.grid.index(p.goal));
            if let Some(Jumper::Table(table)) = &m.jumps {
                let mut search = JpsSearch::new(table, &mut memory.jps, s, g, false);
                search.finish();
                (search.length(), search.state().expanded)
            } else if let Some(Jumper::Planes(bits)) = &m.jumps {
                let mut search = JpsSearch::new(bits, &mut memory.jps, s, g, false);
                search.finish();
                (search.length(), search.state().expanded)
            } else {
                let mut search = m.grid.search(&mut memory.astar, s, g, Heuristic::Octile);
                search.finish();
                (search.cost(), search.state().expanded)
            }
        };
        Solved {
            line: ScenLine {
                line: p.line,
                start: p.start,
                goal: p.goal,
                expected: p.optimal,
                got,
            },
            time_s: t.elapsed().as_secs_f64(),
            expanded,
        }
    };
    // More threads than cores (or problems) only compete: capped at both.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = options
        .jobs
        .unwrap_or(cores)
        .min(cores)
        .min(problems.len())
        .max(1);
    let one_thread = || {
        let mut memory = Memory::default();
        problems
            .iter()
            .zip(&which)
            .map(|x| solve(&mut memory, x))
            .collect::<Vec<Solved>>()
    };
    if options.baseline && jobs > 1 {
        let t = Instant::now();
        let _ = one_thread();
        summary.wall_one_s = Some(t.elapsed().as_secs_f64());
    }
    let t = Instant::now();
    let solved: Vec<Solved> = if jobs == 1 {
        one_thread()
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| FileError::Io {
                path: scen.to_path_buf(),
                source: std::io::Error::other(e),
            })?;
        pool.install(|| {
            problems
                .par_iter()
                .zip(which.par_iter())
                .map_init(Memory::default, solve)
                .collect()
        })
    };
    summary.wall_s = t.elapsed().as_secs_f64();
    summary.jobs = jobs;
    for o in solved {
        summary.total_s += o.time_s;
        summary.expanded += o.expanded;
        summary.problems += 1;
        on_problem(&o.line);
        if o.line
            .got
            .is_some_and(|l| (l - o.line.expected).abs() <= 1e-4)
        {
            summary.matches += 1;
        } else {
            summary.mismatches.push(o.line);
        }
    }
    Ok(summary)
}
