//! Tables defined once as a list of columns (key, header, unit, formatter) and
//! rendered from that list to aligned text, CSV, Markdown and JSON, so that a
//! header can never drift from its values and every format says the same.
//!
//! ```
//! use tomstar::table::{Column, Format, Value, render};
//!
//! struct Run { name: &'static str, ms: f64 }
//! let columns = [
//!     Column::new("name", "", 0, |r: &Run| Value::Text(Some(r.name.into()))),
//!     Column::new("time_ms", "ms", 2, |r: &Run| Value::Num(Some(r.ms))),
//! ];
//! let rows = [Run { name: "a", ms: 1.5 }, Run { name: "b", ms: 20.25 }];
//! assert_eq!(render(&columns, &rows, Format::Csv), "name,time_ms\na,1.50\nb,20.25\n");
//! assert!(render(&columns, &rows, Format::Json).contains("\"time_ms\": 20.25"));
//! ```

use serde_json::json;

/// Output formats of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Aligned text, for a terminal.
    Table,
    /// Comma-separated values with a header line.
    Csv,
    /// A Markdown table.
    Markdown,
    /// A JSON array of objects keyed by the columns' keys.
    Json,
}

/// One cell's value, before formatting. Missing values (`None`) are `-` in the
/// text formats and `null` in JSON.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Text.
    Text(Option<String>),
    /// Yes or no ("yes"/"no" in text, a boolean in JSON).
    Bool(bool),
    /// A number, printed with the column's decimals.
    Num(Option<f64>),
    /// A count.
    Count(Option<u64>),
    /// A list of numbers: JSON only (text formats show how many).
    Nums(Vec<f64>),
}

/// One column: its key (CSV header and JSON key), its unit, the decimals of
/// its numbers in text, and how to get its value from a row.
pub struct Column<R> {
    /// CSV header and JSON key, e.g. `time_mean_ms`.
    pub key: &'static str,
    /// The unit of its numbers ("ms", "%", "cells"; "" for none), for
    /// documentation and Markdown headers.
    pub unit: &'static str,
    /// Decimals of numbers in the text formats (JSON keeps full precision).
    pub digits: usize,
    /// The value of a row.
    pub value: fn(&R) -> Value,
    /// Which formats show it.
    pub shown: Shown,
}

impl<R> Clone for Column<R> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<R> Copy for Column<R> {}

/// The columns with these keys, in the keys' order, shown in every format
/// (a report's narrower view of a table). Unknown keys are skipped.
pub fn select<R>(columns: &[Column<R>], keys: &[&str]) -> Vec<Column<R>> {
    keys.iter()
        .filter_map(|k| columns.iter().find(|c| c.key == *k))
        .map(|c| Column {
            shown: Shown::All,
            ..*c
        })
        .collect()
}

/// Which formats show a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shown {
    /// Every format.
    All,
    /// Text, CSV and Markdown only.
    Text,
    /// JSON only (lists, long messages).
    Json,
}

impl<R> Column<R> {
    const fn with(
        key: &'static str,
        unit: &'static str,
        digits: usize,
        value: fn(&R) -> Value,
        shown: Shown,
    ) -> Column<R> {
        Column {
            key,
            unit,
            digits,
            value,
            shown,
        }
    }

    /// A column shown in every format.
    pub const fn new(
        key: &'static str,
        unit: &'static str,
        digits: usize,
        value: fn(&R) -> Value,
    ) -> Column<R> {
        Column::with(key, unit, digits, value, Shown::All)
    }

    /// A column shown only in JSON.
    pub const fn json(key: &'static str, unit: &'static str, value: fn(&R) -> Value) -> Column<R> {
        Column::with(key, unit, 0, value, Shown::Json)
    }

    /// A column shown only in the text formats.
    pub const fn text_only(
        key: &'static str,
        unit: &'static str,
        digits: usize,
        value: fn(&R) -> Value,
    ) -> Column<R> {
        Column::with(key, unit, digits, value, Shown::Text)
    }

    /// The cell of a row as text (`-` when missing).
    pub fn text(&self, row: &R) -> String {
        self.text_or(row, "-")
    }

    /// The cell as text, `missing` when there is no value (CSV: empty).
    fn text_or(&self, row: &R, missing: &str) -> String {
        let d = self.digits;
        match (self.value)(row) {
            Value::Text(t) => t.unwrap_or_else(|| missing.into()),
            Value::Bool(b) => if b { "yes" } else { "no" }.into(),
            Value::Num(v) => v
                .filter(|x| x.is_finite())
                .map_or(missing.into(), |x| format!("{x:.d$}")),
            Value::Count(v) => v.map_or(missing.into(), |x| x.to_string()),
            Value::Nums(v) => v.len().to_string(),
        }
    }

    /// The cell of a row as JSON.
    pub fn json_value(&self, row: &R) -> serde_json::Value {
        match (self.value)(row) {
            Value::Text(t) => json!(t),
            Value::Bool(b) => json!(b),
            Value::Num(v) => json!(v.filter(|x| x.is_finite())),
            Value::Count(v) => json!(v),
            Value::Nums(v) => json!(v),
        }
    }
}

/// The keys of the columns shown in text formats.
pub fn headers<R>(columns: &[Column<R>]) -> Vec<&'static str> {
    columns
        .iter()
        .filter(|c| c.shown != Shown::Json)
        .map(|c| c.key)
        .collect()
}

/// One row's text cells (the columns shown in text formats).
pub fn text_cells<R>(columns: &[Column<R>], row: &R) -> Vec<String> {
    columns
        .iter()
        .filter(|c| c.shown != Shown::Json)
        .map(|c| c.text(row))
        .collect()
}

/// Renders rows in a format. CSV fields that contain a comma or a quote are
/// quoted; missing values are empty in CSV, `-` in text and Markdown, `null`
/// in JSON.
pub fn render<R>(columns: &[Column<R>], rows: &[R], format: Format) -> String {
    if format == Format::Json {
        let array: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                let obj: serde_json::Map<String, serde_json::Value> = columns
                    .iter()
                    .filter(|c| c.shown != Shown::Text)
                    .map(|c| (c.key.to_string(), c.json_value(r)))
                    .collect();
                serde_json::Value::Object(obj)
            })
            .collect();
        return serde_json::to_string_pretty(&array).unwrap_or_default();
    }
    let shown: Vec<&Column<R>> = columns.iter().filter(|c| c.shown != Shown::Json).collect();
    let header: Vec<String> = shown.iter().map(|c| c.key.to_string()).collect();
    // CSV leaves a missing value empty (what CSV readers take as null);
    // the text formats show a dash.
    let missing = if format == Format::Csv { "" } else { "-" };
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| shown.iter().map(|c| c.text_or(r, missing)).collect())
        .collect();
    let mut s = String::new();
    match format {
        Format::Csv => {
            let field = |f: &String| {
                if f.contains([',', '"', '\n']) {
                    format!("\"{}\"", f.replace('"', "\"\""))
                } else {
                    f.clone()
                }
            };
            for line in std::iter::once(&header).chain(&body) {
                s += &line.iter().map(field).collect::<Vec<_>>().join(",");
                s.push('\n');
            }
        }
        Format::Markdown => {
            s += &format!(
                "| {} |\n|{}\n",
                header.join(" | "),
                "---|".repeat(header.len())
            );
            for r in &body {
                s += &format!("| {} |\n", r.join(" | "));
            }
        }
        Format::Table | Format::Json => {
            let mut w: Vec<usize> = header.iter().map(String::len).collect();
            for r in &body {
                for (i, c) in r.iter().enumerate() {
                    w[i] = w[i].max(c.len());
                }
            }
            let line = |r: &[String]| {
                r.iter()
                    .enumerate()
                    .map(|(i, c)| {
                        if i == 0 {
                            format!("{c:<0$}", w[i])
                        } else {
                            format!("{c:>0$}", w[i])
                        }
                    })
                    .collect::<Vec<_>>()
                    .join("  ")
                    .trim_end()
                    .to_string()
            };
            s += &line(&header);
            s.push('\n');
            for r in &body {
                s += &line(r);
                s.push('\n');
            }
        }
    }
    s
}
