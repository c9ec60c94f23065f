//! The TOM optimisation loop for one leg: `Leg` is set up once (conducting
//! elements, held nodes, loads, the filter, the linear solver), then each
//! iteration is a few passes over flat per-element arrays: conductivities, one
//! linear solve, sensitivities and filter, the optimality-criteria update.

use super::aside::FreedAside;
use super::fe::{KE, LinearSolver, LoadRule, MULTIRES_CELLS, element_nodes, insulated};
use super::oc::{Limits, OcError, OcWork};
use super::presolve::{self, CoarseLegPlan, UNFAITHFUL_MASS_FACTOR, shortest_path};
use super::solver::kernels::{CHECKED_BLOCK, blocks};
use super::solver::mg::{Interpolation, Multigrid};
use super::solver::{AUTO_MG_SLOW_CG, FeSolver, solver_error};
use super::{MassMode, Timing, TomIteration, TomParams, seed_mmin};
use crate::map::{Cell, Map, Pos};
use crate::planner::astar::FRESH_SEARCH_CELLS;
use crate::planner::grid::path_length;
use crate::planner::{CancelOnly, Flow, Observer, PlanError};
use rayon::prelude::*;
use std::time::Instant;

const E0: f64 = 1.0;
const EMIN: f64 = 1e-9;
const LOAD: f64 = 0.01;

/// The outcome of one leg.
pub struct Optimized {
    /// Final density, row-major.
    pub density: Vec<f64>,
    /// Iterations run.
    pub iterations: usize,
    /// Final objective.
    pub objective: f64,
    /// Final volume fraction.
    pub volume: f64,
    /// Mass bound at the end.
    pub mmin: f64,
    /// Whether a convergence test ended the loop (not the iteration cap).
    pub converged: bool,
    /// Whether the bound in force at the end was `mmin` itself: the mass
    /// schedule `max(1/n^exp, Mmin)` had reached it, so the field formed
    /// under the real constraint.
    pub mass_met: bool,
    /// Mass restarts (auto mode) before the end.
    pub rounds: usize,
}

/// The sensitivity filter as a stencil: offsets with weight `max(0, rmin - dist)`.
struct Filter {
    stencil: Vec<(isize, isize, f64)>,
    /// The farthest row (or column) offset in the stencil.
    reach: usize,
}

impl Filter {
    fn new(rmin: f64) -> Filter {
        let reach = (rmin.ceil() as isize - 1).max(0);
        let mut stencil = Vec::new();
        for dr in -reach..=reach {
            for dc in -reach..=reach {
                let w = rmin - ((dr * dr + dc * dc) as f64).sqrt();
                if w > 0.0 {
                    stencil.push((dr, dc, w));
                }
            }
        }
        let reach = stencil
            .iter()
            .map(|&(dr, dc, _)| dr.unsigned_abs().max(dc.unsigned_abs()))
            .max()
            .unwrap_or(0);
        Filter { stencil, reach }
    }

    /// Rows `first..` of `out_e = sum_f H_ef x_f dc_f / (Hs_e max(1e-3,
    /// x_e))` (as many as `out` holds), `Hs_e` the sum of the weights inside
    /// the map (summed here, in the same pass: no per-element arrays beyond
    /// the output). `dc` holds the sensitivities of the rows from `dc_first`
    /// on: those rows and [`Filter::reach`] rows either side of them, as far
    /// as the map goes.
    fn apply_rows(
        &self,
        (rows, cols): (usize, usize),
        x: &[f64],
        (dc, dc_first): (&[f64], usize),
        first: usize,
        out: &mut [f64],
        shared: bool,
    ) {
        let reach = self.reach;
        // Away from the border every offset is inside the map: the same sums
        // in the same order without the bounds tests (the weight sum there is
        // the same for every element, summed once in the stencil's order).
        let hs_inner = self.stencil.iter().fold(0.0, |hs, &(_, _, w)| hs + w);
        let offsets: Vec<(isize, f64)> = self
            .stencil
            .iter()
            .map(|&(dr, dc, w)| (dr * cols as isize + dc, w))
            .collect();
        let shift = dc_first * cols;
        let row = |r: usize, out: &mut [f64]| {
            for (c, o) in out.iter_mut().enumerate() {
                let e = r * cols + c;
                let inner = r >= reach && c >= reach && r + reach < rows && c + reach < cols;
                let (s, hs) = if inner {
                    let mut s = 0.0;
                    for &(o, w) in &offsets {
                        let f = (e as isize + o) as usize;
                        s += w * (x[f] * dc[f - shift]);
                    }
                    (s, hs_inner)
                } else {
                    self.border_sums((rows, cols), r as isize, c as isize, x, (dc, shift))
                };
                *o = s / hs / x[e].max(1e-3);
            }
        };
        // Rows are independent: the same values on any number of threads.
        if shared {
            out.par_chunks_mut(cols)
                .enumerate()
                .for_each(|(r, out)| row(first + r, out));
        } else {
            for (r, out) in out.chunks_mut(cols).enumerate() {
                row(first + r, out);
            }
        }
    }

    /// The filter's sums at an element near the border: only the offsets
    /// inside the map count, in its weight sum too (`dc` from element
    /// `shift` on).
    fn border_sums(
        &self,
        (rows, cols): (usize, usize),
        r: isize,
        c: isize,
        x: &[f64],
        (dc, shift): (&[f64], usize),
    ) -> (f64, f64) {
        let (mut s, mut hs) = (0.0, 0.0);
        for &(dr, dc_, w) in &self.stencil {
            let (nr, nc) = (r + dr, c + dc_);
            if nr >= 0 && nc >= 0 && nr < rows as isize && nc < cols as isize {
                let f = nr as usize * cols + nc as usize;
                s += w * (x[f] * dc[f - shift]);
                hs += w;
            }
        }
        (s, hs)
    }
}

/// `Err(Cancelled)` when `cancelled` says so.
fn ask(cancelled: &mut dyn FnMut() -> bool) -> Result<(), PlanError> {
    if cancelled() {
        Err(PlanError::Cancelled)
    } else {
        Ok(())
    }
}

/// Rows of `cols` elements in a block of a checked pass ([`CHECKED_BLOCK`]
/// elements, at least one row).
fn row_block(cols: usize) -> usize {
    (CHECKED_BLOCK / cols.max(1)).max(1)
}

/// `x^p`, with the exponents 0, 1 and 2 (the first ten iterations and the
/// sensitivities there) done exactly without `powf`, which is most of the
/// element loop's time otherwise.
#[inline(always)]
fn pow(x: f64, p: f64) -> f64 {
    if p == 1.0 {
        x
    } else if p == 0.0 {
        1.0
    } else if p == 2.0 {
        x * x
    } else {
        x.powf(p)
    }
}

/// Elements from which an iteration's passes over the elements share their
/// rows between threads (as the solver's passes do above 2^19 nodes). Below
/// it every sum is the study's one running sum.
const SHARED_CELLS: usize = 1 << 19;

/// Above this many elements the coarse pre-solve's mass fraction is also the
/// starting mass here, as it was before densities were carried (480x480 and
/// 960x960 then need one round, not two and four). Below, its half (the same
/// channel width in fine cells) is only a floor: the map's own estimate rules,
/// and the field is as thin as without a pre-solve (240x240: giving it the
/// 60x60 mass made it 0.48 s CPU instead of 0.77, but 1796 material cells off
/// the path instead of 114).
pub const MASS_CARRY_CELLS: usize = 100_000;

/// What the coarse pre-solve gave.
enum Coarse {
    /// A field and its mass, to start the fine grid from.
    Start(CoarseStart),
    /// The coarse map does not keep the leg's way: no field and no mass to
    /// learn from (see [`UNFAITHFUL_MASS_FACTOR`]).
    Unfaithful,
    /// Nothing to learn (too small, the ends in one block, or its field did
    /// not connect).
    None,
}

/// What the coarse pre-solve hands the fine grid.
struct CoarseStart {
    mmin: f64,
    iterations: usize,
    /// The coarse final density, row-major on the coarse grid.
    density: Vec<f64>,
    cols: usize,
    /// Fine cells the coarse map could not reach (the ends of the fine
    /// shortest path inside a pocket that coarsening closed): they start as
    /// full material, joining the leg's ends to the carried channel.
    paint: Vec<Pos>,
    /// The coarse leg's start and goal cells.
    ends: (Pos, Pos),
    /// Whether the coarse map was the leak-free copy
    /// ([`presolve::CoarseLeg::leak_free`]).
    leak_free: bool,
}

/// An `auto` run on the map coarsened by 2 ([`presolve::coarse_leg`] says
/// which copy and which coarse leg), if it connects its coarse ends: its
/// final mass, iterations and density.
fn coarse_start<O: Observer + ?Sized>(
    problem: LegProblem<'_>,
    fine: (&[Pos], f64),
    observer: &mut O,
    timing: &mut Timing,
) -> Result<Coarse, PlanError> {
    let plan = presolve::coarse_leg(problem.map, problem.start, problem.goal, fine, observer)?;
    let (coarse, leg, known) = match plan {
        CoarseLegPlan::Solve { map, leg, path } => (map, leg, path),
        CoarseLegPlan::Unfaithful => return Ok(Coarse::Unfaithful),
        CoarseLegPlan::None => return Ok(Coarse::None),
    };
    let check = || observer.cancelled();
    let mut quiet = CancelOnly(&check);
    let coarse_problem = LegProblem {
        map: &coarse,
        start: leg.start,
        goal: leg.goal,
        ..problem
    };
    let out = optimize_from(coarse_problem, Begin::Known(known), &mut quiet, timing)?;
    let connected = super::extract::extract(&coarse, &out.density, leg.start, leg.goal, &check)?
        .path
        .is_some();
    if !connected {
        return Ok(Coarse::None);
    }
    Ok(Coarse::Start(CoarseStart {
        mmin: out.mmin,
        iterations: out.iterations,
        density: out.density,
        cols: coarse.cols(),
        paint: leg.paint,
        ends: (leg.start, leg.goal),
        leak_free: leg.leak_free,
    }))
}

/// One leg's problem: everything that stays fixed while the densities change.
struct Leg {
    rows: usize,
    cols: usize,
    /// The solver this leg started with (`auto` resolved).
    chosen: LinearSolver,
    /// Whether multigrid gives way to the direct solver when its CG is slow
    /// (`auto` chose it), not only when it fails.
    switch_when_slow: bool,
    /// Multigrid CG's relative stop ([`TomParams::cg_tolerance`]).
    tolerance: f64,
    obstacle: Vec<bool>,
    /// Elements that conduct (all in seed mode; in auto those joined to the start).
    active: Vec<bool>,
    /// Nodes held at 0 (the start element's; in auto those no conducting element touches).
    held: Vec<bool>,
    /// The heat load's distributed part and the goal's sink (see
    /// [`super::fe::Load`]).
    load: LoadRule,
    /// Terrain: each element's conductivity is divided by its cell's cost
    /// (heat prefers cheap ground); `None` on uniform ground.
    inv_cost: Option<Vec<f64>>,
    solver: FeSolver,
    filter: Filter,
}

/// The fields one iteration reads and writes, allocated once per leg (on
/// big maps the filtered sensitivities are remade after each path
/// read-off, see [`read_off`]).
struct Design {
    /// Densities (row-major), updated in place by the OC.
    x: Vec<f64>,
    /// The filtered sensitivities. Until they are written it holds each
    /// density to the power `p - 1`, from which the conductivities are made
    /// where they are read ([`Conductivities`]): no array for them.
    dcf: Vec<f64>,
    /// The raw sensitivities of a band of rows: those the filter is writing
    /// and [`Filter::reach`] rows either side (a few megabytes on any map,
    /// where a whole array took 8 bytes a cell).
    band: Vec<f64>,
    oc: OcWork,
}

/// Each element's conductivity `k_e = Emin + 0.001 + 0.999 x_e^p (E0 -
/// Emin)`, divided by its cell's cost on terrain, made from the density
/// and its `x^(p-1)` (which the sensitivities need as well) where a solver
/// or the objective reads it.
#[derive(Clone, Copy)]
struct Conductivities<'a> {
    x: &'a [f64],
    xq: &'a [f64],
    inv_cost: Option<&'a [f64]>,
}

impl Conductivities<'_> {
    #[inline(always)]
    fn at(&self, e: usize) -> f64 {
        let k = EMIN + 0.001 + 0.999 * (self.xq[e] * self.x[e]) * (E0 - EMIN);
        match self.inv_cost {
            Some(w) => k * w[e],
            None => k,
        }
    }
}

/// Reads the path off the design's field ([`super::extract::extract`]). On
/// maps where the read-off searches with memory of its own
/// ([`FRESH_SEARCH_CELLS`] cells or more), the filtered sensitivities and
/// the solver's scratch vectors are given back while it runs and made anew
/// after it: between iterations they are scratch (the next iteration
/// rewrites them whole before reading them), so their 8 + 16 bytes a cell
/// (CG's residual and direction; 24 where it keeps its product) make room
/// for the search's and the read-offs do not raise the leg's peak. The
/// filtered sensitivities' new pages are
/// zeroed by the kernel as the next iteration first writes them; the
/// solver's, by the next solve (see `Multigrid::solve`).
fn read_off(
    map: &Map,
    d: &mut Design,
    solver: &mut FeSolver,
    start: Pos,
    goal: Pos,
    cancelled: &dyn Fn() -> bool,
) -> Result<super::extract::Extracted, PlanError> {
    let ne = d.x.len();
    if ne < FRESH_SEARCH_CELLS {
        return super::extract::extract(map, &d.x, start, goal, cancelled);
    }
    // Freed on a thread of their own: unmapping 0.67 GB at 4080x4080 takes
    // ~60 ms, which would come before the read-off's first cancel check.
    let mut idle = solver.take_scratch();
    idle.push(std::mem::take(&mut d.dcf));
    drop(FreedAside::new(idle, ne));
    let out = super::extract::extract(map, &d.x, start, goal, cancelled);
    d.dcf = vec![0.0; ne];
    out
}

/// What one iteration measured.
struct Step {
    objective: f64,
    change: f64,
}

impl Leg {
    /// The set-up for `start -> goal`; `cancelled` is honoured between its
    /// passes and while the direct solver's symbolic factorisation runs.
    fn new(
        map: &Map,
        start: Pos,
        goal: Pos,
        params: &TomParams,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<Leg, PlanError> {
        let (rows, cols) = (map.rows(), map.cols());
        let ne = rows * cols;
        if ne >= FRESH_SEARCH_CELLS {
            // The coarse pre-solve's smaller searches (its copies under
            // FRESH_SEARCH_CELLS) left their memory with the thread; this
            // leg's own searches bring theirs.
            crate::planner::astar::release_thread_state();
        }
        let nodes = (rows + 1) * (cols + 1);
        let obstacle: Vec<bool> = map.cells().iter().map(|&c| c == Cell::Obstacle).collect();
        let insulating = params.mass == MassMode::Auto;
        // Each pass below takes 50-400 ms at 4080x4080: a cancel is honoured
        // between them.
        ask(cancelled)?;

        // Which elements conduct, which nodes are held at 0.
        let (active, mut held) = if insulating {
            insulated(rows, cols, &obstacle, start, cancelled)?
        } else {
            (vec![true; ne], vec![false; nodes])
        };
        for n in element_nodes(rows, start) {
            held[n] = true;
        }

        // Loads: 0.01 everywhere, 0 at the top-left node of each obstacle, sink at the goal.
        // auto: the distributed load is made mesh-consistent (per unit area of the
        // study's 40x40 maps), so a refined map poses the same problem as the coarse one.
        let distributed = if insulating {
            LOAD * (1600.0 / ne as f64).min(1.0)
        } else {
            LOAD
        };
        let load = LoadRule {
            distributed,
            sink: (ne as f64).sqrt() / 10.0,
            goal,
        };
        ask(cancelled)?;
        let conducting = active.iter().filter(|&&a| a).count();
        ask(cancelled)?;
        let chosen = params
            .solver
            .choose(insulating, conducting as f64 / ne as f64);
        let solver = match chosen {
            LinearSolver::Auto | LinearSolver::Direct | LinearSolver::Recycled => FeSolver::direct(
                rows,
                cols,
                &held,
                &active,
                &load.over(rows, cols, &held, &obstacle),
                chosen == LinearSolver::Recycled,
                cancelled,
            )?,
            LinearSolver::Mg => FeSolver::Multigrid {
                mg: Box::new(
                    Multigrid::new(
                        rows,
                        cols,
                        &held,
                        &active,
                        Interpolation::for_leg(
                            map,
                            &active,
                            insulating,
                            params.operator_on_thin_walls,
                        ),
                        cancelled,
                    )
                    .map_err(solver_error)?,
                ),
            },
        };
        let inv_cost = map
            .terrain()
            .costs
            .as_ref()
            .map(|c| c.iter().map(|&x| 1.0 / f64::from(x)).collect());
        Ok(Leg {
            rows,
            cols,
            inv_cost,
            chosen,
            switch_when_slow: params.solver == LinearSolver::Auto,
            tolerance: params.cg_tolerance,
            filter: Filter::new(params.rmin),
            obstacle,
            active,
            held,
            load,
            solver,
        })
    }

    /// The design's arrays, full material. Filled in blocks with `cancelled`
    /// asked between them: the densities' first-touch page faults take
    /// 0.1-0.4 s at 4080x4080 (more while the coarse pre-solve's memory is
    /// unmapped beside them). The sensitivity arrays' pages are touched by
    /// the first iteration, whose passes ask as they go.
    fn design(&self, cancelled: &mut dyn FnMut() -> bool) -> Result<Design, PlanError> {
        let ne = self.rows * self.cols;
        let mut x = vec![0.0; ne];
        for b in blocks(ne, CHECKED_BLOCK) {
            x[b].fill(1.0);
            ask(cancelled)?;
        }
        Ok(Design {
            x,
            dcf: vec![0.0; ne],
            band: Vec::new(),
            oc: OcWork::default(),
        })
    }

    /// One iteration at penalty `penal` and mass bound `mn`: solve, sensitivities,
    /// filter, OC update (`d.x` holds the new densities afterwards).
    fn iterate<O: Observer + ?Sized>(
        &mut self,
        d: &mut Design,
        penal: f64,
        mn: f64,
        params: &TomParams,
        observer: &mut O,
        timing: &mut Timing,
    ) -> Result<Step, PlanError> {
        let t = Instant::now();
        let (rows, cols) = (self.rows, self.cols);
        let shared = rows * cols >= SHARED_CELLS;
        // x^(p-1), from which the conductivities (x^p as x^(p-1) x) and the
        // sensitivities are made: one `powf` per element for both.
        for b in blocks(rows * cols, CHECKED_BLOCK) {
            let (xq, x) = (&mut d.dcf[b.clone()], &d.x[b]);
            if shared {
                xq.par_iter_mut()
                    .zip(x.par_iter())
                    .for_each(|(xq, &xe)| *xq = pow(xe, penal - 1.0));
            } else {
                for (xq, &xe) in xq.iter_mut().zip(x) {
                    *xq = pow(xe, penal - 1.0);
                }
            }
            if observer.cancelled() {
                return Err(PlanError::Cancelled);
            }
        }
        timing.assembly_ms += t.elapsed().as_secs_f64() * 1e3;
        let inv_cost = self.inv_cost.as_deref();
        let k = Conductivities {
            x: &d.x,
            xq: &d.dcf,
            inv_cost,
        };
        let k = &|e| k.at(e);
        let load = self.load.over(rows, cols, &self.held, &self.obstacle);
        let tolerance = self.tolerance;
        let cg_iterations =
            match self
                .solver
                .solve(k, &self.active, &load, tolerance, observer, timing)
            {
                Err(PlanError::Numerical(_))
                    if matches!(self.solver, FeSolver::Multigrid { .. }) =>
                {
                    // Geometric coarsening can fail on intricate insulated layouts:
                    // the rest of this leg goes to the direct solver (counted in
                    // `mg_fallbacks`).
                    timing.mg_fallbacks += 1;
                    self.solver = FeSolver::direct(
                        rows,
                        cols,
                        &self.held,
                        &self.active,
                        &load,
                        false,
                        &mut || observer.cancelled(),
                    )?;
                    self.solver
                        .solve(k, &self.active, &load, tolerance, observer, timing)?
                }
                other => other?,
            };
        if self.switch_when_slow
            && cg_iterations > AUTO_MG_SLOW_CG
            && matches!(&self.solver, FeSolver::Multigrid { mg, .. }
                if mg.interpolation() == Interpolation::Bilinear)
        {
            // Bilinear interpolation is poor on this layout (the solve
            // converged, slowly): the rest of the leg interpolates by the operator.
            timing.mg_fallbacks += 1;
            let mut operator = Multigrid::new(
                self.rows,
                self.cols,
                &self.held,
                &self.active,
                Interpolation::Operator,
                &mut || observer.cancelled(),
            )
            .map_err(solver_error)?;
            // This iteration's sensitivities, and the next solve's start,
            // are the solution just found.
            if let FeSolver::Multigrid { mg } = &self.solver {
                operator
                    .start_from(mg.solution(), &mut || observer.cancelled())
                    .map_err(solver_error)?;
            }
            self.solver = FeSolver::Multigrid {
                mg: Box::new(operator),
            };
        }

        // Objective, sensitivities, filter: a band of rows at a time, the
        // raw sensitivities of each row made once, as the filter first needs
        // them, and the filtered ones written over its x^(p-1) once no row
        // still to be made reads it.
        let t = Instant::now();
        let active = &self.active;
        // The temperatures are read where the solver left them.
        let u = self
            .solver
            .temperatures()
            .ok_or_else(|| PlanError::Numerical("the direct solver lost its system".into()))?;
        // Row `r`'s sensitivities into `dc`, its share of the objective
        // added to `c`.
        let row = |k: &Conductivities<'_>, r: usize, dc: &mut [f64], mut c: f64| {
            for (col, dce) in dc.iter_mut().enumerate() {
                let e = r * cols + col;
                if !active[e] {
                    *dce = 0.0;
                    continue;
                }
                // Nodes TL, TR, BR, BL (as `element_nodes`).
                let ue = [
                    u.at(r, col),
                    u.at(r, col + 1),
                    u.at(r + 1, col + 1),
                    u.at(r + 1, col),
                ];
                let mut s = 0.0;
                for a in 0..4 {
                    let mut row = 0.0;
                    for b in 0..4 {
                        row += KE[a][b] * ue[b];
                    }
                    s += row * ue[a];
                }
                // u' KE u >= 0 (KE is semidefinite); a negative value is rounding
                // on an element without flow (a pocket whose nodes carry no load)
                // and would make the OC's sqrt(-dc) NaN, which its min() turns into
                // a full +move step: which solver's rounding it was then decided
                // the field (direct 0.6, multigrid 1.0 on such a cell).
                let s = s.max(0.0);
                c += k.at(e) * s;
                // d(k_e)/d(x_e) carries the same terrain factor as k_e.
                let dce_raw = -0.999 * penal * (E0 - EMIN) * k.xq[e] * s;
                *dce = match k.inv_cost {
                    Some(w) => dce_raw * w[e],
                    None => dce_raw,
                };
            }
            c
        };
        let reach = self.filter.reach;
        let per_block = row_block(cols);
        let band_rows = (per_block + 2 * reach).min(rows);
        d.band.resize(band_rows * cols, 0.0);
        // The band holds rows `first..made`; the rows' shares of the
        // objective are added in row order (one running sum over the
        // elements, as the study's loop, on one thread).
        let (mut first, mut made) = (0, 0);
        let mut c = 0.0;
        let mut shares: Vec<f64> = Vec::new();
        for b in blocks(rows, per_block) {
            let (lo, hi) = (b.start.saturating_sub(reach), (b.end + reach).min(rows));
            d.band
                .copy_within((lo - first) * cols..(made - first) * cols, 0);
            first = lo;
            let k = Conductivities {
                x: &d.x,
                xq: &d.dcf,
                inv_cost,
            };
            let new = &mut d.band[(made - lo) * cols..(hi - lo) * cols];
            if shared {
                let from = made;
                let block: Vec<f64> = new
                    .par_chunks_mut(cols)
                    .enumerate()
                    .map(|(r, dc)| row(&k, from + r, dc, 0.0))
                    .collect();
                shares.extend(block);
            } else {
                for (r, dc) in new.chunks_mut(cols).enumerate() {
                    c = row(&k, made + r, dc, c);
                }
            }
            made = hi;
            self.filter.apply_rows(
                (rows, cols),
                &d.x,
                (&d.band[..(hi - lo) * cols], lo),
                b.start,
                &mut d.dcf[b.start * cols..b.end * cols],
                shared,
            );
            if observer.cancelled() {
                return Err(PlanError::Cancelled);
            }
        }
        if shared {
            c = shares.iter().sum();
        }
        if !c.is_finite() {
            return Err(PlanError::Numerical(format!("the objective became {c}")));
        }
        timing.filter_ms += t.elapsed().as_secs_f64() * 1e3;

        // Optimality criteria: the study's bisection on the multiplier, replayed.
        let t = Instant::now();
        let updated = super::oc::update(
            &mut d.x,
            &d.dcf,
            &self.obstacle,
            Limits {
                move_limit: params.move_limit,
                bound: mn * (rows * cols) as f64,
            },
            &mut d.oc,
            &mut || observer.cancelled(),
        )
        .map_err(|e| match e {
            OcError::Cancelled => PlanError::Cancelled,
            OcError::NotConverged => PlanError::Numerical(e.to_string()),
        })?;
        timing.oc_passes += d.oc.passes;
        let change = updated.change;
        timing.oc_ms += t.elapsed().as_secs_f64() * 1e3;
        Ok(Step {
            objective: c,
            change,
        })
    }
}

/// The SIMP penalty of iteration `n`: 1 for `nc` iterations, then +0.1 per
/// iteration up to 3.
fn penalty(params: &TomParams, n: usize) -> f64 {
    if n <= params.nc {
        1.0
    } else {
        // The seed hard-codes 10 here; with nc = 10 it is the same.
        let base = if params.mass == MassMode::Seed {
            10
        } else {
            params.nc
        };
        (1.0 + 0.1 * (n as f64 - base as f64)).min(3.0)
    }
}

/// One leg's problem: the map, the leg's ends (other stops are plain free
/// cells), the parameters, and the leg's place among the legs (for the
/// observer's events).
#[derive(Clone, Copy)]
pub struct LegProblem<'a> {
    /// The map the leg is planned on.
    pub map: &'a Map,
    /// The leg's start cell.
    pub start: Pos,
    /// The leg's goal cell.
    pub goal: Pos,
    /// TOM's parameters.
    pub params: &'a TomParams,
    /// The leg's index among the legs.
    pub segment: usize,
}

/// Where a leg's field starts, besides the map's own full field.
enum Begin<'a> {
    /// From a full field (and in auto a coarse pre-solve on big maps).
    Cold,
    /// From the last plan's field (Live).
    Warm(&'a [f64]),
    /// Cold, with the leg's shortest path already searched by the caller
    /// (a coarse pre-solve checks the coarse map against it first).
    Known(Option<(Vec<Pos>, f64)>),
}

/// Runs TOM for one leg.
pub fn optimize<O: Observer + ?Sized>(
    problem: LegProblem<'_>,
    observer: &mut O,
    timing: &mut Timing,
) -> Result<Optimized, PlanError> {
    optimize_from(problem, Begin::Cold, observer, timing)
}

/// Re-plans a leg after the map changed, warm-started from the density field
/// of the last plan (`previous`, one value per cell of the same map size): the
/// field starts where the continuation ends (penalty 3) and the material of a
/// blocked channel moves instead of being grown again from a full field. It
/// stops as a carried start does (the same connected path length twice in a
/// row) and falls back to a cold restart, as every auto run, if the field does
/// not connect. `previous` of the wrong size is ignored (a cold start).
pub fn optimize_warm<O: Observer + ?Sized>(
    problem: LegProblem<'_>,
    previous: &[f64],
    observer: &mut O,
    timing: &mut Timing,
) -> Result<Optimized, PlanError> {
    let map = problem.map;
    let begin = if previous.len() == map.rows() * map.cols() {
        Begin::Warm(previous)
    } else {
        Begin::Cold
    };
    optimize_from(problem, begin, observer, timing)
}

/// The mass bound a leg starts with, before any coarse pre-solve raises it:
/// the given Mmin, the study's seed formula, the straight line's share, or
/// (auto) a multiple of the geodesic distance, the channel the mass must build.
fn first_mass_bound(map: &Map, start: Pos, goal: Pos, params: &TomParams, geodesic: f64) -> f64 {
    let (rows, cols) = (map.rows(), map.cols());
    let me = 1.0 / (rows * cols) as f64;
    match (params.mmin, params.mass) {
        (Some(m), _) => m,
        (None, MassMode::Seed) => seed_mmin(rows, cols, start, goal),
        (None, MassMode::Euclidean) => {
            let (dr, dc) = (
                goal.0 as f64 - start.0 as f64,
                goal.1 as f64 - start.1 as f64,
            );
            me * (dr * dr + dc * dc).sqrt()
        }
        (None, MassMode::Auto) => params.auto_mass_factor * me * geodesic,
    }
}

/// Fills the starting density: the coarse pre-solve's carried up (its
/// unreachable fine ends painted in as material) or a warm start's last field,
/// zero on obstacles; otherwise the design's own start (full material).
/// Returns the continuation step to begin at: a carried field starts where
/// the continuation ends (penalty 3), a fresh one at the first step.
fn start_field(
    leg: &Leg,
    d: &mut Design,
    coarse: Option<&CoarseStart>,
    warm: Option<&[f64]>,
    params: &TomParams,
) -> usize {
    let (rows, cols) = (leg.rows, leg.cols);
    let mut first = 1;
    if let Some(c) = coarse
        && params.carry_coarse
    {
        for r in 0..rows {
            for col in 0..cols {
                let e = r * cols + col;
                d.x[e] = if leg.obstacle[e] {
                    0.0
                } else {
                    c.density[(r / 2) * c.cols + col / 2]
                };
            }
        }
        for &(r, col) in &c.paint {
            d.x[r * cols + col] = 1.0;
        }
        first = params.nc + 21;
    }
    if let Some(w) = warm {
        for (e, x) in d.x.iter_mut().enumerate() {
            *x = if leg.obstacle[e] {
                0.0
            } else {
                w[e].clamp(0.0, 1.0)
            };
        }
        first = params.nc + 21;
    }
    first
}

/// Fine iterations a carried field may go without joining the leg before
/// its ends are painted in ([`paint_ends`]): the refined series' fields join
/// within them, so their runs are as before.
const CARRIED_GRACE: usize = 5;

/// Makes the fine cells of the coarse leg's end cells (2x2 blocks) material,
/// obstacles excepted. A carried field that does not
/// join the leg is often broken only there: the coarse extraction let its
/// end cells through whatever their density (the coarse field often leaves
/// them empty), while a fine end is one of its end block's four cells
/// (AR0011SR's start sat a row away from the carried channel at 512x512; the
/// leg restarted from a full field, 44 fine iterations).
fn paint_ends(leg: &Leg, x: &mut [f64], c: &CoarseStart) {
    let (rows, cols) = (leg.rows, leg.cols);
    for (br, bc) in [c.ends.0, c.ends.1] {
        for r in 2 * br..(2 * br + 2).min(rows) {
            for col in 2 * bc..(2 * bc + 2).min(cols) {
                let e = r * cols + col;
                if !leg.obstacle[e] {
                    x[e] = 1.0;
                }
            }
        }
    }
}

/// The longest stretch of the fine shortest path outside the carried
/// field's material that [`paint_gaps`] bridges: the few cells a coarse
/// leak round a corner skips (a leak-free copy by 2 keeps two blocks open
/// that the path joins within three coarse steps).
const GAP_CELLS: usize = 8;

/// Makes material the stretches of the leg's fine shortest path, at most
/// [`GAP_CELLS`] long, that the field leaves empty (density under 0.5:
/// where the read-off cannot pass). A field carried from a leak-free copy
/// and broken with its ends painted in is broken where that copy joined two
/// blocks that the fine grid joins only round a corner or through a
/// diagonal gap (the shipped depot's strip outside its wall): the path
/// bridges those gaps, and the fine iterations go on from the carried
/// channel instead of a full field. Longer stretches, where the channel
/// runs another way than the path, are left alone: the field is not seeded
/// with the shortest path.
fn paint_gaps(leg: &Leg, x: &mut [f64], path: &[Pos]) {
    let cell = |&(r, c): &Pos| r * leg.cols + c;
    let empty = |x: &[f64], p: &Pos| !leg.obstacle[cell(p)] && x[cell(p)] < 0.5;
    let mut from = 0;
    while from < path.len() {
        if !empty(x, &path[from]) {
            from += 1;
            continue;
        }
        let to = from + path[from..].iter().take_while(|p| empty(x, p)).count();
        if to - from <= GAP_CELLS {
            for p in &path[from..to] {
                x[cell(p)] = 1.0;
            }
        }
        from = to;
    }
}

/// Where one leg's continuation stands: its iteration in the schedule (the
/// mass bound `max(1/n^exp, Mmin)` and the penalty follow from it), the
/// convergence tests' memory, and the mass restarts (rounds) so far.
struct Continuation {
    /// The schedule's iteration (from 1), and where this round began in it
    /// (a carried start begins where the penalty has reached 3).
    n: usize,
    first: usize,
    /// Iterations of the rounds before this one.
    total: usize,
    /// Mass restarts so far.
    rounds: usize,
    /// The mass bound's floor, raised at each restart of a fresh field.
    mmin: f64,
    /// The last objective, and how many iterations in a row it has changed
    /// by at most the tolerance.
    last_objective: f64,
    steady: usize,
    /// A carried start: the path length of the last rounded field, if it
    /// connected the leg.
    last_length: Option<f64>,
    /// Whether the carried field's end blocks were painted in.
    ends_painted: bool,
}

impl Continuation {
    fn new(first: usize, mmin: f64) -> Continuation {
        Continuation {
            n: first - 1,
            first,
            total: 0,
            rounds: 0,
            mmin,
            last_objective: 0.0,
            steady: 0,
            last_length: None,
            ends_painted: false,
        }
    }

    /// The next iteration's mass bound and penalty.
    fn advance(&mut self, params: &TomParams) -> (f64, f64) {
        self.n += 1;
        let bound = (1.0 / (self.n as f64).powf(params.mass_exponent)).max(self.mmin);
        (bound, penalty(params, self.n))
    }

    /// Whether the field started from a carried (or warm) one.
    fn carried(&self) -> bool {
        self.first > 1
    }

    /// Iterations of this round.
    fn round_iterations(&self) -> usize {
        self.n + 1 - self.first
    }

    /// Iterations of every round.
    fn done(&self) -> usize {
        self.total + self.round_iterations()
    }

    /// The study's tests after an iteration: the largest density change at
    /// most the tolerance, or three objectives in a row within it. The seed
    /// may stop on them while the penalty is still 1 (a grey field; on big
    /// open maps after 4 iterations, with everything "material"); auto waits
    /// for the continuation to reach its final penalty.
    fn settled(&mut self, step: &Step, penal: f64, insulating: bool, params: &TomParams) -> bool {
        let c = step.objective;
        if (c - self.last_objective).abs() / c.abs() <= params.objective_tolerance {
            self.steady += 1;
        } else {
            self.steady = 0;
        }
        self.last_objective = c;
        let final_penalty = !insulating || penal >= 3.0;
        final_penalty && (step.change <= params.tolerance || (self.n > 3 && self.steady >= 3))
    }

    /// A carried start's test: the rounded field connects the leg with the
    /// same path length as the last time.
    fn length_repeats(&mut self, length: Option<f64>) -> bool {
        let repeats =
            matches!((length, self.last_length), (Some(a), Some(b)) if (a - b).abs() <= 1e-9 * a);
        self.last_length = length;
        repeats
    }

    /// The carried field's ends were painted in after it settled unconnected:
    /// its tests start over.
    fn repainted(&mut self) {
        self.steady = 0;
        self.last_length = None;
    }

    /// A new round from a full field, with a raised bound when this round's
    /// field was a fresh one too (a carried start is dropped).
    fn restart(&mut self, params: &TomParams) {
        self.rounds += 1;
        if !self.carried() {
            self.mmin *= params.mass_raise;
        }
        self.total = self.done();
        self.first = 1;
        self.n = 0;
        self.steady = 0;
        self.last_objective = 0.0;
    }
}

/// One leg, in its phases: the first mass bound, the coarse pre-solve on big
/// maps (auto), the solver's set-up made once ([`Leg::new`]), the start field,
/// then [`Leg::iterate`] until the field converges (a carried start: until its
/// path length repeats), with a raised mass and a fresh start where an auto
/// field does not connect the leg.
fn optimize_from<O: Observer + ?Sized>(
    problem: LegProblem<'_>,
    begin: Begin<'_>,
    observer: &mut O,
    timing: &mut Timing,
) -> Result<Optimized, PlanError> {
    let LegProblem {
        map,
        start,
        goal,
        params,
        segment,
    } = problem;
    // The set-up below (a shortest path per level, the coarse pre-solves,
    // the solver's set-up) is cancelled between its phases: each takes well
    // under 100 ms at a million cells.
    let check = |observer: &O| {
        if observer.cancelled() {
            Err(PlanError::Cancelled)
        } else {
            Ok(())
        }
    };
    check(observer)?;
    let (rows, cols) = (map.rows(), map.cols());
    let ne = rows * cols;
    let insulating = params.mass == MassMode::Auto;
    // Auto's fine shortest path, searched once: its length is the first
    // bound's measure, and the coarse pre-solve is checked against it.
    let (fine, warm) = match begin {
        Begin::Known(path) => (path, None),
        Begin::Warm(w) => (None, Some(w)),
        Begin::Cold => (None, None),
    };
    let fine = match fine {
        Some(path) => Some(path),
        None if insulating && params.mmin.is_none() => shortest_path(map, start, goal, observer)?,
        None => None,
    };
    let fine_length = fine.as_ref().map_or(f64::INFINITY, |(_, l)| *l);
    let mut mmin = first_mass_bound(map, start, goal, params, fine_length);
    // auto on big maps: solve the map coarsened by 2 first (recursively). The
    // mass a connected channel needs (as a fraction) is about what the coarse
    // map needed, far more than the geodesic estimate; and its density, carried
    // to this grid, is most of the way to this grid's answer.
    check(observer)?;
    let coarse = if warm.is_none() && insulating && params.mmin.is_none() && ne > MULTIRES_CELLS {
        let outcome = match &fine {
            Some((path, length)) => coarse_start(problem, (path, *length), observer, timing)?,
            None => Coarse::None,
        };
        match outcome {
            Coarse::Start(c) => Some(c),
            Coarse::Unfaithful => {
                // Raised, never lowered (a --mass-factor above 3 stands).
                mmin = mmin.max(UNFAITHFUL_MASS_FACTOR * fine_length / ne as f64);
                None
            }
            Coarse::None => None,
        }
    } else {
        None
    };
    check(observer)?;
    let t_setup = Instant::now();
    // Both freed aside on big maps: a cancel need not wait for the unmapping.
    let mut leg = FreedAside::new(
        Leg::new(map, start, goal, params, &mut || observer.cancelled())?,
        ne,
    );
    timing.solver = Some(leg.chosen);
    check(observer)?;
    let mut d = FreedAside::new(leg.design(&mut || observer.cancelled())?, ne);
    let coarse_iterations = coarse.as_ref().map_or(0, |c| c.iterations);
    if let Some(c) = &coarse {
        let carried = if ne > MASS_CARRY_CELLS { 1.0 } else { 0.5 };
        mmin = mmin.max(c.mmin * carried);
    }
    check(observer)?;
    let first = start_field(&leg, &mut d, coarse.as_ref(), warm, params);
    timing.assembly_ms += t_setup.elapsed().as_secs_f64() * 1e3;
    check(observer)?;

    let (mut obj, mut vol): (f64, f64);
    let mut capped = false;
    let mut bound_at_end: f64;
    let mut run = Continuation::new(first, mmin);
    // Above MASS_CARRY_CELLS a carried field's own length counts: its end
    // blocks painted at once (as `paint_ends` does after the grace
    // otherwise), its own length is the first, and one iteration that keeps
    // it ends the leg. From 510x510 up the carried channel is already this
    // grid's (case 2 refined: the same length before the first iteration and
    // after it), so each grid solves once instead of twice (4080x4080: 28.9
    // -> 16.9 s). Below, the series' runs are as before. A field carried
    // from a leak-free copy is checked so at any size: where it is broken
    // (the copy joined two blocks the fine grid joins only round a corner),
    // the fine shortest path bridges the gaps at once ([`paint_gaps`]; the
    // depot's legs at 154x302 and 307x604 then take 2 iterations each
    // instead of 34 from a full field and 1).
    if let Some(c) = &coarse
        && run.carried()
        && (ne > MASS_CARRY_CELLS || c.leak_free)
    {
        paint_ends(&leg, &mut d.x, c);
        run.ends_painted = true;
        let t = Instant::now();
        let length = read_off(map, &mut d, &mut leg.solver, start, goal, &|| {
            observer.cancelled()
        })?
        .path
        .map(|p| path_length(&p));
        // Below MASS_CARRY_CELLS the carried mass is half the coarse one and
        // the schedule needs its iterations to come down to it: the length
        // read here must not end the leg before then (an office of 144x144
        // ended with its field never formed under the real bound).
        if ne > MASS_CARRY_CELLS {
            run.last_length = length;
        }
        if length.is_none()
            && c.leak_free
            && let Some((path, _)) = &fine
        {
            paint_gaps(&leg, &mut d.x, path);
        }
        timing.extract_ms += t.elapsed().as_secs_f64() * 1e3;
        check(observer)?;
    }
    loop {
        let (mn, penal) = run.advance(params);
        let step = leg.iterate(&mut d, penal, mn, params, observer, timing)?;
        let c = step.objective;
        vol = d.x.iter().sum::<f64>() / ne as f64;
        obj = c;
        let mut converged = run.settled(&step, penal, insulating, params);
        // Whether this iteration's rounded field is known to connect the leg.
        let mut connects = false;
        if !converged && run.carried() {
            // A carried start has its channel already; the fine grid only narrows it.
            // It stops once the rounded field connects the leg with the same path
            // length twice in a row (240x240: 5 fine iterations instead of 15, the
            // same path; the objective test would wait for a 1 % plateau while
            // the channel's sides thin out).
            let t = Instant::now();
            let length = read_off(map, &mut d, &mut leg.solver, start, goal, &|| {
                observer.cancelled()
            })?
            .path
            .map(|p| path_length(&p));
            timing.extract_ms += t.elapsed().as_secs_f64() * 1e3;
            converged = run.length_repeats(length);
            connects = length.is_some();
            if let Some(c) = &coarse
                && length.is_none()
                && !run.ends_painted
                && run.round_iterations() >= CARRIED_GRACE
            {
                // `converged` is false: no length repeated.
                paint_ends(&leg, &mut d.x, c);
                run.ends_painted = true;
            }
        }

        if observer.tom_iteration(&TomIteration {
            segment,
            iteration: run.round_iterations(),
            rows,
            cols,
            density: &d.x,
            objective: c,
            volume: vol,
            penalty: penal,
            change: step.change,
            mmin: run.mmin,
        }) == Flow::Stop
        {
            return Err(PlanError::Cancelled);
        }
        let done = run.done();
        bound_at_end = mn;
        if !converged && done >= params.max_iterations {
            converged = true;
            capped = true;
        }
        if converged {
            // auto: a field that does not connect the leg gets more mass and goes on.
            if insulating && run.rounds < params.max_rounds && done < params.max_iterations {
                let t = Instant::now();
                let connected = connects
                    || read_off(map, &mut d, &mut leg.solver, start, goal, &|| {
                        observer.cancelled()
                    })?
                    .path
                    .is_some();
                timing.extract_ms += t.elapsed().as_secs_f64() * 1e3;
                if !connected
                    && run.carried()
                    && !run.ends_painted
                    && let Some(c) = &coarse
                {
                    paint_ends(&leg, &mut d.x, c);
                    run.ends_painted = true;
                    run.repainted();
                    continue;
                }
                if !connected {
                    // Continuing from a broken field leaves it broken (its branches
                    // starve); the study's remedy was more mass from the start, so
                    // restart with a raised bound (a carried start is dropped too).
                    run.restart(params);
                    d.x.fill(1.0);
                    continue;
                }
            }
            break;
        }
    }
    let (mmin, rounds) = (run.mmin, run.rounds);
    Ok(Optimized {
        density: std::mem::take(&mut d.x),
        // The coarse pre-solve's iterations are work done too.
        iterations: coarse_iterations + run.done(),
        objective: obj,
        volume: vol,
        mmin,
        converged: !capped,
        // The bound in force was Mmin itself and the field got down to it (the
        // move limit can hold the volume above the bound for a while).
        mass_met: bound_at_end <= mmin && vol <= 1.05 * mmin,
        rounds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::NoObserver;

    /// A 12x12 map with a one-cell wall across row 5, open only at column 0:
    /// the leg (6, 11) -> (4, 11) goes round through the door, 24 elements.
    fn walled() -> Map {
        let mut map = Map::reset(12, 12);
        map.clear_special();
        for c in 1..12 {
            map.set((5, c), Cell::Obstacle);
        }
        map
    }

    fn coarse_of(map: &Map, start: Pos, goal: Pos) -> Coarse {
        let mut timing = Timing::default();
        let (path, length) = shortest_path(map, start, goal, &NoObserver)
            .expect("no cancel")
            .expect("a path");
        let params = TomParams::default();
        let problem = LegProblem {
            map,
            start,
            goal,
            params: &params,
            segment: 0,
        };
        coarse_start(problem, (&path, length), &mut NoObserver, &mut timing)
            .expect("no cancel, no numerics at 6x6")
    }

    #[test]
    fn a_coarse_map_that_opens_a_wall_is_rebuilt_leak_free() {
        // The goal's block (rows 4-5) holds the wall; forced free, it joins the
        // start's block straight through the wall: 2 elements instead of 24.
        // The leak-free copy keeps the wall, and the coarse channel runs
        // through the door at column 0.
        let Coarse::Start(c) = coarse_of(&walled(), (6, 11), (4, 11)) else {
            panic!("the leak-free copy keeps the leg's way");
        };
        assert!(c.density[2 * c.cols] >= 0.5, "the door's block is material");
        // The same map with the ends away from the wall keeps the leg's way.
        assert!(matches!(
            coarse_of(&walled(), (8, 11), (2, 11)),
            Coarse::Start(_)
        ));
    }
}
