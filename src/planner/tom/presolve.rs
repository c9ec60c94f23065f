//! The coarse pre-solve's maps: which coarse copy of a leg's map TOM solves
//! first, between which coarse cells, and which fine cells it hands over to
//! be painted in; and the shortest path that checks a copy against the fine
//! map. [`super::optimize`] runs the coarse leg and carries its field.

use crate::map::{Cell, Map, Pos};
use crate::planner::astar::{SearchState, with_state_for};
use crate::planner::grid::{Connectivity, Corners, Grid, path_length};
use crate::planner::{CancelOnly, Observer, PlanError};

/// The shortest (on terrain: cheapest) 8-connected, corner-cutting path
/// between two cells and its length in elements (the channel the mass must
/// build), or `None`. The search asks
/// `observer` to cancel every 4096 expansions (a million-cell search takes
/// ~50 ms).
pub(super) fn shortest_path<O: Observer + ?Sized>(
    map: &Map,
    a: Pos,
    b: Pos,
    observer: &O,
) -> Result<Option<(Vec<Pos>, f64)>, PlanError> {
    let grid = Grid::new(map, Connectivity::Eight, Corners::Cut);
    if !grid.is_passable(a) || !grid.is_passable(b) {
        return Ok(None);
    }
    if observer.cancelled() {
        return Err(PlanError::Cancelled);
    }
    let check = || observer.cancelled();
    // On big maps the search's memory goes when it is done instead of
    // staying with the thread: the leg's solver is set up next.
    let found = with_state_for(
        map.rows() * map.cols(),
        &check,
        |state: &mut SearchState| {
            let mut search = grid.search(state, grid.index(a), grid.index(b), grid.heuristic());
            search.run(&mut CancelOnly(&check)).map(|_| search.path())
        },
    );
    let Some(Some(found)) = found else {
        return Err(PlanError::Cancelled);
    };
    Ok(found.map(|(cells, l)| {
        let cells: Vec<Pos> = cells.into_iter().map(|i| grid.pos(i)).collect();
        let l = if grid.uniform() {
            l
        } else {
            path_length(&cells)
        };
        (cells, l)
    }))
}

/// The coarse map keeps the leg's way when its geodesic (in fine elements)
/// is within this share of the fine one's.
const UNFAITHFUL: f64 = 0.25;

/// The first mass bound, as a multiple of the geodesic distance, where the
/// coarse map does not keep the leg's way: a channel three elements wide
/// (TOM's channels settle two to three elements wide; the filter spreads a
/// cell's sensitivity over its neighbours). The shipped depot's far-apart leg
/// runs through a strip outside the building wall and a diagonal squeeze;
/// from 1.5 it needed three raises (158 iterations), from 2.6 none (35).
pub(super) const UNFAITHFUL_MASS_FACTOR: f64 = 3.0;

/// The coarse leg to solve before a leg, or why there is none.
pub(super) enum CoarseLegPlan {
    /// Solve `leg` on `map` (its ends marked), whose shortest path is `path`.
    Solve {
        map: Map,
        leg: CoarseLeg,
        path: Option<(Vec<Pos>, f64)>,
    },
    /// The coarse map does not keep the leg's way.
    Unfaithful,
    /// Nothing to learn (too small, or the ends in one block).
    None,
}

/// The coarse leg of `start -> goal` on `map` coarsened by 2, given the
/// leg's fine shortest path and its length. Where coarsening closes a narrow
/// passage at an end (a real map's start in a pocket), the coarse leg runs
/// between the first and the last coarse cells of the fine shortest path
/// that the coarse map joins, and the fine path's cells beyond them are
/// handed over to be painted in. Where forcing the ends' blocks free joins
/// them through a wall, it is on the leak-free copy instead ([`leak_free`]).
pub(super) fn coarse_leg<O: Observer + ?Sized>(
    map: &Map,
    start: Pos,
    goal: Pos,
    (path, fine_length): (&[Pos], f64),
    observer: &O,
) -> Result<CoarseLegPlan, PlanError> {
    let Ok(mut coarse) = map.coarsen(2) else {
        return Ok(CoarseLegPlan::None);
    };
    // Only this leg's ends matter: other special cells become free.
    coarse.clear_special();
    let (cs, cg) = (half(start), half(goal));
    if cs == cg {
        return Ok(CoarseLegPlan::None);
    }
    // The coarse ends are free cells even where their blocks hold an obstacle.
    let (was_s, was_g) = (coarse.get(cs), coarse.get(cg));
    coarse.set(cs, Cell::Start);
    coarse.set(cg, Cell::Goal);
    let mut leg = CoarseLeg {
        start: cs,
        goal: cg,
        paint: Vec::new(),
        fine_length,
        leak_free: false,
    };
    // The coarse leg's shortest path, handed down: the coarse leg would
    // search it again.
    let mut known = shortest_path(&coarse, cs, cg, observer)?;
    let forced = known.as_ref().map_or(f64::INFINITY, |(_, l)| *l);
    // A coarse map that does not keep the leg's way (a passage in the middle
    // closed, a wall opened where an end's block was forced free) says
    // nothing about the fine field: its channel would run elsewhere. Where
    // the ends do not join, the leg is anchored on the fine path; where they
    // join too closely (the shipped depot's ends sit in pockets outside its
    // outer wall: 292 elements for a fine path of 1335), the coarse copy is
    // built leak-free (`planner::coarse`).
    let faithful =
        |coarse_geodesic: f64, fine: f64| (2.0 * coarse_geodesic - fine).abs() <= UNFAITHFUL * fine;
    if !faithful(forced, fine_length) {
        let alternative = if forced.is_finite() {
            leak_free(map, start, goal, path)
        } else {
            for (p, was) in [(cs, was_s), (cg, was_g)] {
                if let Some(c) = was {
                    coarse.set(p, c);
                }
            }
            anchored(&coarse, path, observer)?.map(|a| (coarse, a))
        };
        let Some((mut alt, a)) = alternative else {
            return Ok(if forced.is_finite() {
                CoarseLegPlan::Unfaithful
            } else {
                CoarseLegPlan::None
            });
        };
        alt.set(a.start, Cell::Start);
        alt.set(a.goal, Cell::Goal);
        if observer.cancelled() {
            return Err(PlanError::Cancelled);
        }
        known = shortest_path(&alt, a.start, a.goal, observer)?;
        let g = known.as_ref().map_or(f64::INFINITY, |(_, l)| *l);
        if !faithful(g, a.fine_length) {
            return Ok(CoarseLegPlan::Unfaithful);
        }
        coarse = alt;
        leg = a;
    }
    Ok(CoarseLegPlan::Solve {
        map: coarse,
        leg,
        path: known,
    })
}

/// A cell's block on the map coarsened by 2.
fn half(p: Pos) -> Pos {
    (p.0 / 2, p.1 / 2)
}

/// The coarse leg: its ends, the fine cells beyond them that the fine grid
/// starts as material, and the fine path's length between them.
pub(super) struct CoarseLeg {
    pub(super) start: Pos,
    pub(super) goal: Pos,
    pub(super) paint: Vec<Pos>,
    pub(super) fine_length: f64,
    /// Whether the coarse map is the leak-free copy: one whose blocks join
    /// where the fine grid does only round a corner, so that its field,
    /// carried, may be broken there ([`leak_free`]).
    pub(super) leak_free: bool,
}

/// The coarse leg anchored on the fine shortest path (`coarse`, the block
/// copy, with no start or goal): it runs between the first and the last blocks of the
/// path that the coarse map joins to the path's middle, and the fine path's
/// cells beyond them are painted in. `None` when no such pair of distinct
/// blocks exists.
fn anchored<O: Observer + ?Sized>(
    coarse: &Map,
    path: &[Pos],
    observer: &O,
) -> Result<Option<CoarseLeg>, PlanError> {
    let grid = Grid::new(coarse, Connectivity::Eight, Corners::Cut);
    let mid = path.len() / 2;
    let Some(anchor) = (0..path.len())
        .map(|k| {
            if k % 2 == 0 {
                mid + k / 2
            } else {
                mid.wrapping_sub(k / 2 + 1)
            }
        })
        .filter(|&i| i < path.len())
        .map(|i| half(path[i]))
        .find(|&p| grid.is_passable(p))
    else {
        return Ok(None);
    };
    if observer.cancelled() {
        return Err(PlanError::Cancelled);
    }
    let reach = grid.distances_from(anchor);
    let Some((first, last, paint)) = beyond(path, |p| reach[grid.index(half(*p))].is_finite())
    else {
        return Ok(None);
    };
    let (start, goal) = (half(path[first]), half(path[last]));
    if start == goal {
        return Ok(None);
    }
    Ok(Some(CoarseLeg {
        start,
        goal,
        paint,
        fine_length: path_length(&path[first..=last]),
        leak_free: false,
    }))
}

/// The first and the last cells of `path` that `joins`, and the path's cells
/// before the first and after the last (to be painted in); `None` when no
/// cell joins.
fn beyond(path: &[Pos], joins: impl Fn(&Pos) -> bool) -> Option<(usize, usize, Vec<Pos>)> {
    let first = path.iter().position(&joins)?;
    let last = path.iter().rposition(&joins)?;
    let mut paint = path[..first].to_vec();
    paint.extend_from_slice(&path[last + 1..]);
    Some((first, last, paint))
}

/// The leg on the leak-free coarse copy of `map` built along the leg's
/// shortest path `path` ([`crate::planner::coarse::Coarse::along`]): a block
/// conducts for the piece of its free cells the path takes (else its
/// largest), and two blocks touch only where the fine grid joins them or the
/// path steps from one to the other round a corner. Its ends are the blocks
/// standing for the leg's ends; the fine path's cells up to the first (and
/// from the last) that a conducting block stands for are painted in. `None`
/// when an end has no block or both share one.
fn leak_free(map: &Map, start: Pos, goal: Pos, path: &[Pos]) -> Option<(Map, CoarseLeg)> {
    let grid = Grid::new(map, Connectivity::Eight, Corners::Cut);
    let along: Vec<usize> = path.iter().map(|&p| grid.index(p)).collect();
    let mut coarse = crate::planner::coarse::Coarse::along(&grid, 2, &along);
    let (s, g) = (coarse.end(&grid, start)?, coarse.end(&grid, goal)?);
    if s == g {
        return None;
    }
    coarse.reconnect(&grid, s, g);
    let (_, _, paint) = beyond(path, |p| coarse.in_main(grid.index(*p)))?;
    let leg = CoarseLeg {
        start: s,
        goal: g,
        paint,
        fine_length: path_length(path),
        leak_free: true,
    };
    Some((coarse.map, leg))
}
