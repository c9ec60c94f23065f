//! Drawing maps and results as textures (nearest filtering), with shared zoom and pan.

use egui::{Color32, ColorImage, Pos2, Rect, TextureHandle, TextureOptions, Vec2};
use tomstar::map::{Cell, Map, Pos};
use tomstar::palette;

/// Zoom and pan shared by every panel.
#[derive(Clone, Copy)]
pub struct View {
    /// Screen points per cell; 0 means "fit".
    pub zoom: f32,
    /// Cell coordinate at the panel's top-left corner.
    pub offset: Vec2,
}

impl Default for View {
    fn default() -> Self {
        View {
            zoom: 0.0,
            offset: Vec2::ZERO,
        }
    }
}

/// What a panel shows over the map.
#[derive(Default, Clone)]
pub struct Overlay {
    /// A* marks.
    pub marks: Option<Vec<u8>>,
    /// TOM density.
    pub density: Option<Vec<f64>>,
    /// The path.
    pub path: Vec<Pos>,
}

/// The path's colour.
const PATH: Color32 = rgb(palette::PATH);

const fn rgb([r, g, b]: palette::Rgb) -> Color32 {
    Color32::from_rgb(r, g, b)
}

/// The colour of one cell with an overlay: the core's palette, the same as
/// `plan --png` draws.
fn colour(map: &Map, ov: &Overlay, i: usize) -> Color32 {
    let layers = palette::Layers {
        marks: ov.marks.as_deref(),
        density: ov.density.as_deref(),
    };
    rgb(palette::cell_colour(map, &layers, i))
}

/// A texture that mirrors a map plus an overlay.
pub struct MapTexture {
    handle: Option<TextureHandle>,
    size: [usize; 2],
}

impl MapTexture {
    /// No texture yet.
    pub fn new() -> MapTexture {
        MapTexture {
            handle: None,
            size: [0, 0],
        }
    }

    /// Rebuilds the whole texture.
    pub fn rebuild(&mut self, ctx: &egui::Context, name: &str, map: &Map, ov: &Overlay) {
        let size = [map.cols(), map.rows()];
        let mut pixels: Vec<Color32> = (0..map.cells().len()).map(|i| colour(map, ov, i)).collect();
        for &p in &ov.path {
            if map.get(p) == Some(Cell::Free) {
                pixels[map.index(p)] = PATH;
            }
        }
        let image = ColorImage::new(size, pixels);
        match &mut self.handle {
            Some(h) if self.size == size => h.set(image, TextureOptions::NEAREST),
            _ => self.handle = Some(ctx.load_texture(name, image, TextureOptions::NEAREST)),
        }
        self.size = size;
    }

    /// Updates only the given cells (a brush stroke), via the bounding box of the change.
    pub fn update_cells(&mut self, map: &Map, ov: &Overlay, cells: &[usize]) -> bool {
        let Some(h) = &mut self.handle else {
            return false;
        };
        if cells.is_empty() || self.size != [map.cols(), map.rows()] {
            return cells.is_empty();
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
                pixels.push(colour(map, ov, r * map.cols() + c));
            }
        }
        for &(r, c) in &ov.path {
            if (r0..=r1).contains(&r)
                && (c0..=c1).contains(&c)
                && map.get((r, c)) == Some(Cell::Free)
            {
                pixels[(r - r0) * w + (c - c0)] = PATH;
            }
        }
        h.set_partial(
            [c0, r0],
            ColorImage::new([w, hgt], pixels),
            TextureOptions::NEAREST,
        );
        true
    }

    /// The texture id, once built.
    pub fn id(&self) -> Option<egui::TextureId> {
        self.handle.as_ref().map(|h| h.id())
    }
}

/// Screen rectangle of the map inside `panel` under a view.
pub fn map_rect(panel: Rect, rows: usize, cols: usize, view: &View) -> Rect {
    let zoom = effective_zoom(panel, rows, cols, view);
    let origin = panel.min - view.offset * zoom;
    Rect::from_min_size(origin, Vec2::new(cols as f32 * zoom, rows as f32 * zoom))
}

/// The zoom in points per cell ("fit" when 0).
pub fn effective_zoom(panel: Rect, rows: usize, cols: usize, view: &View) -> f32 {
    if view.zoom > 0.0 {
        view.zoom
    } else {
        (panel.width() / cols.max(1) as f32)
            .min(panel.height() / rows.max(1) as f32)
            .max(0.01)
    }
}

/// The cell under a screen position.
pub fn cell_at(rect: Rect, rows: usize, cols: usize, p: Pos2) -> Option<Pos> {
    if !rect.contains(p) {
        return None;
    }
    let c = ((p.x - rect.min.x) / rect.width() * cols as f32) as usize;
    let r = ((p.y - rect.min.y) / rect.height() * rows as f32) as usize;
    (r < rows && c < cols).then_some((r, c))
}
