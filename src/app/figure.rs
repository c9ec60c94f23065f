//! File > Export figure and `tomstar gui MAP --go --figure OUT.svg|png`: the
//! canvas as shown (one panel or the tiles, each with its title) with a
//! legend, as SVG (each map as an embedded one-pixel-per-cell image, paths
//! as polylines, start, goal and stops as circles, text as text) or as PNG at
//! 1x to 4x. No egui: the canvas describes what it shows as a [`Figure`],
//! and this module writes it.

use std::fmt::Write as _;
use tomstar::map::Pos;
use tomstar::palette::Rgb;

/// What the canvas shows, in screen points from its top-left corner.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Width in points.
    pub width: f64,
    /// Height in points (the legend included).
    pub height: f64,
    /// The panels, in the canvas's order.
    pub panels: Vec<FigurePanel>,
    /// The legend: colour and name, one entry per colour the panels use.
    pub legend: Vec<(Rgb, String)>,
}

/// One panel: its title and the map square with what is drawn over it.
#[derive(Debug, Clone, PartialEq)]
pub struct FigurePanel {
    /// The title (planner, length).
    pub title: String,
    /// Where the title's baseline starts.
    pub title_at: (f64, f64),
    /// The map's top-left corner.
    pub origin: (f64, f64),
    /// Points per cell.
    pub cell: f64,
    /// Rows and columns.
    pub size: (usize, usize),
    /// Each cell's colour (map, terrain, search marks, density field),
    /// row-major.
    pub cells: Vec<Rgb>,
    /// Paths through cell centres: colour, stroke width in points, cells.
    pub paths: Vec<(Rgb, f64, Vec<Pos>)>,
    /// Start, goal and stops: centre cell, radius in points, colour.
    pub markers: Vec<(Pos, f64, Rgb)>,
}

impl FigurePanel {
    /// The centre of a cell, in points.
    pub fn centre(&self, (r, c): Pos) -> (f64, f64) {
        (
            self.origin.0 + (c as f64 + 0.5) * self.cell,
            self.origin.1 + (r as f64 + 0.5) * self.cell,
        )
    }
}

/// The legend's height below the panels, in points.
pub const LEGEND_HEIGHT: f64 = 26.0;

/// The font size of titles and the legend, in points.
const FONT: f64 = 13.0;

fn hex([r, g, b]: Rgb) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// Text for XML: the five characters XML reserves, escaped.
fn xml_text(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// Standard base64 (RFC 4648, padded), for the embedded images.
fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The legend's entries laid out left to right: swatch x, text x.
fn legend_layout(figure: &Figure) -> Vec<(f64, f64)> {
    let mut x = 8.0;
    figure
        .legend
        .iter()
        .map(|(_, name)| {
            let at = (x, x + 16.0);
            // About 0.6 em per character of a proportional face.
            x += 16.0 + name.chars().count() as f64 * FONT * 0.6 + 18.0;
            at
        })
        .collect()
}

/// The figure as an SVG document.
pub fn svg(figure: &Figure) -> Result<String, String> {
    let (w, h) = (figure.width, figure.height);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r##"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.2} {h:.2}" font-family="sans-serif" font-size="{FONT}">
<rect width="100%" height="100%" fill="#ffffff"/>"##
    );
    for (k, p) in figure.panels.iter().enumerate() {
        let (rows, cols) = p.size;
        let px: Vec<u8> = p.cells.iter().flatten().copied().collect();
        let png = tomstar::io::image::encode_rgb(cols, rows, &px)?;
        let data = base64(&png);
        let (x, y) = p.origin;
        let _ = writeln!(s, r#"<g id="panel{k}">"#);
        let _ = writeln!(
            s,
            r#"<text x="{:.2}" y="{:.2}">{}</text>"#,
            p.title_at.0,
            p.title_at.1,
            xml_text(&p.title)
        );
        let _ = writeln!(
            s,
            r#"<image x="{x:.2}" y="{y:.2}" width="{:.2}" height="{:.2}" preserveAspectRatio="none" style="image-rendering:pixelated" image-rendering="optimizeSpeed" href="data:image/png;base64,{data}" xlink:href="data:image/png;base64,{data}"/>"#,
            cols as f64 * p.cell,
            rows as f64 * p.cell,
        );
        for (colour, width, path) in &p.paths {
            if path.len() < 2 {
                continue;
            }
            let points: Vec<String> = path
                .iter()
                .map(|&c| {
                    let (x, y) = p.centre(c);
                    format!("{x:.2},{y:.2}")
                })
                .collect();
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{width:.2}" stroke-linejoin="round" stroke-linecap="round"/>"#,
                points.join(" "),
                hex(*colour)
            );
        }
        for &(c, r, colour) in &p.markers {
            let (x, y) = p.centre(c);
            let _ = writeln!(
                s,
                r##"<circle cx="{x:.2}" cy="{y:.2}" r="{r:.2}" fill="{}" stroke="#ffffff" stroke-width="1.5"/>"##,
                hex(colour)
            );
        }
        let _ = writeln!(s, "</g>");
    }
    let y = h - LEGEND_HEIGHT / 2.0;
    let _ = writeln!(s, r#"<g id="legend">"#);
    for ((colour, name), (sx, tx)) in figure.legend.iter().zip(legend_layout(figure)) {
        let _ = writeln!(
            s,
            r##"<rect x="{sx:.2}" y="{:.2}" width="12" height="12" fill="{}" stroke="#808080" stroke-width="0.5"/><text x="{tx:.2}" y="{:.2}">{}</text>"##,
            y - 6.0,
            hex(*colour),
            y + 4.5,
            xml_text(name)
        );
    }
    let _ = writeln!(s, "</g>\n</svg>");
    Ok(s)
}

/// The figure as PNG, `scale` pixels per point (1 to 4).
pub fn png(figure: &Figure, scale: u32) -> Result<Vec<u8>, String> {
    use plotters::prelude::*;
    let k = f64::from(scale.clamp(1, 4));
    let (w, h) = (
        (figure.width * k).ceil().max(1.0) as u32,
        (figure.height * k).ceil().max(1.0) as u32,
    );
    if u64::from(w) * u64::from(h) > 200_000_000 {
        return Err(format!("a {w} x {h} picture is too large"));
    }
    let mut buf = vec![255u8; (w * h * 3) as usize];
    // The maps, nearest cell per pixel (as the canvas draws them magnified).
    for p in &figure.panels {
        let (rows, cols) = p.size;
        let (x0, y0) = (p.origin.0 * k, p.origin.1 * k);
        let side = p.cell * k;
        let (x1, y1) = (x0 + cols as f64 * side, y0 + rows as f64 * side);
        let xs = (x0.max(0.0) as u32)..(x1.ceil().min(f64::from(w)) as u32);
        for py in (y0.max(0.0) as u32)..(y1.ceil().min(f64::from(h)) as u32) {
            let r = ((f64::from(py) + 0.5 - y0) / side) as usize;
            if r >= rows {
                continue;
            }
            for px in xs.clone() {
                let c = ((f64::from(px) + 0.5 - x0) / side) as usize;
                if c >= cols {
                    continue;
                }
                let at = ((py * w + px) * 3) as usize;
                buf[at..at + 3].copy_from_slice(&p.cells[r * cols + c]);
            }
        }
    }
    tomstar::bench::plot::register()?;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let pt = |(x, y): (f64, f64)| ((x * k).round() as i32, (y * k).round() as i32);
        let font = |size: f64| ("sans-serif", size * k).into_font().color(&BLACK);
        let colour = |[r, g, b]: Rgb| RGBColor(r, g, b);
        for p in &figure.panels {
            let (tx, ty) = p.title_at;
            root.draw(&Text::new(p.title.clone(), pt((tx, ty - FONT)), font(FONT)))
                .map_err(err)?;
            for (c, width, path) in &p.paths {
                let points: Vec<(i32, i32)> = path.iter().map(|&c| pt(p.centre(c))).collect();
                let style = ShapeStyle {
                    color: colour(*c).to_rgba(),
                    filled: false,
                    stroke_width: (width * k).round().max(1.0) as u32,
                };
                root.draw(&PathElement::new(points, style)).map_err(err)?;
            }
            for &(c, r, m) in &p.markers {
                let at = pt(p.centre(c));
                let r = (r * k).round() as i32;
                root.draw(&Circle::new(at, r + k as i32, WHITE.filled()))
                    .map_err(err)?;
                root.draw(&Circle::new(at, r, colour(m).filled()))
                    .map_err(err)?;
            }
        }
        let y = figure.height - LEGEND_HEIGHT / 2.0;
        for ((c, name), (sx, tx)) in figure.legend.iter().zip(legend_layout(figure)) {
            let a = pt((sx, y - 6.0));
            let b = pt((sx + 12.0, y + 6.0));
            root.draw(&Rectangle::new([a, b], colour(*c).filled()))
                .map_err(err)?;
            root.draw(&Rectangle::new(
                [a, b],
                RGBColor(128, 128, 128).stroke_width(1),
            ))
            .map_err(err)?;
            root.draw(&Text::new(name.clone(), pt((tx, y - 7.0)), font(FONT)))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    tomstar::io::image::encode_rgb(w as usize, h as usize, &buf)
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Writes the figure to `path`: SVG for `.svg`, else PNG at `scale`.
pub fn write(figure: &Figure, path: &std::path::Path, scale: u32) -> Result<(), String> {
    let svg_file = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let bytes = if svg_file {
        svg(figure)?.into_bytes()
    } else {
        png(figure, scale)?
    };
    tomstar::io::write_atomic(path, &bytes).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_is_rfc_4648() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }
}
