//! TOM in `seed` mode against the Octave reconstruction of the study's code:
//! the density fields of ryu1_symmetric after iterations 1, 5 and 20, the
//! iteration count and the final rounded field.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use tomstar::io::{ReadOptions, read_map};
use tomstar::planner::LinearSolver;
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

struct Fields(Vec<(usize, Vec<f64>)>);
impl Observer for Fields {
    fn tom_iteration(&mut self, it: &TomIteration<'_>) -> Flow {
        self.0.push((it.iteration, it.density.to_vec()));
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

fn run(solver: LinearSolver) -> (tomstar::planner::PlanResult, Fields) {
    let map = read_map(
        std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/maps/ryu1_symmetric.map"
        )),
        ReadOptions::default(),
    )
    .unwrap();
    let problem = map.problem().unwrap();
    let params = TomParams {
        solver,
        ..TomParams::seed()
    };
    let mut fields = Fields(Vec::new());
    let result = plan(&problem, &PlannerSpec::Tom(params), &mut fields).unwrap();
    (result, fields)
}

#[test]
fn seed_mode_matches_the_reference_fields() {
    let (result, fields) = run(LinearSolver::Direct);
    for (iter, file) in [
        (1, "x_iter001.csv"),
        (5, "x_iter005.csv"),
        (20, "x_iter020.csv"),
    ] {
        let ours = &fields.0[iter - 1].1;
        let d = max_diff(ours, &csv(file));
        assert!(d <= 1e-6, "iteration {iter}: max abs difference {d}");
    }
    let history = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/ryu1_fields/history.csv"
    ))
    .unwrap();
    let reference_iterations = history
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .count();
    assert_eq!(reference_iterations, 30);
    assert_eq!(result.iterations, Some(reference_iterations as u64));
    let last = &fields.0.last().unwrap().1;
    assert!(max_diff(last, &csv("x_final.csv")) <= 1e-6);
    let rounded: Vec<f64> = last
        .iter()
        .map(|&x| if x >= 0.5 { 1.0 } else { 0.0 })
        .collect();
    assert_eq!(rounded, csv("path_final.csv"));
    assert!(result.found, "{:?}", result.message);
    assert!(
        (result.length.unwrap() - 43.2843).abs() < 1e-3,
        "{:?}",
        result.length
    );
}

#[test]
fn recycled_solver_gives_the_same_field_as_the_direct_one() {
    let (a, fa) = run(LinearSolver::Direct);
    let (b, fb) = run(LinearSolver::Recycled);
    assert_eq!(a.iterations, b.iterations);
    assert!(max_diff(&fa.0.last().unwrap().1, &fb.0.last().unwrap().1) <= 1e-6);
    assert_eq!(a.path, b.path);
}
