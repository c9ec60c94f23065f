//! Moves on the occupancy grid: connectivity, the diagonal (corner) rule and step costs.

use serde::{Deserialize, Serialize};

/// The cost of a diagonal step.
pub const SQRT2: f64 = std::f64::consts::SQRT_2;

/// Which neighbours a cell has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Connectivity {
    /// Up, down, left, right.
    Four,
    /// The four plus the diagonals (the study's choice).
    #[default]
    Eight,
}

/// When a diagonal step is allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Corners {
    /// The study's behaviour: a diagonal step only needs its target free, even
    /// between two obstacles.
    #[default]
    Cut,
    /// Both side cells must be free (MovingAI's rule; safe for a real robot).
    NoCut,
}

/// The moves of a grid as flat-index offsets, with their costs, precomputed once.
#[derive(Debug, Clone)]
pub struct Moves {
    /// Number of columns of the grid.
    pub cols: usize,
    /// Number of rows of the grid.
    pub rows: usize,
    /// The corner rule.
    pub corners: Corners,
    /// Whether diagonal moves exist (8-connected).
    pub eight: bool,
}

impl Moves {
    /// Moves for a grid of `rows x cols`.
    pub fn new(rows: usize, cols: usize, connectivity: Connectivity, corners: Corners) -> Moves {
        Moves {
            cols,
            rows,
            corners,
            eight: connectivity == Connectivity::Eight,
        }
    }

    /// Calls `f(neighbour, cost)` for every legal move from cell `i` on `passable`.
    #[inline(always)]
    pub fn for_each(&self, passable: &[bool], i: usize, mut f: impl FnMut(usize, f64)) {
        self.for_each_rc(passable, i, |n, _, _, cost| f(n, cost));
    }

    /// As [`Moves::for_each`], also giving the neighbour's row and column (so hot
    /// loops need no division per neighbour).
    #[inline(always)]
    pub fn for_each_rc(
        &self,
        passable: &[bool],
        i: usize,
        mut f: impl FnMut(usize, usize, usize, f64),
    ) {
        // Written out move by move: the straight neighbours' passability is
        // read once and reused by the corner rule, with no per-move bounds loop.
        let cols = self.cols;
        let (r, c) = (i / cols, i % cols);
        let (has_up, has_down, has_left, has_right) =
            (r > 0, r + 1 < self.rows, c > 0, c + 1 < cols);
        let up = has_up && passable[i - cols];
        let down = has_down && passable[i + cols];
        let left = has_left && passable[i - 1];
        let right = has_right && passable[i + 1];
        if up {
            f(i - cols, r - 1, c, 1.0);
        }
        if down {
            f(i + cols, r + 1, c, 1.0);
        }
        if left {
            f(i - 1, r, c - 1, 1.0);
        }
        if right {
            f(i + 1, r, c + 1, 1.0);
        }
        if !self.eight {
            return;
        }
        let cut = self.corners == Corners::Cut;
        if has_up && has_left && (cut || (up && left)) && passable[i - cols - 1] {
            f(i - cols - 1, r - 1, c - 1, SQRT2);
        }
        if has_up && has_right && (cut || (up && right)) && passable[i - cols + 1] {
            f(i - cols + 1, r - 1, c + 1, SQRT2);
        }
        if has_down && has_left && (cut || (down && left)) && passable[i + cols - 1] {
            f(i + cols - 1, r + 1, c - 1, SQRT2);
        }
        if has_down && has_right && (cut || (down && right)) && passable[i + cols + 1] {
            f(i + cols + 1, r + 1, c + 1, SQRT2);
        }
    }

    /// Whether one step from `a` to `b` is legal, and its cost.
    pub fn step_cost(&self, passable: &[bool], a: usize, b: usize) -> Option<f64> {
        let mut found = None;
        self.for_each(passable, a, |n, cost| {
            if n == b {
                found = Some(cost);
            }
        });
        found
    }
}

/// Length of a path of cells: 1 per straight step, sqrt 2 per diagonal step.
pub fn path_length(path: &[(usize, usize)]) -> f64 {
    path.windows(2)
        .map(|w| {
            let diagonal = w[0].0 != w[1].0 && w[0].1 != w[1].1;
            if diagonal { SQRT2 } else { 1.0 }
        })
        .sum()
}
