//! Vectorised passes over whole arrays: the instruction-set dispatch, dot
//! products and the CG step, each shared between threads on big grids.

use rayon::prelude::*;

/// Array length (padded nodes) from which a pass shares its work between
/// threads. Below it every pass runs on one thread, in the order it always
/// did: the study's cases and the refinement series up to 480x480 keep their
/// exact values. Above it the work is cut into fixed chunks whose partial
/// sums are added in chunk order, so a run gives the same values on any
/// number of threads. On this 2-core machine memory bandwidth grows 1.9x
/// with the second thread (12 -> 23 GB/s), and these passes are bound by it.
pub(super) const PARALLEL_LEN: usize = 1 << 19;

/// Elements per chunk of a shared pass.
const CHUNK: usize = 1 << 15;

/// Entries a long pass covers between two cancel checks: ~10-30 ms of the
/// slowest pass over elements, so that a cancel is honoured within 100 ms
/// on a 16-million-cell grid, where each whole pass takes 100-500 ms.
pub(in crate::planner::tom) const CHECKED_BLOCK: usize = 1 << 20;

/// `0..n` cut into consecutive ranges of `block` (the last one shorter),
/// for a pass that asks whether to stop between them.
pub(in crate::planner::tom) fn blocks(
    n: usize,
    block: usize,
) -> impl Iterator<Item = std::ops::Range<usize>> {
    let block = block.max(1);
    (0..n.div_ceil(block)).map(move |b| b * block..((b + 1) * block).min(n))
}

/// The length from which passes are shared: [`PARALLEL_LEN`], or in tests
/// what [`shared_from`] set, so that small grids check the shared passes.
#[cfg(not(test))]
#[inline(always)]
pub(super) fn parallel_len() -> usize {
    PARALLEL_LEN
}

#[cfg(test)]
thread_local! {
    static SHARED_FROM: std::cell::Cell<usize> = const { std::cell::Cell::new(PARALLEL_LEN) };
}

#[cfg(test)]
pub(super) fn parallel_len() -> usize {
    SHARED_FROM.with(|c| c.get())
}

/// Runs `f` with the passes shared from length `len` on (0: always).
#[cfg(test)]
pub(super) fn shared_from<R>(len: usize, f: impl FnOnce() -> R) -> R {
    let old = SHARED_FROM.with(|c| c.replace(len));
    let out = f();
    SHARED_FROM.with(|c| c.set(old));
    out
}

/// Runs `f` compiled for the best vector instructions this CPU offers (AVX2
/// and FMA where present, detected once): the sweeps are plain loops over
/// columns, which the compiler vectorises per instruction set. Element-wise
/// loops give the same values with either width.
#[inline(always)]
pub(super) fn simd<R>(f: impl FnOnce() -> R) -> R {
    pulp::Arch::new().dispatch(f)
}

/// A vector entry CG reads in double precision: its own (f64) or the
/// hierarchy's (f32, widened exactly), so that a product with either gives
/// the same value.
pub(super) trait Wide: Copy + Into<f64> + Sync {}
impl Wide for f64 {}
impl Wide for f32 {}

/// `a . b`, summed in eight interleaved partial sums so that it vectorises
/// (a single running sum is one long chain of dependent additions).
fn dot_serial<T: Wide>(a: &[f64], b: &[T]) -> f64 {
    simd(
        #[inline(always)]
        || {
            let mut acc = [0.0; 8];
            let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
            let tail: f64 = ca
                .remainder()
                .iter()
                .zip(cb.remainder())
                .map(|(&x, &y)| x * y.into())
                .sum();
            for (x, y) in ca.zip(cb) {
                for i in 0..8 {
                    acc[i] += x[i] * y[i].into();
                }
            }
            acc.iter().sum::<f64>() + tail
        },
    )
}

/// The CG step `u += alpha p`, `r -= alpha q`, returning the new `r . r`
/// (one pass instead of two).
fn step_serial(alpha: f64, p: &[f64], q: &[f64], u: &mut [f64], r: &mut [f64]) -> f64 {
    simd(
        #[inline(always)]
        || {
            let mut acc = [0.0; 8];
            let n = p.len().min(q.len()).min(u.len()).min(r.len());
            let (p, q, u, r) = (&p[..n], &q[..n], &mut u[..n], &mut r[..n]);
            let whole = n - n % 8;
            for s in (0..whole).step_by(8) {
                for i in 0..8 {
                    u[s + i] += alpha * p[s + i];
                    let v = r[s + i] - alpha * q[s + i];
                    r[s + i] = v;
                    acc[i] += v * v;
                }
            }
            let mut tail = 0.0;
            for k in whole..n {
                u[k] += alpha * p[k];
                let v = r[k] - alpha * q[k];
                r[k] = v;
                tail += v * v;
            }
            acc.iter().sum::<f64>() + tail
        },
    )
}

/// `a . b` (see [`dot_serial`]), shared between threads on big grids.
pub(super) fn dot<T: Wide>(a: &[f64], b: &[T]) -> f64 {
    if a.len() < parallel_len() {
        return dot_serial(a, b);
    }
    let parts: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(a, b)| dot_serial(a, b))
        .collect();
    parts.iter().sum()
}

/// The CG step (see [`step_serial`]), shared between threads on big grids.
pub(super) fn step(alpha: f64, p: &[f64], q: &[f64], u: &mut [f64], r: &mut [f64]) -> f64 {
    if p.len() < parallel_len() {
        return step_serial(alpha, p, q, u, r);
    }
    let parts: Vec<f64> = u
        .par_chunks_mut(CHUNK)
        .zip(r.par_chunks_mut(CHUNK))
        .zip(p.par_chunks(CHUNK).zip(q.par_chunks(CHUNK)))
        .map(|((u, r), (p, q))| step_serial(alpha, p, q, u, r))
        .collect();
    parts.iter().sum()
}

/// Whether a product made a chunk at a time ([`curvature_streamed`],
/// [`step_streamed`], [`subtract_streamed`]) gives the values of one kept
/// whole ([`dot`], [`step`]): on arrays that long the kept product's passes
/// are cut into the same chunks.
pub(super) fn streams(len: usize) -> bool {
    len >= parallel_len()
}

/// `p . A p` with `A p` made a chunk at a time (`product(start, out)`
/// writes `(A p)[start..start + out.len()]`) and never kept: each chunk's
/// partial sum and their total are [`dot`]'s on the whole product (see
/// [`streams`]).
pub(super) fn curvature_streamed(p: &[f64], product: impl Fn(usize, &mut [f64]) + Sync) -> f64 {
    let parts: Vec<f64> = p
        .par_chunks(CHUNK)
        .enumerate()
        .map_init(
            || vec![0.0; CHUNK],
            |q, (i, p)| {
                let q = &mut q[..p.len()];
                product(i * CHUNK, q);
                dot_serial(p, q)
            },
        )
        .collect();
    parts.iter().sum()
}

/// [`step`] with `q = A p` made a chunk at a time, as in
/// [`curvature_streamed`]: the same values.
pub(super) fn step_streamed(
    alpha: f64,
    p: &[f64],
    product: impl Fn(usize, &mut [f64]) + Sync,
    u: &mut [f64],
    r: &mut [f64],
) -> f64 {
    let parts: Vec<f64> = u
        .par_chunks_mut(CHUNK)
        .zip(r.par_chunks_mut(CHUNK))
        .zip(p.par_chunks(CHUNK))
        .enumerate()
        .map_init(
            || vec![0.0; CHUNK],
            |q, (i, ((u, r), pc))| {
                let q = &mut q[..pc.len()];
                product(i * CHUNK, q);
                step_serial(alpha, pc, q, u, r)
            },
        )
        .collect();
    parts.iter().sum()
}

/// `r -= A x`, the product made a chunk at a time (see
/// [`curvature_streamed`]).
pub(super) fn subtract_streamed(product: impl Fn(usize, &mut [f64]) + Sync, r: &mut [f64]) {
    r.par_chunks_mut(CHUNK).enumerate().for_each_init(
        || vec![0.0; CHUNK],
        |q, (i, r)| {
            let q = &mut q[..r.len()];
            product(i * CHUNK, q);
            for (r, q) in r.iter_mut().zip(q.iter()) {
                *r -= q;
            }
        },
    );
}

/// `p = z + beta p`, shared between threads on big grids.
pub(super) fn direction<T: Wide>(beta: f64, z: &[T], p: &mut [f64]) {
    let body = |z: &[T], p: &mut [f64]| {
        simd(
            #[inline(always)]
            || {
                for (p, &z) in p.iter_mut().zip(z) {
                    *p = z.into() + beta * *p;
                }
            },
        )
    };
    if p.len() < parallel_len() {
        body(z, p);
    } else {
        p.par_chunks_mut(CHUNK)
            .zip(z.par_chunks(CHUNK))
            .for_each(|(p, z)| body(z, p));
    }
}

/// `out = v` in double precision (the preconditioned residual as CG's
/// first search direction), shared between threads on big grids.
pub(super) fn widen<T: Wide>(v: &[T], out: &mut [f64]) {
    convert(v, out, Into::into);
}

/// `out[i] = f(v[i])`, shared between threads on big grids.
fn convert<A: Copy + Sync, B: Send>(v: &[A], out: &mut [B], f: impl Fn(A) -> B + Sync + Copy) {
    debug_assert_eq!(v.len(), out.len());
    let body = |v: &[A], out: &mut [B]| {
        simd(
            #[inline(always)]
            || {
                for (o, &x) in out.iter_mut().zip(v) {
                    *o = f(x);
                }
            },
        )
    };
    if v.len() < parallel_len() {
        body(v, out);
    } else {
        out.par_chunks_mut(CHUNK)
            .zip(v.par_chunks(CHUNK))
            .for_each(|(o, v)| body(v, o));
    }
}
