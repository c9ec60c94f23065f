//! MovingAI benchmark maps (`type octile` header) and scenario files (`.scen`).
//!
//! Terrain: `.` and `G` are passable; `@`, `O`, `T` are blocked. `S` (swamp,
//! "passable from regular terrain") is passable at the cost [`SWAMP_COST`]
//! (MovingAI gives it no number). `W` (water, "traversable, but not passable
//! from terrain") needs moves that depend on where they come from, which this
//! tool's grid does not have: it is rejected with a message, never guessed.

use super::ParseError;
use crate::map::{Cell, Map, Pos};

/// The cost of a swamp cell `S` (plain floor costs 1; see [`crate::terrain`]).
pub const SWAMP_COST: f32 = 3.0;

/// Writes a map in MovingAI's format (`type octile`, `.` passable, `@`
/// blocked, `S` a cell costing [`SWAMP_COST`]), so that converted maps feed
/// `scen` and other tools. MovingAI maps hold no start, goal or stops (a
/// scenario names them): those cells are written passable. A cost other than
/// 1 and [`SWAMP_COST`], a clearance or an inflation has no letter, and is an
/// error rather than dropped.
pub fn write(map: &Map) -> Result<Vec<u8>, String> {
    let t = map.terrain();
    if t.clearance != 0.0 || t.inflation.is_some() {
        return Err("a MovingAI map holds no clearance or inflation: save it as .tmap".into());
    }
    let mut s = format!(
        "type octile\nheight {}\nwidth {}\nmap\n",
        map.rows(),
        map.cols()
    );
    for r in 0..map.rows() {
        for c in 0..map.cols() {
            let i = r * map.cols() + c;
            let cost = t.costs.as_ref().map_or(1.0, |v| v[i]);
            s.push(match map.cells()[i] {
                Cell::Obstacle => '@',
                _ if cost == 1.0 => '.',
                _ if cost == SWAMP_COST => 'S',
                _ => {
                    return Err(format!(
                        "the cost {cost} of cell ({r}, {c}) has no MovingAI letter (only 1 '.', and {SWAMP_COST} 'S'): save it as .tmap"
                    ));
                }
            });
        }
        s.push('\n');
    }
    Ok(s.into_bytes())
}

/// One problem of a scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenProblem {
    /// Line in the `.scen` file (1-based).
    pub line: usize,
    /// Bucket number.
    pub bucket: u32,
    /// Map file name as written in the scenario.
    pub map: String,
    /// Map width the scenario states.
    pub width: usize,
    /// Map height the scenario states.
    pub height: usize,
    /// Start `(row, col)`.
    pub start: Pos,
    /// Goal `(row, col)`.
    pub goal: Pos,
    /// Optimal length (8-connected, sqrt 2 diagonals, no corner cutting).
    pub optimal: f64,
    /// Where each of the line's nine fields starts (1-based column), for
    /// messages about one of them.
    pub columns: [usize; 9],
}

/// What the nine fields of a scenario line hold, for messages.
const SCEN_FIELDS: [&str; 9] = [
    "bucket",
    "map",
    "map width",
    "map height",
    "start x",
    "start y",
    "goal x",
    "goal y",
    "optimal length",
];

/// Whether bytes look like a MovingAI map.
pub fn looks_like_map(bytes: &[u8]) -> bool {
    bytes.starts_with(b"type ")
}

/// Parses a MovingAI `.map`.
pub fn parse_map(bytes: &[u8]) -> Result<Map, ParseError> {
    let text =
        std::str::from_utf8(bytes).map_err(|_| ParseError::whole("not text (invalid UTF-8)"))?;
    let mut lines = text.lines().enumerate();
    let mut height = None;
    let mut width = None;
    // The line after the last one read, where a missing row would start.
    let mut end = 1;
    for (i, line) in lines.by_ref() {
        end = i + 2;
        let line = line.trim();
        let mut parts = line.split_whitespace();
        match (parts.next(), parts.next()) {
            // Only the grid type whose moves are modelled: `type octile`
            // (8-connected); another would be read with the wrong moves.
            (Some("type"), Some("octile")) => {}
            (Some("type"), Some(other)) => {
                return Err(ParseError::at(
                    i + 1,
                    6,
                    format!("map type '{other}' is not read here (only 'octile')"),
                ));
            }
            (Some("height"), Some(v)) => {
                height = Some(
                    v.parse::<usize>()
                        .map_err(|_| ParseError::at(i + 1, 8, format!("bad height '{v}'")))?,
                )
            }
            (Some("width"), Some(v)) => {
                width = Some(
                    v.parse::<usize>()
                        .map_err(|_| ParseError::at(i + 1, 7, format!("bad width '{v}'")))?,
                )
            }
            (Some("map"), None) => break,
            _ => {
                return Err(ParseError::at(
                    i + 1,
                    1,
                    format!("unexpected header line '{line}'"),
                ));
            }
        }
    }
    let (Some(h), Some(w)) = (height, width) else {
        return Err(ParseError::whole("missing height or width in the header"));
    };
    Map::validate_size(h, w).map_err(|e| ParseError::whole(e.to_string()))?;
    let mut cells = Vec::with_capacity(h * w);
    let mut swamp = Vec::new();
    let mut rows = 0;
    for (i, line) in lines {
        end = i + 2;
        let line = line.trim_end_matches('\r');
        if rows == h {
            if line.trim().is_empty() {
                continue;
            }
            return Err(ParseError::at(i + 1, 1, format!("more than {h} rows")));
        }
        if line.len() != w {
            return Err(ParseError::at(
                i + 1,
                1,
                format!("row has {} cells, the header says {w}", line.len()),
            ));
        }
        for (j, ch) in line.bytes().enumerate() {
            cells.push(match ch {
                b'.' | b'G' => Cell::Free,
                b'@' | b'O' | b'T' => Cell::Obstacle,
                b'S' => {
                    swamp.push(rows * w + j);
                    Cell::Free
                }
                b'W' => {
                    return Err(ParseError::at(
                        i + 1,
                        j + 1,
                        "terrain 'W' (water: MovingAI lets only water cells enter it) is not modelled here: write '@' to block it or 'S' for a costly passable cell",
                    ));
                }
                other => {
                    return Err(ParseError::at(
                        i + 1,
                        j + 1,
                        format!("unknown terrain byte 0x{other:02x}"),
                    ));
                }
            });
        }
        rows += 1;
    }
    if rows != h {
        return Err(ParseError::at(
            end,
            1,
            format!("the file ends after {rows} rows, the header says {h}"),
        ));
    }
    let mut map =
        Map::from_cells(h, w, cells).ok_or_else(|| ParseError::whole("inconsistent size"))?;
    if !swamp.is_empty() {
        let mut costs = vec![1.0f32; h * w];
        for i in swamp {
            costs[i] = SWAMP_COST;
        }
        map.set_terrain(crate::terrain::Terrain {
            costs: Some(costs),
            ..Default::default()
        })
        .map_err(|e| ParseError::whole(e.to_string()))?;
    }
    Ok(map)
}

/// Parses a `.scen` file (version line, then 9 tab-separated fields per problem).
pub fn parse_scen(bytes: &[u8]) -> Result<Vec<ScenProblem>, ParseError> {
    let text =
        std::str::from_utf8(bytes).map_err(|_| ParseError::whole("not text (invalid UTF-8)"))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if i == 0 {
            if !line.starts_with("version") {
                return Err(ParseError::at(1, 1, "expected a 'version' line"));
            }
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() != 9 {
            return Err(ParseError::at(
                i + 1,
                1,
                format!("expected 9 tab-separated fields, found {}", f.len()),
            ));
        }
        // 1-based column of each field: the fields before it and their tabs.
        let mut columns = [1usize; 9];
        for k in 1..9 {
            columns[k] = columns[k - 1] + f[k - 1].chars().count() + 1;
        }
        let bad = |k: usize, what: &str| {
            ParseError::at(
                i + 1,
                columns[k],
                format!(
                    "field {} ({}) '{}' is not {what}",
                    k + 1,
                    SCEN_FIELDS[k],
                    f[k].trim()
                ),
            )
        };
        let num = |k: usize| -> Result<usize, ParseError> {
            f[k].trim()
                .parse::<usize>()
                .map_err(|_| bad(k, "a whole number >= 0"))
        };
        let optimal = f[8]
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x >= 0.0)
            .ok_or_else(|| bad(8, "a number >= 0"))?;
        out.push(ScenProblem {
            line: i + 1,
            bucket: num(0)? as u32,
            map: f[1].to_string(),
            width: num(2)?,
            height: num(3)?,
            start: (num(5)?, num(4)?),
            goal: (num(7)?, num(6)?),
            optimal,
            columns,
        });
    }
    if text.trim().is_empty() {
        return Err(ParseError::whole(
            "empty: a MovingAI scenario starts with a 'version' line, then one problem per line",
        ));
    }
    if out.is_empty() {
        return Err(ParseError::whole("no problems after the 'version' line"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_and_scen() {
        let m = parse_map(b"type octile\nheight 2\nwidth 3\nmap\n.@T\nG..\n").unwrap();
        assert_eq!((m.rows(), m.cols()), (2, 3));
        assert_eq!(m.get((0, 1)), Some(Cell::Obstacle));
        assert_eq!(m.get((1, 0)), Some(Cell::Free));
        let e = parse_map(b"type octile\nheight 1\nwidth 2\nmap\n.W\n").unwrap_err();
        assert!(e.to_string().starts_with("5:2: terrain 'W'"), "{e}");
        // Swamp: passable at its documented cost.
        let m = parse_map(b"type octile\nheight 1\nwidth 3\nmap\n.S.\n").unwrap();
        assert_eq!(m.get((0, 1)), Some(Cell::Free));
        assert_eq!(m.cost((0, 1)), f64::from(SWAMP_COST));
        assert_eq!(m.cost((0, 0)), 1.0);
        // Another grid type, and too few rows, each where it applies.
        let e = parse_map(b"type hex\nheight 1\nwidth 2\nmap\n..\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "1:6: map type 'hex' is not read here (only 'octile')"
        );
        let e = parse_map(b"type octile\nheight 3\nwidth 2\nmap\n..\n..\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "7:1: the file ends after 2 rows, the header says 3"
        );
        let e = parse_map(b"type octile\nheight 3\nwidth 2\nmap\n").unwrap_err();
        assert!(
            e.to_string().starts_with("5:1: the file ends after 0 rows"),
            "{e}"
        );
        let s = parse_scen(b"version 1\n0\tm.map\t3\t2\t0\t1\t2\t0\t2.41421356\n").unwrap();
        assert_eq!(s[0].start, (1, 0));
        assert_eq!(s[0].goal, (0, 2));
    }

    #[test]
    fn written_maps_read_back() {
        let m = parse_map(b"type octile\nheight 2\nwidth 3\nmap\n.@S\nG..\n").unwrap();
        let back = parse_map(&write(&m).unwrap()).unwrap();
        assert_eq!(back, m);
        assert_eq!(
            write(&m).unwrap(),
            b"type octile\nheight 2\nwidth 3\nmap\n.@S\n...\n"
        );
    }
}
