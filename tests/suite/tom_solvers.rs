//! TOM's linear solvers against each other: on random maps, in every mass mode,
//! multigrid CG and the recycled-factor CG give the direct solver's density
//! fields (to 1e-6 after every iteration), iteration counts and paths.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use proptest::prelude::*;
use tomstar::map::Map;
use tomstar::planner::tom::fe::LinearSolver;
use tomstar::planner::tom::{MassMode, TomIteration, TomParams};
use tomstar::planner::{Flow, Observer, PlanResult, PlannerSpec, plan};

/// Every iteration's density field.
struct Fields(Vec<Vec<f64>>);
impl Observer for Fields {
    fn tom_iteration(&mut self, it: &TomIteration<'_>) -> Flow {
        self.0.push(it.density.to_vec());
        Flow::Continue
    }
}

fn run(m: &Map, mass: MassMode, solver: LinearSolver) -> (PlanResult, Fields) {
    let p = m.problem().unwrap();
    let params = TomParams {
        mass,
        solver,
        max_iterations: 80,
        ..TomParams::default()
    };
    let mut fields = Fields(Vec::new());
    let r = plan(&p, &PlannerSpec::Tom(params), &mut fields).unwrap();
    (r, fields)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn solvers_give_the_direct_fields(
        rows in 3usize..26,
        cols in 3usize..26,
        density in 0.0f64..0.35,
        seed in any::<u64>(),
        mode in 0usize..3,
    ) {
        let m = Map::random(rows, cols, density, seed);
        let mass = [MassMode::Auto, MassMode::Seed, MassMode::Euclidean][mode];
        let (want, wf) = run(&m, mass, LinearSolver::Direct);
        for solver in [LinearSolver::Mg, LinearSolver::Recycled] {
            let (got, gf) = run(&m, mass, solver);
            prop_assert_eq!(got.iterations, want.iterations, "{:?}", solver);
            prop_assert_eq!(gf.0.len(), wf.0.len());
            for (i, (a, b)) in gf.0.iter().zip(&wf.0).enumerate() {
                let d = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                prop_assert!(d <= 1e-6, "{:?} iteration {}: {}", solver, i + 1, d);
            }
            prop_assert_eq!(got.found, want.found);
            prop_assert_eq!(&got.path, &want.path);
        }
    }
}
