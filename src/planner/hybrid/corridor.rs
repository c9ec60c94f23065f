//! The corridor A* searches: TOM's dense blocks and the chains over the
//! map's pieces ([`PieceGraph`]: connected free cells inside TOM's blocks)
//! that join the leg's ends, dilated; and what a search inside it proves
//! about the whole map.

use super::Leg;
use crate::planner::astar::{CLOSED, SearchState};
use crate::planner::grid::{Connectivity, Corners, Grid};
use crate::planner::runs::Pieces;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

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

/// TOM's density field over its own blocks of `k x k` fine cells, read at
/// any fine position: the corridor's blocks and the piece graph's may be
/// finer than TOM's.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// Per TOM cell, row-major.
    pub density: &'a [f64],
    /// TOM's coarsening factor.
    pub k: usize,
    /// TOM's map's columns.
    pub cols: usize,
}

impl Field<'_> {
    /// The density of the TOM cell holding the fine position `(row, col)`
    /// (not a number outside TOM's map).
    pub fn at(&self, row: f64, col: f64) -> f64 {
        let k = self.k.max(1) as f64;
        let (r, c) = ((row / k) as usize, (col / k) as usize);
        if c >= self.cols {
            return f64::NAN;
        }
        self.density
            .get(r * self.cols + c)
            .copied()
            .unwrap_or(f64::NAN)
    }
}

/// A leg's corridor: a set of blocks (`k x k` fine cells each: TOM's cells,
/// or on big maps smaller ones, [`super::graph_blocks`]), and the map's
/// passable cells inside them.
///
/// Kept by block so that building and widening it cost passes over a few
/// thousand blocks, not over the map's millions of cells: only [`Corridor::mask`] is
/// per fine cell, and the way out of it ([`Corridor::rim`]) lies along the
/// edges of the blocks that border the outside.
pub struct Corridor {
    /// TOM's coarsening factor.
    k: usize,
    /// Blocks down and across.
    brows: usize,
    bcols: usize,
    /// The map's rows and columns.
    rows: usize,
    cols: usize,
    /// Per block: in the corridor.
    blocks: Vec<bool>,
    /// Per fine cell, row-major: passable and in a corridor block.
    pub mask: Vec<bool>,
    /// How many fine cells `mask` holds.
    pub cells: usize,
}

impl Corridor {
    /// The corridor of a leg on `grid`, in blocks of `k x k` cells: the
    /// blocks whose TOM density (at their centre) exceeds `threshold` (none
    /// without a field), the blocks of `chain` and of the
    /// leg's two ends, dilated by `margin` blocks (a Chebyshev radius).
    pub fn new(
        grid: &Grid,
        field: Option<Field>,
        chain: &[usize],
        k: usize,
        threshold: f64,
        margin: usize,
        leg: Leg,
    ) -> Corridor {
        let k = k.max(1);
        let (rows, cols) = (grid.rows(), grid.cols());
        let (brows, bcols) = (rows.div_ceil(k), cols.div_ceil(k));
        // A block is dense when TOM's cell at its centre is.
        let mut seed: Vec<bool> = match field {
            Some(f) => (0..brows * bcols)
                .map(|b| {
                    let centre =
                        |i: usize, len: usize| (i * k + ((i + 1) * k).min(len)) as f64 / 2.0;
                    f.at(centre(b / bcols, rows), centre(b % bcols, cols)) > threshold
                })
                .collect(),
            None => vec![false; brows * bcols],
        };
        for end in [leg.from, leg.to] {
            seed[(end.0 / k) * bcols + end.1 / k] = true;
        }
        for &b in chain {
            if let Some(s) = seed.get_mut(b) {
                *s = true;
            }
        }
        let blocks = dilate(&seed, brows, bcols, margin);
        let passable = grid.passable();
        let mut mask = vec![false; rows * cols];
        let mut cells = 0;
        for r in 0..rows {
            let row = &blocks[(r / k) * bcols..(r / k + 1) * bcols];
            for (bx, _) in row.iter().enumerate().filter(|(_, b)| **b) {
                let (a, b) = (r * cols + bx * k, r * cols + ((bx + 1) * k).min(cols));
                mask[a..b].copy_from_slice(&passable[a..b]);
                cells += passable[a..b].iter().filter(|&&p| p).count();
            }
        }
        Corridor {
            k,
            brows,
            bcols,
            rows,
            cols,
            blocks,
            mask,
            cells,
        }
    }

    /// Sets in `all` (row-major, the map's size) the cells of `passable`
    /// (the corridor's grid) inside the corridor's blocks: a pass over
    /// those blocks only, not the whole map (20 ms at 4080x4080).
    pub fn mark(&self, all: &mut [bool], passable: &[bool]) {
        let (k, bc, cols) = (self.k, self.bcols, self.cols);
        for (b, _) in self.blocks.iter().enumerate().filter(|(_, b)| **b) {
            let (by, bx) = (b / bc, b % bc);
            let (c0, c1) = (bx * k, ((bx + 1) * k).min(cols));
            for r in by * k..((by + 1) * k).min(self.rows) {
                let span = r * cols + c0..r * cols + c1;
                for (a, &m) in all[span.clone()].iter_mut().zip(&passable[span]) {
                    *a |= m;
                }
            }
        }
    }

    /// The fine cells a move out of the corridor can start from: the edge
    /// cells of corridor blocks facing a block outside it (any cell farther
    /// in has every neighbour in a corridor block, where the corridor holds
    /// every passable cell). In no particular order, corners possibly twice.
    pub fn rim(&self) -> Vec<usize> {
        let (k, br, bc, rows, cols) = (self.k, self.brows, self.bcols, self.rows, self.cols);
        let outside = |y: isize, x: isize| {
            y >= 0
                && x >= 0
                && (y as usize) < br
                && (x as usize) < bc
                && !self.blocks[y as usize * bc + x as usize]
        };
        let mut rim = Vec::new();
        for by in 0..br {
            for bx in 0..bc {
                if !self.blocks[by * bc + bx] {
                    continue;
                }
                let (y, x) = (by as isize, bx as isize);
                let (r0, r1) = (by * k, ((by + 1) * k).min(rows));
                let (c0, c1) = (bx * k, ((bx + 1) * k).min(cols));
                let any = |cells: [(isize, isize); 3]| cells.iter().any(|&(y, x)| outside(y, x));
                if any([(y - 1, x - 1), (y - 1, x), (y - 1, x + 1)]) {
                    rim.extend((c0..c1).map(|c| r0 * cols + c));
                }
                if any([(y + 1, x - 1), (y + 1, x), (y + 1, x + 1)]) {
                    rim.extend((c0..c1).map(|c| (r1 - 1) * cols + c));
                }
                if any([(y - 1, x - 1), (y, x - 1), (y + 1, x - 1)]) {
                    rim.extend((r0..r1).map(|r| r * cols + c0));
                }
                if any([(y - 1, x + 1), (y, x + 1), (y + 1, x + 1)]) {
                    rim.extend((r0..r1).map(|r| r * cols + c1 - 1));
                }
            }
        }
        rim
    }
}

/// The pieces of a map under the corridor's blocks, as a graph: a piece is a
/// connected set of `grid`'s passable cells inside one block (`k x k`
/// cells: [`super::graph_blocks`]), and
/// two pieces are linked when one fine step joins them. Built once a leg,
/// searched once per chain ([`PieceGraph::chain`]).
pub struct PieceGraph {
    /// Per piece: its block (a row-major index of the graph's blocks).
    block: Vec<usize>,
    /// Per piece: the mean row and column of its cells.
    centre: Vec<(f64, f64)>,
    /// The links as adjacency lists, both ways (compressed rows): piece
    /// `i`'s neighbours are `to[first[i]..first[i + 1]]`, at the distances
    /// in `length` between the pieces' centres (so that a strip along a
    /// block's edge and the room beside it are not one point), made once for
    /// every chain.
    first: Vec<u32>,
    to: Vec<u32>,
    length: Vec<f64>,
    /// The pieces of the leg's start and goal (`None` on a blocked end).
    ends: Option<(usize, usize)>,
    /// The map's free cells, counted here on the other core (a pass over
    /// every cell of a 3000x3000 map costs this thread 1.5 ms).
    pub free: usize,
    /// The shortest chain ([`PieceGraph::chain`] without a field), made
    /// with the graph on the other core, while TOM runs on this one.
    pub shortest: Option<Vec<usize>>,
}

/// The straight-line distance between two pieces' centres: a link's length,
/// and A*'s estimate to the goal's centre ([`PieceGraph::chain`]), one
/// formula so that the estimate stays consistent with the lengths.
fn distance(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

impl PieceGraph {
    /// The piece graph of `grid` under blocks of `k x k` cells, with the
    /// pieces of `leg`'s two ends.
    pub fn new(grid: &Grid, k: usize, leg: Leg) -> PieceGraph {
        let k = k.max(1);
        let (rows, cols) = (grid.rows(), grid.cols());
        let bcols = cols.div_ceil(k);
        let diagonals =
            grid.connectivity() == Connectivity::Eight && grid.corners() == Corners::Cut;
        let mut pieces = Pieces::new(grid.passable(), true, rows, cols, k, diagonals);
        // A node per piece, at its root run.
        let n_runs = pieces.runs.len();
        let mut node = vec![u32::MAX; n_runs];
        let mut block = Vec::new();
        let mut mass: Vec<(f64, f64, f64)> = Vec::new();
        let mut free = 0;
        for i in 0..n_runs {
            let r = pieces.root(i);
            if node[r] == u32::MAX {
                node[r] = block.len() as u32;
                let run = pieces.runs[r];
                block.push((run.row / k) * bcols + run.start / k);
                mass.push((0.0, 0.0, 0.0));
            }
            node[i] = node[r];
            let run = pieces.runs[i];
            let m = &mut mass[node[i] as usize];
            free += run.len();
            let len = run.len() as f64;
            m.0 += len;
            m.1 += len * run.row as f64;
            m.2 += len * (run.start + run.end - 1) as f64 / 2.0;
        }
        let centre: Vec<(f64, f64)> = mass.iter().map(|&(n, r, c)| (r / n, c / n)).collect();
        let links = pieces.links(&node, diagonals);
        let n = block.len();
        // The links as adjacency lists, both ways; a pair of pieces meets
        // once a row or column of their shared side, so each list is made
        // unique (a stamp per piece) before the lengths are taken.
        let mut first = vec![0u32; n + 1];
        for &(a, b) in &links {
            first[node[a] as usize + 1] += 1;
            first[node[b] as usize + 1] += 1;
        }
        for i in 0..n {
            first[i + 1] += first[i];
        }
        let mut next = first.clone();
        let mut to = vec![0u32; first[n] as usize];
        for &(a, b) in &links {
            let (a, b) = (node[a], node[b]);
            to[next[a as usize] as usize] = b;
            next[a as usize] += 1;
            to[next[b as usize] as usize] = a;
            next[b as usize] += 1;
        }
        drop(links);
        let mut stamp = vec![u32::MAX; n];
        let mut kept = 0;
        let mut length = Vec::new();
        for i in 0..n {
            let (lo, hi) = (first[i] as usize, first[i + 1] as usize);
            first[i] = kept as u32;
            for e in lo..hi {
                let j = to[e] as usize;
                if stamp[j] != i as u32 {
                    stamp[j] = i as u32;
                    to[kept] = j as u32;
                    kept += 1;
                    length.push(distance(centre[i], centre[j]));
                }
            }
        }
        first[n] = kept as u32;
        to.truncate(kept);
        let end = |(r, c): (usize, usize)| pieces.run_at(r, c).map(|i| node[i] as usize);
        let ends = end(leg.from).zip(end(leg.to));
        let mut graph = PieceGraph {
            block,
            centre,
            first,
            to,
            length,
            ends,
            free,
            shortest: None,
        };
        graph.shortest = graph.chain(None, 0.0);
        graph
    }

    /// The cheapest chain of pieces from the leg's start to its goal, where
    /// a link costs the distance between the pieces' centres times
    /// `1 + bias * (1 - density)`, the density TOM's field has at the centre
    /// of the piece it enters (no field, or a bias of 0: the shortest chain;
    /// a density that is not a number, or outside the field, counts as
    /// empty). With TOM's field it keeps to TOM's dense blocks and crosses
    /// the grey ones where the field, a few iterations in, has not joined up
    /// yet. Each piece is connected and each link is a step, so a corridor
    /// holding the chain's blocks joins the leg's ends by construction. The
    /// chain's blocks (row-major indices of this graph's blocks), or `None`
    /// when the ends do not join.
    pub fn chain(&self, field: Option<Field>, bias: f64) -> Option<Vec<usize>> {
        let (pieces, _) = self.cheapest(field, bias)?;
        Some(pieces.into_iter().map(|i| self.block[i]).collect())
    }

    /// [`PieceGraph::chain`]'s pieces, goal first, and its cost.
    fn cheapest(&self, field: Option<Field>, bias: f64) -> Option<(Vec<usize>, f64)> {
        let (from, goal) = self.ends?;
        // Every link then costs at least its length (a bias of infinity
        // would make an empty block's link cost infinite times 0 = NaN).
        let bias = if bias.is_finite() { bias.max(0.0) } else { 0.0 };
        let block = &self.block;
        let n = block.len();
        // A* over the pieces: a link costs at least the distance between
        // the centres, so the straight line to the goal's centre is a
        // consistent estimate (the triangle inequality), and the chain is
        // the cheapest, found after a fraction of the pieces.
        let target = self.centre[goal];
        let h = |i: usize| distance(self.centre[i], target);
        let mut cost = vec![f64::INFINITY; n];
        let mut parent = vec![u32::MAX; n];
        let mut closed = vec![false; n];
        // Estimates are non-negative, so their bits order like them.
        let mut open = BinaryHeap::from([Reverse((h(from).to_bits(), from))]);
        cost[from] = 0.0;
        while let Some(Reverse((_, i))) = open.pop() {
            if std::mem::replace(&mut closed[i], true) {
                continue;
            }
            if i == goal {
                let mut chain = vec![goal];
                let mut at = goal;
                while parent[at] != u32::MAX {
                    at = parent[at] as usize;
                    chain.push(at);
                }
                return Some((chain, cost[goal]));
            }
            let links = self.first[i] as usize..self.first[i + 1] as usize;
            for (&j, &length) in self.to[links.clone()].iter().zip(&self.length[links]) {
                let j = j as usize;
                let grey = field.map_or(0.0, |f| {
                    let x = f.at(self.centre[j].0, self.centre[j].1);
                    if x.is_nan() {
                        1.0
                    } else {
                        1.0 - x.clamp(0.0, 1.0)
                    }
                });
                let g = cost[i] + length * (1.0 + bias * grey);
                if g < cost[j] {
                    cost[j] = g;
                    parent[j] = i as u32;
                    open.push(Reverse(((g + h(j)).to_bits(), j)));
                }
            }
        }
        None
    }
}

/// A lower bound on the cost of any path from `leg.from` to `leg.to` on the
/// whole map `full` that leaves the corridor, after A* in the `corridor`
/// (a grid of some of `full`'s cells, with their costs) found a path of cost `found` and left its
/// memory in `state`. `rim` holds every corridor cell with a move out of
/// the corridor ([`Corridor::rim`]; more cells only cost time).
///
/// Such a path leaves the corridor first by a move from a corridor cell `u`
/// to a cell `x` outside it (or, without corner cutting, by a diagonal step
/// past an outside cell, which the corridor does not allow), and up to `u`
/// it runs inside the corridor. When
/// A* closed `u`, its g is exact there, so the path costs at least
/// `g(u) + c(u, x) + h(x)`. When A* did not close `u`, its f was at least
/// `found`, and by the heuristic's consistency so is the bound through `x`.
/// The minimum over the closed cells' exits (infinite when none leads out)
/// bounds every path through the outside: at or above `found`, the path found
/// is optimal on the whole map. Every path also costs at least the
/// heuristic from the start, which the exits' minimum can fall below (a way
/// out near the start): the bound is never lower than that.
pub fn exit_bound(
    full: &Grid,
    corridor: &Grid,
    state: &SearchState,
    leg: Leg,
    rim: &[usize],
) -> f64 {
    let heuristic = full.heuristic();
    let least = full.least_cost();
    let cols = full.cols();
    let goal = leg.to;
    let inside = corridor.passable();
    let from = leg.from;
    let from_start = heuristic.estimate(from.0.abs_diff(goal.0), from.1.abs_diff(goal.1)) * least;
    if corridor.least_cost() > least {
        // A* in the corridor scaled its heuristic by the corridor's least
        // cost, which the cheaper cells outside undercut: the argument for
        // the cells it did not close fails. The heuristic from the start on
        // the whole map is still a bound.
        return from_start;
    }
    let mut bound = f64::INFINITY;
    // Without corner cutting a diagonal step between two corridor cells is
    // illegal in the corridor when a cell beside it lies outside, though the
    // map allows it: such a step leaves the corridor's graph as surely as a
    // step onto an outside cell, so it counts as a way out.
    let no_cut = full.corners() == Corners::NoCut;
    for &u in rim {
        if state.mark(u) != CLOSED {
            continue;
        }
        let g = state.g(u);
        let (ur, uc) = (u / cols, u % cols);
        full.moves()
            .for_each_rc(full.passable(), u, |x, xr, xc, length| {
                if inside[x]
                    && !(no_cut
                        && xr != ur
                        && xc != uc
                        && !(inside[ur * cols + xc] && inside[xr * cols + uc]))
                {
                    return;
                }
                let step = match full.costs() {
                    None => length,
                    Some(c) => length * 0.5 * (f64::from(c[u]) + f64::from(c[x])),
                };
                let h = heuristic.estimate(xr.abs_diff(goal.0), xc.abs_diff(goal.1)) * least;
                bound = bound.min(g + step + h);
            });
    }
    bound.max(from_start)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Cell, Map};

    /// The piece graph of a scattered map: unique, symmetric adjacency
    /// lists with a length per entry, and chains whose cost is a plain
    /// Dijkstra's over the same links, with and without a field.
    #[test]
    fn the_piece_graph_is_unique_and_its_chains_are_the_cheapest() {
        let (rows, cols, k) = (37, 45, 4);
        let mut m = Map::new(rows, cols);
        for i in 0..rows * cols {
            if (i as u64).wrapping_mul(2_654_435_761) % 97 < 20 {
                m.set((i / cols, i % cols), Cell::Obstacle);
            }
        }
        let leg = Leg {
            index: 0,
            from: (0, 0),
            to: (rows - 1, cols - 1),
        };
        m.set(leg.from, Cell::Free);
        m.set(leg.to, Cell::Free);
        let grid = Grid::new(&m, Connectivity::Eight, Corners::Cut);
        let g = PieceGraph::new(&grid, k, leg);
        let n = g.block.len();
        assert_eq!(g.length.len(), g.to.len());
        let list = |i: usize| &g.to[g.first[i] as usize..g.first[i + 1] as usize];
        for i in 0..n {
            let mut seen = list(i).to_vec();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), list(i).len(), "piece {i} lists a link twice");
            for &j in list(i) {
                assert!(list(j as usize).contains(&(i as u32)), "{i} -> {j} one way");
            }
        }
        // TOM's field on blocks twice the graph's.
        let tom_cols = cols.div_ceil(2 * k);
        let density: Vec<f64> = (0..rows.div_ceil(2 * k) * tom_cols)
            .map(|b| ((b * 37) % 11) as f64 / 10.0)
            .collect();
        let tom = Field {
            density: &density,
            k: 2 * k,
            cols: tom_cols,
        };
        for (field, bias) in [(None, 0.0), (Some(tom), 1.0)] {
            let (chain, cost) = g.cheapest(field, bias).unwrap();
            // Dijkstra over the same links and costs.
            let (from, goal) = g.ends.unwrap();
            let mut best = vec![f64::INFINITY; n];
            let mut done = vec![false; n];
            best[from] = 0.0;
            while let Some(i) = (0..n)
                .filter(|&i| !done[i] && best[i].is_finite())
                .min_by(|&a, &b| best[a].total_cmp(&best[b]))
            {
                done[i] = true;
                let links = g.first[i] as usize..g.first[i + 1] as usize;
                for (&j, &l) in g.to[links.clone()].iter().zip(&g.length[links]) {
                    let j = j as usize;
                    let grey = field.map_or(0.0, |f| 1.0 - f.at(g.centre[j].0, g.centre[j].1));
                    best[j] = best[j].min(best[i] + l * (1.0 + bias * grey));
                }
            }
            assert!(
                (cost - best[goal]).abs() < 1e-9,
                "{cost} against {}",
                best[goal]
            );
            assert_eq!((chain[0], *chain.last().unwrap()), (goal, from));
            assert!(chain.len() > 10, "{} pieces", chain.len());
            for w in chain.windows(2) {
                assert!(list(w[1]).contains(&(w[0] as u32)), "not a link: {w:?}");
            }
        }
    }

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
}
