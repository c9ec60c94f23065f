//! MovingAI scenarios: every problem's length must match the benchmark's
//! optimum (8-connected, sqrt 2 diagonals, no corner cutting).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::path::Path;
use tomstar::bench::{ScenOptions, ScenPlanner, run_scen};

#[test]
fn the_fixture_scenario_matches_every_optimum() {
    let scen = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/movingai/maze-32-32-4-random-1.scen");
    let s = run_scen(&scen, None, &ScenOptions::default(), &mut |_| {}).unwrap();
    assert_eq!(s.problems, 395);
    assert!(s.mismatches.is_empty(), "{}", s.report());
}

#[test]
fn the_shared_benchmark_matches_all_problems_when_present() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/movingai");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("{} is not here: skipped", dir.display());
        return;
    };
    let mut total = 0;
    let mut files = Vec::new();
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "scen") {
            let s = run_scen(&p, None, &ScenOptions::default(), &mut |_| {}).unwrap();
            assert!(s.mismatches.is_empty(), "{}", s.report());
            total += s.problems;
            files.push((e.file_name().to_string_lossy().into_owned(), s.problems));
        }
    }
    assert_eq!(total, 10_435, "every problem of the shared set");
    // The README's scenario table: each file's problems, all matched by A*
    // (here) and by JPS (`jps_theta.rs` checks every problem the same way).
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let rows: Vec<Vec<&str>> = readme
        .lines()
        .skip_while(|l| !l.starts_with("| scenario | problems | matched (A*/JPS) |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    files.sort();
    let mut said: Vec<(String, usize)> = rows
        .iter()
        .map(|r| {
            assert_eq!(r[3], format!("{}/{}", r[2], r[2]), "{r:?}");
            (r[1].to_string(), r[2].parse().unwrap())
        })
        .collect();
    said.sort();
    assert_eq!(said, files, "the README's scenario table");
}

#[test]
fn a_mismatch_is_reported_with_its_line_and_cells() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(
        dir.join("m.map"),
        "type octile\nheight 2\nwidth 3\nmap\n...\n...\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("m.scen"),
        "version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\t2.41421356\n0\tm.map\t3\t2\t0\t0\t2\t0\t3.0\n",
    )
    .unwrap();
    let s = run_scen(
        &dir.join("m.scen"),
        None,
        &ScenOptions::default(),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(s.matches, 1);
    assert_eq!(s.mismatches.len(), 1);
    assert_eq!(s.mismatches[0].line, 3);
    assert!(
        s.report()
            .contains("mismatch at line 3: (0, 0) -> (0, 2): expected 3.00000000, got 2.00000000"),
        "{}",
        s.report()
    );
}

#[test]
fn jps_on_every_core_matches_the_fixture_as_a_star_does() {
    let scen = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/movingai/maze-32-32-4-random-1.scen");
    let mut astar_lines = Vec::new();
    let options = ScenOptions {
        planner: ScenPlanner::AStar,
        jobs: Some(1),
        baseline: false,
    };
    let astar = run_scen(&scen, None, &options, &mut |l| astar_lines.push(l.clone())).unwrap();
    for jobs in [Some(1), Some(2), None] {
        let mut lines = Vec::new();
        let options = ScenOptions {
            planner: ScenPlanner::Jps,
            jobs,
            baseline: jobs == Some(2),
        };
        let s = run_scen(&scen, None, &options, &mut |l| lines.push(l.clone())).unwrap();
        assert_eq!(s.problems, 395);
        assert!(s.mismatches.is_empty(), "{}", s.report());
        // Lines come in file order whatever the threads, with A*'s lengths.
        assert_eq!(lines.len(), 395);
        for (a, j) in astar_lines.iter().zip(&lines) {
            assert_eq!(a.line, j.line);
            assert!((a.got.unwrap() - j.got.unwrap()).abs() < 1e-9);
        }
        // With a one-thread baseline, the speed-up is the ratio of wall times.
        // (--jobs is capped at the cores: a one-core machine runs no baseline.)
        if jobs == Some(2) && s.jobs > 1 {
            let one = s.wall_one_s.expect("a baseline was asked for");
            assert!((s.speedup().unwrap() - one / s.wall_s).abs() < 1e-9);
        } else {
            assert!(s.wall_one_s.is_none());
        }
        // Jump points are far fewer than A*'s expansions.
        assert!(
            s.expanded < astar.expanded,
            "{} vs {}",
            s.expanded,
            astar.expanded
        );
    }
}

#[test]
fn swamp_cells_are_plain_ground_for_the_benchmark_optimum() {
    // MovingAI's optima count every passable cell alike: a row of swamp is
    // 3 steps long for A* and JPS alike, whatever cost `S` carries elsewhere.
    let dir = std::env::temp_dir().join(format!("tomstar-swamp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("sw.map"),
        "type octile\nheight 1\nwidth 4\nmap\nSSSS\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("sw.map.scen"),
        "version 1\n0\tsw.map\t4\t1\t0\t0\t3\t0\t3.00000000\n",
    )
    .unwrap();
    for planner in [ScenPlanner::AStar, ScenPlanner::Jps] {
        let options = ScenOptions {
            planner,
            ..ScenOptions::default()
        };
        let s = run_scen(&dir.join("sw.map.scen"), None, &options, &mut |_| {}).unwrap();
        assert_eq!(s.problems, 1);
        assert!(s.mismatches.is_empty(), "{planner:?}: {}", s.report());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
