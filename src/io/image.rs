//! PNG import (dark pixels are obstacles), maps saved as PNG (one pixel a
//! cell, read back as the same map), and pictures of a map with a result overlay.

use super::ParseError;
use crate::map::{Cell, Map, Pos};
use crate::palette;

/// Whether bytes are a PNG.
pub fn looks_like_png(bytes: &[u8]) -> bool {
    bytes.starts_with(b"\x89PNG\r\n\x1a\n")
}

/// The PNG text keyword that marks a map saved by [`write_map_png`]: its
/// start, goal and stopover colours are read back as those cells.
pub const MAP_KEYWORD: &str = "tomstar-map";

/// Imports a PNG: pixels whose luminance (0..255) is below `threshold` are
/// obstacles. A map saved by [`write_map_png`] (marked by [`MAP_KEYWORD`])
/// reads back as the map it was: its start, goal and stopover pixels too.
pub fn parse_png(bytes: &[u8], threshold: u8) -> Result<Map, ParseError> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder
        .read_info()
        .map_err(|e| ParseError::whole(format!("bad PNG: {e}")))?;
    let ours = reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .any(|t| t.keyword == MAP_KEYWORD);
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
            if ours && channels >= 3 {
                let rgb = [p[0], p[1], p[2]];
                if let Some(&special) = [Cell::Start, Cell::Goal, Cell::Stopover]
                    .iter()
                    .find(|&&c| palette::cell_rgb(c) == rgb)
                {
                    cells.push(special);
                    continue;
                }
            }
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

/// Saves a map as PNG, one pixel a cell in the editor's colours (obstacles
/// black, free white, start, goal and stopovers in theirs), marked with
/// [`MAP_KEYWORD`] so that [`parse_png`] reads back the same map. Costs,
/// clearance and inflation have no place in it: a map with terrain is refused.
pub fn write_map_png(map: &Map) -> Result<Vec<u8>, String> {
    if !map.terrain().is_plain() {
        return Err(
            "a PNG holds the cells only, and this map has costs, clearance or inflation: save it as .tmap"
                .into(),
        );
    }
    let px: Vec<u8> = map
        .cells()
        .iter()
        .flat_map(|&c| match c {
            Cell::Free => [255, 255, 255],
            Cell::Obstacle => [0, 0, 0],
            special => palette::cell_rgb(special),
        })
        .collect();
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, map.cols() as u32, map.rows() as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.add_text_chunk(
            MAP_KEYWORD.into(),
            "one pixel a cell: black obstacle, white free; start, goal and stopovers in tomstar's colours".into(),
        )
        .map_err(|e| e.to_string())?;
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(&px).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Pictures of one map with several results side by side (`compare
/// --png`): one tile per `(path, TOM density)`, left to right, 4 grey
/// pixels apart, each scaled as [`write_png`] scales one.
pub fn write_tiles(map: &Map, tiles: &[(Vec<Pos>, Option<Vec<f64>>)]) -> Result<Vec<u8>, String> {
    const GAP: usize = 4;
    let scale = png_scale(map);
    let rendered: Vec<(usize, usize, Vec<u8>)> = tiles
        .iter()
        .map(|(path, density)| {
            let overlay = Overlay {
                path,
                density: density.as_deref(),
                marks: None,
            };
            render(map, &overlay, scale)
        })
        .collect();
    let (tw, th) = (map.cols() * scale, map.rows() * scale);
    let n = rendered.len().max(1);
    let w = n * tw + (n - 1) * GAP;
    let mut px = vec![128u8; w * th * 3];
    for (k, (_, _, tile)) in rendered.iter().enumerate() {
        let x0 = k * (tw + GAP);
        for y in 0..th {
            let src = &tile[y * tw * 3..(y + 1) * tw * 3];
            px[(y * w + x0) * 3..(y * w + x0 + tw) * 3].copy_from_slice(src);
        }
    }
    encode_rgb(w, th, &px)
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
    fn a_map_saved_as_png_reads_back_the_same() {
        let mut m = Map::new(6, 9);
        m.set((0, 0), Cell::Start);
        m.set((5, 8), Cell::Goal);
        m.set((2, 4), Cell::Stopover);
        m.set((3, 3), Cell::Obstacle);
        let bytes = write_map_png(&m).unwrap();
        assert_eq!(parse_png(&bytes, 128).unwrap(), m);
        // A picture without the mark is read by luminance only.
        let picture = encode_rgb(9, 6, &[0u8; 9 * 6 * 3]).unwrap();
        assert_eq!(
            parse_png(&picture, 128).unwrap().find(Cell::Obstacle).len(),
            54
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
