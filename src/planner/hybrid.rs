//! The hybrid TOM -> A* planner the study proposed: a short, rough TOM run
//! narrows A*'s search to a corridor.
//!
//! Per leg: TOM runs a few iterations with a generous mass on the map (on
//! maps above [`HybridParams::tom_cells`] cells, on a copy coarsened by the
//! smallest factor `k` that brings it under, see [`Map::coarsen`], or at half
//! that factor when the coarse copy closes the way); the cells
//! whose density exceeds [`HybridParams::threshold`] (each TOM cell standing
//! for its `k x k` block), plus the leg's endpoints, dilated by
//! [`HybridParams::margin`] TOM cells, are the corridor. A* searches only the
//! corridor's free cells. When it finds no path there the threshold is halved
//! and the margin doubled, and A* tries again, at most [`HybridParams::max_widenings`] times; then A*
//! searches the whole map. So the hybrid is complete: it reports "no path"
//! only when the whole-map A* finds none, i.e. exactly when none exists. Its
//! paths are legal on the map (the corridor grid allows a subset of the map's
//! moves under the same rules) but may be longer than the optimum when the
//! corridor misses the shortest way.
//!
//! ```
//! use tomstar::planner::hybrid::HybridParams;
//! use tomstar::planner::{NoObserver, PlannerKind, PlannerSpec, plan};
//!
//! let map = tomstar::io::study::parse(include_bytes!("../../maps/ryu2_multipath.map"))?;
//! let problem = map.problem()?;
//! let r = plan(&problem, &PlannerSpec::Hybrid(HybridParams::default()), &mut NoObserver)?;
//! assert_eq!(r.planner, PlannerKind::Hybrid);
//! assert!(r.found);
//! let report = r.hybrid.as_ref().unwrap();
//! // A* searched a corridor, not the whole 40x40 map.
//! assert!(report.corridor_cells < 40 * 40);
//! assert!(r.length.unwrap() >= 61.2132);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::astar::{Step, with_state};
use super::grid::{Connectivity, Corners, Grid};
use super::legs::{Leg, LegOutcome, LegPlanner};
use super::tom::{MassMode, TomParams};
use super::{CancelOnly, Observer, PlanError, PlanResult, PlannerKind, PlannerSpec};
use crate::map::{Cell, Map, Problem};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The search mark of a corridor cell A* did not reach, beside
/// [`super::astar::OPEN`] and [`super::astar::CLOSED`] (the editor draws the
/// corridor under A*'s sets, see [`crate::palette::CORRIDOR_CELL`]).
pub const CORRIDOR: u8 = 4;

/// The hybrid's settings. The defaults were chosen on the study's maps: a
/// field that has only started to condense already marks the channels worth
/// searching, and a wide margin costs A* little.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HybridParams {
    /// TOM's iteration cap (default 15: the penalty is still 1 to 1.5, the
    /// field grey but placed).
    pub tom_iterations: usize,
    /// TOM's mass: this times the geodesic start-goal distance over the cell
    /// count (default 4, against TOM's own 1.5: a wider channel).
    pub mass_factor: f64,
    /// A cell is in the corridor when its density exceeds this (default 0.3).
    pub threshold: f64,
    /// The corridor's dilation in TOM cells (Chebyshev radius; default 2).
    pub margin: usize,
    /// How often the corridor is widened (threshold halved, margin doubled)
    /// before A* searches the whole map
    /// (default 2).
    pub max_widenings: usize,
    /// TOM runs on a coarsened copy when the map has more cells than this
    /// (default 4096, i.e. 64 x 64).
    pub tom_cells: usize,
    /// A*'s moves (default 8-connected).
    pub connectivity: Connectivity,
    /// A*'s corner rule (default corner cutting, the study's rule).
    pub corners: Corners,
}

impl Default for HybridParams {
    fn default() -> Self {
        HybridParams {
            tom_iterations: 15,
            mass_factor: 4.0,
            threshold: 0.3,
            margin: 2,
            max_widenings: 2,
            tom_cells: 4096,
            connectivity: Connectivity::Eight,
            corners: Corners::Cut,
        }
    }
}

impl HybridParams {
    /// The coarsening factor for a `rows x cols` map: the smallest `k` with
    /// `ceil(rows/k) * ceil(cols/k) <= tom_cells` (1 on small maps).
    ///
    /// ```
    /// use tomstar::planner::hybrid::HybridParams;
    /// let p = HybridParams::default();
    /// assert_eq!(p.coarsening(40, 40), 1);
    /// assert_eq!(p.coarsening(240, 240), 4); // 60 x 60
    /// ```
    pub fn coarsening(&self, rows: usize, cols: usize) -> usize {
        let limit = self.tom_cells.max(1);
        (1..=rows.max(cols).max(1))
            .find(|&k| rows.div_ceil(k) * cols.div_ceil(k) <= limit)
            .unwrap_or(1)
    }

    /// The TOM settings of the hybrid's first phase.
    pub fn tom_params(&self) -> TomParams {
        TomParams {
            max_iterations: self.tom_iterations,
            auto_mass_factor: self.mass_factor,
            mass: MassMode::Auto,
            max_rounds: 0,
            ..TomParams::default()
        }
    }
}

/// The hybrid's own numbers (JSON: `tom_ms`, `astar_ms`, `corridor_cells`,
/// `widenings`, `fallback`, `coarsening`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct HybridReport {
    /// Time in TOM (building its map included), summed over the legs.
    pub tom_ms: f64,
    /// Time building corridors, summed over the legs.
    pub corridor_ms: f64,
    /// Time in A* (every attempt), summed over the legs.
    pub astar_ms: f64,
    /// Free cells of the corridor A* last searched on each leg, summed (the
    /// whole map's free cells for a leg that fell back).
    pub corridor_cells: usize,
    /// Times a corridor was widened, summed over the legs.
    pub widenings: usize,
    /// Whether some leg fell back to A* on the whole map.
    pub fallback: bool,
    /// The coarsening factor of TOM's map, the largest over the legs (1: TOM
    /// ran on the map itself). When the coarse copy does not connect a leg's
    /// ends, TOM runs once more at half the factor.
    pub coarsening: usize,
    /// TOM's iterations, summed over the legs.
    pub tom_iterations: u64,
    /// The corridors A* last searched, all legs together, row-major (for
    /// drawing; the whole map where a leg fell back).
    #[serde(skip)]
    pub corridor: Vec<bool>,
}

/// The hybrid under the multi-leg driver.
pub struct HybridLegs {
    params: HybridParams,
    report: HybridReport,
    expanded: u64,
    generated: u64,
}

impl HybridLegs {
    /// The hybrid with these settings.
    pub fn new(params: HybridParams) -> HybridLegs {
        HybridLegs {
            params,
            report: HybridReport::default(),
            expanded: 0,
            generated: 0,
        }
    }
}

/// TOM's density on the leg's map (coarsened by `k`), or `None` when TOM had
/// nothing to say (its map does not connect the leg, its numerics failed).
fn tom_density<O: Observer + ?Sized>(
    map: &Map,
    leg: Leg,
    k: usize,
    params: &HybridParams,
    observer: &O,
) -> Result<Option<(Vec<f64>, u64)>, PlanError> {
    let mut leg_map = map.clone();
    leg_map.clear_special();
    let tom_map = if k > 1 {
        let Ok(mut coarse) = leg_map.coarsen(k) else {
            return Ok(None);
        };
        let grid = Grid::new(&leg_map, Connectivity::Eight, Corners::Cut);
        let (Some(s), Some(g)) = (
            coarse_end(&grid, &coarse, leg.from, k),
            coarse_end(&grid, &coarse, leg.to, k),
        ) else {
            return Ok(None);
        };
        coarse.set(s, Cell::Start);
        coarse.set(g, Cell::Goal);
        coarse
    } else {
        leg_map.set(leg.from, Cell::Start);
        leg_map.set(leg.to, Cell::Goal);
        leg_map
    };
    // Both ends in one coarse block: nothing for TOM to do.
    let Ok(problem) = tom_map.problem() else {
        return Ok(None);
    };
    let check = || observer.cancelled();
    let spec = PlannerSpec::Tom(params.tom_params());
    match super::plan(&problem, &spec, &mut CancelOnly(&check)) {
        Ok(r) => {
            let iterations = r.iterations.unwrap_or(0);
            Ok(r.tom
                .map(|t| t.density)
                .filter(|d| d.len() == tom_map.rows() * tom_map.cols())
                .map(|d| (d, iterations)))
        }
        Err(PlanError::Cancelled) => Err(PlanError::Cancelled),
        // A numerical failure only costs the corridor: A* still plans.
        Err(PlanError::Numerical(_) | PlanError::Unsupported(_)) => Ok(None),
    }
}

/// The coarse cell standing for the fine cell `p`: its own block when the
/// block is free (wholly free fine cells), else the nearest free block among
/// its eight neighbours that `p` reaches inside the 3x3 blocks around it.
/// Marking a block that holds an obstacle as the start would let TOM's
/// channel pass a wall inside it (a start in a pocket behind a wall). `None`
/// when no such block exists.
fn coarse_end(fine: &Grid, coarse: &Map, p: crate::map::Pos, k: usize) -> Option<crate::map::Pos> {
    let own = (p.0 / k, p.1 / k);
    if coarse.get(own) == Some(Cell::Free) {
        return Some(own);
    }
    // Breadth-first over the fine cells of the 3x3 blocks around `own`.
    let (r0, c0) = (own.0.saturating_sub(1) * k, own.1.saturating_sub(1) * k);
    let (r1, c1) = (
        ((own.0 + 2) * k).min(fine.rows()),
        ((own.1 + 2) * k).min(fine.cols()),
    );
    let w = c1 - c0;
    let mut seen = vec![false; (r1 - r0) * w];
    let mut queue = std::collections::VecDeque::from([p]);
    seen[(p.0 - r0) * w + p.1 - c0] = true;
    while let Some(q) = queue.pop_front() {
        let block = (q.0 / k, q.1 / k);
        if block != own && coarse.get(block) == Some(Cell::Free) {
            return Some(block);
        }
        fine.moves()
            .for_each(fine.passable(), fine.index(q), |n, _| {
                let (nr, nc) = fine.pos(n);
                if (r0..r1).contains(&nr) && (c0..c1).contains(&nc) {
                    let i = (nr - r0) * w + nc - c0;
                    if !seen[i] {
                        seen[i] = true;
                        queue.push_back((nr, nc));
                    }
                }
            });
    }
    None
}

/// Dilates `mask` (`rows x cols`, row-major) by a Chebyshev radius: a cell is
/// set when any cell within `radius` rows and columns is. Two passes of
/// running counts (along the rows, then down the columns), O(cells) whatever
/// the radius.
pub fn dilate(mask: &[bool], rows: usize, cols: usize, radius: usize) -> Vec<bool> {
    if radius == 0 {
        return mask.to_vec();
    }
    let mut across = vec![false; mask.len()];
    let mut prefix = vec![0u32; cols + 1];
    for r in 0..rows {
        let row = &mask[r * cols..(r + 1) * cols];
        for (c, &m) in row.iter().enumerate() {
            prefix[c + 1] = prefix[c] + u32::from(m);
        }
        for c in 0..cols {
            let (lo, hi) = (c.saturating_sub(radius), (c + radius + 1).min(cols));
            across[r * cols + c] = prefix[hi] > prefix[lo];
        }
    }
    // Down the columns with a sliding window of counts per column, row by
    // row (cache-friendly: no strided walk).
    let mut out = vec![false; mask.len()];
    let mut window = vec![0u32; cols];
    for r in 0..=radius.min(rows.saturating_sub(1)) {
        for (w, &a) in window.iter_mut().zip(&across[r * cols..(r + 1) * cols]) {
            *w += u32::from(a);
        }
    }
    for r in 0..rows {
        for (o, &w) in out[r * cols..(r + 1) * cols].iter_mut().zip(&window) {
            *o = w > 0;
        }
        if r + radius + 1 < rows {
            let add = (r + radius + 1) * cols;
            for (w, &a) in window.iter_mut().zip(&across[add..add + cols]) {
                *w += u32::from(a);
            }
        }
        if r >= radius {
            let sub = (r - radius) * cols;
            for (w, &a) in window.iter_mut().zip(&across[sub..sub + cols]) {
                *w -= u32::from(a);
            }
        }
    }
    out
}

/// The leg's corridor seed on the full map: the cells whose TOM cell's density
/// exceeds the threshold, and the leg's endpoints.
fn corridor_seed(
    rows: usize,
    cols: usize,
    density: Option<&[f64]>,
    k: usize,
    threshold: f64,
    leg: Leg,
) -> Vec<bool> {
    let mut seed = vec![false; rows * cols];
    if let Some(d) = density {
        let tcols = cols.div_ceil(k);
        for r in 0..rows {
            for c in 0..cols {
                seed[r * cols + c] = d[(r / k) * tcols + c / k] > threshold;
            }
        }
    }
    seed[leg.from.0 * cols + leg.from.1] = true;
    seed[leg.to.0 * cols + leg.to.1] = true;
    seed
}

/// One A* search from `leg.from` to `leg.to` on `grid`: the path and its
/// length, or `None`; counts its expansions.
fn search<O: Observer + ?Sized>(
    grid: &Grid,
    leg: Leg,
    observer: &mut O,
    counts: (&mut u64, &mut u64),
) -> Result<Option<(Vec<crate::map::Pos>, f64)>, PlanError> {
    let (a, b) = (grid.index(leg.from), grid.index(leg.to));
    with_state(|state| {
        let mut s = grid.search(state, a, b, grid.heuristic());
        let end = s.run(observer).ok_or(PlanError::Cancelled)?;
        *counts.0 += s.state().expanded;
        *counts.1 += s.state().generated;
        Ok((end == Step::Found)
            .then(|| s.path())
            .flatten()
            .map(|(cells, cost)| {
                let cells: Vec<_> = cells.into_iter().map(|i| grid.pos(i)).collect();
                // The search's g is the cost; on uniform ground, the length.
                let length = if grid.uniform() {
                    cost
                } else {
                    super::grid::path_length(&cells)
                };
                (cells, length)
            }))
    })
}

impl LegPlanner for HybridLegs {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Hybrid
    }

    fn complete(&self) -> bool {
        true
    }

    fn plan_leg<O: Observer + ?Sized>(
        &mut self,
        problem: &Problem,
        grid: &Grid,
        leg: Leg,
        observer: &mut O,
    ) -> Result<LegOutcome, PlanError> {
        let p = self.params;
        let (rows, cols) = (grid.rows(), grid.cols());
        let mut k = p.coarsening(rows, cols);
        if self.report.corridor.len() != rows * cols {
            self.report.corridor = vec![false; rows * cols];
        }

        let t = Instant::now();
        let mut tom = tom_density(&problem.map, leg, k, &p, observer)?;
        if tom.is_none() && k > 1 {
            // The coarse copy closed the way (a door narrower than a block):
            // once more at half the coarsening.
            k = k.div_ceil(2);
            tom = tom_density(&problem.map, leg, k, &p, observer)?;
        }
        self.report.coarsening = self.report.coarsening.max(k);
        self.report.tom_ms += t.elapsed().as_secs_f64() * 1e3;
        self.report.tom_iterations += tom.as_ref().map_or(0, |t| t.1);

        let free = grid.passable().iter().filter(|&&x| x).count();
        let before = self.expanded;
        let mut previous_cells = 0;
        for attempt in 0..=p.max_widenings {
            let t = Instant::now();
            // Widening: half the threshold (a grey, broken channel joins up)
            // and twice the margin.
            let seed = corridor_seed(
                rows,
                cols,
                tom.as_ref().map(|t| t.0.as_slice()),
                k,
                p.threshold / f64::from(1u32 << attempt.min(31)),
                leg,
            );
            let margin = (p.margin << attempt) * k;
            let mut mask = dilate(&seed, rows, cols, margin);
            for (m, &free) in mask.iter_mut().zip(grid.passable()) {
                *m &= free;
            }
            let cells = mask.iter().filter(|&&x| x).count();
            self.report.corridor_ms += t.elapsed().as_secs_f64() * 1e3;
            // A corridor as large as the map, or no larger than the last one,
            // would repeat a search: go on to the next step at once.
            if cells == free {
                break;
            }
            if attempt > 0 {
                self.report.widenings += 1;
            }
            if cells == previous_cells {
                continue;
            }
            previous_cells = cells;
            // The corridor keeps the map's cell costs: A* in it plans cost, not length.
            let corridor = Grid::from_mask_costs(
                rows,
                cols,
                mask,
                grid.costs().map(<[f32]>::to_vec),
                grid.connectivity(),
                grid.corners(),
            );
            let t = Instant::now();
            let found = search(
                &corridor,
                leg,
                observer,
                (&mut self.expanded, &mut self.generated),
            )?;
            self.report.astar_ms += t.elapsed().as_secs_f64() * 1e3;
            if let Some((path, length)) = found {
                self.report.corridor_cells += cells;
                for (all, &m) in self.report.corridor.iter_mut().zip(corridor.passable()) {
                    *all |= m;
                }
                return Ok(LegOutcome {
                    path: Some(path),
                    length,
                    work: self.expanded - before,
                    detail: None,
                });
            }
        }
        // The whole map: what decides, exactly, whether a path exists.
        self.report.fallback = true;
        self.report.corridor_cells += free;
        for (all, &m) in self.report.corridor.iter_mut().zip(grid.passable()) {
            *all |= m;
        }
        let t = Instant::now();
        let found = search(
            grid,
            leg,
            observer,
            (&mut self.expanded, &mut self.generated),
        )?;
        self.report.astar_ms += t.elapsed().as_secs_f64() * 1e3;
        let (path, length) = match found {
            Some((path, length)) => (Some(path), length),
            None => (None, 0.0),
        };
        Ok(LegOutcome {
            path,
            length,
            work: self.expanded - before,
            detail: None,
        })
    }

    fn finish(self, result: &mut PlanResult) {
        result.expanded = Some(self.expanded);
        result.generated = Some(self.generated);
        result.iterations = Some(self.report.tom_iterations);
        result.hybrid = Some(self.report);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dilation_is_a_chebyshev_square() {
        let mut m = vec![false; 5 * 6];
        m[2 * 6 + 3] = true;
        let d = dilate(&m, 5, 6, 1);
        let set: Vec<usize> = (0..30).filter(|&i| d[i]).collect();
        assert_eq!(set, vec![8, 9, 10, 14, 15, 16, 20, 21, 22]);
        assert_eq!(dilate(&m, 5, 6, 10).iter().filter(|&&x| x).count(), 30);
        assert_eq!(dilate(&m, 5, 6, 0), m);
        // Against the definition, on a scattered mask of odd shape.
        let (rows, cols) = (7, 11);
        let m: Vec<bool> = (0..rows * cols).map(|i| (i * 37 + 5) % 23 == 0).collect();
        for radius in 0..5 {
            let d = dilate(&m, rows, cols, radius);
            for r in 0..rows {
                for c in 0..cols {
                    let near = (0..rows * cols).any(|j| {
                        m[j] && (j / cols).abs_diff(r) <= radius && (j % cols).abs_diff(c) <= radius
                    });
                    assert_eq!(d[r * cols + c], near, "radius {radius} at ({r}, {c})");
                }
            }
        }
    }

    #[test]
    fn coarsening_brings_the_map_under_the_limit() {
        let p = HybridParams::default();
        for (r, c) in [(1, 1), (64, 64), (65, 64), (240, 240), (1000, 17)] {
            let k = p.coarsening(r, c);
            assert!(r.div_ceil(k) * c.div_ceil(k) <= p.tom_cells, "{r}x{c}: {k}");
            assert!(k == 1 || r.div_ceil(k - 1) * c.div_ceil(k - 1) > p.tom_cells);
        }
    }
}
