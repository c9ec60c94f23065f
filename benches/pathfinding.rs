//! A* against the `pathfinding` crate on the same grids, costs and heuristic.
//! A benchmark, not a test: `cargo bench --bench pathfinding` (release).
#![allow(clippy::unwrap_used, clippy::expect_used)] // a benchmark may panic

use std::time::Instant;
use tomstar::map::Map;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::{AStarParams, NoObserver, PlannerSpec, plan};

// The same step costs for pathfinding, scaled to integers (it needs `Ord`).
const STRAIGHT: u64 = 1_000_000;
const DIAGONAL: u64 = 1_414_214;

fn octile(dr: u64, dc: u64) -> u64 {
    let (lo, hi) = if dr < dc { (dr, dc) } else { (dc, dr) };
    (hi - lo) * STRAIGHT + lo * DIAGONAL
}

fn compare(name: &str, map: &Map) {
    let p = map.problem().unwrap();
    let (rows, cols) = (map.rows() as i64, map.cols() as i64);
    let passable = p.passable();
    let goal = p.goal;
    let spec = PlannerSpec::AStar(AStarParams {
        connectivity: Connectivity::Eight,
        corners: Corners::Cut,
        ..AStarParams::default()
    });
    let runs = 31;
    let mut ours = Vec::new();
    let mut ours_len = 0.0;
    let mut expanded = 0;
    for _ in 0..runs {
        let t = Instant::now();
        let r = plan(&p, &spec, &mut NoObserver).unwrap();
        ours.push(t.elapsed().as_secs_f64() * 1e3);
        ours_len = r.length.unwrap();
        expanded = r.expanded.unwrap();
    }
    let mut theirs = Vec::new();
    let mut their_len = 0;
    for _ in 0..runs {
        let t = Instant::now();
        let r = pathfinding::prelude::astar(
            &(p.start.0 as i64, p.start.1 as i64),
            |&(r, c)| {
                let mut v = Vec::with_capacity(8);
                for dr in -1..=1i64 {
                    for dc in -1..=1i64 {
                        let (nr, nc) = (r + dr, c + dc);
                        if (dr, dc) != (0, 0)
                            && nr >= 0
                            && nc >= 0
                            && nr < rows
                            && nc < cols
                            && passable[(nr * cols + nc) as usize]
                        {
                            v.push((
                                (nr, nc),
                                if dr != 0 && dc != 0 {
                                    DIAGONAL
                                } else {
                                    STRAIGHT
                                },
                            ));
                        }
                    }
                }
                v
            },
            |&(r, c)| octile(r.abs_diff(goal.0 as i64), c.abs_diff(goal.1 as i64)),
            |&(r, c)| (r as usize, c as usize) == goal,
        )
        .unwrap();
        theirs.push(t.elapsed().as_secs_f64() * 1e3);
        their_len = r.1;
    }
    // The fastest of many runs: the least disturbed by a shared machine.
    let fastest = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let (o, t) = (fastest(&ours), fastest(&theirs));
    assert!(
        (their_len as f64 / 1e6 - ours_len).abs() < 1e-3,
        "same optimum"
    );
    println!(
        "{name}: tomstar {o:.2} ms ({:.0} ns/expansion, {expanded} expanded), pathfinding {t:.2} ms: {:.1}x faster (fastest of {runs})",
        o * 1e6 / expanded as f64,
        t / o
    );
}

fn main() {
    compare("ryu2_refined_240", &case("ryu2_refined_240.map"));
    compare("random 600x600, 25 %", &Map::random(600, 600, 0.25, 7));
}

/// A shipped map by file name.
fn case(name: &str) -> Map {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("maps")
        .join(name);
    tomstar::io::read_map(&p, Default::default()).unwrap()
}
