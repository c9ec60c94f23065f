//! The one multi-leg driver every planner runs under.
//!
//! A problem with stopovers is a chain of legs `start -> stop -> ... -> goal`.
//! The driver chooses the visiting order ([`visiting_points`]), checks that a
//! free path exists where the planner cannot tell by itself, hands each leg to
//! the planner through the small [`LegPlanner`] trait, joins the legs into one
//! path, words every failure the same way for every planner ([`Failure`]), and
//! builds the [`PlanResult`]. A planner only plans one leg. What a leg is and
//! the trait are in [`super::leg`], below the searches, so that a search's
//! file can implement the trait without importing the driver.

use super::grid::Grid;
pub use super::leg::{Failure, Leg, LegOutcome, LegPlanner};
use super::stopover;
use super::{Observer, Outcome, PlanError, PlanResult, Segment};
use crate::map::{Pos, Problem};
use std::time::Instant;

/// The points in visiting order, start first and goal last, or the first
/// point that cannot be reached from the start. With two or more stops the
/// order is the shortest tour ([`stopover::visiting_order`]); the check that
/// every point is reachable comes with it. With fewer, no distances are
/// computed (the legs themselves tell).
pub fn visiting_points(problem: &Problem, grid: &Grid) -> Result<Vec<Pos>, Pos> {
    let stops = &problem.stops;
    let mut points = vec![problem.start];
    points.extend(stops.iter().copied());
    points.push(problem.goal);
    if stops.len() <= 1 {
        return Ok(points);
    }
    let n = points.len();
    let mut dist = vec![vec![f64::INFINITY; n]; n];
    for (i, &p) in points.iter().enumerate().take(n - 1) {
        let d = grid.distances_from(p);
        for (j, &q) in points.iter().enumerate() {
            dist[i][j] = d[grid.index(q)];
            if j < n - 1 {
                dist[j][i] = dist[i][j];
            }
        }
    }
    match stopover::visiting_order(&dist) {
        Some(order) => {
            let mut pts = vec![problem.start];
            pts.extend(order.iter().map(|&i| points[i]));
            pts.push(problem.goal);
            Ok(pts)
        }
        None => {
            let bad = (1..n).find(|&j| !dist[0][j].is_finite()).unwrap_or(1);
            Err(points[bad])
        }
    }
}

/// Plans `problem` leg by leg with `planner` on `grid` and builds the result.
/// `t0` is when planning started (the grid's set-up counts).
pub fn drive<P: LegPlanner, O: Observer + ?Sized>(
    problem: &Problem,
    grid: &Grid,
    mut planner: P,
    observer: &mut O,
    t0: Instant,
) -> Result<PlanResult, PlanError> {
    let mut result = PlanResult {
        planner: planner.kind(),
        heuristic: planner.heuristic(),
        found: false,
        outcome: Outcome::NoPath,
        length: None,
        cost: None,
        path: Vec::new(),
        segments: Vec::new(),
        expanded: None,
        generated: None,
        iterations: None,
        time_ms: 0.0,
        admissible: planner.admissible(),
        message: None,
        tom: None,
        hybrid: None,
    };
    let failure = run_legs(problem, grid, &mut planner, observer, &mut result)?;
    if let Some(f) = failure {
        result.message = Some(f.message(problem));
        result.outcome = match f {
            Failure::Unreachable { .. } | Failure::Cleared { .. } => Outcome::NoPath,
            Failure::PlannerFailed { .. } => Outcome::PlannerFailed,
        };
        result.path.clear();
    } else {
        result.found = true;
        result.outcome = Outcome::Found;
        result.length = Some(result.segments.iter().filter_map(|s| s.length).sum());
        result.cost = Some(result.segments.iter().filter_map(|s| s.cost).sum());
    }
    planner.finish(&mut result);
    result.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(result)
}

/// The legs in order; the joined path goes into `result.path`. Returns the
/// failure that ended the plan, if any.
fn run_legs<P: LegPlanner, O: Observer + ?Sized>(
    problem: &Problem,
    grid: &Grid,
    planner: &mut P,
    observer: &mut O,
    result: &mut PlanResult,
) -> Result<Option<Failure>, PlanError> {
    // A point on a passable cell that the grid blocks lies in the cleared zone.
    let ends = [problem.start, problem.goal];
    if let Some(&at) = ends
        .iter()
        .chain(&problem.stops)
        .find(|&&p| !grid.is_passable(p))
    {
        return Ok(Some(Failure::Cleared { at }));
    }
    let points = match visiting_points(problem, grid) {
        Ok(p) => p,
        Err(to) => {
            return Ok(Some(Failure::Unreachable {
                from: problem.start,
                to,
            }));
        }
    };
    if !planner.complete() {
        // Before any (costly) planning: is there a free path at all? (A search
        // that honours cancel: a million cells take ~50 ms.)
        let check = || observer.cancelled();
        for w in points.windows(2) {
            let reachable = super::astar::with_state(|state| {
                if !state.ready(grid.passable().len(), &check) {
                    return None;
                }
                let mut s =
                    grid.search(state, grid.index(w[0]), grid.index(w[1]), grid.heuristic());
                s.run(&mut super::CancelOnly(&check))
                    .map(|_| s.path().is_some())
            });
            match reachable {
                None => return Err(PlanError::Cancelled),
                Some(false) => {
                    return Ok(Some(Failure::Unreachable {
                        from: w[0],
                        to: w[1],
                    }));
                }
                Some(true) => {}
            }
        }
    }
    for (index, w) in points.windows(2).enumerate() {
        let leg = Leg {
            index,
            from: w[0],
            to: w[1],
        };
        let out = planner.plan_leg(problem, grid, leg, observer)?;
        let found = out.path.is_some();
        // The cost under the one rule (the grid's), whatever the planner; on
        // uniform ground it is the length.
        let cost = match &out.path {
            Some(_) if grid.uniform() => Some(out.length),
            Some(cells) => grid.path_cost(cells),
            None => None,
        };
        result.segments.push(Segment {
            from: leg.from,
            to: leg.to,
            found,
            length: found.then_some(out.length),
            cost,
            work: out.work,
        });
        match out.path {
            Some(cells) => {
                let skip = usize::from(!result.path.is_empty());
                result.path.extend(cells.into_iter().skip(skip));
            }
            None if planner.complete() => {
                return Ok(Some(Failure::Unreachable {
                    from: leg.from,
                    to: leg.to,
                }));
            }
            None => {
                return Ok(Some(Failure::PlannerFailed {
                    from: leg.from,
                    to: leg.to,
                    detail: out.detail.unwrap_or_else(|| "no path".into()),
                }));
            }
        }
    }
    Ok(None)
}
