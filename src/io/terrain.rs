//! Terrain files: a costs CSV beside a map (`--costs`), and the terrain map
//! format that keeps a map, its costs, clearance and inflation in one file.
//!
//! **Costs CSV**: comma-separated reals, one row per map row, the map's shape;
//! every value a number from 1 to 1e6 (`terrain::MAX_COST`), except on obstacle cells, where any
//! number is accepted and ignored (kept when it is a valid cost, else 1).
//!
//! **Terrain map** (`.tmap` by convention; detected by its first line):
//!
//! ```text
//! tomstar terrain 1
//! clearance 1.5
//! inflation 4 2
//! map
//! 3,0,1,0
//! 0,0,1,4
//! costs
//! 1,2.5,1,1
//! 1,1,1,1
//! ```
//!
//! The first line names the format and its version. Then, in any order and
//! each at most once, `clearance R` (cells, >= 0) and `inflation RADIUS SCALE`
//! (see [`crate::terrain`]); then `map` and the map's rows in the study's
//! format (0 free, 1 obstacle, 2 stopover, 3 start, 4 goal); then, optionally,
//! `costs` and one row of costs per map row, as the costs CSV. Lines starting
//! with `#` are comments. Errors name the line and column in the whole file.
//!
//! ```
//! use tomstar::io::terrain::{parse, write};
//!
//! let text = "tomstar terrain 1\nclearance 0.5\nmap\n3,0\n0,4\ncosts\n1,2\n1.5,1\n";
//! let map = parse(text.as_bytes())?;
//! assert_eq!(map.cost((0, 1)), 2.0);
//! assert_eq!(map.terrain().clearance, 0.5);
//! assert_eq!(parse(&write(&map))?, map);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::ParseError;
use super::study;
use crate::map::{Cell, Map};
use crate::terrain::{Inflation, Terrain};

/// The first line of a terrain map (then a space and the version).
pub const MAGIC: &str = "tomstar terrain";

/// Whether bytes look like a terrain map.
pub fn looks_like_terrain(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC.as_bytes())
}

/// Parses a costs CSV for `map`: one finite value >= 1 per cell (obstacle
/// cells: any number, stored as 1 when it is not a valid cost). `line0` is the file line of the first row
/// (1 for a costs file of its own), so errors point into the file.
pub fn parse_costs(bytes: &[u8], map: &Map, line0: usize) -> Result<Vec<f32>, ParseError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let (line, col) = study::line_col(bytes, e.valid_up_to());
        ParseError::at(line + line0 - 1, col, "not text (invalid UTF-8)")
    })?;
    // A spreadsheet's byte-order mark is not part of the first value.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let (rows, cols) = (map.rows(), map.cols());
    let mut costs = Vec::with_capacity(rows * cols);
    let lines: Vec<&str> = text.split('\n').collect();
    // Blank lines at the end (an editor's trailing newlines) hold no row.
    let n = lines
        .iter()
        .rposition(|l| !l.trim().is_empty())
        .map_or(0, |last| last + 1);
    if n == 0 || text.trim().is_empty() {
        return Err(ParseError::at(
            line0,
            1,
            format!("no costs (expected {rows} rows of {cols} values)"),
        ));
    }
    for (li, raw) in lines.iter().take(n).enumerate() {
        let line_no = line0 + li;
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        if li >= rows {
            return Err(ParseError::at(
                line_no,
                1,
                format!("more than {rows} rows of costs: the map has {rows} rows"),
            ));
        }
        let mut col = 1;
        let mut count = 0;
        for field in line.split(',') {
            let v = field.trim();
            let at = col + (field.len() - field.trim_start().len());
            if count >= cols {
                return Err(ParseError::at(
                    line_no,
                    at,
                    format!("more than {cols} costs in the row: the map has {cols} columns"),
                ));
            }
            // Checked as written (0.99999999 is below 1 even if its f32 is
            // not), then kept as f32, the precision costs are stored in, so
            // that a written value reads back to the same bits.
            let exact: f64 = v.parse().map_err(|_| {
                ParseError::at(
                    line_no,
                    at,
                    if v.is_empty() {
                        "empty field (expected a cost >= 1)".to_string()
                    } else {
                        format!("'{}' is not a number (expected a cost >= 1)", clip(v))
                    },
                )
            })?;
            let c = exact as f32;
            let obstacle = map.cells()[li * cols + count] == Cell::Obstacle;
            let valid = exact.is_finite()
                && (1.0..=f64::from(crate::terrain::MAX_COST)).contains(&exact)
                && c.is_finite();
            if obstacle {
                // Ignored by the planners; kept when valid, so a file reads
                // back as written.
                costs.push(if valid { c } else { 1.0 });
            } else if !valid {
                return Err(ParseError::at(
                    line_no,
                    at,
                    format!(
                        "the cost {v} is not a number from 1 to {} (the limit: dearer is as good as a wall)",
                        crate::terrain::MAX_COST
                    ),
                ));
            } else {
                costs.push(c);
            }
            count += 1;
            col += field.len() + 1;
        }
        if count != cols {
            return Err(ParseError::at(
                line_no,
                col.saturating_sub(1).max(1),
                format!("row has {count} costs, the map has {cols} columns"),
            ));
        }
    }
    if n != rows {
        // Where the missing row would start.
        return Err(ParseError::at(
            line0 + n,
            1,
            format!("the costs end after {n} rows, the map has {rows} rows"),
        ));
    }
    Ok(costs)
}

/// Writes the map's costs as a costs CSV (every cell 1 without costs). Each
/// value is written in full (the shortest form that reads back the same).
pub fn write_costs(map: &Map) -> Vec<u8> {
    let mut out = String::new();
    for r in 0..map.rows() {
        for c in 0..map.cols() {
            if c > 0 {
                out.push(',');
            }
            let x = map.terrain().cost(r * map.cols() + c) as f32;
            out.push_str(&format!("{x}"));
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// Parses a terrain map (see the module docs).
pub fn parse(bytes: &[u8]) -> Result<Map, ParseError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let (line, col) = study::line_col(bytes, e.valid_up_to());
        ParseError::at(line, col, "not text (invalid UTF-8)")
    })?;
    let lines: Vec<&str> = text.split('\n').collect();
    let line = |i: usize| lines[i].strip_suffix('\r').unwrap_or(lines[i]);
    let first = line(0).trim();
    match first.strip_prefix(MAGIC).map(str::trim) {
        Some("1") => {}
        Some(v) => {
            return Err(ParseError::at(
                1,
                MAGIC.len() + 2,
                format!(
                    "terrain map version '{}' (this tool reads version 1)",
                    clip(v)
                ),
            ));
        }
        None => return Err(ParseError::at(1, 1, format!("expected '{MAGIC} 1'"))),
    }
    let mut terrain = Terrain::default();
    let mut seen = (false, false);
    let mut i = 1;
    // The header: clearance and inflation, up to `map`.
    loop {
        if i >= lines.len() {
            return Err(ParseError::at(
                i,
                1,
                "no 'map' line (the map's rows follow it)",
            ));
        }
        let l = line(i).trim();
        let mut words = l.split_whitespace();
        match words.next() {
            None => {}
            Some(w) if w.starts_with('#') => {}
            Some("map") if words.next().is_none() => break,
            Some("clearance") if !seen.0 => {
                seen.0 = true;
                let v = words.next().unwrap_or("");
                terrain.clearance = number(v, i + 1, col_of(lines[i], v))?;
                if !(terrain.clearance.is_finite() && terrain.clearance >= 0.0) {
                    return Err(ParseError::at(
                        i + 1,
                        col_of(lines[i], v),
                        format!("the clearance {v} is not a finite number >= 0"),
                    ));
                }
            }
            Some("inflation") if !seen.1 => {
                seen.1 = true;
                let r = words.next().unwrap_or("");
                let s = words.next().unwrap_or("");
                let inf = Inflation {
                    radius: number(r, i + 1, col_of(lines[i], r))?,
                    scale: number(s, i + 1, col_of(lines[i], s))?,
                };
                let ok = |x: f64| x.is_finite() && x >= 0.0;
                if !(ok(inf.radius) && ok(inf.scale)) {
                    return Err(ParseError::at(
                        i + 1,
                        col_of(lines[i], r),
                        "the inflation needs a radius and a scale, finite numbers >= 0",
                    ));
                }
                terrain.inflation = Some(inf);
            }
            Some(w @ ("clearance" | "inflation")) => {
                return Err(ParseError::at(i + 1, 1, format!("'{w}' given twice")));
            }
            Some(w) => {
                return Err(ParseError::at(
                    i + 1,
                    1,
                    format!(
                        "unexpected '{}' (expected clearance, inflation or map)",
                        clip(w)
                    ),
                ));
            }
        }
        i += 1;
    }
    // The map's rows, up to `costs` or the end.
    let map_start = i + 1;
    let mut j = map_start;
    while j < lines.len() && line(j).trim() != "costs" {
        j += 1;
    }
    let shift = |e: ParseError, base: usize| ParseError {
        at: e.at.map(|(l, c)| (l + base - 1, c)),
        message: e.message,
    };
    let map_text = lines[map_start.min(lines.len())..j].join("\n");
    let map_text = if j < lines.len() {
        map_text + "\n"
    } else {
        map_text
    };
    let mut map = study::parse(map_text.as_bytes()).map_err(|e| shift(e, map_start + 1))?;
    if j < lines.len() {
        let rest = lines[j + 1..].join("\n");
        terrain.costs = Some(parse_costs(rest.as_bytes(), &map, j + 2)?);
    }
    map.set_terrain(terrain)
        .map_err(|e| ParseError::whole(e.to_string()))?;
    Ok(map)
}

/// Writes a terrain map (see the module docs); costs only when the map has them.
pub fn write(map: &Map) -> Vec<u8> {
    let t = map.terrain();
    let mut out = format!("{MAGIC} 1\n").into_bytes();
    if t.clearance != 0.0 {
        out.extend(format!("clearance {}\n", t.clearance).bytes());
    }
    if let Some(i) = t.inflation {
        out.extend(format!("inflation {} {}\n", i.radius, i.scale).bytes());
    }
    out.extend(b"map\n");
    out.extend(study::write(map));
    if t.costs.is_some() {
        out.extend(b"costs\n");
        out.extend(write_costs(map));
    }
    out
}

fn number(v: &str, line: usize, col: usize) -> Result<f64, ParseError> {
    if v.is_empty() {
        return Err(ParseError::at(line, col, "a number is missing"));
    }
    v.parse()
        .map_err(|_| ParseError::at(line, col, format!("'{}' is not a number", clip(v))))
}

/// The 1-based column of `word` (a slice of `line`) in `line`.
fn col_of(line: &str, word: &str) -> usize {
    let (a, b) = (line.as_ptr() as usize, word.as_ptr() as usize);
    if word.is_empty() || b < a || b > a + line.len() {
        line.trim_end().len() + 1
    } else {
        b - a + 1
    }
}

fn clip(s: &str) -> String {
    let t: String = s.chars().take(12).collect();
    if t.len() < s.len() {
        format!("{t}...")
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map2x3() -> Map {
        study::parse(b"3,0,1\n0,0,4\n").unwrap()
    }

    #[test]
    fn costs_errors_name_line_and_column() {
        let m = map2x3();
        let cases: [(&[u8], &str); 9] = [
            (b"1,2,x\n1,1,1\n", "ok"), // obstacle cell: 'x' is still not a number
            (
                b"1,0.5,1\n1,1,1\n",
                "1:3: the cost 0.5 is not a number from 1 to 1000000",
            ),
            (b"1,NaN,1\n1,1,1\n", "1:3: the cost NaN"),
            (b"1,1,1\n1,inf,1\n", "2:3: the cost inf"),
            (b"1,1,1\n1,1e39,1\n", "2:3: the cost 1e39"),
            (b"1,1,1\n1,ab,1\n", "2:3: 'ab' is not a number"),
            (b"1,1\n1,1,1\n", "1:4: row has 2 costs"),
            (b"1,1,1\n", "2:1: the costs end after 1 rows, the map has 2"),
            (b"1,1,1\n1,1,1\n1,1,1\n", "3:1: more than 2 rows"),
        ];
        for (input, want) in cases {
            let got = parse_costs(input, &m, 1);
            if want == "ok" {
                assert!(got.is_err(), "text on an obstacle cell is still an error");
                continue;
            }
            let got = got.unwrap_err().to_string();
            assert!(got.starts_with(want), "{got:?} should start with {want:?}");
        }
        // Values on obstacle cells are ignored, even below 1.
        let c = parse_costs(b"1,2.5,0\n1,1,1\n", &m, 1).unwrap();
        assert_eq!(c, vec![1.0, 2.5, 1.0, 1.0, 1.0, 1.0]);
        // Below 1 as written, though its f32 rounds to 1.
        let e = parse_costs(b"1,1,1\n0.99999999,1,1\n", &m, 1).unwrap_err();
        assert!(e.to_string().starts_with("2:1: the cost 0.99999999"), "{e}");
        // A spreadsheet's byte-order mark and trailing blank lines are fine.
        let c = parse_costs("\u{feff}1,2,1\r\n1,1,3\r\n\r\n\n".as_bytes(), &m, 1).unwrap();
        assert_eq!(c, vec![1.0, 2.0, 1.0, 1.0, 1.0, 3.0]);
    }

    #[test]
    fn terrain_maps_round_trip_and_errors_point_into_the_file() {
        let mut m = map2x3();
        m.set_terrain(Terrain {
            costs: Some(vec![1.0, 2.5, 1.0, 7.25, 1.0, 1.0]),
            clearance: 0.75,
            inflation: Some(Inflation {
                radius: 3.0,
                scale: 0.5,
            }),
        })
        .unwrap();
        let bytes = write(&m);
        assert!(looks_like_terrain(&bytes));
        assert_eq!(parse(&bytes).unwrap(), m);
        // Without costs or a header line.
        let plain = map2x3();
        assert_eq!(parse(&write(&plain)).unwrap(), plain);
        let bad: [(&[u8], &str); 6] = [
            (
                b"tomstar terrain 2\nmap\n3,4\n",
                "1:17: terrain map version '2'",
            ),
            (
                b"tomstar terrain 1\nclearance -1\nmap\n3,4\n",
                "2:11: the clearance -1",
            ),
            (
                b"tomstar terrain 1\nspeed 3\nmap\n3,4\n",
                "2:1: unexpected 'speed'",
            ),
            (
                b"tomstar terrain 1\nmap\n3,4\n3,7\n",
                "4:3: value 7 is outside 0..4",
            ),
            (
                b"tomstar terrain 1\nmap\n3,4\ncosts\n1,0\n",
                "5:3: the cost 0",
            ),
            (b"tomstar terrain 1\nclearance 1\n", "3:1: no 'map' line"),
        ];
        for (input, want) in bad {
            let got = parse(input).unwrap_err().to_string();
            assert!(got.starts_with(want), "{got:?} should start with {want:?}");
        }
    }
}
