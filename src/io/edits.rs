//! Edit files for `tomstar replan`: a header `step,row,col,value`, then one
//! cell edit per line (value 0: the cell becomes free, 1: an obstacle).
//! Blank lines are skipped. Step 0 is the first plan, so edits start at step 1.
//! A step's edits apply together, so a cell made free and an obstacle in one
//! step is refused.
//!
//! ```
//! use tomstar::io::edits::parse;
//!
//! let edits = parse(b"step,row,col,value\n1,2,3,1\n1,2,4,1\n2,2,3,0\n")?;
//! assert_eq!(edits.len(), 3);
//! assert_eq!((edits[0].step, edits[0].pos, edits[0].obstacle), (1, (2, 3), true));
//! assert_eq!(edits[2].line, 4);
//! assert!(parse(b"step,row,col,value\n1,2,3,7\n").is_err());
//! // One cell made an obstacle and free in one step: which is meant?
//! let e = parse(b"step,row,col,value\n1,2,3,1\n1,2,3,0\n").unwrap_err();
//! assert!(e.to_string().starts_with("3:1: cell (2, 3) is made free in step 1"));
//! # Ok::<(), tomstar::io::ParseError>(())
//! ```

use super::{FileError, ParseError};
use crate::map::{Cell, Problem};
use std::path::Path;

/// One cell edit of an edit file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edit {
    /// The step it belongs to (from 1; the edits of one step apply together).
    pub step: usize,
    /// The cell, `(row, col)`.
    pub pos: crate::map::Pos,
    /// Whether the cell becomes an obstacle (value 1) or free (value 0).
    pub obstacle: bool,
    /// Its 1-based line in the file, for messages.
    pub line: usize,
}

/// The header every edit file starts with.
pub const HEADER: &str = "step,row,col,value";

/// Parses an edit file's content.
pub fn parse(bytes: &[u8]) -> Result<Vec<Edit>, ParseError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| ParseError::whole(format!("not UTF-8 text ({e})")))?;
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, header)) if header.trim().trim_start_matches('\u{feff}') == HEADER => {}
        Some((_, header)) => {
            return Err(ParseError::at(
                1,
                1,
                format!("expected the header '{HEADER}', found '{}'", header.trim()),
            ));
        }
        None => {
            return Err(ParseError::whole(format!(
                "empty: expected the header '{HEADER}'"
            )));
        }
    }
    let mut edits = Vec::new();
    // Per step and cell, the value and line of its first edit: the edits of
    // a step apply together, so one cell made both free and an obstacle
    // in a step has no meaning (the same value twice is the same edit).
    let mut seen = std::collections::HashMap::new();
    for (i, raw) in lines {
        let line = i + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = raw.split(',').collect();
        if fields.len() != 4 {
            return Err(ParseError::at(
                line,
                1,
                format!(
                    "expected 4 fields step,row,col,value, found {}",
                    fields.len()
                ),
            ));
        }
        // The 1-based column where each field starts, for the message.
        let mut column = 1;
        let mut numbers = [0usize; 4];
        for (k, (field, name)) in fields
            .iter()
            .zip(["step", "row", "col", "value"])
            .enumerate()
        {
            numbers[k] = field.trim().parse().map_err(|_| {
                ParseError::at(
                    line,
                    column,
                    format!(
                        "{name} '{}' is not a whole number of at least 0",
                        field.trim()
                    ),
                )
            })?;
            column += field.len() + 1;
        }
        let [step, row, col, value] = numbers;
        let obstacle = match value {
            0 => false,
            1 => true,
            v => {
                let at = raw.len() - fields[3].len() + 1;
                return Err(ParseError::at(
                    line,
                    at,
                    format!("value {v} is neither 0 (free) nor 1 (obstacle)"),
                ));
            }
        };
        if step == 0 {
            return Err(ParseError::at(
                line,
                1,
                "step 0 is the first plan, before any edit: edits start at step 1",
            ));
        }
        if let Some(&(first, at)) = seen.get(&(step, (row, col)))
            && first != obstacle
        {
            return Err(ParseError::at(
                line,
                1,
                format!(
                    "cell ({row}, {col}) is made {} in step {step}, and {} on line {at} of the same step",
                    if obstacle { "an obstacle" } else { "free" },
                    if first { "an obstacle" } else { "free" },
                ),
            ));
        }
        seen.entry((step, (row, col))).or_insert((obstacle, line));
        edits.push(Edit {
            step,
            pos: (row, col),
            obstacle,
            line,
        });
    }
    Ok(edits)
}

/// Checks edits against the map they apply to: every cell inside it, none on
/// the start, the goal or a stopover.
pub fn check(edits: &[Edit], problem: &Problem) -> Result<(), ParseError> {
    for e in edits {
        let what = match problem.map.get(e.pos) {
            None => {
                return Err(ParseError::at(
                    e.line,
                    1,
                    format!(
                        "cell ({}, {}) is outside the {}x{} map",
                        e.pos.0,
                        e.pos.1,
                        problem.rows(),
                        problem.cols()
                    ),
                ));
            }
            Some(Cell::Start) => "the start",
            Some(Cell::Goal) => "the goal",
            Some(Cell::Stopover) => "a stopover",
            Some(_) => continue,
        };
        return Err(ParseError::at(
            e.line,
            1,
            format!(
                "cell ({}, {}) is {what}: it cannot be edited",
                e.pos.0, e.pos.1
            ),
        ));
    }
    Ok(())
}

/// Reads and parses an edit file and checks it against the map.
pub fn read(path: &Path, problem: &Problem) -> Result<Vec<Edit>, FileError> {
    let wrap = |error| FileError::Parse {
        path: path.to_path_buf(),
        error,
    };
    let bytes = std::fs::read(path).map_err(|source| FileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let edits = parse(&bytes).map_err(wrap)?;
    check(&edits, problem).map_err(wrap)?;
    Ok(edits)
}
