//! The study's `.map` format: comma-separated integers 0..4, one row per line
//! (MATLAB `dlmwrite` / `dlmread`).

use super::ParseError;
use crate::map::{Cell, Map};

/// Parses a study `.map` file. Accepts a trailing newline, CRLF and spaces
/// around values; anything else is an error naming the line and column.
pub fn parse(bytes: &[u8]) -> Result<Map, ParseError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let (line, col) = line_col(bytes, e.valid_up_to());
        ParseError::at(line, col, "not text (invalid UTF-8)")
    })?;
    if text.trim().is_empty() {
        return Err(ParseError::at(1, 1, "the file is empty"));
    }
    let mut cells = Vec::new();
    let mut cols = None;
    let mut rows = 0;
    let lines: Vec<&str> = text.split('\n').collect();
    // A single trailing newline (or CRLF) ends the last row; nothing more.
    let n = if text.ends_with('\n') {
        lines.len() - 1
    } else {
        lines.len()
    };
    for (li, raw) in lines.iter().take(n).enumerate() {
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        if line.trim().is_empty() {
            return Err(ParseError::at(
                li + 1,
                1,
                "empty line (expected a row of values 0..4)",
            ));
        }
        let mut count = 0;
        let mut col = 1;
        for field in line.split(',') {
            let v = field.trim();
            let at = col + (field.len() - field.trim_start().len());
            if v.is_empty() {
                return Err(ParseError::at(
                    li + 1,
                    at,
                    "empty field (expected a value 0..4)",
                ));
            }
            let cell = match v.parse::<i64>() {
                Ok(x) => u8::try_from(x)
                    .ok()
                    .and_then(Cell::from_value)
                    .ok_or_else(|| {
                        ParseError::at(li + 1, at, format!("value {x} is outside 0..4"))
                    })?,
                Err(_) => {
                    return Err(ParseError::at(
                        li + 1,
                        at,
                        format!("'{}' is not an integer 0..4", truncate(v)),
                    ));
                }
            };
            cells.push(cell);
            count += 1;
            col += field.len() + 1;
        }
        match cols {
            None => cols = Some(count),
            Some(c) if c != count => {
                return Err(ParseError::at(
                    li + 1,
                    1,
                    format!("row has {count} values, but the first row has {c}"),
                ));
            }
            _ => {}
        }
        rows += 1;
    }
    let cols = cols.ok_or_else(|| ParseError::at(1, 1, "the file is empty"))?;
    Map::validate_size(rows, cols).map_err(|e| ParseError::whole(e.to_string()))?;
    Map::from_cells(rows, cols, cells).ok_or_else(|| ParseError::whole("inconsistent size"))
}

/// Writes a map in the study's format (one row per line, trailing newline).
pub fn write(map: &Map) -> Vec<u8> {
    let mut out = Vec::with_capacity(map.rows() * (map.cols() * 2 + 1));
    for r in 0..map.rows() {
        for c in 0..map.cols() {
            if c > 0 {
                out.push(b',');
            }
            out.push(b'0' + map.cells()[r * map.cols() + c].value());
        }
        out.push(b'\n');
    }
    out
}

fn truncate(s: &str) -> String {
    let t: String = s.chars().take(12).collect();
    if t.len() < s.len() {
        format!("{t}...")
    } else {
        t
    }
}

/// 1-based line and column of a byte offset.
pub(crate) fn line_col(bytes: &[u8], offset: usize) -> (usize, usize) {
    let before = &bytes[..offset.min(bytes.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let col = offset
        - before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1)
        + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_matlab_writes() {
        let m = parse(b"3,0,1\r\n0, 2 ,4\r\n").unwrap();
        assert_eq!((m.rows(), m.cols()), (2, 3));
        assert_eq!(m.get((1, 1)), Some(Cell::Stopover));
        assert_eq!(write(&m), b"3,0,1\n0,2,4\n");
        assert_eq!(parse(&write(&m)).unwrap(), m);
    }

    #[test]
    fn errors_name_line_and_column() {
        let cases: [(&[u8], &str); 7] = [
            (b"0,0\n0,5\n", "2:3: value 5 is outside 0..4"),
            (
                b"0,0\n0\n",
                "2:1: row has 1 values, but the first row has 2",
            ),
            (b"0,x\n", "1:3: 'x' is not an integer 0..4"),
            (b"0,,0\n", "1:3: empty field"),
            (b"", "1:1: the file is empty"),
            (b"0,0\n\n0,0\n", "2:1: empty line"),
            (b"0,\xff\n", "1:3: not text"),
        ];
        for (input, want) in cases {
            let got = parse(input).unwrap_err().to_string();
            assert!(got.starts_with(want), "{got:?} should start with {want:?}");
        }
    }
}
