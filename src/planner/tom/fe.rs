//! The finite-element heat-conduction problem of TOM: bilinear square
//! elements with the element matrix [`KE`], and the choice of linear solver
//! ([`LinearSolver`]; the solvers are in [`super::solver`]), the node
//! numbering and auto mode's insulated set-up of the mesh.
//!
//! Nodes are numbered column-major as in the study (`node(r, c) = c*(rows+1) + r`);
//! elements row-major (`e = r*cols + c`), matching the map.

/// The element conductivity matrix for unit conductivity (nodes TL, TR, BR, BL).
pub const KE: [[f64; 4]; 4] = [
    [2.0 / 3.0, -1.0 / 6.0, -1.0 / 3.0, -1.0 / 6.0],
    [-1.0 / 6.0, 2.0 / 3.0, -1.0 / 6.0, -1.0 / 3.0],
    [-1.0 / 3.0, -1.0 / 6.0, 2.0 / 3.0, -1.0 / 6.0],
    [-1.0 / 6.0, -1.0 / 3.0, -1.0 / 6.0, 2.0 / 3.0],
];

use super::solver::kernels::{CHECKED_BLOCK, blocks};
use crate::map::Pos;
use crate::planner::PlanError;

/// Which linear solver to use for `K U = F`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolver {
    /// The measured fastest: `Mg` where every element conducts (seed and
    /// euclidean modes: 40 % faster than `Direct` at 240x240) and in auto mode
    /// where at least half the map conducts (240x240 0.25 against 0.37 s CPU,
    /// 960x960 2.45 against 3.9 s and 418 against 680 MB), with
    /// operator-dependent interpolation where walls are one element thick
    /// (the depot) or after a bilinear solve needed more than 40 CG
    /// iterations; `Direct` where most of the map is walled off.
    #[default]
    Auto,
    /// A fresh sparse Cholesky factorisation every iteration (the reference).
    Direct,
    /// Conjugate gradients preconditioned by the last Cholesky factor, which is
    /// refreshed only when CG needs too many iterations. Measured slower than
    /// `Direct` (CG needs 20-50 iterations as densities move by 0.2 per step).
    Recycled,
    /// Multigrid-preconditioned CG (Galerkin coarse operators), warm-started
    /// from the last temperature ([`super::solver::mg`]); cancellable between CG
    /// iterations. A leg whose CG does not converge falls back to `Direct`.
    Mg,
}

impl LinearSolver {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            LinearSolver::Auto => "auto",
            LinearSolver::Direct => "direct",
            LinearSolver::Recycled => "recycled",
            LinearSolver::Mg => "mg",
        }
    }

    /// The solver `Auto` stands for in a mode where obstacles insulate or not,
    /// when the map's conducting share is not known (see [`LinearSolver::choose`]).
    pub fn resolve(self, insulating: bool) -> LinearSolver {
        self.choose(insulating, 0.0)
    }

    /// The solver `Auto` stands for, given whether obstacles insulate and the
    /// share of the map's elements that conduct: multigrid, which works on the
    /// box of nodes that conduct, where every element conducts or at least
    /// half do (with operator-dependent interpolation where walls are one
    /// element thick, [`super::solver::mg::Interpolation::for_leg`]); the direct
    /// solver, which sees only the conducting part, where most of the map is
    /// walled off (a real map's unknown surroundings: the arena, 1.9 s direct;
    /// its multigrid solves, even with operator-dependent weights, do not yet
    /// converge reliably there).
    pub fn choose(self, insulating: bool, conducting_share: f64) -> LinearSolver {
        match self {
            LinearSolver::Auto if insulating && conducting_share < 0.5 => LinearSolver::Direct,
            LinearSolver::Auto => LinearSolver::Mg,
            other => other,
        }
    }
}

/// Above this many elements a map is big for TOM: `auto` first solves it
/// coarsened by 2 and starts from its density (at 240x240: 120 and 60 first,
/// the same path and about the same field, in ~60 % of the time), and walls
/// one element thick make multigrid interpolate by the operator.
pub const MULTIRES_CELLS: usize = 10_000;

/// A leg's heat load without its masks: the load every node carries (auto:
/// per unit area of the study's maps), the goal element's nodes' extra
/// load, and the goal element. See [`Load`].
#[derive(Clone, Copy)]
pub(super) struct LoadRule {
    pub distributed: f64,
    pub sink: f64,
    pub goal: Pos,
}

impl LoadRule {
    /// The load on a `rows x cols` mesh with these held nodes and obstacles.
    pub fn over<'a>(
        self,
        rows: usize,
        cols: usize,
        held: &'a [bool],
        obstacle: &'a [bool],
    ) -> Load<'a> {
        Load {
            rows,
            cols,
            rule: self,
            held,
            obstacle,
        }
    }
}

/// A leg's heat load at each node, read from the rule that makes it rather
/// than stored (8 bytes a node less; multigrid reads it once a solve, the
/// direct solver once, into its own right-hand side):
/// `distributed` everywhere, 0 at the top-left node of each obstacle
/// element, `distributed + sink` at the goal element's four nodes (over an
/// obstacle's 0), and 0 at held nodes (over everything).
#[derive(Clone, Copy)]
pub(super) struct Load<'a> {
    /// Element rows and columns of the mesh.
    pub rows: usize,
    pub cols: usize,
    pub rule: LoadRule,
    /// Nodes held at 0 (column-major) and obstacle elements (row-major).
    pub held: &'a [bool],
    pub obstacle: &'a [bool],
}

impl Load<'_> {
    /// The load of node (r, c).
    #[inline(always)]
    pub fn at(&self, r: usize, c: usize) -> f64 {
        if self.held[node(self.rows, r, c)] {
            return 0.0;
        }
        let LoadRule {
            distributed,
            sink,
            goal: (gr, gc),
        } = self.rule;
        if (r == gr || r == gr + 1) && (c == gc || c == gc + 1) {
            return distributed + sink;
        }
        if r < self.rows && c < self.cols && self.obstacle[r * self.cols + c] {
            return 0.0;
        }
        distributed
    }
}

/// Node number of (r, c) on a `rows x cols` element mesh (column-major, as the study).
#[inline(always)]
pub(super) fn node(rows: usize, r: usize, c: usize) -> usize {
    c * (rows + 1) + r
}

/// The nodes TL, TR, BR, BL of element (r, c).
pub(super) fn element_nodes(rows: usize, (r, c): Pos) -> [usize; 4] {
    [
        node(rows, r, c),
        node(rows, r, c + 1),
        node(rows, r + 1, c + 1),
        node(rows, r + 1, c),
    ]
}

/// Auto mode's insulated set-up on a `rows` x `cols` element grid: only the
/// elements joined to the start's through free elements (sharing a node)
/// conduct, and every node none of them touches is held at 0. Returns
/// (conducting elements, held nodes); the start element's nodes are the
/// caller's to hold. `cancelled` is asked every quarter [`CHECKED_BLOCK`]
/// elements (the whole fill takes ~0.4 s at 4080x4080).
pub(super) fn insulated(
    rows: usize,
    cols: usize,
    obstacle: &[bool],
    start: Pos,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<(Vec<bool>, Vec<bool>), PlanError> {
    let mut active = vec![false; rows * cols];
    let s = start.0 * cols + start.1;
    active[s] = true;
    let mut queue = vec![s];
    let mut popped = 0usize;
    while let Some(e) = queue.pop() {
        popped += 1;
        if popped.is_multiple_of(CHECKED_BLOCK / 4) && cancelled() {
            return Err(PlanError::Cancelled);
        }
        let (r, c) = ((e / cols) as isize, (e % cols) as isize);
        for dr in -1..=1 {
            for dc in -1..=1 {
                let (nr, nc) = (r + dr, c + dc);
                if nr < 0 || nc < 0 || nr >= rows as isize || nc >= cols as isize {
                    continue;
                }
                let f = nr as usize * cols + nc as usize;
                if !active[f] && !obstacle[f] {
                    active[f] = true;
                    queue.push(f);
                }
            }
        }
    }
    if cancelled() {
        return Err(PlanError::Cancelled);
    }
    let mut held = vec![true; (rows + 1) * (cols + 1)];
    for b in blocks(rows * cols, CHECKED_BLOCK) {
        for e in b.filter(|&e| active[e]) {
            for n in element_nodes(rows, (e / cols, e % cols)) {
                held[n] = false;
            }
        }
        if cancelled() {
            return Err(PlanError::Cancelled);
        }
    }
    Ok((active, held))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The load rule gives, node for node, the array a leg used to store:
    /// distributed everywhere, 0 at obstacles' top-left nodes, the sink at
    /// the goal element's nodes over them, 0 at held nodes over everything.
    #[test]
    fn the_load_rule_is_the_stored_load() {
        let (rows, cols) = (7, 9);
        let obstacle: Vec<bool> = (0..rows * cols).map(|e| e % 5 == 2 || e % 7 == 3).collect();
        let held: Vec<bool> = (0..(rows + 1) * (cols + 1)).map(|n| n % 11 == 4).collect();
        // The goal element beside obstacles, so its nodes meet their zeros.
        let goal = (3, 4);
        let (distributed, sink) = (0.01, 0.7);
        let mut stored = vec![distributed; (rows + 1) * (cols + 1)];
        for e in (0..rows * cols).filter(|&e| obstacle[e]) {
            stored[node(rows, e / cols, e % cols)] = 0.0;
        }
        for n in element_nodes(rows, goal) {
            stored[n] = distributed + sink;
        }
        for (l, &h) in stored.iter_mut().zip(&held) {
            if h {
                *l = 0.0;
            }
        }
        let rule = LoadRule {
            distributed,
            sink,
            goal,
        };
        let load = rule.over(rows, cols, &held, &obstacle);
        let mut seen = [0usize; 3];
        for c in 0..=cols {
            for r in 0..=rows {
                let want = stored[node(rows, r, c)];
                assert_eq!(load.at(r, c).to_bits(), want.to_bits(), "node ({r}, {c})");
                seen[if want == 0.0 {
                    0
                } else if want == distributed {
                    1
                } else {
                    2
                }] += 1;
            }
        }
        // Every kind of node occurs.
        assert!(seen.iter().all(|&k| k > 0), "{seen:?}");
    }
}
