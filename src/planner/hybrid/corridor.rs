//! The corridor A* searches: TOM's dense blocks, dilated; and what a search
//! inside it proves about the whole map.

use super::Leg;
use crate::planner::astar::SearchState;
use crate::planner::grid::{Corners, Grid};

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
pub fn seed(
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

/// A lower bound on the cost of any path from `leg.from` to `leg.to` on the
/// whole map `full` that leaves the corridor, after A* in the `corridor`
/// (a grid of some of `full`'s cells, with their costs) found a path of cost `found` and left its
/// memory in `state`.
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
/// is optimal on the whole map.
pub fn exit_bound(full: &Grid, corridor: &Grid, state: &SearchState, leg: Leg) -> f64 {
    let heuristic = full.heuristic();
    let least = full.least_cost();
    let cols = full.cols();
    let goal = leg.to;
    let inside = corridor.passable();
    if corridor.least_cost() > least {
        // A* in the corridor scaled its heuristic by the corridor's least
        // cost, which the cheaper cells outside undercut: the argument for
        // the cells it did not close fails. The heuristic from the start on
        // the whole map is still a bound.
        let from = leg.from;
        return heuristic.estimate(from.0.abs_diff(goal.0), from.1.abs_diff(goal.1)) * least;
    }
    let mut bound = f64::INFINITY;
    // Without corner cutting a diagonal step between two corridor cells is
    // illegal in the corridor when a cell beside it lies outside, though the
    // map allows it: such a step leaves the corridor's graph as surely as a
    // step onto an outside cell, so it counts as a way out.
    let no_cut = full.corners() == Corners::NoCut;
    for u in state.closed() {
        let g = state.g(u);
        let (ur, uc) = (u / cols, u % cols);
        full.moves().for_each(full.passable(), u, |x, length| {
            let (xr, xc) = (x / cols, x % cols);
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
    bound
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
}
