//! Terrain costs and clearance on random maps: A* with every admissible
//! heuristic, both corner rules and both connectivities returns exactly the
//! cost of an independent cost-aware Dijkstra written here; no path enters an
//! obstacle or a cleared cell; the reported cost is the path's cost under the
//! rule; a point inside the cleared zone means no path, with a message naming it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use proptest::prelude::*;
use tomstar::map::{Cell, Map, Pos};
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::{AStarParams, NoObserver, Outcome, PlanError, PlannerSpec, plan};
use tomstar::terrain::{Inflation, Terrain};

/// The rules, written out independently of the library.
struct Rules {
    rows: usize,
    cols: usize,
    /// Passable after clearance.
    free: Vec<bool>,
    /// Cost per cell, inflation included (single precision, as documented).
    cost: Vec<f64>,
}

impl Rules {
    fn new(map: &Map, costs: &[f32], clearance: f64, inflation: Option<(f64, f64)>) -> Rules {
        let (rows, cols) = (map.rows(), map.cols());
        let obstacles = map.find(Cell::Obstacle);
        let nearest = |r: usize, c: usize| {
            obstacles
                .iter()
                .map(|&(a, b)| {
                    ((r as f64 - a as f64).powi(2) + (c as f64 - b as f64).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let mut free = vec![false; rows * cols];
        let mut cost = vec![1.0; rows * cols];
        for r in 0..rows {
            for c in 0..cols {
                let i = r * cols + c;
                let d = nearest(r, c);
                free[i] = map.cells()[i] != Cell::Obstacle && d > clearance;
                let mut x = f64::from(costs[i]);
                if let Some((radius, scale)) = inflation
                    && free[i]
                    && d <= radius
                {
                    x = (x + 4.0 * (-scale * (d - clearance)).exp()) as f32 as f64;
                }
                cost[i] = x;
            }
        }
        Rules {
            rows,
            cols,
            free,
            cost,
        }
    }

    fn ok(&self, r: i64, c: i64) -> bool {
        r >= 0
            && c >= 0
            && (r as usize) < self.rows
            && (c as usize) < self.cols
            && self.free[r as usize * self.cols + c as usize]
    }

    /// The cost of one step, if legal.
    fn step(&self, a: Pos, b: Pos, eight: bool, cut: bool) -> Option<f64> {
        let (dr, dc) = (b.0 as i64 - a.0 as i64, b.1 as i64 - a.1 as i64);
        if dr.abs() > 1 || dc.abs() > 1 || (dr, dc) == (0, 0) {
            return None;
        }
        let diagonal = dr != 0 && dc != 0;
        if diagonal && !eight {
            return None;
        }
        if !self.ok(a.0 as i64, a.1 as i64) || !self.ok(b.0 as i64, b.1 as i64) {
            return None;
        }
        if diagonal
            && !cut
            && (!self.ok(a.0 as i64, b.1 as i64) || !self.ok(b.0 as i64, a.1 as i64))
        {
            return None;
        }
        let len = if diagonal {
            std::f64::consts::SQRT_2
        } else {
            1.0
        };
        let (ca, cb) = (
            self.cost[a.0 * self.cols + a.1],
            self.cost[b.0 * self.cols + b.1],
        );
        Some(len * (ca + cb) / 2.0)
    }

    /// An O(n^2) Dijkstra over the rules.
    fn cheapest(&self, a: Pos, b: Pos, eight: bool, cut: bool) -> Option<f64> {
        let n = self.rows * self.cols;
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        if !self.free[a.0 * self.cols + a.1] {
            return None;
        }
        dist[a.0 * self.cols + a.1] = 0.0;
        loop {
            let u = (0..n)
                .filter(|&i| !done[i] && dist[i].is_finite())
                .min_by(|&i, &j| dist[i].total_cmp(&dist[j]))?;
            done[u] = true;
            let p = (u / self.cols, u % self.cols);
            if p == b {
                return Some(dist[u]);
            }
            for dr in -1i64..=1 {
                for dc in -1i64..=1 {
                    let (r, c) = (p.0 as i64 + dr, p.1 as i64 + dc);
                    if r < 0 || c < 0 {
                        continue;
                    }
                    let q = (r as usize, c as usize);
                    if let Some(w) = self.step(p, q, eight, cut) {
                        let v = q.0 * self.cols + q.1;
                        if dist[u] + w < dist[v] {
                            dist[v] = dist[u] + w;
                        }
                    }
                }
            }
        }
    }
}

/// A random map, costs, clearance and inflation.
fn arb_case() -> impl Strategy<Value = (Map, Vec<f32>, f64, Option<(f64, f64)>)> {
    (
        2usize..12,
        2usize..12,
        0.0f64..0.3,
        any::<u64>(),
        proptest::collection::vec(prop_oneof![Just(1.0f32), 1.0f32..6.0, Just(3.0f32)], 144),
        prop_oneof![
            Just(0.0),
            0.0f64..2.5,
            Just(1.0),
            Just(std::f64::consts::SQRT_2)
        ],
        proptest::option::of((0.0f64..4.0, 0.0f64..3.0)),
    )
        .prop_map(|(r, c, density, seed, costs, clearance, inflation)| {
            let m = Map::random(r, c, density, seed);
            (m, costs[..r * c].to_vec(), clearance, inflation)
        })
}

fn with_terrain(m: &Map, costs: &[f32], clearance: f64, inflation: Option<(f64, f64)>) -> Map {
    let mut m = m.clone();
    m.set_terrain(Terrain {
        costs: Some(costs.to_vec()),
        clearance,
        inflation: inflation.map(|(radius, scale)| Inflation { radius, scale }),
    })
    .unwrap();
    m
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn astar_is_the_cheapest_path_under_the_rule((m, costs, clearance, inflation) in arb_case()) {
        let map = with_terrain(&m, &costs, clearance, inflation);
        let problem = map.problem().unwrap();
        let rules = Rules::new(&m, &costs, clearance, inflation);
        for connectivity in [Connectivity::Eight, Connectivity::Four] {
            for corners in [Corners::Cut, Corners::NoCut] {
                let (eight, cut) = (connectivity == Connectivity::Eight, corners == Corners::Cut);
                let best = rules.cheapest(problem.start, problem.goal, eight, cut);
                for h in Heuristic::ALL {
                    if !h.admissible(connectivity) {
                        continue;
                    }
                    let spec = PlannerSpec::AStar(AStarParams { heuristic: h, connectivity, corners });
                    let r = plan(&problem, &spec, &mut NoObserver).unwrap();
                    match best {
                        None => {
                            prop_assert_eq!(r.outcome, Outcome::NoPath);
                            prop_assert!(r.cost.is_none());
                        }
                        Some(best) => {
                            prop_assert_eq!(r.outcome, Outcome::Found, "{:?} {:?} {:?}", h, connectivity, corners);
                            let cost = r.cost.unwrap();
                            prop_assert!((cost - best).abs() <= 1e-9 * best.max(1.0),
                                "{:?} {:?} {:?}: cost {} against {}", h, connectivity, corners, cost, best);
                            // The path: legal steps over free cells only, and its
                            // cost under the rule is the reported one.
                            let mut own = 0.0;
                            for w in r.path.windows(2) {
                                let step = rules.step(w[0], w[1], eight, cut);
                                prop_assert!(step.is_some(), "illegal step {:?} -> {:?}", w[0], w[1]);
                                own += step.unwrap();
                            }
                            prop_assert!((own - cost).abs() <= 1e-9 * cost.max(1.0));
                            let len = tomstar::planner::grid::path_length(&r.path);
                            prop_assert!((len - r.length.unwrap()).abs() <= 1e-9 * len.max(1.0));
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn terrain_maps_round_trip((m, costs, clearance, inflation) in arb_case(), plain in any::<bool>()) {
        let map = if plain { with_terrain(&m, &costs, clearance, inflation) } else { m.clone() };
        let bytes = tomstar::io::terrain::write(&map);
        prop_assert_eq!(tomstar::io::terrain::parse(&bytes).unwrap(), map.clone());
        // The costs CSV alone too.
        let csv = tomstar::io::terrain::write_costs(&map);
        let back = tomstar::io::terrain::parse_costs(&csv, &map, 1).unwrap();
        for (i, &c) in back.iter().enumerate() {
            if map.cells()[i] != Cell::Obstacle {
                prop_assert_eq!(c.to_bits(), (map.cost(map.pos(i)) as f32).to_bits());
            }
        }
    }

    #[test]
    fn terrain_parsers_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200), cut in 0usize..200) {
        let good = b"tomstar terrain 1\nclearance 1\ninflation 2 1\nmap\n3,0,1\n0,0,4\ncosts\n1,2,1\n1,1,1\n";
        let mut mixed = good[..cut.min(good.len())].to_vec();
        mixed.extend(&bytes);
        let _ = tomstar::io::terrain::parse(&bytes);
        let _ = tomstar::io::terrain::parse(&mixed);
        let m = Map::reset(2, 3);
        let _ = tomstar::io::terrain::parse_costs(&bytes, &m, 1);
    }

    #[test]
    fn uniform_ground_changes_nothing((m, _costs, _c, _i) in arb_case()) {
        // Every cost 1, no clearance: bit for bit the plain result.
        let ones = vec![1.0f32; m.rows() * m.cols()];
        let costed = with_terrain(&m, &ones, 0.0, None);
        for h in Heuristic::ALL {
            let spec = PlannerSpec::AStar(AStarParams { heuristic: h, ..AStarParams::default() });
            let a = plan(&m.problem().unwrap(), &spec, &mut NoObserver).unwrap();
            let b = plan(&costed.problem().unwrap(), &spec, &mut NoObserver).unwrap();
            prop_assert_eq!(&a.path, &b.path);
            prop_assert_eq!(a.length.map(f64::to_bits), b.length.map(f64::to_bits));
            prop_assert_eq!(a.cost.map(f64::to_bits), a.length.map(f64::to_bits));
            prop_assert_eq!(b.cost.map(f64::to_bits), b.length.map(f64::to_bits));
            prop_assert_eq!(a.expanded, b.expanded);
        }
    }
}

#[test]
fn a_point_in_the_cleared_zone_is_named() {
    let mut m = Map::reset(5, 9);
    m.set((1, 4), Cell::Obstacle);
    m.set((2, 4), Cell::Stopover); // 1 from the obstacle
    m.set_terrain(Terrain {
        clearance: 1.0,
        ..Terrain::default()
    })
    .unwrap();
    let r = plan(
        &m.problem().unwrap(),
        &PlannerSpec::AStar(AStarParams::default()),
        &mut NoObserver,
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::NoPath);
    let msg = r.message.unwrap();
    assert!(
        msg.contains("stopover (2, 4)") && msg.contains("clearance"),
        "{msg}"
    );
}

#[test]
fn a_costly_band_is_walked_around_when_cheaper() {
    // A 5x7 map; column 3 costs 20 except at the bottom row: the cheapest
    // path from (0, 0) to (0, 6) dips to row 4 to cross.
    let mut m = Map::new(5, 7);
    m.set((0, 0), Cell::Start);
    m.set((0, 6), Cell::Goal);
    let mut costs = vec![1.0f32; 35];
    for r in 0..4 {
        costs[r * 7 + 3] = 20.0;
    }
    m.set_terrain(Terrain {
        costs: Some(costs),
        ..Terrain::default()
    })
    .unwrap();
    let p = m.problem().unwrap();
    let r = plan(
        &p,
        &PlannerSpec::AStar(AStarParams::default()),
        &mut NoObserver,
    )
    .unwrap();
    assert!(r.path.contains(&(4, 3)), "{:?}", r.path);
    assert!(r.cost.unwrap() < 20.0 && r.length.unwrap() > 6.0);
    // JPS and Theta* refuse non-uniform costs instead of answering wrongly.
    for spec in [PlannerSpec::Jps, PlannerSpec::Theta] {
        let e = plan(&p, &spec, &mut NoObserver).unwrap_err();
        assert!(matches!(e, PlanError::Unsupported(_)), "{e}");
        assert!(e.to_string().contains("uniform cost"), "{e}");
    }
}

#[test]
fn jps_and_theta_honour_clearance() {
    let mut m = Map::reset(9, 9);
    for r in 0..7 {
        m.set((r, 4), Cell::Obstacle);
    }
    m.set_terrain(Terrain {
        clearance: 1.5,
        ..Terrain::default()
    })
    .unwrap();
    let p = m.problem().unwrap();
    let rules = Rules::new(&m, &[1.0; 81], 1.5, None);
    for spec in [PlannerSpec::Jps, PlannerSpec::Theta] {
        let r = plan(&p, &spec, &mut NoObserver).unwrap();
        assert_eq!(r.outcome, Outcome::Found);
        // Every cell on the path (Theta*: every waypoint) keeps the clearance.
        for &(a, b) in &r.path {
            assert!(
                rules.free[a * 9 + b],
                "{spec:?} enters the cleared cell {:?}",
                (a, b)
            );
        }
    }
}

#[test]
fn tom_on_terrain_reports_only_valid_paths_and_mostly_completes() {
    let (mut solvable, mut found) = (0, 0);
    for seed in 0..40u64 {
        let (r, c) = (8 + (seed % 7) as usize, 8 + (seed % 5) as usize);
        let m = Map::random(r, c, 0.15, seed);
        let costs: Vec<f32> = (0..r * c)
            .map(|i| 1.0 + ((i as u64 * 2654435761 + seed) % 7) as f32 * 0.5)
            .collect();
        let clearance = [0.0, 0.0, 1.0][(seed % 3) as usize];
        let inflation = (seed % 4 == 0).then_some((2.5, 1.0));
        let map = with_terrain(&m, &costs, clearance, inflation);
        let problem = map.problem().unwrap();
        let rules = Rules::new(&m, &costs, clearance, inflation);
        let best = rules.cheapest(problem.start, problem.goal, true, true);
        let spec = PlannerSpec::Tom(tomstar::planner::TomParams::default());
        let res = plan(&problem, &spec, &mut NoObserver).unwrap();
        match best {
            None => assert_eq!(res.outcome, Outcome::NoPath, "seed {seed}"),
            Some(best) => {
                solvable += 1;
                if res.outcome != Outcome::Found {
                    assert_eq!(res.outcome, Outcome::PlannerFailed, "seed {seed}");
                    continue;
                }
                found += 1;
                assert_eq!(res.path.first(), Some(&problem.start));
                assert_eq!(res.path.last(), Some(&problem.goal));
                let mut own = 0.0;
                for w in res.path.windows(2) {
                    own += rules.step(w[0], w[1], true, true).unwrap_or_else(|| {
                        panic!("seed {seed}: illegal step {:?} -> {:?}", w[0], w[1])
                    });
                }
                let cost = res.cost.unwrap();
                assert!(
                    (own - cost).abs() <= 1e-9 * cost,
                    "seed {seed}: {own} against {cost}"
                );
                assert!(
                    cost >= best - 1e-9 * best,
                    "seed {seed}: cheaper than the optimum?"
                );
            }
        }
    }
    assert!(solvable >= 20, "{solvable} solvable maps");
    assert!(
        found * 10 >= solvable * 8,
        "TOM completed {found} of {solvable} solvable terrain maps"
    );
}
