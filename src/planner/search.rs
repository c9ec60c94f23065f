//! What the three searches of the A* family (A*, JPS, Theta*) share: one
//! step type ([`Step`]), one trait a steppable search implements
//! ([`Expand`]), one observed loop ([`observe`]: cancellation asked first and
//! every [`POLL`] expansions, the record handed to the observer at the end) and one
//! leg planner for all three ([`SearchLegs`] over a [`Family`]).
//!
//! A search of the family is written once, as a step: expand the best open
//! node. Everything around the step (how often to ask whether to stop, what
//! an observer sees, the thread's kept memory, the counters, the leg's
//! outcome) lives here, so a new search is one file: its state, its step,
//! and a [`Family`] that starts it.
//!
//! ```
//! use tomstar::planner::astar::SearchState;
//! use tomstar::planner::grid::{Connectivity, Corners, Moves};
//! use tomstar::planner::heuristic::Heuristic;
//! use tomstar::planner::search::{Expand, Step, observe};
//! use tomstar::planner::NoObserver;
//!
//! let passable = [true; 9];
//! let moves = Moves::new(3, 3, Connectivity::Eight, Corners::NoCut);
//! let mut state = SearchState::default();
//! let mut search = tomstar::planner::astar::Search::new(&mut state, &passable, &moves, 0, 8, Heuristic::Octile);
//! // One expansion by hand, then the rest under an observer that never stops it.
//! assert_eq!(search.step(), Step::Expanded(0));
//! assert_eq!(observe(&mut search, &mut NoObserver), Some(Step::Found));
//! assert_eq!(search.expanded(), 3); // the start, the centre, the goal
//! ```

use super::grid::Grid;
use super::heuristic::Heuristic;
use super::leg::{Leg, LegOutcome, LegPlanner};
use super::memory::Memory;
use super::record::SearchRecord;
use super::{Observer, PlanError, PlanResult, PlannerKind};
use crate::map::{Pos, Problem};
use std::cell::RefCell;
use std::thread::LocalKey;

/// What one step of a search did, or how it ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// A node (A*: a cell; JPS: a jump point) was expanded.
    Expanded(usize),
    /// The goal was taken off the open set: the search has its path.
    Found,
    /// The open set is empty: the goal cannot be reached.
    Exhausted,
}

/// Expansions between two questions to the observer whether to stop: about
/// 0.3 ms of A* on this machine, far inside the editor's 100 ms cancel bound,
/// and rare enough to cost nothing in the loop.
pub const POLL: u64 = 4096;

/// A search that runs one expansion at a time (A*'s [`super::astar::Search`],
/// [`super::jps::JpsSearch`], [`super::theta::ThetaSearch`]).
pub trait Expand {
    /// Expands the best open node, or says that the search has ended (and
    /// keeps saying so).
    fn step(&mut self) -> Step;

    /// Up to `n` expansions; the end if it came first. A search may give
    /// this a faster loop than `n` calls of [`Expand::step`] (A* chooses its
    /// uniform or costed loop once here, not per expansion).
    fn steps(&mut self, n: u64) -> Option<Step> {
        for _ in 0..n {
            match self.step() {
                Step::Expanded(_) => {}
                end => return Some(end),
            }
        }
        None
    }

    /// Runs to the end unobserved: [`Step::Found`] or [`Step::Exhausted`].
    fn finish(&mut self) -> Step {
        loop {
            if let Some(end) = self.steps(u64::MAX) {
                return end;
            }
        }
    }

    /// The search's memory: its nodes, counters and expansion log.
    fn memory(&self) -> &Memory;

    /// The same, to change.
    fn memory_mut(&mut self) -> &mut Memory;

    /// Nodes expanded so far.
    fn expanded(&self) -> u64 {
        self.memory().expanded
    }

    /// Nodes put on the open set so far.
    fn generated(&self) -> u64 {
        self.memory().generated
    }

    /// Records up to `limit` expansions from now on (0: none), for a replay.
    fn record_limit(&mut self, limit: usize) {
        self.memory_mut().log.set_limit(limit);
    }

    /// What the search did, in order (empty unless recorded); by default
    /// its memory's record ([`Memory::record`]).
    fn record(&self) -> SearchRecord<'_> {
        self.memory().record()
    }

    /// The path found (cells, or Theta*'s waypoints, `from` first) and its
    /// length, once the search has ended with [`Step::Found`].
    fn route(&self, grid: &Grid) -> Option<(Vec<Pos>, f64)>;
}

/// Runs `search` to its end under `observer`: asks [`Observer::cancelled`]
/// before it starts and every [`POLL`] expansions, records as [`Observer::record_limit`] says and
/// hands the record to [`Observer::search_finished`] at the end. `None` when
/// the observer said stop.
pub fn observe<S: Expand + ?Sized, O: Observer + ?Sized>(
    search: &mut S,
    observer: &mut O,
) -> Option<Step> {
    let limit = observer.record_limit();
    search.record_limit(limit);
    // Asked first too: a leg of a few hundred expansions (stopovers) would
    // otherwise never ask, and a plan of many such legs could not be stopped.
    if observer.cancelled() {
        return None;
    }
    loop {
        if let Some(end) = search.steps(POLL) {
            if limit > 0 {
                observer.search_finished(search.record());
            }
            return Some(end);
        }
        if observer.cancelled() {
            return None;
        }
    }
}

/// One search of the family as the leg planner starts it.
pub trait Family {
    /// The search memory a thread keeps between runs (repeats, legs,
    /// benchmark loops): a new run resets only the cells the last one touched.
    type State: Default + 'static;
    /// A running search, borrowing the family's set-up and the memory.
    type Search<'a>: Expand
    where
        Self: 'a;

    /// Which planner this is (the result's `planner`).
    const KIND: PlannerKind;

    /// This thread's kept memory for the search.
    fn memory() -> &'static LocalKey<RefCell<Self::State>>;

    /// Starts a search of `leg` on `grid` in `state`; `trace`: the run is
    /// recorded, so whatever only a replay needs (JPS's scanned cells) is kept.
    fn begin<'a>(
        &'a self,
        grid: &'a Grid,
        state: &'a mut Self::State,
        leg: Leg,
        trace: bool,
    ) -> Self::Search<'a>;

    /// The heuristic (A*'s choice; JPS octile, Theta* Euclidean: `None`).
    fn heuristic(&self) -> Option<Heuristic> {
        None
    }

    /// Whether the lengths are the grid's optimum.
    fn admissible(&self) -> bool;
}

/// The one leg planner of the A* family: a search per leg in this thread's
/// kept memory, its expansions and generations summed over the legs.
pub struct SearchLegs<F> {
    family: F,
    expanded: u64,
    generated: u64,
}

impl<F: Family> SearchLegs<F> {
    /// The legs of `family`'s search.
    pub fn new(family: F) -> SearchLegs<F> {
        SearchLegs {
            family,
            expanded: 0,
            generated: 0,
        }
    }
}

impl<F: Family> LegPlanner for SearchLegs<F> {
    fn kind(&self) -> PlannerKind {
        F::KIND
    }

    fn heuristic(&self) -> Option<Heuristic> {
        self.family.heuristic()
    }

    fn admissible(&self) -> bool {
        self.family.admissible()
    }

    fn complete(&self) -> bool {
        true
    }

    fn plan_leg<O: Observer + ?Sized>(
        &mut self,
        _problem: &Problem,
        grid: &Grid,
        leg: Leg,
        observer: &mut O,
    ) -> Result<LegOutcome, PlanError> {
        let trace = observer.record_limit() > 0;
        let family = &self.family;
        let (found, expanded, generated) = super::with_thread_state(F::memory(), |state| {
            let mut search = family.begin(grid, state, leg, trace);
            let end = observe(&mut search, observer).ok_or(PlanError::Cancelled)?;
            let found = (end == Step::Found).then(|| search.route(grid)).flatten();
            Ok((found, search.expanded(), search.generated()))
        })?;
        self.expanded += expanded;
        self.generated += generated;
        Ok(LegOutcome {
            length: found.as_ref().map_or(0.0, |f| f.1),
            path: found.map(|f| f.0),
            work: expanded,
            detail: None,
        })
    }

    fn finish(self, result: &mut PlanResult) {
        result.expanded = Some(self.expanded);
        result.generated = Some(self.generated);
    }
}
