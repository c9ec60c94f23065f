//! Real occupancy maps for the benchmark: choosing start and goal by a fixed
//! rule, and the study's "blocked" variant with an obstacle on the found path.

use crate::map::{Cell, Map, Pos};
use crate::planner::grid::{Connectivity, Corners, Grid};
use crate::planner::{AStarParams, NoObserver, PlannerSpec, plan};

/// The rule: in the largest 8-connected free region (corner cutting, the
/// study's rule), the start is the cell farthest (by shortest path) from the
/// region's first cell in row-major order, and the goal is the cell farthest
/// from the start: a pair about as far apart as the map allows (a double sweep
/// for the region's diameter), deterministic. Existing start, goal and
/// stopover cells are cleared first. The benchmark's real-map rows use this.
pub fn place_far_apart(map: &Map) -> Option<Map> {
    place_far_apart_under(map, (Connectivity::Eight, Corners::Cut))
}

/// The strictest of several planners' move rules: a pair of cells connected
/// under it is connected under every one of them (a 4-connected path is a
/// no-cut 8-connected path, which is a corner-cutting one).
pub fn strictest_rules(
    rules: impl IntoIterator<Item = (Connectivity, Corners)>,
) -> (Connectivity, Corners) {
    let rank = |r: &(Connectivity, Corners)| match r {
        (Connectivity::Four, _) => 0,
        (Connectivity::Eight, Corners::NoCut) => 1,
        (Connectivity::Eight, Corners::Cut) => 2,
    };
    rules
        .into_iter()
        .min_by_key(rank)
        .unwrap_or((Connectivity::Eight, Corners::Cut))
}

/// [`place_far_apart`] with regions and distances under `rules` (the
/// planners' strictest, [`strictest_rules`]): where cells meet only at a
/// corner, a corner-cutting placement can put an end where a no-cut or
/// 4-connected planner cannot leave it.
pub fn place_far_apart_under(map: &Map, rules: (Connectivity, Corners)) -> Option<Map> {
    let mut m = map.clone();
    m.clear_special();
    let grid = Grid::new(&m, rules.0, rules.1);
    let passable = grid.passable();
    // Largest region: one flood fill per region, every cell visited once (a
    // search per region would allocate a map-sized array for each speck of
    // free space: seconds on a 1.3 M-cell scan with many of them).
    let mut seen = vec![false; passable.len()];
    let mut stack = Vec::new();
    let mut best: Option<(usize, usize)> = None; // (size, first cell)
    for i in 0..passable.len() {
        if !passable[i] || seen[i] {
            continue;
        }
        seen[i] = true;
        stack.push(i);
        let mut size = 0;
        while let Some(j) = stack.pop() {
            size += 1;
            grid.moves().for_each(passable, j, |k, _| {
                if !seen[k] {
                    seen[k] = true;
                    stack.push(k);
                }
            });
        }
        if best.is_none_or(|(s, _)| size > s) {
            best = Some((size, i));
        }
    }
    let (size, first) = best?;
    if size < 2 {
        return None;
    }
    let farthest = |from: usize| -> usize {
        let d = grid.distances_from(grid.pos(from));
        let mut arg = from;
        for (j, &dj) in d.iter().enumerate() {
            if dj.is_finite() && dj > d[arg] {
                arg = j;
            }
        }
        arg
    };
    let start = farthest(first);
    let goal = farthest(start);
    m.set(m.pos(start), Cell::Start);
    m.set(m.pos(goal), Cell::Goal);
    Some(m)
}

/// The study's Table 4.9 variant: an obstacle placed across the middle of the
/// found (A* octile) path: a wall 3 cells thick, perpendicular to the path's
/// local direction, as long as possible (up to `half_length` cells each side)
/// while some path still exists. Returns the map and the blocked path cell.
pub fn block_path(map: &Map, half_length: usize) -> Option<(Map, Pos)> {
    let problem = map.problem().ok()?;
    let spec = PlannerSpec::AStar(AStarParams::default());
    let r = plan(&problem, &spec, &mut NoObserver).ok()?;
    let n = r.path.len();
    if n < 5 {
        return None;
    }
    // The middle of the path first; where a wall there cuts the map in two
    // (a narrow corridor), a third and two thirds of the way.
    for at in [n / 2, n / 3, 2 * n / 3] {
        if let Some(found) = wall_at(map, &r.path, at.clamp(2, n - 3), half_length, &spec) {
            return Some(found);
        }
    }
    None
}

fn wall_at(
    map: &Map,
    path: &[Pos],
    at: usize,
    half_length: usize,
    spec: &PlannerSpec,
) -> Option<(Map, Pos)> {
    let mid = path[at];
    let (a, b) = (path[at - 2], path[at + 2]);
    let vertical_path = a.0.abs_diff(b.0) >= a.1.abs_diff(b.1);
    let mut len = half_length.max(1);
    loop {
        let mut m = map.clone();
        for t in 0..3isize {
            for s in -(len as isize)..=len as isize {
                let (dr, dc) = if vertical_path {
                    (t - 1, s)
                } else {
                    (s, t - 1)
                };
                let (row, col) = (mid.0 as isize + dr, mid.1 as isize + dc);
                if row >= 0 && col >= 0 {
                    let p = (row as usize, col as usize);
                    if m.get(p) == Some(Cell::Free) {
                        m.set(p, Cell::Obstacle);
                    }
                }
            }
        }
        let p = m.problem().ok()?;
        if plan(&p, spec, &mut NoObserver).ok()?.found {
            return Some((m, mid));
        }
        if len == 1 {
            return None;
        }
        len = len * 3 / 4;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn far_apart_on_an_empty_map_is_a_diagonal() {
        let m = place_far_apart(&Map::new(10, 20)).unwrap();
        let p = m.problem().unwrap();
        let (a, b) = (p.start, p.goal);
        assert_eq!(a.0.abs_diff(b.0) + a.1.abs_diff(b.1), 9 + 19);
        let (blocked, at) = block_path(&m, 3).unwrap();
        assert_eq!(blocked.get(at), Some(Cell::Obstacle));
    }
}
