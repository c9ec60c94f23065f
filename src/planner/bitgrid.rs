//! The grid as bit planes: every row, and every column, packed 64 cells to a
//! word, so that a run of cells is read in one or two word operations. Built
//! once per map, O(cells); Jump Point Search scans along it ([`super::jps`]),
//! and Theta* checks line of sight with it ([`BitGrid::line_of_sight`]).
//!
//! ```
//! use tomstar::planner::bitgrid::BitGrid;
//!
//! // 3x3, the centre blocked.
//! let grid = BitGrid::new(3, 3, &[true, true, true, true, false, true, true, true, true]);
//! assert!(grid.line_of_sight((0, 0), (0, 2)));
//! assert!(!grid.line_of_sight((0, 0), (2, 2)));
//! assert!(!grid.line_of_sight((0, 0), (1, 2)), "touches the top edge of (1, 1)");
//! ```

use super::corners::{Cells, CornerGraph};
use crate::map::Pos;

/// One line of cells (a row, or a column seen as a row) packed 64 to a word,
/// in one of the four scan directions, with a blocked border all around.
#[derive(Debug, Clone)]
struct Plane {
    /// Words per stored line.
    stride: usize,
    bits: Vec<u64>,
}

impl Plane {
    /// `lines` lines of `len` cells; `free(line, pos)`. Stored at line + 1,
    /// bit pos + 1, so the border and the words past the end read as blocked.
    fn new(lines: usize, len: usize, free: impl Fn(usize, usize) -> bool) -> Plane {
        // One spare word: a 64-bit window starting at the last border bit.
        let stride = (len + 2).div_ceil(64) + 1;
        let mut bits = vec![0u64; stride * (lines + 2)];
        for l in 0..lines {
            // A word at a time in a register, stored when full: no
            // read-modify-write per cell, no branch on the cell.
            let line = &mut bits[(l + 1) * stride..(l + 2) * stride];
            let mut word = 0u64;
            for p in 0..len {
                let b = p + 1;
                word |= u64::from(free(l, p)) << (b % 64);
                if b % 64 == 63 {
                    line[b / 64] = word;
                    word = 0;
                }
            }
            // The last cell is at bit len: its word, if not stored full above.
            line[len / 64] |= word;
        }
        Plane { stride, bits }
    }

    /// The 64 cells of a stored line starting at stored bit `bit` (bit 0 = `bit`).
    #[inline(always)]
    fn window(&self, line: usize, bit: usize) -> u64 {
        let w = line * self.stride + bit / 64;
        // Two words as one, shifted: no branch for an aligned start.
        let pair = ((self.bits[w + 1] as u128) << 64) | self.bits[w] as u128;
        (pair >> (bit % 64)) as u64
    }

    /// Scans line `l` from position `p` towards larger positions: the first
    /// position after `p` that is blocked (`false`) or a jump point (`true`).
    /// The border guarantees a blocked cell at position `len`.
    #[inline(always)]
    fn scan(&self, l: usize, p: usize) -> (usize, bool) {
        let line = l + 1;
        // Stored bit of position p + 1.
        let mut x = p + 2;
        loop {
            let free = self.window(line, x);
            // A side cell free while the one behind it is blocked.
            let above = self.window(line - 1, x) & !self.window(line - 1, x - 1);
            let below = self.window(line + 1, x) & !self.window(line + 1, x - 1);
            let stop = !free | above | below;
            if stop != 0 {
                let k = stop.trailing_zeros() as usize;
                return (x + k - 1, (free >> k) & 1 == 1);
            }
            x += 64;
        }
    }

    /// Whether positions `lo..=hi` of line `l` are all free.
    #[inline(always)]
    fn run_free(&self, l: usize, lo: usize, hi: usize) -> bool {
        let (mut b, end) = (lo + 1, hi + 1);
        while b <= end {
            let n = end - b + 1;
            let mask = if n >= 64 { u64::MAX } else { (1u64 << n) - 1 };
            if self.window(l + 1, b) & mask != mask {
                return false;
            }
            b += 64;
        }
        true
    }
}

/// The grid as JPS reads it: a padded passability mask for single steps and
/// four bit planes (east, west, south, north) for straight scans and runs.
#[derive(Debug, Clone)]
pub struct BitGrid {
    rows: usize,
    cols: usize,
    /// Passability with a blocked one-cell border, `(rows + 2) x (cols + 2)`.
    free: Vec<bool>,
    /// East, west, south, north.
    planes: [Plane; 4],
    /// Blocked cells above and left of each corner, `(rows + 1) x (cols + 1)`
    /// (a summed-area table), when built by [`BitGrid::with_sight`]: a box of
    /// cells is free when its count is 0, four reads whatever its size.
    blocked_sums: Vec<u32>,
    /// The obstacles' corner graph (see [`BitGrid::corners`]).
    corners: Option<CornerGraph>,
}

/// The most corners for which [`BitGrid::with_sight`] builds the corner graph
/// (Theta*'s estimate, [`super::goal_estimate`]), and never more than one per
/// 64 cells: the graph's build grows with their square, and on maps of many
/// small obstacles the estimate gains little over the straight line.
pub const MAX_CORNERS: usize = 64;

impl Cells for BitGrid {
    fn size(&self) -> (usize, usize) {
        (self.rows, self.cols)
    }

    #[inline(always)]
    fn blocked(&self, r: isize, c: isize) -> bool {
        !self.open(r, c)
    }

    /// Needs [`BitGrid::with_sight`].
    #[inline(always)]
    fn box_free(&self, r0: usize, r1: usize, c0: usize, c1: usize) -> bool {
        BitGrid::box_free(self, r0, r1, c0, c1)
    }

    /// A window of the row plane (the border reads as blocked).
    #[inline(always)]
    fn blocked_run(&self, r: isize, c: isize) -> u64 {
        !self.planes[EAST].window((r + 1) as usize, (c + 1) as usize)
    }
}

/// The four straight directions, indexing [`BitGrid::planes`].
pub(crate) const EAST: usize = 0;
pub(crate) const WEST: usize = 1;
pub(crate) const SOUTH: usize = 2;
pub(crate) const NORTH: usize = 3;

impl BitGrid {
    /// The grid of `rows x cols` cells, `passable` row-major.
    ///
    /// # Panics
    /// If `passable.len() != rows * cols` (a programming error, not input).
    pub fn new(rows: usize, cols: usize, passable: &[bool]) -> BitGrid {
        assert_eq!(
            passable.len(),
            rows * cols,
            "passable mask of the wrong size"
        );
        let at = |r: usize, c: usize| passable[r * cols + c];
        let w = cols + 2;
        let mut free = vec![false; (rows + 2) * w];
        for r in 0..rows {
            for c in 0..cols {
                free[(r + 1) * w + c + 1] = at(r, c);
            }
        }
        BitGrid {
            rows,
            cols,
            free,
            planes: [
                Plane::new(rows, cols, at),
                Plane::new(rows, cols, |l, p| at(l, cols - 1 - p)),
                Plane::new(cols, rows, |l, p| at(p, l)),
                Plane::new(cols, rows, |l, p| at(rows - 1 - p, l)),
            ],
            blocked_sums: Vec::new(),
            corners: None,
        }
    }

    /// Adds what Theta* needs beyond the bit planes: the summed-area table of
    /// blocked cells that speeds up [`BitGrid::line_of_sight`] (O(cells) once;
    /// 4 bytes a cell; long segments in open space are then accepted a box of
    /// lines at a time), and the obstacles' corner graph for its estimate of
    /// the distance to go ([`super::corners`]; O(cells) to find the corners,
    /// then a clear-segment test per pair of them; none beyond
    /// [`MAX_CORNERS`]).
    pub fn with_sight(mut self) -> BitGrid {
        let (rows, cols) = (self.rows, self.cols);
        self.add_sums();
        // Small maps keep the straight line: there a leg's set-up (the corners'
        // distances to its goal) costs more than the expansions it saves.
        self.corners = CornerGraph::new(&self, MAX_CORNERS.min(rows * cols / 64));
        self
    }

    /// The summed-area table of blocked cells.
    fn add_sums(&mut self) {
        let (rows, cols) = (self.rows, self.cols);
        let w = cols + 1;
        let mut sums = vec![0u32; (rows + 1) * w];
        for r in 0..rows {
            let mut in_row = 0u32;
            for c in 0..cols {
                in_row += u32::from(!self.free[(r + 1) * (cols + 2) + c + 1]);
                sums[(r + 1) * w + c + 1] = sums[r * w + c + 1] + in_row;
            }
        }
        self.blocked_sums = sums;
    }

    /// [`BitGrid::with_sight`] with the corner graph kept when the obstacles
    /// have at most `max_corners` corners, whatever the map's size: small
    /// maps with Theta*'s full estimate, for tests and experiments.
    pub fn with_corner_limit(mut self, max_corners: usize) -> BitGrid {
        if self.blocked_sums.is_empty() {
            self.add_sums();
        }
        self.corners = CornerGraph::new(&self, max_corners);
        self
    }

    /// The obstacles' corner graph: built by [`BitGrid::with_sight`] when
    /// they have at most [`MAX_CORNERS`] corners and the map at least 64
    /// cells a corner, or by [`BitGrid::with_corner_limit`].
    pub fn corners(&self) -> Option<&CornerGraph> {
        self.corners.as_ref()
    }

    /// How many cells of the box of rows `r0..=r1`, columns `c0..=c1` are
    /// blocked (needs the summed-area table: four reads).
    #[inline(always)]
    fn blocked_in(&self, r0: usize, r1: usize, c0: usize, c1: usize) -> usize {
        let w = self.cols + 1;
        let s = &self.blocked_sums;
        s[(r1 + 1) * w + c1 + 1]
            .wrapping_sub(s[r0 * w + c1 + 1])
            .wrapping_sub(s[(r1 + 1) * w + c0])
            .wrapping_add(s[r0 * w + c0]) as usize
    }

    /// Whether the box of rows `r0..=r1`, columns `c0..=c1` has no blocked
    /// cell (needs [`BitGrid::with_sight`]).
    #[inline(always)]
    fn box_free(&self, r0: usize, r1: usize, c0: usize, c1: usize) -> bool {
        self.blocked_in(r0, r1, c0, c1) == 0
    }

    /// The box of blocked cells grown from blocked cell `q` (needs
    /// [`BitGrid::with_sight`]): a side at a time, each moved out by one line
    /// while the line it adds is all blocked, until none can be or after 16
    /// rounds (at most 33 cells across: enough to hide the goal from a
    /// block's cells, and bounded); as rows `r0..=r1` and columns `c0..=c1`.
    pub(crate) fn blocked_box(&self, q: Pos) -> (usize, usize, usize, usize) {
        let (mut r0, mut r1, mut c0, mut c1) = (q.0, q.0, q.1, q.1);
        let all = |r0: usize, r1: usize, c0: usize, c1: usize| {
            self.blocked_in(r0, r1, c0, c1) == (r1 - r0 + 1) * (c1 - c0 + 1)
        };
        if self.blocked_sums.is_empty() {
            return (r0, r1, c0, c1);
        }
        for _ in 0..16 {
            let mut grew = false;
            if r0 > 0 && all(r0 - 1, r0 - 1, c0, c1) {
                r0 -= 1;
                grew = true;
            }
            if r1 + 1 < self.rows && all(r1 + 1, r1 + 1, c0, c1) {
                r1 += 1;
                grew = true;
            }
            if c0 > 0 && all(r0, r1, c0 - 1, c0 - 1) {
                c0 -= 1;
                grew = true;
            }
            if c1 + 1 < self.cols && all(r0, r1, c1 + 1, c1 + 1) {
                c1 += 1;
                grew = true;
            }
            if !grew {
                break;
            }
        }
        (r0, r1, c0, c1)
    }

    /// Rows of the grid.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns of the grid.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Whether cell `(r, c)` is passable; anything outside the grid is not.
    #[inline(always)]
    pub(crate) fn open(&self, r: isize, c: isize) -> bool {
        // r, c >= -1 and <= rows, cols: inside the padded mask.
        self.free[((r + 1) as usize) * (self.cols + 2) + (c + 1) as usize]
    }

    /// Passability with a blocked one-cell border, row-major, and its row
    /// width (`cols + 2`): cell `(r, c)` is at `(r + 1) * width + c + 1`.
    pub(crate) fn padded(&self) -> (&[bool], usize) {
        (&self.free, self.cols + 2)
    }

    /// Whether cell `i` (row-major, unpadded) is passable.
    pub fn passable(&self, i: usize) -> bool {
        i < self.rows * self.cols
            && self.free[(i / self.cols + 1) * (self.cols + 2) + i % self.cols + 1]
    }

    /// The straight scan from `(r, c)` in direction `dir`: where it stops (a
    /// blocked cell, possibly the border at -1 or `rows`/`cols`, or a jump
    /// point) as the row or column along the move, and whether it is a jump point.
    #[inline(always)]
    pub(crate) fn scan(&self, r: usize, c: usize, dir: usize) -> (isize, bool) {
        let (rows, cols) = (self.rows as isize, self.cols as isize);
        let plane = &self.planes[dir];
        let (q, jump_point) = match dir {
            EAST => plane.scan(r, c),
            WEST => plane.scan(r, self.cols - 1 - c),
            SOUTH => plane.scan(c, r),
            _ => plane.scan(c, self.rows - 1 - r),
        };
        let q = q as isize;
        let along = match dir {
            EAST | SOUTH => q,
            WEST => cols - 1 - q,
            _ => rows - 1 - q,
        };
        (along, jump_point)
    }

    /// Line of sight between the centres of cells `a` and `b` by the rule of
    /// [`super::los`] (the segment touches no blocked cell's closed square),
    /// exact in integers: along the segment's major axis, the cells it touches
    /// in each line form one run, checked a word at a time. `false` when an end
    /// is off the grid.
    pub fn line_of_sight(&self, a: Pos, b: Pos) -> bool {
        if a.0 >= self.rows || b.0 >= self.rows || a.1 >= self.cols || b.1 >= self.cols {
            return false;
        }
        let (ar, ac) = (a.0.abs_diff(b.0), a.1.abs_diff(b.1));
        if !self.blocked_sums.is_empty() {
            return self.sight_by_boxes(a, b);
        }
        if ac >= ar {
            // Shallow: one run of columns per row, on the row plane.
            runs_free(ar, ac, |j, m_lo, m_hi| {
                let r = if b.0 >= a.0 { a.0 + j } else { a.0 - j };
                let (lo, hi) = if b.1 >= a.1 {
                    (a.1 + m_lo, a.1 + m_hi)
                } else {
                    (a.1 - m_hi, a.1 - m_lo)
                };
                self.planes[EAST].run_free(r, lo, hi)
            })
        } else {
            // Steep: one run of rows per column, on the column plane.
            runs_free(ac, ar, |j, m_lo, m_hi| {
                let c = if b.1 >= a.1 { a.1 + j } else { a.1 - j };
                let (lo, hi) = if b.0 >= a.0 {
                    (a.0 + m_lo, a.0 + m_hi)
                } else {
                    (a.0 - m_hi, a.0 - m_lo)
                };
                self.planes[SOUTH].run_free(c, lo, hi)
            })
        }
    }
}

impl BitGrid {
    /// [`BitGrid::line_of_sight`] with the summed-area table: the lines of the
    /// segment are taken in halves, and a group of lines whose bounding box of
    /// touched cells holds no blocked cell is accepted at once; only groups of
    /// a few lines next to an obstacle are checked run by run. Same answer.
    fn sight_by_boxes(&self, a: Pos, b: Pos) -> bool {
        let (ar, ac) = (a.0.abs_diff(b.0), a.1.abs_diff(b.1));
        let (shallow, minor, major) = if ac >= ar {
            (true, ar, ac)
        } else {
            (false, ac, ar)
        };
        // Along the minor axis (lines) and the major axis (cells in a line),
        // from `a` towards `b`, as absolute rows and columns.
        let (line0, along0, line_up, along_up) = if shallow {
            (a.0, a.1, b.0 >= a.0, b.1 >= a.1)
        } else {
            (a.1, a.0, b.1 >= a.1, b.0 >= a.0)
        };
        let abs = |base: usize, up: bool, lo: usize, hi: usize| {
            if up {
                (base + lo, base + hi)
            } else {
                (base - hi, base - lo)
            }
        };
        let span = Span { minor, major };
        // The box of lines j0..=j1 in rows and columns.
        let box_free = |j0: usize, j1: usize| {
            let (l0, l1) = abs(line0, line_up, j0, j1);
            let (m0, m1) = abs(along0, along_up, span.lo(j0), span.hi(j1));
            if shallow {
                self.box_free(l0, l1, m0, m1)
            } else {
                self.box_free(m0, m1, l0, l1)
            }
        };
        let run_free = |j: usize| {
            let l = if line_up { line0 + j } else { line0 - j };
            let (m0, m1) = abs(along0, along_up, span.lo(j), span.hi(j));
            let plane = if shallow { EAST } else { SOUTH };
            self.planes[plane].run_free(l, m0, m1)
        };
        // Depth-first over the dyadic groups of lines [k 2^l, (k + 1) 2^l),
        // the whole segment first: a group is split only when its box holds a
        // blocked cell; groups of up to 4 lines are then checked run by run.
        // The walk needs no stack: the next group is the right sibling of the
        // nearest left-child ancestor.
        let top = (usize::BITS - minor.leading_zeros()) as usize;
        let (mut l, mut k) = (top, 0usize);
        loop {
            let j0 = k << l;
            if j0 <= minor {
                let j1 = (((k + 1) << l) - 1).min(minor);
                if !box_free(j0, j1) {
                    if l > 2 {
                        l -= 1;
                        k *= 2;
                        continue;
                    }
                    if !(j0..=j1).all(run_free) {
                        return false;
                    }
                }
            }
            while k & 1 == 1 {
                k >>= 1;
                l += 1;
            }
            if l >= top {
                break;
            }
            k += 1;
        }
        true
    }
}

/// The cells a segment touches along line `j` of its `minor + 1` lines, as
/// offsets along the major axis (the closed forms behind [`runs_free`]).
#[derive(Clone, Copy)]
struct Span {
    minor: usize,
    major: usize,
}

impl Span {
    /// The first offset line `j` touches.
    #[inline(always)]
    fn lo(self, j: usize) -> usize {
        if j == 0 || self.minor == 0 {
            0
        } else {
            ((2 * j - 1) * self.major + self.minor - 1) / (2 * self.minor)
        }
    }

    /// The last offset line `j` touches.
    #[inline(always)]
    fn hi(self, j: usize) -> usize {
        if j >= self.minor {
            self.major
        } else {
            ((2 * j + 1) * self.major + self.minor) / (2 * self.minor)
        }
    }
}

/// The runs a segment with `minor` steps across lines and `major >= minor`
/// along them touches: for line `j` (0..=minor from the start), the offsets
/// `m_lo..=m_hi` along the line. Line `j` holds the segment for minor
/// coordinates in `[j - 1/2, j + 1/2]` (clipped to `[0, minor]`), where its
/// major coordinate runs over `[(2j - 1) major / 2 minor, (2j + 1) major / 2 minor]`;
/// a cell `m` is touched when its closed interval `[m - 1/2, m + 1/2]` meets
/// that range. Stops at the first run `free` rejects.
#[inline(always)]
fn runs_free(
    minor: usize,
    major: usize,
    mut free: impl FnMut(usize, usize, usize) -> bool,
) -> bool {
    if minor == 0 {
        return free(0, 0, major);
    }
    // m_hi(j) = floor(((2j + 1) major + minor) / 2 minor) for j < minor, and
    // m_lo(j) = ceil(((2j - 1) major - minor) / 2 minor)
    //         = floor(((2j - 1) major + minor - 1) / 2 minor) for j >= 1:
    // both numerators grow by 2 major per line, so quotient and remainder are
    // carried along instead of dividing per line.
    let d = 2 * minor;
    let (step_q, step_r) = ((2 * major) / d, (2 * major) % d);
    let (mut hi_q, mut hi_r) = ((major + minor) / d, (major + minor) % d);
    let (mut lo_q, mut lo_r) = ((major + minor - 1) / d, (major + minor - 1) % d);
    if !free(0, 0, hi_q) {
        return false;
    }
    for j in 1..=minor {
        hi_q += step_q;
        hi_r += step_r;
        if hi_r >= d {
            hi_q += 1;
            hi_r -= d;
        }
        let m_hi = if j == minor { major } else { hi_q };
        if !free(j, lo_q, m_hi) {
            return false;
        }
        lo_q += step_q;
        lo_r += step_r;
        if lo_r >= d {
            lo_q += 1;
            lo_r -= d;
        }
    }
    true
}

/// `cells` random cells, each blocked with probability `density`, from a
/// xorshift `seed` (advanced): the tests' random grids.
#[cfg(test)]
pub(crate) fn random_mask(cells: usize, seed: &mut u64, density: f64) -> Vec<bool> {
    (0..cells)
        .map(|_| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            (*seed % 1000) as f64 >= density * 1000.0
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::los::line_of_sight;

    #[test]
    fn runs_agree_with_the_cell_walk_on_every_pair() {
        // Small grids of several densities, every pair of cells both ways:
        // the word-run check and the cell-by-cell walk of `los` agree.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for (rows, cols, density) in [
            (7, 9, 0.2),
            (9, 7, 0.35),
            (5, 70, 0.1),
            (70, 4, 0.1),
            (1, 66, 0.05),
            (23, 26, 0.04),
        ] {
            let passable = random_mask(rows * cols, &mut seed, density);
            let grid = BitGrid::new(rows, cols, &passable);
            let boxed = grid.clone().with_sight();
            let free = |r: usize, c: usize| passable[r * cols + c];
            for a in 0..rows * cols {
                for b in 0..rows * cols {
                    let (pa, pb) = ((a / cols, a % cols), (b / cols, b % cols));
                    let exact = line_of_sight(free, pa, pb);
                    assert_eq!(
                        grid.line_of_sight(pa, pb),
                        exact,
                        "{rows}x{cols}: {pa:?} -> {pb:?}"
                    );
                    assert_eq!(
                        boxed.line_of_sight(pa, pb),
                        exact,
                        "boxes, {rows}x{cols}: {pa:?} -> {pb:?}"
                    );
                }
            }
        }
    }
}
