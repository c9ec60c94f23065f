//! Jump Point Search and Theta* against checks written here: JPS's lengths are
//! an independent Dijkstra's (no corner cutting) on random maps and on every
//! MovingAI problem of the test data; Theta*'s waypoints pass an exact
//! line-of-sight test in integer arithmetic and are never longer than the
//! 8-connected optimum; both say "no path" exactly when none exists.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use proptest::prelude::*;
use std::path::Path;
use tomstar::map::{Map, Pos};
use tomstar::planner::bitgrid::BitGrid;
use tomstar::planner::check::check_path;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::jps::{JpsSearch, JpsState, jps};
use tomstar::planner::jumps::JumpTable;
use tomstar::planner::theta::{ThetaState, theta_star};

/// Whether the closed square of cell `(r, c)` and the segment between the
/// centres of `a` and `b` share a point. Doubled coordinates keep everything
/// integral: the square is `[2r-1, 2r+1] x [2c-1, 2c+1]`, the centres `(2r, 2c)`.
/// Separating axes: the two coordinate axes and the segment's normal.
fn segment_touches_square(a: Pos, b: Pos, r: usize, c: usize) -> bool {
    let (ax, ay) = (2 * a.0 as i64, 2 * a.1 as i64);
    let (bx, by) = (2 * b.0 as i64, 2 * b.1 as i64);
    let (x0, x1, y0, y1) = (
        2 * r as i64 - 1,
        2 * r as i64 + 1,
        2 * c as i64 - 1,
        2 * c as i64 + 1,
    );
    if ax.max(bx) < x0 || ax.min(bx) > x1 || ay.max(by) < y0 || ay.min(by) > y1 {
        return false;
    }
    let side = |x: i64, y: i64| ((bx - ax) * (y - ay) - (by - ay) * (x - ax)).signum();
    let s = [side(x0, y0), side(x0, y1), side(x1, y0), side(x1, y1)];
    !(s.iter().all(|&v| v > 0) || s.iter().all(|&v| v < 0))
}

/// Line of sight by brute force: no blocked cell of the map touches the segment.
fn exact_los(map: &Map, a: Pos, b: Pos) -> bool {
    (0..map.rows()).all(|r| {
        (0..map.cols()).all(|c| {
            map.cells()[r * map.cols() + c].passable() || !segment_touches_square(a, b, r, c)
        })
    })
}

fn length(points: &[Pos]) -> f64 {
    points
        .windows(2)
        .map(|w| {
            let (dr, dc) = (
                w[0].0.abs_diff(w[1].0) as f64,
                w[0].1.abs_diff(w[1].1) as f64,
            );
            (dr * dr + dc * dc).sqrt()
        })
        .sum()
}

fn passable(map: &Map) -> Vec<bool> {
    map.cells().iter().map(|c| c.passable()).collect()
}

/// A random map and two free cells of it (or the map's own start and goal).
fn arb_case() -> impl Strategy<Value = (Map, Pos, Pos)> {
    (
        1usize..30,
        1usize..30,
        0.0f64..0.5,
        any::<u64>(),
        any::<(u16, u16)>(),
    )
        .prop_map(|(r, c, d, seed, (i, j))| {
            let m = Map::random(r, c, d, seed);
            let free: Vec<Pos> = (0..r * c)
                .filter(|&k| m.cells()[k].passable())
                .map(|k| (k / c, k % c))
                .collect();
            let p = m.problem().ok();
            let (a, b) = match (p, free.is_empty()) {
                (Some(p), _) if i % 4 == 0 => (p.start, p.goal),
                (_, false) => (free[i as usize % free.len()], free[j as usize % free.len()]),
                _ => ((0, 0), (r - 1, c - 1)),
            };
            (m, a, b)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn jps_lengths_are_dijkstras((m, a, b) in arb_case()) {
        let grid = BitGrid::new(m.rows(), m.cols(), &passable(&m));
        let mut st = JpsState::default();
        let got = jps(&grid, &mut st, m.index(a), m.index(b));
        let free_ends = m.cells()[m.index(a)].passable() && m.cells()[m.index(b)].passable();
        let want = if free_ends { crate::common::plain_dijkstra(&m, a, b, true, false) } else { None };
        prop_assert_eq!(got.is_some(), want.is_some(), "found: {:?} vs {:?}", got, want);
        if let (Some((cells, len)), Some(want)) = (got, want) {
            prop_assert!((len - want).abs() < 1e-9, "length {} vs Dijkstra {}", len, want);
            // The cells form a legal no-cut path of that length.
            let mut with_ends = m.clone();
            with_ends.clear_special();
            let path: Vec<Pos> = cells.iter().map(|&i| m.pos(i)).collect();
            prop_assert_eq!(path.first(), Some(&a));
            prop_assert_eq!(path.last(), Some(&b));
            if a != b {
                let problem = tomstar::map::Problem { map: with_ends, start: a, goal: b, stops: vec![] };
                let checked = check_path(&problem, &path, Connectivity::Eight, Corners::NoCut)
                    .map_err(TestCaseError::fail)?;
                prop_assert!((checked - len).abs() < 1e-9);
            }
        }
    }

    /// JPS reading its jumps from the table made once per map (as `scen`
    /// does) finds the same jump points, path and length as on the bit planes.
    #[test]
    fn jps_on_the_jump_table_is_jps_on_the_planes((m, a, b) in arb_case()) {
        let planes = BitGrid::new(m.rows(), m.cols(), &passable(&m));
        let table = JumpTable::new(planes.clone()).map_err(|_| TestCaseError::fail("no table"))?;
        let (mut st1, mut st2) = (JpsState::default(), JpsState::default());
        let (s, g) = (m.index(a), m.index(b));
        let mut on_planes = JpsSearch::new(&planes, &mut st1, s, g, false);
        let mut on_table = JpsSearch::new(&table, &mut st2, s, g, false);
        prop_assert_eq!(on_planes.finish(), on_table.finish());
        prop_assert_eq!(on_planes.jump_points(), on_table.jump_points());
        prop_assert_eq!(on_planes.path(), on_table.path());
        prop_assert_eq!(on_planes.length(), on_table.length());
        prop_assert_eq!(on_planes.state().expanded, on_table.state().expanded);
        prop_assert_eq!(on_planes.state().scanned, on_table.state().scanned);
    }

    /// With the straight line as its estimate (bit planes only) and with the
    /// corners' (the sight table and a corner graph of up to 64 corners,
    /// whatever the map's size).
    #[test]
    fn theta_paths_see_through_and_are_never_longer((m, a, b) in arb_case()) {
        let mut st = ThetaState::default();
        let plain = BitGrid::new(m.rows(), m.cols(), &passable(&m));
        let with_corners = plain.clone().with_sight().with_corner_limit(64);
        for grid in [&plain, &with_corners] {
            let got = theta_star(grid, &mut st, a, b);
            let free_ends = m.cells()[m.index(a)].passable() && m.cells()[m.index(b)].passable();
            let grid_optimum = if free_ends { crate::common::plain_dijkstra(&m, a, b, true, false) } else { None };
            prop_assert_eq!(got.is_some(), grid_optimum.is_some());
            if let (Some((points, len)), Some(opt)) = (got, grid_optimum) {
                prop_assert_eq!(points.first(), Some(&a));
                prop_assert_eq!(points.last(), Some(&b));
                for w in points.windows(2) {
                    prop_assert!(exact_los(&m, w[0], w[1]), "segment {:?} -> {:?} touches a blocked cell", w[0], w[1]);
                }
                prop_assert!((length(&points) - len).abs() < 1e-9);
                prop_assert!(len <= opt + 1e-9, "Theta* {} longer than the grid optimum {}", len, opt);
            }
        }
    }
}

#[test]
fn the_exact_check_is_exact() {
    // Through a corner point: (0,0) -> (2,2) touches (0,1)'s and (1,0)'s squares at (0.5, 0.5).
    assert!(segment_touches_square((0, 0), (2, 2), 0, 1));
    assert!(segment_touches_square((0, 0), (2, 2), 1, 0));
    assert!(!segment_touches_square((0, 0), (2, 2), 0, 2));
    // Along an edge: (0,0) -> (1,2) meets (1,1)'s top edge at column 1's centre.
    assert!(segment_touches_square((0, 0), (1, 2), 1, 1));
    assert!(!segment_touches_square((0, 0), (1, 4), 0, 3));
    assert!(segment_touches_square((0, 0), (1, 4), 0, 2));
}

/// Every problem of a scenario file: JPS's length is the benchmark's optimum,
/// and Theta*'s is never longer (on a sample: every 7th problem).
fn check_scenario(scen: &Path) -> usize {
    let problems = tomstar::io::movingai::parse_scen(&std::fs::read(scen).unwrap()).unwrap();
    let dir = scen.parent().unwrap();
    let mut loaded: Option<(String, Map, BitGrid)> = None;
    let (mut jst, mut tst) = (JpsState::default(), ThetaState::default());
    for (k, p) in problems.iter().enumerate() {
        if loaded.as_ref().is_none_or(|l| l.0 != p.map) {
            let m = tomstar::io::read_map(&dir.join(&p.map), Default::default()).unwrap();
            let free = passable(&m);
            loaded = Some((
                p.map.clone(),
                m.clone(),
                BitGrid::new(m.rows(), m.cols(), &free),
            ));
        }
        let (_, m, grid) = loaded.as_ref().unwrap();
        let (_, len) = jps(grid, &mut jst, m.index(p.start), m.index(p.goal))
            .unwrap_or_else(|| panic!("{}:{}: no path", scen.display(), p.line));
        assert!(
            (len - p.optimal).abs() <= 1e-4,
            "{}:{}: {len} vs {}",
            scen.display(),
            p.line,
            p.optimal
        );
        if k % 7 == 0 {
            let (points, tl) = theta_star(grid, &mut tst, p.start, p.goal).unwrap();
            assert!(
                tl <= p.optimal + 1e-4,
                "{}:{}: Theta* {tl} vs {}",
                scen.display(),
                p.line,
                p.optimal
            );
            assert_eq!(
                (points.first(), points.last()),
                (Some(&p.start), Some(&p.goal))
            );
        }
    }
    problems.len()
}

#[test]
fn jps_matches_every_optimum_of_the_fixture() {
    let scen = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/movingai/maze-32-32-4-random-1.scen");
    assert_eq!(check_scenario(&scen), 395);
}

#[test]
fn jps_matches_every_optimum_of_the_shared_benchmark_when_present() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/movingai");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("{} is not here: skipped", dir.display());
        return;
    };
    let mut total = 0;
    for e in entries.flatten() {
        if e.path().extension().is_some_and(|x| x == "scen") {
            total += check_scenario(&e.path());
        }
    }
    assert_eq!(total, 10_435, "every problem of the shared set");
}

/// An observer that says stop from its `after`-th question on, counting them.
struct StopAfter {
    asked: std::cell::Cell<u32>,
    after: u32,
}

impl tomstar::planner::Observer for StopAfter {
    fn cancelled(&self) -> bool {
        self.asked.set(self.asked.get() + 1);
        self.asked.get() >= self.after
    }
}

#[test]
fn every_search_of_the_family_stops_mid_leg_when_told() {
    use tomstar::map::Cell;
    use tomstar::planner::{NoObserver, PlanError, PlannerSpec, plan};
    // 300x300, a fifth of the cells blocked at random, the goal walled in: a
    // search exhausts what it can reach (tens of thousands of expansions, far
    // more than one poll's worth) and finds no path.
    let n = 300;
    let mut map = Map::new(n, n);
    let mut x = 12345u64;
    for r in 0..n {
        for c in 0..n {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            if (x >> 33).is_multiple_of(5) {
                map.set((r, c), Cell::Obstacle);
            }
        }
    }
    for (r, c) in [
        (n - 3, n - 3),
        (n - 3, n - 2),
        (n - 3, n - 1),
        (n - 2, n - 3),
        (n - 1, n - 3),
    ] {
        map.set((r, c), Cell::Obstacle);
    }
    map.set((0, 0), Cell::Start);
    map.set((n - 1, n - 1), Cell::Goal);
    let problem = map.problem().unwrap();
    for spec in [
        PlannerSpec::AStar(Default::default()),
        PlannerSpec::Jps,
        PlannerSpec::Theta,
    ] {
        let unobserved = plan(&problem, &spec, &mut NoObserver).unwrap();
        assert!(!unobserved.found, "{}", spec.label());
        let mut stop = StopAfter {
            asked: std::cell::Cell::new(0),
            after: 2,
        };
        let told = plan(&problem, &spec, &mut stop);
        assert!(
            matches!(told, Err(PlanError::Cancelled)),
            "{}: {:?}",
            spec.label(),
            told.map(|r| r.expanded)
        );
        // Stopped at the second poll, not at the end of the leg.
        assert_eq!(stop.asked.get(), 2, "{}", spec.label());
    }
}
