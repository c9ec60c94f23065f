//! Reading the path off a density field, honestly: the shortest (on terrain,
//! the cheapest) 8-connected path that stays inside the material (density >=
//! 0.5), or a report that there is none.

use crate::map::{Map, Pos};
use crate::planner::grid::{Connectivity, Corners, Grid};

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
    // On terrain, the cheapest path through the material (the map's costs).
    let grid = Grid::from_mask_costs(
        map.rows(),
        map.cols(),
        material,
        map.terrain().costs.clone(),
        Connectivity::Eight,
        Corners::Cut,
    );
    match grid.shortest(start, goal) {
        Some((cells, _)) => {
            let on_path_material = cells
                .iter()
                .filter(|&&p| {
                    let i = map.index(p);
                    density[i] >= 0.5 && map.cells()[i].passable()
                })
                .count();
            Extracted {
                path: Some(cells),
                material_cells,
                side_cells: material_cells - on_path_material,
                reached: material_cells,
            }
        }
        None => {
            // The cells a search from the start can reach, the start itself not counted.
            let reached = grid
                .distances_from(start)
                .iter()
                .filter(|d| d.is_finite())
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
