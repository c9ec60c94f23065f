//! Re-planning against planning from scratch: 100 single cells blocked at
//! random positions of the current path (fixed seed), D* Lite's repair
//! against A* from scratch, on case 2 refined to 240x240 and a real map
//! (8-connected, corner cutting, and without). The expansion target (a median
//! repair under a quarter of scratch's) is checked here; times are reported.
//! A benchmark: `cargo test --release --test suite bench_replan:: -- --ignored --nocapture`.
//! (`tomstar bench` writes the same table, cutting corners, into its report.)
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use tomstar::bench::realmap::place_far_apart;
use tomstar::bench::replan::{BLOCKS, COLUMNS, SEED, blocks_on_path};
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::table::{Format, render};

fn maps() -> Vec<(String, tomstar::map::Problem)> {
    let refined = crate::common::case("ryu2_refined_240.map")
        .problem()
        .unwrap();
    let depot = place_far_apart(&crate::common::case("nav2_depot.map")).unwrap();
    vec![
        ("ryu2_refined_240".into(), refined),
        ("nav2_depot".into(), depot.problem().unwrap()),
    ]
}

#[test]
fn repairs_after_blocks_on_the_path_match_scratch() {
    // Few blocks, for CI: every repaired length equals A* from scratch.
    for (name, problem) in maps() {
        for corners in [Corners::Cut, Corners::NoCut] {
            let run =
                blocks_on_path(&name, &problem, Connectivity::Eight, corners, 15, SEED).unwrap();
            assert_eq!(run.mismatches, 0, "{name}");
            assert_eq!(run.repair_ms.len(), 15, "{name}");
        }
    }
}

#[test]
#[ignore = "benchmark: run in release with --ignored --nocapture"]
fn repairs_expand_under_a_quarter_of_scratch() {
    for corners in [Corners::Cut, Corners::NoCut] {
        let mut rows = Vec::new();
        for (name, problem) in maps() {
            let run = blocks_on_path(&name, &problem, Connectivity::Eight, corners, BLOCKS, SEED)
                .unwrap();
            assert_eq!(run.mismatches, 0, "{name}");
            rows.push(run);
        }
        println!(
            "corners {}:\n{}",
            corners.name(),
            render(&COLUMNS, &rows, Format::Table)
        );
        for r in &rows {
            assert!(
                r.expanded_ratio() < 0.25,
                "{}: ratio {}",
                r.name,
                r.expanded_ratio()
            );
        }
    }
}

/// A README number: digits with thin spaces as thousands separators ("14 800").
fn count(s: &str) -> u64 {
    s.trim()
        .replace(' ', "")
        .parse()
        .unwrap_or_else(|_| panic!("not a count: {s:?}"))
}

/// The README's re-planning table and the `tomstar bench` sentence under it
/// give what a fresh run gives: first-plan, median repair and median scratch
/// expansions and the cut-offs (deterministic: a fixed seed); times are
/// re-measured by `bench` and not compared.
#[test]
fn the_readme_replanning_figures_hold() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let maps = maps();
    let mut checked = 0;
    for line in readme.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | map | corners | first | repair | scratch | ...
        let name = match cells.get(1) {
            Some(n) if n.starts_with("case 2 refined, 240x240") => "ryu2_refined_240",
            Some(n) if n.starts_with("nav2_depot, 307x604") => "nav2_depot",
            _ => continue,
        };
        let corners = match cells[2] {
            "cut" => Corners::Cut,
            "no-cut" => Corners::NoCut,
            other => panic!("corners {other:?}"),
        };
        let problem = &maps.iter().find(|(n, _)| n == name).unwrap().1;
        let run =
            blocks_on_path(name, problem, Connectivity::Eight, corners, BLOCKS, SEED).unwrap();
        assert_eq!(run.mismatches, 0, "{name}");
        // Medians of 100 are the mean of the two middle ones: printed as the
        // benchmark's table prints them (`{:.0}`, ties to even: 8.5 is 8).
        let fresh = (
            run.first_expanded.to_string(),
            format!("{:.0}", run.repair_expanded_median()),
            format!("{:.0}", run.scratch_expanded_median()),
        );
        let readme = (
            count(cells[3]).to_string(),
            count(cells[4]).to_string(),
            count(cells[5]).to_string(),
        );
        assert_eq!(readme, fresh, "README's row {line}");
        checked += 1;
    }
    assert_eq!(checked, 4, "the README's re-planning table has four rows");

    // `tomstar bench --quick --sizes 40`'s replan section, and the sentence.
    let out = tempfile::tempdir().unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_tomstar"))
        .args(["bench", "--quick", "--only", "replan", "--out"])
        .arg(out.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let csv = std::fs::read_to_string(out.path().join("replan.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |k: &str| header.iter().position(|h| *h == k).unwrap();
    let depot: Vec<&str> = csv
        .lines()
        .find(|l| l.starts_with("nav2_depot"))
        .unwrap()
        .split(',')
        .collect();
    let after = |key: &str| {
        let at = readme
            .find(key)
            .unwrap_or_else(|| panic!("README lost {key:?}"))
            + key.len();
        readme[at..]
            .split([' ', '\n', ',', ';', ')'])
            .find(|w| !w.is_empty())
            .unwrap()
            .to_string()
    };
    assert_eq!(
        after("the bench coarsens it (the depot at"),
        depot[col("size")]
    );
    assert_eq!(
        after("where corridors are one cell wide:"),
        depot[col("cut_offs")],
        "cut-offs"
    );
    assert_eq!(
        after("cut the goal off; median repair"),
        depot[col("repair_expanded_median")]
    );
    assert_eq!(
        after("expansion against A*'s"),
        depot[col("scratch_expanded_median")]
    );
    assert_eq!(depot[col("mismatches")], "0");
}
