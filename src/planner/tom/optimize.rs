//! The TOM optimisation loop for one leg: set up once, then per iteration only
//! values change (conductivities, loads stay, the factor is refreshed as needed).

use super::fe::{KE, LinearSolver, System};
use super::{MassMode, Timing, TomIteration, TomParams, seed_mmin};
use crate::map::{Cell, Map, Pos};
use crate::planner::grid::{Connectivity, Corners, Moves};
use crate::planner::{CancelOnly, Flow, Observer, PlanError};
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
}

/// The sensitivity filter as a stencil: offsets with weight `max(0, rmin - dist)`.
struct Filter {
    stencil: Vec<(isize, isize, f64)>,
    hs: Vec<f64>,
}

impl Filter {
    fn new(rows: usize, cols: usize, rmin: f64) -> Filter {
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
        let mut hs = vec![0.0; rows * cols];
        for r in 0..rows as isize {
            for c in 0..cols as isize {
                let mut s = 0.0;
                for &(dr, dc, w) in &stencil {
                    let (nr, nc) = (r + dr, c + dc);
                    if nr >= 0 && nc >= 0 && nr < rows as isize && nc < cols as isize {
                        s += w;
                    }
                }
                hs[r as usize * cols + c as usize] = s;
            }
        }
        Filter { stencil, hs }
    }

    /// `out_e = sum_f H_ef x_f dc_f / (Hs_e max(1e-3, x_e))`.
    fn apply(
        &self,
        rows: usize,
        cols: usize,
        x: &[f64],
        dc: &[f64],
        xdc: &mut [f64],
        out: &mut [f64],
    ) {
        for ((p, &xi), &di) in xdc.iter_mut().zip(x).zip(dc) {
            *p = xi * di;
        }
        for r in 0..rows as isize {
            for c in 0..cols as isize {
                let mut s = 0.0;
                for &(dr, dc_, w) in &self.stencil {
                    let (nr, nc) = (r + dr, c + dc_);
                    if nr >= 0 && nc >= 0 && nr < rows as isize && nc < cols as isize {
                        s += w * xdc[nr as usize * cols + nc as usize];
                    }
                }
                let e = r as usize * cols + c as usize;
                out[e] = s / self.hs[e] / x[e].max(1e-3);
            }
        }
    }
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

/// Geodesic (8-connected, corner-cutting) distance in elements between two cells.
fn geodesic(map: &Map, a: Pos, b: Pos) -> f64 {
    let passable: Vec<bool> = map.cells().iter().map(|c| c.passable()).collect();
    let moves = Moves::new(map.rows(), map.cols(), Connectivity::Eight, Corners::Cut);
    let mut st = crate::planner::astar::SearchState::default();
    let mut s = crate::planner::astar::Search::new(
        &mut st,
        &passable,
        &moves,
        map.index(a),
        map.index(b),
        crate::planner::heuristic::Heuristic::Octile,
    );
    s.finish();
    s.path().map(|(_, l)| l).unwrap_or(f64::INFINITY)
}

/// Above this many elements, `auto` first solves the map coarsened by 2.
pub const MULTIRES_CELLS: usize = 100_000;

/// The final mass of an `auto` run on the map coarsened by 2, if that run
/// connects its (coarsened) start and goal; with the iterations it took.
fn coarse_mass<O: Observer + ?Sized>(
    map: &Map,
    start: Pos,
    goal: Pos,
    params: &TomParams,
    segment: usize,
    observer: &mut O,
    timing: &mut Timing,
) -> Result<Option<(f64, usize)>, PlanError> {
    let Ok(mut coarse) = map.coarsen(2) else {
        return Ok(None);
    };
    // Only this leg's ends matter: other special cells become free.
    coarse.clear_special();
    let (cs, cg) = ((start.0 / 2, start.1 / 2), (goal.0 / 2, goal.1 / 2));
    if cs == cg {
        return Ok(None);
    }
    coarse.set(cs, Cell::Start);
    coarse.set(cg, Cell::Goal);
    // Coarsening can close a narrow passage: then the coarse map says nothing.
    if !geodesic(&coarse, cs, cg).is_finite() {
        return Ok(None);
    }
    let check = || observer.cancelled();
    let mut quiet = CancelOnly(&check);
    let out = optimize(&coarse, cs, cg, params, segment, &mut quiet, timing)?;
    let connected = super::extract::extract(&coarse, &out.density, cs, cg)
        .path
        .is_some();
    Ok(connected.then_some((out.mmin, out.iterations)))
}

/// Runs TOM for one leg `start -> goal` on `map` (other stops are plain free cells).
pub fn optimize<O: Observer + ?Sized>(
    map: &Map,
    start: Pos,
    goal: Pos,
    params: &TomParams,
    segment: usize,
    observer: &mut O,
    timing: &mut Timing,
) -> Result<Optimized, PlanError> {
    let mut t_setup = Instant::now();
    let (nely, nelx) = (map.rows(), map.cols());
    let ne = nely * nelx;
    let nodes = (nely + 1) * (nelx + 1);
    let node = |r: usize, c: usize| c * (nely + 1) + r;
    let element_nodes = |(r, c): Pos| {
        [
            node(r, c),
            node(r, c + 1),
            node(r + 1, c + 1),
            node(r + 1, c),
        ]
    };
    let obstacle: Vec<bool> = map.cells().iter().map(|&c| c == Cell::Obstacle).collect();
    let insulating = params.mass == MassMode::Auto;

    // Which elements conduct, which nodes are held at 0.
    let mut active = vec![true; ne];
    let mut eliminated = vec![false; nodes];
    if insulating {
        // Only elements joined to the start through free elements (sharing a node) conduct.
        active.fill(false);
        let s = start.0 * nelx + start.1;
        active[s] = true;
        let mut queue = vec![s];
        while let Some(e) = queue.pop() {
            let (r, c) = ((e / nelx) as isize, (e % nelx) as isize);
            for dr in -1..=1 {
                for dc in -1..=1 {
                    let (nr, nc) = (r + dr, c + dc);
                    if nr < 0 || nc < 0 || nr >= nely as isize || nc >= nelx as isize {
                        continue;
                    }
                    let f = nr as usize * nelx + nc as usize;
                    if !active[f] && !obstacle[f] {
                        active[f] = true;
                        queue.push(f);
                    }
                }
            }
        }
        let mut touched = vec![false; nodes];
        for (e, _) in active.iter().enumerate().filter(|(_, a)| **a) {
            for n in element_nodes((e / nelx, e % nelx)) {
                touched[n] = true;
            }
        }
        for (el, t) in eliminated.iter_mut().zip(&touched) {
            *el = !t;
        }
    }
    for n in element_nodes(start) {
        eliminated[n] = true;
    }
    let mut system = System::new(nely, nelx, &eliminated, &active).map_err(PlanError::Numerical)?;

    // Loads: 0.01 everywhere, 0 at the top-left node of each obstacle, sink at the goal.
    // auto: the distributed load is made mesh-consistent (per unit area of the
    // study's 40x40 maps), so a refined map poses the same problem as the coarse one.
    let distributed = if insulating {
        LOAD * (1600.0 / ne as f64).min(1.0)
    } else {
        LOAD
    };
    let mut load = vec![distributed; nodes];
    for e in 0..ne {
        if obstacle[e] {
            load[node(e / nelx, e % nelx)] = 0.0;
        }
    }
    let qv = ((nelx * nely) as f64).sqrt() / 10.0;
    for n in element_nodes(goal) {
        load[n] = distributed + qv;
    }
    let mut f = vec![0.0; system.n];
    for (n, &l) in load.iter().enumerate() {
        if let Some(i) = system.free(n) {
            f[i] = l;
        }
    }

    let me = 1.0 / ne as f64;
    let mut mmin = match (params.mmin, params.mass) {
        (Some(m), _) => m,
        (None, MassMode::Seed) => seed_mmin(nely, nelx, start, goal),
        (None, MassMode::Euclidean) => {
            let (dr, dc) = (
                goal.0 as f64 - start.0 as f64,
                goal.1 as f64 - start.1 as f64,
            );
            me * (dr * dr + dc * dc).sqrt()
        }
        (None, MassMode::Auto) => params.auto_mass_factor * me * geodesic(map, start, goal),
    };
    // auto on big maps: the mass a connected channel needs (as a fraction) is
    // about what the same map at half the resolution needed, which is far more
    // than the geodesic estimate there. Solve the coarse map first (recursively)
    // and start from its mass: one round here instead of several.
    let mut coarse_iterations = 0;
    // The coarse solve books its own phases: keep it out of this set-up time.
    timing.assembly_ms += t_setup.elapsed().as_secs_f64() * 1e3;
    if insulating
        && params.mmin.is_none()
        && ne > MULTIRES_CELLS
        && let Some((m, its)) = coarse_mass(map, start, goal, params, segment, observer, timing)?
    {
        mmin = mmin.max(m);
        coarse_iterations = its;
    }
    t_setup = Instant::now();
    let filter = Filter::new(nely, nelx, params.rmin);

    let mut x: Vec<f64> = vec![1.0; ne];
    let mut xnew: Vec<f64> = vec![0.0; ne];
    let mut k = vec![0.0; ne];
    let mut ce = vec![0.0; ne];
    let mut dc = vec![0.0; ne];
    let mut dcf = vec![0.0; ne];
    let mut xdc = vec![0.0; ne];
    let mut oc_work = super::oc::OcWork::default();
    let mut u_free = vec![0.0; system.n];
    let mut u = vec![0.0; nodes];
    let mut cold = 0.0;
    let mut conv_count = 0;
    let mut rounds = 0;
    let mut loop_n = 0;
    let mut total = 0;
    let (mut obj, mut vol): (f64, f64);
    timing.assembly_ms += t_setup.elapsed().as_secs_f64() * 1e3;

    loop {
        loop_n += 1;
        let mn = (1.0 / (loop_n as f64).powf(params.mass_exponent)).max(mmin);
        let penal = if loop_n <= params.nc {
            1.0
        } else {
            // The seed hard-codes 10 here; with nc = 10 it is the same.
            let base = if params.mass == MassMode::Seed {
                10
            } else {
                params.nc
            };
            (1.0 + 0.1 * (loop_n as f64 - base as f64)).min(3.0)
        };

        // FE: conductivities, assembly, solve.
        let t = Instant::now();
        for e in 0..ne {
            k[e] = EMIN + 0.001 + 0.999 * pow(x[e], penal) * (E0 - EMIN);
        }
        system.assemble(&k);
        timing.assembly_ms += t.elapsed().as_secs_f64() * 1e3;
        if observer.cancelled() {
            return Err(PlanError::Cancelled);
        }
        let solved = match params.solver {
            LinearSolver::Recycled if system.has_factor() => {
                let t = Instant::now();
                let ok = system.solve_pcg(&f, &mut u_free, 1e-10, 25);
                timing.solve_ms += t.elapsed().as_secs_f64() * 1e3;
                timing.cg_iterations += system.last_cg_iterations;
                ok
            }
            _ => false,
        };
        if !solved {
            let t = Instant::now();
            system.factorize().map_err(PlanError::Numerical)?;
            timing.factor_ms += t.elapsed().as_secs_f64() * 1e3;
            timing.factorisations += 1;
            if observer.cancelled() {
                return Err(PlanError::Cancelled);
            }
            let t = Instant::now();
            u_free.copy_from_slice(&f);
            system.solve_direct(&mut u_free);
            timing.solve_ms += t.elapsed().as_secs_f64() * 1e3;
        }
        for (n, un) in u.iter_mut().enumerate() {
            *un = system.free(n).map_or(0.0, |i| u_free[i]);
        }

        // Objective, sensitivities, filter.
        let t = Instant::now();
        let mut c = 0.0;
        for e in 0..ne {
            if !active[e] {
                ce[e] = 0.0;
                dc[e] = 0.0;
                continue;
            }
            let en = system.edof[e];
            let ue = [
                u[en[0] as usize],
                u[en[1] as usize],
                u[en[2] as usize],
                u[en[3] as usize],
            ];
            let mut s = 0.0;
            for a in 0..4 {
                let mut row = 0.0;
                for b in 0..4 {
                    row += KE[a][b] * ue[b];
                }
                s += row * ue[a];
            }
            ce[e] = s;
            c += k[e] * s;
            dc[e] = -0.999 * penal * (E0 - EMIN) * pow(x[e], penal - 1.0) * s;
        }
        if !c.is_finite() {
            return Err(PlanError::Numerical(format!(
                "the objective became {c} at iteration {loop_n}"
            )));
        }
        filter.apply(nely, nelx, &x, &dc, &mut xdc, &mut dcf);
        timing.filter_ms += t.elapsed().as_secs_f64() * 1e3;

        // Optimality criteria: the study's bisection on the multiplier, replayed.
        let t = Instant::now();
        super::oc::update(
            &x,
            &dcf,
            &obstacle,
            params.move_limit,
            mn * ne as f64,
            &mut xnew,
            &mut oc_work,
        )
        .map_err(PlanError::Numerical)?;
        timing.oc_passes += oc_work.passes;
        let mut change = 0.0f64;
        for e in 0..ne {
            change = change.max((xnew[e] - x[e]).abs());
        }
        std::mem::swap(&mut x, &mut xnew);
        vol = x.iter().sum::<f64>() / ne as f64;
        obj = c;
        if (c - cold).abs() / c.abs() <= params.objective_tolerance {
            conv_count += 1;
        } else {
            conv_count = 0;
        }
        // The seed may stop on the objective test while the penalty is still 1
        // (a grey field; on big open maps after 4 iterations, with everything
        // "material"). auto waits for the continuation to reach its final penalty.
        let settled = !insulating || penal >= 3.0;
        let mut converged =
            settled && (change <= params.tolerance || (loop_n > 3 && conv_count >= 3));
        cold = c;
        timing.oc_ms += t.elapsed().as_secs_f64() * 1e3;

        if observer.tom_iteration(&TomIteration {
            segment,
            iteration: loop_n,
            rows: nely,
            cols: nelx,
            density: &x,
            objective: c,
            volume: vol,
            penalty: penal,
            change,
            mmin,
        }) == Flow::Stop
        {
            return Err(PlanError::Cancelled);
        }
        if total + loop_n >= params.max_iterations {
            converged = true;
        }
        if converged {
            // auto: a field that does not connect the leg gets more mass and goes on.
            if insulating && rounds < params.max_rounds && total + loop_n < params.max_iterations {
                let t = Instant::now();
                let connected = super::extract::extract(map, &x, start, goal).path.is_some();
                timing.extract_ms += t.elapsed().as_secs_f64() * 1e3;
                if !connected {
                    // Continuing from a broken field leaves it broken (its branches
                    // starve); the study's remedy was more mass from the start, so
                    // restart with a raised bound.
                    rounds += 1;
                    mmin *= params.mass_raise;
                    total += loop_n;
                    loop_n = 0;
                    conv_count = 0;
                    cold = 0.0;
                    x.fill(1.0);
                    continue;
                }
            }
            break;
        }
    }
    Ok(Optimized {
        density: x,
        // The coarse pre-solve's iterations are work done too.
        iterations: coarse_iterations + total + loop_n,
        objective: obj,
        volume: vol,
        mmin,
    })
}
