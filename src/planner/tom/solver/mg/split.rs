//! Gauss-Seidel sweeps on big grids, shared by two threads: the columns are
//! cut in two halves, each swept in order by its own thread, and each half
//! reads the other's column at the cut as it was before the sweep (hybrid
//! Gauss-Seidel). Forward and backward sweeps cut at the same column, so the
//! smoother stays symmetric, `(D + L') D^-1 (D + L'^T)` with `L'` the lower
//! couplings less those across the cut, and CG may still use it.
//!
//! A sweep is bound by memory traffic, not arithmetic, and the one column
//! the halves share costs no more than a copy. On the grids that use it
//! ([`Level::parallel`], 2040x2040 and up among the study's refinements) CG
//! takes the same number of iterations as with the one-thread sweep.

use super::super::kernels::simd;
use super::level::{Elements, Level, PAD_LO, Real, Window, free_mask, ke, sweep_column};

/// Which sweep.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Sweep {
    /// Forward from `x = 0` (the first of a cycle).
    FromZero,
    /// Backward from the current `x` (the last of a cycle).
    Backward,
}

impl Level {
    /// The first interior column of the second half of a split sweep.
    pub(super) fn cut(&self) -> usize {
        self.ec.div_ceil(2)
    }

    /// [`Level::gauss_seidel_from_zero`] with the columns shared between two
    /// threads.
    pub(super) fn sweep_split_from_zero(&mut self) {
        self.sweep_split(Sweep::FromZero);
    }

    /// The backward [`Level::gauss_seidel`] with the columns shared between
    /// two threads.
    pub(super) fn sweep_split_backward(&mut self) {
        self.sweep_split(Sweep::Backward);
    }

    /// A sweep with the columns shared between two threads (see the module).
    fn sweep_split(&mut self, sweep: Sweep) {
        let st = self.stride;
        let m = self.cut();
        let pcm = m + PAD_LO;
        let mut x = std::mem::take(&mut self.x);
        // The two columns at the cut, as they are before the sweep (from
        // zero: 0, whatever `x` holds).
        let before_cut = if sweep == Sweep::FromZero {
            vec![0.0; st]
        } else {
            x[(pcm - 1) * st..pcm * st].to_vec()
        };
        let at_cut = x[pcm * st..(pcm + 1) * st].to_vec();
        let (first, second) = x.split_at_mut(pcm * st);
        let this = &*self;
        rayon::join(
            || this.sweep_half(sweep, first, 0, 0..m, None, Some(&at_cut)),
            || this.sweep_half(sweep, second, pcm, m..this.ec + 1, Some(&before_cut), None),
        );
        self.x = x;
    }

    /// One half of a split sweep over interior columns `cols`; `x` holds the
    /// padded columns from `base` on, and the neighbour columns outside it
    /// are `left` and `right` (each a whole padded column).
    fn sweep_half(
        &self,
        sweep: Sweep,
        x: &mut [Real],
        base: usize,
        cols: std::ops::Range<usize>,
        left: Option<&[Real]>,
        right: Option<&[Real]>,
    ) {
        let (st, n) = (self.stride, self.er + 1);
        let mut side = vec![0.0; n];
        let mut coupling = vec![0.0; n];
        let mut pb = vec![0.0; n];
        let mut pm = vec![0.0; n];
        let forward = sweep == Sweep::FromZero;
        let order: Vec<usize> = if forward {
            cols.collect()
        } else {
            cols.rev().collect()
        };
        simd(
            #[inline(always)]
            || {
                for c in order {
                    let pc = c + PAD_LO;
                    let at = (pc - base) * st;
                    let (before, rest) = x.split_at_mut(at);
                    let (mid, after) = rest.split_at_mut(st);
                    let l: &[Real] = match left {
                        Some(l) if pc == base => l,
                        _ => &before[at - st..],
                    };
                    let r: &[Real] = match right {
                        Some(r) if after.is_empty() => r,
                        _ => &after[..st],
                    };
                    let s = pc * st + PAD_LO;
                    {
                        let w = Window::of_columns(l, mid, r, n);
                        if self.kel.is_empty() {
                            self.stored_column(sweep, &w, s, &mut side, &mut coupling);
                        } else {
                            self.elementwise_column(sweep, &w, s, &mut side, &mut coupling);
                        }
                    }
                    sweep_column(
                        forward,
                        &side,
                        &coupling,
                        &mut pb,
                        &mut pm,
                        &mut mid[PAD_LO - 1..PAD_LO + n + 1],
                    );
                }
            },
        );
    }

    /// A column's `side` and `coupling` (see [`sweep_column`]) from the
    /// stored stencil.
    /// (`s`: the column's first interior padded index.)
    #[inline(always)]
    fn stored_column(
        &self,
        sweep: Sweep,
        w: &Window<'_>,
        s: usize,
        side: &mut [Real],
        coupling: &mut [Real],
    ) {
        let n = side.len();
        let (b, inv) = (&self.b[s..s + n], &self.inv_diag[s..s + n]);
        let a = self.stencil_slices(s, n);
        match sweep {
            Sweep::FromZero => {
                for k in 0..n {
                    side[k] = (b[k] - (a[0][k] * w.l0[k] + a[1][k] * w.l1[k] + a[2][k] * w.l2[k]))
                        * inv[k];
                }
                for k in 0..n {
                    coupling[k] = a[3][k] * inv[k];
                }
            }
            Sweep::Backward => {
                for k in 0..n {
                    side[k] = (b[k]
                        - (a[0][k] * w.l0[k]
                            + a[1][k] * w.l1[k]
                            + a[2][k] * w.l2[k]
                            + a[3][k] * w.c0[k]
                            + a[6][k] * w.r0[k]
                            + a[7][k] * w.r1[k]
                            + a[8][k] * w.r2[k]))
                        * inv[k];
                }
                for k in 0..n {
                    coupling[k] = a[5][k] * inv[k];
                }
            }
        }
    }

    /// After a split forward sweep from zero, `r = -U x` ([`Level::residual_after_forward`])
    /// misses, at the first column of the second half, the coupling to the
    /// column before the cut (read as 0 by the sweep, updated since): `r`
    /// gets it here.
    pub(super) fn residual_at_cut(&self, r: &mut [Real]) {
        let (st, n) = (self.stride, self.er + 1);
        let s = (self.cut() + PAD_LO) * st + PAD_LO;
        let w = Window::new(&self.x, s, n, st);
        let (l0, l1, l2) = (w.l0, w.l1, w.l2);
        let r = &mut r[s..s + n];
        if self.kel.is_empty() {
            let a = self.stencil_slices(s, n);
            let (a0, a1, a2) = (a[0], a[1], a[2]);
            let inv = &self.inv_diag[s..s + n];
            for k in 0..n {
                r[k] -= (a0[k] * l0[k] + a1[k] * l1[k] + a2[k] * l2[k]) * free_mask(inv[k]);
            }
        } else {
            let (h, g) = (ke(0, 1), ke(0, 2));
            let e = Elements::new(&self.kel, s, n, st);
            let inv_diag = &self.inv_diag[s..s + n];
            for k in 0..n {
                let (nw, sw) = (e.nw[k] as Real, e.sw[k] as Real);
                r[k] -= (g * (nw * l0[k] + sw * l2[k]) + h * (nw + sw) * l1[k])
                    * free_mask(inv_diag[k]);
            }
        }
    }

    /// A column's `side` and `coupling` from the element conductivities.
    #[inline(always)]
    fn elementwise_column(
        &self,
        sweep: Sweep,
        w: &Window<'_>,
        s: usize,
        side: &mut [Real],
        coupling: &mut [Real],
    ) {
        let (h, g) = (ke(0, 1), ke(0, 2));
        let n = side.len();
        let (b, inv) = (&self.b_wide[s..s + n], &self.inv_diag[s..s + n]);
        let e = Elements::new(&self.kel, s, n, self.stride);
        match sweep {
            Sweep::FromZero => {
                for k in 0..n {
                    let (nw, sw, ne) = (e.nw[k] as Real, e.sw[k] as Real, e.ne[k] as Real);
                    let left = g * (nw * w.l0[k] + sw * w.l2[k]) + h * (nw + sw) * w.l1[k];
                    side[k] = (b[k] as Real - left) * inv[k];
                    coupling[k] = h * (nw + ne) * inv[k];
                }
            }
            Sweep::Backward => {
                for k in 0..n {
                    let (t, up, down, _) = e.couplings(w, k);
                    side[k] = (b[k] as Real - (t + up * w.c0[k])) * inv[k];
                    coupling[k] = down * inv[k];
                }
            }
        }
    }
}
