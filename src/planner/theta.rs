//! Lazy Theta* (Nash, Koenig & Tovey 2010): any-angle paths on the 8-connected
//! grid without corner cutting, as straight segments between cell centres.
//!
//! Theta* is A* whose nodes may take their parent's parent as their own parent
//! when the two see each other ([`super::bitgrid::BitGrid::line_of_sight`]), so paths are not bound
//! to the grid's eight directions. The lazy variant assumes line of sight when it
//! generates a node and checks it once, when the node is expanded, instead of for
//! every neighbour: about eight times fewer checks.
//!
//! One change to the published algorithm makes the length guarantee hold: when a
//! node's line of sight fails at expansion, its cost is corrected from its
//! expanded neighbours and it goes back on the open set with the corrected key,
//! instead of being expanded at once with the larger cost. Every node is then
//! expanded with its true cost in f order, and (Euclidean heuristic, every grid
//! step in line of sight) the path is never longer than the 8-connected no-cut
//! optimum.
//!
//! ```
//! use tomstar::planner::bitgrid::BitGrid;
//! use tomstar::planner::theta::{ThetaState, theta_star};
//!
//! // Open 3x5 grid: one straight segment from the top-left to the bottom-right.
//! let grid = BitGrid::new(3, 5, &[true; 15]);
//! let mut state = ThetaState::default();
//! let (points, length) = theta_star(&grid, &mut state, (0, 0), (2, 4)).unwrap();
//! assert_eq!(points, vec![(0, 0), (2, 4)]);
//! assert!((length - 20f64.sqrt()).abs() < 1e-12);
//! ```

use super::astar::{CLOSED, OPEN, UNSEEN};
use super::bitgrid::BitGrid;
use super::goal_estimate::GoalEstimate;
use super::grid::Grid;
use super::grid::SQRT2;
use super::leg::Leg;
use super::los::distance;
use super::open::{Entry, OpenSet};

use super::search::{Expand, Family, Step};
use crate::map::Pos;

use super::memory::{self, Memory, Node};

/// Reusable search memory: the family's [`Memory`] (it derefs to it),
/// Theta*'s open set and its estimate of the distance to go; only the cells a
/// run touched are reset by the next.
#[derive(Default)]
pub struct ThetaState {
    memory: Memory,
    heap: OpenSet,
    estimate: GoalEstimate,
    /// Line-of-sight checks made.
    pub los_checks: u64,
}

memory::derefs_to_memory!(ThetaState);

/// The any-angle path from `start` to `goal` on `grid`: its waypoints (cell centres, start first, goal last;
/// consecutive waypoints in line of sight) and its length, the sum of the
/// straight segments. `None` when no path exists.
pub fn theta_star(
    grid: &BitGrid,
    state: &mut ThetaState,
    start: Pos,
    goal: Pos,
) -> Option<(Vec<Pos>, f64)> {
    let mut search = ThetaSearch::new(grid, state, start, goal);
    search.finish();
    search.waypoints()
}

/// One Lazy Theta* search, steppable one expansion at a time.
pub struct ThetaSearch<'a> {
    grid: &'a BitGrid,
    state: &'a mut ThetaState,
    start: usize,
    goal: usize,
    goal_pos: Pos,
    done: Option<Step>,
}

impl<'a> ThetaSearch<'a> {
    /// Starts a search from `start` to `goal`; one that cannot succeed (an
    /// end blocked or off the grid) is exhausted at once.
    pub fn new(
        grid: &'a BitGrid,
        state: &'a mut ThetaState,
        start: Pos,
        goal: Pos,
    ) -> ThetaSearch<'a> {
        let (rows, cols) = (grid.rows(), grid.cols());
        state.memory.prepare(rows * cols, false);
        state.los_checks = 0;
        // An end off the grid has no index: the search is over before it starts.
        let index = |p: Pos| (p.0 < rows && p.1 < cols).then(|| p.0 * cols + p.1);
        let ends = index(start).zip(index(goal));
        let (s, g) = ends.unwrap_or((0, 0));
        let mut search = ThetaSearch {
            grid,
            state,
            start: s,
            goal: g,
            goal_pos: goal,
            done: None,
        };
        if ends.is_none() || !grid.passable(s) || !grid.passable(g) {
            search.done = Some(Step::Exhausted);
            return search;
        }
        let state = &mut *search.state;
        state.estimate.prepare(grid, start, goal);
        let s = search.start;
        let h = state.estimate.get(grid, s, start);
        state.memory.nodes[s] = Node::new(0.0, s as u32, OPEN);
        state.memory.touched.push(s as u32);
        state
            .heap
            .reset(h, 1.0 / 64.0, 2.0 * std::f64::consts::SQRT_2);
        state.heap.push(Entry::new(h, 0.0, s));
        state.memory.generated = 1;
        search
    }

    /// Expands the best open node (or says that the search has ended).
    pub fn step(&mut self) -> Step {
        if let Some(done) = self.done {
            return done;
        }
        let grid = self.grid;
        let cols = grid.cols();
        let pos = |i: usize| (i / cols, i % cols);
        let state = &mut *self.state;
        while let Some(e) = state.heap.pop() {
            let cell = e.cell();
            let node = state.memory.nodes[cell];
            let p = pos(cell);
            // Skip closed nodes and entries whose key is no longer the node's own
            // (its cost went down, or up after a failed check).
            if node.mark == CLOSED
                || e.f_bits() != (node.g() + state.estimate.get(grid, cell, p)).to_bits()
            {
                continue;
            }
            let parent = node.parent() as usize;
            if parent != cell {
                state.los_checks += 1;
            }
            if parent != cell && !grid.line_of_sight(pos(parent), p) {
                // The assumed shortcut is blocked: the best expanded neighbour
                // becomes the parent, and the node waits for its corrected key.
                let mut best = (f64::INFINITY, u32::MAX);
                grid_steps(grid, p, |n, _, cost| {
                    let nn = state.memory.nodes[n];
                    if nn.mark == CLOSED && nn.g() + cost < best.0 {
                        best = (nn.g() + cost, n as u32);
                    }
                });
                if best.1 == u32::MAX {
                    // Unreachable: a generated node always has an expanded neighbour.
                    continue;
                }
                state.memory.nodes[cell].set_g(best.0);
                state.memory.nodes[cell].set_parent(best.1);
                let h = state.estimate.get(grid, cell, p);
                state.heap.push(Entry::new(best.0 + h, best.0, cell));
                state.memory.generated += 1;
                continue;
            }
            state.memory.nodes[cell].mark = CLOSED;
            state.memory.expanded += 1;
            if cell == self.goal {
                state.memory.note_expansion(cell);
                self.done = Some(Step::Found);
                return Step::Found;
            }
            // Every neighbour is offered the parent's straight line; the check
            // waits until it is expanded.
            let (pg, pp) = (state.memory.nodes[parent].g(), pos(parent));
            // The legal steps into a buffer first, then one loop over them (as A*).
            let mut next = [(0usize, (0usize, 0usize)); 8];
            let mut count = 0;
            grid_steps(grid, p, |n, np, _| {
                next[count] = (n, np);
                count += 1;
            });
            for &(n, np) in &next[..count] {
                let nn = state.memory.nodes[n];
                // Closed, or already offered this parent's line (the same g).
                if nn.mark == CLOSED || nn.parent() == parent as u32 {
                    continue;
                }
                // The straight line is at least the larger coordinate difference:
                // when even that does not improve the node, skip the square root.
                let cheb = pp.0.abs_diff(np.0).max(pp.1.abs_diff(np.1)) as f64;
                if pg + cheb >= nn.g() {
                    continue;
                }
                let ng = pg + distance(pp, np);
                if ng < nn.g() {
                    if nn.mark == UNSEEN {
                        state.memory.touched.push(n as u32);
                    }
                    state.memory.nodes[n] = Node::new(ng, parent as u32, OPEN);
                    state.memory.generated += 1;
                    let h = state.estimate.get(grid, n, np);
                    state.heap.push(Entry::new(ng + h, ng, n));
                }
            }
            state.memory.note_expansion(cell);
            return Step::Expanded(cell);
        }
        self.done = Some(Step::Exhausted);
        Step::Exhausted
    }

    /// Runs to the end unobserved: [`Step::Found`] or [`Step::Exhausted`].
    pub fn finish(&mut self) -> Step {
        Expand::finish(self)
    }

    /// The search memory (marks, counters).
    pub fn state(&self) -> &ThetaState {
        self.state
    }

    /// The waypoints (start first) and the path's length, once the goal has
    /// been found.
    pub fn waypoints(&self) -> Option<(Vec<Pos>, f64)> {
        if self.done != Some(Step::Found) {
            return None;
        }
        let cols = self.grid.cols();
        let pos = |i: usize| (i / cols, i % cols);
        let mut points = vec![self.goal_pos];
        let mut c = self.goal;
        while c != self.start {
            c = self.state.memory.nodes[c].parent() as usize;
            points.push(pos(c));
        }
        points.reverse();
        Some((points, self.state.memory.nodes[self.goal].g()))
    }
}

impl Expand for ThetaSearch<'_> {
    fn step(&mut self) -> Step {
        ThetaSearch::step(self)
    }

    fn memory(&self) -> &Memory {
        self.state
    }

    fn memory_mut(&mut self) -> &mut Memory {
        self.state
    }

    fn route(&self, _grid: &Grid) -> Option<(Vec<Pos>, f64)> {
        self.waypoints()
    }
}

/// Calls `f(neighbour, its position, cost)` for each legal 8-connected step
/// from `p` without corner cutting.
#[inline(always)]
fn grid_steps(grid: &BitGrid, p: Pos, mut f: impl FnMut(usize, Pos, f64)) {
    let (r, c) = p;
    let (ri, ci) = (r as isize, c as isize);
    let cols = grid.cols();
    let i = r * cols + c;
    let up = grid.open(ri - 1, ci);
    let down = grid.open(ri + 1, ci);
    let left = grid.open(ri, ci - 1);
    let right = grid.open(ri, ci + 1);
    if up {
        f(i - cols, (r - 1, c), 1.0);
    }
    if down {
        f(i + cols, (r + 1, c), 1.0);
    }
    if left {
        f(i - 1, (r, c - 1), 1.0);
    }
    if right {
        f(i + 1, (r, c + 1), 1.0);
    }
    if up && left && grid.open(ri - 1, ci - 1) {
        f(i - cols - 1, (r - 1, c - 1), SQRT2);
    }
    if up && right && grid.open(ri - 1, ci + 1) {
        f(i - cols + 1, (r - 1, c + 1), SQRT2);
    }
    if down && left && grid.open(ri + 1, ci - 1) {
        f(i + cols - 1, (r + 1, c - 1), SQRT2);
    }
    if down && right && grid.open(ri + 1, ci + 1) {
        f(i + cols + 1, (r + 1, c + 1), SQRT2);
    }
}

thread_local! {
    /// Search memory kept per thread between runs.
    static STATE: std::cell::RefCell<ThetaState> = std::cell::RefCell::new(ThetaState::default());
}

/// Lazy Theta* as the leg planner ([`super::search::SearchLegs`]) starts
/// it: the bit planes (with their line-of-sight table) are built once per
/// plan, each leg's path is its waypoints. Its lengths are not grid-optimal
/// (shorter: `admissible` is false) and the path is not a chain of grid steps.
pub struct Theta {
    bits: BitGrid,
}

impl Theta {
    /// Theta* on `grid`'s passable cells.
    pub fn new(grid: &Grid) -> Theta {
        Theta {
            bits: BitGrid::new(grid.rows(), grid.cols(), grid.passable()).with_sight(),
        }
    }
}

impl Family for Theta {
    type State = ThetaState;
    type Search<'a> = ThetaSearch<'a>;
    const KIND: super::PlannerKind = super::PlannerKind::Theta;

    fn memory() -> &'static std::thread::LocalKey<std::cell::RefCell<ThetaState>> {
        &STATE
    }

    fn begin<'a>(
        &'a self,
        _grid: &'a Grid,
        state: &'a mut ThetaState,
        leg: Leg,
        _trace: bool,
    ) -> ThetaSearch<'a> {
        ThetaSearch::new(&self.bits, state, leg.from, leg.to)
    }

    fn admissible(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> BitGrid {
        let passable: Vec<bool> = rows
            .iter()
            .flat_map(|r| r.bytes().map(|b| b == b'.'))
            .collect();
        BitGrid::new(rows.len(), rows[0].len(), &passable)
    }

    #[test]
    fn cuts_under_a_wall_in_straight_segments() {
        let g = grid(&[".....", "..@..", "..@..", "....."]);
        let mut st = ThetaState::default();
        let (points, len) = theta_star(&g, &mut st, (2, 0), (2, 4)).unwrap_or_default();
        assert_eq!(points.first(), Some(&(2, 0)));
        assert_eq!(points.last(), Some(&(2, 4)));
        // Under the wall's lower end through the cell below it, (3, 2): two
        // segments of sqrt 5, shorter than the grid's 2 + 2 sqrt 2.
        assert_eq!(points, vec![(2, 0), (3, 2), (2, 4)]);
        assert!((len - 2.0 * 5f64.sqrt()).abs() < 1e-9, "{points:?} {len}");
    }

    #[test]
    fn no_path_and_start_equals_goal() {
        let g = grid(&[".@.", ".@.", ".@."]);
        let mut st = ThetaState::default();
        assert!(theta_star(&g, &mut st, (0, 0), (0, 2)).is_none());
        assert_eq!(
            theta_star(&g, &mut st, (1, 0), (1, 0)),
            Some((vec![(1, 0)], 0.0))
        );
        // A blocked goal, or one off the grid.
        assert!(theta_star(&g, &mut st, (0, 0), (1, 1)).is_none());
        assert!(theta_star(&g, &mut st, (0, 0), (9, 9)).is_none());
    }
}
