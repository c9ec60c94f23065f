//! Moving corrections between grids: operator-dependent weights (black box
//! multigrid) and the bilinear restriction and prolongation.

use super::super::SolverError;
use super::super::kernels::CHECKED_BLOCK;
use super::level::{LOCAL, Level, Real, element_stencil, free_mask};

/// Operator-dependent interpolation (Dendy's "black box multigrid"): the
/// weights follow the fine operator, so a correction reaches a fine node only
/// through the elements that conduct to it. Bilinear weights pass a coarse
/// correction straight through a wall of insulating elements (its two sides
/// are one coarse node apart), which is why geometric multigrid stalls on
/// walled-off maps; these weights are 0 across such a wall and reduce to the
/// bilinear ones where the conductivity is uniform.
impl Level {
    /// Node `i`'s 9-point stencil (order `(dc+1)*3 + (dr+1)`), with the
    /// couplings to held nodes left out (they are 0 in every correction).
    #[inline(always)]
    pub(super) fn stencil_at(&self, i: usize) -> [Real; 9] {
        if self.kel.is_empty() {
            return self.stencil_row(i);
        }
        let s = self.stride;
        let (nw, sw, ne, se) = (
            self.kel[i - s - 1] as Real,
            self.kel[i - s] as Real,
            self.kel[i - 1] as Real,
            self.kel[i] as Real,
        );
        let mut st = element_stencil(nw, ne, sw, se);
        for (j, o) in self.offsets().into_iter().enumerate() {
            if j != 4 && self.fixed[(i as isize + o) as usize] {
                st[j] = 0.0;
            }
        }
        st
    }

    /// The interpolation weights [`Level::pw`] from this level's operator.
    /// A node on a coarse node takes its value; a node between two coarse
    /// nodes takes the 1-D weights of its stencil collapsed across the line
    /// joining them; a node between four solves its own stencil's equation
    /// with its neighbours' interpolated values.
    ///
    /// `cancelled` is asked between blocks of columns (16 million nodes take
    /// ~0.2 s).
    pub(super) fn operator_weights(
        &mut self,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        let per_block = (CHECKED_BLOCK / (self.er + 1)).max(1);
        let mut pw = std::mem::take(&mut self.pw);
        for w in pw.iter_mut() {
            w.fill(0.0);
        }
        let free = |lv: &Level, i: usize| !lv.fixed[i] && lv.is_free(i);
        for c in 0..=self.ec {
            if c % per_block == 0 && cancelled() {
                self.pw = pw;
                return Err(SolverError::Cancelled);
            }
            for r in 0..=self.er {
                let i = self.idx(r, c);
                if !free(self, i) {
                    continue;
                }
                match (r % 2, c % 2) {
                    (0, 0) => pw[0][i] = 1.0,
                    (0, _) => {
                        // Between (R, C) and (R, C + 1): collapse the columns.
                        let st = self.stencil_at(i);
                        let mid = st[3] + st[4] + st[5];
                        if mid > 0.0 {
                            pw[0][i] = -(st[0] + st[1] + st[2]) / mid;
                            pw[1][i] = -(st[6] + st[7] + st[8]) / mid;
                        }
                    }
                    (_, 0) => {
                        // Between (R, C) and (R + 1, C): collapse the rows.
                        let st = self.stencil_at(i);
                        let mid = st[1] + st[4] + st[7];
                        if mid > 0.0 {
                            pw[0][i] = -(st[0] + st[3] + st[6]) / mid;
                            pw[2][i] = -(st[2] + st[5] + st[8]) / mid;
                        }
                    }
                    _ => {}
                }
            }
        }
        let s = self.stride;
        for c in (1..=self.ec).step_by(2) {
            if c % (2 * per_block) == 1 && cancelled() {
                self.pw = pw;
                return Err(SolverError::Cancelled);
            }
            for r in (1..=self.er).step_by(2) {
                let i = self.idx(r, c);
                if !free(self, i) {
                    continue;
                }
                let st = self.stencil_at(i);
                if st[4] <= 0.0 {
                    continue;
                }
                // Neighbours above, below (edge nodes between two coarse
                // nodes of a row), left and right (of a column).
                let (n, so, w, e) = (i - 1, i + 1, i - s, i + s);
                let inv = -1.0 / st[4];
                pw[0][i] = inv * (st[0] + st[3] * pw[0][n] + st[1] * pw[0][w]);
                pw[1][i] = inv * (st[6] + st[3] * pw[1][n] + st[7] * pw[0][e]);
                pw[2][i] = inv * (st[2] + st[5] * pw[0][so] + st[1] * pw[2][w]);
                pw[3][i] = inv * (st[8] + st[5] * pw[1][so] + st[7] * pw[2][e]);
            }
        }
        self.pw = pw;
        Ok(())
    }

    /// The piece of `P` for fine element `(fr, fc)` inside coarse element
    /// `(cr, cc)`: `p[a][I]`, the weight of coarse-element node `I` in the
    /// fine element's node `a` (both in [`LOCAL`] order).
    #[inline(always)]
    pub(super) fn child_p(
        &self,
        (fr, fc): (usize, usize),
        (cr, cc): (usize, usize),
    ) -> [[Real; 4]; 4] {
        // LOCAL index of (row, column) in {0, 1}^2.
        const AT: [[usize; 2]; 2] = [[0, 1], [3, 2]];
        let mut p = [[0.0; 4]; 4];
        for (a, &(dr, dc)) in LOCAL.iter().enumerate() {
            let (nr, nc) = (fr + dr, fc + dc);
            let i = self.idx(nr, nc);
            let (br, bc) = (nr / 2 - cr, nc / 2 - cc);
            for (q, w) in self.pw.iter().enumerate() {
                let (lr, lc) = (br + q / 2, bc + q % 2);
                if w[i] != 0.0 && lr < 2 && lc < 2 {
                    p[a][AT[lr][lc]] = w[i];
                }
            }
        }
        p
    }
}

/// `P^T` with operator-dependent weights: `b_c(R, C)` sums the fine residuals
/// of the 3x3 nodes around `(2R, 2C)`, each by its weight towards `(R, C)`.
/// Column by column, as the bilinear [`restrict`]: the three fine columns'
/// weighted residuals towards their parent row above (`up`) and below
/// (`down`) are summed first (vectorisable passes; a node on a coarse row has
/// no weight below), then gathered per coarse row.
pub(super) fn restrict_operator(fine: &Level, coarse: &mut Level) {
    let fs = fine.stride;
    let mut b = std::mem::take(&mut coarse.b);
    let inv_diag = &coarse.inv_diag;
    let at = |cc: usize| coarse.idx(0, cc);
    coarse.each_column(
        &mut b,
        || (vec![0.0 as Real; fs], vec![0.0 as Real; fs]),
        #[inline(always)]
        |(up, down): &mut (Vec<Real>, Vec<Real>), cc, b| {
            // Fine column 2cc - 1 is padded column 2cc: it sees (R, C) as its
            // right-hand parent (weights 1 and 3), the other two as their
            // left-hand one (weights 0 and 2).
            let col = |dc: usize| 2 * cc * fs + dc * fs..(2 * cc + dc + 1) * fs;
            let (r0, r1, r2) = (&fine.r[col(0)], &fine.r[col(1)], &fine.r[col(2)]);
            let w = |q: usize, dc: usize| &fine.pw[q][col(dc)];
            let (u0, u1, u2) = (w(1, 0), w(0, 1), w(0, 2));
            let (d0, d1, d2) = (w(3, 0), w(2, 1), w(2, 2));
            for k in 0..fs {
                up[k] = u0[k] * r0[k] + u1[k] * r1[k] + u2[k] * r2[k];
                down[k] = d0[k] * r0[k] + d1[k] * r1[k] + d2[k] * r2[k];
            }
            let cs = at(cc);
            let inv_diag = &inv_diag[cs..cs + b.len()];
            // Fine row 2R - 1 is padded row 2R: its weight below is towards
            // (R, C); rows 2R and 2R + 1 (padded 2R + 1, 2R + 2) weigh
            // towards it from below.
            for (cr, (b, &d)) in b.iter_mut().zip(inv_diag).enumerate() {
                *b = (down[2 * cr] + up[2 * cr + 1] + up[2 * cr + 2]) * free_mask(d);
            }
        },
    );
    coarse.b = b;
}

/// `P` with operator-dependent weights, added to the fine solution: a node
/// on a coarse column has weights towards that column only (0 and 2), and a
/// node on a coarse row towards that row only (0 and 1), so each column
/// reads the weights it has, two fine rows (one coarse row) a step.
pub(super) fn prolong_operator(coarse: &Level, fine: &mut Level) {
    let mut x = std::mem::take(&mut fine.x);
    let [w0, w1, w2, w3] = &fine.pw;
    let nc = coarse.er + 2;
    let at = |c: usize| fine.idx(0, c);
    fine.each_column(
        &mut x,
        || (),
        #[inline(always)]
        |_, c, x| {
            let s = at(c);
            let n = x.len();
            let a = &coarse.x[coarse.idx(0, c / 2)..][..nc];
            let (w0, w2) = (&w0[s..s + n], &w2[s..s + n]);
            let pairs = n / 2;
            if c % 2 == 0 {
                for k in 0..pairs {
                    x[2 * k] += w0[2 * k] * a[k];
                    x[2 * k + 1] += w0[2 * k + 1] * a[k] + w2[2 * k + 1] * a[k + 1];
                }
                if n % 2 == 1 {
                    x[n - 1] += w0[n - 1] * a[pairs];
                }
            } else {
                let b = &coarse.x[coarse.idx(0, c / 2 + 1)..][..nc];
                let (w1, w3) = (&w1[s..s + n], &w3[s..s + n]);
                for k in 0..pairs {
                    x[2 * k] += w0[2 * k] * a[k] + w1[2 * k] * b[k];
                    x[2 * k + 1] += w0[2 * k + 1] * a[k]
                        + w1[2 * k + 1] * b[k]
                        + w2[2 * k + 1] * a[k + 1]
                        + w3[2 * k + 1] * b[k + 1];
                }
                if n % 2 == 1 {
                    x[n - 1] += w0[n - 1] * a[pairs] + w1[n - 1] * b[pairs];
                }
            }
        },
    );
    fine.x = x;
}

/// The restriction (`P^T`): `b_c(R, C)` = the fine residuals of the 3x3 nodes
/// around `(2R, 2C)`, weights 1/2 and 1 each way; the three fine columns are
/// combined first (a vectorisable pass), then the rows. Ghost residuals are 0.
pub(super) fn restrict(fine: &Level, coarse: &mut Level) {
    let fs = fine.stride;
    let mut b = std::mem::take(&mut coarse.b);
    let inv_diag = &coarse.inv_diag;
    let at = |cc: usize| coarse.idx(0, cc);
    coarse.each_column(
        &mut b,
        || vec![0.0; fs],
        #[inline(always)]
        |t: &mut Vec<Real>, cc, b| {
            // Fine column 2cc - 1 is padded column 2cc.
            let o = 2 * cc * fs;
            let (left, mid, right) = (
                &fine.r[o..o + fs],
                &fine.r[o + fs..o + 2 * fs],
                &fine.r[o + 2 * fs..o + 3 * fs],
            );
            for i in 0..fs {
                t[i] = 0.5 * (left[i] + right[i]) + mid[i];
            }
            let cs = at(cc);
            let inv_diag = &inv_diag[cs..cs + b.len()];
            // Fine row 2R - 1 is padded row 2R.
            for (cr, (b, &d)) in b.iter_mut().zip(inv_diag).enumerate() {
                *b = (0.5 * (t[2 * cr] + t[2 * cr + 2]) + t[2 * cr + 1]) * free_mask(d);
            }
        },
    );
    coarse.b = b;
}

/// The bilinear prolongation (`P`), added to the fine solution: the coarse
/// column (or the mean of two) first, then along the fine column.
pub(super) fn prolong_add(coarse: &Level, fine: &mut Level) {
    let nc = coarse.er + 1;
    let mut x = std::mem::take(&mut fine.x);
    let inv_diag = &fine.inv_diag;
    let at = |c: usize| fine.idx(0, c);
    fine.each_column(
        &mut x,
        || vec![0.0; nc],
        #[inline(always)]
        |t: &mut Vec<Real>, c, x| {
            let s0 = coarse.idx(0, c / 2);
            if c % 2 == 0 {
                t[..nc].copy_from_slice(&coarse.x[s0..s0 + nc]);
            } else {
                let s1 = coarse.idx(0, c / 2 + 1);
                let (x0, x1) = (&coarse.x[s0..s0 + nc], &coarse.x[s1..s1 + nc]);
                for k in 0..nc {
                    t[k] = 0.5 * (x0[k] + x1[k]);
                }
            }
            let fsr = at(c);
            let inv_diag = &inv_diag[fsr..fsr + x.len()];
            for r in 0..x.len() {
                let e = if r % 2 == 0 {
                    t[r / 2]
                } else {
                    0.5 * (t[r / 2] + t[r / 2 + 1])
                };
                x[r] += e * free_mask(inv_diag[r]);
            }
        },
    );
    fine.x = x;
}
