//! ROS map_server maps: a YAML file (`image`, `resolution`, `origin`, `negate`,
//! `occupied_thresh`, `free_thresh`, `mode`) and its PGM image (P5 or P2).
//!
//! As map_server (trinary mode): `p = (255 - v) / 255` (or `v / 255` when
//! negated); `p >= occupied_thresh` is occupied, `p <= free_thresh` free, anything
//! else unknown. Image row 0 is the top of the map, and row 0 of the grid.

use super::ParseError;
use crate::map::{Cell, Map};

/// The YAML metadata of a map.
#[derive(Debug, Clone, PartialEq)]
pub struct RosMeta {
    /// The image path as written (relative to the YAML's folder).
    pub image: String,
    /// Metres per cell.
    pub resolution: f64,
    /// `(x, y, yaw)` of the lower-left pixel.
    pub origin: [f64; 3],
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupied probability threshold.
    pub occupied_thresh: f64,
    /// Free probability threshold.
    pub free_thresh: f64,
}

/// Whether bytes look like a map_server YAML.
pub fn looks_like_yaml(bytes: &[u8]) -> bool {
    std::str::from_utf8(bytes)
        .is_ok_and(|t| t.lines().any(|l| l.trim_start().starts_with("image:")))
}

/// The keys map_server requires (`mode` is optional, trinary by default).
pub const REQUIRED_KEYS: [&str; 6] = [
    "image",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
];

/// Parses the YAML metadata (the flat subset map_server writes). As
/// map_server, every key of [`REQUIRED_KEYS`] must be there; besides, the
/// resolution must be positive, the thresholds in [0, 1] with `free_thresh`
/// below `occupied_thresh`, and the image a plain file name (not a YAML list
/// or map).
pub fn parse_yaml(bytes: &[u8]) -> Result<RosMeta, ParseError> {
    let text =
        std::str::from_utf8(bytes).map_err(|_| ParseError::whole("not text (invalid UTF-8)"))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut meta = RosMeta {
        image: String::new(),
        resolution: 0.05,
        origin: [0.0; 3],
        negate: false,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
    };
    let mut seen: Vec<(&str, usize)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let Some((key, value)) = line.split_once(':') else {
            return Err(ParseError::at(
                i + 1,
                1,
                format!("expected 'key: value', found '{}'", line.escape_debug()),
            ));
        };
        let col = raw.find(':').map_or(1, |p| p + 2);
        let value = unquote(value.trim()).map_err(|m| ParseError::at(i + 1, col, m))?;
        let num = |v: &str| -> Result<f64, ParseError> {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    ParseError::at(
                        i + 1,
                        col,
                        format!("'{}' is not a number", v.escape_debug()),
                    )
                })
        };
        let key = key.trim();
        if let Some(k) = REQUIRED_KEYS.iter().find(|&&k| k == key) {
            seen.push((k, i + 1));
        }
        match key {
            "image" => {
                if value.is_empty() || value.starts_with(['[', '{', '&', '*', '!', '|', '>']) {
                    return Err(ParseError::at(
                        i + 1,
                        col,
                        format!(
                            "image '{}' is not a file name (a YAML list, map or tag is not read)",
                            value.escape_debug()
                        ),
                    ));
                }
                meta.image = value.to_string();
            }
            "resolution" => {
                meta.resolution = num(value)?;
                if meta.resolution <= 0.0 {
                    return Err(ParseError::at(
                        i + 1,
                        col,
                        format!("resolution {value} is not positive (metres per cell)"),
                    ));
                }
            }
            "negate" => {
                meta.negate = match value {
                    "0" | "false" | "False" => false,
                    "1" | "true" | "True" => true,
                    _ => {
                        return Err(ParseError::at(
                            i + 1,
                            col,
                            format!("negate '{}' is not 0 or 1", value.escape_debug()),
                        ));
                    }
                }
            }
            "occupied_thresh" => meta.occupied_thresh = num(value)?,
            "free_thresh" => meta.free_thresh = num(value)?,
            "origin" => {
                let inner = value
                    .strip_prefix('[')
                    .and_then(|v| v.strip_suffix(']'))
                    .ok_or_else(|| ParseError::at(i + 1, col, "origin must be [x, y, yaw]"))?;
                let parts: Vec<&str> = inner.split(',').collect();
                if parts.len() != 3 {
                    return Err(ParseError::at(i + 1, col, "origin must be [x, y, yaw]"));
                }
                for (k, p) in parts.iter().enumerate() {
                    meta.origin[k] = num(p)?;
                }
            }
            "mode" if value != "trinary" => {
                return Err(ParseError::at(
                    i + 1,
                    col,
                    format!(
                        "mode '{}' is not supported (only trinary)",
                        value.escape_debug()
                    ),
                ));
            }
            _ => {} // other keys are ignored, as map_server does
        }
    }
    let missing: Vec<&str> = REQUIRED_KEYS
        .iter()
        .copied()
        .filter(|k| !seen.iter().any(|(s, _)| s == k))
        .collect();
    if !missing.is_empty() {
        return Err(ParseError::whole(format!(
            "no {} (map_server requires {})",
            missing
                .iter()
                .map(|k| format!("'{k}:'"))
                .collect::<Vec<_>>()
                .join(", "),
            REQUIRED_KEYS.join(", ")
        )));
    }
    let line_of = |k: &str| seen.iter().rev().find(|(s, _)| *s == k).map_or(0, |s| s.1);
    for (k, v) in [
        ("occupied_thresh", meta.occupied_thresh),
        ("free_thresh", meta.free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(ParseError::at(
                line_of(k),
                1,
                format!("{k} {v} is outside [0, 1] (a probability)"),
            ));
        }
    }
    if meta.free_thresh >= meta.occupied_thresh {
        return Err(ParseError::at(
            line_of("free_thresh"),
            1,
            format!(
                "free_thresh {} is not below occupied_thresh {}: a cell would be both free and occupied",
                meta.free_thresh, meta.occupied_thresh
            ),
        ));
    }
    Ok(meta)
}

/// A YAML scalar without its quotes; an unclosed quote is an error.
fn unquote(v: &str) -> Result<&str, String> {
    for q in ['"', '\''] {
        if let Some(rest) = v.strip_prefix(q) {
            return rest
                .strip_suffix(q)
                .ok_or_else(|| format!("unclosed quote in {}", v.escape_debug()));
        }
    }
    Ok(v)
}

/// A decoded grey image.
#[derive(Debug)]
pub struct Gray {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Values scaled to 0..=255, row-major from the top.
    pub pixels: Vec<u8>,
}

/// Whether bytes look like a PGM.
pub fn looks_like_pgm(bytes: &[u8]) -> bool {
    // Any Netpbm magic (P1..P7 and whitespace): the PGM reader then says that
    // only P5 and P2 are read, instead of the study's reader calling "P7" a
    // bad cell value.
    matches!(bytes, [b'P', b'1'..=b'7', w, ..] if w.is_ascii_whitespace())
}

/// Decodes a PGM (P5 binary or P2 ASCII, maxval up to 65535).
pub fn parse_pgm(bytes: &[u8]) -> Result<Gray, ParseError> {
    let binary = match bytes.get(..2) {
        Some(b"P5") => true,
        Some(b"P2") => false,
        Some([b'P', d]) if d.is_ascii_digit() => {
            return Err(ParseError::whole(format!(
                "a P{} image (PBM, PPM or PAM): only greyscale PGM (P5 or P2) is read",
                *d as char
            )));
        }
        _ => return Err(ParseError::whole("not a PGM (expected P5 or P2)")),
    };
    let mut pos = 2;
    let mut header = [0usize; 3];
    for h in header.iter_mut() {
        // Skip whitespace and comments.
        loop {
            match bytes.get(pos) {
                Some(b) if b.is_ascii_whitespace() => pos += 1,
                Some(b'#') => {
                    while bytes.get(pos).is_some_and(|&b| b != b'\n') {
                        pos += 1;
                    }
                }
                _ => break,
            }
        }
        let start = pos;
        while bytes.get(pos).is_some_and(|b| b.is_ascii_digit()) {
            pos += 1;
        }
        let s = std::str::from_utf8(&bytes[start..pos]).unwrap_or("");
        *h = s
            .parse()
            .map_err(|_| ParseError::whole(format!("bad PGM header near byte {start}")))?;
    }
    let [width, height, maxval] = header;
    if maxval == 0 || maxval > 65535 {
        return Err(ParseError::whole(format!(
            "PGM maxval {maxval} is outside 1..65535"
        )));
    }
    Map::validate_size(height, width).map_err(|e| ParseError::whole(e.to_string()))?;
    let n = width * height;
    let scale = |v: usize| ((v * 255 + maxval / 2) / maxval) as u8;
    let size = format!("{width} wide by {height} high");
    // A value above maxval is a broken file, not a brighter pixel.
    let over = |v: usize, k: usize| {
        ParseError::whole(format!(
            "PGM value {v} (pixel {k}, row {}, column {}) is above its maxval {maxval}",
            k / width.max(1),
            k % width.max(1)
        ))
    };
    let mut pixels = Vec::with_capacity(n);
    if binary {
        pos += 1; // the single whitespace after maxval
        let wide = maxval > 255;
        let need = n * if wide { 2 } else { 1 };
        let data = bytes.get(pos..pos + need).ok_or_else(|| {
            ParseError::whole(format!("PGM data is truncated: {size} needs {need} bytes"))
        })?;
        let values: Vec<usize> = if wide {
            data.chunks_exact(2)
                .map(|p| ((p[0] as usize) << 8) | p[1] as usize)
                .collect()
        } else {
            data.iter().map(|&v| v as usize).collect()
        };
        for (k, v) in values.into_iter().enumerate() {
            if v > maxval {
                return Err(over(v, k));
            }
            pixels.push(scale(v));
        }
    } else {
        let text = std::str::from_utf8(&bytes[pos..])
            .map_err(|_| ParseError::whole("P2 data is not text"))?;
        // Lines and columns from the file's start, where the data starts.
        let first_line = 1 + bytes[..pos].iter().filter(|&&b| b == b'\n').count();
        let first_col = 1 + pos
            - bytes[..pos]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1);
        let mut end = (first_line, first_col);
        'lines: for (k, line) in text.lines().enumerate() {
            let (at_line, shift) = (first_line + k, if k == 0 { first_col } else { 1 });
            for tok in line.split_ascii_whitespace() {
                if pixels.len() == n {
                    break 'lines;
                }
                // The token's byte offset in its line (both slices of `text`).
                let col = tok.as_ptr() as usize - line.as_ptr() as usize + shift;
                end = (at_line, col + tok.len());
                let v: usize = tok.parse().map_err(|_| {
                    ParseError::at(at_line, col, format!("P2 value '{tok}' is not a number"))
                })?;
                if v > maxval {
                    return Err(over(v, pixels.len()));
                }
                pixels.push(scale(v));
            }
        }
        if pixels.len() != n {
            return Err(ParseError::at(
                end.0,
                end.1,
                format!(
                    "P2 data ends after {} values, {size} needs {n}",
                    pixels.len()
                ),
            ));
        }
    }
    Ok(Gray {
        width,
        height,
        pixels,
    })
}

/// Turns an occupancy image into a map (trinary). Unknown cells are obstacles
/// unless `unknown_free`.
pub fn to_map(img: &Gray, meta: &RosMeta, unknown_free: bool) -> Map {
    to_map_with(img, meta, unknown_free, None)
}

/// As [`to_map`]; with `grey_costs: Some(max)`, a pixel whose occupancy `p`
/// lies strictly between `free_thresh` and `occupied_thresh` is free with the
/// cost `1 + (max - 1) * (p - free_thresh) / (occupied_thresh - free_thresh)`
/// (light grey nearly floor, dark grey nearly `max`; as map_server's `scale`
/// mode, which passes such levels on as costs) instead of unknown.
pub fn to_map_with(img: &Gray, meta: &RosMeta, unknown_free: bool, grey_costs: Option<f32>) -> Map {
    let mut map = to_trinary(img, meta, unknown_free);
    let Some(max) = grey_costs.filter(|m| m.is_finite() && *m >= 1.0) else {
        return map;
    };
    let span = meta.occupied_thresh - meta.free_thresh;
    let mut costs = vec![1.0f32; map.cells().len()];
    let mut any = false;
    for (i, &v) in img.pixels.iter().enumerate() {
        let p = occupancy(v, meta);
        if p > meta.free_thresh && p < meta.occupied_thresh && span > 0.0 {
            let (r, c) = (i / img.width.max(1), i % img.width.max(1));
            map.set((r, c), Cell::Free);
            let x = 1.0 + (f64::from(max) - 1.0) * (p - meta.free_thresh) / span;
            costs[i] = (x as f32).max(1.0);
            any = true;
        }
    }
    if any {
        let terrain = crate::terrain::Terrain {
            costs: Some(costs),
            ..Default::default()
        };
        // Costs are >= 1 and finite by construction.
        let _ = map.set_terrain(terrain);
    }
    map
}

/// map_server's occupancy of a pixel value, 0 (free) to 1 (occupied).
fn occupancy(v: u8, meta: &RosMeta) -> f64 {
    if meta.negate {
        v as f64 / 255.0
    } else {
        (255.0 - v as f64) / 255.0
    }
}

fn to_trinary(img: &Gray, meta: &RosMeta, unknown_free: bool) -> Map {
    let cells = img
        .pixels
        .iter()
        .map(|&v| {
            let p = occupancy(v, meta);
            if p >= meta.occupied_thresh {
                Cell::Obstacle
            } else if p <= meta.free_thresh || unknown_free {
                Cell::Free
            } else {
                Cell::Obstacle
            }
        })
        .collect();
    Map::from_cells(img.height, img.width, cells).unwrap_or_else(|| Map::new(0, 0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_and_pgm() {
        let meta = parse_yaml(b"image: m.pgm\nresolution: 0.05\norigin: [-8.0, -8.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n").unwrap();
        assert_eq!(meta.origin, [-8.0, -8.0, 0.0]);
        let img = parse_pgm(b"P2\n# c\n3 1\n255\n0 205 254\n").unwrap();
        let m = to_map(&img, &meta, false);
        assert_eq!(m.cells(), &[Cell::Obstacle, Cell::Obstacle, Cell::Free]);
        let m = to_map(&img, &meta, true);
        assert_eq!(m.cells(), &[Cell::Obstacle, Cell::Free, Cell::Free]);
        let mut p5 = b"P5 2 1 255\n".to_vec();
        p5.extend([254, 0]);
        let img = parse_pgm(&p5).unwrap();
        assert_eq!(img.pixels, vec![254, 0]);
        assert!(parse_pgm(b"P5 4 4 255\n\x00").is_err());
    }

    #[test]
    fn grey_levels_become_costs() {
        let meta = parse_yaml(b"image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n").unwrap();
        // 254 free, 205 just past the free threshold, 128 mid grey, 0 occupied.
        let img = parse_pgm(b"P2\n4 1\n255\n254 205 128 0\n").unwrap();
        let m = to_map_with(&img, &meta, false, Some(11.0));
        assert_eq!(
            m.cells(),
            &[Cell::Free, Cell::Free, Cell::Free, Cell::Obstacle]
        );
        assert_eq!(m.cost((0, 0)), 1.0);
        assert!(
            m.cost((0, 1)) > 1.0 && m.cost((0, 1)) < 1.01,
            "{}",
            m.cost((0, 1))
        );
        let p = 127.0 / 255.0;
        let want = 1.0 + 10.0 * (p - 0.196) / (0.65 - 0.196);
        assert!((m.cost((0, 2)) - want).abs() < 1e-5);
        // Without the option, grey is unknown: an obstacle.
        assert_eq!(to_map(&img, &meta, false).get((0, 2)), Some(Cell::Obstacle));
    }

    #[test]
    fn other_netpbm_types_and_values_above_maxval_are_refused() {
        let e = parse_pgm(b"P7\nWIDTH 2\n").unwrap_err().to_string();
        assert!(e.contains("only greyscale PGM"), "{e}");
        assert!(looks_like_pgm(b"P6\n2 2\n255\n"));
        let e = parse_pgm(b"P2\n2 2\n255\n0 255\n300 7\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("300") && e.contains("row 1, column 0"), "{e}");
        let e = parse_pgm(b"P5\n2 1\n100\n\x05\xff")
            .unwrap_err()
            .to_string();
        assert!(e.contains("255") && e.contains("maxval 100"), "{e}");
        let e = parse_pgm(b"P2\n3 2\n255\n1 2\n").unwrap_err().to_string();
        assert!(e.contains("3 wide by 2 high"), "{e}");
        // P2 data's faults where they are: the value, the end of the data.
        assert!(e.starts_with("4:4: P2 data ends after 2 values"), "{e}");
        let e = parse_pgm(b"P2\n2 1\n255 0\n zz\n").unwrap_err().to_string();
        assert_eq!(e, "4:2: P2 value 'zz' is not a number");
    }
}
