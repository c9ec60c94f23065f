//! The default linear solver (`auto`, multigrid CG in seed mode) against the Octave
//! reconstruction of the study's code, as `tom_reference.rs` checks the direct
//! solver: fields after iterations 1, 5, 20 and at the end to 1e-6, the
//! iteration count and the rounded final field.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use tomstar::io::{ReadOptions, read_map};
use tomstar::planner::tom::fe::LinearSolver;
use tomstar::planner::tom::{TomIteration, TomParams};
use tomstar::planner::{Flow, Observer, PlannerSpec, plan};

fn csv(name: &str) -> Vec<f64> {
    let path = format!(
        "{}/tests/fixtures/ryu1_fields/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .flat_map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect()
}

struct Fields(Vec<Vec<f64>>);
impl Observer for Fields {
    fn tom_iteration(&mut self, it: &TomIteration<'_>) -> Flow {
        self.0.push(it.density.to_vec());
        Flow::Continue
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn default_solver_in_seed_mode_matches_the_reference_fields() {
    let params = TomParams::seed();
    assert_eq!(
        params.solver.resolve(false),
        LinearSolver::Mg,
        "the default this test is about"
    );
    let map = read_map(
        std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/maps/ryu1_symmetric.map"
        )),
        ReadOptions::default(),
    )
    .unwrap();
    let problem = map.problem().unwrap();
    let mut fields = Fields(Vec::new());
    let result = plan(&problem, &PlannerSpec::Tom(params), &mut fields).unwrap();
    for (iter, file) in [
        (1, "x_iter001.csv"),
        (5, "x_iter005.csv"),
        (20, "x_iter020.csv"),
    ] {
        let d = max_diff(&fields.0[iter - 1], &csv(file));
        assert!(d <= 1e-6, "iteration {iter}: max abs difference {d}");
    }
    assert_eq!(result.iterations, Some(30));
    let last = fields.0.last().unwrap();
    assert!(max_diff(last, &csv("x_final.csv")) <= 1e-6);
    let rounded: Vec<f64> = last
        .iter()
        .map(|&x| if x >= 0.5 { 1.0 } else { 0.0 })
        .collect();
    assert_eq!(rounded, csv("path_final.csv"));
    assert!(result.found, "{:?}", result.message);
    assert!((result.length.unwrap() - 43.2843).abs() < 1e-3);
}
