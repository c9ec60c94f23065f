//! A map and a replay layer as one texture: one texel per cell, redrawn whole
//! or through the bounding box of the cells that changed.

use crate::app::replay::Layer;
use egui::{Color32, ColorImage, TextureHandle, TextureOptions};
use tomstar::map::{Cell, Map};
use tomstar::palette;
use tomstar::planner::astar::{CLOSED, OPEN};

/// The open set's colour (the core's palette, as `plan --png` draws it).
pub const OPEN_COLOUR: Color32 = rgb(palette::OPEN_SET);
/// The closed set's colour.
pub const CLOSED_COLOUR: Color32 = rgb(palette::CLOSED_SET);
/// The path's colour.
pub const PATH_COLOUR: Color32 = rgb(palette::PATH);

const fn rgb([r, g, b]: palette::Rgb) -> Color32 {
    Color32::from_rgb(r, g, b)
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
fn colour(map: &Map, layer: &Layer, i: usize) -> Color32 {
    let cell = map.cells()[i];
    match (cell, layer) {
        (Cell::Free, Layer::Marks(m)) => match m.get(i) {
            Some(&OPEN) => OPEN_COLOUR,
            Some(&CLOSED) => CLOSED_COLOUR,
            _ => cell_colour(Cell::Free),
        },
        (Cell::Free, Layer::Density(d)) => density_colour(d.get(i).copied().unwrap_or(0)),
        (Cell::Obstacle, Layer::Density(_)) => rgb(palette::OBSTACLE_UNDER_FIELD),
        (other, _) => cell_colour(other),
    }
}

/// Magnified cells stay sharp; minified (big maps), neighbouring cells are
/// averaged through mipmaps, so that a thin wall still shows.
const OPTIONS: TextureOptions = TextureOptions {
    magnification: egui::TextureFilter::Nearest,
    minification: egui::TextureFilter::Linear,
    wrap_mode: egui::TextureWrapMode::ClampToEdge,
    mipmap_mode: Some(egui::TextureFilter::Linear),
};

/// A texture mirroring a map plus a layer.
#[derive(Default)]
pub struct MapTexture {
    handle: Option<TextureHandle>,
    size: [usize; 2],
}

impl MapTexture {
    /// Redraws the whole texture.
    pub fn rebuild(&mut self, ctx: &egui::Context, name: &str, map: &Map, layer: &Layer) {
        let size = [map.cols(), map.rows()];
        let pixels: Vec<Color32> = (0..map.cells().len())
            .map(|i| colour(map, layer, i))
            .collect();
        let image = ColorImage::new(size, pixels);
        match &mut self.handle {
            Some(h) if self.size == size => h.set(image, OPTIONS),
            _ => self.handle = Some(ctx.load_texture(name, image, OPTIONS)),
        }
        self.size = size;
    }

    /// Redraws the bounding box of `cells`; `false` if there is no texture of
    /// this map's size to update (rebuild instead).
    pub fn update(&mut self, map: &Map, layer: &Layer, cells: &[usize]) -> bool {
        let Some(h) = &mut self.handle else {
            return false;
        };
        if self.size != [map.cols(), map.rows()] {
            return false;
        }
        if cells.is_empty() {
            return true;
        }
        let (mut r0, mut c0, mut r1, mut c1) = (usize::MAX, usize::MAX, 0, 0);
        for &i in cells {
            let (r, c) = map.pos(i);
            r0 = r0.min(r);
            c0 = c0.min(c);
            r1 = r1.max(r);
            c1 = c1.max(c);
        }
        let (w, hgt) = (c1 - c0 + 1, r1 - r0 + 1);
        let mut pixels = Vec::with_capacity(w * hgt);
        for r in r0..=r1 {
            for c in c0..=c1 {
                pixels.push(colour(map, layer, r * map.cols() + c));
            }
        }
        h.set_partial([c0, r0], ColorImage::new([w, hgt], pixels), OPTIONS);
        true
    }

    /// The texture id, once built.
    pub fn id(&self) -> Option<egui::TextureId> {
        self.handle.as_ref().map(|h| h.id())
    }
}
