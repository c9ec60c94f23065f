//! The Topology Optimization Method (TOM) planner: heat conduction from the goal
//! (a sink) to the start (held at 0), material distributed by SIMP and optimality
//! criteria until a conducting channel, the path, condenses.
//!
//! `seed` mode is the study's algorithm bit for bit (`../shared/spec/tom.md`);
//! `auto` mode (the default) adds what the study asked for: an obstacle-aware
//! mass bound, obstacles as true insulators, and a continuation that raises the
//! mass when the rounded field does not connect start and goal.

pub mod extract;
pub mod fe;
pub mod mg;
pub mod oc;
pub mod optimize;

use super::grid::{Connectivity, Corners, Moves};
use super::{Observer, PlanError, PlanResult, Segment, TomReport, visiting_points};
use crate::map::{Pos, Problem};
use fe::LinearSolver;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How the minimum mass `Mmin` is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MassMode {
    /// The study's code exactly: Euclidean start-goal distance with its
    /// off-by-one, obstacles conducting at 0.001, no continuation.
    Seed,
    /// As `seed`, but the distance is measured between element centres.
    Euclidean,
    /// Geodesic (obstacle-aware) distance, insulating obstacles, and mass
    /// continuation while the rounded field is disconnected.
    #[default]
    Auto,
}

impl MassMode {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            MassMode::Seed => "seed",
            MassMode::Euclidean => "euclidean",
            MassMode::Auto => "auto",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<MassMode> {
        Some(match s {
            "seed" => MassMode::Seed,
            "euclidean" => MassMode::Euclidean,
            "auto" => MassMode::Auto,
            _ => return None,
        })
    }
}

/// Every TOM parameter, with the study editor's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TomParams {
    /// Iterations at penalty 1 before the continuation to 3 starts (`nc`).
    pub nc: usize,
    /// Sensitivity filter radius in elements (`rmin`).
    pub rmin: f64,
    /// Exponent of the mass schedule `M0(n) = max(1/n^exp, Mmin)`.
    pub mass_exponent: f64,
    /// Stop when the largest density change is at most this.
    pub tolerance: f64,
    /// Relative objective change counted as converged (3 in a row, after iteration 3).
    pub objective_tolerance: f64,
    /// OC move limit.
    pub move_limit: f64,
    /// Safety cap on iterations per segment.
    pub max_iterations: usize,
    /// An explicit `Mmin` (fraction of the element count); `None` = from the mass mode.
    pub mmin: Option<f64>,
    /// How `Mmin` is chosen (and whether obstacles insulate).
    pub mass: MassMode,
    /// `auto` only: the first `Mmin` is this times the geodesic start-goal
    /// distance over the element count.
    pub auto_mass_factor: f64,
    /// `auto` only: how many times the mass may be raised.
    pub max_rounds: usize,
    /// `auto` only: the factor by which the mass is raised each round (the run restarts).
    pub mass_raise: f64,
    /// The linear solver.
    pub solver: LinearSolver,
    /// `auto` on big maps: start the fine grid from the coarse pre-solve's
    /// density at the final penalty (otherwise only its mass is carried).
    pub carry_coarse: bool,
}

impl Default for TomParams {
    fn default() -> Self {
        TomParams {
            nc: 10,
            rmin: 1.1,
            mass_exponent: 2.0,
            tolerance: 0.01,
            objective_tolerance: 0.01,
            move_limit: 0.2,
            max_iterations: 300,
            mmin: None,
            mass: MassMode::Auto,
            auto_mass_factor: 1.5,
            max_rounds: 3,
            mass_raise: 1.5,
            solver: LinearSolver::Direct,
            carry_coarse: true,
        }
    }
}

impl TomParams {
    /// The study's algorithm exactly (seed mass, direct solver).
    pub fn seed() -> TomParams {
        TomParams {
            mass: MassMode::Seed,
            ..TomParams::default()
        }
    }
}

/// What the observer sees after each TOM iteration.
pub struct TomIteration<'a> {
    /// Which leg (0-based) of start -> stops -> goal.
    pub segment: usize,
    /// Iteration number within the leg, from 1.
    pub iteration: usize,
    /// Map rows (the field is row-major, `rows x cols`).
    pub rows: usize,
    /// Map columns.
    pub cols: usize,
    /// The density field after this iteration's update.
    pub density: &'a [f64],
    /// Compliance (the objective).
    pub objective: f64,
    /// Volume fraction (mean density).
    pub volume: f64,
    /// SIMP penalty used.
    pub penalty: f64,
    /// Largest density change.
    pub change: f64,
    /// The mass bound in force.
    pub mmin: f64,
}

/// Time per phase in milliseconds, summed over a run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Timing {
    /// Pattern set-up and value assembly.
    pub assembly_ms: f64,
    /// Numeric factorisations.
    pub factor_ms: f64,
    /// Triangular solves and CG.
    pub solve_ms: f64,
    /// Element energies, sensitivities and the filter.
    pub filter_ms: f64,
    /// Optimality-criteria bisection.
    pub oc_ms: f64,
    /// Path extraction.
    pub extract_ms: f64,
    /// Numeric factorisations done.
    pub factorisations: usize,
    /// CG iterations done.
    pub cg_iterations: usize,
    /// Passes over the elements the optimality-criteria updates made (the
    /// study's bisection alone would make ~43 per iteration).
    #[serde(default)]
    pub oc_passes: usize,
    /// Multigrid: time rebuilding the Galerkin hierarchy (every iteration).
    #[serde(default)]
    pub hierarchy_ms: f64,
    /// Multigrid: grids in the hierarchy (the largest over the run's legs).
    #[serde(default)]
    pub mg_levels: usize,
}

impl Timing {
    /// The share of the time spent in the linear solver.
    pub fn solver_share(&self) -> f64 {
        let total = self.assembly_ms
            + self.hierarchy_ms
            + self.factor_ms
            + self.solve_ms
            + self.filter_ms
            + self.oc_ms
            + self.extract_ms;
        if total > 0.0 {
            (self.factor_ms + self.hierarchy_ms + self.solve_ms) / total
        } else {
            0.0
        }
    }
}

/// The study's Mmin formula, off-by-one included (spec/tom.md): 0-based start
/// `(sr, sc)`, goal `(gr, gc)`, `me * sqrt(((gc+1)-sc)^2 + ((gr+1)-sr)^2)`.
pub fn seed_mmin(rows: usize, cols: usize, start: Pos, goal: Pos) -> f64 {
    let me = 1.0 / (rows * cols) as f64;
    let dc = (goal.1 + 1) as f64 - start.1 as f64;
    let dr = (goal.0 + 1) as f64 - start.0 as f64;
    me * (dc * dc + dr * dr).sqrt()
}

pub(crate) fn plan_tom<O: Observer + ?Sized>(
    problem: &Problem,
    params: &TomParams,
    observer: &mut O,
) -> Result<PlanResult, PlanError> {
    let t0 = Instant::now();
    let map = &problem.map;
    let passable = problem.passable();
    let moves = Moves::new(map.rows(), map.cols(), Connectivity::Eight, Corners::Cut);
    let mut state = super::astar::SearchState::default();
    let mut result = PlanResult {
        planner: "tom".into(),
        heuristic: None,
        found: false,
        length: None,
        path: Vec::new(),
        segments: Vec::new(),
        expanded: None,
        generated: None,
        iterations: 0,
        time_ms: 0.0,
        admissible: false,
        message: None,
        tom: None,
    };
    let mut report = TomReport {
        mass_mode: params.mass.name().into(),
        ..TomReport::default()
    };
    // No free path at all: say so before iterating.
    let points = match visiting_points(problem, &passable, &moves, &mut state) {
        Ok(p) => p,
        Err(bad) => {
            result.message = Some(if bad == problem.goal {
                "no free path connects start and goal".into()
            } else {
                format!("stopover {bad:?} cannot be reached")
            });
            result.tom = Some(report);
            result.time_ms = t0.elapsed().as_secs_f64() * 1e3;
            return Ok(result);
        }
    };
    // Every leg must be reachable through free cells at all, or there is nothing to optimise.
    for leg in points.windows(2) {
        let mut s = super::astar::Search::new(
            &mut state,
            &passable,
            &moves,
            map.index(leg[0]),
            map.index(leg[1]),
            super::heuristic::Heuristic::Octile,
        );
        s.finish();
        if s.path().is_none() {
            result.message = Some(if points.len() == 2 {
                "no free path connects start and goal".into()
            } else {
                format!("no free path connects {:?} and {:?}", leg[0], leg[1])
            });
            result.tom = Some(std::mem::take(&mut report));
            result.time_ms = t0.elapsed().as_secs_f64() * 1e3;
            return Ok(result);
        }
    }
    let mut path: Vec<Pos> = Vec::new();
    let mut length = 0.0;
    let mut complete = true;
    for (seg, leg) in points.windows(2).enumerate() {
        let out = optimize::optimize(
            map,
            leg[0],
            leg[1],
            params,
            seg,
            observer,
            &mut report.timing,
        )?;
        result.iterations += out.iterations as u64;
        report.mmin = out.mmin;
        report.objective += out.objective;
        report.volume = out.volume;
        let te = Instant::now();
        let ex = extract::extract(map, &out.density, leg[0], leg[1]);
        report.timing.extract_ms += te.elapsed().as_secs_f64() * 1e3;
        report.material_cells += ex.material_cells;
        report.side_cells += ex.side_cells;
        report.density = out.density;
        let found = ex.path.is_some();
        let seg_len = ex
            .path
            .as_ref()
            .map(|p| super::grid::path_length(p))
            .unwrap_or(0.0);
        result.segments.push(Segment {
            from: leg[0],
            to: leg[1],
            found,
            length: seg_len,
            work: out.iterations as u64,
        });
        match ex.path {
            Some(p) => {
                length += seg_len;
                let skip = usize::from(!path.is_empty());
                path.extend(p.into_iter().skip(skip));
            }
            None => {
                complete = false;
                result.message = Some(format!(
                    "TOM's material does not connect {} {:?} and {} {:?} (reached {} of {} material cells)",
                    if seg == 0 { "start" } else { "stop" },
                    leg[0],
                    if leg[1] == problem.goal {
                        "goal"
                    } else {
                        "stop"
                    },
                    leg[1],
                    ex.reached,
                    ex.material_cells
                ));
                break;
            }
        }
    }
    result.found = complete;
    if complete {
        result.length = Some(length);
        result.path = path;
    }
    result.tom = Some(report);
    result.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(result)
}
