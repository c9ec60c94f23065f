//! The hybrid TOM -> A* planner against checks written here: on random maps
//! and random settings (corridor threshold, margin, widenings, coarsening, both
//! corner rules, 4/8-connected) it reports no path exactly when an independent
//! Dijkstra finds none, every path passes the path checker, and no path is
//! shorter than the optimum; on the study's cases the same, with the corridor
//! actually narrowing the search where TOM's field is good.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::{case, plain_dijkstra};
use proptest::prelude::*;
use tomstar::map::{Cell, Map, Pos, Problem};
use tomstar::planner::check::check_path;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::hybrid::HybridParams;
use tomstar::planner::{NoObserver, Outcome, PlanResult, PlannerSpec, plan};

/// The hybrid with its default settings on `p` (it must not fail).
fn hybrid_plan(p: &Problem) -> PlanResult {
    plan(
        p,
        &PlannerSpec::Hybrid(HybridParams::default()),
        &mut NoObserver,
    )
    .unwrap()
}

/// The independent optimum through the stops: the best visiting order of at
/// most two stops, each leg by the plain Dijkstra.
fn optimum(m: &Map, p: &Problem, eight: bool, cut: bool) -> Option<f64> {
    let leg = |a: Pos, b: Pos| plain_dijkstra(m, a, b, eight, cut);
    let tour = |stops: &[Pos]| -> Option<f64> {
        let mut pts = vec![p.start];
        pts.extend_from_slice(stops);
        pts.push(p.goal);
        pts.windows(2).map(|w| leg(w[0], w[1])).sum()
    };
    match p.stops.len() {
        0 | 1 => tour(&p.stops),
        2 => {
            let (a, b) = (p.stops[0], p.stops[1]);
            match (tour(&[a, b]), tour(&[b, a])) {
                (Some(x), Some(y)) => Some(x.min(y)),
                (x, y) => x.or(y),
            }
        }
        _ => unreachable!("at most two stops"),
    }
}

fn arb_map() -> impl Strategy<Value = Map> {
    (
        2usize..16,
        2usize..16,
        0.0f64..0.45,
        any::<u64>(),
        0usize..3,
    )
        .prop_map(|(r, c, d, seed, stops)| {
            let mut m = Map::random(r, c, d, seed);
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

fn arb_params() -> impl Strategy<Value = HybridParams> {
    (
        1usize..12,
        0.5f64..6.0,
        0.0f64..1.0,
        0usize..3,
        0usize..3,
        4usize..300,
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(
            |(it, mass, threshold, margin, widen, cells, four, cut)| HybridParams {
                tom_iterations: it,
                mass_factor: mass,
                threshold,
                margin,
                max_widenings: widen,
                tom_cells: cells,
                connectivity: if four {
                    Connectivity::Four
                } else {
                    Connectivity::Eight
                },
                corners: if cut { Corners::Cut } else { Corners::NoCut },
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn the_hybrid_is_complete_valid_and_never_beats_the_optimum(m in arb_map(), params in arb_params()) {
        let p = m.problem().unwrap();
        let eight = params.connectivity == Connectivity::Eight;
        let cut = params.corners == Corners::Cut;
        let best = optimum(&m, &p, eight, cut);
        let r = plan(&p, &PlannerSpec::Hybrid(params), &mut NoObserver).unwrap();
        prop_assert_eq!(r.found, best.is_some(), "{:?}", r.message);
        let report = r.hybrid.as_ref().unwrap();
        if let Some(best) = best {
            prop_assert_eq!(r.outcome, Outcome::Found);
            let len = check_path(&p, &r.path, params.connectivity, params.corners)
                .map_err(TestCaseError::fail)?;
            prop_assert!((len - r.length.unwrap()).abs() < 1e-9);
            prop_assert!(len >= best - 1e-9, "{} shorter than the optimum {}", len, best);
            // TOM's chain joins every leg's ends: the first corridor holds a
            // path, whatever the settings.
            prop_assert_eq!(report.widenings, 0);
            // Every A* expansion counted, the legs' included.
            let legs: u64 = r.segments.iter().map(|s| s.work).sum();
            prop_assert_eq!(Some(legs), r.expanded);
            // The certificate holds: with one order of stops, the bound is at
            // most the optimum, and a proven path is an optimal one.
            prop_assert!(report.lower_bound <= len + 1e-9);
            // `admissible` (the length is guaranteed optimal) says what the
            // certificate says.
            prop_assert_eq!(r.admissible, report.proven_optimal);
            if p.stops.len() <= 1 {
                prop_assert!(report.lower_bound <= best + 1e-9, "bound {} above the optimum {}", report.lower_bound, best);
                if report.proven_optimal {
                    prop_assert!((len - best).abs() < 1e-9, "proven optimal at {} but the optimum is {}", len, best);
                }
            }
        } else {
            prop_assert_eq!(r.outcome, Outcome::NoPath);
            prop_assert!(r.path.is_empty());
            prop_assert!(r.message.is_some());
            // Only A* on the whole map may say so: after its corridors, or
            // in a first corridor that was the whole map.
            let free = m.cells().iter().filter(|c| c.passable()).count();
            prop_assert!(
                report.fallback || r.segments.is_empty() || report.corridor_cells >= free,
                "no path from a corridor of {} of {} free cells", report.corridor_cells, free
            );
        }
        prop_assert!(report.widenings <= params.max_widenings * r.segments.len().max(1));
    }
}

/// An office floor plan (rooms, two-cell walls, doors two to four cells wide,
/// desks) of 720x720: the block copy by 12 closes its doors, the piece copy
/// keeps them, so the first corridor connects start and goal with no
/// widening and no fallback, and the path is within 0.5 % of the optimum.
#[test]
fn on_an_office_floor_the_first_corridor_connects() {
    let m = Map::office(720, 720, 60, 1);
    let p = m.problem().unwrap();
    let r = hybrid_plan(&p);
    let h = r.hybrid.as_ref().unwrap();
    assert_eq!(h.coarsening, 12);
    assert_eq!(h.coarse_copy, tomstar::planner::hybrid::CoarseCopy::Pieces);
    assert!(!h.fallback && h.widenings == 0, "{h:?}");
    let best = plain_dijkstra(&m, p.start, p.goal, true, true).unwrap();
    let len = check_path(&p, &r.path, Connectivity::Eight, Corners::Cut).unwrap();
    assert!(len <= best * 1.005, "{len} against the optimum {best}");
    assert!(h.lower_bound <= best + 1e-9);
    // The corridor is a small part of the floor.
    let free = m.cells().iter().filter(|c| c.passable()).count();
    assert!(
        h.corridor_cells * 2 < free,
        "{} of {free}",
        h.corridor_cells
    );
}

#[test]
fn the_study_cases_through_the_hybrid() {
    for (name, k) in [
        ("ryu1_symmetric.map", 1),
        ("ryu2_multipath.map", 1),
        ("astar_challenge.map", 1),
        ("maze.map", 1),
        ("ryu2_stopover.map", 1),
        ("unreachable.map", 1),
        ("ryu2_refined_120.map", 2),
    ] {
        let m = case(name);
        let p = m.problem().unwrap();
        let best = optimum(&m, &p, true, true);
        let params = HybridParams::default();
        let r = plan(&p, &PlannerSpec::Hybrid(params), &mut NoObserver).unwrap();
        assert_eq!(r.found, best.is_some(), "{name}");
        let report = r.hybrid.as_ref().unwrap();
        if let Some(best) = best {
            let len = check_path(&p, &r.path, Connectivity::Eight, Corners::Cut).unwrap();
            assert!(len >= best - 1e-9, "{name}: {len} < {best}");
            assert_eq!(report.coarsening, k, "{name}");
            assert!(report.tom_iterations > 0, "{name}: TOM ran");
        }
    }
    // Where TOM's channel is clear, A* searches a corridor, not the map, and
    // expands fewer cells than on the whole map.
    let m = case("ryu2_multipath.map");
    let p = m.problem().unwrap();
    let r = hybrid_plan(&p);
    let report = r.hybrid.as_ref().unwrap();
    let free = m.cells().iter().filter(|c| c.passable()).count();
    assert!(!report.fallback);
    assert!(
        report.corridor_cells < free / 2,
        "{}",
        report.corridor_cells
    );
    let full = plan(
        &p,
        &PlannerSpec::AStar(tomstar::planner::AStarParams::default()),
        &mut NoObserver,
    )
    .unwrap();
    assert!(r.expanded.unwrap() < full.expanded.unwrap());
}

#[test]
fn the_depot_far_apart_gets_a_corridor_at_the_first_try() {
    // The shipped depot with its ends far apart: both lie in strips outside
    // the building's walls, thinner than a block, which the coarse copy
    // gives to the blocks beside them, so the copy loses the leg. The blocks
    // of the shortest chain over the pieces are opened in it and TOM runs
    // there, and the chains join the real ends: no widening, no fallback, a
    // path no shorter than A*'s, fewer expansions than A* on the whole map.
    let m = tomstar::io::read_map(
        std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/nav2_depot.map")),
        Default::default(),
    )
    .unwrap();
    let m = tomstar::bench::realmap::place_far_apart(&m).unwrap();
    let p = m.problem().unwrap();
    let r = hybrid_plan(&p);
    let report = r.hybrid.as_ref().unwrap();
    assert!(!report.fallback);
    assert_eq!(report.widenings, 0);
    let astar = plan(
        &p,
        &PlannerSpec::AStar(tomstar::planner::AStarParams::default()),
        &mut NoObserver,
    )
    .unwrap();
    let (h, a) = (r.length.unwrap(), astar.length.unwrap());
    assert!(h >= a - 1e-9, "{h} below A*'s {a}");
    assert!(report.tom_iterations > 0, "TOM ran on the opened copy");
    let free = p.map.cells().iter().filter(|c| c.passable()).count();
    assert!(
        report.corridor_cells < free * 3 / 5,
        "{} of {free}",
        report.corridor_cells
    );
    assert!(r.expanded.unwrap() < astar.expanded.unwrap());
}

/// An office of 1440x1440 with rooms of 120 and its ends far apart: 15
/// iterations in, TOM's field favours doors that are not the optimum's, and
/// a corridor round TOM's chain alone led A* 1.8 % past the optimum (7.4 % on
/// the 3000x3000 office). The corridor holds the shortest chain over the
/// pieces too, and the path is the optimum.
#[test]
fn far_apart_on_an_office_the_shortest_chain_keeps_the_optimal_doors() {
    let m = Map::office(1440, 1440, 120, 2);
    let m = tomstar::bench::realmap::place_far_apart(&m).unwrap();
    let p = m.problem().unwrap();
    let r = hybrid_plan(&p);
    let report = r.hybrid.as_ref().unwrap();
    assert!(!report.fallback && report.widenings == 0, "{report:?}");
    let best = plain_dijkstra(&m, p.start, p.goal, true, true).unwrap();
    let len = check_path(&p, &r.path, Connectivity::Eight, Corners::Cut).unwrap();
    assert!(len <= best + 1e-6, "{len} against the optimum {best}");
}

#[test]
fn the_chain_joins_the_ends_when_no_cell_is_dense() {
    // A threshold no density exceeds: the corridor is TOM's chain, its ends
    // and their margin, and that already joins them on case 2: A* finds
    // its path at the first try, no wider than the chain's blocks allow.
    let m = case("ryu2_multipath.map");
    let p = m.problem().unwrap();
    let params = HybridParams {
        threshold: f64::INFINITY,
        margin: 1,
        max_widenings: 2,
        ..HybridParams::default()
    };
    let r = plan(&p, &PlannerSpec::Hybrid(params), &mut NoObserver).unwrap();
    let report = r.hybrid.as_ref().unwrap();
    assert!(!report.fallback);
    assert_eq!(report.widenings, 0);
    assert!(r.length.unwrap() >= 61.213203 - 1e-9);
    assert!(
        report.corridor_cells < 40 * 40 / 2,
        "{}",
        report.corridor_cells
    );
}

/// One README office row, planned afresh: `(size, room, seed)` and the
/// row's A* length, hybrid length, coarsening, widenings and corridor cells
/// as the README writes them.
fn office_row(size: usize, room: usize, seed: u64) -> [String; 5] {
    let m = Map::office(size, size, room, seed);
    let p = m.problem().unwrap();
    let a = plan(
        &p,
        &PlannerSpec::AStar(tomstar::planner::AStarParams::default()),
        &mut NoObserver,
    )
    .unwrap();
    let h = hybrid_plan(&p);
    let report = h.hybrid.as_ref().unwrap();
    let (al, hl) = (a.length.unwrap(), h.length.unwrap());
    let gap = 100.0 * (hl - al) / al;
    let hybrid = if gap.abs() < 0.05 {
        format!("{hl:.2}")
    } else if gap >= 10.0 {
        format!("{hl:.2} (+{gap:.0} %)")
    } else {
        format!("{hl:.2} (+{gap:.1} %)")
    };
    let cells = report.corridor_cells as f64;
    let corridor = if report.fallback {
        "fell back".to_string()
    } else if cells >= 1e6 {
        format!("{:.2} M", cells / 1e6)
    } else {
        format!("{:.0} k", cells / 1e3)
    };
    [
        format!("{al:.2}"),
        hybrid,
        report.coarsening.to_string(),
        report.widenings.to_string(),
        corridor,
    ]
}

/// The README's office table ("Walled maps: a coarse copy that keeps
/// doors"): every length, coarsening, widening count and corridor size, from
/// a fresh run (times are not checked). The 3000x3000 rows take 4 s here.
#[test]
fn the_readme_office_table_holds() {
    let readme =
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
            .unwrap();
    let rows: Vec<&str> = readme
        .lines()
        .skip_while(|l| !l.starts_with("| office (size, room, seed) |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert_eq!(rows.len(), 8, "the README's office table");
    let mut checked = 0;
    for line in rows {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let key: Vec<usize> = cells[1].split(", ").map(|v| v.parse().unwrap()).collect();
        let fresh = office_row(key[0], key[1], key[2] as u64);
        let length = |cell: &str| cell.split_once(", ").unwrap().1.to_string();
        let parts: Vec<&str> = cells[4].split(", ").collect();
        let corridor = if parts.len() == 3 {
            parts[2].to_string()
        } else {
            "?".into()
        };
        assert_eq!(
            [
                length(cells[2]),
                length(cells[3]),
                parts[0].to_string(),
                parts[1].to_string(),
                corridor,
            ],
            fresh,
            "README row {line}"
        );
        checked += 1;
    }
    assert_eq!(checked, 8);
}
