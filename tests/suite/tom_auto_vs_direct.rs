//! TOM auto with the default solver (multigrid CG where most of the map
//! conducts) against the direct Cholesky, the reference: the same outcome and
//! length on the study's cases, the refined series and the shipped real maps.
//! The big maps are an ignored test for release builds:
//! `cargo test --release --test suite tom_auto_vs_direct:: -- --ignored`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::case;
use tomstar::map::Problem;
use tomstar::planner::tom::TomParams;
use tomstar::planner::tom::fe::LinearSolver;
use tomstar::planner::{NoObserver, PlannerSpec, plan};

/// Found and length with each solver.
fn both(p: &Problem) -> [(bool, Option<f64>); 2] {
    [LinearSolver::Auto, LinearSolver::Direct].map(|solver| {
        let spec = PlannerSpec::Tom(TomParams {
            solver,
            ..TomParams::default()
        });
        let r = plan(p, &spec, &mut NoObserver).unwrap();
        (r.found, r.length)
    })
}

fn assert_same(name: &str, p: &Problem) {
    let [default, direct] = both(p);
    assert_eq!(default.0, direct.0, "{name}: found");
    match (default.1, direct.1) {
        (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-9 * b, "{name}: {a} against {b}"),
        (a, b) => assert_eq!(a, b, "{name}"),
    }
}

#[test]
fn default_solver_matches_direct_on_the_study_cases() {
    for name in [
        "ryu1_symmetric.map",
        "ryu2_multipath.map",
        "astar_challenge.map",
        "maze.map",
        "ryu1_stopover.map",
        "ryu2_stopover.map",
        "ryu2_refined_80.map",
    ] {
        assert_same(name, &case(name).problem().unwrap());
    }
}

#[test]
#[ignore = "release: the refined series and the shipped real maps (about a minute)"]
fn default_solver_matches_direct_on_big_maps() {
    for name in [
        "ryu2_refined_120.map",
        "ryu2_refined_160.map",
        "ryu2_refined_200.map",
        "ryu2_refined_240.map",
    ] {
        assert_same(name, &case(name).problem().unwrap());
    }
    let refined = case("ryu2_multipath.map").refine(12).unwrap();
    assert_same("refined 480", &refined.problem().unwrap());
    // The shipped Nav2 maps as the bench runs them: coarsened to 7.5 cm,
    // start and goal far apart, and at full resolution.
    for name in ["nav2_tb3_sandbox.map", "nav2_depot.map"] {
        let mut m = case(name);
        m.clear_special();
        let coarse = tomstar::bench::realmaps::coarsen_for(&m, 0.05);
        for (label, m) in [("coarsened", coarse), ("full", m)] {
            let placed = tomstar::bench::realmap::place_far_apart(&m).unwrap();
            assert_same(&format!("{name} {label}"), &placed.problem().unwrap());
        }
    }
}

/// The peak resident memory of a child process, polled from
/// `/proc/PID/status` (`VmHWM` is a high-water mark, so the last reading
/// before it exits is its peak), in bytes; `None` where there is no `/proc`.
fn run_with_peak(cmd: &mut std::process::Command) -> (std::process::Output, Option<u64>) {
    let child = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let peak = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let (p, path) = (peak.clone(), status.clone());
    let poll = std::thread::spawn(move || {
        while let Ok(text) = std::fs::read_to_string(&path) {
            let kb = text
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok());
            match kb {
                Some(kb) => p.fetch_max(kb * 1024, std::sync::atomic::Ordering::Relaxed),
                // A zombie has no memory lines any more: it is done.
                None => break,
            };
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    });
    let out = child.wait_with_output().unwrap();
    poll.join().unwrap();
    let peak = peak.load(std::sync::atomic::Ordering::Relaxed);
    (out, (peak > 0).then_some(peak))
}

/// Case 2 refined to 4080x4080 (`refine --factor 102`), TOM auto from the
/// command line: the path A* finds, and the run's time and peak memory,
/// printed. The target is <= 15 s and <= 1.5 GB (90 bytes a cell);
/// measured 39.6 s and 4.49 GB (270 bytes a cell) before this test, 13.3 s
/// and 4.02 GB (242 bytes a cell) after the fifth session of that work, 3.43
/// GB (206 bytes a cell) since the sixth, 2.72 GB (167 bytes a cell) with
/// the single-precision hierarchy, 1.74 GB (104 bytes a cell) after the
/// eighth round (no stored load, temperatures, masks, scaled couplings or
/// finest right-hand side; half stencils; the path read-off in the
/// iteration's idle scratch) and 1.47 GB (88 bytes a cell) after the ninth
/// (CG keeps no product vector, the raw sensitivities are a band of rows),
/// so it holds the target: 90 bytes a cell and 15 s.
#[test]
#[ignore = "release, 16.6 M cells: about 20 s and 1.5 GB"]
fn case_2_at_4080_memory_and_time() {
    let bin = env!("CARGO_BIN_EXE_tomstar");
    let tmp = tempfile::tempdir().unwrap();
    let big = tmp.path().join("big.map");
    let refine = std::process::Command::new(bin)
        .args(["refine", "maps/ryu2_multipath.map"])
        .arg(&big)
        .args(["--factor", "102"])
        .output()
        .unwrap();
    assert!(refine.status.success(), "{refine:?}");
    let json = |planner: &str| {
        let t = std::time::Instant::now();
        let (out, peak) =
            run_with_peak(std::process::Command::new(bin).arg("plan").arg(&big).args([
                "--planner",
                planner,
                "--json",
            ]));
        assert!(out.status.success(), "{planner}: {out:?}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (v, t.elapsed().as_secs_f64(), peak)
    };
    let (astar, _, _) = json("astar");
    let (tom, seconds, peak) = json("tom");
    let cells = 4080.0 * 4080.0;
    let per_cell = peak.map(|b| b as f64 / cells);
    println!(
        "TOM at 4080x4080: {seconds:.1} s, {} iterations, peak {} ({} bytes a cell)",
        tom["iterations"],
        peak.map_or("unknown".into(), |b| format!("{:.2} GB", b as f64 / 1e9)),
        per_cell.map_or("?".into(), |b| format!("{b:.0}")),
    );
    let (a, t) = (
        astar["length"].as_f64().unwrap(),
        tom["length"].as_f64().unwrap(),
    );
    assert!(t >= a - 1e-6 && t <= a * 1.01, "TOM {t} against A* {a}");
    if let Some(b) = per_cell {
        assert!(b <= 90.0, "{b:.1} bytes a cell");
    }
    assert!(seconds <= 15.0, "{seconds:.1} s");
}
