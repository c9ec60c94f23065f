//! Vectorised passes over whole arrays: the instruction-set dispatch, dot
//! products and the CG step.

/// Runs `f` compiled for the best vector instructions this CPU offers (AVX2
/// and FMA where present, detected once): the sweeps are plain loops over
/// columns, which the compiler vectorises per instruction set. Element-wise
/// loops give the same values with either width.
#[inline(always)]
pub(super) fn simd<R>(f: impl FnOnce() -> R) -> R {
    pulp::Arch::new().dispatch(f)
}

/// `a . b`, summed in eight interleaved partial sums so that it vectorises
/// (a single running sum is one long chain of dependent additions).
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    simd(
        #[inline(always)]
        || {
            let mut acc = [0.0; 8];
            let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
            let tail: f64 = ca
                .remainder()
                .iter()
                .zip(cb.remainder())
                .map(|(x, y)| x * y)
                .sum();
            for (x, y) in ca.zip(cb) {
                for i in 0..8 {
                    acc[i] += x[i] * y[i];
                }
            }
            acc.iter().sum::<f64>() + tail
        },
    )
}

/// The CG step `u += alpha p`, `r -= alpha q`, returning the new `r . r`
/// (one pass instead of two).
pub(super) fn step(alpha: f64, p: &[f64], q: &[f64], u: &mut [f64], r: &mut [f64]) -> f64 {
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
