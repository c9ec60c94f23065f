//! `tomstar scen`: every problem of a MovingAI scenario against its optimal length.

use crate::io::movingai;
use crate::io::{FileError, ParseError};
use crate::planner::astar::SearchState;
use crate::planner::grid::{Connectivity, Corners, Grid};
use crate::planner::heuristic::Heuristic;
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

/// What a scenario run measured.
#[derive(Debug, Clone, Default)]
pub struct ScenSummary {
    /// The scenario file.
    pub file: PathBuf,
    /// Problems run.
    pub problems: usize,
    /// Problems whose length matched within 1e-4.
    pub matches: usize,
    /// The others.
    pub mismatches: Vec<Mismatch>,
    /// Total search time in seconds.
    pub total_s: f64,
    /// Nodes expanded in all.
    pub expanded: u64,
}

impl ScenSummary {
    /// The printed report.
    pub fn report(&self) -> String {
        let mut s = format!(
            "{}: {} problems, {} match, {} mismatch\nsearch time: total {:.3} s, mean {:.3} ms per problem, {:.1} M expansions/s ({} expanded, {:.1} ns per expansion)\n",
            self.file.display(),
            self.problems,
            self.matches,
            self.mismatches.len(),
            self.total_s,
            1e3 * self.total_s / self.problems.max(1) as f64,
            self.expanded as f64 / self.total_s.max(1e-12) / 1e6,
            self.expanded,
            1e9 * self.total_s / self.expanded.max(1) as f64,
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
}

/// Runs every problem of a MovingAI scenario with the benchmark's rules
/// (8-connected, sqrt 2 diagonals, no corner cutting, octile A*), handing each
/// problem's outcome to `on_problem` as it is done.
pub fn run_scen(
    scen: &Path,
    maps_dir: Option<&Path>,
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
        ..Default::default()
    };
    let mut current: Option<(String, Grid)> = None;
    let mut state = SearchState::default();
    for p in &problems {
        if current.as_ref().is_none_or(|(name, _)| name != &p.map) {
            let path = dir.join(&p.map);
            let map = crate::io::read_map(&path, Default::default())?;
            current = Some((
                p.map.clone(),
                Grid::new(&map, Connectivity::Eight, Corners::NoCut),
            ));
        }
        let Some((_, grid)) = current.as_ref() else {
            continue;
        };
        let (rows, cols) = (grid.rows(), grid.cols());
        let bad = |q: (usize, usize)| q.0 >= rows || q.1 >= cols;
        if bad(p.start) || bad(p.goal) {
            return Err(FileError::Parse {
                path: scen.to_path_buf(),
                error: ParseError::at(
                    p.line,
                    1,
                    format!("start or goal outside the {rows}x{cols} map"),
                ),
            });
        }
        let t = Instant::now();
        let got = if grid.is_passable(p.start) && grid.is_passable(p.goal) {
            let (s, g) = (grid.index(p.start), grid.index(p.goal));
            let mut search = grid.search(&mut state, s, g, Heuristic::Octile);
            search.finish();
            summary.expanded += search.state().expanded;
            search.path().map(|(_, l)| l)
        } else {
            None
        };
        summary.total_s += t.elapsed().as_secs_f64();
        summary.problems += 1;
        let ok = got.is_some_and(|l| (l - p.optimal).abs() <= 1e-4);
        let outcome = ScenLine {
            line: p.line,
            start: p.start,
            goal: p.goal,
            expected: p.optimal,
            got,
        };
        on_problem(&outcome);
        if ok {
            summary.matches += 1;
        } else {
            summary.mismatches.push(outcome);
        }
    }
    Ok(summary)
}
