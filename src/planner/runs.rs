//! Connected pieces of a grid's cells, found run by run: each row is cut into
//! runs of equal cells, and a union-find joins the runs of neighbouring rows
//! that touch. A map of millions of cells has a few hundred thousand runs, so
//! this does a small fraction of the work of a flood fill per cell (the
//! hybrid's coarse copy labels every block's pieces and every obstacle's
//! piece of a 3000x3000 map in milliseconds).
//!
//! ```
//! use tomstar::planner::runs::Pieces;
//! // Two pieces of free cells (true): the left column and the right column,
//! // which meet only at a corner step.
//! let cells = [true, false, false,
//!              true, false, false,
//!              false, true, true];
//! let mut four = Pieces::new(&cells, true, 3, 3, 3, false);
//! let mut eight = Pieces::new(&cells, true, 3, 3, 3, true);
//! assert_eq!(four.sizes().iter().filter(|&&s| s > 0).count(), 2);
//! assert_eq!(eight.sizes().iter().filter(|&&s| s > 0).count(), 1);
//! ```

/// Cells `start..end` of one row, all equal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    /// The row.
    pub row: usize,
    /// The first column.
    pub start: usize,
    /// One past the last column.
    pub end: usize,
}

impl Run {
    /// Its cells.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// Whether it has no cells (never, for a run of [`Pieces`]).
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// The pieces of the cells equal to some value, as runs and a forest over
/// them: two runs are in one piece when a chain of side steps (and, with
/// diagonals, corner steps) inside one block joins them.
pub struct Pieces {
    /// The runs in row-major order (within a block too).
    pub runs: Vec<Run>,
    /// Union-find parents, one per run; a piece's root is its first run.
    forest: Vec<u32>,
    /// The blocks' side.
    block: usize,
}

impl Pieces {
    /// The pieces of the cells of `cells` (`rows x cols`, row-major) equal to
    /// `want`, inside each `block x block` square (pass the map's larger side
    /// for pieces over the whole map), joined by side steps, and by corner
    /// steps too when `diagonals`.
    pub fn new(
        cells: &[bool],
        want: bool,
        rows: usize,
        cols: usize,
        block: usize,
        diagonals: bool,
    ) -> Pieces {
        Pieces::from_rows(rows, cols, block, diagonals, |r, intervals| {
            equal_runs(&cells[r * cols..(r + 1) * cols], want, intervals);
        })
    }

    /// [`Pieces::new`] of the cells that `row_cells(r, out)` lists for each
    /// row `r` as `(start, end)` column intervals, in order and apart (a
    /// map's cells told by their runs, with no pass over the cells: the
    /// coarse copy's map with its clutter opened, from the obstacles' runs).
    pub fn from_rows(
        rows: usize,
        cols: usize,
        block: usize,
        diagonals: bool,
        mut row_cells: impl FnMut(usize, &mut Vec<(usize, usize)>),
    ) -> Pieces {
        let block = block.max(1);
        let segments = cols.div_ceil(block);
        // Room for a run per block and row, the count on open ground (more
        // on cluttered maps, which then grow once or twice): a big map's
        // runs are megabytes, and growing them from nothing copies them
        // over and over.
        let mut runs = Vec::with_capacity(rows * segments);
        let mut forest: Vec<u32> = Vec::with_capacity(rows * segments);
        // Per segment of the row above and of this row: its runs' range.
        let mut above = vec![(0usize, 0usize); segments];
        let mut here = vec![(0usize, 0usize); segments];
        let reach = usize::from(diagonals);
        let mut intervals = Vec::new();
        for r in 0..rows {
            intervals.clear();
            row_cells(r, &mut intervals);
            // The row's intervals cut at the blocks' sides, segment by segment.
            let mut next = intervals.iter().copied().peekable();
            for (s, range) in here.iter_mut().enumerate() {
                let (c0, c1) = (s * block, ((s + 1) * block).min(cols));
                let first = runs.len();
                while let Some(&(start, end)) = next.peek() {
                    if start >= c1 {
                        break;
                    }
                    let (a, b) = (start.max(c0), end.min(c1));
                    if a < b {
                        forest.push(runs.len() as u32);
                        runs.push(Run {
                            row: r,
                            start: a,
                            end: b,
                        });
                    }
                    if end > c1 {
                        break;
                    }
                    next.next();
                }
                *range = (first, runs.len());
            }
            if r % block != 0 {
                for (&(mut i, i_end), &(mut j, j_end)) in above.iter().zip(&here) {
                    while i < i_end && j < j_end {
                        let (a, b) = (runs[i], runs[j]);
                        if a.start < b.end + reach && b.start < a.end + reach {
                            join(&mut forest, i as u32, j as u32);
                        }
                        if a.end < b.end {
                            i += 1;
                        } else {
                            j += 1;
                        }
                    }
                }
            }
            std::mem::swap(&mut above, &mut here);
        }
        Pieces {
            runs,
            forest,
            block,
        }
    }

    /// The piece (its root run) of run `i`.
    pub fn root(&mut self, i: usize) -> usize {
        root(&mut self.forest, i as u32) as usize
    }

    /// The pairs of runs in different pieces that one step joins: a side
    /// step, or a corner step when `diagonals`; inside a block such runs
    /// are one piece, so these are the steps across the blocks' boundaries.
    /// A pair may come more than once. `piece`: per run, a label that two
    /// runs share exactly when they are in one piece (the root, or a dense
    /// number per piece), read instead of the forest (a root per pair asked
    /// cost more than the rest of the pass).
    pub fn links(&self, piece: &[u32], diagonals: bool) -> Vec<(usize, usize)> {
        let reach = usize::from(diagonals);
        let mut links = Vec::new();
        // The pair of pieces last linked across the block side at each
        // column: two pieces that share a side meet once a row there, and
        // are listed once while the pair stays the same.
        let width = self.runs.iter().map(|r| r.end + 1).max().unwrap_or(0);
        let mut last_side = vec![(u32::MAX, u32::MAX); width];
        // The same for corner steps across a block's side, one column per
        // side and direction (the run above on the left, on the right):
        // two pieces side by side meet at a corner once a row or twice, and
        // on a cluttered map those were four in five of all the pairs.
        let mut last_corner = [
            vec![(u32::MAX, u32::MAX); width],
            vec![(u32::MAX, u32::MAX); width],
        ];
        let block = self.block;
        let mut row_start = 0;
        let mut above = 0..0;
        while row_start < self.runs.len() {
            let row = self.runs[row_start].row;
            let row_end = row_start
                + self.runs[row_start..]
                    .iter()
                    .take_while(|r| r.row == row)
                    .count();
            // Along the row: a run cut at a block's side.
            for i in row_start..row_end.saturating_sub(1) {
                if self.runs[i].end != self.runs[i + 1].start {
                    continue;
                }
                let pair = (piece[i], piece[i + 1]);
                if pair.0 != pair.1 && last_side[self.runs[i].end] != pair {
                    last_side[self.runs[i].end] = pair;
                    links.push((i, i + 1));
                }
            }
            // With the row above, when it is the next row up.
            if above.start < above.end && self.runs[above.start].row + 1 == row {
                // Runs here may touch end to end where a block's side cut
                // them, so each run of this row is tried against every run
                // above that it reaches, not by one merge step.
                let mut first = above.start;
                let mut last_down = (u32::MAX, u32::MAX);
                let inside = !row.is_multiple_of(block);
                for j in row_start..row_end {
                    let b = self.runs[j];
                    // The columns of b's block (no division per pair).
                    let lo = (b.start / block) * block;
                    let hi = lo + block;
                    while first < above.end && self.runs[first].end + reach <= b.start {
                        first += 1;
                    }
                    let mut i = first;
                    while i < above.end && self.runs[i].start < b.end + reach {
                        let at = self.runs[i].start;
                        let beside = at < lo || at >= hi;
                        if !beside && inside {
                            // Two runs of one block that touch: one piece.
                            i += 1;
                            continue;
                        }
                        let pair = (piece[i], piece[j]);
                        if pair.0 != pair.1 {
                            if beside {
                                let (right, side) = if at >= hi { (1, hi) } else { (0, lo) };
                                let last = &mut last_corner[right][side];
                                if *last != pair {
                                    *last = pair;
                                    links.push((i, j));
                                }
                            } else if last_down != pair {
                                // The same two pieces again, one run pair on.
                                last_down = pair;
                                links.push((i, j));
                            }
                        }
                        i += 1;
                    }
                }
            }
            above = row_start..row_end;
            row_start = row_end;
        }
        links
    }

    /// The run holding cell `(row, col)`, if that cell is one of the pieces'.
    pub fn run_at(&self, row: usize, col: usize) -> Option<usize> {
        let i = self.runs.partition_point(|r| (r.row, r.end) <= (row, col));
        self.runs
            .get(i)
            .filter(|r| r.row == row && r.start <= col && col < r.end)
            .map(|_| i)
    }

    /// Per run: its piece's cell count when it is the piece's root, else 0.
    pub fn sizes(&mut self) -> Vec<usize> {
        let mut size = vec![0usize; self.runs.len()];
        for i in 0..self.runs.len() {
            let r = self.root(i);
            size[r] += self.runs[i].len();
        }
        size
    }
}

/// The runs of `row`'s cells equal to `want`, as `(start, end)` intervals
/// in order: 64 cells a step, each word of 8 cells folded into 8 bits by
/// one multiplication, the runs then read off the bits with
/// `trailing_zeros` (a row of a big map is a few long runs of walls and
/// rooms, and desks' short ones: a bit per cell keeps both cheap).
fn equal_runs(row: &[bool], want: bool, out: &mut Vec<(usize, usize)>) {
    // Each byte of a word is 0 or 1 (a bool); this multiplier moves byte
    // i's low bit to bit 56 + i with no carries between them.
    const GATHER: u64 = 0x0102_0408_1020_4080;
    let bytes: &[u8] = bytemuck::cast_slice(row);
    let mut start = None;
    let mut base = 0;
    for chunk in bytes.chunks(64) {
        let len = chunk.len();
        let mut bits = 0u64;
        if len == 64 {
            for (k, w) in chunk.chunks_exact(8).enumerate() {
                let word = u64::from_le_bytes([w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]]);
                bits |= (word.wrapping_mul(GATHER) >> 56) << (8 * k);
            }
        } else {
            for (k, &b) in chunk.iter().enumerate() {
                bits |= u64::from(b) << k;
            }
        }
        if !want {
            bits = !bits;
        }
        if len < 64 {
            bits &= (1u64 << len) - 1;
        }
        let mut at = 0;
        while at < len {
            // Looking for a run's start (a set bit) or its end (a clear one).
            let rest = (if start.is_none() { bits } else { !bits }) >> at;
            if rest == 0 {
                break;
            }
            at += rest.trailing_zeros() as usize;
            if at >= len {
                break;
            }
            match start.take() {
                None => start = Some(base + at),
                Some(s) => out.push((s, base + at)),
            }
        }
        base += len;
    }
    if let Some(s) = start {
        out.push((s, base));
    }
}

/// The root of `i`, halving the path on the way (the trees stay flat).
fn root(forest: &mut [u32], mut i: u32) -> u32 {
    while forest[i as usize] != i {
        let up = forest[forest[i as usize] as usize];
        forest[i as usize] = up;
        i = up;
    }
    i
}

/// Joins the pieces of `a` and `b`; the smaller root stays (a piece's root is
/// its first run in row order).
fn join(forest: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (root(forest, a), root(forest, b));
    if ra < rb {
        forest[rb as usize] = ra;
    } else if rb < ra {
        forest[ra as usize] = rb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `len` cells from a linear congruential generator started at `state`,
    /// each wanted with a chance of `percent` %.
    fn random_cells(len: usize, mut state: u64, percent: u64) -> Vec<bool> {
        (0..len)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 33) % 100 < percent
            })
            .collect()
    }

    /// Per cell: the run of `p` holding it (`usize::MAX`: none).
    fn run_of(p: &Pieces, len: usize, cols: usize) -> Vec<usize> {
        let mut run_of = vec![usize::MAX; len];
        for (i, run) in p.runs.iter().enumerate() {
            for c in run.start..run.end {
                run_of[run.row * cols + c] = i;
            }
        }
        run_of
    }

    /// The pieces by a flood fill per cell, as labels per cell (0: not wanted).
    fn flood(cells: &[bool], rows: usize, cols: usize, block: usize, diagonals: bool) -> Vec<u32> {
        let mut label = vec![0u32; cells.len()];
        let mut next = 0;
        for s in 0..cells.len() {
            if !cells[s] || label[s] != 0 {
                continue;
            }
            next += 1;
            label[s] = next;
            let mut stack = vec![s];
            while let Some(q) = stack.pop() {
                let (r, c) = (q / cols, q % cols);
                for nr in r.saturating_sub(1)..(r + 2).min(rows) {
                    for nc in c.saturating_sub(1)..(c + 2).min(cols) {
                        let n = nr * cols + nc;
                        let corner = nr != r && nc != c;
                        let same_block = nr / block == r / block && nc / block == c / block;
                        if cells[n] && label[n] == 0 && same_block && (diagonals || !corner) {
                            label[n] = next;
                            stack.push(n);
                        }
                    }
                }
            }
        }
        label
    }

    #[test]
    fn links_are_steps_between_pieces_and_join_every_pair_a_step_joins() {
        let (rows, cols) = (17, 23);
        for seed in 0..20u64 {
            let state = seed
                .wrapping_mul(2862933555777941757)
                .wrapping_add(3037000493);
            let cells = random_cells(rows * cols, state, 60);
            for block in [1, 2, 3, 5, 23] {
                for diagonals in [false, true] {
                    let mut p = Pieces::new(&cells, true, rows, cols, block, diagonals);
                    let run_of = run_of(&p, cells.len(), cols);
                    let roots: Vec<u32> = (0..p.runs.len()).map(|i| p.root(i) as u32).collect();
                    let linked: std::collections::HashSet<(usize, usize)> = p
                        .links(&roots, diagonals)
                        .into_iter()
                        .map(|(a, b)| (a.min(b), a.max(b)))
                        .collect();
                    // Every step between runs of two pieces is a link, and
                    // every link is such a step.
                    let mut stepped = std::collections::HashSet::new();
                    for r in 0..rows {
                        for c in 0..cols {
                            if !cells[r * cols + c] {
                                continue;
                            }
                            for (dr, dc) in [(0isize, 1isize), (1, 0), (1, 1), (1, -1)] {
                                if dr != 0 && dc != 0 && !diagonals {
                                    continue;
                                }
                                let (Some(nr), Some(nc)) =
                                    (r.checked_add_signed(dr), c.checked_add_signed(dc))
                                else {
                                    continue;
                                };
                                if nr >= rows || nc >= cols || !cells[nr * cols + nc] {
                                    continue;
                                }
                                let (a, b) = (run_of[r * cols + c], run_of[nr * cols + nc]);
                                if p.root(a) != p.root(b) {
                                    stepped.insert((a.min(b), a.max(b)));
                                }
                            }
                        }
                    }
                    // Every link is such a step, and every pair of pieces
                    // that a step joins is linked (once or more).
                    let what = format!("seed {seed}, block {block}, diagonals {diagonals}");
                    assert!(linked.is_subset(&stepped), "{what}");
                    let mut pieces = |set: &std::collections::HashSet<(usize, usize)>| {
                        set.iter()
                            .map(|&(a, b)| {
                                let (ra, rb) = (p.root(a), p.root(b));
                                (ra.min(rb), ra.max(rb))
                            })
                            .collect::<std::collections::HashSet<_>>()
                    };
                    assert_eq!(pieces(&linked), pieces(&stepped), "{what}");
                }
            }
        }
    }

    #[test]
    fn equal_runs_are_the_rows_runs_cell_by_cell() {
        let mut state = 88172645463325252u64;
        for len in [0, 1, 7, 8, 63, 64, 65, 127, 128, 129, 200, 3001] {
            for density in [0, 5, 50, 95, 100] {
                let row: Vec<bool> = (0..len)
                    .map(|_| {
                        state ^= state << 13;
                        state ^= state >> 7;
                        state ^= state << 17;
                        state % 100 < density
                    })
                    .collect();
                for want in [false, true] {
                    let mut got = Vec::new();
                    equal_runs(&row, want, &mut got);
                    let mut expected = Vec::new();
                    let mut c = 0;
                    while c < len {
                        if row[c] == want {
                            let s = c;
                            while c < len && row[c] == want {
                                c += 1;
                            }
                            expected.push((s, c));
                        } else {
                            c += 1;
                        }
                    }
                    assert_eq!(got, expected, "len {len}, density {density}, want {want}");
                }
            }
        }
    }

    #[test]
    fn runs_give_the_pieces_a_flood_fill_gives() {
        let (rows, cols) = (23, 31);
        for seed in 0..20u64 {
            let state = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let cells = random_cells(rows * cols, state, 55);
            for block in [1, 4, 7, 31] {
                for diagonals in [false, true] {
                    let flooded = flood(&cells, rows, cols, block, diagonals);
                    let mut p = Pieces::new(&cells, true, rows, cols, block, diagonals);
                    // Same partition: cells share a flood label exactly when
                    // their runs share a root.
                    let run_of = run_of(&p, cells.len(), cols);
                    let mut root_of_label = std::collections::HashMap::new();
                    let mut label_of_root = std::collections::HashMap::new();
                    for i in 0..cells.len() {
                        assert_eq!(cells[i], run_of[i] != usize::MAX);
                        if !cells[i] {
                            continue;
                        }
                        let root = p.root(run_of[i]);
                        assert_eq!(*root_of_label.entry(flooded[i]).or_insert(root), root);
                        assert_eq!(*label_of_root.entry(root).or_insert(flooded[i]), flooded[i]);
                    }
                    let sizes = p.sizes();
                    assert_eq!(
                        sizes.iter().sum::<usize>(),
                        cells.iter().filter(|&&c| c).count()
                    );
                }
            }
        }
    }
}
