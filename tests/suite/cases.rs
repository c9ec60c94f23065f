//! The study's cases: A* lengths with both corner rules against an independent
//! Dijkstra written in this test, and against the optimal lengths the shared
//! README states.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::{case, plain_dijkstra};
use tomstar::planner::check::check_path;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::heuristic::Heuristic;
use tomstar::planner::{AStarParams, NoObserver, PlannerSpec, plan};

const CASES: [(&str, Option<f64>, Option<f64>); 12] = [
    ("ryu1_symmetric.map", Some(42.455844), Some(43.627417)),
    ("ryu2_multipath.map", Some(61.213203), Some(61.798990)),
    ("astar_challenge.map", Some(67.071068), Some(67.656854)),
    ("maze.map", Some(209.036580), Some(260.0)),
    ("ryu1_stopover.map", Some(45.769553), Some(46.941125)),
    ("ryu2_stopover.map", Some(64.142136), Some(64.142136)),
    ("unreachable.map", None, None),
    ("ryu2_refined_80.map", Some(122.426407), Some(123.012193)),
    ("ryu2_refined_120.map", Some(183.639610), Some(184.225397)),
    ("ryu2_refined_160.map", Some(244.852814), Some(245.438600)),
    ("ryu2_refined_200.map", Some(306.066017), Some(306.651804)),
    ("ryu2_refined_240.map", Some(367.279221), Some(367.865007)),
];

/// The independent optimum through the stops, in the order A* chose (checked
/// against every order for one stop: start -> stop -> goal is the only one).
fn independent(name: &str, cut: bool) -> Option<f64> {
    let m = case(name);
    let p = m.problem().unwrap();
    let mut pts = vec![p.start];
    pts.extend(p.stops.iter().copied());
    pts.push(p.goal);
    pts.windows(2)
        .map(|w| plain_dijkstra(&m, w[0], w[1], true, cut))
        .sum()
}

#[test]
fn every_heuristic_on_every_case_with_both_corner_rules() {
    for (name, cut_len, nocut_len) in CASES {
        let problem = case(name).problem().unwrap();
        for (corners, want) in [(Corners::Cut, cut_len), (Corners::NoCut, nocut_len)] {
            let reference = independent(name, corners == Corners::Cut);
            match (want, reference) {
                (Some(w), Some(r)) => assert!(
                    (w - r).abs() < 1e-5,
                    "{name}: README {w} vs plain Dijkstra {r}"
                ),
                (None, None) => {}
                other => panic!("{name}: {other:?}"),
            }
            for h in Heuristic::ALL {
                let spec = PlannerSpec::AStar(AStarParams {
                    heuristic: h,
                    connectivity: Connectivity::Eight,
                    corners,
                });
                let r = plan(&problem, &spec, &mut NoObserver).unwrap();
                assert_eq!(r.found, reference.is_some(), "{name} {h:?}");
                if let Some(reference) = reference {
                    let len = r.length.unwrap();
                    let checked =
                        check_path(&problem, &r.path, Connectivity::Eight, corners).unwrap();
                    assert!((checked - len).abs() < 1e-9);
                    if h.admissible(Connectivity::Eight) {
                        assert!(
                            (len - reference).abs() < 1e-9,
                            "{name} {h:?} {corners:?}: {len} vs {reference}"
                        );
                    } else {
                        assert!(len >= reference - 1e-9);
                        assert!(!r.admissible);
                    }
                }
            }
        }
    }
}

#[test]
fn four_connected_matches_the_independent_dijkstra() {
    for name in ["ryu1_symmetric.map", "maze.map", "astar_challenge.map"] {
        let m = case(name);
        let p = m.problem().unwrap();
        let want = plain_dijkstra(&m, p.start, p.goal, false, true);
        for h in Heuristic::ALL {
            let spec = PlannerSpec::AStar(AStarParams {
                heuristic: h,
                connectivity: Connectivity::Four,
                corners: Corners::Cut,
            });
            let r = plan(&p, &spec, &mut NoObserver).unwrap();
            assert_eq!(
                r.length.map(|l| (l * 1e6).round()),
                want.map(|l| (l * 1e6).round()),
                "{name} {h:?}"
            );
            assert!(r.admissible, "every heuristic is admissible 4-connected");
        }
    }
}

#[test]
fn manhattan_finds_the_optimum_on_the_study_cases_as_the_reference_did() {
    // ../shared/reference: "A* lengths are the same for all four heuristics on
    // every map here, including the inadmissible Manhattan heuristic".
    for (name, cut_len, _) in CASES.iter().take(7) {
        let problem = case(name).problem().unwrap();
        let spec = PlannerSpec::AStar(AStarParams {
            heuristic: Heuristic::Manhattan,
            connectivity: Connectivity::Eight,
            corners: Corners::Cut,
        });
        let r = plan(&problem, &spec, &mut NoObserver).unwrap();
        assert_eq!(
            r.length.map(|l| (l * 1e5).round()),
            cut_len.map(|l| (l * 1e5).round()),
            "{name}"
        );
    }
}
