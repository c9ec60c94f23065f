#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;
use std::time::Instant;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::{AStarParams, NoObserver, PlannerSpec, plan};
#[test]
#[ignore]
fn prof() {
    let map = common::case("ryu2_refined_240.map");
    let p = map.problem().unwrap();
    let spec = PlannerSpec::AStar(AStarParams {
        connectivity: Connectivity::Eight,
        corners: Corners::Cut,
        ..AStarParams::default()
    });
    let n: usize = std::env::var("N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    let mut best = f64::INFINITY;
    for _ in 0..n {
        let t = Instant::now();
        let r = plan(&p, &spec, &mut NoObserver).unwrap();
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(r);
    }
    println!("best {best:.3} ms");
}
