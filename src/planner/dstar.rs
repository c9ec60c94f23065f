//! D* Lite (Koenig and Likhachev, 2002, the optimised version with `km`): an
//! incremental planner that repairs its previous search when cells change,
//! instead of planning again from scratch, and lets the start move (a robot
//! driving along its path). With a fixed start it is Lifelong Planning A*.
//!
//! The search runs backwards, from the goal: `g(s)` estimates the distance from
//! `s` to the goal, `rhs(s)` is its one-step look-ahead
//! (`min over neighbours s' of cost(s, s') + g(s')`), and only cells where the
//! two disagree are queued. When cells change, only the look-ahead values of
//! the cells whose edges changed are recomputed, and [`DStarLite::compute`]
//! propagates the difference as far as it matters for the current start. The
//! lengths are exactly those of planning from scratch (the property tests
//! compare every repair with an independent Dijkstra).
//!
//! Memory is flat `Vec`s by cell (`g`, `rhs`, the key each cell is queued
//! under) and a binary heap with lazy deletion: a heap entry counts only while
//! it matches its cell's queued key.
//!
//! Distances are kept in fixed point ([`Fixed`], 2^-32 of a cell), so that a
//! sum does not depend on the order of its terms. D* Lite decides when to stop
//! by comparing keys, and a cell on a shortest path ties with the start in the
//! first component: in floating point the tie comes out a few ulps either way
//! (1 + sqrt 2 added in another order), the queue orders the wrong cell first,
//! and the search stops too early. In integers ties are ties. The path's
//! length is then summed in `f64` along the path, as every planner reports it.
//!
//! ```
//! use tomstar::map::Map;
//! use tomstar::planner::dstar::DStarLite;
//! use tomstar::planner::grid::{Connectivity, Corners, Grid};
//!
//! let grid = Grid::new(&Map::new(5, 5), Connectivity::Four, Corners::NoCut);
//! let mut planner = DStarLite::new(grid, (2, 0), (2, 4))?;
//! planner.compute();
//! assert_eq!(planner.path().map(|(_, len)| len), Some(4.0));
//!
//! // A wall across the middle column with a gap at the top: the path repairs
//! // around it, and only the cells that matter are expanded again.
//! let wall: Vec<_> = (1..5).map(|r| ((r, 2), false)).collect();
//! planner.update_cells(&wall)?;
//! planner.compute();
//! assert_eq!(planner.path().map(|(_, len)| len), Some(8.0));
//!
//! // The robot moves one step along the path and plans from there.
//! let (path, _) = planner.path().unwrap();
//! planner.move_start(path[1])?;
//! planner.compute();
//! assert_eq!(planner.path().map(|(_, len)| len), Some(7.0));
//! # Ok::<(), tomstar::planner::dstar::DStarError>(())
//! ```

use super::grid::Grid;
use super::heuristic::Heuristic;
use crate::map::Pos;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use thiserror::Error;

/// Why D* Lite refused a cell.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DStarError {
    /// The cell is not on the grid.
    #[error("cell ({}, {}) is outside the {rows}x{cols} map", .pos.0, .pos.1)]
    Outside {
        /// The refused cell.
        pos: Pos,
        /// Rows of the grid.
        rows: usize,
        /// Columns of the grid.
        cols: usize,
    },
    /// The start or goal would be blocked.
    #[error("cell ({}, {}) is the {what}; it cannot be blocked", .pos.0, .pos.1)]
    Endpoint {
        /// The refused cell.
        pos: Pos,
        /// "start" or "goal".
        what: &'static str,
    },
    /// A cell cost below the least cost the heuristic was built for (it
    /// would no longer be a lower bound).
    #[error("cell ({}, {}) would cost {cost}, below the least cost {least} the search was built for", .pos.0, .pos.1)]
    Cost {
        /// The refused cell.
        pos: Pos,
        /// Its new cost.
        cost: f32,
        /// The least cost the search allows.
        least: f64,
    },
    /// The start or goal given is an obstacle.
    #[error("the {what} ({}, {}) is an obstacle", .pos.0, .pos.1)]
    Blocked {
        /// The refused cell.
        pos: Pos,
        /// "start" or "goal".
        what: &'static str,
    },
}

/// A distance in fixed point: 2^-32 of a cell on uniform ground (exact sums
/// for paths of up to 2^31 cells; the rounding of sqrt 2, < 2^-33 per step,
/// is far below the smallest difference of two path lengths on any map
/// tomstar accepts). With cell costs, the unit grows with the largest cost so
/// that no path's cost can overflow (see [`fixed_scale`]).
pub type Fixed = u64;

/// Fixed-point units per unit of cost for a grid of `cells` cells whose
/// costliest cell costs `most`: 2^32, or less (a power of two, below 1 for
/// costs past ~1e9), so that the costliest possible path (every cell,
/// diagonally, at the largest cost), with the heuristic and the moving
/// start's offset on top, stays below 2^62. A coarser unit can only confuse
/// paths whose costs differ by less than a unit per step, a relative 1e-12
/// of such costs; the reported length is summed in `f64` along the path.
pub fn fixed_scale(cells: usize, most: f64) -> f64 {
    let bound = 4.0 * (cells.max(1) as f64) * super::grid::SQRT2 * most.max(1.0);
    let shift = (2f64.powi(62) / bound).log2().floor().clamp(-1000.0, 32.0);
    2f64.powi(shift as i32)
}

/// "No path": larger than any distance.
const INF: Fixed = u64::MAX;

/// A step cost in fixed point, `scale` units per unit of cost (a float to
/// integer cast saturates, so a cost past the range is "no path", never a wrap).
#[inline(always)]
fn fixed(cost: f64, scale: f64) -> Fixed {
    (cost * scale).round() as Fixed
}

/// A queue key `[min(g, rhs) + h(start, s) + km, min(g, rhs)]`.
type Key = (Fixed, Fixed);

/// The queued key of a cell that is not in the queue.
const NOT_QUEUED: Key = (u64::MAX, u64::MAX);

/// One D* Lite search on its own copy of a grid, repaired in place as cells
/// change and as the start moves.
#[derive(Debug, Clone)]
pub struct DStarLite {
    grid: Grid,
    heuristic: Heuristic,
    /// The fixed-point costs of a straight and a diagonal step, for the
    /// heuristic (times the least cell cost on a map with costs).
    straight: Fixed,
    diagonal: Fixed,
    /// Fixed-point units per unit of cost ([`fixed_scale`]).
    scale: f64,
    /// The cost of each cell (`None`: every cell costs 1): a step costs its
    /// length times the mean of its two cells' costs, as in [`Grid::step_cost`].
    costs: Option<Vec<f32>>,
    /// The least cost a cell may have (the heuristic's factor).
    least: f64,
    start: usize,
    /// The start when `km` was last brought up to date.
    last: usize,
    goal: usize,
    /// The sum of the heuristic's distances the start has moved (keeps the
    /// queued keys lower bounds without re-keying the queue).
    km: Fixed,
    g: Vec<Fixed>,
    rhs: Vec<Fixed>,
    queued: Vec<Key>,
    heap: BinaryHeap<Reverse<(Key, u32)>>,
    /// Stamp per cell for collecting the cells of one edit batch without hashing.
    seen: Vec<u32>,
    stamp: u32,
    expanded: u64,
    total_expanded: u64,
}

impl DStarLite {
    /// A planner from `start` to `goal` on `grid` (its connectivity, corner
    /// rule and step costs). Nothing is searched until [`DStarLite::compute`].
    pub fn new(grid: Grid, start: Pos, goal: Pos) -> Result<DStarLite, DStarError> {
        // The heuristic's factor: the least cost of any cell, passable or not,
        // so that opening a cell never makes it inadmissible (costs are >= 1).
        let costs = grid.costs();
        let least = costs.map_or(1.0, |c| {
            c.iter().copied().fold(f32::INFINITY, f32::min).max(1.0) as f64
        });
        let most = costs.map_or(1.0, |c| c.iter().copied().fold(1.0f32, f32::max) as f64);
        DStarLite::with_bounds(grid, start, goal, least, most)
    }

    /// A planner whose cells may later cost anything in `least..=most`
    /// ([`DStarLite::update_costs`]): the heuristic is scaled by `least`
    /// (at least 1), the fixed-point unit chosen for `most`. Costs the grid
    /// has outside the range widen it.
    pub fn with_bounds(
        grid: Grid,
        start: Pos,
        goal: Pos,
        least: f64,
        most: f64,
    ) -> Result<DStarLite, DStarError> {
        let n = grid.rows() * grid.cols();
        let check = |pos: Pos, what| {
            if pos.0 >= grid.rows() || pos.1 >= grid.cols() {
                Err(DStarError::Outside {
                    pos,
                    rows: grid.rows(),
                    cols: grid.cols(),
                })
            } else if !grid.is_passable(pos) {
                Err(DStarError::Blocked { pos, what })
            } else {
                Ok(grid.index(pos))
            }
        };
        let (s, t) = (check(start, "start")?, check(goal, "goal")?);
        let costs = grid.costs().map(<[f32]>::to_vec);
        let (lo, hi) = costs.as_ref().map_or((1.0f32, 1.0f32), |c| {
            c.iter()
                .fold((f32::INFINITY, 1.0f32), |(a, b), &x| (a.min(x), b.max(x)))
        });
        let least = least.min(f64::from(lo)).max(1.0);
        let most = most.max(f64::from(hi)).max(1.0);
        let scale = fixed_scale(n, most);
        let mut planner = DStarLite {
            heuristic: grid.heuristic(),
            straight: fixed(least, scale),
            diagonal: fixed(super::grid::SQRT2 * least, scale),
            scale,
            costs,
            least,
            grid,
            start: s,
            last: s,
            goal: t,
            km: 0,
            g: vec![INF; n],
            rhs: vec![INF; n],
            queued: vec![NOT_QUEUED; n],
            heap: BinaryHeap::new(),
            seen: vec![0; n],
            stamp: 0,
            expanded: 0,
            total_expanded: 0,
        };
        planner.rhs[t] = 0;
        let key = planner.key(t);
        planner.push(t, key);
        Ok(planner)
    }

    /// The grid as the planner currently sees it.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The current start.
    pub fn start(&self) -> Pos {
        self.grid.pos(self.start)
    }

    /// The goal.
    pub fn goal(&self) -> Pos {
        self.grid.pos(self.goal)
    }

    /// Cells expanded by the last [`DStarLite::compute`].
    pub fn expanded(&self) -> u64 {
        self.expanded
    }

    /// Cells expanded by every [`DStarLite::compute`] so far.
    pub fn total_expanded(&self) -> u64 {
        self.total_expanded
    }

    /// Changes cells at once: `(cell, passable)`. Cells that already were so are
    /// ignored. The start and goal cannot be blocked; a refused batch changes
    /// nothing. Call [`DStarLite::compute`] afterwards to repair the path.
    pub fn update_cells(&mut self, cells: &[(Pos, bool)]) -> Result<(), DStarError> {
        let (rows, cols) = (self.grid.rows(), self.grid.cols());
        for &(pos, passable) in cells {
            if pos.0 >= rows || pos.1 >= cols {
                return Err(DStarError::Outside { pos, rows, cols });
            }
            if !passable {
                let i = self.grid.index(pos);
                if i == self.start || i == self.goal {
                    let what = if i == self.start { "start" } else { "goal" };
                    return Err(DStarError::Endpoint { pos, what });
                }
            }
        }
        self.sync_start();
        self.next_stamp();
        // Every edge whose cost or existence can change touches the changed
        // cell or, under the no-cut rule, is a diagonal between two of its
        // straight neighbours: all within its 3x3 block. Their look-ahead
        // values are recomputed once the whole batch is applied.
        let mut affected = Vec::new();
        for &(pos, passable) in cells {
            if self.grid.set_passable(pos, passable) {
                self.mark_block(pos, &mut affected);
            }
        }
        self.recompute(affected);
        Ok(())
    }

    /// Changes cells' costs at once: `(cell, cost)` (a robot's inflation
    /// around a new obstacle). A cost below the least the search was built
    /// for ([`DStarLite::with_bounds`]) is refused and the batch changes
    /// nothing; costs above the most it was built for are allowed (the
    /// fixed-point unit then bounds the costliest path less widely). Call
    /// [`DStarLite::compute`] afterwards.
    pub fn update_costs(&mut self, cells: &[(Pos, f32)]) -> Result<(), DStarError> {
        let (rows, cols) = (self.grid.rows(), self.grid.cols());
        for &(pos, cost) in cells {
            if pos.0 >= rows || pos.1 >= cols {
                return Err(DStarError::Outside { pos, rows, cols });
            }
            if cost.is_nan() || f64::from(cost) < self.least {
                let least = self.least;
                return Err(DStarError::Cost { pos, cost, least });
            }
        }
        self.sync_start();
        self.next_stamp();
        let n = rows * cols;
        let mut affected = Vec::new();
        for &(pos, cost) in cells {
            let i = self.grid.index(pos);
            let costs = self.costs.get_or_insert_with(|| vec![1.0; n]);
            if costs[i] == cost {
                continue;
            }
            costs[i] = cost;
            self.mark_block(pos, &mut affected);
        }
        self.recompute(affected);
        Ok(())
    }

    /// A new stamp for collecting one batch's cells.
    fn next_stamp(&mut self) {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.fill(0);
            self.stamp = 1;
        }
    }

    /// Collects the 3x3 block around `pos` (each cell once per batch).
    fn mark_block(&mut self, (r, c): Pos, affected: &mut Vec<usize>) {
        let (rows, cols) = (self.grid.rows(), self.grid.cols());
        for nr in r.saturating_sub(1)..=(r + 1).min(rows - 1) {
            for nc in c.saturating_sub(1)..=(c + 1).min(cols - 1) {
                let i = nr * cols + nc;
                if self.seen[i] != self.stamp {
                    self.seen[i] = self.stamp;
                    affected.push(i);
                }
            }
        }
    }

    /// Recomputes the look-ahead of the cells whose edges changed.
    fn recompute(&mut self, affected: Vec<usize>) {
        for i in affected {
            if i != self.goal {
                self.rhs[i] = self.lookahead(i);
            }
            self.update_vertex(i);
        }
    }

    /// Moves the start (the robot has driven there); the next
    /// [`DStarLite::compute`] plans from it, reusing the search.
    pub fn move_start(&mut self, pos: Pos) -> Result<(), DStarError> {
        let (rows, cols) = (self.grid.rows(), self.grid.cols());
        if pos.0 >= rows || pos.1 >= cols {
            return Err(DStarError::Outside { pos, rows, cols });
        }
        if !self.grid.is_passable(pos) {
            return Err(DStarError::Blocked { pos, what: "start" });
        }
        self.start = self.grid.index(pos);
        Ok(())
    }

    /// Brings the search up to date with the changes and the start (Compute
    /// Shortest Path); returns the cells it expanded.
    pub fn compute(&mut self) -> u64 {
        self.sync_start();
        let start = self.start;
        let mut expanded = 0;
        while let Some((k_old, u)) = self.top() {
            if k_old >= self.key(start) && self.rhs[start] <= self.g[start] {
                break;
            }
            let k_new = self.key(u);
            if k_old < k_new {
                self.push(u, k_new);
                continue;
            }
            expanded += 1;
            self.queued[u] = NOT_QUEUED;
            if self.g[u] > self.rhs[u] {
                // Overconsistent: the cell got closer; settle it and offer it
                // to its neighbours.
                let gu = self.rhs[u];
                self.g[u] = gu;
                let goal = self.goal;
                let mut around = [(0usize, 0 as Fixed); 8];
                let mut count = 0;
                self.grid
                    .moves()
                    .for_each(self.grid.passable(), u, |s, cost| {
                        around[count] = (s, fixed(self.step(u, s, cost), self.scale));
                        count += 1;
                    });
                for &(s, cost) in &around[..count] {
                    let via = cost.saturating_add(gu);
                    if s != goal && via < self.rhs[s] {
                        self.rhs[s] = via;
                        self.update_vertex(s);
                    }
                }
            } else {
                // Underconsistent: the cell got farther (or blocked); forget
                // its value, and recompute the neighbours that relied on it.
                let g_old = self.g[u];
                self.g[u] = INF;
                // Steps cost the same both ways, so `u`'s moves are its
                // neighbours' moves into `u`. A blocked `u` has none left: its
                // neighbours were recomputed when it was blocked.
                let mut around = [(0usize, 0 as Fixed); 8];
                let mut count = 0;
                if self.grid.passable()[u] {
                    self.grid
                        .moves()
                        .for_each(self.grid.passable(), u, |s, cost| {
                            around[count] = (s, fixed(self.step(u, s, cost), self.scale));
                            count += 1;
                        });
                }
                for &(s, cost) in &around[..count] {
                    if s != self.goal && self.rhs[s] == cost.saturating_add(g_old) {
                        self.rhs[s] = self.lookahead(s);
                    }
                    self.update_vertex(s);
                }
                if u != self.goal {
                    self.rhs[u] = self.lookahead(u);
                }
                self.update_vertex(u);
            }
        }
        self.expanded = expanded;
        self.total_expanded += expanded;
        self.compact();
        expanded
    }

    /// The shortest path from the current start to the goal (cells, start
    /// first) and its length, as of the last [`DStarLite::compute`]; `None` when
    /// the goal cannot be reached.
    pub fn path(&self) -> Option<(Vec<Pos>, f64)> {
        let mut cell = self.start;
        let mut path = vec![self.grid.pos(cell)];
        let mut length = 0.0;
        // A shortest path visits each cell at most once.
        for _ in 0..self.g.len() {
            if cell == self.goal {
                return Some((path, length));
            }
            let mut best: Option<(Fixed, usize, f64)> = None;
            self.grid
                .moves()
                .for_each(self.grid.passable(), cell, |s, cost| {
                    let cost = self.step(cell, s, cost);
                    let via = fixed(cost, self.scale).saturating_add(self.g[s]);
                    if via < INF && best.is_none_or(|(b, _, _)| via < b) {
                        best = Some((via, s, cost));
                    }
                });
            let (_, next, cost) = best?;
            length += cost;
            cell = next;
            path.push(self.grid.pos(cell));
        }
        None
    }

    /// The planner's current distance from a cell to the goal (`None` where
    /// it has none: unreached, blocked, or cut off).
    pub fn distance_to_goal(&self, pos: Pos) -> Option<f64> {
        let i = self.grid.index(pos);
        let g = *self.g.get(i)?;
        (g < INF && self.grid.is_passable(pos)).then(|| g as f64 / self.scale)
    }

    /// The octile (8-connected) or Manhattan distance, from the same fixed-point
    /// step costs as the search, so that it stays consistent in integers.
    fn h(&self, a: usize, b: usize) -> Fixed {
        let cols = self.grid.cols();
        let (dr, dc) = ((a / cols).abs_diff(b / cols), (a % cols).abs_diff(b % cols));
        let (lo, hi) = (dr.min(dc) as Fixed, dr.max(dc) as Fixed);
        match self.heuristic {
            Heuristic::Octile => self
                .straight
                .saturating_mul(hi - lo)
                .saturating_add(self.diagonal.saturating_mul(lo)),
            _ => self.straight.saturating_mul(lo + hi),
        }
    }

    fn key(&self, s: usize) -> Key {
        let m = self.g[s].min(self.rhs[s]);
        let k1 = m
            .saturating_add(self.h(self.start, s))
            .saturating_add(self.km);
        (k1, m)
    }

    /// Adds the distance the start has moved since the last change to `km`.
    fn sync_start(&mut self) {
        if self.start != self.last {
            self.km = self.km.saturating_add(self.h(self.last, self.start));
            self.last = self.start;
        }
    }

    /// The cost of a step of `length` between cells `a` and `b` (the same both ways).
    #[inline(always)]
    fn step(&self, a: usize, b: usize, length: f64) -> f64 {
        match &self.costs {
            None => length,
            Some(c) => length * (0.5 * f64::from(c[a]) + 0.5 * f64::from(c[b])),
        }
    }

    /// `min over neighbours s' of cost(s, s') + g(s')` (infinite for a blocked cell).
    fn lookahead(&self, s: usize) -> Fixed {
        if !self.grid.passable()[s] {
            return INF;
        }
        let mut best = INF;
        self.grid
            .moves()
            .for_each(self.grid.passable(), s, |n, cost| {
                best = best.min(fixed(self.step(s, n, cost), self.scale).saturating_add(self.g[n]));
            });
        best
    }

    fn update_vertex(&mut self, u: usize) {
        if self.g[u] != self.rhs[u] {
            let key = self.key(u);
            if self.queued[u] != key {
                self.push(u, key);
            }
        } else {
            self.queued[u] = NOT_QUEUED;
        }
    }

    fn push(&mut self, u: usize, key: Key) {
        self.queued[u] = key;
        self.heap.push(Reverse((key, u as u32)));
    }

    /// The smallest live queue entry (stale ones are dropped on the way).
    fn top(&mut self) -> Option<(Key, usize)> {
        while let Some(&Reverse((key, u))) = self.heap.peek() {
            let u = u as usize;
            if self.queued[u] == key {
                return Some((key, u));
            }
            self.heap.pop();
        }
        None
    }

    /// Drops stale entries when they outnumber the cells (long editing
    /// sessions would otherwise grow the heap without bound).
    fn compact(&mut self) {
        if self.heap.len() > 2 * self.g.len() + 1024 {
            let queued = &self.queued;
            self.heap
                .retain(|&Reverse((key, u))| queued[u as usize] == key);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::grid::{Connectivity, Corners};

    #[test]
    fn huge_costs_neither_overflow_nor_lose_the_path() {
        // A 1x3 corridor whose middle cell costs 1e10 (any finite cost >= 1 is
        // accepted): the only path costs 1e10 and must be found, as A* does.
        for most in [1e10f32, 1e30, f32::MAX] {
            let grid = Grid::from_mask_costs(
                1,
                3,
                vec![true; 3],
                Some(vec![1.0, most, 1.0]),
                Connectivity::Eight,
                Corners::Cut,
            );
            let scratch = grid.shortest((0, 0), (0, 2)).map(|p| p.1);
            let mut planner =
                DStarLite::new(grid, (0, 0), (0, 2)).unwrap_or_else(|e| panic!("{e}"));
            planner.compute();
            let repaired = planner.path().map(|p| p.1);
            assert!(repaired.is_some(), "cost {most}: no path");
            let (a, b) = (repaired.unwrap_or(0.0), scratch.unwrap_or(0.0));
            assert!((a - b).abs() <= 1e-9 * b, "cost {most}: {a} vs {b}");
        }
        // On uniform ground the unit is 2^-32 of a cell, as before.
        assert_eq!(fixed_scale(1 << 20, 1.0), 4_294_967_296.0);
    }
}
