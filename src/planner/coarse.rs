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

/// A piece (or block) the path of [`Coarse::along`] does not take.
const NOT_TAKEN: u32 = u32::MAX;

/// TOM's coarse map of a fine grid, and which fine cells each block stands for.
pub struct Coarse {
    /// The coarsening factor: a block is `k x k` fine cells (the last row
    /// and column of blocks may be partial).
    pub k: usize,
    /// The coarse map: a free cell per conducting block, no start or goal.
    pub map: Map,
    /// Per fine cell: whether it belongs to its block's main piece (whether
    /// or not the block conducts: see `map`).
    main: Vec<bool>,
    /// Per block: whether it has a main piece at all (some free cell).
    piece: Vec<bool>,
    /// The fine grid's columns.
    cols: usize,
    /// Per fine cell: free, or part of clutter (see [`open_clutter`]).
    open: Vec<bool>,
}

/// The fine grid's passable cells with clutter opened: obstacles whose
/// 8-connected piece has fewer than `limit` cells (desks, furniture, the
/// specks of a laser scan). Walls are long; a desk in a block does not stop
/// TOM's flow, it only splits the block's free cells, which would close
/// blocks that conduct well. A* still searches the fine grid as it is.
fn open_clutter(fine: &Grid, limit: usize) -> Vec<bool> {
    let (rows, cols) = (fine.rows(), fine.cols());
    let mut open = fine.passable().to_vec();
    let mut walls = Pieces::new(&open, false, rows, cols, rows.max(cols), true);
    let sizes = walls.sizes();
    for i in 0..walls.runs.len() {
        if sizes[walls.root(i)] < limit {
            let run = walls.runs[i];
            open[run.row * cols + run.start..run.row * cols + run.end].fill(true);
        }
    }
    open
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
        // Clutter smaller than half a block, and never smaller than a
        // cell's own block on the finest copy.
        let open = if k > 1 {
            open_clutter(fine, (k * k / 2).max(2))
        } else {
            fine.passable().to_vec()
        };
        // The fine moves' pieces: with corner cutting a diagonal step joins
        // any two free cells; without it (or 4-connected) only a step through
        // a free side cell does, which joins them 4-connected anyway.
        let diagonals =
            fine.connectivity() == Connectivity::Eight && fine.corners() == Corners::Cut;
        let mut pieces = Pieces::new(&open, true, rows, cols, k, diagonals);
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
        let mut main = vec![false; rows * cols];
        for i in 0..pieces.runs.len() {
            let run = pieces.runs[i];
            if pieces.root(i) == best[block(&run)] {
                main[run.row * cols + run.start..run.row * cols + run.end].fill(true);
            }
        }
        let mut cost = vec![1.0f32; br * bc];
        if let Some(costs) = fine.costs() {
            let mut sum = vec![0.0f64; br * bc];
            for r in 0..rows {
                let sums = &mut sum[(r / k) * bc..(r / k + 1) * bc];
                let (m, c) = (
                    &main[r * cols..(r + 1) * cols],
                    &costs[r * cols..(r + 1) * cols],
                );
                for (s, (m, c)) in sums.iter_mut().zip(m.chunks(k).zip(c.chunks(k))) {
                    *s += m
                        .iter()
                        .zip(c)
                        .filter(|(m, _)| **m)
                        .map(|(_, &c)| f64::from(c))
                        .sum::<f64>();
                }
            }
            for ((c, &s), &n) in cost.iter_mut().zip(&sum).zip(&size) {
                *c = ((s / n.max(1) as f64) as f32).max(1.0);
            }
        }
        let mut coarse = Coarse {
            k,
            map: Map::new(br, bc),
            main,
            piece: size.iter().map(|&s| s > 0).collect(),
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

    /// Whether a fine move joins the main pieces of blocks `a` and `b`
    /// (neighbours by a side or a corner).
    fn joined(&self, fine: &Grid, a: Pos, b: Pos) -> bool {
        let (rows, cols) = boundary(fine, self.k, a, b);
        let k = self.k;
        let cols_n = fine.cols();
        let passable = self.open.as_slice();
        for r in rows {
            for c in cols.clone() {
                let i = r * cols_n + c;
                if !self.main[i] {
                    continue;
                }
                let mut hit = false;
                fine.moves().for_each(passable, i, |n, _| {
                    hit |= self.main[n] && ((n / cols_n) / k, (n % cols_n) / k) == b;
                });
                if hit {
                    return true;
                }
            }
        }
        false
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
        self.main[i] && self.conducts(((i / cols) / self.k, (i % cols) / self.k))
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
