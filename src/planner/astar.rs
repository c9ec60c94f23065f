//! A* on the occupancy grid (Dijkstra is its zero-heuristic case).
//!
//! Search state lives in flat arrays indexed by cell (`g`, `parent`, `mark`) and
//! a binary heap with lazy deletion; nothing is hashed and nothing is allocated
//! per expansion. A [`SearchState`] can be reused between runs: only the cells a
//! run touched are reset.
//!
//! ```
//! use tomstar::planner::astar::{SearchState, Search, Step};
//! use tomstar::planner::grid::{Moves, Connectivity, Corners};
//! use tomstar::planner::heuristic::Heuristic;
//!
//! // A 3x3 grid with an obstacle in the middle: from the top-left to the bottom-right.
//! let passable = [true, true, true, true, false, true, true, true, true];
//! let moves = Moves::new(3, 3, Connectivity::Eight, Corners::NoCut);
//! let mut state = SearchState::default();
//! let mut search = Search::new(&mut state, &passable, &moves, 0, 8, Heuristic::Octile);
//! while let Step::Expanded(_) = search.step() {}
//! let (path, length) = search.path().unwrap();
//! assert_eq!(path.first(), Some(&0));
//! assert_eq!(path.last(), Some(&8));
//! // No corner cutting past the obstacle: four straight steps around it.
//! assert_eq!(length, 4.0);
//! ```

use super::Observer;
use super::grid::Moves;
use super::heuristic::Heuristic;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A cell not yet seen by the search.
pub const UNSEEN: u8 = 0;
/// A cell on the open set.
pub const OPEN: u8 = 1;
/// A cell on the closed set (expanded).
pub const CLOSED: u8 = 2;

const NO_PARENT: u32 = u32::MAX;

#[derive(Clone, Copy)]
struct Entry {
    f: f64,
    g: f64,
    cell: u32,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    // BinaryHeap pops the greatest: smallest f first, then the largest g (deeper
    // nodes finish ties sooner), then the smallest cell index, for determinism.
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f)
            .then(self.g.total_cmp(&o.g))
            .then(o.cell.cmp(&self.cell))
    }
}

/// Reusable search memory for one grid size.
#[derive(Default)]
pub struct SearchState {
    g: Vec<f64>,
    parent: Vec<u32>,
    mark: Vec<u8>,
    touched: Vec<u32>,
    heap: BinaryHeap<Entry>,
    /// Nodes expanded (moved to the closed set) in the current run.
    pub expanded: u64,
    /// Nodes generated (pushed onto the open set) in the current run.
    pub generated: u64,
}

impl SearchState {
    fn prepare(&mut self, cells: usize) {
        if self.mark.len() != cells {
            self.g = vec![f64::INFINITY; cells];
            self.parent = vec![NO_PARENT; cells];
            self.mark = vec![UNSEEN; cells];
            self.touched.clear();
        } else {
            for &i in &self.touched {
                let i = i as usize;
                self.g[i] = f64::INFINITY;
                self.parent[i] = NO_PARENT;
                self.mark[i] = UNSEEN;
            }
            self.touched.clear();
        }
        self.heap.clear();
        self.expanded = 0;
        self.generated = 0;
    }

    /// The mark of every cell: [`UNSEEN`], [`OPEN`] or [`CLOSED`].
    pub fn marks(&self) -> &[u8] {
        &self.mark
    }

    /// Cost from the start to a cell found so far (infinite if unseen).
    pub fn g(&self, cell: usize) -> f64 {
        self.g.get(cell).copied().unwrap_or(f64::INFINITY)
    }
}

/// What one step of the search did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// A node was expanded.
    Expanded(usize),
    /// The goal was taken off the open set: the path is optimal (for an admissible heuristic).
    Found,
    /// The open set is empty: the goal cannot be reached.
    Exhausted,
}

/// One A* search from `start` to `goal`, steppable one expansion at a time.
pub struct Search<'a> {
    state: &'a mut SearchState,
    passable: &'a [bool],
    moves: &'a Moves,
    goal: usize,
    goal_rc: (usize, usize),
    heuristic: Heuristic,
    done: Option<Step>,
}

impl<'a> Search<'a> {
    /// Starts a search; `passable` and `moves` describe the grid.
    pub fn new(
        state: &'a mut SearchState,
        passable: &'a [bool],
        moves: &'a Moves,
        start: usize,
        goal: usize,
        heuristic: Heuristic,
    ) -> Search<'a> {
        state.prepare(passable.len());
        let cols = moves.cols;
        let mut s = Search {
            state,
            passable,
            moves,
            goal,
            goal_rc: (goal / cols, goal % cols),
            heuristic,
            done: None,
        };
        let h = s.h(start);
        let st = &mut s.state;
        st.g[start] = 0.0;
        st.mark[start] = OPEN;
        st.touched.push(start as u32);
        st.heap.push(Entry {
            f: h,
            g: 0.0,
            cell: start as u32,
        });
        st.generated = 1;
        s
    }

    #[inline(always)]
    fn h(&self, cell: usize) -> f64 {
        let cols = self.moves.cols;
        let (r, c) = (cell / cols, cell % cols);
        self.heuristic
            .estimate(r.abs_diff(self.goal_rc.0), c.abs_diff(self.goal_rc.1))
    }

    /// Expands the best open node (or reports that the search has ended).
    #[inline]
    pub fn step(&mut self) -> Step {
        if let Some(done) = self.done {
            return done;
        }
        loop {
            let Some(e) = self.state.heap.pop() else {
                self.done = Some(Step::Exhausted);
                return Step::Exhausted;
            };
            let cell = e.cell as usize;
            // Lazy deletion: skip entries superseded by a cheaper push.
            if self.state.mark[cell] == CLOSED || e.g > self.state.g[cell] {
                continue;
            }
            self.state.mark[cell] = CLOSED;
            self.state.expanded += 1;
            if cell == self.goal {
                self.done = Some(Step::Found);
                return Step::Found;
            }
            let g = e.g;
            let (passable, moves) = (self.passable, self.moves);
            moves.for_each(passable, cell, |n, cost| {
                let st = &mut *self.state;
                if st.mark[n] == CLOSED {
                    return;
                }
                let ng = g + cost;
                if ng < st.g[n] {
                    if st.mark[n] == UNSEEN {
                        st.touched.push(n as u32);
                    }
                    st.g[n] = ng;
                    st.parent[n] = cell as u32;
                    st.mark[n] = OPEN;
                    st.generated += 1;
                    let cols = moves.cols;
                    let h = self.heuristic.estimate(
                        (n / cols).abs_diff(self.goal_rc.0),
                        (n % cols).abs_diff(self.goal_rc.1),
                    );
                    st.heap.push(Entry {
                        f: ng + h,
                        g: ng,
                        cell: n as u32,
                    });
                }
            });
            return Step::Expanded(cell);
        }
    }

    /// Runs to the end, giving the observer a snapshot every `observer.astar_every()`
    /// expansions. Returns `None` if the observer cancelled.
    pub fn run<O: Observer + ?Sized>(&mut self, observer: &mut O) -> Option<Step> {
        match observer.astar_every() {
            None => loop {
                match self.step() {
                    Step::Expanded(_) => {}
                    end => return Some(end),
                }
            },
            Some(every) => {
                let every = every.max(1);
                loop {
                    match self.step() {
                        Step::Expanded(_) => {
                            if self.state.expanded.is_multiple_of(every)
                                && observer.astar_snapshot(self.state.marks()) == super::Flow::Stop
                            {
                                return None;
                            }
                        }
                        end => {
                            observer.astar_finished(self.state.marks());
                            return Some(end);
                        }
                    }
                }
            }
        }
    }

    /// The search memory (marks, counters).
    pub fn state(&self) -> &SearchState {
        self.state
    }

    /// The path (start first) and its length, once the goal has been found.
    pub fn path(&self) -> Option<(Vec<usize>, f64)> {
        if self.done != Some(Step::Found) {
            return None;
        }
        let mut path = vec![self.goal];
        let mut c = self.goal;
        while self.state.parent[c] != NO_PARENT {
            c = self.state.parent[c] as usize;
            path.push(c);
        }
        path.reverse();
        Some((path, self.state.g[self.goal]))
    }
}
