//! The path validity checker every planner's output must pass (tests use it on
//! A* and TOM alike).

use super::grid::{Connectivity, Corners, Grid};
use crate::map::{Pos, Problem};

/// Checks that `path` starts at the start, ends at the goal, visits every stop,
/// and takes only legal steps over passable cells under the given rules (cells
/// the map's clearance blocks are not passable). Returns the path's length, or
/// a sentence saying what is wrong.
pub fn check_path(
    problem: &Problem,
    path: &[Pos],
    connectivity: Connectivity,
    corners: Corners,
) -> Result<f64, String> {
    let map = &problem.map;
    let (Some(&first), Some(&last)) = (path.first(), path.last()) else {
        return Err("the path is empty".into());
    };
    if first != problem.start {
        return Err(format!(
            "the path starts at {first:?}, not at the start {:?}",
            problem.start
        ));
    }
    if last != problem.goal {
        return Err(format!(
            "the path ends at {last:?}, not at the goal {:?}",
            problem.goal
        ));
    }
    let grid = Grid::new(map, connectivity, corners);
    let mut length = 0.0;
    for w in path.windows(2) {
        if !map.contains(w[0]) || !map.contains(w[1]) {
            return Err(format!("step {:?} -> {:?} leaves the map", w[0], w[1]));
        }
        match grid.step_length(w[0], w[1]) {
            Some(c) => length += c,
            None => return Err(format!("illegal step {:?} -> {:?}", w[0], w[1])),
        }
    }
    if let Some(s) = problem.stops.iter().find(|s| !path.contains(s)) {
        return Err(format!("the path misses the stopover {s:?}"));
    }
    Ok(length)
}
