//! Property tests on random maps: optimality against Dijkstra, path validity,
//! unreachable goals, stopovers, parsers never panicking, round trips, refinement.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use proptest::prelude::*;
use tomstar::io::{self, ReadOptions};
use tomstar::map::{Cell, Map};
use tomstar::planner::check::check_path;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::{AStarParams, NoObserver, PlannerSpec, plan};

fn arb_map() -> impl Strategy<Value = Map> {
    (
        2usize..14,
        2usize..14,
        0.0f64..0.45,
        any::<u64>(),
        0usize..3,
    )
        .prop_map(|(r, c, d, seed, stops)| {
            let mut m = Map::random(r, c, d, seed);
            // Stopovers at seeded free cells.
            let free: Vec<_> = m.find(Cell::Free);
            for k in 0..stops.min(free.len()) {
                m.set(
                    free[(seed as usize).wrapping_add(k * 7919) % free.len()],
                    Cell::Stopover,
                );
            }
            m
        })
}

fn spec(h: Heuristic, connectivity: Connectivity, corners: Corners) -> PlannerSpec {
    PlannerSpec::AStar(AStarParams {
        heuristic: h,
        connectivity,
        corners,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn admissible_heuristics_match_dijkstra_and_paths_are_valid(m in arb_map(), four in any::<bool>(), cut in any::<bool>()) {
        let p = m.problem().unwrap();
        let conn = if four { Connectivity::Four } else { Connectivity::Eight };
        let corners = if cut { Corners::Cut } else { Corners::NoCut };
        let d = plan(&p, &spec(Heuristic::Dijkstra, conn, corners), &mut NoObserver).unwrap();
        if p.stops.is_empty() {
            let indep = crate::common::plain_dijkstra(&m, p.start, p.goal, !four, cut);
            prop_assert_eq!(d.length.map(|l| (l * 1e6).round()), indep.map(|l| (l * 1e6).round()));
        }
        for h in Heuristic::ALL {
            let r = plan(&p, &spec(h, conn, corners), &mut NoObserver).unwrap();
            prop_assert_eq!(r.found, d.found);
            if r.found {
                let len = check_path(&p, &r.path, conn, corners).map_err(TestCaseError::fail)?;
                prop_assert!((len - r.length.unwrap()).abs() < 1e-9);
                if h.admissible(conn) {
                    prop_assert!((len - d.length.unwrap()).abs() < 1e-9, "{:?}: {} vs {}", h, len, d.length.unwrap());
                }
            } else {
                prop_assert!(r.path.is_empty());
                prop_assert!(r.message.is_some());
            }
        }
    }

    #[test]
    fn walled_off_goals_are_reported(r in 3usize..12, c in 3usize..12) {
        let mut m = Map::reset(r, c);
        // Wall the goal (bottom-right) in.
        m.set((r - 2, c - 1), Cell::Obstacle);
        m.set((r - 1, c - 2), Cell::Obstacle);
        m.set((r - 2, c - 2), Cell::Obstacle);
        let p = m.problem().unwrap();
        let res = plan(&p, &spec(Heuristic::Octile, Connectivity::Eight, Corners::Cut), &mut NoObserver).unwrap();
        prop_assert!(!res.found);
    }

    #[test]
    fn parsers_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = io::study::parse(&bytes);
        let _ = io::movingai::parse_map(&bytes);
        let _ = io::movingai::parse_scen(&bytes);
        let _ = io::ros::parse_yaml(&bytes);
        let _ = io::ros::parse_pgm(&bytes);
        let _ = io::image::parse_png(&bytes, 128);
        let mut with_header = b"P5 3 3 255\n".to_vec();
        with_header.extend(&bytes);
        let _ = io::ros::parse_pgm(&with_header);
        let mut ai = b"type octile\nheight 3\nwidth 3\nmap\n".to_vec();
        ai.extend(&bytes);
        let _ = io::movingai::parse_map(&ai);
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        png.extend(&bytes);
        let _ = io::image::parse_png(&png, 128);
    }

    #[test]
    fn study_text_near_misses_never_panic(s in "[0-5, \r\n,x]{0,60}") {
        let _ = io::study::parse(s.as_bytes());
    }

    #[test]
    fn save_load_round_trip(m in arb_map()) {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let path = dir.join("m.map");
        io::save_map(&path, &m).unwrap();
        prop_assert_eq!(io::read_map(&path, ReadOptions::default()).unwrap(), m);
    }

    #[test]
    fn refinement_follows_the_study(m in arb_map(), k in 1usize..4) {
        let r = m.refine(k).unwrap();
        prop_assert_eq!((r.rows(), r.cols()), (m.rows() * k, m.cols() * k));
        for row in 0..r.rows() {
            for col in 0..r.cols() {
                let src = m.get((row / k, col / k)).unwrap();
                let top_left = row % k == 0 && col % k == 0;
                let want = match src {
                    Cell::Obstacle => Cell::Obstacle,
                    Cell::Free => Cell::Free,
                    special => if top_left { special } else { Cell::Free },
                };
                prop_assert_eq!(r.get((row, col)).unwrap(), want);
            }
        }
        prop_assert_eq!(r.coarsen(k).unwrap(), m);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// TOM on random small maps, every mass mode: never a panic, never an invalid
    /// path, and "found" only when a free path exists.
    #[test]
    fn tom_never_reports_an_invalid_path(m in arb_map(), mode in 0usize..3) {
        use tomstar::planner::tom::{MassMode, TomParams};
        let p = m.problem().unwrap();
        let mass = [MassMode::Auto, MassMode::Seed, MassMode::Euclidean][mode];
        let spec = PlannerSpec::Tom(TomParams { mass, max_iterations: 80, ..TomParams::default() });
        let r = plan(&p, &spec, &mut NoObserver).unwrap();
        let astar = plan(&p, &spec_astar(), &mut NoObserver).unwrap();
        if r.found {
            prop_assert!(astar.found);
            let len = check_path(&p, &r.path, Connectivity::Eight, Corners::Cut).map_err(TestCaseError::fail)?;
            prop_assert!((len - r.length.unwrap()).abs() < 1e-9);
            prop_assert!(len >= astar.length.unwrap() - 1e-9);
        } else {
            prop_assert!(r.path.is_empty());
            prop_assert!(r.message.is_some());
        }
    }
}

fn spec_astar() -> PlannerSpec {
    spec(Heuristic::Octile, Connectivity::Eight, Corners::Cut)
}
