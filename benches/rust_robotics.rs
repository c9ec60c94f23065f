//! Our A*, JPS and Theta* against `rust_robotics_planning` (the Rust port of
//! PythonRobotics) on the same grid, 8-connected without corner cutting.
//! A benchmark, not a test: `cargo bench --bench rust_robotics` (release).
//!
//! Its grid is built from obstacle points (robot radius 0, a border of obstacle
//! points around the map); building it is slow and not timed: only searches are.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a benchmark may panic

use rust_robotics_planning::a_star::{AStarConfig, AStarPlanner};
use rust_robotics_planning::jps::{JPSConfig, JPSPlanner};
use rust_robotics_planning::lazy_theta_star::{LazyThetaStarConfig, LazyThetaStarPlanner};
use rust_robotics_planning::theta_star::{ThetaStarConfig, ThetaStarPlanner};
use std::time::Instant;
use tomstar::map::Map;
use tomstar::planner::bitgrid::BitGrid;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::jps::{JpsState, jps};
use tomstar::planner::theta::{ThetaState, theta_star};
use tomstar::planner::{AStarParams, NoObserver, PlannerSpec, plan};

/// The fastest of `runs` timings in milliseconds (the least disturbed on a
/// shared machine) and the last result.
fn fastest<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        last = Some(r);
    }
    (best, last.unwrap())
}

fn polyline(xs: &[f64], ys: &[f64]) -> f64 {
    xs.windows(2)
        .zip(ys.windows(2))
        .map(|(x, y)| ((x[1] - x[0]).powi(2) + (y[1] - y[0]).powi(2)).sqrt())
        .sum()
}

fn compare(name: &str, map: &Map) {
    let p = map.problem().unwrap();
    let (rows, cols) = (map.rows() as i64, map.cols() as i64);
    let passable = p.passable();
    // Its coordinates: x = column, y = row; obstacles as points, with a border.
    let (mut ox, mut oy) = (Vec::new(), Vec::new());
    for r in -1..=rows {
        for c in -1..=cols {
            let inside = r >= 0 && c >= 0 && r < rows && c < cols;
            if !inside || !passable[(r * cols + c) as usize] {
                ox.push(c as f64);
                oy.push(r as f64);
            }
        }
    }
    let (sx, sy, gx, gy) = (
        p.start.1 as f64,
        p.start.0 as f64,
        p.goal.1 as f64,
        p.goal.0 as f64,
    );
    let runs = 11;

    let their_astar = AStarPlanner::new(
        &ox,
        &oy,
        AStarConfig {
            resolution: 1.0,
            robot_radius: 0.0,
            ..Default::default()
        },
    );
    let (t_astar, r) = fastest(runs, || their_astar.plan_xy(sx, sy, gx, gy).unwrap());
    let l_astar = polyline(&r.x_coords(), &r.y_coords());
    let their_jps = JPSPlanner::new(
        &ox,
        &oy,
        JPSConfig {
            resolution: 1.0,
            robot_radius: 0.0,
            ..Default::default()
        },
    );
    let (t_jps, r) = fastest(runs, || their_jps.plan_xy(sx, sy, gx, gy).unwrap());
    let l_jps = polyline(&r.x_coords(), &r.y_coords());
    let their_theta = ThetaStarPlanner::new(
        &ox,
        &oy,
        ThetaStarConfig {
            resolution: 1.0,
            robot_radius: 0.0,
            ..Default::default()
        },
    );
    let (t_theta, r) = fastest(runs, || their_theta.plan_xy(sx, sy, gx, gy).unwrap());
    let l_theta = polyline(&r.x_coords(), &r.y_coords());
    let their_lazy = LazyThetaStarPlanner::new(
        &ox,
        &oy,
        LazyThetaStarConfig {
            resolution: 1.0,
            robot_radius: 0.0,
            ..Default::default()
        },
    );
    let (t_lazy, r) = fastest(runs, || their_lazy.plan_xy(sx, sy, gx, gy).unwrap());
    let l_lazy = polyline(&r.x_coords(), &r.y_coords());

    let spec = PlannerSpec::AStar(AStarParams {
        connectivity: Connectivity::Eight,
        corners: Corners::NoCut,
        ..AStarParams::default()
    });
    let (o_astar, r) = fastest(runs, || plan(&p, &spec, &mut NoObserver).unwrap());
    let ol_astar = r.length.unwrap();
    let (o_grid, grid) = fastest(runs, || BitGrid::new(map.rows(), map.cols(), &passable));
    let mut st = JpsState::default();
    let (o_jps, r) = fastest(runs, || {
        jps(&grid, &mut st, map.index(p.start), map.index(p.goal)).unwrap()
    });
    let ol_jps = r.1;
    // Theta* checks line of sight with the grid's summed-area table too.
    let (o_sight, sight) = fastest(runs, || grid.clone().with_sight());
    let mut ts = ThetaState::default();
    let (o_theta, r) = fastest(runs, || {
        theta_star(&sight, &mut ts, p.start, p.goal).unwrap()
    });
    let ol_theta = r.1;

    println!(
        "{name} ({}x{}), fastest of {runs}, ms (length):",
        rows, cols
    );
    println!(
        "  A*:          ours {o_astar:8.3} ({ol_astar:.2})  theirs {t_astar:8.3} ({l_astar:.2})  {:.1}x",
        t_astar / o_astar
    );
    println!(
        "  JPS:         ours {o_jps:8.3} ({ol_jps:.2})  theirs {t_jps:8.3} ({l_jps:.2})  {:.1}x; our bit planes {o_grid:.3} ms apart",
        t_jps / o_jps
    );
    println!(
        "  Theta*:      ours {o_theta:8.3} ({ol_theta:.2})  theirs {t_theta:8.3} ({l_theta:.2})  {:.1}x; our sight table {o_sight:.3} ms apart",
        t_theta / o_theta
    );
    println!(
        "  Lazy Theta*: ours = Theta* above            theirs {t_lazy:8.3} ({l_lazy:.2})  {:.1}x",
        t_lazy / o_theta
    );
    println!(
        "  our Theta* is {:.2} % shorter than our A*, {:+.3} against their Theta*",
        100.0 * (1.0 - ol_theta / ol_astar),
        ol_theta - l_theta
    );
    assert!((ol_jps - ol_astar).abs() < 1e-9, "JPS is optimal");
    // Both sides' A* and JPS are optimal under the same rule: the same
    // length (the README's "367.87 both").
    for (what, theirs) in [("A*", l_astar), ("JPS", l_jps)] {
        assert!(
            (theirs - ol_astar).abs() < 1e-6,
            "their {what}: {theirs} against our optimum {ol_astar}"
        );
    }
    assert!(
        ol_theta <= l_theta + 1e-9,
        "our Theta* ({ol_theta}) is never longer than theirs ({l_theta})"
    );
    assert!(
        ol_theta <= ol_astar + 1e-9,
        "Theta* never longer than the grid optimum"
    );
}

fn main() {
    compare("ryu2_refined_240", &case("ryu2_refined_240.map"));
    compare("ryu2_refined_120", &case("ryu2_refined_120.map"));
    compare("ryu2_multipath", &case("ryu2_multipath.map"));
}

/// A shipped map by file name.
fn case(name: &str) -> Map {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("maps")
        .join(name);
    tomstar::io::read_map(&p, Default::default()).unwrap()
}
