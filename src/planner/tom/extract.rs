//! Reading the path off a density field, honestly: the shortest (on terrain,
//! the cheapest) 8-connected path that stays inside the material (density >=
//! 0.5), or a report that there is none.

use super::solver::kernels::CHECKED_BLOCK;
use crate::map::{Map, Pos};
use crate::planner::astar::with_state_for;
use crate::planner::grid::{Connectivity, Corners, Grid};
use crate::planner::heuristic::Heuristic;
use crate::planner::{CancelOnly, PlanError};

/// What the field holds.
pub struct Extracted {
    /// The path from `start` to `goal` through material cells, if they connect.
    pub path: Option<Vec<Pos>>,
    /// Cells with density >= 0.5 (on passable cells).
    pub material_cells: usize,
    /// Material cells not on the path (side tracks, width).
    pub side_cells: usize,
    /// Material cells reachable from the start.
    pub reached: usize,
}

/// Extracts the path of a leg. The start and goal cells are always allowed: the
/// start's nodes are held at 0, so its own density always ends near 0.
/// `cancelled` is asked between the passes and during the search (on 16
/// million cells the whole extraction takes ~0.3 s).
pub fn extract(
    map: &Map,
    density: &[f64],
    start: Pos,
    goal: Pos,
    cancelled: &dyn Fn() -> bool,
) -> Result<Extracted, PlanError> {
    let stop = || {
        if cancelled() {
            Err(PlanError::Cancelled)
        } else {
            Ok(())
        }
    };
    // In blocks with a cancel asked between them (16 million cells take
    // ~40 ms).
    let cells = map.cells();
    let mut material: Vec<bool> = Vec::with_capacity(cells.len());
    for (c, x) in cells
        .chunks(CHECKED_BLOCK)
        .zip(density.chunks(CHECKED_BLOCK))
    {
        material.extend(c.iter().zip(x).map(|(c, &x)| c.passable() && x >= 0.5));
        stop()?;
    }
    let material_cells = material.iter().filter(|&&m| m).count();
    let (s, g) = (map.index(start), map.index(goal));
    material[s] = true;
    material[g] = true;
    stop()?;
    // On terrain, the cheapest path through the material (the map's costs).
    let grid = Grid::from_mask_costs(
        map.rows(),
        map.cols(),
        material,
        map.terrain().costs.clone(),
        Connectivity::Eight,
        Corners::Cut,
    );
    stop()?;
    let (from, to) = (grid.index(start), grid.index(goal));
    let mut observer = CancelOnly(cancelled);
    // On big maps with memory of its own, freed when done (see
    // `with_state_for`): the leg's solver and design stay beside it.
    let found = with_state_for(map.rows() * map.cols(), cancelled, |state| {
        let mut search = grid.search(state, from, to, grid.heuristic());
        search.run(&mut observer).ok_or(PlanError::Cancelled)?;
        if let Some((cells, _)) = search.path() {
            let cells: Vec<Pos> = cells.into_iter().map(|i| grid.pos(i)).collect();
            let on_path_material = cells
                .iter()
                .filter(|&&p| {
                    let i = map.index(p);
                    density[i] >= 0.5 && map.cells()[i].passable()
                })
                .count();
            return Ok(Extracted {
                path: Some(cells),
                material_cells,
                side_cells: material_cells - on_path_material,
                reached: material_cells,
            });
        }
        // The cells a search from the start can reach, the start itself not
        // counted: an unreachable goal makes Dijkstra expand all of them.
        let mut reach = grid.search(state, from, usize::MAX, Heuristic::Dijkstra);
        reach.run(&mut observer).ok_or(PlanError::Cancelled)?;
        let reached = (0..map.rows() * map.cols())
            .filter(|&i| reach.state().g(i).is_finite())
            .count();
        Ok(Extracted {
            path: None,
            material_cells,
            side_cells: material_cells,
            reached: reached.saturating_sub(1),
        })
    });
    found.unwrap_or(Err(PlanError::Cancelled))
}
