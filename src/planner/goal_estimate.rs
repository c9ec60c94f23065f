//! Theta*'s estimate of the distance still to go: the straight line to the
//! goal where the goal is in sight, and the way round the obstacles' corners
//! where it is not ([`super::corners`]).
//!
//! For a cell `p` that does not see the goal, any path to it bends first at
//! some corner, so the shortest way is at least
//! `phi(p) = min over corners c of |p - c| + dist(c)`, with `dist(c)` the
//! corner's distance to the goal (the corner graph's, per leg). The estimate
//! is the straight line `e(p)` where `p` sees the goal and `max(e(p), phi(p))`
//! where it does not; it is never higher than the true any-angle distance and
//! changes by at most the step between neighbours, so Theta* with it keeps its
//! guarantees. Between two cells both in sight or both hidden, both `e` and
//! `phi` are distances to a set of weighted points and change by at most the
//! step; from a hidden `q` to a neighbour `p` in sight, `phi(q) <= d(q) <=
//! step + e(p)`. Where the straight line to the goal only grazes a blocked
//! square, Theta*'s sight fails but the grazed corner lies on the line, so
//! `phi(p) <= e(p)` (up to rounding): the estimate is the straight line there
//! too.
//!
//! Kept cheap, because it is asked once per generated cell:
//! - each cell's estimate is computed once per leg;
//! - `phi` is a minimum over the few corners that can be nearest (by the
//!   weighted distance) anywhere in the cell's block of 8x8 cells, listed the
//!   first time a cell of the block is asked;
//! - whether a cell sees the goal is first asked of the two boxes of blocked
//!   cells that last hid it from cells of the same block (an exact test
//!   against each box), and only then by a line-of-sight check; a check that
//!   fails names the blocked cell, grown into a box of blocked cells for the
//!   block's next cells.
//!
//! Without a corner graph (an open grid, or one with too many corners: see
//! [`super::bitgrid::BitGrid::with_sight`]) the estimate is the straight line.

use super::bitgrid::BitGrid;
use super::corners::{Point, centre, touches_box};
use super::los::{distance, first_blocked};
use crate::map::Pos;

/// The side of the blocks whose nearest corners are listed together.
const BLOCK: usize = 8;

/// A cell whose estimate is not computed yet (see [`GoalEstimate`]'s `h`).
const UNKNOWN: u64 = 0;

/// The bits the estimates are stored XOR.
const NAN_BITS: u64 = 0x7ff8_0000_0000_0000;

/// A block whose candidate corners are not listed yet (its `count`).
const NONE: u32 = u32::MAX;

/// A box of blocked cells: rows `r0..=r1`, columns `c0..=c1`.
type CellBox = (u32, u32, u32, u32);

/// No box (`r0 > r1`).
const NO_BOX: CellBox = (1, 0, 0, 0);

/// One block's remembered work, for the current leg.
#[derive(Clone, Copy)]
struct Block {
    /// Its candidate corners: `candidates[first..first + count]`
    /// (`count == NONE`: not listed yet).
    first: u32,
    count: u32,
    /// The last two boxes of blocked cells that hid the goal from a cell of
    /// the block, the latest first.
    blockers: [CellBox; 2],
}

const FRESH: Block = Block {
    first: 0,
    count: NONE,
    blockers: [NO_BOX; 2],
};

/// The estimate for one leg's goal, with its per-cell and per-block caches;
/// the memory is kept from leg to leg, and only what a leg wrote is reset.
#[derive(Default)]
pub struct GoalEstimate {
    goal: Pos,
    goal_point: Point,
    cols: usize,
    /// Each cell's estimate, its bits XOR NaN's ([`UNKNOWN`] 0: not yet
    /// computed this leg), so that a fresh array is zeroed memory, mapped by
    /// the kernel page by page as a leg first touches it (4080x4080: 133 MB
    /// not written up front), as the search's nodes are.
    h: Vec<u64>,
    /// The cells whose estimate this leg computed.
    computed: Vec<u32>,
    /// Each corner's distance to the goal (empty: straight lines only).
    dist: Vec<f64>,
    /// Blocks per row, the blocks, and the ones this leg listed.
    block_cols: usize,
    blocks: Vec<Block>,
    listed: Vec<u32>,
    /// The blocks' candidate corners, each as its doubled coordinates, its
    /// distance to the goal and the least its weighted distance can be from
    /// the block's cells; a block's in that order, so that the minimum's loop
    /// stops at the first that cannot win.
    candidates: Vec<[f64; 4]>,
    /// Every corner's weighted distance from a block's middle (scratch).
    weights: Vec<f64>,
}

impl GoalEstimate {
    /// Starts a leg from `start` towards `goal` on `grid`: forgets the last
    /// leg's values and, unless the ends see each other (then the straight
    /// line is the estimate, and Theta* goes straight), finds every corner's
    /// distance to the goal.
    pub fn prepare(&mut self, grid: &BitGrid, start: Pos, goal: Pos) {
        for &c in &self.computed {
            self.h[c as usize] = UNKNOWN;
        }
        self.computed.clear();
        for &b in &self.listed {
            self.blocks[b as usize] = FRESH;
        }
        self.listed.clear();
        self.candidates.clear();
        self.goal = goal;
        self.goal_point = centre(goal);
        self.dist.clear();
        let (rows, cols) = (grid.rows(), grid.cols());
        let Some(graph) = grid.corners() else {
            return;
        };
        let inside = |p: Pos| p.0 < rows && p.1 < cols;
        if graph.is_empty() || !inside(start) || !inside(goal) || grid.line_of_sight(start, goal) {
            return;
        }
        let cells = rows * cols;
        if self.h.len() != cells || self.cols != cols {
            self.h = vec![UNKNOWN; cells];
            self.cols = cols;
            self.block_cols = cols.div_ceil(BLOCK);
            self.blocks = vec![FRESH; rows.div_ceil(BLOCK) * self.block_cols];
        }
        graph.to_goal(goal, grid, &mut self.dist);
    }

    /// The estimate of cell `cell` at `p` (row-major index and position),
    /// computed once per leg.
    ///
    /// # Panics
    /// If `p` is off the grid of the last [`GoalEstimate::prepare`] or `cell`
    /// is not its index: Theta* asks only for cells of its own grid.
    #[inline(always)]
    pub fn get(&mut self, grid: &BitGrid, cell: usize, p: Pos) -> f64 {
        if self.dist.is_empty() {
            // The straight line: cheaper to compute again than to remember.
            return distance(p, self.goal);
        }
        let h = f64::from_bits(self.h[cell] ^ NAN_BITS);
        if !h.is_nan() {
            return h;
        }
        let h = self.compute(grid, p);
        self.h[cell] = h.to_bits() ^ NAN_BITS;
        self.computed.push(cell as u32);
        h
    }

    fn compute(&mut self, grid: &BitGrid, p: Pos) -> f64 {
        let e = distance(p, self.goal);
        let Some(graph) = grid.corners() else {
            return e;
        };
        let b = (p.0 / BLOCK) * self.block_cols + p.1 / BLOCK;
        if self.blocks[b].count == NONE {
            self.list(graph.points(), grid.rows(), grid.cols(), b);
        }
        let block = self.blocks[b];
        let here = centre(p);
        let (lo, hi) = (block.first as usize, (block.first + block.count) as usize);
        let (y, x) = (here.0 as f64, here.1 as f64);
        let mut phi = f64::INFINITY;
        for &[cy, cx, d, least] in &self.candidates[lo..hi] {
            if least >= phi {
                break;
            }
            let v = 0.5 * ((cy - y) * (cy - y) + (cx - x) * (cx - x)).sqrt() + d;
            if v < phi {
                phi = v;
            }
        }
        if phi <= e {
            return e;
        }
        // Whether the goal is hidden: first by the boxes that hid it last.
        for &(r0, r1, c0, c1) in &block.blockers {
            if r0 <= r1 {
                let cells = (r0 as usize, r1 as usize, c0 as usize, c1 as usize);
                if touches_box(here, self.goal_point, cells) {
                    return phi;
                }
            }
        }
        // In sight (the quick check), or hidden by a box not seen yet (the
        // walk that names its first blocked cell).
        if grid.line_of_sight(p, self.goal) {
            return e;
        }
        match first_blocked(|r, c| grid.open(r as isize, c as isize), p, self.goal) {
            None => e,
            Some(q) => {
                let (r0, r1, c0, c1) = grid.blocked_box(q);
                let found = (r0 as u32, r1 as u32, c0 as u32, c1 as u32);
                let blockers = &mut self.blocks[b].blockers;
                *blockers = [found, blockers[0]];
                phi
            }
        }
    }

    /// Lists block `b`'s candidate corners: those that may be the nearest (by
    /// distance plus the corner's distance to the goal) from some cell of the
    /// block. Every cell centre is within `radius` of the block's middle `m`,
    /// so a corner is out when even its nearest case, `|m - c| - radius +
    /// dist(c)`, exceeds another corner's farthest, `|m - c'| + radius + dist(c')`.
    fn list(&mut self, points: &[Point], rows: usize, cols: usize, b: usize) {
        let (r0, c0) = ((b / self.block_cols) * BLOCK, (b % self.block_cols) * BLOCK);
        let (r1, c1) = ((r0 + BLOCK).min(rows) - 1, (c0 + BLOCK).min(cols) - 1);
        // The middle of the block's cell centres, doubled: (2 r0 + 1 + 2 r1 + 1) / 2.
        let (my, mx) = ((r0 + r1 + 1) as f64, (c0 + c1 + 1) as f64);
        let radius = 0.5 * (((r1 - r0).pow(2) + (c1 - c0).pow(2)) as f64).sqrt();
        let weighted = |k: usize| {
            let (dy, dx) = (points[k].0 as f64 - my, points[k].1 as f64 - mx);
            0.5 * (dy * dy + dx * dx).sqrt() + self.dist[k]
        };
        self.weights.clear();
        self.weights.extend((0..points.len()).map(weighted));
        let best = self.weights.iter().copied().fold(f64::INFINITY, f64::min) + radius;
        let first = self.candidates.len();
        // A little slack: a corner on the limit may still be the nearest.
        let limit = best + radius + 1e-9 * (1.0 + best);
        for (k, &w) in self.weights.iter().enumerate() {
            if best.is_finite() && w <= limit {
                let (cy, cx) = (points[k].0 as f64, points[k].1 as f64);
                let least = w - radius - 1e-9 * (1.0 + w);
                self.candidates.push([cy, cx, self.dist[k], least]);
            }
        }
        self.candidates[first..].sort_unstable_by(|a, b| a[3].total_cmp(&b[3]));
        self.blocks[b] = Block {
            first: first as u32,
            count: (self.candidates.len() - first) as u32,
            ..self.blocks[b]
        };
        self.listed.push(b as u32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::los::line_of_sight;
    use proptest::prelude::*;

    /// Every cell's shortest any-angle distance to `goal` through cell
    /// centres in line of sight (Dijkstra over all pairs: small grids only).
    fn exact(rows: usize, cols: usize, free: &[bool], goal: Pos) -> Vec<f64> {
        let n = rows * cols;
        let pos = |i: usize| (i / cols, i % cols);
        let open = |r: usize, c: usize| free[r * cols + c];
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        dist[goal.0 * cols + goal.1] = 0.0;
        while let Some(u) = (0..n)
            .filter(|&i| !done[i] && dist[i].is_finite())
            .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
        {
            done[u] = true;
            for v in 0..n {
                if free[v] && !done[v] && line_of_sight(open, pos(u), pos(v)) {
                    dist[v] = dist[v].min(dist[u] + distance(pos(u), pos(v)));
                }
            }
        }
        dist
    }

    fn grid_of(rows: usize, cols: usize, blocked: &[bool]) -> (Vec<bool>, BitGrid) {
        let free: Vec<bool> = blocked.iter().map(|b| !b).collect();
        let grid = BitGrid::new(rows, cols, &free)
            .with_sight()
            .with_corner_limit(64);
        (free, grid)
    }

    #[test]
    fn round_a_wall_the_estimate_is_the_way_round() {
        // A wall across all but the last column: from the far side the goal
        // is hidden, and the estimate is the way round the wall's end.
        let (rows, cols) = (7, 9);
        let mut blocked = vec![false; rows * cols];
        for c in 0..cols - 1 {
            blocked[3 * cols + c] = true;
        }
        let (free, grid) = grid_of(rows, cols, &blocked);
        assert!(grid.corners().is_some_and(|g| g.len() == 2));
        let goal = (6, 0);
        let mut est = GoalEstimate::default();
        let p = (0, 0);
        est.prepare(&grid, p, goal);
        let truth = exact(rows, cols, &free, goal);
        let h = est.get(&grid, 0, p);
        // The straight line is 6; round the wall's end (grid points (3, 8)
        // and (4, 8)) it is about 17; the path through centres a little more.
        assert!(h > 16.0 && h <= truth[0] + 1e-9, "{h} {}", truth[0]);
        // In sight of the goal, the straight line.
        assert_eq!(est.get(&grid, 5 * cols + 4, (5, 4)), distance((5, 4), goal));
        // Asked again, the same value (from the cache).
        assert_eq!(est.get(&grid, 0, p), h);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// Never above the true distance through centres in sight (so never
        /// above Theta*'s), and changing by at most a step between neighbours.
        #[test]
        fn never_too_high_and_consistent(
            (rows, cols, blocked, goal) in (3usize..16, 3usize..16).prop_flat_map(|(r, c)| {
                (Just(r), Just(c), proptest::collection::vec(proptest::bool::weighted(0.2), r * c), (0..r, 0..c))
            })
        ) {
            let mut blocked = blocked;
            blocked[goal.0 * cols + goal.1] = false;
            let (free, grid) = grid_of(rows, cols, &blocked);
            let truth = exact(rows, cols, &free, goal);
            let mut est = GoalEstimate::default();
            // Twice: the second leg must not see the first one's caches.
            for g in [(0, 0), goal] {
                if blocked[g.0 * cols + g.1] {
                    continue;
                }
                // From a start that does not see the goal, if there is one.
                let start = (0..rows * cols)
                    .map(|i| (i / cols, i % cols))
                    .find(|&p| free[p.0 * cols + p.1] && !grid.line_of_sight(p, g))
                    .unwrap_or(g);
                est.prepare(&grid, start, g);
                let truth_g = if g == goal { truth.clone() } else { exact(rows, cols, &free, g) };
                let h: Vec<f64> = (0..rows * cols)
                    .map(|i| est.get(&grid, i, (i / cols, i % cols)))
                    .collect();
                for i in (0..rows * cols).filter(|&i| free[i]) {
                    prop_assert!(h[i] <= truth_g[i] + 1e-9, "cell {i}: {} > {}", h[i], truth_g[i]);
                    prop_assert!(h[i] >= distance((i / cols, i % cols), g) - 1e-12);
                    let (r, c) = (i / cols, i % cols);
                    for (dr, dc) in [(0isize, 1isize), (1, 0), (1, 1), (1, -1)] {
                        let (nr, nc) = (r as isize + dr, c as isize + dc);
                        if nr < 0 || nc < 0 || nr as usize >= rows || nc as usize >= cols {
                            continue;
                        }
                        let j = nr as usize * cols + nc as usize;
                        // A legal step: a diagonal one needs both side cells free.
                        let legal = free[j]
                            && (dr == 0 || dc == 0
                                || (free[nr as usize * cols + c] && free[r * cols + nc as usize]));
                        if legal {
                            let step = distance((r, c), (nr as usize, nc as usize));
                            prop_assert!(h[i] == h[j] || (h[i] - h[j]).abs() <= step + 1e-9, "{i} {j}: {} {}", h[i], h[j]);
                        }
                    }
                }
            }
        }
    }
}
