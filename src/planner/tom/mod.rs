//! The Topology Optimization Method (TOM) planner: heat conduction from the goal
//! (a sink) to the start (held at 0), material distributed by SIMP and optimality
//! criteria until a conducting channel, the path, condenses.
//!
//! `seed` mode is the study's algorithm bit for bit (the specification below);
//! `auto` mode (the default) adds what the study asked for: an obstacle-aware
//! mass bound, obstacles as true insulators, and a continuation that raises the
//! mass when the rounded field does not connect start and goal.
//!
//! In plain words: the map is a metal plate. The goal is a heat sink, the start
//! is held cold, every cell produces a little heat. The optimiser may keep only
//! a fixed amount of conducting material, and moves it to where it carries heat
//! best; what remains is a channel from goal to start, read off as the path
//! ([`extract`]). Whether that channel connects is not guaranteed, and the
//! planner says so when it does not.
//!
//! # Specification: TOM as the seed study ran it
//!
//! Source: the study's Appendix B (`top88r_adapt`, itself an adaptation of the 88-line topology
//! optimization code of Andreassen et al. 2011 to heat conduction, following Ryu, Park & Kim 2012).
//! The PDF text lost minus signs and some symbols; this is the decoded algorithm. A runnable GNU
//! Octave reconstruction was written from it; its fields on ryu1_symmetric after iterations 1, 5
//! and 20 and at convergence are in `tests/fixtures/ryu1_fields/`, and `tests/suite/tom_reference.rs`
//! checks this port against them value by value.
//!
//! # Problem
//! Map: `nely` rows by `nelx` columns of square elements. Cell values: 0 free, 1 obstacle,
//! 2 stopover, 3 start, 4 goal. Each element e has a density x_e in 0..1; obstacles are held at 0.
//!
//! Steady heat conduction, bilinear 4-node elements, nodes `(nely+1) x (nelx+1)`, numbered
//! column-major: node (r, c) (0-based) is `c*(nely+1) + r`. Element (r, c) has nodes, in order,
//! top-left `n`, top-right `n + nely + 1`, bottom-right `n + nely + 2`, bottom-left `n + 1`, where
//! `n = c*(nely+1) + r`. Element conductivity matrix (unit conductivity):
//!
//! ```text
//!     KE = [ 2/3 -1/6 -1/3 -1/6
//!           -1/6  2/3 -1/6 -1/3
//!           -1/3 -1/6  2/3 -1/6
//!           -1/6 -1/3 -1/6  2/3 ]
//! ```
//!
//! Element conductivity: `k_e = Emin + (0.001 + 0.999 * x_e^p) * (E0 - Emin)`, `E0 = 1`, `Emin = 1e-9`
//! (so obstacles conduct 1000x less than full material, not zero).
//!
//! Loads F (one per node): 0.01 everywhere; 0 at the top-left node of each obstacle element;
//! `0.01 + qv` at the four nodes of the goal element, `qv = sqrt(nelx*nely)/10` ("convection" at the
//! sink). Dirichlet: the four nodes of the start element fixed at 0. Solve `K U = F` on the free nodes.
//!
//! # Optimization loop (iteration n = 1, 2, ...)
//! Start from x = 1 everywhere, obstacles included (the OC update of iteration 1 is what first sets
//! them to 0, so the first FE solve sees them fully conducting). Elements are numbered
//! column-major (`e = c*nely + r`) in the filter and everywhere else.
//!
//! 1. Allowed mass: `M0(n) = max(1/n^2, Mmin)` as a fraction of the element count
//!    (the original used 1/n; "1/n^2 for large maps"). `Mmin = me * |P_goal - P_start|` with
//!    `me = 1/(nelx*nely)`, the Euclidean distance in elements. The seed code computes it as
//!    `sqrt(((gc+1) - sc)^2 + ((gr+1) - sr)^2)` with 0-based start (sr, sc) and goal (gr, gc): an
//!    off-by-one. The reference fields use that seed value (0.0212592 on ryu1_symmetric). The study tuned Mmin by hand per case (its tables list the values).
//! 2. Penalty: `p = 1` for `n <= nc`, else `min(3, 1 + 0.1*(n - 10))`; `nc = 10` in the editor.
//! 3. FE solve with conductivities k_e(x).
//! 4. Compliance `c = sum_e k_e * u_e' KE u_e`; sensitivity `dc_e = -0.999 p (E0-Emin) x_e^(p-1) u_e' KE u_e`.
//! 5. Sensitivity filter (radius `rmin = 1.1` in the editor): `dc_e <- sum_f H_ef x_f dc_f / (H_e * max(1e-3, x_e))`,
//!    `H_ef = max(0, rmin - dist(e,f))`, `H_e = sum_f H_ef`.
//! 6. Optimality-criteria update, bisection on lambda in `[l1, l2] = [0.1, 1e9]` until
//!    `(l2-l1)/(l1+l2) <= 1e-3` (at most 1000 halvings), move 0.2. The 0.1 is not a typo: at
//!    iteration 1 the mass bound is the whole domain, the volume test never passes, and with l1 = 0
//!    the bisection never converges; 0.1 acts as a floor on the multiplier and alone sets the
//!    iteration-1 pattern (the Octave reconstruction's first design decision):
//!    `x_new = max(0, max(x - 0.2, min(1, min(x + 0.2, x * sqrt(-dc / lambda)))))`, obstacles set to 0,
//!    and `sum(x_new) > M0(n) * nelx * nely` moves l1 up, else l2 down.
//! 7. `change = max |x_new - x|`. Stop when `change <= 0.01`, or when the relative objective change
//!    `|c - c_old| / |c| <= 0.01` held for 3 consecutive iterations and `n > 3`.
//! 8. The path is `round(x)`: the cells with density >= 0.5. In the reference runs the loop was
//!    always ended by the objective test (about when p reaches 3, near iteration 30), and that test
//!    can fire before the continuation starts (maze with Mmin 0.3 stops at iteration 9 with p = 1,
//!    rounding a grey field).
//!
//! # What the reference runs showed
//! - The seed's path walk fails on every case (it skips cells at L-shaped corners and runs off the
//!   end of its list): the study's TOM lengths cannot have come from that code as printed.
//! - The seed's TOM ignores stopovers (it reads only values 1, 3, 4).
//! - Obstacles only partly insulate (conductivity floor 0.001, only one node's load zeroed), so heat
//!   leaks through one-cell walls and the rounded field can look like a path across a wall: on the
//!   A* challenge and the walled-off goal the field is broken, and nothing reports it.
//! - With the seed's Mmin formula TOM is connected on ryu1, ryu2 and the stopover maps, and broken
//!   on every refined map (80..240); a hand-raised Mmin (1.2x to 2.4x) connects 80..200, and
//!   nothing tried connected 240.
//!
//! A plain transcription of this page (NumPy/SciPy, 60 lines) reproduces the reference fields of
//! ryu1_symmetric to 1e-10 after iterations 1, 5 and 20, and converges at iteration 30 like the
//! reference: the page is complete.
//!
//! # Reading the path off
//! The seed walks 8-neighbours from the start through the rounded cells and sums Euclidean steps.
//! It never checks that the walk reaches the goal: an incomplete path is silently reported. A
//! real implementation must find the path inside the rounded cells (e.g. a shortest path restricted
//! to them), report it only if it connects start, stopovers and goal, and otherwise report failure
//! with what was reached. Stopovers: the study planned start->stop and stop->goal.
//!
//! # Known behaviour to reproduce (the study's findings)
//! - Complete on simple maps, paths slightly longer than A* (heat spreads in arcs).
//! - Paths wider than one element and dead-end side tracks when Mmin is off.
//! - No complete path on an elaborate maze, even with tuning.
//! - Time per run grows more slowly with map size than the study's A* (whose open list was a linear scan).

mod aside;
pub mod extract;
pub mod fe;
pub mod oc;
pub mod optimize;
mod presolve;
pub mod solver;

use super::grid::Grid;
use super::leg::{Leg, LegOutcome, LegPlanner};
use super::{Observer, PlanError, PlanResult, PlannerKind, TomReport};
use crate::map::{Pos, Problem};
use fe::LinearSolver;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// A mass fraction (an `Mmin`, a volume) for a message: five decimals, or
/// three significant digits when that would print 0.00000 or over eleven
/// digits; one above 1 (the seed's formula on a map of a few cells) says
/// that it asks for more material than the map has.
pub fn mass_text(x: f64) -> String {
    // A huge one (`--mass-factor 1e300`) in three digits too, not 280.
    let mut t = if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        format!("{x:.5}")
    };
    if x > 1.0 {
        t += " (above 1: more material than the map has)";
    }
    t
}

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
    /// density at the final penalty, and stop it as soon as its rounded field
    /// gives the same connected path length twice in a row (otherwise only the
    /// coarse mass is carried and the fine grid starts over).
    pub carry_coarse: bool,
    /// Multigrid CG stops a solve once its residual is this fraction of the
    /// load's (the direct solver is exact). 1e-8 keeps the study's fields to
    /// 1e-6; the hybrid, which reads only where its field runs, asks 1e-2
    /// (see [`crate::planner::hybrid::HybridParams::tom_params`]).
    #[serde(default = "default_cg_tolerance")]
    pub cg_tolerance: f64,
    /// Multigrid interpolates by the operator from the first solve on a map
    /// of any size where it would on a big one (walls one element thick, or
    /// most of the map walled off; by default only on maps above
    /// [`fe::MULTIRES_CELLS`], below which bilinear weights' products made
    /// once a leg pay): the hybrid's coarse copies, whose walls are one
    /// block thick, and whose first bilinear solve otherwise needs over 40
    /// CG iterations and a second hierarchy.
    #[serde(default)]
    pub operator_on_thin_walls: bool,
}

/// [`TomParams::cg_tolerance`]'s default.
fn default_cg_tolerance() -> f64 {
    solver::MG_REL_TOL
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
            solver: LinearSolver::Auto,
            carry_coarse: true,
            cg_tolerance: solver::MG_REL_TOL,
            operator_on_thin_walls: false,
        }
    }
}

impl TomParams {
    /// The study's algorithm exactly (seed mass; the default solver, which
    /// gives the reference fields to 1e-6).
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
    /// The linear solver that ran (`auto` resolved).
    #[serde(default)]
    pub solver: Option<LinearSolver>,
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
    /// Multigrid: legs that changed solver: to operator-dependent
    /// interpolation after a slow bilinear solve, or to the direct solver
    /// after a solve that did not converge (then `factorisations` counts the
    /// direct solves).
    #[serde(default)]
    pub mg_fallbacks: usize,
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

/// The study's Mmin formula, off-by-one included (see the module docs): 0-based start
/// `(sr, sc)`, goal `(gr, gc)`, `me * sqrt(((gc+1)-sc)^2 + ((gr+1)-sr)^2)`.
pub fn seed_mmin(rows: usize, cols: usize, start: Pos, goal: Pos) -> f64 {
    let me = 1.0 / (rows * cols) as f64;
    let dc = (goal.1 + 1) as f64 - start.1 as f64;
    let dr = (goal.0 + 1) as f64 - start.0 as f64;
    me * (dc * dc + dr * dr).sqrt()
}

/// The map as TOM plans on it: the cells the clearance blocks become
/// obstacles, and the costs are the grid's (terrain and inflation), with no
/// clearance or inflation left to apply again.
pub(crate) fn as_seen(map: &crate::map::Map, grid: &Grid) -> crate::map::Map {
    let mut seen = map.clone();
    for (i, &p) in grid.passable().iter().enumerate() {
        if !p {
            seen.set(map.pos(i), crate::map::Cell::Obstacle);
        }
    }
    let terrain = crate::terrain::Terrain {
        costs: grid.costs().map(<[f32]>::to_vec),
        ..crate::terrain::Terrain::default()
    };
    // The grid's costs are its map's validated costs plus inflation (>= 0):
    // valid; should they not be, TOM plans on uniform ground, never wrongly blocked.
    if seen.set_terrain(terrain).is_err() {
        let _ = seen.set_terrain(crate::terrain::Terrain::default());
    }
    seen
}

/// TOM under the multi-leg driver: one optimisation and one read-off per leg;
/// the report sums objectives, cells and times over the legs and keeps the
/// last leg's field.
pub struct TomLegs<'a> {
    params: &'a TomParams,
    report: TomReport,
    /// Re-planning: each leg starts from the field its end had last time
    /// (if any), and leaves its own there.
    warm: Option<&'a mut LegFields>,
}

impl<'a> TomLegs<'a> {
    /// TOM with these settings.
    pub fn new(params: &'a TomParams) -> TomLegs<'a> {
        TomLegs {
            params,
            report: TomReport {
                mass_mode: params.mass,
                converged: true,
                mass_met: true,
                ..TomReport::default()
            },
            warm: None,
        }
    }
}

/// The density field each leg of a TOM plan ended with, by the leg's end
/// point: what a re-plan after the map changed starts from
/// ([`optimize::optimize_warm`]). Keyed by the end, not the start, because a
/// robot driving along the path moves the start of its leg.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LegFields {
    /// `(leg end, density)`, row-major, one value per cell.
    pub fields: Vec<(Pos, Vec<f64>)>,
}

impl LegFields {
    /// The field of the leg ending at `to`, if one is kept.
    pub fn get(&self, to: Pos) -> Option<&[f64]> {
        self.fields
            .iter()
            .find(|(p, _)| *p == to)
            .map(|(_, d)| d.as_slice())
    }

    fn put(&mut self, to: Pos, density: Vec<f64>) {
        match self.fields.iter_mut().find(|(p, _)| *p == to) {
            Some(slot) => slot.1 = density,
            None => self.fields.push((to, density)),
        }
    }
}

/// Re-plans `problem` with TOM under the one leg driver, each leg
/// warm-started from `fields` where they hold a field for its end (of the
/// map's size; a cold start otherwise), and leaves every leg's final field in
/// `fields` for the next re-plan. The result is checked as every plan's.
///
/// ```
/// use tomstar::map::Map;
/// use tomstar::planner::NoObserver;
/// use tomstar::planner::tom::{LegFields, TomParams, plan_warm};
///
/// let mut map = Map::reset(12, 12);
/// let mut fields = LegFields::default();
/// let cold = plan_warm(&map.problem()?, &TomParams::default(), &mut fields, &mut NoObserver)?;
/// assert!(cold.found && fields.get((11, 11)).is_some());
/// map.set((5, 5), tomstar::map::Cell::Obstacle);
/// let warm = plan_warm(&map.problem()?, &TomParams::default(), &mut fields, &mut NoObserver)?;
/// assert!(warm.found && !warm.path.contains(&(5, 5)));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn plan_warm<O: Observer + ?Sized>(
    problem: &Problem,
    params: &TomParams,
    fields: &mut LegFields,
    observer: &mut O,
) -> Result<PlanResult, PlanError> {
    let t0 = Instant::now();
    // TOM's field is 8-connected with corner cutting (the study's rule).
    let grid = Grid::new(
        &problem.map,
        super::grid::Connectivity::Eight,
        super::grid::Corners::Cut,
    );
    let planner = TomLegs {
        warm: Some(fields),
        ..TomLegs::new(params)
    };
    super::legs::drive(problem, &grid, planner, observer, t0)
}

impl LegPlanner for TomLegs<'_> {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Tom
    }

    fn complete(&self) -> bool {
        false
    }

    fn plan_leg<O: Observer + ?Sized>(
        &mut self,
        problem: &Problem,
        grid: &Grid,
        leg: Leg,
        observer: &mut O,
    ) -> Result<LegOutcome, PlanError> {
        let terrain_map;
        let map = if problem.map.terrain().is_plain() {
            &problem.map
        } else {
            terrain_map = as_seen(&problem.map, grid);
            &terrain_map
        };
        let report = &mut self.report;
        let previous = self.warm.as_deref().and_then(|w| w.get(leg.to));
        let problem = optimize::LegProblem {
            map,
            start: leg.from,
            goal: leg.to,
            params: self.params,
            segment: leg.index,
        };
        let out = match previous {
            Some(previous) => {
                optimize::optimize_warm(problem, previous, observer, &mut report.timing)?
            }
            None => optimize::optimize(problem, observer, &mut report.timing)?,
        };
        if let Some(w) = self.warm.as_deref_mut() {
            w.put(leg.to, out.density.clone());
        }
        report.mmin = out.mmin;
        report.objective += out.objective;
        report.volume = out.volume;
        report.converged &= out.converged;
        report.mass_met &= out.mass_met;
        report.rounds += out.rounds;
        let te = Instant::now();
        let ex = extract::extract(map, &out.density, leg.from, leg.to, &|| {
            observer.cancelled()
        })?;
        report.timing.extract_ms += te.elapsed().as_secs_f64() * 1e3;
        report.material_cells += ex.material_cells;
        report.side_cells += ex.side_cells;
        report.density = out.density;
        // A path only from a field that formed under the real mass bound: a
        // field stopped early (iteration cap) still holds the initial material.
        let (path, detail) = if !out.mass_met {
            // The bound the last round ran with: after mass restarts it is
            // not the one the leg started with, and the reader should know.
            let bound = format!(
                "volume {}, Mmin {}{}",
                mass_text(out.volume),
                mass_text(out.mmin),
                match out.rounds {
                    0 => String::new(),
                    1 => ", raised once by a mass restart".to_string(),
                    n => format!(", raised {n} times by mass restarts"),
                }
            );
            (
                None,
                Some(if out.converged {
                    format!(
                        "TOM's field settled after {} iterations before its mass schedule max(1/n^2, Mmin) came down to Mmin ({bound}): the field never formed under the real bound",
                        out.iterations
                    )
                } else {
                    format!(
                        "TOM stopped at its iteration cap after {} iterations, before its field met the mass bound ({bound})",
                        out.iterations
                    )
                }),
            )
        } else if ex.path.is_none() {
            (
                None,
                Some(format!(
                    "TOM's material does not connect them: reached {} of {} material cells",
                    ex.reached, ex.material_cells
                )),
            )
        } else {
            (ex.path, None)
        };
        let length = path.as_deref().map_or(0.0, super::grid::path_length);
        Ok(LegOutcome {
            path,
            length,
            work: out.iterations as u64,
            detail,
        })
    }

    fn finish(self, result: &mut PlanResult) {
        result.iterations = Some(result.segments.iter().map(|s| s.work).sum());
        result.tom = Some(self.report);
    }
}
