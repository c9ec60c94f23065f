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
    /// `(dr, dc, cost)` of each move; straight moves first.
    pub steps: Vec<(isize, isize, f64)>,
}

impl Moves {
    /// Moves for a grid of `rows x cols`.
    pub fn new(rows: usize, cols: usize, connectivity: Connectivity, corners: Corners) -> Moves {
        let mut steps = vec![(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0)];
        if connectivity == Connectivity::Eight {
            steps.extend([
                (-1, -1, SQRT2),
                (-1, 1, SQRT2),
                (1, -1, SQRT2),
                (1, 1, SQRT2),
            ]);
        }
        Moves {
            cols,
            rows,
            corners,
            steps,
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
    pub fn for_each_rc(&self, passable: &[bool], i: usize, mut f: impl FnMut(usize, usize, usize, f64)) {
        let (r, c) = ((i / self.cols) as isize, (i % self.cols) as isize);
        let (rows, cols) = (self.rows as isize, self.cols as isize);
        for &(dr, dc, cost) in &self.steps {
            let (nr, nc) = (r + dr, c + dc);
            if nr < 0 || nc < 0 || nr >= rows || nc >= cols {
                continue;
            }
            let n = (nr * cols + nc) as usize;
            if !passable[n] {
                continue;
            }
            if dr != 0
                && dc != 0
                && self.corners == Corners::NoCut
                && (!passable[(r * cols + nc) as usize] || !passable[(nr * cols + c) as usize])
            {
                continue;
            }
            f(n, nr as usize, nc as usize, cost);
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
