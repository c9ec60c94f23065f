//! A coarse copy of a large map for TOM, built so that doors survive and
//! walls hold: the hybrid's corridor map, and TOM's own pre-solve where a
//! block copy would leak through a wall.
//!
//! Coarsening by "a block is an obstacle if any of its cells is" closes every
//! door narrower than a block, so on walled maps TOM saw no way through and
//! the hybrid fell back to A* on the whole map. Here a block stands for the
//! largest connected piece of its free cells (its *main* piece, connected
//! inside the block under the fine grid's moves): a block whose main piece
//! spans a door conducts. Two blocks next to each other then conduct into
//! each other in TOM's mesh, so each such pair must also be joined on the fine
//! grid, by a move between their main pieces across the shared side (or
//! corner). Where a pair is not (a wall along the block boundary), the block
//! with the smaller main piece is closed: the coarse map may lose a passage
//! (the hybrid then retries finer), but it never invents one through a wall.
//!
//! TOM's pre-solve builds the copy along the leg's shortest path
//! ([`Coarse::along`]): a block the path runs through stands for the piece
//! the path takes, largest or not, and of two leaking blocks the one off
//! the path closes. Two blocks the path itself goes between within a
//! block's width and a step (round a wall's corner, through a diagonal gap)
//! both stay open: that copy lets them conduct into each other across their
//! shared side although no fine move crosses it there, a leak of a few
//! cells that the path makes anyway. The fine grid's read-off still goes
//! only through free cells, so no path through a wall is ever reported.

use crate::map::{Cell, Map, Pos};
use crate::planner::grid::{Connectivity, Corners, Grid};
use crate::planner::runs::{Pieces, Run};
use std::cmp::Ordering;

/// The sides of a block, as [`Coarse`] keeps its main cells along them:
/// the first and last of its rows (in `across`), the first and last of its
/// columns (in `down`).
const TOP: usize = 0;
const BOTTOM: usize = 1;
const LEFT: usize = 0;
const RIGHT: usize = 1;

/// The words of line `n`'s `side` in `across` or `down` (see [`Coarse`]),
/// lines of `words` words each: two lines, a side each, per row or column
/// of blocks.
fn bit_line(n: usize, side: usize, words: usize) -> std::ops::Range<usize> {
    (n * 2 + side) * words..(n * 2 + side + 1) * words
}

/// A piece (or block) the path of [`Coarse::along`] does not take.
const NOT_TAKEN: u32 = u32::MAX;

/// TOM's coarse map of a fine grid, and which fine cells each block stands for.
pub struct Coarse {
    /// The coarsening factor: a block is `k x k` fine cells (the last row
    /// and column of blocks may be partial).
    pub k: usize,
    /// The coarse map: a free cell per conducting block, no start or goal.
    pub map: Map,
    /// The fine grid's pieces (of the map with its clutter opened), and per
    /// run whether it belongs to its block's main piece (whether or not the
    /// block conducts: see `map`).
    pieces: Pieces,
    main_run: Vec<bool>,
    /// Which cells of the blocks' sides are their main pieces', a bit per
    /// cell: per row of blocks its first and last row ([`TOP`], [`BOTTOM`]),
    /// a bit per column; per column of blocks its first and last column
    /// ([`LEFT`], [`RIGHT`]), a bit per row. Whether two blocks' main pieces
    /// are joined is read from these alone, so the main pieces are never
    /// written cell by cell (a 3000x3000 map's mask cost 7 ms), and they
    /// take 4 bits per block side's cell: a quarter of a byte per cell on
    /// TOM's pre-solve copy by 2.
    across: Vec<u64>,
    down: Vec<u64>,
    /// Per block: whether it has a main piece at all (some free cell).
    piece: Vec<bool>,
    /// The fine grid's rows and columns.
    rows: usize,
    cols: usize,
    /// Per fine cell: free, or part of clutter (see [`walls_kept`]); kept
    /// only where a diagonal step needs its side cells free (no corner
    /// cutting): elsewhere a step joins two main pieces' cells whatever lies
    /// beside it.
    open: Option<Vec<bool>>,
}

/// The fine grid's obstacle runs (row-major, each a whole run of its row)
/// that stay once clutter is opened: clutter is obstacles whose 8-connected
/// piece has fewer than `limit` cells (desks, furniture, the specks of a
/// laser scan). Walls are long; a desk in a block does not stop TOM's flow,
/// it only splits the block's free cells, which would close blocks that
/// conduct well. A* still searches the fine grid as it is. The opened map
/// is told by these runs, not written cell by cell (a 3000x3000 map's copy
/// and fill cost 4-6 ms).
fn walls_kept(fine: &Grid, limit: usize) -> Vec<Run> {
    let (rows, cols) = (fine.rows(), fine.cols());
    let mut walls = Pieces::new(fine.passable(), false, rows, cols, rows.max(cols), true);
    let sizes = walls.sizes();
    let kept: Vec<bool> = (0..walls.runs.len())
        .map(|i| sizes[walls.root(i)] >= limit)
        .collect();
    walls
        .runs
        .iter()
        .zip(kept)
        .filter_map(|(run, kept)| kept.then_some(*run))
        .collect()
}

impl Coarse {
    /// The coarse copy of `fine` by `k` (see the module). Costs: a block costs
    /// the mean of its main piece's cell costs.
    pub fn new(fine: &Grid, k: usize) -> Coarse {
        Coarse::along(fine, k, &[])
    }

    /// [`Coarse::new`], where a block that `path` (fine cell indices, a
    /// path on `fine`) runs through stands for the piece the path takes,
    /// largest or not, and is kept open before a neighbour off the path
    /// when the two leak into each other: a strip the path follows outside
    /// a wall survives, though the room behind the wall holds more of the
    /// block's cells (TOM's pre-solve on a walled map).
    pub fn along(fine: &Grid, k: usize, path: &[usize]) -> Coarse {
        let k = k.max(1);
        let (rows, cols) = (fine.rows(), fine.cols());
        let (br, bc) = (rows.div_ceil(k), cols.div_ceil(k));
        // The fine moves' pieces: with corner cutting a diagonal step joins
        // any two free cells; without it (or 4-connected) only a step through
        // a free side cell does, which joins them 4-connected anyway.
        let diagonals =
            fine.connectivity() == Connectivity::Eight && fine.corners() == Corners::Cut;
        let no_cut = fine.connectivity() == Connectivity::Eight && !diagonals;
        let (mut pieces, open) = if k > 1 {
            // Clutter smaller than half a block, and never smaller than a
            // cell's own block on the finest copy.
            let walls = walls_kept(fine, (k * k / 2).max(2));
            // Each row's cells between its walls.
            let mut w = 0;
            let pieces = Pieces::from_rows(rows, cols, k, diagonals, |r, free| {
                let mut at = 0;
                while let Some(run) = walls.get(w).filter(|run| run.row == r) {
                    if run.start > at {
                        free.push((at, run.start));
                    }
                    at = run.end;
                    w += 1;
                }
                if at < cols {
                    free.push((at, cols));
                }
            });
            let open = no_cut.then(|| {
                let mut open = vec![true; rows * cols];
                for run in &walls {
                    open[run.row * cols + run.start..run.row * cols + run.end].fill(false);
                }
                open
            });
            (pieces, open)
        } else {
            let pieces = Pieces::new(fine.passable(), true, rows, cols, k, diagonals);
            (pieces, no_cut.then(|| fine.passable().to_vec()))
        };
        let sizes = pieces.sizes();
        let block = |run: &Run| (run.row / k) * bc + run.start / k;
        // The pieces the path takes, each with the first step of the path
        // in it (`NOT_TAKEN` for the others).
        let mut taken = vec![NOT_TAKEN; pieces.runs.len()];
        for (n, &i) in path.iter().enumerate() {
            if let Some(run) = pieces.run_at(i / cols, i % cols) {
                let root = pieces.root(run);
                taken[root] = taken[root].min(n as u32);
            }
        }
        let is_taken = |i: usize| taken[i] != NOT_TAKEN;
        // Per block, the piece the path takes, else its largest piece (the
        // first in row order of equal ones: roots are first runs, met in
        // order).
        let mut best = vec![usize::MAX; br * bc];
        for (i, run) in pieces.runs.iter().enumerate() {
            let b = block(run);
            if sizes[i] > 0
                && (best[b] == usize::MAX
                    || (is_taken(i), sizes[i]) > (is_taken(best[b]), sizes[best[b]]))
            {
                best[b] = i;
            }
        }
        let on_path: Vec<u32> = best
            .iter()
            .map(|&r| if r == usize::MAX { NOT_TAKEN } else { taken[r] })
            .collect();
        let mut size: Vec<usize> = best
            .iter()
            .map(|&r| if r == usize::MAX { 0 } else { sizes[r] })
            .collect();
        let main_run: Vec<bool> = (0..pieces.runs.len())
            .map(|i| pieces.root(i) == best[block(&pieces.runs[i])])
            .collect();
        // The main pieces' cells along each block's sides.
        let (wc, wr) = (cols.div_ceil(64), rows.div_ceil(64));
        let mut across = vec![0u64; br * 2 * wc];
        let mut down = vec![0u64; bc * 2 * wr];
        let set = |line: &mut [u64], from: usize, to: usize| {
            for bit in from..to {
                line[bit / 64] |= 1 << (bit % 64);
            }
        };
        for (run, _) in pieces.runs.iter().zip(&main_run).filter(|(_, m)| **m) {
            let (by, bx) = (run.row / k, run.start / k);
            let (r0, c0) = (by * k, bx * k);
            let (r1, c1) = ((r0 + k).min(rows), (c0 + k).min(cols));
            if run.start == c0 {
                set(&mut down[bit_line(bx, LEFT, wr)], run.row, run.row + 1);
            }
            if run.end == c1 {
                set(&mut down[bit_line(bx, RIGHT, wr)], run.row, run.row + 1);
            }
            if run.row == r0 {
                set(&mut across[bit_line(by, TOP, wc)], run.start, run.end);
            }
            if run.row + 1 == r1 {
                set(&mut across[bit_line(by, BOTTOM, wc)], run.start, run.end);
            }
        }
        let mut cost = vec![1.0f32; br * bc];
        if let Some(costs) = fine.costs() {
            let mut sum = vec![0.0f64; br * bc];
            for (run, _) in pieces.runs.iter().zip(&main_run).filter(|(_, m)| **m) {
                let at = run.row * cols;
                sum[block(run)] += costs[at + run.start..at + run.end]
                    .iter()
                    .map(|&c| f64::from(c))
                    .sum::<f64>();
            }
            for ((c, &s), &n) in cost.iter_mut().zip(&sum).zip(&size) {
                *c = ((s / n.max(1) as f64) as f32).max(1.0);
            }
        }
        let mut coarse = Coarse {
            k,
            map: Map::new(br, bc),
            pieces,
            main_run,
            across,
            down,
            piece: size.iter().map(|&s| s > 0).collect(),
            rows,
            cols,
            open,
        };
        coarse.close_leaks(fine, &mut size, &on_path);
        for (b, &s) in size.iter().enumerate() {
            if s == 0 {
                coarse.map.set((b / bc, b % bc), Cell::Obstacle);
            }
        }
        if fine.costs().is_some() {
            // Costs only where a block conducts; the map accepts them as a
            // whole layer (every value >= 1).
            let mut terrain = coarse.map.terrain().clone();
            terrain.costs = Some(cost);
            let _ = coarse.map.set_terrain(terrain);
        }
        coarse
    }

    /// Closes, of each pair of conducting neighbour blocks whose main pieces
    /// no fine move joins, the one off the path, else the one that joins
    /// fewer neighbours, else the one with the smaller piece (`size` 0 =
    /// closed). Two blocks the path takes at most `k + 1` steps apart stay
    /// open (`on_path`: per block, the path's first step in its main piece,
    /// or `NOT_TAKEN`): their leak is the path's own way, round a wall's
    /// corner or through a diagonal gap.
    /// Side neighbours first, then corner neighbours that no open side
    /// neighbour joins already.
    fn close_leaks(&mut self, fine: &Grid, size: &mut [usize], on_path: &[u32]) {
        let (br, bc) = (self.map.rows(), self.map.cols());
        // How many side neighbours each block's main piece joins, before any
        // closing: a block that joins more (a doorway joins both rooms) is
        // worth more to TOM's map than a block that leaks.
        let mut degree = vec![0u8; br * bc];
        // Per block, whether a fine move joins its main piece to its right
        // (bit 0) and lower (bit 1) neighbour's, for the pairs of blocks
        // that both have one: asked once here, read again by the passes
        // below (sizes only fall to 0 there, so every pair they ask about
        // is here); on a 3000x3000 office the pairs were asked two to four
        // times each.
        let mut side_joined = vec![0u8; br * bc];
        for by in 0..br {
            for bx in 0..bc {
                let a = by * bc + bx;
                for (bit, (ny, nx)) in [(by, bx + 1), (by + 1, bx)].into_iter().enumerate() {
                    if ny < br
                        && nx < bc
                        && size[a] > 0
                        && size[ny * bc + nx] > 0
                        && self.joined(fine, (by, bx), (ny, nx))
                    {
                        side_joined[a] |= 1 << bit;
                        degree[a] += 1;
                        degree[ny * bc + nx] += 1;
                    }
                }
            }
        }
        // Two side neighbours, in either order.
        let sides = |(ay, ax): Pos, (by, bx): Pos| {
            let ((y, x), bit) = if ay == by {
                ((ay, ax.min(bx)), 0)
            } else {
                ((ay.min(by), ax), 1)
            };
            side_joined[y * bc + x] & (1 << bit) != 0
        };
        // A block's width and a step: the path goes straight from one block
        // to the other (round a corner, through a diagonal gap), not round
        // the end of a wall between them.
        let near = self.k as u32 + 1;
        let close = |size: &mut [usize], a: usize, b: usize| {
            let (pa, pb) = (on_path[a] != NOT_TAKEN, on_path[b] != NOT_TAKEN);
            if pa && pb && on_path[a].abs_diff(on_path[b]) <= near {
                return;
            }
            let shut = if (pa, degree[a], size[a]) < (pb, degree[b], size[b]) {
                a
            } else {
                b
            };
            size[shut] = 0;
        };
        for by in 0..br {
            for bx in 0..bc {
                let a = by * bc + bx;
                for (ny, nx) in [(by, bx + 1), (by + 1, bx)] {
                    if ny >= br || nx >= bc {
                        continue;
                    }
                    let b = ny * bc + nx;
                    if size[a] == 0 || size[b] == 0 {
                        continue;
                    }
                    if !sides((by, bx), (ny, nx)) {
                        close(size, a, b);
                    }
                }
            }
        }
        for by in 0..br.saturating_sub(1) {
            for bx in 0..bc {
                for dx in [-1isize, 1] {
                    let Some(nx) = bx.checked_add_signed(dx).filter(|&x| x < bc) else {
                        continue;
                    };
                    let (a, d) = (by * bc + bx, (by + 1) * bc + nx);
                    if size[a] == 0 || size[d] == 0 {
                        continue;
                    }
                    // An open side neighbour joined to both carries the flow
                    // the corner would.
                    let via = [(by, nx), (by + 1, bx)].into_iter().any(|(vy, vx)| {
                        size[vy * bc + vx] > 0
                            && sides((by, bx), (vy, vx))
                            && sides((vy, vx), (by + 1, nx))
                    });
                    if !via && !self.joined(fine, (by, bx), (by + 1, nx)) {
                        close(size, a, d);
                    }
                }
            }
        }
    }

    /// The line of bits holding block `b`'s main cells along `side` (its
    /// top or bottom row: `vertical` false, a bit per column; its left or
    /// right column: `vertical`, a bit per row), and the bits of `b` in it.
    fn side(&self, b: Pos, side: usize, vertical: bool) -> (&[u64], std::ops::Range<usize>) {
        let k = self.k;
        let (lines, n, len) = if vertical {
            (&self.down, b.1, self.rows)
        } else {
            (&self.across, b.0, self.cols)
        };
        let words = len.div_ceil(64);
        let at = if vertical { b.0 } else { b.1 };
        let line = &lines[bit_line(n, side, words)];
        (line, at * k..((at + 1) * k).min(len))
    }

    /// Whether a fine move joins the main pieces of blocks `a` and `b`
    /// (neighbours by a side or a corner).
    fn joined(&self, fine: &Grid, a: Pos, b: Pos) -> bool {
        let eight = fine.connectivity() == Connectivity::Eight;
        let cut = eight && fine.corners() == Corners::Cut;
        if a.0 != b.0 && a.1 != b.1 {
            // Corners: a's corner cell and b's, a diagonal step apart.
            if !eight {
                return false;
            }
            let k = self.k;
            let last = |i: usize, len: usize| ((i + 1) * k).min(len) - i * k - 1;
            let (rows, cols) = (fine.rows(), fine.cols());
            // Each block's cell at the corner, on its top or bottom side.
            let corner = |p: Pos, q: Pos| {
                let (line, span) = self.side(p, if q.0 > p.0 { BOTTOM } else { TOP }, false);
                let bit = if q.1 > p.1 { span.end - 1 } else { span.start };
                (line[bit / 64] >> (bit % 64)) & 1 == 1
            };
            if !(corner(a, b) && corner(b, a)) {
                return false;
            }
            if cut {
                return true;
            }
            // Without corner cutting the two cells beside the step must be
            // free (on the map with clutter opened).
            let row = |p: Pos, q: Pos| {
                if q.0 > p.0 {
                    p.0 * k + last(p.0, rows)
                } else {
                    p.0 * k
                }
            };
            let col = |p: Pos, q: Pos| {
                if q.1 > p.1 {
                    p.1 * k + last(p.1, cols)
                } else {
                    p.1 * k
                }
            };
            let (ra, ca, rb, cb) = (row(a, b), col(a, b), row(b, a), col(b, a));
            return self
                .open
                .as_ref()
                .is_some_and(|open| open[ra * cols + cb] && open[rb * cols + ca]);
        }
        // Side by side (a bit per row) or one above the other (per column).
        let (sa, sb, vertical) = match (b.0.cmp(&a.0), b.1.cmp(&a.1)) {
            (Ordering::Equal, Ordering::Greater) => (RIGHT, LEFT, true),
            (Ordering::Equal, _) => (LEFT, RIGHT, true),
            (Ordering::Greater, _) => (BOTTOM, TOP, false),
            _ => (TOP, BOTTOM, false),
        };
        let ((x, span), (y, _)) = (self.side(a, sa, vertical), self.side(b, sb, vertical));
        // Only the shared side's bits: a diagonal step past its end lands
        // in a corner neighbour, not in b.
        let mask = |w: usize| {
            let (lo, hi) = (span.start.max(w * 64), span.end.min(w * 64 + 64));
            if lo >= hi {
                0
            } else {
                (u64::MAX >> (64 - (hi - lo))) << (lo - w * 64)
            }
        };
        let y_at =
            |w: Option<usize>| w.and_then(|w| y.get(w)).map_or(0, |&y| y) & w.map_or(0, mask);
        // A side step joins equal bits; with corner cutting a diagonal step
        // also joins neighbouring ones (without it, a legal diagonal has a
        // side step beside it: its side cells are main cells too).
        (span.start / 64..span.end.div_ceil(64)).any(|w| {
            let here = y_at(Some(w));
            let mut reach = here;
            if cut {
                let up = (here << 1) | (y_at(w.checked_sub(1)) >> 63);
                let down = (here >> 1) | (y_at(Some(w + 1)) << 63);
                reach |= up | down;
            }
            x[w] & mask(w) & reach != 0
        })
    }

    /// Reopens closed blocks until the coarse map joins blocks `s` and `g`,
    /// or no closed block would bridge two of its pieces: a closed block
    /// whose main piece joins, on the fine grid, conducting neighbours in
    /// two different connected parts of the coarse map is a doorway that the
    /// leak rule closed (a wall meets another beside the door). Reopened, it
    /// may leak into the neighbour it was closed for, which costs the
    /// corridor a detour near the door, not a way through a wall elsewhere.
    /// Returns how many blocks it reopened.
    pub fn reconnect(&mut self, fine: &Grid, s: Pos, g: Pos) -> usize {
        let (br, bc) = (self.map.rows(), self.map.cols());
        let mut reopened = 0;
        let mut part = vec![u32::MAX; br * bc];
        let mut queue = Vec::new();
        // Each pass reopens every bridge of the current parts at once; the
        // parts merge, so a handful of passes settles any map.
        for _ in 0..16 {
            part.fill(u32::MAX);
            let mut parts = 0u32;
            for b0 in 0..br * bc {
                if part[b0] != u32::MAX || !self.conducts((b0 / bc, b0 % bc)) {
                    continue;
                }
                part[b0] = parts;
                queue.clear();
                queue.push(b0);
                while let Some(b) = queue.pop() {
                    let (y, x) = (b / bc, b % bc);
                    for ny in y.saturating_sub(1)..(y + 2).min(br) {
                        for nx in x.saturating_sub(1)..(x + 2).min(bc) {
                            let n = ny * bc + nx;
                            if part[n] == u32::MAX && self.conducts((ny, nx)) {
                                part[n] = parts;
                                queue.push(n);
                            }
                        }
                    }
                }
                parts += 1;
            }
            if part[s.0 * bc + s.1] == part[g.0 * bc + g.1] {
                break;
            }
            let mut bridges = Vec::new();
            for b in 0..br * bc {
                let (y, x) = (b / bc, b % bc);
                if !self.piece[b] || self.conducts((y, x)) {
                    continue;
                }
                let mut first = None;
                let mut bridge = false;
                'n: for ny in y.saturating_sub(1)..(y + 2).min(br) {
                    for nx in x.saturating_sub(1)..(x + 2).min(bc) {
                        let n = ny * bc + nx;
                        if n == b || part[n] == u32::MAX || !self.joined(fine, (y, x), (ny, nx)) {
                            continue;
                        }
                        match first {
                            None => first = Some(part[n]),
                            Some(p) if p != part[n] => {
                                bridge = true;
                                break 'n;
                            }
                            Some(_) => {}
                        }
                    }
                }
                if bridge {
                    bridges.push((y, x));
                }
            }
            if bridges.is_empty() {
                break;
            }
            for b in bridges {
                self.map.set(b, Cell::Free);
                reopened += 1;
            }
        }
        reopened
    }

    /// Whether fine cell `i` belongs to a conducting block's main piece.
    pub fn in_main(&self, i: usize) -> bool {
        let cols = self.cols;
        let (r, c) = (i / cols, i % cols);
        self.pieces
            .run_at(r, c)
            .is_some_and(|run| self.main_run[run])
            && self.conducts((r / self.k, c / self.k))
    }

    /// Whether block `b` conducts.
    fn conducts(&self, b: Pos) -> bool {
        self.map.get(b) == Some(Cell::Free)
    }

    /// The coarse cell standing for the fine cell `p`: its own block when `p`
    /// is in its main piece, else the nearest conducting block whose main
    /// piece `p` reaches inside the 3x3 blocks around its own. Marking a
    /// block that `p` does not reach as the start would let TOM's channel
    /// pass a wall (a start in a pocket behind a wall). `None` when no such
    /// block exists.
    pub fn end(&self, fine: &Grid, p: Pos) -> Option<Pos> {
        let k = self.k;
        let own = (p.0 / k, p.1 / k);
        let cols = fine.cols();
        if self.in_main(p.0 * cols + p.1) {
            return Some(own);
        }
        reach(fine, own, p, k, |q| {
            self.in_main(q.0 * cols + q.1).then_some((q.0 / k, q.1 / k))
        })
    }

    /// [`Coarse::end`], or, when `p` reaches no conducting block near its
    /// own (a leg's end in a strip outside a building's wall, in a pocket of
    /// a room that every nearby block gives to its neighbour), the block of
    /// the first conducting block's main piece that `p` reaches at all,
    /// breadth-first on the fine grid. `None` when `p` reaches none.
    pub fn end_far(&self, fine: &Grid, p: Pos) -> Option<Pos> {
        if let Some(b) = self.end(fine, p) {
            return Some(b);
        }
        let (k, cols) = (self.k, fine.cols());
        let start = fine.index(p);
        let mut seen = vec![false; fine.passable().len()];
        seen[start] = true;
        let mut queue = std::collections::VecDeque::from([start]);
        while let Some(q) = queue.pop_front() {
            if self.in_main(q) {
                return Some((q / cols / k, (q % cols) / k));
            }
            fine.moves().for_each(fine.passable(), q, |n, _| {
                if !seen[n] {
                    seen[n] = true;
                    queue.push_back(n);
                }
            });
        }
        None
    }
}

/// Breadth-first from `p` over the fine cells of the 3x3 blocks around block
/// `own`: the first answer `hit` gives for a cell reached.
fn reach(fine: &Grid, own: Pos, p: Pos, k: usize, hit: impl Fn(Pos) -> Option<Pos>) -> Option<Pos> {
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
        if let Some(b) = hit(q) {
            return Some(b);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::grid::{Connectivity, Corners};

    /// The fine cells of block `a` (by `k`) along the side, or at the corner, it
    /// shares with its neighbour block `b`: rows and columns.
    fn boundary(
        fine: &Grid,
        k: usize,
        a: Pos,
        b: Pos,
    ) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let span = |a: usize, b: usize, len: usize| {
            let (lo, hi) = (a * k, ((a + 1) * k).min(len));
            match b.cmp(&a) {
                std::cmp::Ordering::Equal => lo..hi,
                std::cmp::Ordering::Greater => hi - 1..hi,
                std::cmp::Ordering::Less => lo..lo + 1,
            }
        };
        (span(a.0, b.0, fine.rows()), span(a.1, b.1, fine.cols()))
    }

    /// The rule [`Coarse::joined`] reads from its side bits, cell by cell
    /// over masks of the map: a fine move (on the map with clutter opened)
    /// from a main cell of `a` along its shared side or corner onto a main cell
    /// of `b`.
    fn joined_by_cells(
        c: &Coarse,
        fine: &Grid,
        main: &[bool],
        open: &[bool],
        a: Pos,
        b: Pos,
    ) -> bool {
        let (rows, cols) = boundary(fine, c.k, a, b);
        let cols_n = fine.cols();
        let k = c.k;
        rows.into_iter().any(|r| {
            cols.clone().any(|col| {
                let i = r * cols_n + col;
                let mut hit = false;
                if main[i] {
                    fine.moves().for_each(open, i, |n, _| {
                        hit |= main[n] && ((n / cols_n) / k, (n % cols_n) / k) == b;
                    });
                }
                hit
            })
        })
    }

    #[test]
    fn side_bits_join_blocks_as_the_cells_do() {
        // Lines of several words of bits, sides longer than a word (blocks of 65), partial last blocks.
        let (rows, cols) = (150, 140);
        for seed in 0..6u64 {
            let mut state = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let mut map = Map::new(rows, cols);
            for r in 0..rows {
                for col in 0..cols {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    if (state >> 33) % 100 < 38 {
                        map.set((r, col), Cell::Obstacle);
                    }
                }
            }
            for (connectivity, corners) in [
                (Connectivity::Eight, Corners::Cut),
                (Connectivity::Eight, Corners::NoCut),
                (Connectivity::Four, Corners::Cut),
            ] {
                let fine = Grid::new(&map, connectivity, corners);
                for k in [2, 3, 5, 8, 65] {
                    let c = Coarse::new(&fine, k);
                    let mut main = vec![false; rows * cols];
                    for (run, _) in c.pieces.runs.iter().zip(&c.main_run).filter(|(_, m)| **m) {
                        main[run.row * cols + run.start..run.row * cols + run.end].fill(true);
                    }
                    let mut open = vec![true; rows * cols];
                    for run in walls_kept(&fine, (k * k / 2).max(2)) {
                        open[run.row * cols + run.start..run.row * cols + run.end].fill(false);
                    }
                    let (br, bc) = (rows.div_ceil(k), cols.div_ceil(k));
                    let mut joined = 0;
                    for a in (0..br).flat_map(|y| (0..bc).map(move |x| (y, x))) {
                        for (dy, dx) in [
                            (0isize, 1isize),
                            (1, 0),
                            (1, 1),
                            (1, -1),
                            (0, -1),
                            (-1, 0),
                            (-1, -1),
                            (-1, 1),
                        ] {
                            let (Some(y), Some(x)) =
                                (a.0.checked_add_signed(dy), a.1.checked_add_signed(dx))
                            else {
                                continue;
                            };
                            if y >= br || x >= bc {
                                continue;
                            }
                            let want = joined_by_cells(&c, &fine, &main, &open, a, (y, x));
                            assert_eq!(
                                c.joined(&fine, a, (y, x)),
                                want,
                                "seed {seed}, {connectivity:?} {corners:?}, k {k}, {a:?} -> {:?}",
                                (y, x)
                            );
                            joined += usize::from(want);
                        }
                    }
                    // The maps are open enough that many pairs join, and walled
                    // enough that some do not.
                    assert!(
                        joined > 0 && joined < br * bc * 8,
                        "seed {seed}, k {k}: {joined}"
                    );
                }
            }
        }
    }

    fn grid(rows: &[&str]) -> Grid {
        let cells: Vec<Cell> = rows
            .iter()
            .flat_map(|r| {
                r.chars().map(|ch| {
                    if ch == '#' {
                        Cell::Obstacle
                    } else {
                        Cell::Free
                    }
                })
            })
            .collect();
        let map = Map::from_cells(rows.len(), rows[0].len(), cells).unwrap();
        Grid::new(&map, Connectivity::Eight, Corners::Cut)
    }

    fn free(c: &Coarse) -> Vec<String> {
        (0..c.map.rows())
            .map(|r| {
                (0..c.map.cols())
                    .map(|x| {
                        if c.map.get((r, x)) == Some(Cell::Free) {
                            '.'
                        } else {
                            '#'
                        }
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn a_door_narrower_than_a_block_survives() {
        // A wall across the map with a 2-cell door, in the top rows of the
        // lower blocks.
        let mut rows = ["................"; 8];
        rows[4] = "#######..#######";
        rows[5] = rows[4];
        let g = grid(&rows);
        let c = Coarse::new(&g, 4);
        // "Any obstacle" would close the whole lower row of blocks. The door
        // blocks conduct; the others, whose free cells below the wall join
        // nothing above it, are closed.
        assert_eq!(free(&c), vec!["....", "#..#"]);
        assert!(c.in_main(4 * 16 + 7) && c.in_main(7 * 16 + 4));
    }

    #[test]
    fn a_wall_along_a_block_boundary_closes_one_side() {
        // A solid wall in the last column of the left blocks (12 cells: a
        // wall, not clutter): left and right blocks must not conduct into
        // each other, so the smaller side (3 free columns against 4) closes.
        let wall = ["...#...."; 12];
        assert_eq!(free(&Coarse::new(&grid(&wall), 4)), vec!["#.", "#.", "#."]);
        // With a door in the wall, the upper blocks join; the lower ones
        // still do not.
        let mut door = wall;
        door[2] = "........";
        assert_eq!(free(&Coarse::new(&grid(&door), 4)), vec!["..", "#.", "#."]);
        // A wall that leaves a strip behind it inside a block: the block
        // stands for its larger piece, which joins its neighbour.
        let strip = ["......#."; 8];
        let c = Coarse::new(&grid(&strip), 4);
        assert_eq!(free(&c), vec!["..", ".."]);
        assert!(c.in_main(4) && !c.in_main(7));
        // Clutter (a piece of obstacle smaller than half a block) does not
        // split a block.
        let desk = ["........", "........", ".##.....", "........"];
        let c = Coarse::new(&grid(&desk), 4);
        assert!(c.in_main(2 * 8 + 1));
    }

    #[test]
    fn a_strip_the_path_follows_outside_a_wall_survives() {
        // A one-cell strip along the top, a wall under it, a room below:
        // each top block holds 4 strip cells and 8 room cells.
        let mut rows = ["................"; 8];
        rows[1] = "################";
        let g = grid(&rows);
        let strip: Vec<usize> = (0..16).collect();
        // By size, the top blocks stand for the room: the strip is lost.
        let c = Coarse::new(&g, 4);
        assert_eq!(free(&c), vec!["....", "...."]);
        assert!(strip.iter().all(|&i| !c.in_main(i)));
        // Along a path on the strip they stand for the strip, and the room
        // blocks below, which the wall parts from it, close.
        let c = Coarse::along(&g, 4, &strip);
        assert_eq!(free(&c), vec!["....", "####"]);
        assert!(strip.iter().all(|&i| c.in_main(i)));
    }

    #[test]
    fn an_end_in_a_pocket_maps_to_a_block_it_reaches() {
        // Block (0,0) holds two pieces split by a wall; its main piece (the
        // left column, found first) joins nothing, so the block is closed.
        let g = grid(&[".#...."; 6]);
        let c = Coarse::new(&g, 3);
        assert_eq!(free(&c), vec!["#.", "#."]);
        // A start right of the wall maps to the block it walks into; one
        // left of it reaches no conducting block.
        assert_eq!(c.end(&g, (1, 2)), Some((0, 1)));
        assert_eq!(c.end(&g, (1, 0)), None);
        assert_eq!(c.end(&g, (5, 5)), Some((1, 1)));
    }
}
