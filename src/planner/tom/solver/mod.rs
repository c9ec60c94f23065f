//! TOM's linear solvers, a file per phase: the direct sparse Cholesky
//! ([`direct`]), the one preconditioned CG ([`cg`]) that runs preconditioned
//! by the last factor or by multigrid ([`mg`]), and the whole-array passes
//! they share (`kernels`). `FeSolver` is the one a leg set up, behind one
//! `solve`.

pub mod cg;
pub mod direct;
pub(super) mod kernels;
pub mod mg;

use super::Timing;
use super::fe::Load;
use crate::planner::{Observer, PlanError};
use cg::CgError;
use direct::{Stopped, System, factorize_cancellable};
use mg::Multigrid;
use std::time::Instant;

/// Why a solver could not give a solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// A pivot of the sparse Cholesky factorisation was <= 0.
    #[error(
        "the conductivity matrix is not positive definite (its Cholesky factorisation met a pivot <= 0: the cells' conductivities are too far apart)"
    )]
    NotDefinite,
    /// The same, on multigrid's coarsest grid.
    #[error("the coarsest multigrid operator is not positive definite")]
    CoarsestNotDefinite,
    /// faer refused the pattern.
    #[error("symbolic factorisation failed: {0}")]
    Symbolic(String),
    /// An allocation failed (what for).
    #[error("out of memory for {0}")]
    OutOfMemory(String),
    /// The worker thread of a cancellable piece of work.
    #[error("{0}")]
    Worker(String),
    /// CG stopped short.
    #[error(transparent)]
    Cg(#[from] CgError),
    /// Asked to stop between two passes of a set-up.
    #[error("cancelled")]
    Cancelled,
}

/// Multigrid CG stops at `|r| <= MG_REL_TOL |f|` by default, in every mode and
/// at every size ([`crate::planner::tom::TomParams::cg_tolerance`]: the
/// hybrid asks 1e-2 where it reads only TOM's chain). Seed mode's fields must match the study's to 1e-6; measured against
/// the direct solver (ryu2_refined 120 and 240, every iteration), the largest
/// density difference follows the tolerance: 1e-10 -> 1.2e-9, 1e-8 -> 1.0e-8,
/// 1e-7 -> 1.5e-7, 1e-6 -> 1.4e-6. 1e-8 keeps a hundredfold margin and takes
/// 16 % fewer CG iterations than 1e-10 (240x240 seed: 369 instead of 440).
/// A rule on the energy of the last CG step (the change in the solution)
/// gave the same accuracy for the same work (1e-8: 347 iterations, 2.1e-8).
pub(super) const MG_REL_TOL: f64 = 1e-8;

/// CG iterations after which multigrid gives up on a solve (and the leg falls
/// back to the direct solver); a good solve takes 5-20.
pub(super) const MG_MAX_CG: usize = 150;

/// CG iterations of one solve above which `auto` gives the rest of the leg to
/// operator-dependent interpolation (a good multigrid solve takes 5-20; the
/// full-resolution arena's insulated layout took ~150 with bilinear weights).
pub(super) const AUTO_MG_SLOW_CG: usize = 40;

/// `Err(Cancelled)` when `cancelled` says so: asked between the passes of
/// long work.
pub(super) fn ask(cancelled: &mut dyn FnMut() -> bool) -> Result<(), SolverError> {
    if cancelled() {
        Err(SolverError::Cancelled)
    } else {
        Ok(())
    }
}

/// A stopped piece of solver work as the planner's error.
pub(super) fn plan_error(e: Stopped) -> PlanError {
    match e {
        Stopped::Cancelled => PlanError::Cancelled,
        Stopped::Failed(e) => solver_error(e),
    }
}

/// A solver's failure as the planner's error.
pub(super) fn solver_error(e: SolverError) -> PlanError {
    match e {
        SolverError::Cg(CgError::Cancelled { .. }) | SolverError::Cancelled => PlanError::Cancelled,
        e => PlanError::Numerical(e.to_string()),
    }
}

/// The linear solver of one leg, set up once.
pub(super) enum FeSolver {
    /// Sparse Cholesky (refactorised each iteration), or CG preconditioned by
    /// the last factor (`recycled`).
    Direct {
        /// `None` only while a factorisation has it (or after one was cancelled).
        system: Option<Box<System>>,
        recycled: bool,
        f: Vec<f64>,
        u_free: Vec<f64>,
    },
    /// Multigrid-preconditioned CG on the node grid, warm-started.
    Multigrid { mg: Box<Multigrid> },
}

impl FeSolver {
    /// The direct solver (or the recycled-factor CG) for this mesh and load.
    pub(super) fn direct(
        rows: usize,
        cols: usize,
        held: &[bool],
        active: &[bool],
        load: &Load<'_>,
        recycled: bool,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<FeSolver, PlanError> {
        let system =
            System::new_cancellable(rows, cols, held, active, cancelled).map_err(plan_error)?;
        let mut f = vec![0.0; system.n];
        for c in 0..=cols {
            for r in 0..=rows {
                if let Some(i) = system.free(c * (rows + 1) + r) {
                    f[i] = load.at(r, c);
                }
            }
        }
        Ok(FeSolver::Direct {
            u_free: vec![0.0; system.n],
            system: Some(system),
            recycled,
            f,
        })
    }

    /// Solves `K(k) u = load` (conductivities `k(e)` of the `active` elements;
    /// held nodes give 0), warm-started from the last
    /// solve where the solver iterates; returns the CG iterations it took (0
    /// for a direct solve). The solution stays in the solver's own vectors:
    /// [`FeSolver::temperatures`].
    pub(super) fn solve<O: Observer + ?Sized>(
        &mut self,
        k: &(impl Fn(usize) -> f64 + Sync),
        active: &[bool],
        load: &Load<'_>,
        tolerance: f64,
        observer: &mut O,
        timing: &mut Timing,
    ) -> Result<usize, PlanError> {
        let mut iterations = 0;
        match self {
            FeSolver::Direct {
                system,
                recycled,
                f,
                u_free,
            } => {
                let mut sys = system.take().ok_or_else(|| {
                    PlanError::Numerical("the direct solver lost its system".into())
                })?;
                let t = Instant::now();
                sys.assemble(k);
                timing.assembly_ms += t.elapsed().as_secs_f64() * 1e3;
                if observer.cancelled() {
                    return Err(PlanError::Cancelled);
                }
                let solved = if *recycled && sys.has_factor() {
                    let t = Instant::now();
                    let out = sys.solve_pcg(f, u_free, 1e-10, 25);
                    timing.solve_ms += t.elapsed().as_secs_f64() * 1e3;
                    iterations = out.map_or_else(|e| e.iterations(), |info| info.iterations);
                    out.is_ok()
                } else {
                    false
                };
                if !solved {
                    let t = Instant::now();
                    sys = factorize_cancellable(sys, &mut || observer.cancelled())
                        .map_err(plan_error)?;
                    timing.factor_ms += t.elapsed().as_secs_f64() * 1e3;
                    timing.factorisations += 1;
                    if observer.cancelled() {
                        return Err(PlanError::Cancelled);
                    }
                    let t = Instant::now();
                    u_free.copy_from_slice(f);
                    sys.solve_direct(u_free);
                    timing.solve_ms += t.elapsed().as_secs_f64() * 1e3;
                }
                *system = Some(sys);
            }
            FeSolver::Multigrid { mg } => {
                let t = Instant::now();
                mg.update(k, active, &mut || observer.cancelled())
                    .map_err(solver_error)?;
                timing.hierarchy_ms += t.elapsed().as_secs_f64() * 1e3;
                timing.mg_levels = timing.mg_levels.max(mg.level_count());
                let t = Instant::now();
                let out = mg.solve(|r, c| load.at(r, c), tolerance, MG_MAX_CG, &mut || {
                    observer.cancelled()
                });
                timing.solve_ms += t.elapsed().as_secs_f64() * 1e3;
                iterations = out.map_or_else(|e| e.iterations(), |info| info.iterations);
                if let Err(e) = out {
                    // A failed solve's iterations were work done too.
                    timing.cg_iterations += iterations;
                    return Err(solver_error(e.into()));
                }
            }
        }
        timing.cg_iterations += iterations;
        Ok(iterations)
    }

    /// Hands over, for the caller to free, the vectors a solve only uses
    /// inside itself (multigrid's CG residual and direction, and on grids
    /// where CG keeps it its product: 16 or 24 bytes a node), to be made
    /// anew by the next solve. The direct solver
    /// keeps its own.
    pub(super) fn take_scratch(&mut self) -> Vec<Vec<f64>> {
        match self {
            FeSolver::Multigrid { mg } => mg.take_scratch().into(),
            FeSolver::Direct { .. } => Vec::new(),
        }
    }

    /// The last solve's node temperatures (`None` only if the direct solver
    /// lost its system: to a failed or cancelled factorisation, or to a
    /// cancel after its assembly).
    pub(super) fn temperatures(&self) -> Option<Temperatures<'_>> {
        match self {
            FeSolver::Direct { system, u_free, .. } => {
                system.as_ref().map(|sys| Temperatures::Free {
                    values: u_free,
                    free_of_node: sys.free_of_node(),
                    rows: sys.rows,
                })
            }
            FeSolver::Multigrid { mg } => Some(Temperatures::Grid(mg.solution())),
        }
    }
}

/// A solve's node temperatures, read from the solver's own vectors.
#[derive(Clone, Copy)]
pub(super) enum Temperatures<'a> {
    /// Multigrid's CG solution.
    Grid(mg::Solution<'a>),
    /// The direct solver's free unknowns and each node's number among them
    /// (`u32::MAX`: held, 0).
    Free {
        values: &'a [f64],
        free_of_node: &'a [u32],
        rows: usize,
    },
}

impl Temperatures<'_> {
    /// The temperature of node (r, c).
    #[inline(always)]
    pub(super) fn at(&self, r: usize, c: usize) -> f64 {
        match self {
            Temperatures::Grid(x) => x.at(r, c),
            Temperatures::Free {
                values,
                free_of_node,
                rows,
            } => {
                let f = free_of_node[c * (rows + 1) + r];
                if f == u32::MAX {
                    0.0
                } else {
                    values[f as usize]
                }
            }
        }
    }
}
