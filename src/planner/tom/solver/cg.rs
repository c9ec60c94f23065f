//! The one preconditioned conjugate gradient method both iterative solvers
//! run: multigrid-preconditioned ([`super::mg`]) and preconditioned by an
//! earlier Cholesky factor ([`super::direct`]). A solver says how to apply
//! its matrix and its preconditioner; the iteration, the stopping rule and
//! the vectors are here.

use super::kernels::{
    Wide, curvature_streamed, direction, dot, step, step_streamed, streams, subtract_streamed,
    widen,
};

/// Where a preconditioner left `z = M^-1 r`: in CG's vector, or in arrays
/// of its own (multigrid's finest level, single precision, read widened:
/// the same values as a double-precision copy, without the copy).
pub(super) enum Preconditioned<'a> {
    /// In double precision.
    Wide(&'a [f64]),
    /// In single precision.
    Narrow(&'a [f32]),
}

/// A symmetric positive definite system and a symmetric preconditioner for it.
pub(super) trait Problem: Sync {
    /// `y = A x` from index `start` on: the whole product (`start` 0, `y`
    /// as long as `x`), or, when [`Problem::stretches`], any stretch of it.
    fn apply(&self, x: &[f64], start: usize, y: &mut [f64]);
    /// Whether [`Problem::apply`] makes any stretch of the product. On big
    /// systems CG then makes `A p` a chunk at a time where it is read, twice
    /// an iteration, and keeps no vector for it (8 bytes a node: 133 MB on a
    /// 16-million-node grid), with the same values.
    fn stretches(&self) -> bool {
        false
    }
    /// `z = M^-1 r`, into `z` or into arrays of the preconditioner's own
    /// (the answer says where). `r` is lent whole, so a preconditioner working
    /// on arrays of its own (multigrid's finest level) may swap it in rather
    /// than copy it; it hands it back. A preconditioner whose one
    /// application takes long (a V-cycle on 16 million nodes: 200 ms) asks
    /// `cancelled` between its passes and returns `None` when told to stop.
    fn precondition<'a>(
        &'a mut self,
        r: &mut Vec<f64>,
        z: &'a mut [f64],
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Option<Preconditioned<'a>>;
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
    /// `A p`, and once `r` is updated, the preconditioned residual where the
    /// preconditioner writes it here. Empty for a problem whose product CG
    /// streams ([`Vectors::keeps_product`]).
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

    /// Whether CG on a system of `n` unknowns of `problem` keeps the product
    /// in [`Vectors::q`] (it streams it otherwise, and `q` may stay empty).
    pub(super) fn keeps_product(problem: &impl Problem, n: usize) -> bool {
        !(problem.stretches() && streams(n))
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
/// the preconditioner, between its passes). `v.q` is read only where
/// [`Vectors::keeps_product`] says so.
pub(super) fn conjugate_gradient(
    problem: &mut impl Problem,
    v: &mut Vectors,
    rel_tol: f64,
    max_iter: usize,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<CgInfo, CgError> {
    let kept = Vectors::keeps_product(problem, v.x.len());
    let Vectors { x, r, p, q } = v;
    let fnorm = dot(r, r).sqrt().max(f64::MIN_POSITIVE);
    if kept {
        problem.apply(x, 0, q);
        for (r, q) in r.iter_mut().zip(q.iter()) {
            *r -= q;
        }
    } else {
        let problem = &*problem;
        subtract_streamed(|start, out| problem.apply(x, start, out), r);
    }
    if dot(r, r).sqrt() <= rel_tol * fnorm {
        return Ok(CgInfo { iterations: 0 });
    }
    if cancelled() {
        return Err(CgError::Cancelled { iterations: 0 });
    }
    let mut rz = match problem.precondition(r, q, cancelled) {
        None => return Err(CgError::Cancelled { iterations: 0 }),
        Some(Preconditioned::Wide(z)) => first_direction(r, z, p),
        Some(Preconditioned::Narrow(z)) => first_direction(r, z, p),
    };
    let mut it = 0;
    while it < max_iter {
        if cancelled() {
            return Err(CgError::Cancelled { iterations: it });
        }
        it += 1;
        let pq = if kept {
            problem.apply(p, 0, q);
            dot(p, q)
        } else {
            let problem = &*problem;
            curvature_streamed(p, |start, out| problem.apply(p, start, out))
        };
        if pq.is_nan() || pq <= 0.0 {
            break;
        }
        let alpha = rz / pq;
        let rr = if kept {
            step(alpha, p, q, x, r)
        } else {
            let problem = &*problem;
            let pp = &*p;
            step_streamed(alpha, pp, |start, out| problem.apply(pp, start, out), x, r)
        };
        if rr.sqrt() <= rel_tol * fnorm {
            return Ok(CgInfo { iterations: it });
        }
        let rz_new = match problem.precondition(r, q, cancelled) {
            None => return Err(CgError::Cancelled { iterations: it }),
            Some(Preconditioned::Wide(z)) => next_direction(r, z, rz, p),
            Some(Preconditioned::Narrow(z)) => next_direction(r, z, rz, p),
        };
        rz = rz_new;
    }
    Err(CgError::NotConverged {
        iterations: it,
        tolerance: rel_tol,
    })
}

/// `p = z`; returns `r . z`.
fn first_direction<T: Wide>(r: &[f64], z: &[T], p: &mut [f64]) -> f64 {
    widen(z, p);
    dot(r, z)
}

/// `p = z + beta p` with `beta = r . z / rz`; returns `r . z`.
fn next_direction<T: Wide>(r: &[f64], z: &[T], rz: f64, p: &mut [f64]) -> f64 {
    let rz_new = dot(r, z);
    direction(rz_new / rz, z, p);
    rz_new
}

#[cfg(test)]
mod tests {
    use super::super::kernels::shared_from;
    use super::*;

    /// A 1-D Laplacian with varying conductances and a leak to ground
    /// (well conditioned), Jacobi-preconditioned;
    /// it may or may not offer its product a stretch at a time.
    const LEAK: f64 = 0.5;

    struct Chain {
        k: Vec<f64>,
        stretches: bool,
    }

    impl Problem for Chain {
        fn apply(&self, x: &[f64], start: usize, y: &mut [f64]) {
            let n = x.len();
            for (o, y) in y.iter_mut().enumerate() {
                let i = start + o;
                let left = if i > 0 {
                    self.k[i] * (x[i] - x[i - 1])
                } else {
                    self.k[0] * x[0]
                };
                let right = if i + 1 < n {
                    self.k[i + 1] * (x[i] - x[i + 1])
                } else {
                    0.0
                };
                *y = left + right + LEAK * x[i];
            }
        }

        fn stretches(&self) -> bool {
            self.stretches
        }

        fn precondition<'a>(
            &'a mut self,
            r: &mut Vec<f64>,
            z: &'a mut [f64],
            _: &mut dyn FnMut() -> bool,
        ) -> Option<Preconditioned<'a>> {
            let n = r.len();
            for (i, z) in z.iter_mut().enumerate() {
                let d = self.k[i] + if i + 1 < n { self.k[i + 1] } else { 0.0 } + LEAK;
                *z = r[i] / d;
            }
            Some(Preconditioned::Wide(z))
        }
    }

    /// CG that makes `A p` a chunk at a time where it reads it gives the
    /// values, bit for bit, and the iterations of CG that keeps it whole.
    #[test]
    fn a_streamed_product_gives_the_kept_products_values() {
        let n = 100_003;
        let k: Vec<f64> = (0..=n)
            .map(|i| 1.0 + ((i * 7919) % 101) as f64 / 10.0)
            .collect();
        let solve = |stretches: bool| {
            let mut problem = Chain {
                k: k.clone(),
                stretches,
            };
            let mut v = Vectors::new(n);
            for (i, r) in v.r.iter_mut().enumerate() {
                *r = ((i % 13) as f64 - 6.0) / 7.0;
            }
            assert_eq!(Vectors::keeps_product(&problem, n), !stretches);
            let info = conjugate_gradient(&mut problem, &mut v, 1e-10, 5000, &mut || false)
                .unwrap_or_else(|e| panic!("{e}"));
            (info.iterations, v.x)
        };
        let (kept, streamed) = shared_from(0, || (solve(false), solve(true)));
        assert!(kept.0 > 10, "{} iterations", kept.0);
        assert_eq!(kept.0, streamed.0);
        assert!(
            kept.1
                .iter()
                .zip(&streamed.1)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
}
