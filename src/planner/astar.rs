//! A* on the occupancy grid (Dijkstra is its zero-heuristic case).
//!
//! Search state lives in flat arrays indexed by cell (`g`, `parent`, `mark`) and
//! an open set with lazy deletion (a bucketed queue, [`super::open`]); nothing is hashed and nothing is allocated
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
//! assert_eq!(search.finish(), Step::Found);
//! let (path, length) = search.path().unwrap();
//! assert_eq!(path.first(), Some(&0));
//! assert_eq!(path.last(), Some(&8));
//! // No corner cutting past the obstacle: four straight steps around it.
//! assert_eq!(length, 4.0);
//! ```

use super::Observer;
use super::grid::{Grid, Moves};
use super::heuristic::Heuristic;
use super::leg::Leg;
use super::open::{Entry, OpenSet};
pub use super::record::SearchRecord;
pub use super::search::Step;
use super::search::{Expand, Family};
use crate::map::Pos;

use super::memory::{self, Memory, NO_PARENT, Node};
/// The marks of a cell in the search memory (defined with it).
pub use super::memory::{CLOSED, OPEN, UNSEEN};

/// Reusable search memory for one grid size: the family's [`Memory`] (it
/// derefs to it: `state.expanded`, `state.marks()`) and A*'s open set.
#[derive(Default)]
pub struct SearchState {
    memory: Memory,
    heap: OpenSet,
    stack: Vec<u32>,
    current_f: u64,
}

memory::derefs_to_memory!(SearchState);

impl SearchState {
    fn prepare(&mut self, cells: usize) {
        self.memory.prepare(cells, false);
        self.stack.clear();
        self.current_f = 0;
    }
}

thread_local! {
    /// Search memory kept per thread between runs (repeats, the editor's jobs,
    /// benchmark loops): a new run only resets the cells the last one touched.
    static STATE: std::cell::RefCell<SearchState> = std::cell::RefCell::new(SearchState::default());
}

/// Runs `f` with this thread's reusable search memory (fresh memory when the
/// thread's is already in use, e.g. a planner started from an observer).
pub fn with_state<R>(f: impl FnOnce(&mut SearchState) -> R) -> R {
    super::with_thread_state(&STATE, f)
}

/// Grids of at least this many cells (about 1450x1450) are searched with
/// memory of their own by [`with_state_for`]. At 2040x2040 TOM's peak is
/// then 0.47 GB instead of 0.59 (its path read-offs: 46 -> 128 ms).
pub const FRESH_SEARCH_CELLS: usize = 1 << 21;

/// Runs `f` with search memory readied for `cells` cells: the thread's
/// ([`with_state`]) on smaller grids; on grids of [`FRESH_SEARCH_CELLS`] or
/// more a memory of its own, freed when `f` returns, so a big map's 16
/// bytes a cell (266 MB at 4080x4080) are not kept beside whatever runs
/// next (TOM's solver, between its path read-offs). `None` when `cancelled`
/// said stop before the memory was readied.
pub fn with_state_for<R>(
    cells: usize,
    cancelled: &dyn Fn() -> bool,
    f: impl FnOnce(&mut SearchState) -> R,
) -> Option<R> {
    let run = |state: &mut SearchState| state.ready(cells, cancelled).then(|| f(state));
    if cells >= FRESH_SEARCH_CELLS {
        release_thread_state();
        run(&mut SearchState::default())
    } else {
        with_state(run)
    }
}

/// Gives back the memory this thread's searches keep between runs (a
/// smaller grid's nodes and open set: after TOM's coarse pre-solve of a
/// 4080x4080 map, those of its copies under [`FRESH_SEARCH_CELLS`]), so a
/// big run does not carry it beside its own. The next small search makes it
/// anew.
pub fn release_thread_state() {
    STATE.with(|cell| {
        if let Ok(mut state) = cell.try_borrow_mut() {
            *state = SearchState::default();
        }
    });
}

/// One A* search from `start` to `goal`, steppable one expansion at a time.
pub struct Search<'a> {
    state: &'a mut SearchState,
    passable: &'a [bool],
    moves: &'a Moves,
    /// Cell costs ([`crate::terrain`]'s rule: a step costs its length times the
    /// mean of its two cells' costs); `None`: every cell costs 1, and the loop
    /// is the uniform one, with no cost read per neighbour.
    costs: Option<&'a [f32]>,
    /// The least cell cost: the heuristic is scaled by it, so it stays admissible.
    least: f64,
    goal: usize,
    goal_rc: (usize, usize),
    heuristic: Heuristic,
    /// Whether nodes at the current minimum f may wait on the LIFO stack: only
    /// for consistent heuristics. With an inconsistent one (Manhattan,
    /// 8-connected) f can drop along a path, and LIFO order would close cells
    /// early at a worse g than f order does.
    use_stack: bool,
    done: Option<Step>,
}

impl<'a> Search<'a> {
    /// Starts a search on uniform ground; `passable` and `moves` describe the grid.
    pub fn new(
        state: &'a mut SearchState,
        passable: &'a [bool],
        moves: &'a Moves,
        start: usize,
        goal: usize,
        heuristic: Heuristic,
    ) -> Search<'a> {
        Search::costed(state, passable, moves, None, start, goal, heuristic)
    }

    /// Starts a search over cell costs (`Some((costs, least))`: a cost per cell
    /// and the least cost of a passable cell, which scales the heuristic); with
    /// `None`, as [`Search::new`].
    ///
    /// ```
    /// use tomstar::planner::astar::{SearchState, Search, Step};
    /// use tomstar::planner::grid::{Moves, Connectivity, Corners};
    /// use tomstar::planner::heuristic::Heuristic;
    ///
    /// // A 2x3 grid whose top middle cell costs 5: the path dips under it.
    /// let passable = [true; 6];
    /// let costs = [1.0, 5.0, 1.0, 1.0, 1.0, 1.0];
    /// let moves = Moves::new(2, 3, Connectivity::Four, Corners::Cut);
    /// let mut state = SearchState::default();
    /// let mut s = Search::costed(&mut state, &passable, &moves, Some((&costs, 1.0)), 0, 2, Heuristic::Manhattan);
    /// assert_eq!(s.finish(), Step::Found);
    /// let (path, cost) = s.path().unwrap();
    /// assert_eq!(path, vec![0, 3, 4, 5, 2]);
    /// assert_eq!(cost, 4.0);
    /// ```
    pub fn costed(
        state: &'a mut SearchState,
        passable: &'a [bool],
        moves: &'a Moves,
        costs: Option<(&'a [f32], f64)>,
        start: usize,
        goal: usize,
        heuristic: Heuristic,
    ) -> Search<'a> {
        state.prepare(passable.len());
        let cols = moves.cols();
        let mut s = Search {
            state,
            passable,
            moves,
            costs: costs.map(|c| c.0),
            least: costs.map_or(1.0, |c| c.1),
            goal,
            goal_rc: (goal / cols, goal % cols),
            heuristic,
            use_stack: heuristic.admissible(moves.connectivity()),
            done: None,
        };
        let h = s.h(start);
        let st = &mut s.state;
        st.memory.nodes[start].set_g(0.0);
        st.memory.nodes[start].mark = OPEN;
        st.memory.touched.push(start as u32);
        // Buckets 1/16 of the cheapest step wide. On uniform ground a push
        // rises at most two diagonal steps above the last pop; over costs the
        // dearest step is unknown here: the ring takes its largest size, and
        // pushes beyond it wait in the open set's overflow heap.
        let unit = s.least;
        let span = if s.costs.is_some() {
            f64::INFINITY
        } else {
            2.0 * std::f64::consts::SQRT_2 * unit
        };
        st.heap.reset(h, unit / 16.0, span);
        st.heap.push(Entry::new(h, 0.0, start));
        st.memory.generated = 1;
        s
    }

    #[inline(always)]
    fn h(&self, cell: usize) -> f64 {
        let cols = self.moves.cols();
        let (r, c) = (cell / cols, cell % cols);
        // x * 1.0 == x: on uniform ground the estimate is the plain one.
        self.least
            * self
                .heuristic
                .estimate(r.abs_diff(self.goal_rc.0), c.abs_diff(self.goal_rc.1))
    }

    /// Expands the best open node (or reports that the search has ended).
    #[inline]
    pub fn step(&mut self) -> Step {
        // One branch per expansion picks the loop: the uniform one reads no costs.
        if self.costs.is_some() {
            self.step_with::<true>()
        } else {
            self.step_with::<false>()
        }
    }

    #[inline(always)]
    fn step_with<const COSTED: bool>(&mut self) -> Step {
        if let Some(done) = self.done {
            return done;
        }
        loop {
            // Nodes generated at the current minimum f wait on a LIFO stack
            // instead of the heap: they are next in f order anyway, and the
            // newest is the deepest (the large-g tie preference). On open ground
            // most nodes never touch the heap.
            let cell = match self.state.stack.pop() {
                Some(c) => c as usize,
                None => {
                    let nodes = &self.state.memory.nodes;
                    let popped = self
                        .state
                        .heap
                        .pop_skipping(|e| nodes[e.cell()].mark == CLOSED);
                    let Some(e) = popped else {
                        self.done = Some(Step::Exhausted);
                        return Step::Exhausted;
                    };
                    // Equal in exact arithmetic often differs in the last bits
                    // (sums of sqrt 2): a 1e-12 relative slack keeps the stack in
                    // use; it bounds the length error by 1e-12 of the optimum.
                    self.state.current_f = (f64::from_bits(e.f_bits()) * (1.0 + 1e-12)).to_bits();
                    e.cell()
                }
            };
            // Lazy deletion: a cheaper push of the same cell has a smaller f
            // (same h), so it was popped first and closed the cell.
            if self.state.memory.nodes[cell].mark == CLOSED {
                continue;
            }
            self.state.memory.nodes[cell].mark = CLOSED;
            self.state.memory.expanded += 1;
            if cell == self.goal {
                let st = &mut *self.state;
                st.memory.note_expansion(cell);
                self.done = Some(Step::Found);
                return Step::Found;
            }
            let g = self.state.memory.nodes[cell].g();
            let (passable, moves) = (self.passable, self.moves);
            let (heuristic, goal_rc, use_stack) = (self.heuristic, self.goal_rc, self.use_stack);
            let (costs, least, here): (&[f32], f64, f64) = match self.costs {
                Some(c) if COSTED => (c, self.least, 0.5 * f64::from(c[cell])),
                _ => (&[], 1.0, 0.0),
            };
            let st = &mut *self.state;
            // The legal moves first, into a buffer on the stack, then one loop
            // over them: the body is compiled once, not once per direction.
            let mut next = [(0usize, 0usize, 0usize, 0.0f64); 8];
            let mut count = 0;
            moves.for_each_rc(passable, cell, |n, nr, nc, length| {
                next[count] = (n, nr, nc, length);
                count += 1;
            });
            for &(n, nr, nc, length) in &next[..count] {
                let node = &mut st.memory.nodes[n];
                if node.mark == CLOSED {
                    continue;
                }
                // A step costs its length times the mean of its cells' costs.
                let ng = if COSTED {
                    g + length * (here + 0.5 * f64::from(costs[n]))
                } else {
                    g + length
                };
                if ng < node.g() {
                    if node.mark == UNSEEN {
                        st.memory.touched.push(n as u32);
                    }
                    *node = Node::new(ng, cell as u32, OPEN);
                    st.memory.generated += 1;
                    let h = heuristic.estimate(nr.abs_diff(goal_rc.0), nc.abs_diff(goal_rc.1));
                    let f = if COSTED { ng + least * h } else { ng + h };
                    if use_stack && f.to_bits() <= st.current_f {
                        st.stack.push(n as u32);
                    } else {
                        st.heap.push(Entry::new(f, ng, n));
                    }
                }
            }
            st.memory.note_expansion(cell);
            return Step::Expanded(cell);
        }
    }

    /// Runs to the end unobserved: [`Step::Found`] or [`Step::Exhausted`].
    pub fn finish(&mut self) -> Step {
        Expand::finish(self)
    }

    /// Up to `n` expansions in the uniform or the costed loop, chosen once.
    fn steps_with<const COSTED: bool>(&mut self, n: u64) -> Option<Step> {
        for _ in 0..n {
            match self.step_with::<COSTED>() {
                Step::Expanded(_) => {}
                end => return Some(end),
            }
        }
        None
    }

    /// Runs to the end under `observer` ([`super::search::observe`]): `None`
    /// if it said stop.
    pub fn run<O: Observer + ?Sized>(&mut self, observer: &mut O) -> Option<Step> {
        super::search::observe(self, observer)
    }

    /// The search memory (marks, counters).
    pub fn state(&self) -> &SearchState {
        self.state
    }

    /// The cost of the path (its length on uniform ground) once the goal has
    /// been found, without building the path (a scenario checks lengths only).
    pub fn cost(&self) -> Option<f64> {
        (self.done == Some(Step::Found)).then(|| self.state.memory.nodes[self.goal].g())
    }

    /// The path (start first) and its cost (its length on uniform ground),
    /// once the goal has been found.
    pub fn path(&self) -> Option<(Vec<usize>, f64)> {
        if self.done != Some(Step::Found) {
            return None;
        }
        let mut path = vec![self.goal];
        let mut c = self.goal;
        while self.state.memory.nodes[c].parent() != NO_PARENT {
            c = self.state.memory.nodes[c].parent() as usize;
            path.push(c);
        }
        path.reverse();
        Some((path, self.state.memory.nodes[self.goal].g()))
    }
}

impl Expand for Search<'_> {
    fn step(&mut self) -> Step {
        Search::step(self)
    }

    fn steps(&mut self, n: u64) -> Option<Step> {
        // The loop is chosen once per batch, not per expansion.
        if self.costs.is_some() {
            self.steps_with::<true>(n)
        } else {
            self.steps_with::<false>(n)
        }
    }

    fn memory(&self) -> &Memory {
        self.state
    }

    fn memory_mut(&mut self) -> &mut Memory {
        self.state
    }

    fn route(&self, grid: &Grid) -> Option<(Vec<Pos>, f64)> {
        let (cells, cost) = self.path()?;
        let cells: Vec<Pos> = cells.into_iter().map(|i| grid.pos(i)).collect();
        // On uniform ground the search's cost is the length, summed in the
        // same order as path_length would; over costs it is the cost.
        let length = if grid.uniform() {
            cost
        } else {
            super::grid::path_length(&cells)
        };
        Some((cells, length))
    }
}

/// A* (and Dijkstra, its zero heuristic) with its settings, as the leg
/// planner ([`super::search::SearchLegs`]) starts it.
pub struct AStar(pub super::AStarParams);

impl Family for AStar {
    type State = SearchState;
    type Search<'a> = Search<'a>;
    const KIND: super::PlannerKind = super::PlannerKind::AStar;

    fn memory() -> &'static std::thread::LocalKey<std::cell::RefCell<SearchState>> {
        &STATE
    }

    fn begin<'a>(
        &'a self,
        grid: &'a Grid,
        state: &'a mut SearchState,
        leg: Leg,
        _trace: bool,
    ) -> Search<'a> {
        grid.search(
            state,
            grid.index(leg.from),
            grid.index(leg.to),
            self.0.heuristic,
        )
    }

    fn heuristic(&self) -> Option<Heuristic> {
        Some(self.0.heuristic)
    }

    fn admissible(&self) -> bool {
        self.0.heuristic.admissible(self.0.connectivity)
    }
}

/// The searches of a [`Grid`], defined with A* (the grid itself knows no
/// search).
impl Grid {
    /// A search on this grid in the given memory (see [`Search`]).
    pub fn search<'a>(
        &'a self,
        state: &'a mut SearchState,
        start: usize,
        goal: usize,
        heuristic: Heuristic,
    ) -> Search<'a> {
        let costs = self.costs().map(|c| (c, self.least_cost()));
        Search::costed(
            state,
            self.passable(),
            self.moves(),
            costs,
            start,
            goal,
            heuristic,
        )
    }

    /// A cheapest path from `a` to `b` (cells, `a` first) and its cost (on
    /// uniform ground, a shortest path and its length), or `None` when no
    /// path connects them or either cell is blocked or outside.
    pub fn shortest(&self, a: Pos, b: Pos) -> Option<(Vec<Pos>, f64)> {
        if !self.is_passable(a) || !self.is_passable(b) {
            return None;
        }
        let (from, to) = (self.index(a), self.index(b));
        with_state(|state| {
            let mut s = self.search(state, from, to, self.heuristic());
            s.finish();
            s.path()
                .map(|(cells, len)| (cells.into_iter().map(|i| self.pos(i)).collect(), len))
        })
    }

    /// Least costs (on uniform ground: shortest distances) from `from` to
    /// every cell, row-major (infinite where no path leads; all infinite when
    /// `from` is blocked or outside).
    pub fn distances_from(&self, from: Pos) -> Vec<f64> {
        if !self.is_passable(from) {
            return vec![f64::INFINITY; self.passable().len()];
        }
        let from = self.index(from);
        with_state(|state| {
            // An unreachable goal index makes Dijkstra expand everything it can reach.
            let mut s = self.search(state, from, usize::MAX, Heuristic::Dijkstra);
            s.finish();
            (0..self.passable().len()).map(|i| s.state().g(i)).collect()
        })
    }
}
