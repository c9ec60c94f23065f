//! Re-planning against planning from scratch (issue 12's benchmark): single
//! cells blocked one after another at random positions on the current path
//! (a fixed seed), each followed by a D* Lite repair and, on the same map, A*
//! from scratch; medians of their times and expansions.

use super::{Bench, BenchError};
use crate::compare::median;
use crate::map::{Problem, SplitMix};
use crate::planner::grid::{Connectivity, Corners};
use crate::planner::replan::Replanner;
use crate::table::{self, Column, Format, Value};

/// Blocks per map.
pub const BLOCKS: usize = 100;

/// The seed of the block positions.
pub const SEED: u64 = 12;

/// One map's run: every block's repair and scratch figures.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockRun {
    /// The map's name.
    pub name: String,
    /// Its size, rows x cols.
    pub size: (usize, usize),
    /// Cells the first plan expanded, and its time (ms).
    pub first_expanded: u64,
    /// The first plan's time (ms).
    pub first_ms: f64,
    /// Per block: D* Lite's repair expansions and time (ms).
    pub repair_expanded: Vec<u64>,
    /// Per block: the repair's time (ms).
    pub repair_ms: Vec<f64>,
    /// Per block: A* from scratch, expansions.
    pub scratch_expanded: Vec<u64>,
    /// Per block: A* from scratch, time (ms).
    pub scratch_ms: Vec<f64>,
    /// Blocks after which the repaired and the scratch lengths differed by
    /// more than 1e-9 (must be 0).
    pub mismatches: usize,
    /// Blocks that cut the goal off (their repair found no path, as did A*);
    /// each was measured, then taken back.
    pub cut_offs: usize,
}

fn median_count(v: &[u64]) -> f64 {
    median(&v.iter().map(|&x| x as f64).collect::<Vec<_>>())
}

impl BlockRun {
    /// Median repair expansions.
    pub fn repair_expanded_median(&self) -> f64 {
        median_count(&self.repair_expanded)
    }
    /// Median scratch expansions.
    pub fn scratch_expanded_median(&self) -> f64 {
        median_count(&self.scratch_expanded)
    }
    /// Median repair time (ms).
    pub fn repair_ms_median(&self) -> f64 {
        median(&self.repair_ms)
    }
    /// Median scratch time (ms).
    pub fn scratch_ms_median(&self) -> f64 {
        median(&self.scratch_ms)
    }
    /// Median repair expansions over median scratch expansions.
    pub fn expanded_ratio(&self) -> f64 {
        self.repair_expanded_median() / self.scratch_expanded_median().max(1.0)
    }
    /// Median repair time over median scratch time.
    pub fn time_ratio(&self) -> f64 {
        self.repair_ms_median() / self.scratch_ms_median().max(1e-9)
    }
}

/// Blocks `blocks` cells one by one, each at a random position of the current
/// path (never the start or the goal), repairing after each, and plans the
/// same map from scratch with A* for comparison. A block that cuts the goal
/// off is measured and then taken back. Stops early only when the path has no
/// inner cell left (start and goal adjacent).
pub fn blocks_on_path(
    name: &str,
    problem: &Problem,
    connectivity: Connectivity,
    corners: Corners,
    blocks: usize,
    seed: u64,
) -> Result<BlockRun, BenchError> {
    let mut replanner = Replanner::new(problem, connectivity, corners)
        .map_err(|e| BenchError::Run(format!("{name}: {e}")))?;
    let first = replanner.plan();
    let mut run = BlockRun {
        name: name.to_string(),
        size: (problem.rows(), problem.cols()),
        first_expanded: first.expanded,
        first_ms: first.time_ms,
        repair_expanded: Vec::new(),
        repair_ms: Vec::new(),
        scratch_expanded: Vec::new(),
        scratch_ms: Vec::new(),
        mismatches: 0,
        cut_offs: 0,
    };
    let mut rng = SplitMix(seed);
    let mut path = first.path;
    for _ in 0..blocks {
        // Inner cells only: the start and the goal stay free.
        if path.len() < 3 {
            break;
        }
        let k = 1 + (rng.next() % (path.len() as u64 - 2)) as usize;
        replanner
            .apply(&[(path[k], false)])
            .map_err(|e| BenchError::Run(format!("{name}: {e}")))?;
        let repair = replanner.plan();
        let scratch = replanner.scratch();
        let agree = match (repair.cost, scratch.cost) {
            (Some(a), Some(b)) => (a - b).abs() <= 1e-9,
            (a, b) => a.is_none() && b.is_none(),
        };
        if !agree {
            run.mismatches += 1;
        }
        run.repair_expanded.push(repair.expanded);
        run.repair_ms.push(repair.time_ms);
        run.scratch_expanded.push(scratch.expanded);
        run.scratch_ms.push(scratch.time_ms);
        if repair.found {
            path = repair.path;
        } else {
            // The block cut the goal off (a one-cell passage): measured, then
            // taken back unmeasured, so the next block has a path to sit on.
            run.cut_offs += 1;
            let blocked = path[k];
            replanner
                .apply(&[(blocked, true)])
                .map_err(|e| BenchError::Run(format!("{name}: {e}")))?;
            let _ = replanner.plan();
        }
    }
    Ok(run)
}

/// The report's columns, one row per map.
pub const COLUMNS: [Column<BlockRun>; 12] = [
    Column::new("map", "", 0, |r| Value::Text(Some(r.name.clone()))),
    Column::new("size", "", 0, |r| {
        Value::Text(Some(format!("{}x{}", r.size.0, r.size.1)))
    }),
    Column::new("blocks", "", 0, |r| {
        Value::Count(Some(r.repair_ms.len() as u64))
    }),
    Column::new("first_expanded", "cells", 0, |r| {
        Value::Count(Some(r.first_expanded))
    }),
    Column::new("repair_expanded_median", "cells", 0, |r| {
        Value::Num(Some(r.repair_expanded_median()))
    }),
    Column::new("scratch_expanded_median", "cells", 0, |r| {
        Value::Num(Some(r.scratch_expanded_median()))
    }),
    Column::new("expanded_ratio", "", 3, |r| {
        Value::Num(Some(r.expanded_ratio()))
    }),
    Column::new("repair_ms_median", "ms", 4, |r| {
        Value::Num(Some(r.repair_ms_median()))
    }),
    Column::new("scratch_ms_median", "ms", 4, |r| {
        Value::Num(Some(r.scratch_ms_median()))
    }),
    Column::new("time_ratio", "", 3, |r| Value::Num(Some(r.time_ratio()))),
    Column::new("mismatches", "", 0, |r| {
        Value::Count(Some(r.mismatches as u64))
    }),
    Column::new("cut_offs", "", 0, |r| Value::Count(Some(r.cut_offs as u64))),
];

/// The section of `report.md` and `replan.csv`, on the maps given.
pub(super) fn section(b: &mut Bench, maps: &[(String, Problem)]) -> Result<(), BenchError> {
    let mut rows = Vec::new();
    for (name, problem) in maps {
        (b.progress)(&super::Progress {
            done: b.done,
            total: b.total,
            label: format!("re-planning: {name}"),
        });
        rows.push(blocks_on_path(
            name,
            problem,
            Connectivity::Eight,
            Corners::Cut,
            BLOCKS,
            SEED,
        )?);
        b.tick(name, 1);
    }
    b.write(
        "replan.csv",
        table::render(&COLUMNS, &rows, Format::Csv).as_bytes(),
    )?;
    b.report += &format!(
        "## Re-planning: D* Lite repairs against A* from scratch\n\n{BLOCKS} single cells blocked one after another at random positions of the current path (seed {SEED}), 8-connected with corner cutting; after each block D* Lite repairs its search and A* (octile) plans the same map from scratch. Medians over the blocks; the repair's time includes applying the edit and reading the path off.\n\n{}\n",
        table::render(&COLUMNS, &rows, Format::Markdown)
    );
    Ok(())
}
