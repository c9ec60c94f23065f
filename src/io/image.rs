//! PNG import (dark pixels are obstacles) and export of a map with a result overlay.

use super::ParseError;
use crate::map::{Cell, Map, Pos};
use crate::palette;

/// Whether bytes are a PNG.
pub fn looks_like_png(bytes: &[u8]) -> bool {
    bytes.starts_with(b"\x89PNG\r\n\x1a\n")
}

/// Imports a PNG: pixels whose luminance (0..255) is below `threshold` are obstacles.
pub fn parse_png(bytes: &[u8], threshold: u8) -> Result<Map, ParseError> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder
        .read_info()
        .map_err(|e| ParseError::whole(format!("bad PNG: {e}")))?;
    let (w, h) = (reader.info().width as usize, reader.info().height as usize);
    Map::validate_size(h, w).map_err(|e| ParseError::whole(e.to_string()))?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|e| ParseError::whole(format!("bad PNG: {e}")))?;
    let channels = frame.color_type.samples();
    let data = &buf[..frame.buffer_size()];
    let mut cells = Vec::with_capacity(w * h);
    for y in 0..h {
        let row = &data[y * frame.line_size..];
        for x in 0..w {
            let p = &row[x * channels..x * channels + channels];
            let lum = match channels {
                1 | 2 => p[0] as f64,
                _ => 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64,
            };
            cells.push(if lum < threshold as f64 {
                Cell::Obstacle
            } else {
                Cell::Free
            });
        }
    }
    Map::from_cells(h, w, cells).ok_or_else(|| ParseError::whole("inconsistent PNG size"))
}

/// What to draw over the map in an exported picture.
#[derive(Default)]
pub struct Overlay<'a> {
    /// A* marks per cell ([`crate::planner::astar::OPEN`], [`crate::planner::astar::CLOSED`]).
    pub marks: Option<&'a [u8]>,
    /// A TOM density field (0..1).
    pub density: Option<&'a [f64]>,
    /// The path.
    pub path: &'a [Pos],
}

/// Renders the map and overlay to RGB pixels, `scale` pixels per cell, in the
/// editor's colours ([`palette`]).
pub fn render(map: &Map, overlay: &Overlay, scale: usize) -> (usize, usize, Vec<u8>) {
    let (w, h) = (map.cols() * scale, map.rows() * scale);
    let cleared = palette::cleared_cells(map);
    let layers = palette::Layers {
        marks: overlay.marks,
        density: overlay.density,
        cleared: cleared.as_deref(),
    };
    let cell_colour = palette::colours(map, &layers, overlay.path);
    let mut px = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let c = cell_colour[(y / scale) * map.cols() + x / scale];
            px[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&c);
        }
    }
    let centre = |p: Pos| {
        (
            (p.1 as f64 + 0.5) * scale as f64,
            (p.0 as f64 + 0.5) * scale as f64,
        )
    };
    // Any-angle paths (Theta*'s waypoints) jump over cells: their straight
    // segments are drawn between the cell centres, as the editor draws them.
    let half = (scale as f64 / 4.0).max(0.5);
    for pair in overlay.path.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if a.0.abs_diff(b.0) <= 1 && a.1.abs_diff(b.1) <= 1 {
            continue;
        }
        let ((x0, y0), (x1, y1)) = (centre(a), centre(b));
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()) * 2.0).ceil() as usize;
        for k in 0..=steps {
            let t = k as f64 / steps.max(1) as f64;
            let at = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            paint_around(&mut px, (w, h), at, half, Shape::Square, palette::PATH);
        }
    }
    // Start, goal and stopovers as discs at least 9 pixels across, so that on
    // a scan drawn at a pixel or two per cell they are still seen.
    let radius = (scale as f64 * 0.6).max(4.5);
    for (i, &cell) in map.cells().iter().enumerate() {
        if !matches!(cell, Cell::Free | Cell::Obstacle) {
            let at = centre(map.pos(i));
            paint_around(
                &mut px,
                (w, h),
                at,
                radius,
                Shape::Disc,
                palette::cell_rgb(cell),
            );
        }
    }
    (w, h, px)
}

/// What [`paint_around`] fills of the pixels within `reach` of a point.
#[derive(Clone, Copy, PartialEq)]
enum Shape {
    /// Every pixel of the box.
    Square,
    /// Those whose centres are within `reach`.
    Disc,
}

/// Paints the pixels of the box `x - reach .. x + reach` by `y - reach .. y +
/// reach` (clipped to the `w x h` picture), or of the disc inside it.
fn paint_around(
    px: &mut [u8],
    (w, h): (usize, usize),
    (x, y): (f64, f64),
    reach: f64,
    shape: Shape,
    colour: palette::Rgb,
) {
    let span = |v: f64| {
        (
            (v - reach).floor().max(0.0) as usize,
            (v + reach).ceil() as usize,
        )
    };
    let ((xa, xb), (ya, yb)) = (span(x), span(y));
    for py in ya..yb.min(h) {
        for pxl in xa..xb.min(w) {
            let (dx, dy) = (pxl as f64 + 0.5 - x, py as f64 + 0.5 - y);
            if shape == Shape::Square || dx * dx + dy * dy <= reach * reach {
                px[(py * w + pxl) * 3..(py * w + pxl) * 3 + 3].copy_from_slice(&colour);
            }
        }
    }
}

/// Encodes a map with an overlay as PNG; small maps are scaled up to about 480 px.
pub fn write_png(map: &Map, overlay: &Overlay) -> Result<Vec<u8>, String> {
    let (w, h, px) = render(map, overlay, png_scale(map));
    encode_rgb(w, h, &px)
}

/// The pixels per cell of [`write_png`]: small maps are scaled up to about 480 px.
pub fn png_scale(map: &Map) -> usize {
    let side = map.rows().max(map.cols()).max(1);
    (480 / side).clamp(1, 16)
}

/// Encodes `w x h` RGB pixels (row-major, 3 bytes each) as PNG.
pub fn encode_rgb(w: usize, h: usize, px: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(px).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_angle_segments_are_drawn_between_waypoints() {
        let m = Map::new(10, 10);
        let path = [(0, 0), (9, 9)];
        let overlay = Overlay {
            path: &path,
            ..Overlay::default()
        };
        let (w, _, px) = render(&m, &overlay, 4);
        // The diagonal's middle, far from both waypoints' cells, is path-red.
        let at = |x: usize, y: usize| &px[(y * w + x) * 3..(y * w + x) * 3 + 3];
        assert_eq!(at(20, 20), &palette::PATH);
        assert_eq!(at(36, 4), &palette::FREE, "off the segment");
    }

    #[test]
    fn png_round_trip_of_obstacles() {
        let mut m = Map::new(5, 7);
        m.set((2, 3), Cell::Obstacle);
        m.set((4, 6), Cell::Obstacle);
        let bytes = write_png(&m, &Overlay::default()).unwrap();
        assert!(looks_like_png(&bytes));
        let back = parse_png(&bytes, 128).unwrap();
        // Scaled up: each cell is a block of pixels.
        let s = back.cols() / 7;
        assert_eq!(back.rows(), 5 * s);
        assert_eq!(
            back.coarsen(s).unwrap().find(Cell::Obstacle),
            vec![(2, 3), (4, 6)]
        );
    }

    #[test]
    fn ends_are_seen_on_a_map_drawn_a_pixel_a_cell() {
        let mut m = Map::new(600, 600);
        m.set((100, 200), Cell::Start);
        let (w, _, px) = render(&m, &Overlay::default(), png_scale(&m));
        assert_eq!(png_scale(&m), 1);
        let at = |x: usize, y: usize| &px[(y * w + x) * 3..(y * w + x) * 3 + 3];
        // Four pixels (cells) away, still the start's disc.
        assert_eq!(at(204, 100), &palette::START);
        assert_eq!(at(200, 96), &palette::START);
        assert_eq!(at(210, 100), &palette::FREE);
    }
}
