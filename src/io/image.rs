//! PNG import (dark pixels are obstacles) and export of a map with a result overlay.

use super::ParseError;
use crate::map::{Cell, Map, Pos};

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
    /// A* marks per cell (1 open, 2 closed), drawn light blue and yellow.
    pub marks: Option<&'a [u8]>,
    /// A TOM density field (0..1) drawn as grey-to-blue.
    pub density: Option<&'a [f64]>,
    /// The path, drawn red.
    pub path: &'a [Pos],
}

/// The colour of a map cell, as in the study's figures.
pub fn cell_rgb(c: Cell) -> [u8; 3] {
    match c {
        Cell::Free => [255, 255, 255],
        Cell::Obstacle => [40, 40, 40],
        Cell::Stopover => [230, 120, 0],
        Cell::Start => [0, 170, 0],
        Cell::Goal => [200, 0, 200],
    }
}

/// Renders the map and overlay to RGB pixels, `scale` pixels per cell.
pub fn render(map: &Map, overlay: &Overlay, scale: usize) -> (usize, usize, Vec<u8>) {
    let (w, h) = (map.cols() * scale, map.rows() * scale);
    let mut cell_colour: Vec<[u8; 3]> = map.cells().iter().map(|&c| cell_rgb(c)).collect();
    if let Some(d) = overlay.density {
        for (i, col) in cell_colour.iter_mut().enumerate() {
            if map.cells()[i] == Cell::Free {
                let x = d.get(i).copied().unwrap_or(0.0).clamp(0.0, 1.0);
                *col = [
                    (255.0 * (1.0 - x)) as u8,
                    (255.0 * (1.0 - 0.8 * x)) as u8,
                    255,
                ];
            }
        }
    }
    if let Some(m) = overlay.marks {
        for (i, col) in cell_colour.iter_mut().enumerate() {
            if map.cells()[i] == Cell::Free {
                match m.get(i) {
                    Some(1) => *col = [150, 210, 255],
                    Some(2) => *col = [255, 230, 80],
                    _ => {}
                }
            }
        }
    }
    for &p in overlay.path {
        if map.get(p) == Some(Cell::Free) {
            cell_colour[map.index(p)] = [220, 20, 20];
        }
    }
    let mut px = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let c = cell_colour[(y / scale) * map.cols() + x / scale];
            px[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&c);
        }
    }
    (w, h, px)
}

/// Encodes a map with an overlay as PNG; small maps are scaled up to about 480 px.
pub fn write_png(map: &Map, overlay: &Overlay) -> Result<Vec<u8>, String> {
    let side = map.rows().max(map.cols()).max(1);
    let scale = (480 / side).clamp(1, 16);
    let (w, h, px) = render(map, overlay, scale);
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(&px).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
