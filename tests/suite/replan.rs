//! D* Lite against an independent Dijkstra: on random maps, after every batch
//! of random cell edits and every random move of the start along the path, the
//! repaired length is the optimum of planning from scratch, found/not found
//! agree, and the path is a valid one of that length.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use proptest::prelude::*;
use tomstar::map::{Cell, Map, Problem};
use tomstar::planner::check::check_path;
use tomstar::planner::dstar::DStarLite;
use tomstar::planner::grid::{Connectivity, Corners, Grid};

/// One step of a scenario: cell edits `(row, col, obstacle)` (positions taken
/// modulo the map's size), then a move of the start `advance` cells along the
/// current path (0: stay).
#[derive(Debug, Clone)]
struct Step {
    edits: Vec<(usize, usize, bool)>,
    advance: usize,
}

fn arb_step() -> impl Strategy<Value = Step> {
    (
        proptest::collection::vec((0usize..64, 0usize..64, any::<bool>()), 1..6),
        prop_oneof![3 => Just(0usize), 2 => 1usize..4],
    )
        .prop_map(|(edits, advance)| Step { edits, advance })
}

fn rounded(x: Option<f64>) -> Option<i64> {
    x.map(|l| (l * 1e6).round() as i64)
}

/// Runs one scenario, checking every step against the independent Dijkstra.
#[allow(clippy::too_many_arguments)]
fn scenario(
    rows: usize,
    cols: usize,
    density: f64,
    seed: u64,
    four: bool,
    cut: bool,
    steps: &[Step],
) -> Result<(), TestCaseError> {
    let mut map = Map::random(rows, cols, density, seed);
    let problem = map.problem().unwrap();
    let (mut start, goal) = (problem.start, problem.goal);
    map.set(start, Cell::Free);
    let conn = if four {
        Connectivity::Four
    } else {
        Connectivity::Eight
    };
    let corners = if cut { Corners::Cut } else { Corners::NoCut };
    let mut planner = DStarLite::new(Grid::new(&map, conn, corners), start, goal).unwrap();
    for (k, step) in std::iter::once(None)
        .chain(steps.iter().map(Some))
        .enumerate()
    {
        if let Some(step) = step {
            let edits: Vec<_> = step
                .edits
                .iter()
                .map(|&(r, c, obstacle)| ((r % rows, c % cols), !obstacle))
                .filter(|&(p, _)| p != start && p != goal)
                .collect();
            for &(p, passable) in &edits {
                map.set(p, if passable { Cell::Free } else { Cell::Obstacle });
            }
            planner.update_cells(&edits).unwrap();
        }
        planner.compute();
        let want = crate::common::plain_dijkstra(&map, start, goal, !four, cut);
        let got = planner.path();
        prop_assert_eq!(
            rounded(got.as_ref().map(|(_, l)| *l)),
            rounded(want),
            "step {}",
            k
        );
        if let Some((path, length)) = &got {
            if start == goal {
                prop_assert_eq!(path, &vec![goal]);
            } else {
                let mut m = map.clone();
                m.set(start, Cell::Start);
                m.set(goal, Cell::Goal);
                let len = check_path(&m.problem().unwrap(), path, conn, corners)
                    .map_err(TestCaseError::fail)?;
                prop_assert!((len - length).abs() < 1e-9);
            }
            // The robot drives on along the path it was given.
            if let Some(step) = step {
                let next = path[step.advance.min(path.len() - 1)];
                planner.move_start(next).unwrap();
                start = next;
            }
        }
    }
    // The robot's final position, planned once more.
    planner.compute();
    let want = crate::common::plain_dijkstra(&map, start, goal, !four, cut);
    prop_assert_eq!(rounded(planner.path().map(|(_, l)| l)), rounded(want));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn repairs_match_dijkstra_after_every_step(
        rows in 2usize..13,
        cols in 2usize..13,
        density in 0.0f64..0.4,
        seed in any::<u64>(),
        four in any::<bool>(),
        cut in any::<bool>(),
        steps in proptest::collection::vec(arb_step(), 1..12),
    ) {
        scenario(rows, cols, density, seed, four, cut, &steps)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Larger, more open maps: long ties between equally short paths.
    #[test]
    fn repairs_match_dijkstra_on_larger_maps(
        rows in 20usize..40,
        cols in 20usize..40,
        density in 0.0f64..0.25,
        seed in any::<u64>(),
        four in any::<bool>(),
        cut in any::<bool>(),
        steps in proptest::collection::vec(arb_step(), 1..16),
    ) {
        scenario(rows, cols, density, seed, four, cut, &steps)?;
    }
}

/// Found by the property test when distances were floats: after two moves of
/// the start, a cell on the only shortest path tied with the start in the
/// queue's first key component, came out an ulp larger, and the search
/// stopped before repairing the path (no path reported; the optimum is
/// 3 + 2 sqrt 2 from (0, 4)).
#[test]
fn ties_with_the_start_are_processed_after_the_start_moves() {
    let steps = [
        Step {
            edits: vec![(1, 7, false)],
            advance: 2,
        },
        Step {
            edits: vec![(1, 7, true)],
            advance: 2,
        },
        Step {
            edits: vec![(2, 7, true)],
            advance: 0,
        },
    ];
    scenario(4, 9, 0.0, 0, false, false, &steps).unwrap();
}

#[test]
fn a_repair_expands_a_fraction_of_the_first_search() {
    // An open 60x60 room, corner to corner: one cell blocked in the middle of
    // the path is repaired locally.
    let mut map = Map::new(60, 60);
    map.set((5, 5), Cell::Start);
    map.set((54, 50), Cell::Goal);
    let grid = Grid::new(&map, Connectivity::Eight, Corners::NoCut);
    let mut planner = DStarLite::new(grid, (5, 5), (54, 50)).unwrap();
    let first = planner.compute();
    let (path, before) = planner.path().unwrap();
    let blocked = path[path.len() / 2];
    planner.update_cells(&[(blocked, false)]).unwrap();
    let repair = planner.compute();
    let (path, after) = planner.path().unwrap();
    assert!(!path.contains(&blocked));
    assert!(after >= before - 1e-9);
    assert!(repair * 4 < first, "repair {repair} vs first {first}");
    assert_eq!(planner.total_expanded(), first + repair);
}

#[test]
fn blocking_the_start_or_goal_is_refused_and_changes_nothing() {
    let map = Map::new(4, 4);
    let grid = Grid::new(&map, Connectivity::Eight, Corners::Cut);
    let mut planner = DStarLite::new(grid, (0, 0), (3, 3)).unwrap();
    planner.compute();
    let err = planner.update_cells(&[((1, 1), false), ((3, 3), false)]);
    assert_eq!(
        err.unwrap_err().to_string(),
        "cell (3, 3) is the goal; it cannot be blocked"
    );
    assert!(planner.grid().is_passable((1, 1)));
    let err = planner.update_cells(&[((4, 0), false)]).unwrap_err();
    assert_eq!(err.to_string(), "cell (4, 0) is outside the 4x4 map");
    planner.update_cells(&[((1, 1), false)]).unwrap();
    assert!(planner.move_start((1, 1)).is_err());
    planner.compute();
    assert!(planner.path().is_some_and(|(p, _)| !p.contains(&(1, 1))));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// With per-cell costs (the terrain brush), every repair costs what A*
    /// from scratch costs on the same map.
    #[test]
    fn repairs_with_cell_costs_match_a_star_from_scratch(
        rows in 2usize..16,
        cols in 2usize..16,
        density in 0.0f64..0.3,
        seed in any::<u64>(),
        costs in proptest::collection::vec(1.0f32..5.0, 256),
        four in any::<bool>(),
        cut in any::<bool>(),
        steps in proptest::collection::vec(arb_step(), 1..10),
    ) {
        use tomstar::planner::replan::Replanner;
        let mut map = Map::random(rows, cols, density, seed);
        let terrain = tomstar::terrain::Terrain {
            costs: Some(costs[..rows * cols].to_vec()),
            ..Default::default()
        };
        map.set_terrain(terrain).unwrap();
        let problem = map.problem().unwrap();
        let conn = if four { Connectivity::Four } else { Connectivity::Eight };
        let corners = if cut { Corners::Cut } else { Corners::NoCut };
        let mut r = Replanner::new(&problem, conn, corners).unwrap();
        for step in std::iter::once(None).chain(steps.iter().map(Some)) {
            if let Some(step) = step {
                let edits: Vec<_> = step
                    .edits
                    .iter()
                    .map(|&(a, b, obstacle)| ((a % rows, b % cols), !obstacle))
                    .filter(|&(p, _)| p != problem.start && p != problem.goal)
                    .collect();
                r.apply(&edits).unwrap();
            }
            let repair = r.plan();
            let scratch = r.scratch();
            prop_assert_eq!(repair.found, scratch.cost.is_some());
            if let (Some(a), Some(b)) = (repair.cost, scratch.cost) {
                // Fixed point rounds each step by < 2^-33: near-ties may differ by that.
                prop_assert!((a - b).abs() < 1e-7 * b.max(1.0), "{} vs {}", a, b);
            }
        }
    }
}

/// Stopovers: one D* Lite per leg. `stops` are cells (taken modulo the map)
/// made stopovers; the robot drives cell by cell, so it passes every stop.
#[allow(clippy::too_many_arguments)]
fn stop_scenario(
    rows: usize,
    cols: usize,
    density: f64,
    seed: u64,
    four: bool,
    cut: bool,
    stops: &[(usize, usize)],
    steps: &[Step],
) -> Result<(), TestCaseError> {
    use tomstar::planner::replan::Replanner;
    let mut map = Map::random(rows, cols, density, seed);
    let (start, goal) = ((0, 0), (rows - 1, cols - 1));
    for &(r, c) in stops {
        let p = (r % rows, c % cols);
        if p != start && p != goal {
            map.set(p, Cell::Stopover);
        }
    }
    let problem = map.problem().unwrap();
    let (eight, conn) = if four {
        (false, Connectivity::Four)
    } else {
        (true, Connectivity::Eight)
    };
    let corners = if cut { Corners::Cut } else { Corners::NoCut };
    let leg_sum = |map: &Map, points: &[(usize, usize)]| -> Option<f64> {
        points
            .windows(2)
            .map(|w| crate::common::plain_dijkstra(map, w[0], w[1], eight, cut))
            .sum()
    };
    let mut r = Replanner::new(&problem, conn, corners).unwrap();
    // The leg order: start, every stop once, goal; on the first map, the
    // shortest such order (checked against every permutation) when all
    // points can be reached.
    let order = r.points();
    prop_assert_eq!(order.len(), problem.stops.len() + 2);
    prop_assert_eq!((order[0], order[order.len() - 1]), (start, goal));
    let mut inner = order[1..order.len() - 1].to_vec();
    inner.sort_unstable();
    prop_assert_eq!(&inner, &problem.stops);
    let mut best: Option<f64> = None;
    let mut perm = problem.stops.clone();
    permutations(&mut perm, 0, &mut |p| {
        let mut pts = vec![start];
        pts.extend_from_slice(p);
        pts.push(goal);
        if let Some(l) = leg_sum(&map, &pts) {
            best = Some(best.map_or(l, |b: f64| b.min(l)));
        }
    });
    let mut robot = start;
    let mut visited = 0; // inner points of `order` passed
    for (k, step) in std::iter::once(None)
        .chain(steps.iter().map(Some))
        .enumerate()
    {
        if let Some(step) = step {
            let edits: Vec<_> = step
                .edits
                .iter()
                .map(|&(a, b, obstacle)| ((a % rows, b % cols), !obstacle))
                .filter(|&(p, _)| p != robot && p != goal && !problem.stops.contains(&p))
                .collect();
            for &(p, passable) in &edits {
                map.set(p, if passable { Cell::Free } else { Cell::Obstacle });
            }
            r.apply(&edits).unwrap();
        }
        let repair = r.plan();
        let mut points = vec![robot];
        points.extend_from_slice(&order[1 + visited..]);
        prop_assert_eq!(&r.points(), &points, "step {}", k);
        let want = leg_sum(&map, &points);
        prop_assert_eq!(rounded(repair.length), rounded(want), "step {}", k);
        if k == 0 {
            prop_assert_eq!(rounded(repair.length), rounded(best));
        }
        let scratch = r.scratch();
        prop_assert_eq!(rounded(scratch.length), rounded(want), "step {}", k);
        if repair.found {
            let stops_left = Problem {
                map: map.clone(),
                start: robot,
                goal,
                stops: order[1 + visited..order.len() - 1].to_vec(),
            };
            let len = check_path(&stops_left, &repair.path, conn, corners)
                .map_err(TestCaseError::fail)?;
            prop_assert!((len - repair.length.unwrap()).abs() < 1e-9);
            if let Some(step) = step {
                for &cell in repair.path.iter().skip(1).take(step.advance) {
                    r.move_start(cell).unwrap();
                    robot = cell;
                    if visited + 2 < order.len() && cell == order[1 + visited] {
                        visited += 1;
                    }
                }
            }
        }
    }
    Ok(())
}

/// Calls `f` with every permutation of `v[k..]` (after `v[..k]`).
fn permutations(v: &mut Vec<(usize, usize)>, k: usize, f: &mut impl FnMut(&[(usize, usize)])) {
    if k + 1 >= v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permutations(v, k + 1, f);
        v.swap(k, i);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// With stopovers, every repair's length is the sum of an independent
    /// Dijkstra over each leg still to drive, and the first plan's leg order
    /// is the shortest.
    #[test]
    fn stopover_repairs_match_dijkstra_per_leg(
        rows in 3usize..13,
        cols in 3usize..13,
        density in 0.0f64..0.3,
        seed in any::<u64>(),
        four in any::<bool>(),
        cut in any::<bool>(),
        stops in proptest::collection::vec((0usize..64, 0usize..64), 1..4),
        steps in proptest::collection::vec(arb_step(), 1..10),
    ) {
        stop_scenario(rows, cols, density, seed, four, cut, &stops, &steps)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(120))]

    /// With a robot's clearance and inflation, the cleared zone and the
    /// inflated costs follow the edits: every repair costs what planning the
    /// edited map from scratch costs (found exactly when a path exists, none
    /// when the clearance blocks the start, a stop or the goal).
    #[test]
    fn repairs_with_clearance_and_inflation_match_planning_from_scratch(
        rows in 3usize..14,
        cols in 3usize..14,
        density in 0.0f64..0.25,
        seed in any::<u64>(),
        clearance in prop_oneof![Just(0.0f64), Just(0.5), Just(1.0), Just(1.5)],
        inflation in proptest::option::of((1.0f64..4.0, 0.3f64..2.0)),
        four in any::<bool>(),
        cut in any::<bool>(),
        stop in proptest::option::of((0usize..64, 0usize..64)),
        steps in proptest::collection::vec(arb_step(), 1..8),
    ) {
        use tomstar::planner::replan::Replanner;
        use tomstar::terrain::{Inflation, Terrain};
        let mut map = Map::random(rows, cols, density, seed);
        if let Some((r, c)) = stop {
            let p = (r % rows, c % cols);
            if p != (0, 0) && p != (rows - 1, cols - 1) {
                map.set(p, Cell::Stopover);
            }
        }
        let terrain = Terrain {
            clearance,
            inflation: inflation.map(|(radius, scale)| Inflation { radius, scale }),
            ..Default::default()
        };
        map.set_terrain(terrain).unwrap();
        let problem = map.problem().unwrap();
        let conn = if four { Connectivity::Four } else { Connectivity::Eight };
        let corners = if cut { Corners::Cut } else { Corners::NoCut };
        let mut r = Replanner::new(&problem, conn, corners).unwrap();
        let order = r.points();
        for (k, step) in std::iter::once(None).chain(steps.iter().map(Some)).enumerate() {
            if let Some(step) = step {
                let edits: Vec<_> = step
                    .edits
                    .iter()
                    .map(|&(a, b, obstacle)| ((a % rows, b % cols), !obstacle))
                    .filter(|&(p, _)| !order.contains(&p))
                    .collect();
                for &(p, passable) in &edits {
                    map.set(p, if passable { Cell::Free } else { Cell::Obstacle });
                }
                r.apply(&edits).unwrap();
            }
            let repair = r.plan();
            // From scratch: the edited map's own grid (its field recomputed).
            let grid = Grid::new(&map, conn, corners);
            let want: Option<f64> = order
                .windows(2)
                .map(|w| grid.shortest(w[0], w[1]).map(|(_, c)| c))
                .sum();
            prop_assert_eq!(repair.found, want.is_some(), "step {}", k);
            if let (Some(a), Some(b)) = (repair.cost, want) {
                prop_assert!((a - b).abs() < 1e-7 * b.max(1.0), "step {}: {} vs {}", k, a, b);
                let p = Problem { map: map.clone(), ..problem.clone() };
                check_path(&p, &repair.path, conn, corners).map_err(TestCaseError::fail)?;
            }
            let scratch = r.scratch();
            prop_assert_eq!(scratch.cost.is_some(), want.is_some(), "step {}", k);
        }
    }
}
