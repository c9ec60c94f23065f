//! A map and a replay layer as one texture: one texel per cell, redrawn whole
//! or through the bounding box of the cells that changed.

use crate::app::replay::Layer;
use egui::{Color32, ColorImage, TextureHandle, TextureOptions};
use std::sync::Arc;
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
        (Cell::Free, Layer::Marks(m)) => {
            let mark = match m.get(i) {
                Some(&OPEN) => OPEN_COLOUR,
                Some(&CLOSED) => CLOSED_COLOUR,
                Some(&SCANNED) => SCANNED_COLOUR,
                Some(&CORRIDOR) => CORRIDOR_COLOUR,
                _ => return rgb(palette::ground_rgb(map, cleared, i)),
            };
            // Terrain and the cleared zone show through a search's marks
            // (an opaque closed set hid terrain painted after a run, and
            // why a path's cost exceeds its length).
            match palette::ground_rgb(map, cleared, i) {
                palette::FREE => mark,
                ground => mix(mark, rgb(ground), 0.45),
            }
        }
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

/// The most cells a texel stands for along a side, a block's row fitting a
/// word: 64 makes a texel a pixel for a 50,000-cell side in 800 pixels, a
/// map beyond any memory here (past it the texture has more texels than
/// the panel pixels, and the GPU's filter pools the rest).
pub const MAX_POOL: usize = 64;

/// Magnified cells stay sharp; between pooling levels mipmaps smooth.
const OPTIONS: TextureOptions = TextureOptions {
    magnification: egui::TextureFilter::Nearest,
    minification: egui::TextureFilter::Linear,
    wrap_mode: egui::TextureWrapMode::ClampToEdge,
    mipmap_mode: Some(egui::TextureFilter::Linear),
};

/// The colour of a `pool` x `pool` block of cells (top-left `(r0, c0)`) as one
/// texel, so that a zoomed-out map still reads as the plan it is:
/// - a block that a wall crosses (obstacles, 8-connected, joining its top to
///   its bottom or its left to its right: straight, diagonal or stepped) is
///   an obstacle texel, so a one-cell wall on a 4096x4096 map still shows
///   when the whole map fits the window (averaging would fade it);
/// - otherwise the block's most telling free cell (A*'s closed set, then its
///   open set, then JPS's scanned cells or the hybrid's corridor, then the
///   rest; under a density field the densest; the first of equals) is
///   darkened by the share of the block its obstacles take, a speck already
///   by a quarter: "any obstacle wins" drew a 3000x3000 office, a desk in
///   nearly every block of 16x16, as one dark field, and hid A*'s closed set
///   among the desks.
///
/// A whole replay picture of a 4080x4080 map passes every cell, so the
/// block is read once into a word of obstacle bits per row, and the rest
/// works on those words and one ranked pass over the free cells.
fn block_colour(
    map: &Map,
    layer: &Layer,
    cleared: Option<&[bool]>,
    (r0, c0): (usize, usize),
    pool: usize,
) -> Color32 {
    debug_assert!((1..=MAX_POOL).contains(&pool) && r0 < map.rows() && c0 < map.cols());
    let cols = map.cols();
    if pool == 1 {
        return colour(map, layer, cleared, r0 * cols + c0);
    }
    let (r1, c1) = ((r0 + pool).min(map.rows()), (c0 + pool).min(cols));
    let cells = map.cells();
    let rows = || (r0..r1).map(|r| r * cols + c0..r * cols + c1);
    let (height, width) = (r1 - r0, c1 - c0);
    // The obstacles: how many, the first, whether every row holds one and
    // which columns do (a wall can cross only then), a vectorised count
    // skipping the bits of a row with none.
    let (mut blocked, mut obstacle, mut every_row, mut columns) = (0, None, true, 0u64);
    for span in rows() {
        let row = &cells[span.clone()];
        let n = row.iter().filter(|&&c| c == Cell::Obstacle).count();
        if n == 0 {
            every_row = false;
            continue;
        }
        blocked += n;
        let bits = obstacle_bits(row);
        columns |= bits;
        obstacle = obstacle.or(Some(span.start + bits.trailing_zeros() as usize));
    }
    let Some(obstacle) = obstacle else {
        return colour(
            map,
            layer,
            cleared,
            best_free(cells, layer, rows()).unwrap_or(r0 * cols + c0),
        );
    };
    // A wall can cross top to bottom only with an obstacle in every row,
    // left to right only with one in every column; a one-cell strip at the
    // map's edge only along its length, or any speck in it would be a wall.
    let down = height > 1 && every_row;
    let across = width > 1 && columns == u64::MAX >> (64 - width);
    if (down || across) && {
        let mut walls = [0u64; MAX_POOL];
        for (bits, span) in walls.iter_mut().zip(rows()) {
            *bits = obstacle_bits(&cells[span]);
        }
        crossed(&walls[..height], width, down, across)
    } {
        return colour(map, layer, cleared, obstacle);
    }
    match best_free(cells, layer, rows()) {
        Some(free) => {
            let share = blocked as f32 / (height * width) as f32;
            let dark = 0.25 + 0.75 * (1.0 - (1.0 - share).powi(3));
            mix(
                colour(map, layer, cleared, free),
                colour(map, layer, cleared, obstacle),
                dark,
            )
        }
        None => colour(map, layer, cleared, obstacle),
    }
}

/// A row of a block (at most 64 cells) as a word, bit `k` set where cell
/// `k` is an obstacle.
fn obstacle_bits(row: &[Cell]) -> u64 {
    row.iter()
        .enumerate()
        .fold(0, |b, (k, &c)| b | u64::from(c == Cell::Obstacle) << k)
}

/// Whether obstacles (`walls`, a word of bits per row of a block `width`
/// cells wide), 8-connected, join the block's top row to its bottom one
/// (tried when `down`) or its left column to its right one (when `across`).
fn crossed(walls: &[u64], width: usize, down: bool, across: bool) -> bool {
    let full = u64::MAX >> (64 - width);
    let height = walls.len();
    let mut reach = [0u64; MAX_POOL];
    let reach = &mut reach[..height];
    if down {
        reach[0] = walls[0];
        flood(walls, reach, full);
        if reach[height - 1] != 0 {
            return true;
        }
    }
    if across {
        for (r, &w) in reach.iter_mut().zip(walls) {
            *r = w & 1;
        }
        flood(walls, reach, full);
        return reach.iter().any(|&r| r >> (width - 1) & 1 == 1);
    }
    false
}

/// Grows `reach` (bits of `walls`, row by row) over every wall cell
/// 8-connected to it, sweeping down then up until nothing grows.
fn flood(walls: &[u64], reach: &mut [u64], full: u64) {
    let spread = |x: u64| (x | x << 1 | x >> 1) & full;
    let n = walls.len();
    loop {
        let mut grew = false;
        for k in (0..n).chain((0..n).rev()) {
            let near = reach[k] | reach[k.saturating_sub(1)] | reach[(k + 1).min(n - 1)];
            // Along the row's runs from what touches them.
            let mut x = walls[k] & spread(near);
            loop {
                let y = walls[k] & spread(x);
                if y == x {
                    break;
                }
                x = y;
            }
            if x != reach[k] {
                reach[k] = x;
                grew = true;
            }
        }
        if !grew {
            return;
        }
    }
}

/// The block's most telling free cell over `spans` (its row slices of
/// `cells`), the first of equals; `None` if every cell is an obstacle.
fn best_free(
    cells: &[Cell],
    layer: &Layer,
    spans: impl Iterator<Item = std::ops::Range<usize>> + Clone,
) -> Option<usize> {
    match layer {
        // The densest: the top over the rows (a vectorised max per row, a
        // free cell counting its density + 1, an obstacle 0), then its row.
        Layer::Density(d) if d.len() == cells.len() => {
            let mut top = (0u16, None);
            for span in spans {
                let most = d[span.clone()]
                    .iter()
                    .zip(&cells[span.clone()])
                    .map(|(&x, &c)| u16::from(c != Cell::Obstacle) * (u16::from(x) + 1))
                    .max()
                    .unwrap_or(0);
                if most > top.0 {
                    top = (most, Some(span));
                }
            }
            let (most, span) = top;
            ranked(cells, span.into_iter(), most, |i| u16::from(d[i]) + 1)
        }
        Layer::Marks(m) if m.len() == cells.len() => ranked(cells, spans, 3, |i| match m[i] {
            CLOSED => 3,
            OPEN => 2,
            SCANNED | CORRIDOR => 1,
            _ => 0,
        }),
        _ => ranked(cells, spans, 0, |_| 0),
    }
}

/// The first free cell over `spans` of the highest `rank`, stopping at the
/// first that reaches `top`.
fn ranked(
    cells: &[Cell],
    spans: impl Iterator<Item = std::ops::Range<usize>>,
    top: u16,
    rank: impl Fn(usize) -> u16,
) -> Option<usize> {
    let mut best: Option<(u16, usize)> = None;
    for span in spans {
        let start = span.start;
        for (k, &c) in cells[span].iter().enumerate() {
            if c == Cell::Obstacle {
                continue;
            }
            let r = rank(start + k);
            if r >= top {
                return Some(start + k);
            }
            if best.is_none_or(|(b, _)| r > b) {
                best = Some((r, start + k));
            }
        }
    }
    best.map(|(_, i)| i)
}

/// `a` moved toward `b` by `t` (0: `a`, 1: `b`), channel by channel (both opaque).
fn mix(a: Color32, b: Color32, t: f32) -> Color32 {
    let ch = |x: u8, y: u8| (f32::from(x) + (f32::from(y) - f32::from(x)) * t).round() as u8;
    Color32::from_rgb(ch(a.r(), b.r()), ch(a.g(), b.g()), ch(a.b(), b.b()))
}

/// A texture mirroring a map plus a layer, one texel per `pool` x `pool`
/// cells (1 when a cell takes a screen pixel or more). It keeps its texels,
/// so that an update recomputes only the texels whose cells changed and
/// uploads their bounding box from that copy.
#[derive(Default)]
pub struct MapTexture {
    handle: Option<TextureHandle>,
    /// Texels (columns, rows).
    size: [usize; 2],
    pool: usize,
    /// The texels as drawn (row-major), shared with the last whole upload:
    /// the texture manager drops its reference once the frame is painted, so
    /// an update writes in place instead of the texture being held twice (66
    /// MB a texture at 4080x4080 zoomed in).
    texels: Arc<ColorImage>,
    /// Per texel, the update that last recomputed it (several changed cells
    /// share a texel when pooled: each texel is recomputed once).
    stamp: Vec<u32>,
    round: u32,
}

impl MapTexture {
    /// Redraws the whole texture at a pooling level (on both cores above a
    /// million cells: a TOM replay redraws the whole picture every frame).
    pub fn rebuild(
        &mut self,
        ctx: &egui::Context,
        name: &str,
        map: &Map,
        layer: &Layer,
        cleared: Option<&[bool]>,
        pool: usize,
    ) {
        let pool = pool.clamp(1, MAX_POOL);
        let size = [map.cols().div_ceil(pool), map.rows().div_ceil(pool)];
        let mut texels = vec![Color32::TRANSPARENT; size[0] * size[1]];
        let fill = |first_row: usize, rows: &mut [Color32]| {
            for (k, row) in rows.chunks_mut(size[0].max(1)).enumerate() {
                let br = first_row + k;
                for (bc, t) in row.iter_mut().enumerate() {
                    *t = block_colour(map, layer, cleared, (br * pool, bc * pool), pool);
                }
            }
        };
        // Scoped threads, not rayon's pool: a planner on the worker may hold
        // that pool, and the frame must not wait for it.
        let threads = if map.rows() * map.cols() >= 1 << 20 {
            std::thread::available_parallelism().map_or(1, |n| n.get().min(4))
        } else {
            1
        };
        let band = size[1].div_ceil(threads).max(1);
        let fill = &fill;
        std::thread::scope(|scope| {
            for (k, rows) in texels.chunks_mut(band * size[0].max(1)).enumerate() {
                if k + 1 == threads.min(size[1].div_ceil(band)) {
                    fill(k * band, rows);
                } else {
                    scope.spawn(move || fill(k * band, rows));
                }
            }
        });
        let image = Arc::new(ColorImage::new(size, texels));
        match &mut self.handle {
            Some(h) if self.size == size => h.set(image.clone(), OPTIONS),
            _ => self.handle = Some(ctx.load_texture(name, image.clone(), OPTIONS)),
        }
        self.texels = image;
        self.stamp = vec![0; size[0] * size[1]];
        self.round = 0;
        self.size = size;
        self.pool = pool;
    }

    /// Redraws the texels holding `cells`; `false` if the texture does not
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
        let pool = pool.clamp(1, MAX_POOL);
        let size = [map.cols().div_ceil(pool), map.rows().div_ceil(pool)];
        if self.pool != pool || self.size != size || self.texels.size != size {
            return false;
        }
        if cells.is_empty() {
            return true;
        }
        self.round = self.round.wrapping_add(1);
        if self.round == 0 {
            self.stamp.fill(0);
            self.round = 1;
        }
        let texels = &mut Arc::make_mut(&mut self.texels).pixels;
        let (mut r0, mut c0, mut r1, mut c1) = (usize::MAX, usize::MAX, 0, 0);
        for &i in cells.iter().filter(|&&i| i < map.cells().len()) {
            let (r, c) = map.pos(i);
            let (br, bc) = (r / pool, c / pool);
            let t = br * size[0] + bc;
            if self.stamp[t] == self.round {
                continue;
            }
            self.stamp[t] = self.round;
            texels[t] = block_colour(map, layer, cleared, (br * pool, bc * pool), pool);
            r0 = r0.min(br);
            c0 = c0.min(bc);
            r1 = r1.max(br);
            c1 = c1.max(bc);
        }
        if r0 == usize::MAX {
            return true;
        }
        let w = c1 - c0 + 1;
        let mut pixels = Vec::with_capacity(w * (r1 - r0 + 1));
        for br in r0..=r1 {
            pixels.extend_from_slice(&texels[br * size[0] + c0..br * size[0] + c1 + 1]);
        }
        h.set_partial([c0, r0], ColorImage::new([w, r1 - r0 + 1], pixels), OPTIONS);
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
/// of two cells per texel that makes a texel at least a pixel wide, at most
/// [`MAX_POOL`].
pub fn pool_for(pixels_per_cell: f32) -> usize {
    let mut pool = 1;
    while (pool as f32) * pixels_per_cell < 1.0 && pool < MAX_POOL {
        pool *= 2;
    }
    pool
}

#[cfg(test)]
mod tests {
    use super::*;
    use tomstar::planner::astar::UNSEEN as UNSEEN_MARK;

    #[test]
    fn a_one_cell_wall_survives_pooling() {
        let wall = cell_colour(Cell::Obstacle);
        let mut map = Map::new(8, 8);
        // A one-cell wall along row 1 and down column 6 (of the lower half).
        for c in 0..8 {
            map.set((1, c), Cell::Obstacle);
        }
        for r in 4..8 {
            map.set((r, 6), Cell::Obstacle);
        }
        let block = |map: &Map, at| block_colour(map, &Layer::None, None, at, 4);
        // Blocks of 4x4: every block a wall crosses is an obstacle texel.
        for at in [(0, 0), (0, 4), (4, 4)] {
            assert_eq!(block(&map, at), wall, "{at:?}");
        }
        assert_eq!(block(&map, (4, 0)), cell_colour(Cell::Free));

        // A drawn stroke at an angle: diagonal, then stepped (a run, a
        // step down, a run), each crossing its block of 8 one cell thick.
        let mut map = Map::new(8, 16);
        for k in 0..8 {
            map.set((k, 7 - k), Cell::Obstacle);
        }
        for (r, c) in [
            (3, 8),
            (3, 9),
            (3, 10),
            (4, 11),
            (4, 12),
            (5, 13),
            (5, 14),
            (5, 15),
        ] {
            map.set((r, c), Cell::Obstacle);
        }
        let block = |map: &Map, at| block_colour(map, &Layer::None, None, at, 8);
        assert_eq!(block(&map, (0, 0)), wall);
        assert_eq!(block(&map, (0, 8)), wall);

        // An obstacle in every row, or in every column, that joins no two
        // sides is clutter: a texel darkened, not a wall.
        let mut map = Map::new(8, 16);
        for k in 0..8 {
            map.set((k, 2 * (k % 2)), Cell::Obstacle);
        }
        for (r, c) in [
            (1, 8),
            (1, 9),
            (1, 10),
            (1, 11),
            (5, 12),
            (5, 13),
            (5, 14),
            (5, 15),
        ] {
            map.set((r, c), Cell::Obstacle);
        }
        for at in [(0, 0), (0, 8)] {
            let texel = block(&map, at);
            assert_ne!(texel, wall, "{at:?}");
            assert_ne!(texel, cell_colour(Cell::Free), "{at:?}");
        }

        // The one-cell strip a map's edge leaves: a speck in it is clutter,
        // a wall along it a wall.
        let mut map = Map::new(9, 9);
        map.set((2, 8), Cell::Obstacle);
        map.set((8, 3), Cell::Obstacle);
        for at in [(0, 8), (8, 0)] {
            assert_ne!(
                block_colour(&map, &Layer::None, None, at, 8),
                wall,
                "{at:?}"
            );
        }
        for r in 0..8 {
            map.set((r, 8), Cell::Obstacle);
        }
        assert_eq!(block_colour(&map, &Layer::None, None, (0, 8), 8), wall);

        // The widest blocks: a diagonal wall over a block of MAX_POOL.
        let n = MAX_POOL + 10;
        let mut map = Map::new(n, n);
        for k in 0..n {
            map.set((k, k), Cell::Obstacle);
        }
        assert_eq!(
            block_colour(&map, &Layer::None, None, (0, 0), MAX_POOL),
            wall
        );
        assert_eq!(
            block_colour(&map, &Layer::None, None, (0, MAX_POOL), MAX_POOL),
            cell_colour(Cell::Free)
        );
    }

    /// Under TOM's field a pooled texel shows its block's densest free cell,
    /// an obstacle's darkness aside.
    #[test]
    fn the_densest_free_cell_stands_for_its_block() {
        let mut map = Map::new(4, 4);
        map.set((0, 0), Cell::Obstacle);
        let mut d = vec![10u8; 16];
        d[0] = 250; // under the obstacle: not a free cell's
        d[5] = 200;
        d[9] = 200; // as dense, later: the first of equals stands
        let layer = Layer::Density(d);
        let texel = block_colour(&map, &layer, None, (0, 0), 4);
        assert_eq!(
            texel,
            mix(
                colour(&map, &layer, None, 5),
                colour(&map, &layer, None, 0),
                0.25 + 0.75 * (1.0 - (15.0f32 / 16.0).powi(3))
            )
        );
    }

    #[test]
    fn clutter_darkens_a_pooled_texel_without_hiding_it() {
        // Brightness, to order colours from the obstacle's to the free cells'.
        let light = |c: Color32| u32::from(c.r()) + u32::from(c.g()) + u32::from(c.b());
        let (free, obstacle) = (cell_colour(Cell::Free), cell_colour(Cell::Obstacle));
        let mut map = Map::new(8, 8);
        // A speck in the top-left block; a desk of six cells (two rows of
        // three, no whole row or column) in the top-right one.
        map.set((2, 1), Cell::Obstacle);
        for (r, c) in [(1, 4), (1, 5), (1, 6), (2, 4), (2, 5), (2, 6)] {
            map.set((r, c), Cell::Obstacle);
        }
        let speck = block_colour(&map, &Layer::None, None, (0, 0), 4);
        let desk = block_colour(&map, &Layer::None, None, (0, 4), 4);
        // Both show, neither as a wall, and more obstacle is darker.
        assert!(light(obstacle) < light(desk), "{desk:?}");
        assert!(light(desk) < light(speck), "{desk:?} {speck:?}");
        assert!(light(speck) < light(free), "{speck:?}");
        // A*'s closed cell beside the desk still shows as closed, darkened;
        // closed outranks open and free cells in its block.
        let mut marks = vec![0; 64];
        marks[4] = OPEN;
        marks[3 * 8 + 7] = CLOSED;
        let layer = Layer::Marks(marks);
        let closed = block_colour(&map, &layer, None, (0, 4), 4);
        assert_eq!(
            closed,
            mix(
                CLOSED_COLOUR,
                obstacle,
                0.25 + 0.75 * (1.0 - (10.0f32 / 16.0).powi(3))
            )
        );
        assert_ne!(closed, desk);
        // With no obstacle in its block a closed cell is drawn as it is.
        let mut marks = vec![0; 64];
        marks[4 * 8 + 1] = CLOSED;
        marks[4 * 8] = OPEN;
        let layer = Layer::Marks(marks);
        assert_eq!(block_colour(&map, &layer, None, (4, 0), 4), CLOSED_COLOUR);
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

    /// Terrain and the cleared zone show through A*'s marks; on plain
    /// ground a mark keeps its own colour.
    #[test]
    fn terrain_shows_through_a_search() {
        let mut map = Map::new(1, 3);
        map.set_cost((0, 1), 20.0);
        let cleared = [false, false, true];
        let layer = Layer::Marks(vec![CLOSED, CLOSED, OPEN]);
        let drawn = |i| colour(&map, &layer, Some(&cleared), i);
        assert_eq!(drawn(0), CLOSED_COLOUR);
        let bare = |i| colour(&map, &Layer::None, Some(&cleared), i);
        for (i, mark) in [(1, CLOSED_COLOUR), (2, OPEN_COLOUR)] {
            assert_ne!(drawn(i), mark, "{i}");
            assert_ne!(drawn(i), bare(i), "{i}");
            assert_eq!(drawn(i), mix(mark, bare(i), 0.45), "{i}");
        }
    }

    /// A texture updated cell by cell holds what a rebuild draws, pooled or
    /// not, for every kind of layer; and a rebuild on several threads (a
    /// map of a million cells or more) draws what one thread draws.
    #[test]
    fn an_update_draws_what_a_rebuild_draws() {
        let ctx = egui::Context::default();
        let mut seed = 7u64;
        let mut next = move |n: usize| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize % n
        };
        for (rows, cols) in [(37, 53), (1024, 1030)] {
            let mut map = Map::new(rows, cols);
            for _ in 0..rows * cols / 7 {
                map.set((next(rows), next(cols)), Cell::Obstacle);
            }
            let n = rows * cols;
            let mut marks: Vec<u8> = (0..n)
                .map(|_| [UNSEEN_MARK, OPEN, CLOSED][next(3)])
                .collect();
            let mut density: Vec<u8> = (0..n).map(|_| next(256) as u8).collect();
            for pool in [1, 2, 8] {
                for kind in 0..3 {
                    let layer = |m: &[u8], d: &[u8]| match kind {
                        0 => Layer::None,
                        1 => Layer::Marks(m.to_vec()),
                        _ => Layer::Density(d.to_vec()),
                    };
                    let mut tex = MapTexture::default();
                    tex.rebuild(&ctx, "t", &map, &layer(&marks, &density), None, pool);
                    let changed: Vec<usize> = (0..200).map(|_| next(n)).collect();
                    for &i in &changed {
                        marks[i] = [UNSEEN_MARK, OPEN, CLOSED][next(3)];
                        density[i] = next(256) as u8;
                    }
                    let now = layer(&marks, &density);
                    assert!(tex.update(&map, &now, None, &changed, pool));
                    let mut fresh = MapTexture::default();
                    fresh.rebuild(&ctx, "f", &map, &now, None, pool);
                    assert!(
                        tex.texels.pixels == fresh.texels.pixels,
                        "{rows}x{cols}, pool {pool}, layer {kind}"
                    );
                    // Every texel as the block rule gives it, one by one.
                    let w = cols.div_ceil(pool);
                    for (t, &px) in fresh.texels.pixels.iter().enumerate().step_by(97) {
                        let at = ((t / w) * pool, (t % w) * pool);
                        assert_eq!(px, block_colour(&map, &now, None, at, pool));
                    }
                }
            }
        }
    }

    /// What a replay frame costs the CPU on case 2 refined to 4080x4080 at
    /// the Fit view's pooling (8 cells a texel in a 584-pixel panel): a
    /// whole TOM picture, a whole A* picture, and an A* step of a few
    /// hundred expansions spread along a frontier.
    /// `cargo test --release --bin tomstar app::ui::texture -- --ignored --nocapture`
    #[test]
    #[ignore = "a benchmark: release"]
    fn replay_frames_at_4080() {
        let side = 4080;
        let mut map = Map::new(side, side);
        for r in (0..side).step_by(40) {
            for c in 0..side / 2 {
                map.set((r, c), Cell::Obstacle);
            }
        }
        let ctx = egui::Context::default();
        let mut tex = MapTexture::default();
        let density = Layer::Density((0..side * side).map(|i| (i % 251) as u8).collect());
        let marks = Layer::Marks((0..side * side).map(|i| [0, OPEN, CLOSED][i % 3]).collect());
        // Early in a search: a closed cell in 97, an open one in 89, the
        // rest unseen (a block read to its end for its best cell).
        let early = Layer::Marks(
            (0..side * side)
                .map(|i| match (i % 97, i % 89) {
                    (0, _) => CLOSED,
                    (_, 0) => OPEN,
                    _ => 0,
                })
                .collect(),
        );
        // The same walls, then with desks: a speck in about one cell of 17
        // (an obstacle in nearly every pooled block, the hardest case).
        let mut cluttered = map.clone();
        for i in (0..side * side).filter(|i| (i * 7 + i / side * 5) % 17 == 0) {
            cluttered.set((i / side, i % side), Cell::Obstacle);
        }
        for (plan, map) in [("walls", &map), ("walls and desks", &cluttered)] {
            for (name, layer) in [
                ("bare map", &Layer::None),
                ("TOM picture", &density),
                ("A* picture", &marks),
                ("early A* picture", &early),
            ] {
                let t = std::time::Instant::now();
                for _ in 0..5 {
                    tex.rebuild(&ctx, "bench", map, layer, None, 8);
                }
                println!(
                    "{plan}, {name}, whole: {:.1} ms",
                    t.elapsed().as_secs_f64() * 1e3 / 5.0
                );
            }
        }
        // 300 expansions and their 8 neighbours along a diagonal frontier.
        let cells: Vec<usize> = (0..300)
            .flat_map(|k| {
                let (r, c) = (100 + k * 13, 4000 - k * 13);
                (0..9).map(move |d| (r + d / 3) * side + c + d % 3)
            })
            .collect();
        let t = std::time::Instant::now();
        for _ in 0..5 {
            assert!(tex.update(&map, &marks, None, &cells, 8));
        }
        println!(
            "A* step of 300 expansions: {:.1} ms",
            t.elapsed().as_secs_f64() * 1e3 / 5.0
        );
    }

    #[test]
    fn texels_are_at_least_a_pixel() {
        assert_eq!(pool_for(14.6), 1);
        assert_eq!(pool_for(1.0), 1);
        assert_eq!(pool_for(0.5), 2);
        // A 4096-cell side in 584 pixels: 8 cells a texel, 1.14 pixels each.
        assert_eq!(pool_for(584.0 / 4096.0), 8);
        assert_eq!(pool_for(1e-6), MAX_POOL);
    }
}
