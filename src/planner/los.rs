//! Line of sight between cell centres, exact in integer arithmetic.
//!
//! The rule: the straight segment between the centres of two cells is in line
//! of sight when it touches no blocked cell's square, the square's edges and
//! corners included. A segment through a lattice point (a corner shared by four
//! cells) therefore needs both cells beside that corner free, as a diagonal step
//! without corner cutting does: every legal 8-connected no-cut step is in line of
//! sight, so an any-angle path through such steps is never longer than the grid's.
//!
//! ```
//! use tomstar::planner::los::line_of_sight;
//!
//! // 3x3, the centre blocked: the corner-to-corner diagonal passes through it.
//! let free = |r: usize, c: usize| (r, c) != (1, 1);
//! assert!(!line_of_sight(free, (0, 0), (2, 2)));
//! assert!(line_of_sight(free, (0, 0), (0, 2)));
//! // (0, 0) -> (1, 2) meets the row boundary at column 1's centre: it touches
//! // the edge of (1, 1), which is blocked.
//! assert!(!line_of_sight(free, (0, 0), (1, 2)));
//! ```

use crate::map::Pos;

/// Whether the segment from the centre of `a` to the centre of `b` touches only
/// free cells (`free(row, col)`, asked only for cells inside the bounding box of
/// `a` and `b`, both included). Walks the cells the segment passes in order,
/// comparing the crossing times of column and row boundaries as integers.
#[inline]
pub fn line_of_sight(free: impl Fn(usize, usize) -> bool, a: Pos, b: Pos) -> bool {
    first_blocked(free, a, b).is_none()
}

/// The first blocked cell the segment from the centre of `a` to the centre of
/// `b` touches, walking from `a` (`None`: in line of sight; by the rule of
/// [`line_of_sight`]). Of two cells beside a lattice point the segment passes
/// through, the one across the row boundary is named first.
#[inline]
pub fn first_blocked(free: impl Fn(usize, usize) -> bool, a: Pos, b: Pos) -> Option<Pos> {
    let (mut r, mut c) = (a.0 as isize, a.1 as isize);
    let (dr, dc) = (b.0 as isize - r, b.1 as isize - c);
    let (sr, sc) = (dr.signum(), dc.signum());
    let (ar, ac) = (dr.abs(), dc.abs());
    let at = |r: isize, c: isize| free(r as usize, c as usize);
    if !at(r, c) {
        return Some(a);
    }
    // The i-th column boundary is crossed at t = (2i + 1) / (2 ac), the j-th
    // row boundary at t = (2j + 1) / (2 ar): compare (2i + 1) ar with (2j + 1) ac.
    let (mut i, mut j) = (0, 0);
    while i < ac || j < ar {
        let col_t = (2 * i + 1) * ar;
        let row_t = (2 * j + 1) * ac;
        if j >= ar || (i < ac && col_t < row_t) {
            c += sc;
            i += 1;
        } else if i >= ac || row_t < col_t {
            r += sr;
            j += 1;
        } else {
            // Through a corner: the segment touches all four cells around it.
            if !at(r + sr, c) {
                return Some(((r + sr) as usize, c as usize));
            }
            if !at(r, c + sc) {
                return Some((r as usize, (c + sc) as usize));
            }
            r += sr;
            c += sc;
            i += 1;
            j += 1;
        }
        if !at(r, c) {
            return Some((r as usize, c as usize));
        }
    }
    None
}

/// The Euclidean distance between two cell centres.
#[inline(always)]
pub fn distance(a: Pos, b: Pos) -> f64 {
    let (dr, dc) = (a.0.abs_diff(b.0) as f64, a.1.abs_diff(b.1) as f64);
    (dr * dr + dc * dc).sqrt()
}

/// The length of a polyline through cell centres.
pub fn polyline_length(points: &[Pos]) -> f64 {
    points.windows(2).map(|w| distance(w[0], w[1])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free_of<'a>(rows: &'a [&'a str]) -> impl Fn(usize, usize) -> bool + 'a {
        move |r, c| rows[r].as_bytes()[c] == b'.'
    }

    #[test]
    fn straight_and_diagonal_steps() {
        let m = ["..", ".."];
        assert!(line_of_sight(free_of(&m), (0, 0), (1, 1)));
        // A diagonal step past one blocked side cell touches its corner.
        let m = [".@", ".."];
        assert!(!line_of_sight(free_of(&m), (0, 0), (1, 1)));
        assert!(!line_of_sight(free_of(&m), (1, 1), (0, 0)));
        assert!(line_of_sight(free_of(&m), (0, 0), (1, 0)));
    }

    #[test]
    fn a_shallow_line_crosses_the_cells_it_passes() {
        // (0,0) -> (1,4): crosses the row boundary at t = 1/2, column 2's middle.
        let m = [".....", ".....", "....."];
        assert!(line_of_sight(free_of(&m), (0, 0), (1, 4)));
        let m = ["..@..", ".....", "....."];
        assert!(!line_of_sight(free_of(&m), (0, 0), (1, 4)));
        let m = [".....", "..@..", "....."];
        assert!(!line_of_sight(free_of(&m), (0, 0), (1, 4)));
        // Cells the line does not touch may be blocked.
        let m = ["...@.", "@....", "....."];
        assert!(line_of_sight(free_of(&m), (0, 0), (1, 4)));
    }

    #[test]
    fn lengths() {
        assert_eq!(distance((0, 0), (3, 4)), 5.0);
        assert_eq!(polyline_length(&[(0, 0), (3, 4), (3, 0)]), 9.0);
    }
}
