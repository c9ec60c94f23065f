//! TOM on the study's cases: complete, valid paths in `auto` mode; in `seed`
//! mode the outcome the Octave reference reports; never an invalid path.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use crate::common::case;
use tomstar::planner::check::check_path;
use tomstar::planner::grid::{Connectivity, Corners};
use tomstar::planner::tom::{MassMode, TomParams};
use tomstar::planner::{NoObserver, PlanResult, PlannerSpec, plan};

fn tom(name: &str, mass: MassMode) -> (tomstar::map::Problem, PlanResult) {
    let p = case(name).problem().unwrap();
    let params = TomParams {
        mass,
        ..TomParams::default()
    };
    let r = plan(&p, &PlannerSpec::Tom(params), &mut NoObserver).unwrap();
    (p, r)
}

/// Every reported TOM path must pass the checker the A* paths pass.
fn assert_valid(p: &tomstar::map::Problem, r: &PlanResult, name: &str) {
    if r.found {
        let len = check_path(p, &r.path, Connectivity::Eight, Corners::Cut)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!((len - r.length.unwrap()).abs() < 1e-9, "{name}");
    } else {
        assert!(r.path.is_empty(), "{name}: no fake path");
        assert!(r.message.is_some(), "{name}: a reason");
    }
}

#[test]
fn auto_mode_completes_the_study_cases() {
    for (name, optimum) in [
        ("ryu1_symmetric.map", 42.455844),
        ("ryu2_multipath.map", 61.213203),
        ("astar_challenge.map", 67.071068),
        ("ryu1_stopover.map", 45.769553),
        ("ryu2_stopover.map", 64.142136),
        ("ryu2_refined_80.map", 122.426407),
    ] {
        let (p, r) = tom(name, MassMode::Auto);
        assert!(r.found, "{name}: {:?}", r.message);
        assert_valid(&p, &r, name);
        let len = r.length.unwrap();
        assert!(
            len >= optimum - 1e-5 && len <= optimum * 1.05,
            "{name}: {len} vs optimum {optimum}"
        );
        assert_eq!(r.segments.len(), p.stops.len() + 1);
    }
}

#[test]
fn seed_mode_reproduces_the_reference_outcomes() {
    // ../shared/reference/README.md: connected with the seed Mmin on ryu1 and ryu2
    // (geodesic lengths 43.2843 and 61.2132), broken on the A* challenge, the maze
    // and the refined 80x80 map.
    for (name, want) in [
        ("ryu1_symmetric.map", Some(43.2843)),
        ("ryu2_multipath.map", Some(61.2132)),
        ("astar_challenge.map", None),
        ("maze.map", None),
        ("ryu2_refined_80.map", None),
    ] {
        let (p, r) = tom(name, MassMode::Seed);
        assert_valid(&p, &r, name);
        match want {
            Some(l) => assert!(
                r.found && (r.length.unwrap() - l).abs() < 1e-3,
                "{name}: {:?} {:?}",
                r.length,
                r.message
            ),
            None => {
                assert!(!r.found, "{name} should be broken in seed mode");
                assert!(
                    r.message.as_deref().unwrap().contains("does not connect"),
                    "{name}: {:?}",
                    r.message
                );
            }
        }
    }
}

#[test]
fn unreachable_is_no_path_before_iterating() {
    for mass in [MassMode::Auto, MassMode::Seed] {
        let (_, r) = tom("unreachable.map", mass);
        assert!(!r.found);
        assert_eq!(r.iterations, Some(0), "detected by the connectivity check");
        assert_eq!(r.outcome, tomstar::planner::Outcome::NoPath);
        assert_eq!(
            r.message.as_deref(),
            Some("no free path connects start and goal")
        );
    }
}

#[test]
fn maze_gives_a_valid_path_or_none() {
    for mass in [MassMode::Auto, MassMode::Seed, MassMode::Euclidean] {
        let (p, r) = tom("maze.map", mass);
        assert_valid(&p, &r, "maze");
    }
    let (_, r) = tom("maze.map", MassMode::Auto);
    assert!(r.found, "auto mode completes the maze: {:?}", r.message);
}

/// Counts the fine grid's iterations (the coarse pre-solves report none).
struct FineIterations(usize);

impl tomstar::planner::Observer for FineIterations {
    fn tom_iteration(
        &mut self,
        _: &tomstar::planner::tom::TomIteration<'_>,
    ) -> tomstar::planner::Flow {
        self.0 += 1;
        tomstar::planner::Flow::Continue
    }
}

/// A start in a room whose one-cell door coarsening by 2 closes (as on a real
/// map's far-apart ends): the pre-solve runs from the door's far side, the
/// fine grid starts from its channel with the room's stretch of the shortest
/// path painted in, and finishes in a few iterations with a valid path.
#[test]
fn a_start_in_a_pocket_still_gets_the_coarse_pre_solve() {
    use tomstar::map::{Cell, Map};
    let mut m = Map::new(120, 120);
    for i in 0..=10 {
        m.set((10, i), Cell::Obstacle);
        m.set((i, 10), Cell::Obstacle);
    }
    // The door: its 2x2 block also holds a wall cell, so the coarse room is shut.
    m.set((10, 5), Cell::Free);
    m.set((2, 2), Cell::Start);
    m.set((110, 110), Cell::Goal);
    let coarse = m.coarsen(2).unwrap();
    assert_eq!(coarse.get((5, 2)), Some(Cell::Obstacle), "the door closes");
    let p = m.problem().unwrap();
    let mut fine = FineIterations(0);
    let r = plan(&p, &PlannerSpec::Tom(TomParams::default()), &mut fine).unwrap();
    assert_valid(&p, &r, "pocket");
    assert!(r.found, "{:?}", r.message);
    let astar = plan(&p, &PlannerSpec::AStar(Default::default()), &mut NoObserver).unwrap();
    assert!(r.length.unwrap() <= 1.05 * astar.length.unwrap());
    // A cold fine grid needs 30 iterations for the penalty continuation alone.
    assert!(fine.0 < 20, "{} fine iterations: no carried start", fine.0);
}

/// The shipped depot with its ends far apart: its leg runs along a strip
/// outside the outer wall, one cell wide in places, and enters the building
/// through a diagonal gap. The pre-solve's copies follow the leg's shortest
/// path, so the strip survives coarsening down to 39x76 and every finer grid
/// starts from a carried field (its gaps round the wall's corners bridged):
/// no mass restart, a valid path within 0.5 % of A*'s, and few CG
/// iterations (561 when the 154x302 grid started from a full field).
#[test]
fn the_depot_far_apart_carries_its_field_through_the_strip() {
    let m = tomstar::bench::realmap::place_far_apart(&case("nav2_depot.map")).unwrap();
    let p = m.problem().unwrap();
    let r = plan(&p, &PlannerSpec::Tom(TomParams::default()), &mut NoObserver).unwrap();
    assert_valid(&p, &r, "depot");
    assert!(r.found, "{:?}", r.message);
    let tom = r.tom.as_ref().unwrap();
    assert_eq!(tom.rounds, 0, "no mass restart");
    assert!(
        tom.timing.cg_iterations < 200,
        "{} CG iterations",
        tom.timing.cg_iterations
    );
    let astar = plan(&p, &PlannerSpec::AStar(Default::default()), &mut NoObserver).unwrap();
    let (t, a) = (r.length.unwrap(), astar.length.unwrap());
    assert!(t >= a - 1e-9 && t <= 1.005 * a, "TOM {t} against A* {a}");
}

/// Office plans big enough for the coarse pre-solve (its copies, leak-free
/// where a block copy would join the ends through a wall, and the gaps of a
/// carried field bridged), their ends far apart: every reported path is
/// valid, and each leg finds one.
#[test]
fn offices_far_apart_give_valid_paths_through_the_pre_solve() {
    for (side, room, seed) in [(120, 30, 1), (120, 30, 2), (144, 36, 3), (160, 40, 4)] {
        let office = tomstar::map::Map::office(side, side, room, seed);
        let m = tomstar::bench::realmap::place_far_apart(&office).unwrap();
        let p = m.problem().unwrap();
        let r = plan(&p, &PlannerSpec::Tom(TomParams::default()), &mut NoObserver).unwrap();
        let name = format!("office {side}/{room}/{seed}");
        assert_valid(&p, &r, &name);
        assert!(r.found, "{name}: {:?}", r.message);
    }
}
