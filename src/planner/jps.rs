//! Jump Point Search (Harabor & Grastien 2011) on 8-connected grids without
//! corner cutting (the MovingAI rule), with block-based bit scanning (Harabor &
//! Grastien 2014): the same optimal lengths as A*, expanding only jump points.
//!
//! Why it is fast: A* pushes every cell of an open area through its heap; JPS
//! only pushes the cells where an optimal path may have to turn (jump points)
//! and skips the straight runs between them. The runs are scanned 64 cells at a
//! time on bit planes of the grid ([`BitGrid`], built once per map), so a scan
//! costs a few word operations instead of a loop over cells.
//!
//! The pruning rules for the no-corner-cutting rule (a diagonal step needs both
//! side cells free):
//! - moving straight, a cell is a jump point when a side cell is free while the
//!   side cell just behind it is blocked (that side cell can only be reached
//!   optimally through this one); its successors are the straight move, the side
//!   move and the diagonal between them;
//! - moving diagonally, every diagonal cell scans straight along the diagonal's
//!   two components; the jump points those scans find are successors of the
//!   cell the diagonal jump started from (Harabor & Grastien 2014: the diagonal
//!   cell itself is neither pushed nor expanded, so its lines are scanned once),
//!   and the diagonal goes on until it is blocked.
//!
//! Corner cutting is not supported: the pruning rules above are only correct
//! without it (the planner interface refuses `Corners::Cut` for JPS).
//!
//! ```
//! use tomstar::planner::bitgrid::BitGrid;
//! use tomstar::planner::jps::{JpsState, jps};
//!
//! // A 3x3 grid with an obstacle in the middle: top-left to bottom-right.
//! let passable = [true, true, true, true, false, true, true, true, true];
//! let grid = BitGrid::new(3, 3, &passable);
//! let mut state = JpsState::default();
//! let (path, length) = jps(&grid, &mut state, 0, 8).unwrap();
//! // No corner cutting past the obstacle: four straight steps around it.
//! assert_eq!(length, 4.0);
//! assert_eq!(path.len(), 5);
//! assert_eq!((path[0], path[4]), (0, 8));
//! ```

use super::Observer;
use super::astar::{CLOSED, OPEN, UNSEEN};
use super::bitgrid::{BitGrid, EAST, NORTH, SOUTH, WEST};
use super::grid::Grid;
use super::grid::SQRT2;
use super::jumps::Jumps;
use super::leg::Leg;
use super::open::Entry;
use super::record::SearchRecord;
pub use super::search::Step;
use super::search::{Expand, Family};
use crate::map::Pos;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A cell a jump scanned over without stopping (recorded only when traced).
pub const SCANNED: u8 = 3;

use super::memory::{self, Memory, NO_PARENT, Node};

/// Reusable search memory for one grid size: the family's [`Memory`] (it
/// derefs to it) and JPS's open set and traces. Only the cells a run touched
/// are reset by the next run.
#[derive(Default)]
pub struct JpsState {
    memory: Memory,
    /// A plain binary heap, not A*'s bucketed [`super::open::OpenSet`]: jumps
    /// land far beyond its ring, and it cost JPS 4-14 % more instructions
    /// (callgrind, `scen` on den520d and maze-128).
    heap: BinaryHeap<Reverse<Entry>>,
    /// Cells the jumps stepped over in the current run (each time it was scanned).
    pub scanned: u64,
    trace: bool,
    /// Jump points in the order they were first put on the open set (traced runs).
    generated_order: Vec<u32>,
    /// Cells in the order a jump first scanned them (traced runs).
    scanned_order: Vec<u32>,
}

memory::derefs_to_memory!(JpsState);

impl JpsState {
    fn prepare(&mut self, cells: usize, trace: bool) {
        self.memory.prepare(cells, true);
        self.heap.clear();
        self.scanned = 0;
        self.trace = trace;
        self.generated_order.clear();
        self.scanned_order.clear();
    }

    /// What a recorded run did, in order (empty unless it was traced and
    /// recorded): the jump points as A*'s record has its cells, and the cells
    /// the jumps scanned, in the order they were first scanned. The marks
    /// ([`Memory::mark`]) tell jump points ([`OPEN`], [`CLOSED`]) from
    /// scanned cells ([`SCANNED`], traced runs only).
    pub fn record(&self) -> SearchRecord<'_> {
        self.memory.log.record(
            &self.generated_order,
            &self.scanned_order,
            self.memory.expanded,
        )
    }

    /// Notes an expansion in the record (traced runs, up to the limit).
    #[inline(always)]
    fn record_expansion(&mut self, cell: usize) {
        if self.trace {
            let (g, s) = (self.generated_order.len(), self.scanned_order.len());
            self.memory.log.expansion(cell, g, s);
        }
    }

    /// Marks a passable cell as scanned over, if nothing marked it before.
    #[inline(always)]
    fn mark_scanned(&mut self, cell: usize) {
        let m = &mut self.memory;
        if m.nodes[cell].mark == UNSEEN {
            m.touched.push(cell as u32);
            m.nodes[cell].mark = SCANNED;
            self.scanned_order.push(cell as u32);
        }
    }
}

/// One JPS search, steppable one jump point at a time.
pub struct JpsSearch<'a, J: Jumps = BitGrid> {
    /// Where the jumps stop: scanned on the bit planes, or looked up.
    jumps: &'a J,
    grid: &'a BitGrid,
    state: &'a mut JpsState,
    start: usize,
    goal: usize,
    goal_rc: (usize, usize),
    done: Option<Step>,
}

#[inline(always)]
fn octile(dr: usize, dc: usize) -> f64 {
    let (lo, hi) = if dr < dc { (dr, dc) } else { (dc, dr) };
    (hi - lo) as f64 + SQRT2 * lo as f64
}

impl<'a, J: Jumps> JpsSearch<'a, J> {
    /// Starts a search from cell `start` to cell `goal` (row-major indices).
    /// With `trace`, the cells the jumps scan are marked [`SCANNED`] (slower;
    /// for drawing).
    pub fn new(
        jumps: &'a J,
        state: &'a mut JpsState,
        start: usize,
        goal: usize,
        trace: bool,
    ) -> JpsSearch<'a, J> {
        let grid = jumps.bits();
        let cols = grid.cols().max(1);
        state.prepare(grid.rows() * grid.cols(), trace);
        let mut s = JpsSearch {
            jumps,
            grid,
            state,
            start,
            goal,
            goal_rc: (goal / cols, goal % cols),
            done: None,
        };
        if !grid.passable(start) || !grid.passable(goal) {
            s.done = Some(Step::Exhausted);
            return s;
        }
        let h = s.h(start / cols, start % cols);
        let st = &mut s.state;
        st.memory.touched.push(start as u32);
        st.memory.nodes[start] = Node::new(0.0, NO_PARENT, OPEN);
        st.heap.push(Reverse(Entry::new(h, 0.0, start)));
        st.memory.generated = 1;
        if trace {
            st.generated_order.push(start as u32);
        }
        s
    }

    #[inline(always)]
    fn h(&self, r: usize, c: usize) -> f64 {
        octile(r.abs_diff(self.goal_rc.0), c.abs_diff(self.goal_rc.1))
    }

    /// Marks the cells after `(r, c)` up to `(r2, c2)` (a straight or diagonal
    /// line) as scanned, when tracing; cells off the grid or blocked are skipped.
    fn trace_line(&mut self, r: isize, c: isize, r2: isize, c2: isize) {
        let (dr, dc) = (r2 - r, c2 - c);
        let n = dr.abs().max(dc.abs());
        let (rows, cols) = (self.grid.rows() as isize, self.grid.cols() as isize);
        for k in 1..=n {
            let (rr, cc) = (r + dr.signum() * k, c + dc.signum() * k);
            if rr < 0 || cc < 0 || rr >= rows || cc >= cols {
                break;
            }
            let i = (rr * cols + cc) as usize;
            if self.grid.passable(i) {
                self.state.mark_scanned(i);
            }
        }
    }

    /// The straight jump from `(r, c)` in direction `dir`: the jump point (or
    /// the goal) it reaches, if any.
    #[inline(always)]
    fn jump_straight(&mut self, r: usize, c: usize, dir: usize) -> Option<(usize, usize)> {
        let (q, jump_point) = self.jumps.straight(r, c, dir);
        let (gr, gc) = (self.goal_rc.0 as isize, self.goal_rc.1 as isize);
        let (ri, ci) = (r as isize, c as isize);
        let horizontal = dir == EAST || dir == WEST;
        // The goal on this line, between the start of the scan and where it stopped.
        let goal_hit = match dir {
            EAST => gr == ri && gc > ci && gc <= q,
            WEST => gr == ri && gc < ci && gc >= q,
            SOUTH => gc == ci && gr > ri && gr <= q,
            _ => gc == ci && gr < ri && gr >= q,
        };
        let end = if goal_hit {
            Some(self.goal_rc)
        } else if jump_point {
            Some(if horizontal {
                (r, q as usize)
            } else {
                (q as usize, c)
            })
        } else {
            None
        };
        let stop = if horizontal { (ri, q) } else { (q, ci) };
        self.state.scanned += (stop.0 - ri)
            .unsigned_abs()
            .max((stop.1 - ci).unsigned_abs()) as u64;
        if self.state.trace {
            let last = end.map_or(stop, |(a, b)| (a as isize, b as isize));
            self.trace_line(ri, ci, last.0, last.1);
        }
        end
    }

    /// The diagonal jump from `(r, c)` by `(dr, dc)`, relaxing what it finds on
    /// the way: the goal, and the jump points of the two straight scans from
    /// every diagonal cell, as successors of `from` itself (Harabor & Grastien
    /// 2014: the diagonal cell is not pushed, expanded later and scanned from
    /// again; the path to a successor is the diagonal, then the straight line).
    fn jump_diagonal(&mut self, from: usize, r: usize, c: usize, g: f64, dr: isize, dc: isize) {
        let (horizontal, vertical) = (
            if dc > 0 { EAST } else { WEST },
            if dr > 0 { SOUTH } else { NORTH },
        );
        let grid = self.grid;
        let run = self.jumps.diagonal_run(r, c, dr, dc) as isize;
        for k in 1..=run {
            let (ur, uc) = (
                (r as isize + k * dr) as usize,
                (c as isize + k * dc) as usize,
            );
            self.state.scanned += 1;
            if self.state.trace {
                self.state.mark_scanned(ur * grid.cols() + uc);
            }
            if (ur, uc) == self.goal_rc {
                self.relax(from, r, c, g, ur, uc);
                return;
            }
            if let Some((jr, jc)) = self.jump_straight(ur, uc, horizontal) {
                self.relax(from, r, c, g, jr, jc);
            }
            if let Some((jr, jc)) = self.jump_straight(ur, uc, vertical) {
                self.relax(from, r, c, g, jr, jc);
            }
        }
    }

    /// Jumps from `(r, c)` by `(dr, dc)` and relaxes the jump points it finds.
    #[inline(always)]
    fn jump_and_relax(&mut self, from: usize, r: usize, c: usize, g: f64, dr: isize, dc: isize) {
        let found = if dr == 0 {
            self.jump_straight(r, c, if dc > 0 { EAST } else { WEST })
        } else if dc == 0 {
            self.jump_straight(r, c, if dr > 0 { SOUTH } else { NORTH })
        } else {
            return self.jump_diagonal(from, r, c, g, dr, dc);
        };
        if let Some((jr, jc)) = found {
            self.relax(from, r, c, g, jr, jc);
        }
    }

    /// Offers the jump point `(jr, jc)`, reached from `from` at `(r, c)` (cost
    /// `g` so far) by the diagonal and then the straight line between them.
    #[inline(always)]
    fn relax(&mut self, from: usize, r: usize, c: usize, g: f64, jr: usize, jc: usize) {
        let cell = jr * self.grid.cols() + jc;
        let ng = g + octile(jr.abs_diff(r), jc.abs_diff(c));
        let h = self.h(jr, jc);
        let st = &mut *self.state;
        let node = st.memory.nodes[cell];
        if node.mark == CLOSED || ng >= node.g() {
            return;
        }
        st.touch(cell);
        if st.trace && node.mark != OPEN {
            st.generated_order.push(cell as u32);
        }
        st.memory.nodes[cell] = Node::new(ng, from as u32, OPEN);
        st.memory.generated += 1;
        st.heap.push(Reverse(Entry::new(ng + h, ng, cell)));
    }

    /// Expands the best open jump point (or reports that the search has ended).
    pub fn step(&mut self) -> Step {
        if let Some(done) = self.done {
            return done;
        }
        let cell = loop {
            let Some(Reverse(e)) = self.state.heap.pop() else {
                self.done = Some(Step::Exhausted);
                return Step::Exhausted;
            };
            // Lazy deletion: a cheaper push of the same cell was closed first.
            if self.state.memory.nodes[e.cell()].mark != CLOSED {
                break e.cell();
            }
        };
        self.state.memory.nodes[cell].mark = CLOSED;
        self.state.memory.expanded += 1;
        if cell == self.goal {
            self.state.record_expansion(cell);
            self.done = Some(Step::Found);
            return Step::Found;
        }
        let cols = self.grid.cols();
        let (r, c) = (cell / cols, cell % cols);
        let node = self.state.memory.nodes[cell];
        let g = node.g();
        let (ri, ci) = (r as isize, c as isize);
        if node.parent() == NO_PARENT {
            for (dr, dc) in [
                (0, 1),
                (0, -1),
                (1, 0),
                (-1, 0),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                self.jump_and_relax(cell, r, c, g, dr, dc);
            }
            self.state.record_expansion(cell);
            return Step::Expanded(cell);
        }
        // The direction of the last move: from the parent the path runs
        // diagonally, then straight along the longer difference.
        let p = node.parent() as usize;
        let (dr, dc) = last_move(((p / cols) as isize, (p % cols) as isize), (ri, ci));
        let grid = self.grid;
        if dr != 0 && dc != 0 {
            self.jump_and_relax(cell, r, c, g, dr, 0);
            self.jump_and_relax(cell, r, c, g, 0, dc);
            self.jump_and_relax(cell, r, c, g, dr, dc);
        } else {
            self.jump_and_relax(cell, r, c, g, dr, dc);
            // The two sides: (dc, dr) and (-dc, -dr) are perpendicular to (dr, dc).
            for (sr, sc) in [(dc, dr), (-dc, -dr)] {
                if grid.open(ri + sr, ci + sc) && !grid.open(ri + sr - dr, ci + sc - dc) {
                    self.jump_and_relax(cell, r, c, g, sr, sc);
                    self.jump_and_relax(cell, r, c, g, sr + dr, sc + dc);
                }
            }
        }
        self.state.record_expansion(cell);
        Step::Expanded(cell)
    }

    /// Runs to the end unobserved: [`Step::Found`] or [`Step::Exhausted`].
    pub fn finish(&mut self) -> Step {
        Expand::finish(self)
    }

    /// Runs to the end under `observer` ([`super::search::observe`]): `None`
    /// if it said stop.
    pub fn run<O: Observer + ?Sized>(&mut self, observer: &mut O) -> Option<Step> {
        super::search::observe(self, observer)
    }

    /// The search memory (marks, counters).
    pub fn state(&self) -> &JpsState {
        self.state
    }

    /// The path's length once the goal has been found, without building the
    /// path (a scenario checks lengths only).
    pub fn length(&self) -> Option<f64> {
        (self.done == Some(Step::Found)).then(|| self.state.memory.nodes[self.goal].g())
    }

    /// The jump points of the path, start first, once the goal has been found.
    pub fn jump_points(&self) -> Option<Vec<usize>> {
        if self.done != Some(Step::Found) {
            return None;
        }
        let mut points = vec![self.goal];
        let mut c = self.goal;
        while c != self.start {
            c = self.state.memory.nodes[c].parent() as usize;
            points.push(c);
        }
        points.reverse();
        Some(points)
    }

    /// The path as every cell (start first) and its length, once the goal has
    /// been found. Between two jump points the path runs diagonally, then
    /// straight.
    pub fn path(&self) -> Option<(Vec<usize>, f64)> {
        let points = self.jump_points()?;
        let cols = self.grid.cols();
        let mut cells = vec![self.start];
        for w in points.windows(2) {
            let (r0, c0) = ((w[0] / cols) as isize, (w[0] % cols) as isize);
            let (r1, c1) = ((w[1] / cols) as isize, (w[1] % cols) as isize);
            let (dr, dc) = ((r1 - r0).signum(), (c1 - c0).signum());
            let diagonal = (r1 - r0).abs().min((c1 - c0).abs());
            let (mut r, mut c) = (r0, c0);
            for _ in 0..diagonal {
                (r, c) = (r + dr, c + dc);
                cells.push((r * cols as isize + c) as usize);
            }
            let (sr, sc) = last_move((r0, c0), (r1, c1));
            while (r, c) != (r1, c1) {
                (r, c) = (r + sr, c + sc);
                cells.push((r * cols as isize + c) as usize);
            }
        }
        Some((cells, self.state.memory.nodes[self.goal].g()))
    }
}

/// The last move of the path between two consecutive jump points (the
/// diagonal first, then straight along the longer difference).
fn last_move(from: (isize, isize), to: (isize, isize)) -> (isize, isize) {
    let (dr, dc) = (to.0 - from.0, to.1 - from.1);
    match dr.abs().cmp(&dc.abs()) {
        std::cmp::Ordering::Greater => (dr.signum(), 0),
        std::cmp::Ordering::Less => (0, dc.signum()),
        std::cmp::Ordering::Equal => (dr.signum(), dc.signum()),
    }
}

/// The shortest path from cell `start` to cell `goal` (row-major indices) and
/// its length, or `None` when there is none: every cell of the path, start first.
pub fn jps(
    grid: &BitGrid,
    state: &mut JpsState,
    start: usize,
    goal: usize,
) -> Option<(Vec<usize>, f64)> {
    let mut s = JpsSearch::new(grid, state, start, goal, false);
    s.finish();
    s.path()
}

impl<J: Jumps> Expand for JpsSearch<'_, J> {
    fn step(&mut self) -> Step {
        JpsSearch::step(self)
    }

    fn memory(&self) -> &Memory {
        self.state
    }

    fn memory_mut(&mut self) -> &mut Memory {
        self.state
    }

    fn record(&self) -> SearchRecord<'_> {
        self.state.record()
    }

    fn route(&self, grid: &Grid) -> Option<(Vec<Pos>, f64)> {
        let (cells, length) = self.path()?;
        Some((cells.into_iter().map(|i| grid.pos(i)).collect(), length))
    }
}

thread_local! {
    /// Search memory kept per thread between runs (repeats, legs, benchmark
    /// loops): a new run only resets the cells the last one touched.
    static STATE: std::cell::RefCell<JpsState> = std::cell::RefCell::new(JpsState::default());
}

/// JPS as the leg planner ([`super::search::SearchLegs`]) starts it: the
/// bit planes are built once per plan, each leg is one search. The grid must
/// be 8-connected without corner cutting ([`super::plan`] builds it so).
pub struct Jps {
    bits: BitGrid,
}

impl Jps {
    /// JPS on `grid`'s passable cells.
    pub fn new(grid: &Grid) -> Jps {
        Jps {
            bits: BitGrid::new(grid.rows(), grid.cols(), grid.passable()),
        }
    }
}

impl Family for Jps {
    type State = JpsState;
    type Search<'a> = JpsSearch<'a>;
    const KIND: super::PlannerKind = super::PlannerKind::Jps;

    fn memory() -> &'static std::thread::LocalKey<std::cell::RefCell<JpsState>> {
        &STATE
    }

    /// Tracing (scanned cells) only for a recorded run: it costs a pass over
    /// every scanned cell, so timed-only runs never trace.
    fn begin<'a>(
        &'a self,
        grid: &'a Grid,
        state: &'a mut JpsState,
        leg: Leg,
        trace: bool,
    ) -> JpsSearch<'a> {
        let (a, b) = (grid.index(leg.from), grid.index(leg.to));
        JpsSearch::new(&self.bits, state, a, b, trace)
    }

    fn admissible(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> (BitGrid, usize) {
        let cols = rows[0].len();
        let passable: Vec<bool> = rows
            .iter()
            .flat_map(|r| r.bytes().map(|b| b == b'.'))
            .collect();
        (BitGrid::new(rows.len(), cols, &passable), cols)
    }

    #[test]
    fn scans_stop_at_walls_and_forced_neighbours() {
        let (g, _) = grid(&["....@...", "........", "........"]);
        // Row 1 eastwards from column 0: the cell above (0, 5) is free and the
        // one behind it, (0, 4), is blocked: (1, 5) is a jump point.
        assert_eq!(g.scan(1, 0, EAST), (5, true));
        // Row 0 eastwards stops at the wall.
        assert_eq!(g.scan(0, 0, EAST), (4, false));
        // Westwards along row 1 from column 7: (0, 3) is free behind-blocked by (0, 4).
        assert_eq!(g.scan(1, 7, WEST), (3, true));
        // Off the grid: the border (one past the last cell) stops a scan.
        assert_eq!(g.scan(2, 0, EAST), (8, false));
        assert_eq!(g.scan(2, 7, WEST), (-1, false));
        assert_eq!(g.scan(0, 0, SOUTH), (3, false));
    }

    #[test]
    fn long_rows_cross_word_boundaries() {
        let mut row = vec![b'.'; 200];
        row[130] = b'@';
        let r: &str = std::str::from_utf8(&row).unwrap_or_default();
        let (g, _) = grid(&[r, r]);
        assert_eq!(g.scan(0, 3, EAST), (130, false));
        assert_eq!(g.scan(0, 199, WEST), (130, false));
        let (g, _) = grid(&[&"@".repeat(200), &".".repeat(200)]);
        assert_eq!(g.scan(1, 0, EAST), (200, false));
    }

    #[test]
    fn finds_the_goal_on_a_straight_line_and_around_walls() {
        let (g, cols) = grid(&[".....", ".@@@.", "....."]);
        let mut st = JpsState::default();
        let (path, len) = jps(&g, &mut st, 0, 4).unwrap_or_default();
        assert_eq!(len, 4.0);
        assert_eq!(path, vec![0, 1, 2, 3, 4]);
        // Start (1, 0) to goal (1, 4): round the wall, straight at its ends
        // (a diagonal there would cut its corner).
        let (path, len) = jps(&g, &mut st, cols, 2 * cols - 1).unwrap_or_default();
        assert_eq!(len, 6.0);
        assert_eq!(path.len(), 7);
    }

    #[test]
    fn no_path_through_a_wall_or_a_diagonal_gap() {
        // The two free cells touch only at a corner: no corner cutting.
        let (g, _) = grid(&[".@", "@."]);
        let mut st = JpsState::default();
        assert!(jps(&g, &mut st, 0, 3).is_none());
        let (g, _) = grid(&[".@.", ".@.", ".@."]);
        assert!(jps(&g, &mut st, 0, 2).is_none());
    }

    #[test]
    fn traced_runs_mark_scanned_cells_apart_from_jump_points() {
        let (g, cols) = grid(&["........", "...@....", "........", "........"]);
        let mut st = JpsState::default();
        let goal = 3 * cols + 7;
        let mut s = JpsSearch::new(&g, &mut st, 0, goal, true);
        assert_eq!(s.finish(), Step::Found);
        let mut marks = Vec::new();
        s.state().marks_into(&mut marks);
        assert!(marks.contains(&SCANNED));
        assert!(marks.contains(&CLOSED));
        assert_eq!(marks[0], CLOSED, "the start is expanded");
        assert_eq!(marks[cols + 3], UNSEEN, "a wall is never scanned");
    }
}
