//! Reading the path off a density field, honestly: the shortest 8-connected path
//! that stays inside the material (density >= 0.5), or a report that there is none.

use crate::map::{Map, Pos};
use crate::planner::astar::{CLOSED, Search, SearchState};
use crate::planner::grid::{Connectivity, Corners, Moves};
use crate::planner::heuristic::Heuristic;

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
pub fn extract(map: &Map, density: &[f64], start: Pos, goal: Pos) -> Extracted {
    let mut material: Vec<bool> = map
        .cells()
        .iter()
        .zip(density)
        .map(|(c, &x)| c.passable() && x >= 0.5)
        .collect();
    let material_cells = material.iter().filter(|&&m| m).count();
    let (s, g) = (map.index(start), map.index(goal));
    material[s] = true;
    material[g] = true;
    let moves = Moves::new(map.rows(), map.cols(), Connectivity::Eight, Corners::Cut);
    let mut state = SearchState::default();
    let mut search = Search::new(&mut state, &material, &moves, s, g, Heuristic::Octile);
    search.finish();
    let path = search.path().map(|(cells, _)| cells);
    match path {
        Some(cells) => {
            let on_path_material = cells
                .iter()
                .filter(|&&i| density[i] >= 0.5 && map.cells()[i].passable())
                .count();
            Extracted {
                path: Some(cells.iter().map(|&i| map.pos(i)).collect()),
                material_cells,
                side_cells: material_cells - on_path_material,
                reached: material_cells,
            }
        }
        None => {
            // Everything reachable from the start was expanded (the open set emptied).
            let reached = search
                .state()
                .marks()
                .iter()
                .filter(|&&m| m == CLOSED)
                .count();
            Extracted {
                path: None,
                material_cells,
                side_cells: material_cells,
                reached: reached.saturating_sub(1),
            }
        }
    }
}
