//! The one palette of every picture (the editor's canvas, `plan --png`,
//! `convert` to PNG): the study's colours for cells, A*'s open and closed sets,
//! TOM's density field and the path, and the one function that colours a cell.

use crate::map::{Cell, Map};
use crate::planner::astar::{CLOSED, OPEN};
use crate::planner::hybrid::CORRIDOR;
use crate::planner::jps::SCANNED;

/// An sRGB colour.
pub type Rgb = [u8; 3];

/// A free cell.
pub const FREE: Rgb = [255, 255, 255];
/// An obstacle.
pub const OBSTACLE: Rgb = [40, 40, 40];
/// An obstacle under a density field (lighter, so the field's dark end stands out).
pub const OBSTACLE_UNDER_FIELD: Rgb = [60, 60, 60];
/// A stopover.
pub const STOPOVER: Rgb = [230, 120, 0];
/// The start.
pub const START: Rgb = [0, 170, 0];
/// The goal.
pub const GOAL: Rgb = [200, 0, 200];
/// A cell on A*'s open set.
pub const OPEN_SET: Rgb = [150, 210, 255];
/// A cell on A*'s closed set.
pub const CLOSED_SET: Rgb = [255, 230, 80];
/// A cell Jump Point Search's jumps scanned over (not a jump point).
pub const SCANNED_CELL: Rgb = [214, 200, 240];
/// A cell of the hybrid planner's corridor that A* did not reach.
pub const CORRIDOR_CELL: Rgb = [205, 238, 205];
/// The ring of an open jump point (the open set's hue, dark enough to read
/// on [`SCANNED_CELL`]); closed jump points are discs of [`CLOSED_SET`].
pub const JUMP_POINT_OPEN: Rgb = [30, 110, 200];
/// The path (red, as in the study's figures).
pub const PATH: Rgb = [220, 20, 20];
/// The path the live planner (D* Lite) keeps repaired, in the editor's Live and Drive modes.
pub const LIVE_PATH: Rgb = [255, 140, 0];
/// TOM's path in the editor's Live and Drive modes (re-planned on a worker
/// beside D* Lite's [`LIVE_PATH`]): a violet that reads on the orange, on
/// free cells and on terrain.
pub const LIVE_TOM_PATH: Rgb = [130, 40, 210];
/// The path before the change that blocked it, ghosted under the detours
/// (drawn translucent).
pub const LIVE_GHOST: Rgb = [110, 110, 110];
/// The robot of the editor's Drive mode.
pub const ROBOT: Rgb = [0, 90, 200];
/// Density 0 (no material) and density 1 (full material): the field is drawn
/// on a straight line between them.
pub const DENSITY: [Rgb; 2] = [[250, 250, 255], [20, 80, 180]];

/// Terrain: a free cell of cost 1 is [`FREE`]; dearer ground shades towards
/// this brown, reached at [`TERRAIN_SHADE_COST`] (a log scale between).
pub const TERRAIN_DEEP: Rgb = [165, 120, 70];
/// The cost drawn as [`TERRAIN_DEEP`] (and anything dearer).
pub const TERRAIN_SHADE_COST: f64 = 20.0;
/// A free cell the robot's clearance blocks (within its radius of an obstacle).
pub const CLEARED: Rgb = [175, 175, 190];
/// The second path of a two-path picture (the bench's TOM path beside A*'s red).
pub const PATH_SECOND: Rgb = [20, 60, 200];

/// The shade of ground of cost `c` (1 = [`FREE`]).
pub fn terrain_rgb(c: f64) -> Rgb {
    let t = (c.max(1.0).ln() / TERRAIN_SHADE_COST.ln()).clamp(0.0, 1.0);
    std::array::from_fn(|k| {
        (FREE[k] as f64 + (TERRAIN_DEEP[k] as f64 - FREE[k] as f64) * t).round() as u8
    })
}

/// The colour of a free cell before any overlay: cleared, or its terrain shade.
pub fn ground_rgb(map: &Map, cleared: Option<&[bool]>, i: usize) -> Rgb {
    if cleared.and_then(|c| c.get(i)) == Some(&true) {
        CLEARED
    } else if map.terrain().costs.is_some() {
        terrain_rgb(map.terrain().cost(i))
    } else {
        FREE
    }
}

/// The cells the map's clearance blocks that are not obstacles (`None`
/// without clearance): what [`Layers::cleared`] draws.
pub fn cleared_cells(map: &Map) -> Option<Vec<bool>> {
    if map.terrain().clearance <= 0.0 {
        return None;
    }
    let f = map.terrain().field(map);
    Some(
        f.blocked
            .iter()
            .zip(map.cells())
            .map(|(&b, &c)| b && c != Cell::Obstacle)
            .collect(),
    )
}

/// The colour of a map cell, as in the study's figures.
pub fn cell_rgb(c: Cell) -> Rgb {
    match c {
        Cell::Free => FREE,
        Cell::Obstacle => OBSTACLE,
        Cell::Stopover => STOPOVER,
        Cell::Start => START,
        Cell::Goal => GOAL,
    }
}

/// The colour of a density `x` (clamped to 0..1).
pub fn density_rgb(x: f64) -> Rgb {
    let x = x.clamp(0.0, 1.0);
    let [lo, hi] = DENSITY;
    std::array::from_fn(|k| (lo[k] as f64 + (hi[k] as f64 - lo[k] as f64) * x).round() as u8)
}

/// A density `x` drawn over a free cell's ground (its terrain shade or the
/// cleared colour) by multiplying: on plain ground (white) it is exactly
/// [`density_rgb`], on terrain or a cleared cell the ground shows through.
pub fn density_over(ground: Rgb, x: f64) -> Rgb {
    let d = density_rgb(x);
    std::array::from_fn(|k| ((d[k] as u32 * ground[k] as u32 + 127) / 255) as u8)
}

/// What is drawn over the map's cells (the path is drawn on top by [`colours`]).
#[derive(Debug, Default, Clone, Copy)]
pub struct Layers<'a> {
    /// Search marks per cell ([`OPEN`], [`CLOSED`], [`SCANNED`], [`CORRIDOR`]
    /// or unseen).
    pub marks: Option<&'a [u8]>,
    /// A TOM density field (0..1) per cell.
    pub density: Option<&'a [f64]>,
    /// The cells the clearance blocks ([`cleared_cells`]), drawn as [`CLEARED`].
    pub cleared: Option<&'a [bool]>,
}

/// The colour of cell `i` (row-major) with the layers, the path not included:
/// free cells show the density field, then A*'s marks; special cells keep
/// their colour; obstacles are lighter under a field. Under them all, a free
/// cell shows its ground: cleared, or its terrain's shade.
pub fn cell_colour(map: &Map, layers: &Layers, i: usize) -> Rgb {
    let cell = map.cells()[i];
    match cell {
        Cell::Free => {
            let mut c = ground_rgb(map, layers.cleared, i);
            if let Some(d) = layers.density {
                c = density_rgb(d.get(i).copied().unwrap_or(0.0));
            }
            match layers.marks.and_then(|m| m.get(i)) {
                Some(&OPEN) => OPEN_SET,
                Some(&CLOSED) => CLOSED_SET,
                Some(&SCANNED) => SCANNED_CELL,
                Some(&CORRIDOR) => CORRIDOR_CELL,
                _ => c,
            }
        }
        Cell::Obstacle if layers.density.is_some() => OBSTACLE_UNDER_FIELD,
        other => cell_rgb(other),
    }
}

/// Every cell's colour, row-major, with the path (on free cells) on top.
pub fn colours(map: &Map, layers: &Layers, path: &[crate::map::Pos]) -> Vec<Rgb> {
    let mut out: Vec<Rgb> = (0..map.cells().len())
        .map(|i| cell_colour(map, layers, i))
        .collect();
    for &p in path {
        if map.get(p) == Some(Cell::Free) {
            out[map.index(p)] = PATH;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layers_in_order() {
        let mut m = Map::new(1, 4);
        m.set((0, 0), Cell::Start);
        let density = [1.0, 1.0, 0.0, 0.5];
        let marks = [0, OPEN, CLOSED, 0];
        let layers = Layers {
            marks: Some(&marks),
            density: Some(&density),
            cleared: None,
        };
        let c = colours(&m, &layers, &[(0, 3)]);
        assert_eq!(c[0], START);
        assert_eq!(c[1], OPEN_SET);
        assert_eq!(c[2], CLOSED_SET);
        assert_eq!(c[3], PATH);
        assert_eq!(density_rgb(0.0), DENSITY[0]);
        assert_eq!(density_rgb(2.0), DENSITY[1]);
    }
}
