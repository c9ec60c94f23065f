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
    let refined = crate::common::case("ryu2_refined_240.map").problem().unwrap();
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
