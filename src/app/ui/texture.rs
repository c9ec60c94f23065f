//! A map and a replay layer as one texture: one texel per cell, redrawn whole
//! or through the bounding box of the cells that changed.

use crate::app::replay::Layer;
use egui::{Color32, ColorImage, TextureHandle, TextureOptions};
use tomstar::map::{Cell, Map};
use tomstar::palette;
use tomstar::planner::astar::{CLOSED, OPEN};
use tomstar::planner::hybrid::CORRIDOR;
use tomstar::planner::jps::SCANNED;

/// The open set's colour (the core's palette, as `plan --png` draws it).
pub const OPEN_COLOUR: Color32 = rgb(palette::OPEN_SET);
/// The closed set's colour.
pub const CLOSED_COLOUR: Color32 = rgb(palette::CLOSED_SET);
/// The colour of cells JPS's jumps scanned.
pub const SCANNED_COLOUR: Color32 = rgb(palette::SCANNED_CELL);
/// The colour of the hybrid's corridor cells A* did not reach.
pub const CORRIDOR_COLOUR: Color32 = rgb(palette::CORRIDOR_CELL);
/// The ring of a JPS jump point on the open set.
pub const JUMP_POINT_OPEN_COLOUR: Color32 = rgb(palette::JUMP_POINT_OPEN);
/// The path's colour.
pub const PATH_COLOUR: Color32 = rgb(palette::PATH);

const fn rgb([r, g, b]: palette::Rgb) -> Color32 {
    Color32::from_rgb(r, g, b)
}

/// The cleared zone's colour.
pub const CLEARED_COLOUR: Color32 = rgb(palette::CLEARED);

/// The shade of ground of cost `c`.
pub fn terrain_colour(c: f64) -> Color32 {
    rgb(palette::terrain_rgb(c))
}

/// A map cell's colour.
pub fn cell_colour(cell: Cell) -> Color32 {
    rgb(palette::cell_rgb(cell))
}

/// TOM's density 0..=255 in the palette's density scale.
pub fn density_colour(d: u8) -> Color32 {
    rgb(palette::density_rgb(d as f64 / 255.0))
}

/// The colour of cell `i` with a replay layer over it: the palette's rules
/// ([`palette::cell_colour`]) for a layer quantised to bytes. Start, goal and
/// stops are also drawn as markers over the texture.
fn colour(map: &Map, layer: &Layer, cleared: Option<&[bool]>, i: usize) -> Color32 {
    let cell = map.cells()[i];
    match (cell, layer) {
        (Cell::Free, Layer::Marks(m)) => match m.get(i) {
            Some(&OPEN) => OPEN_COLOUR,
            Some(&CLOSED) => CLOSED_COLOUR,
            Some(&SCANNED) => SCANNED_COLOUR,
            Some(&CORRIDOR) => CORRIDOR_COLOUR,
            _ => rgb(palette::ground_rgb(map, cleared, i)),
        },
        (Cell::Free, Layer::None) => rgb(palette::ground_rgb(map, cleared, i)),
        // The map TOM ran on shows under its field: terrain and the cleared zone.
        (Cell::Free, Layer::Density(d)) => rgb(palette::density_over(
            palette::ground_rgb(map, cleared, i),
            d.get(i).copied().unwrap_or(0) as f64 / 255.0,
        )),
        (Cell::Obstacle, Layer::Density(_)) => rgb(palette::OBSTACLE_UNDER_FIELD),
        (other, _) => cell_colour(other),
    }
}

/// The colour of cell `i` with a layer over it, as the canvas draws it (the
/// exported figure's picture).
pub fn cell_rgb(map: &Map, layer: &Layer, cleared: Option<&[bool]>, i: usize) -> palette::Rgb {
    let c = colour(map, layer, cleared, i);
    [c.r(), c.g(), c.b()]
}

/// Magnified cells stay sharp; between pooling levels mipmaps smooth.
const OPTIONS: TextureOptions = TextureOptions {
    magnification: egui::TextureFilter::Nearest,
    minification: egui::TextureFilter::Linear,
    wrap_mode: egui::TextureWrapMode::ClampToEdge,
    mipmap_mode: Some(egui::TextureFilter::Linear),
};

/// The colour of a `pool` x `pool` block of cells (top-left `(r0, c0)`) as one
/// texel: what matters most wins (an obstacle, then A*'s closed and open
/// sets, then JPS's scanned cells or the hybrid's corridor, then the densest cell), so that a one-cell wall on a 4096x4096 map
/// still shows when the whole map fits the window. Averaging would fade it.
fn block_colour(
    map: &Map,
    layer: &Layer,
    cleared: Option<&[bool]>,
    (r0, c0): (usize, usize),
    pool: usize,
) -> Color32 {
    if pool == 1 {
        return colour(map, layer, cleared, r0 * map.cols() + c0);
    }
    let (mut rank, mut best) = (0u8, 0usize);
    let mut densest: Option<(u8, usize)> = None;
    for r in r0..(r0 + pool).min(map.rows()) {
        for c in c0..(c0 + pool).min(map.cols()) {
            let i = r * map.cols() + c;
            let k = match (map.cells()[i], layer) {
                (Cell::Obstacle, _) => 5,
                (_, Layer::Marks(m)) if m.get(i) == Some(&CLOSED) => 4,
                (_, Layer::Marks(m)) if m.get(i) == Some(&OPEN) => 3,
                (_, Layer::Marks(m)) if matches!(m.get(i), Some(&SCANNED | &CORRIDOR)) => 2,
                (_, Layer::Density(d)) => {
                    let x = d.get(i).copied().unwrap_or(0);
                    if densest.is_none_or(|(y, _)| x > y) {
                        densest = Some((x, i));
                    }
                    1
                }
                _ => 1,
            };
            if k > rank {
                (rank, best) = (k, i);
            }
        }
    }
    match densest {
        Some((_, i)) if rank == 1 => colour(map, layer, cleared, i),
        _ => colour(map, layer, cleared, best),
    }
}

/// A texture mirroring a map plus a layer, one texel per `pool` x `pool`
/// cells (1 when a cell takes a screen pixel or more).
#[derive(Default)]
pub struct MapTexture {
    handle: Option<TextureHandle>,
    /// Texels (columns, rows).
    size: [usize; 2],
    pool: usize,
}

impl MapTexture {
    /// Redraws the whole texture at a pooling level.
    pub fn rebuild(
        &mut self,
        ctx: &egui::Context,
        name: &str,
        map: &Map,
        layer: &Layer,
        cleared: Option<&[bool]>,
        pool: usize,
    ) {
        let pool = pool.max(1);
        let size = [map.cols().div_ceil(pool), map.rows().div_ceil(pool)];
        let mut pixels = Vec::with_capacity(size[0] * size[1]);
        for br in 0..size[1] {
            for bc in 0..size[0] {
                pixels.push(block_colour(
                    map,
                    layer,
                    cleared,
                    (br * pool, bc * pool),
                    pool,
                ));
            }
        }
        let image = ColorImage::new(size, pixels);
        match &mut self.handle {
            Some(h) if self.size == size => h.set(image, OPTIONS),
            _ => self.handle = Some(ctx.load_texture(name, image, OPTIONS)),
        }
        self.size = size;
        self.pool = pool;
    }

    /// Redraws the blocks holding `cells`; `false` if the texture does not
    /// match this map and pooling level (rebuild instead).
    pub fn update(
        &mut self,
        map: &Map,
        layer: &Layer,
        cleared: Option<&[bool]>,
        cells: &[usize],
        pool: usize,
    ) -> bool {
        let Some(h) = &mut self.handle else {
            return false;
        };
        let pool = pool.max(1);
        if self.pool != pool || self.size != [map.cols().div_ceil(pool), map.rows().div_ceil(pool)]
        {
            return false;
        }
        if cells.is_empty() {
            return true;
        }
        let (mut r0, mut c0, mut r1, mut c1) = (usize::MAX, usize::MAX, 0, 0);
        for &i in cells {
            let (r, c) = map.pos(i);
            let (r, c) = (r / pool, c / pool);
            r0 = r0.min(r);
            c0 = c0.min(c);
            r1 = r1.max(r);
            c1 = c1.max(c);
        }
        let (w, hgt) = (c1 - c0 + 1, r1 - r0 + 1);
        let mut pixels = Vec::with_capacity(w * hgt);
        for br in r0..=r1 {
            for bc in c0..=c1 {
                pixels.push(block_colour(
                    map,
                    layer,
                    cleared,
                    (br * pool, bc * pool),
                    pool,
                ));
            }
        }
        h.set_partial([c0, r0], ColorImage::new([w, hgt], pixels), OPTIONS);
        true
    }

    /// The texture id, once built.
    pub fn id(&self) -> Option<egui::TextureId> {
        self.handle.as_ref().map(|h| h.id())
    }

    /// The part of the texture the map covers (the last block may overhang).
    pub fn uv(&self, map: &Map) -> egui::Rect {
        let pool = self.pool.max(1) as f32;
        let u = map.cols() as f32 / (self.size[0].max(1) as f32 * pool);
        let v = map.rows() as f32 / (self.size[1].max(1) as f32 * pool);
        egui::Rect::from_min_max(egui::Pos2::ZERO, egui::Pos2::new(u, v))
    }
}

/// The pooling level for a zoom in screen pixels per cell: the least power
/// of two cells per texel that makes a texel at least a pixel wide.
pub fn pool_for(pixels_per_cell: f32) -> usize {
    let mut pool = 1;
    while (pool as f32) * pixels_per_cell < 1.0 && pool < 1 << 16 {
        pool *= 2;
    }
    pool
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_one_cell_wall_survives_pooling() {
        let mut map = Map::new(8, 8);
        map.set((3, 5), Cell::Obstacle);
        // Blocks of 4x4: the block holding (3, 5) is an obstacle texel.
        assert_eq!(
            block_colour(&map, &Layer::None, None, (0, 4), 4),
            cell_colour(Cell::Obstacle)
        );
        assert_eq!(
            block_colour(&map, &Layer::None, None, (4, 4), 4),
            cell_colour(Cell::Free)
        );
        // A closed cell outranks open and free ones in its block.
        let mut marks = vec![0; 64];
        marks[0] = OPEN;
        marks[9] = CLOSED;
        let layer = Layer::Marks(marks);
        assert_eq!(block_colour(&map, &layer, None, (0, 0), 4), CLOSED_COLOUR);
    }

    #[test]
    fn the_density_field_shows_the_terrain_and_clearance_it_ran_on() {
        let mut map = Map::new(1, 3);
        map.set_cost((0, 1), 20.0);
        let cleared = [false, false, true];
        let layer = Layer::Density(vec![0, 0, 0]);
        // Plain ground: the field's own colour; terrain and the cleared zone
        // show through an empty field as they do in the map panel.
        assert_eq!(colour(&map, &layer, Some(&cleared), 0), density_colour(0));
        let bare = |i| colour(&map, &Layer::None, Some(&cleared), i);
        let close = |a: Color32, b: Color32| {
            (0..3).all(|k| (a.to_array()[k] as i32 - b.to_array()[k] as i32).abs() <= 6)
        };
        assert!(close(colour(&map, &layer, Some(&cleared), 1), bare(1)));
        assert!(close(colour(&map, &layer, Some(&cleared), 2), bare(2)));
        assert_ne!(colour(&map, &layer, Some(&cleared), 1), density_colour(0));
        assert_ne!(colour(&map, &layer, Some(&cleared), 2), density_colour(0));
        // Full material is dark on any ground.
        let full = Layer::Density(vec![255, 255, 255]);
        assert_eq!(colour(&map, &full, Some(&cleared), 0), density_colour(255));
    }

    #[test]
    fn texels_are_at_least_a_pixel() {
        assert_eq!(pool_for(14.6), 1);
        assert_eq!(pool_for(1.0), 1);
        assert_eq!(pool_for(0.5), 2);
        // A 4096-cell side in 584 pixels: 8 cells a texel, 1.14 pixels each.
        assert_eq!(pool_for(584.0 / 4096.0), 8);
    }
}
