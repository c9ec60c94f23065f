//! The one preconditioned conjugate gradient method both iterative solvers
//! run: multigrid-preconditioned ([`super::mg`]) and preconditioned by an
//! earlier Cholesky factor ([`super::direct`]). A solver says how to apply
//! its matrix and its preconditioner; the iteration, the stopping rule and
//! the vectors are here.

use super::kernels::{direction, dot, step};

/// A symmetric positive definite system and a symmetric preconditioner for it.
pub(super) trait Problem {
    /// `y = A x`.
    fn apply(&mut self, x: &[f64], y: &mut [f64]);
    /// `z = M^-1 r`. Both are lent whole, so a preconditioner working on
    /// arrays of its own (multigrid's finest level) may swap them in rather
    /// than copy them; it hands both back. A preconditioner whose one
    /// application takes long (a V-cycle on 16 million nodes: 200 ms) asks
    /// `cancelled` between its passes and returns `false` when told to stop
    /// (`z` is then unusable).
    fn precondition(
        &mut self,
        r: &mut Vec<f64>,
        z: &mut Vec<f64>,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> bool;
}

/// CG's vectors, allocated once per system (multigrid's scratch ones may be
/// given back between solves and remade, `Multigrid::take_scratch`).
#[derive(Default)]
pub(super) struct Vectors {
    /// The solution: the initial guess on entry.
    pub(super) x: Vec<f64>,
    /// The residual: the right-hand side on entry.
    pub(super) r: Vec<f64>,
    /// The search direction.
    pub(super) p: Vec<f64>,
    /// `A p`, and once `r` is updated, the preconditioned residual (a vector
    /// less on a 16-million-node grid).
    pub(super) q: Vec<f64>,
}

impl Vectors {
    /// Four vectors of `n` zeros.
    pub(super) fn new(n: usize) -> Vectors {
        Vectors {
            x: vec![0.0; n],
            r: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
        }
    }
}

/// A solve that reached its tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CgInfo {
    /// Iterations done (0: the initial guess was good enough).
    pub iterations: usize,
}

/// Why CG stopped short.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CgError {
    /// `cancelled` said so, between two iterations or inside a
    /// preconditioner's application.
    #[error("cancelled after {iterations} CG iterations")]
    Cancelled {
        /// Iterations done.
        iterations: usize,
    },
    /// The iteration cap came first, or the search direction lost its
    /// curvature (`p . A p <= 0` or NaN: rounding on a nearly singular system).
    #[error("CG did not reach {tolerance:e} in {iterations} iterations")]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// The relative tolerance asked for.
        tolerance: f64,
    },
}

impl CgError {
    /// Iterations done before it stopped.
    pub fn iterations(&self) -> usize {
        match *self {
            CgError::Cancelled { iterations } | CgError::NotConverged { iterations, .. } => {
                iterations
            }
        }
    }
}

/// Preconditioned CG on `problem` from `v.x` for the right-hand side in
/// `v.r`, until `|r| <= rel_tol |f|` or `max_iter` iterations; `v.x` holds
/// the solution after. `cancelled` is asked before each iteration (and by
/// the preconditioner, between its passes).
pub(super) fn conjugate_gradient(
    problem: &mut impl Problem,
    v: &mut Vectors,
    rel_tol: f64,
    max_iter: usize,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<CgInfo, CgError> {
    let fnorm = dot(&v.r, &v.r).sqrt().max(f64::MIN_POSITIVE);
    problem.apply(&v.x, &mut v.q);
    for (r, q) in v.r.iter_mut().zip(&v.q) {
        *r -= q;
    }
    if dot(&v.r, &v.r).sqrt() <= rel_tol * fnorm {
        return Ok(CgInfo { iterations: 0 });
    }
    if cancelled() || !problem.precondition(&mut v.r, &mut v.q, cancelled) {
        return Err(CgError::Cancelled { iterations: 0 });
    }
    v.p.copy_from_slice(&v.q);
    let mut rz = dot(&v.r, &v.q);
    let mut it = 0;
    while it < max_iter {
        if cancelled() {
            return Err(CgError::Cancelled { iterations: it });
        }
        it += 1;
        problem.apply(&v.p, &mut v.q);
        let pq = dot(&v.p, &v.q);
        if pq.is_nan() || pq <= 0.0 {
            break;
        }
        let alpha = rz / pq;
        let rr = step(alpha, &v.p, &v.q, &mut v.x, &mut v.r);
        if rr.sqrt() <= rel_tol * fnorm {
            return Ok(CgInfo { iterations: it });
        }
        if !problem.precondition(&mut v.r, &mut v.q, cancelled) {
            return Err(CgError::Cancelled { iterations: it });
        }
        let rz_new = dot(&v.r, &v.q);
        let beta = rz_new / rz;
        rz = rz_new;
        direction(beta, &v.q, &mut v.p);
    }
    Err(CgError::NotConverged {
        iterations: it,
        tolerance: rel_tol,
    })
}
