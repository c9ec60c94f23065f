//! The README's tables of the study's cases (Tables 4.1-4.6) and of the
//! shipped Nav2 maps (Tables 4.8-4.9) give what a fresh `tomstar bench
//! --quick --sizes 40 --only study` gives: optima, TOM's lengths and gaps,
//! where it finds no path. Times are `bench`'s to re-measure, not compared.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::collections::HashMap;
use std::path::Path;

/// A bench CSV: its rows by `method` (the first row of a method: the
/// corner-cutting one, as the README's columns).
pub(super) fn rows(path: &Path) -> HashMap<String, HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = split_csv(lines.next().unwrap());
    let mut out = HashMap::new();
    for line in lines {
        let fields = split_csv(line);
        let row: HashMap<String, String> = header.iter().cloned().zip(fields).collect();
        out.entry(row["method"].clone()).or_insert(row);
    }
    out
}

/// One CSV line's fields (quoted fields may hold commas).
pub(super) fn split_csv(line: &str) -> Vec<String> {
    let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(std::mem::take(&mut field)),
            c => field.push(c),
        }
    }
    fields.push(field);
    fields
}

/// How the README writes a row's length: two decimals, "**no path**" (or
/// "no path") when the planner found none, and the gap when above 0.
pub(super) fn said(row: &HashMap<String, String>, with_gap: bool) -> String {
    if row["found"] != "yes" {
        return "no path".into();
    }
    let length: f64 = row["length"].parse().unwrap();
    let gap: f64 = row["gap_pct"].parse().unwrap();
    if with_gap && gap >= 0.005 {
        format!("{length:.2} (+{gap:.2} %)")
    } else {
        format!("{length:.2}")
    }
}

/// A README cell without emphasis and comments in brackets that are not a
/// gap ("357.23 (the wall is bypassed)" is "357.23").
pub(super) fn cell(s: &str) -> String {
    let s = s.replace("**", "");
    match s.find(" (") {
        Some(at) if !s[at..].starts_with(" (+") => s[..at].to_string(),
        _ => s,
    }
}

#[test]
fn the_readme_study_and_nav2_tables_hold() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args([
            "bench", "--quick", "--sizes", "40", "--only", "study", "--out",
        ])
        .arg(out.path())
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let table_rows =
        |line: &str| -> Vec<String> { line.split('|').map(|c| cell(c.trim())).collect() };
    let mut checked = 0;
    // | 4.N name | optimum | study | seed, study's Mmin | seed, formula | auto | ...
    for n in 1..=6 {
        let line = readme
            .lines()
            .find(|l| l.starts_with(&format!("| 4.{n} ")))
            .unwrap_or_else(|| panic!("the README's row of Table 4.{n}"));
        let cells = table_rows(line);
        let csv = rows(&out.path().join(format!("table_4_{n}.csv")));
        // The study's Mmin is in the method's name and differs by case.
        let by_prefix = |p: &str| {
            csv.iter()
                .find(|(m, _)| m.starts_with(p))
                .map(|(_, r)| r)
                .unwrap_or_else(|| panic!("Table 4.{n} has no row {p:?}"))
        };
        let fresh = [
            said(by_prefix("A* Dijkstra"), false),
            said(by_prefix("TOM seed, study Mmin"), false),
            said(by_prefix("TOM seed, seed Mmin formula"), false),
            said(by_prefix("TOM (auto)"), true),
        ];
        let readme_says = [
            cells[2].clone(),
            cells[4].clone(),
            cells[5].clone(),
            cells[6].clone(),
        ];
        assert_eq!(readme_says, fresh, "Table 4.{n}: {line}");
        checked += 1;
    }
    // | Nav2 name (RxC) | shipped `.map` | optimum | A* time | TOM | TOM time | blocked optimum | A* time | TOM | TOM time |
    for (name, file) in [
        ("Nav2 tb3_sandbox", "nav2_tb3_sandbox_map__shipped_"),
        ("Nav2 depot", "nav2_depot_map__shipped_"),
    ] {
        let line = readme
            .lines()
            .find(|l| l.starts_with(&format!("| {name} (")) && l.contains("| shipped `.map` |"))
            .unwrap_or_else(|| panic!("the README's {name} row"));
        let cells = table_rows(line);
        let (open, blocked) = (
            rows(&out.path().join(format!("real_{file}_4_8.csv"))),
            rows(&out.path().join(format!("real_{file}_4_9.csv"))),
        );
        let fresh = [
            said(&open["A* Dijkstra"], false),
            said(&open["TOM (auto)"], true),
            said(&blocked["A* Dijkstra"], false),
            said(&blocked["TOM (auto)"], true),
        ];
        let readme_says = [
            cells[3].clone(),
            cells[5].clone(),
            cells[7].clone(),
            cells[9].clone(),
        ];
        assert_eq!(readme_says, fresh, "{name}: {line}");
        checked += 1;
    }
    assert_eq!(checked, 8);
}

/// The README's hybrid table against a fresh `tomstar bench --quick --sizes
/// 40 --only hybrid` (1 s in release): for the 40x40 cases and the shipped
/// Nav2 rows, A*'s and the hybrid's expansions, their ratio and the
/// corridor's share of the free cells. (The refined 120-960 rows need the
/// full bench; `readme_examples.rs` checks 120 and 240 by `compare`.)
#[test]
fn the_readme_hybrid_table_holds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args([
            "bench", "--quick", "--sizes", "40", "--only", "hybrid", "--out",
        ])
        .arg(out.path())
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(out.path().join("hybrid.csv")).unwrap();
    let mut lines = csv.lines();
    let header = split_csv(lines.next().unwrap());
    let bench: HashMap<String, HashMap<String, String>> = lines
        .map(|l| {
            let row: HashMap<String, String> = header.iter().cloned().zip(split_csv(l)).collect();
            (row["map"].clone(), row)
        })
        .collect();
    let table = readme
        .lines()
        .skip_while(|l| !l.starts_with("| map | A* expanded | hybrid expanded |"))
        .take_while(|l| l.starts_with('|'));
    let mut checked = 0;
    for line in table {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let name = cells[1];
        let key = if let Some(case) = name.strip_suffix(" (40x40)") {
            format!("{case}.map")
        } else if let Some(rest) = name.strip_prefix("nav2_") {
            // "nav2_depot, blocked (154x302)" is the bench's
            // "nav2_depot.map (shipped), blocked".
            let (map, variant) = rest.split_once(", ").unwrap();
            let variant = variant.split(" (").next().unwrap();
            format!("nav2_{map}.map (shipped), {variant}")
        } else {
            continue;
        };
        let row = bench
            .get(&key)
            .unwrap_or_else(|| panic!("bench has no row {key:?} for {line}"));
        let ratio: f64 = row["expanded_ratio"].parse().unwrap();
        let ratio = if (ratio - 1.0).abs() < 5e-4 {
            "1x".to_string()
        } else {
            format!("{ratio:.2}x")
        };
        let corridor: f64 = row["corridor_pct"].parse().unwrap();
        let fresh = (
            row["astar_expanded"].clone(),
            format!("{} ({ratio})", row["hybrid_expanded"]),
            format!("{corridor:.0} %"),
        );
        assert_eq!(
            (
                cells[2].to_string(),
                cells[3].to_string(),
                cells[6].to_string()
            ),
            fresh,
            "{line}"
        );
        checked += 1;
    }
    assert_eq!(checked, 8, "four 40x40 cases and four Nav2 rows");
}

/// One `plan --json` of a shipped map.
fn plan_json(args: &[&str]) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}

/// Table 4.7's TOM columns (the full `bench` run takes minutes even in
/// release), against fresh `plan` runs of the same maps (the shipped
/// refinements to 240, `refine --factor 12|24` above): TOM auto's
/// iterations, whether TOM seed connects (to 240), the solver table's
/// iterations and multigrid CG iterations (80 to 960), and the lengths the
/// text below it quotes.
#[test]
fn the_readme_refinement_iterations_hold() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let rows_of = |header: &str| -> Vec<&str> {
        readme
            .lines()
            .skip_while(|l| !l.starts_with(header))
            .take_while(|l| l.starts_with('|'))
            .collect()
    };
    let table = rows_of("| side | A* Diagonal | A* ns/expansion | TOM auto | TOM iterations |");
    let solvers = rows_of("| side | TOM auto, issue 13 start | TOM auto, default (mg) |");
    let row = |rows: &[&str], side: usize| -> Vec<String> {
        let line = rows
            .iter()
            .find(|l| l.starts_with(&format!("| {side} |")))
            .unwrap_or_else(|| panic!("Table 4.7's row {side}"));
        line.split('|').map(|c| c.trim().to_string()).collect()
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut lengths = Vec::new();
    for side in [40, 80, 120, 160, 200, 240, 480, 960] {
        let map = match side {
            40 => "maps/ryu2_multipath.map".to_string(),
            80..=240 => format!("maps/ryu2_refined_{side}.map"),
            _ => crate::common::refined_case2(tmp.path(), side),
        };
        let cells = row(&table, side);
        let auto = plan_json(&["plan", &map, "--planner", "tom", "--json"]);
        assert_eq!(auto["outcome"], "found", "{side}");
        let iterations = cells[5].split(' ').next().unwrap();
        assert_eq!(iterations, auto["iterations"].to_string(), "{cells:?}");
        if side <= 240 {
            let seed = plan_json(&["plan", &map, "--planner", "tom", "--mass", "seed", "--json"]);
            // "46 ms (no)": whether seed's field connects.
            let connected = if seed["found"] == true {
                "(yes)"
            } else {
                "(no)"
            };
            assert!(
                cells[7].ends_with(connected),
                "{cells:?}: seed {}",
                seed["outcome"]
            );
        }
        if side >= 80 {
            let by_solver = row(&solvers, side);
            assert_eq!(
                (by_solver[5].clone(), by_solver[6].clone()),
                (
                    auto["iterations"].to_string(),
                    auto["timing"]["cg_iterations"].to_string()
                ),
                "the solver table's row {side}: iterations, CG iterations"
            );
            assert_eq!(auto["timing"]["solver"], "mg", "{side}");
        }
        if side >= 240 {
            lengths.push(format!("{:.4} at {side}", auto["length"].as_f64().unwrap()));
        }
    }
    let said = format!(
        "found the same length with either solver and as A* ({})",
        lengths.join(", ")
    );
    let text = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(text.contains(&said), "the README should say {said:?}");
}
