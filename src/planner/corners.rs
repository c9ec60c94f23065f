//! The obstacles' convex corners and the shortest ways between them: the
//! visibility graph behind Theta*'s estimate of the distance still to go
//! ([`super::goal_estimate`]).
//!
//! Why: with the straight-line distance to the goal as its estimate, Theta*
//! expands nearly every cell whose straight line to the goal crosses a wall,
//! although the way round is far longer (on the study's case 2, 7,060 of the
//! 120x120 grid's cells). The length of the shortest way round the walls is a
//! far better estimate, and it is never too high when it is measured in a
//! model that allows at least every path Theta* can take:
//!
//! - cells are closed unit squares, and outside the grid is blocked;
//! - a path may touch a blocked square's edges and corners but not enter its
//!   interior, nor run between two blocked squares along their common edge.
//!
//! Theta*'s segments touch no blocked square at all, so each of its paths is a
//! path of this model. In this model, as among any polygons, a shortest path
//! bends only at convex corners of the obstacles (grid points with exactly one
//! of their four cells blocked, or two diagonal ones), and each of its
//! segments between two corners is tangent to the obstacles at both ends (its
//! line does not cut into either corner's blocked square). This module finds
//! those corners and the tangent segments between them that are clear, once
//! per map; [`CornerGraph::to_goal`] then gives every corner's distance to a
//! goal by Dijkstra's algorithm, once per leg.
//!
//! Points are in doubled coordinates, so that every corner and cell centre has
//! integer coordinates and every test is exact: the corner at grid point
//! `(i, j)` (the top-left corner of cell `(i, j)`) is `(2i, 2j)`, the centre of
//! cell `(r, c)` is `(2r + 1, 2c + 1)`, and lengths are half the doubled ones.
//!
//! ```
//! use tomstar::planner::corners::{Cells, CornerGraph};
//!
//! /// 5x5 with one blocked cell in the middle.
//! struct OneBlock;
//! impl Cells for OneBlock {
//!     fn size(&self) -> (usize, usize) {
//!         (5, 5)
//!     }
//!     fn blocked(&self, r: isize, c: isize) -> bool {
//!         (r, c) == (2, 2) || r < 0 || c < 0 || r > 4 || c > 4
//!     }
//!     fn box_free(&self, r0: usize, r1: usize, c0: usize, c1: usize) -> bool {
//!         !(r0..=r1).contains(&2) || !(c0..=c1).contains(&2)
//!     }
//! }
//! let graph = CornerGraph::new(&OneBlock, 64).unwrap();
//! assert_eq!(graph.len(), 4);
//! // From every corner to the goal (4, 2), the cell below the block.
//! let mut dist = Vec::new();
//! graph.to_goal((4, 2), &OneBlock, &mut dist);
//! // The two lower corners see it; the upper ones go round a lower one.
//! let mut d: Vec<f64> = dist.clone();
//! d.sort_by(f64::total_cmp);
//! let low = (0.5f64 * 0.5 + 1.5 * 1.5).sqrt();
//! assert!((d[0] - low).abs() < 1e-12 && (d[1] - low).abs() < 1e-12);
//! assert!((d[3] - (1.0 + low)).abs() < 1e-12);
//! ```

use crate::map::Pos;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A point in doubled coordinates: `(row, column)`.
pub type Point = (i64, i64);

/// The doubled coordinates of a cell's centre.
#[inline(always)]
pub fn centre(p: Pos) -> Point {
    (2 * p.0 as i64 + 1, 2 * p.1 as i64 + 1)
}

/// The length between two points in doubled coordinates, in cells.
#[inline(always)]
pub fn length(a: Point, b: Point) -> f64 {
    let (dy, dx) = ((a.0 - b.0) as f64, (a.1 - b.1) as f64);
    0.5 * (dy * dy + dx * dx).sqrt()
}

/// A grid as the corner graph reads it.
pub trait Cells {
    /// Rows and columns.
    fn size(&self) -> (usize, usize);
    /// Whether cell `(r, c)` is blocked, for `-1..=rows`, `-1..=cols`: the
    /// ring outside the grid reads as blocked.
    fn blocked(&self, r: isize, c: isize) -> bool;
    /// Whether the box of cells of rows `r0..=r1`, columns `c0..=c1` (inside
    /// the grid) has no blocked cell.
    fn box_free(&self, r0: usize, r1: usize, c0: usize, c1: usize) -> bool;
    /// Cells `(r, c..c + 64)` as bits (bit `k`: `blocked(r, c + k)`), for
    /// `r` in `-1..=rows` and `c >= -1`; cells past the ring may read as
    /// anything. A grid stored as bits answers a word at a time.
    fn blocked_run(&self, r: isize, c: isize) -> u64 {
        let (_, cols) = self.size();
        (0..64).fold(0, |word, k| {
            let at = c + k as isize;
            word | (u64::from(at > cols as isize || self.blocked(r, at)) << k)
        })
    }
}

/// The convex corners of a map's obstacles and the clear tangent segments
/// between them; see the module documentation.
#[derive(Debug, Clone)]
pub struct CornerGraph {
    /// Each corner, in doubled coordinates.
    points: Vec<Point>,
    /// Each corner's side: a segment with direction `(dy, dx)` is tangent at
    /// the corner when `dy * dx * side <= 0` (+1: the blocked square is
    /// above-left or below-right of the corner, or both: a pinch; -1:
    /// above-right or below-left).
    side: Vec<i8>,
    /// The segments from corner `k`: `to[first[k]..first[k + 1]]`, with their
    /// lengths in `len`.
    first: Vec<u32>,
    to: Vec<u32>,
    len: Vec<f64>,
}

impl CornerGraph {
    /// The graph of `cells`. `None` when the obstacles have more than
    /// `max_corners` corners: the graph grows with their square, and on maps of
    /// many small obstacles the estimate gains little over the straight line.
    pub fn new(cells: &impl Cells, max_corners: usize) -> Option<CornerGraph> {
        let (rows, cols) = cells.size();
        let (mut points, mut side) = (Vec::new(), Vec::new());
        // 64 grid points (i, j..j + 64) at a time, from the four runs of cells
        // around them: up-left, up, down-left, down.
        for i in 0..=rows as isize {
            for j in (0..=cols as isize).step_by(64) {
                let (ul, u) = (cells.blocked_run(i - 1, j - 1), cells.blocked_run(i - 1, j));
                let (dl, d) = (cells.blocked_run(i, j - 1), cells.blocked_run(i, j));
                let two = (ul & u) | (ul & dl) | (ul & d) | (u & dl) | (u & d) | (dl & d);
                let one = (ul | u | dl | d) & !two;
                // Exactly one blocked, or the two diagonal ones (a pinch).
                let plus = (one & (ul | d)) | (ul & d & !u & !dl);
                let minus = (one & (u | dl)) | (u & dl & !ul & !d);
                let inside = cols as isize - j + 1;
                let mask = if inside >= 64 {
                    u64::MAX
                } else {
                    (1u64 << inside) - 1
                };
                let mut any = (plus | minus) & mask;
                while any != 0 {
                    let k = any.trailing_zeros();
                    any &= any - 1;
                    if points.len() == max_corners {
                        return None;
                    }
                    points.push((2 * i as i64, 2 * (j + k as isize) as i64));
                    side.push(if plus >> k & 1 == 1 { 1 } else { -1 });
                }
            }
        }
        let k = points.len();
        let mut pairs: Vec<Vec<(u32, f64)>> = vec![Vec::new(); k];
        for a in 0..k {
            for b in a + 1..k {
                let (pa, pb) = (points[a], points[b]);
                // Only segments tangent at both ends can be on a shortest path.
                if tangent(side[a], pa, pb) && tangent(side[b], pa, pb) && clear(cells, pa, pb) {
                    let l = length(pa, pb);
                    pairs[a].push((b as u32, l));
                    pairs[b].push((a as u32, l));
                }
            }
        }
        let mut first = Vec::with_capacity(k + 1);
        let (mut to, mut len) = (Vec::new(), Vec::new());
        for out in pairs {
            first.push(to.len() as u32);
            for (b, l) in out {
                to.push(b);
                len.push(l);
            }
        }
        first.push(to.len() as u32);
        Some(CornerGraph {
            points,
            side,
            first,
            to,
            len,
        })
    }

    /// How many corners.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the obstacles have no corner (an open grid).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The corners, in doubled coordinates.
    pub fn points(&self) -> &[Point] {
        &self.points
    }

    /// Into `dist`, each corner's distance to the centre of cell `goal` in the
    /// model of the module documentation (infinite: none), by Dijkstra's
    /// algorithm from the corners that see the goal. `cells` as for
    /// [`CornerGraph::new`].
    pub fn to_goal(&self, goal: Pos, cells: &impl Cells, dist: &mut Vec<f64>) {
        let g = centre(goal);
        dist.clear();
        let mut open = BinaryHeap::new();
        for (k, &p) in self.points.iter().enumerate() {
            // The corner is where the way from a cell bends, so the way on
            // from it is tangent there; the goal needs no tangent.
            let d = if tangent(self.side[k], p, g) && clear(cells, p, g) {
                length(p, g)
            } else {
                f64::INFINITY
            };
            dist.push(d);
            if d.is_finite() {
                open.push(Reverse((d.to_bits(), k as u32)));
            }
        }
        while let Some(Reverse((bits, k))) = open.pop() {
            let (k, d) = (k as usize, f64::from_bits(bits));
            if d > dist[k] {
                continue;
            }
            let (lo, hi) = (self.first[k] as usize, self.first[k + 1] as usize);
            for (&n, &l) in self.to[lo..hi].iter().zip(&self.len[lo..hi]) {
                let nd = d + l;
                if nd < dist[n as usize] {
                    dist[n as usize] = nd;
                    open.push(Reverse((nd.to_bits(), n)));
                }
            }
        }
    }
}

/// Whether the segment between `a` and `b` is tangent at a corner with side
/// `side` (at either end): its line does not cut into the corner's blocked
/// square, `dy * dx * side <= 0`.
#[inline(always)]
fn tangent(side: i8, a: Point, b: Point) -> bool {
    (b.0 - a.0) * (b.1 - a.1) * i64::from(side) <= 0
}

/// Whether the grid point with these four cells around it (blocked: `true`)
/// is a convex corner (`Some`), and its side: a segment with direction `(dy, dx)` is
/// tangent there when `dy * dx * side <= 0`. +1: the blocked square is
/// above-left or below-right of the point (or both: a pinch); -1: above-right
/// or below-left. The rule [`CornerGraph::new`] applies a word at a time,
/// cell by cell: for tests.
#[cfg(test)]
fn corner_side(up_left: bool, up: bool, down_left: bool, down: bool) -> Option<i8> {
    match (up_left, up, down_left, down) {
        (true, false, false, false) | (false, false, false, true) | (true, false, false, true) => {
            Some(1)
        }
        (false, true, false, false) | (false, false, true, false) | (false, true, true, false) => {
            Some(-1)
        }
        _ => None,
    }
}

/// Whether the segment between two points (doubled coordinates, inside the
/// grid's rectangle) is clear in the model of the module documentation:
/// it enters no blocked square's interior and runs along no edge between two
/// blocked squares.
///
/// Along its minor axis the segment crosses lines of cells (rows when it is
/// shallow); in each it crosses one run of cells, and the runs of a group of
/// lines lie in one box. Groups whose box holds no blocked cell are accepted
/// at once (halving from the whole segment), so a clear segment in open space
/// costs a few box queries; a single line's box is exactly its run.
pub fn clear(cells: &impl Cells, a: Point, b: Point) -> bool {
    let (vy, vx) = (b.0 - a.0, b.1 - a.1);
    if vy == 0 || vx == 0 {
        return clear_along_axis(cells, a, b);
    }
    // Minor axis m, major axis M.
    let shallow = vx.abs() >= vy.abs();
    let (am, a_major, vm, v_major) = if shallow {
        (a.0, a.1, vy, vx)
    } else {
        (a.1, a.0, vx, vy)
    };
    let (m_lo, m_hi) = (am.min(am + vm), am.max(am + vm));
    let line = Line {
        am,
        a_major,
        vm,
        v_major,
        m_lo,
        m_hi,
    };
    // The lines of cells the segment crosses with positive length.
    let (first, last) = (m_lo.div_euclid(2), (m_hi + 1).div_euclid(2) - 1);
    line.group_clear(cells, shallow, first, last)
}

/// A segment in minor/major coordinates, for [`clear`].
struct Line {
    am: i64,
    a_major: i64,
    vm: i64,
    v_major: i64,
    m_lo: i64,
    m_hi: i64,
}

impl Line {
    /// The cells along the major axis that lines `l0..=l1` cross: the box's
    /// major range, empty when they cross none with positive length.
    fn span(&self, l0: i64, l1: i64) -> Option<(i64, i64)> {
        let (m0, m1) = ((2 * l0).max(self.m_lo), (2 * l1 + 2).min(self.m_hi));
        if m0 >= m1 {
            return None;
        }
        // The major coordinate at minor m is (a_M vm + (m - am) v_M) / vm;
        // with a positive denominator.
        let at = |m: i64| {
            let (n, d) = (
                self.a_major * self.vm + (m - self.am) * self.v_major,
                self.vm,
            );
            if d < 0 { (-n, -d) } else { (n, d) }
        };
        let (n0, d) = at(m0);
        let (n1, _) = at(m1);
        let (lo, hi) = (n0.min(n1), n0.max(n1));
        // Cells c with (2c, 2c + 2) meeting (lo / d, hi / d).
        let c0 = lo.div_euclid(2 * d);
        let c1 = -(-hi).div_euclid(2 * d) - 1;
        (c0 <= c1).then_some((c0, c1))
    }

    fn group_clear(&self, cells: &impl Cells, shallow: bool, l0: i64, l1: i64) -> bool {
        if l0 > l1 {
            return true;
        }
        let Some((c0, c1)) = self.span(l0, l1) else {
            return true;
        };
        let free = if shallow {
            cells.box_free(l0 as usize, l1 as usize, c0 as usize, c1 as usize)
        } else {
            cells.box_free(c0 as usize, c1 as usize, l0 as usize, l1 as usize)
        };
        if free {
            return true;
        }
        if l0 == l1 {
            // One line: its box is exactly the cells it crosses.
            return false;
        }
        let mid = l0 + (l1 - l0) / 2;
        self.group_clear(cells, shallow, l0, mid) && self.group_clear(cells, shallow, mid + 1, l1)
    }
}

/// [`clear`] for a segment along a row or a column: the cells of each unit it
/// passes, or, on a grid line, the two beside it (blocked when both are).
fn clear_along_axis(cells: &impl Cells, a: Point, b: Point) -> bool {
    let (vy, vx) = (b.0 - a.0, b.1 - a.1);
    if vy == 0 && vx == 0 {
        return true;
    }
    let (fixed, from, to, across) = if vy == 0 {
        (a.0, a.1.min(b.1), a.1.max(b.1), false)
    } else {
        (a.1, a.0.min(b.0), a.0.max(b.0), true)
    };
    let at = |line: isize, along: isize| {
        if across {
            cells.blocked(along, line)
        } else {
            cells.blocked(line, along)
        }
    };
    let (lo, hi) = (from.div_euclid(2) as isize, (to + 1).div_euclid(2) as isize);
    (lo..hi).all(|along| {
        if fixed % 2 == 0 {
            let line = (fixed / 2) as isize;
            !(at(line - 1, along) && at(line, along))
        } else {
            !at(((fixed - 1) / 2) as isize, along)
        }
    })
}

/// [`clear`] the slow way, for tests: walks the cells whose interior the
/// segment crosses, comparing the crossing times of row and column lines as
/// integers; through a grid point it goes straight on to the diagonal cell (it
/// only touches the two beside it). Along a row or a column both are
/// [`clear_along_axis`], which the tests check by hand.
#[cfg(test)]
fn clear_by_walk(cells: &impl Cells, a: Point, b: Point) -> bool {
    let (vy, vx) = (b.0 - a.0, b.1 - a.1);
    if vy == 0 || vx == 0 {
        return clear_along_axis(cells, a, b);
    }
    let (sy, sx) = (vy.signum(), vx.signum());
    let cell = |y: i64, s: i64| (2 * y + s).div_euclid(4) as isize;
    let (ay, ax) = (vy.abs(), vx.abs());
    let (mut r, mut c) = (cell(a.0, sy), cell(a.1, sx));
    loop {
        if cells.blocked(r, c) {
            return false;
        }
        // The next row and column lines, and the times to reach them scaled
        // by ay * ax (1 is the end of the segment).
        let next_y = 2 * (r as i64 + i64::from(sy > 0));
        let next_x = 2 * (c as i64 + i64::from(sx > 0));
        let ty = (next_y - a.0).abs() * ax;
        let tx = (next_x - a.1).abs() * ay;
        let end = ay * ax;
        if ty >= end && tx >= end {
            return true;
        }
        if ty < tx {
            r += sy as isize;
        } else if tx < ty {
            c += sx as isize;
        } else {
            r += sy as isize;
            c += sx as isize;
        }
    }
}

/// Whether the segment between two points (doubled coordinates) touches the
/// closed box of cells of rows `r0..=r1`, columns `c0..=c1`: for a single
/// cell, the rule of Theta*'s line of sight ([`super::los`]), exact in
/// integers.
#[inline]
pub fn touches_box(a: Point, b: Point, (r0, r1, c0, c1): (usize, usize, usize, usize)) -> bool {
    let (y0, x0) = (2 * r0 as i64, 2 * c0 as i64);
    let (y1, x1) = (2 * r1 as i64 + 2, 2 * c1 as i64 + 2);
    if a.0.max(b.0) < y0 || a.0.min(b.0) > y1 || a.1.max(b.1) < x0 || a.1.min(b.1) > x1 {
        return false;
    }
    // Within the box's bounds: it touches unless all four corners are
    // strictly on one side of its line.
    let (vy, vx) = (b.0 - a.0, b.1 - a.1);
    let side = |y: i64, x: i64| (vy * (x - a.1) - vx * (y - a.0)).signum();
    let s = [side(y0, x0), side(y0, x1), side(y1, x0), side(y1, x1)];
    !(s.iter().all(|&v| v > 0) || s.iter().all(|&v| v < 0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A picture (`@` blocked) as [`Cells`].
    #[derive(Clone, Copy)]
    struct Picture<'a>(&'a [&'a str]);

    impl Cells for Picture<'_> {
        fn size(&self) -> (usize, usize) {
            (self.0.len(), self.0[0].len())
        }
        fn blocked(&self, r: isize, c: isize) -> bool {
            let (rows, cols) = self.size();
            r < 0
                || c < 0
                || r as usize >= rows
                || c as usize >= cols
                || self.0[r as usize].as_bytes()[c as usize] == b'@'
        }
        fn box_free(&self, r0: usize, r1: usize, c0: usize, c1: usize) -> bool {
            (r0..=r1).all(|r| (c0..=c1).all(|c| !self.blocked(r as isize, c as isize)))
        }
    }

    fn picture<'a>(rows: &'a [&'a str]) -> Picture<'a> {
        Picture(rows)
    }

    #[test]
    fn corners_are_the_convex_ones_with_their_sides() {
        // A 2x2 block: four convex corners, none on its edges or inside.
        let m = ["......", "..@@..", "..@@..", "......"];
        let g = CornerGraph::new(&picture(&m), 64).unwrap_or_else(|| unreachable!());
        assert_eq!(g.points(), &[(2, 4), (2, 8), (6, 4), (6, 8)]);
        // Top-left corner: the block is below-right of it (side +1); edges and
        // inner points are no corners.
        assert_eq!(corner_side(false, false, false, true), Some(1));
        assert_eq!(corner_side(false, false, true, false), Some(-1));
        assert_eq!(corner_side(false, false, true, true), None);
        assert_eq!(corner_side(true, true, true, false), None);
        // Two blocks meeting at a point: a pinch, counted once.
        let m = ["....", ".@..", "..@.", "...."];
        let g = CornerGraph::new(&picture(&m), 64).unwrap_or_else(|| unreachable!());
        assert!(g.points().contains(&(4, 4)));
        assert_eq!(g.len(), 7);
        // Too many corners: no graph.
        assert!(CornerGraph::new(&picture(&m), 6).is_none());
    }

    #[test]
    fn segments_may_touch_but_not_enter() {
        let m = ["....", ".@..", "....", "...."];
        let b = picture(&m);
        // Along the block's top edge, and along its left edge.
        assert!(clear(&b, (2, 0), (2, 8)));
        assert!(clear(&b, (0, 2), (8, 2)));
        // Through its middle, and corner to corner across it.
        assert!(!clear(&b, (3, 0), (3, 8)));
        assert!(!clear(&b, (2, 2), (4, 4)));
        // Grazing its top-right corner on a diagonal.
        assert!(clear(&b, (0, 2), (4, 6)));
        // Between two blocked squares along their common edge: inside.
        let m = ["....", ".@@.", "...."];
        assert!(!clear(&picture(&m), (2, 4), (4, 4)));
        assert!(clear(&picture(&m), (2, 2), (2, 6)));
        // Out of the grid is blocked: along the border line is allowed.
        assert!(clear(&picture(&m), (0, 0), (0, 8)));
    }

    #[test]
    fn corners_a_word_at_a_time_are_the_corners_point_by_point() {
        use crate::planner::bitgrid::BitGrid;
        // 70 columns: two words a row, the second one short.
        let rows: Vec<String> = (0..9)
            .map(|r| {
                (0..70)
                    .map(|c| {
                        if (r * 7 + c * 3) % 11 < 3 || (r == 4 && c > 60) {
                            '@'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let m: Vec<&str> = rows.iter().map(|r| r.as_str()).collect();
        let b = picture(&m);
        let (mut expected, mut sides) = (Vec::new(), Vec::new());
        for i in 0..=9isize {
            for j in 0..=70isize {
                let q = [
                    b.blocked(i - 1, j - 1),
                    b.blocked(i - 1, j),
                    b.blocked(i, j - 1),
                    b.blocked(i, j),
                ];
                if let Some(side) = corner_side(q[0], q[1], q[2], q[3]) {
                    expected.push((2 * i as i64, 2 * j as i64));
                    sides.push(side);
                }
            }
        }
        let by_cells = CornerGraph::new(&b, 10_000).unwrap_or_else(|| unreachable!());
        assert_eq!(by_cells.points(), &expected[..]);
        let free: Vec<bool> = m
            .iter()
            .flat_map(|r| r.bytes().map(|c| c == b'.'))
            .collect();
        let bits = BitGrid::new(9, 70, &free).with_sight();
        let by_words = CornerGraph::new(&bits, 10_000).unwrap_or_else(|| unreachable!());
        assert_eq!(by_words.points(), &expected[..]);
        assert_eq!(by_words.side, sides);
        assert_eq!(by_words.to, by_cells.to);
    }

    #[test]
    fn the_quick_test_agrees_with_the_walk() {
        // Every pair of corners and centres of a cluttered 7x9 grid.
        let m = [
            ".........",
            ".@@..@...",
            ".@@...@..",
            "....@....",
            "@......@@",
            "...@@....",
            ".......@.",
        ];
        let b = picture(&m);
        let points: Vec<Point> = (0..=14)
            .flat_map(|y| (0..=18).map(move |x| (y, x)))
            .filter(|&(y, x)| y % 2 == x % 2)
            .collect();
        for &p in &points {
            for &q in &points {
                assert_eq!(clear(&b, p, q), clear_by_walk(&b, p, q), "{p:?} {q:?}");
            }
        }
    }

    #[test]
    fn touching_a_square_is_the_line_of_sight_rule() {
        use crate::planner::los::line_of_sight;
        // Every pair of cell centres of a 6x6 grid against every single
        // blocked cell: touches_box() agrees with the walk of los; then a
        // box of six blocked cells against the six blocked.
        for cell in [(2usize, 3usize), (0, 0), (5, 1)] {
            let free = |r: usize, c: usize| (r, c) != cell;
            for a in 0..36 {
                for b in 0..36 {
                    let (pa, pb) = ((a / 6, a % 6), (b / 6, b % 6));
                    if pa == cell || pb == cell {
                        continue;
                    }
                    assert_eq!(
                        touches_box(centre(pa), centre(pb), (cell.0, cell.0, cell.1, cell.1)),
                        !line_of_sight(free, pa, pb),
                        "{pa:?} {pb:?} past {cell:?}"
                    );
                }
            }
        }
        let in_box = |r: usize, c: usize| (1..=2).contains(&r) && (2..=4).contains(&c);
        for a in 0..36 {
            for b in 0..36 {
                let (pa, pb) = ((a / 6, a % 6), (b / 6, b % 6));
                if in_box(pa.0, pa.1) || in_box(pb.0, pb.1) {
                    continue;
                }
                assert_eq!(
                    touches_box(centre(pa), centre(pb), (1, 2, 2, 4)),
                    !line_of_sight(|r, c| !in_box(r, c), pa, pb),
                    "{pa:?} {pb:?}"
                );
            }
        }
    }

    #[test]
    fn distances_go_round_the_obstacles() {
        // A wall with a gap at the right: from the left corner of the wall's
        // bottom to a goal above it, round the wall's right end.
        let m = [".....", ".....", "@@@@.", ".....", "....."];
        let b = picture(&m);
        let g = CornerGraph::new(&b, 64).unwrap_or_else(|| unreachable!());
        let mut dist = Vec::new();
        g.to_goal((0, 0), &b, &mut dist);
        let k = |p: Point| {
            g.points()
                .iter()
                .position(|&q| q == p)
                .unwrap_or(usize::MAX)
        };
        // The wall's right end, top and bottom corners (grid points (2, 4), (3, 4)).
        let top = length((4, 8), (1, 1));
        assert!((dist[k((4, 8))] - top).abs() < 1e-12);
        assert!((dist[k((6, 8))] - (1.0 + top)).abs() < 1e-12);
    }
}
