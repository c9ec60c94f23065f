//! TOM re-planning after the map changes: warm-started from the last density
//! field (the blocked channel's material moves) against a cold start on the
//! changed map. Both must give a valid path; the ignored benchmark reports
//! iterations and times (`cargo test --release --test suite tom_replan:: -- --ignored --nocapture`).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::time::Instant;
use tomstar::bench::realmap::block_path;
use tomstar::map::Map;
use tomstar::planner::NoObserver;
use tomstar::planner::check::check_path;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::tom::optimize::{LegProblem, Optimized, optimize, optimize_warm};
use tomstar::planner::tom::{Timing, TomParams, extract::extract};

fn case2() -> Map {
    tomstar::io::study::parse(include_bytes!("../../maps/ryu2_multipath.map")).unwrap()
}

struct Run {
    out: Optimized,
    ms: f64,
    length: Option<f64>,
}

/// One TOM leg on `map`, cold or warm from `previous`, its path checked.
fn run(map: &Map, previous: Option<&[f64]>) -> Run {
    let problem = map.problem().unwrap();
    let params = TomParams::default();
    let mut timing = Timing::default();
    let t = Instant::now();
    let leg = LegProblem {
        map,
        start: problem.start,
        goal: problem.goal,
        params: &params,
        segment: 0,
    };
    let out = match previous {
        None => optimize(leg, &mut NoObserver, &mut timing),
        Some(p) => optimize_warm(leg, p, &mut NoObserver, &mut timing),
    }
    .unwrap();
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let path = extract(map, &out.density, problem.start, problem.goal, &|| false)
        .unwrap()
        .path;
    let length = path.map(|p| {
        check_path(&problem, &p, Connectivity::Eight, Corners::Cut)
            .unwrap_or_else(|e| panic!("TOM reported an invalid path: {e}"))
    });
    Run { out, ms, length }
}

#[test]
fn a_warm_start_finds_the_detour_around_a_new_wall() {
    let map = case2();
    let before = run(&map, None);
    assert!(before.length.is_some());
    let (blocked, _) = block_path(&map, 6).expect("a wall that keeps a path open");
    let warm = run(&blocked, Some(&before.out.density));
    let cold = run(&blocked, None);
    assert!(warm.length.is_some() && cold.length.is_some());
    // The detour is longer than the blocked path.
    assert!(warm.length.unwrap() > before.length.unwrap());
    // A field of the wrong size is ignored: a cold start.
    let other = run(&blocked, Some(&[1.0; 3]));
    assert_eq!(other.out.iterations, cold.out.iterations);
}

#[test]
#[ignore = "benchmark: run in release with --nocapture"]
fn warm_against_cold_after_a_wall_across_the_path() {
    for k in [1usize, 2, 6] {
        let map = if k == 1 {
            case2()
        } else {
            case2().refine(k).unwrap()
        };
        let before = run(&map, None);
        let (blocked, _) = block_path(&map, (map.rows() / 7).max(3)).unwrap();
        let (mut warm_ms, mut cold_ms) = (Vec::new(), Vec::new());
        let (mut warm, mut cold) = (None, None);
        for _ in 0..3 {
            let w = run(&blocked, Some(&before.out.density));
            let c = run(&blocked, None);
            warm_ms.push(w.ms);
            cold_ms.push(c.ms);
            (warm, cold) = (Some(w), Some(c));
        }
        let (w, c) = (warm.unwrap(), cold.unwrap());
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "{}x{}: before {:.3}; blocked: warm {} iterations, {:.1} ms, length {:.3}; cold {} iterations, {:.1} ms, length {:.3}",
            map.rows(),
            map.cols(),
            before.length.unwrap_or(f64::NAN),
            w.out.iterations,
            min(&warm_ms),
            w.length.unwrap_or(f64::NAN),
            c.out.iterations,
            min(&cold_ms),
            c.length.unwrap_or(f64::NAN),
        );
    }
}

/// The README's warm-against-cold table holds, row by row: the length
/// before the wall, and each start's iterations and length after it, against
/// a fresh run. Times are the ignored benchmark's above.
#[test]
fn the_readme_warm_and_cold_figures_hold() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    // "39, 27.8 ms, 62.385": iterations first, length last.
    let its_and_length = |cell: &str| {
        let parts: Vec<&str> = cell.split(", ").collect();
        (parts[0].to_string(), parts[parts.len() - 1].to_string())
    };
    let mut checked = 0;
    for (k, size) in [(1usize, "40x40"), (2, "80x80"), (6, "240x240")] {
        let line = readme
            .lines()
            .find(|l| l.starts_with(&format!("| {size} | ")))
            .unwrap_or_else(|| panic!("the README's {size} row"));
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let map = if k == 1 {
            case2()
        } else {
            case2().refine(k).unwrap()
        };
        let before = run(&map, None);
        let (blocked, _) = block_path(&map, (map.rows() / 7).max(3)).unwrap();
        let warm = run(&blocked, Some(&before.out.density));
        let cold = run(&blocked, None);
        let fresh = |r: &Run| {
            (
                r.out.iterations.to_string(),
                format!("{:.3}", r.length.unwrap()),
            )
        };
        assert_eq!(cells[2], format!("{:.3}", before.length.unwrap()), "{line}");
        assert_eq!(its_and_length(cells[3]), fresh(&warm), "warm: {line}");
        assert_eq!(its_and_length(cells[4]), fresh(&cold), "cold: {line}");
        checked += 1;
    }
    assert_eq!(checked, 3);
}
