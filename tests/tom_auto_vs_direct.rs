//! TOM auto with the default solver (multigrid CG where most of the map
//! conducts) against the direct Cholesky, the reference: the same outcome and
//! length on the study's cases, the refined series and the shipped real maps.
//! The big maps are an ignored test for release builds:
//! `cargo test --release --test tom_auto_vs_direct -- --ignored`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;
use common::case;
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
