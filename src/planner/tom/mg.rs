//! Multigrid-preconditioned conjugate gradients for TOM's heat-conduction system.
//!
//! Geometric coarsening by 2 of the element grid, bilinear prolongation `P`, and
//! Galerkin coarse operators `P^T A P` built element by element: a fine element
//! lies inside one coarse element, so each coarse element's 4x4 matrix is the sum
//! of its (up to) four children's matrices transformed by the child's fixed 4x4
//! piece of `P`. The coarse operators therefore carry the SIMP floor, insulating
//! (inactive) elements and the held nodes exactly, which rediscretisation would
//! not. Every level is a 9-point stencil on a padded node grid (the finest one
//! built on the fly from its element conductivities, which halves the memory
//! traffic of its passes: 240x240 seed 0.89 -> 0.60 s CPU), smoothed by one
//! forward Gauss-Seidel sweep before and one backward sweep after the coarse
//! correction (a symmetric V-cycle, so CG may use it); the coarsest grid is
//! solved by a dense Cholesky factor. A V-cycle starts each level from 0, so
//! its forward sweep reads only what it has already updated and the residual
//! after it is `-U x` (the couplings to later nodes): 4 of the 9 stencil terms.
//! Only conductivities change between TOM iterations, so level 1's element
//! matrices are sums of per-child `P^T KE P` made once per leg, scaled by the
//! children's conductivities.
//!
//! Node numbering as [`super::fe::System`]: column-major, `node(r, c) = c*(rows+1) + r`;
//! elements row-major. Held nodes are 0 on input and output.

use super::fe::KE;

/// Low-side ghost layers of every padded grid (one), high side two (so the
/// restriction's 3x3 gather never leaves the array for odd sizes).
const PAD_LO: usize = 1;
const PAD_HI: usize = 2;

/// Local node positions (dr, dc) of an element's nodes TL, TR, BR, BL.
const LOCAL: [(usize, usize); 4] = [(0, 0), (0, 1), (1, 1), (1, 0)];

/// One grid of the hierarchy.
struct Level {
    /// Element rows and columns.
    er: usize,
    ec: usize,
    /// Padded node-grid stride (rows of nodes plus ghosts).
    stride: usize,
    /// The 9-point stencil, one array per entry `(dc+1)*3 + (dr+1)` over the
    /// padded nodes (for the sweeps), and the inverse diagonal (0 at held
    /// nodes, which so stay 0).
    soa: [Vec<f64>; 9],
    inv_diag: Vec<f64>,
    /// The couplings along a column scaled by the inverse diagonal (up: entry 3,
    /// down: entry 5), so the sweeps' sequential part is one multiply-add a node.
    up_scaled: Vec<f64>,
    down_scaled: Vec<f64>,
    /// 1 at free nodes, 0 at held nodes and ghosts.
    free: Vec<f64>,
    /// One column's worth of scratch for the sweeps and the transfers.
    tmp: Vec<f64>,
    /// Two more for the sweeps' two-node steps.
    pair_b: Vec<f64>,
    pair_m: Vec<f64>,
    /// Element-wise sweeps: one column's coupling to the node just updated,
    /// scaled by the inverse diagonal.
    coupling: Vec<f64>,
    /// Nodes held at 0 (and ghosts).
    fixed: Vec<bool>,
    /// Element matrices (row-major elements, 4x4 row-major), levels >= 1.
    elem: Vec<[f64; 16]>,
    /// The finest level of a hierarchy: each element's conductivity, stored at
    /// its top-left node's padded index (0 for ghosts and insulating elements).
    /// Its sweeps build the 9-point stencil from these on the fly, reading one
    /// array where the stored stencil needs nine: the passes are bound by memory
    /// traffic, not arithmetic. Empty on coarse levels (their Galerkin stencils
    /// are no longer element-wise `k KE`), which use `a`/`soa`.
    kel: Vec<f64>,
    /// Operator-dependent interpolation only: each node's weights towards
    /// the (up to) four coarse nodes around it, `(R, C)`, `(R, C + 1)`,
    /// `(R + 1, C)`, `(R + 1, C + 1)` with `R = r / 2`, `C = c / 2`; 0 at
    /// held nodes and ghosts. Empty on the coarsest level and with bilinear
    /// interpolation.
    pw: [Vec<f64>; 4],
    /// Solution, right-hand side and residual of this level's correction.
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
}

impl Level {
    /// A level with a stored stencil, or (`elementwise`) one that keeps only
    /// element conductivities (see [`Level::kel`]).
    fn new(er: usize, ec: usize, elementwise: bool) -> Level {
        let stride = er + 1 + PAD_LO + PAD_HI;
        let len = stride * (ec + 1 + PAD_LO + PAD_HI);
        let stored = if elementwise { 0 } else { len };
        Level {
            er,
            ec,
            stride,
            soa: std::array::from_fn(|_| vec![0.0; stored]),
            kel: if elementwise {
                vec![0.0; len]
            } else {
                Vec::new()
            },
            inv_diag: vec![0.0; len],
            up_scaled: vec![0.0; stored],
            down_scaled: vec![0.0; stored],
            free: vec![0.0; len],
            tmp: vec![0.0; stride.max(er + 2)],
            pair_b: vec![0.0; stride],
            pair_m: vec![0.0; stride],
            coupling: vec![0.0; stride],
            fixed: vec![true; len],
            elem: Vec::new(),
            pw: std::array::from_fn(|_| Vec::new()),
            x: vec![0.0; len],
            b: vec![0.0; len],
            r: vec![0.0; len],
        }
    }

    /// Padded index of node (r, c).
    #[inline(always)]
    fn idx(&self, r: usize, c: usize) -> usize {
        (c + PAD_LO) * self.stride + r + PAD_LO
    }

    /// Stencil offsets in the padded array, in stencil order.
    fn offsets(&self) -> [isize; 9] {
        let s = self.stride as isize;
        std::array::from_fn(|j| (j as isize / 3 - 1) * s + (j as isize % 3 - 1))
    }

    /// Interior (non-ghost) padded indices, column by column.
    fn columns(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        (0..=self.ec).map(move |c| {
            let s = self.idx(0, c);
            s..s + self.er + 1
        })
    }

    /// The stencil from the element matrices (levels >= 1), gathered node by
    /// node from the (up to) four elements around it straight into the
    /// per-entry arrays; nodes no element couples become held nodes with an
    /// identity row.
    fn stencil_from_elements(&mut self) {
        simd(
            #[inline(always)]
            || self.stencil_from_elements_body(),
        );
        self.finish();
    }

    #[inline(always)]
    fn stencil_from_elements_body(&mut self) {
        // The elements around a node: (element row, column offset, the node's
        // local index in it).
        const AROUND: [(usize, usize, usize); 4] = [(0, 0, 2), (0, 1, 3), (1, 0, 1), (1, 1, 0)];
        for c in 0..=self.ec {
            for r in 0..=self.er {
                let mut st = [0.0; 9];
                for &(pr, pc, i) in &AROUND {
                    // Element (r - 1 + pr, c - 1 + pc), if inside the grid.
                    let (er, ec) = ((r + pr).wrapping_sub(1), (c + pc).wrapping_sub(1));
                    if er >= self.er || ec >= self.ec {
                        continue;
                    }
                    let m = &self.elem[er * self.ec + ec];
                    for (j, &(rj, cj)) in LOCAL.iter().enumerate() {
                        // Offset of local node j from this node: (pr - 1 + rj, pc - 1 + cj).
                        st[(pc + cj) * 3 + (pr + rj)] += m[i * 4 + j];
                    }
                }
                let node = self.idx(r, c);
                let free = st[4] > 0.0;
                if !free {
                    st = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
                }
                self.fixed[node] = !free;
                for (soa, &v) in self.soa.iter_mut().zip(&st) {
                    soa[node] = v;
                }
            }
        }
    }

    /// The inverse diagonal, the scaled column couplings and the free mask
    /// from the stencil.
    fn finish(&mut self) {
        for i in 0..self.inv_diag.len() {
            self.inv_diag[i] = if self.fixed[i] {
                0.0
            } else {
                1.0 / self.soa[4][i]
            };
            self.up_scaled[i] = self.soa[3][i] * self.inv_diag[i];
            self.down_scaled[i] = self.soa[5][i] * self.inv_diag[i];
            self.free[i] = if self.fixed[i] { 0.0 } else { 1.0 };
        }
    }

    /// The padded index range of column `c` (interior rows only).
    #[inline(always)]
    fn col_range(&self, c: usize) -> std::ops::Range<usize> {
        let s = self.idx(0, c);
        s..s + self.er + 1
    }

    /// y = A x over the interior (held rows give x there, which is 0).
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        if self.kel.is_empty() {
            simd(
                #[inline(always)]
                || self.apply_body(x, y),
            );
        } else {
            simd(
                #[inline(always)]
                || self.apply_elementwise_body(x, y),
            );
        }
    }

    #[inline(always)]
    fn apply_body(&self, x: &[f64], y: &mut [f64]) {
        let a = &self.soa;
        for c in 0..=self.ec {
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            let w = Window::new(x, s, n, self.stride);
            let y = &mut y[s..s + n];
            let a: [&[f64]; 9] = std::array::from_fn(|j| &a[j][s..s + n]);
            for k in 0..n {
                y[k] = a[0][k] * w.l0[k]
                    + a[1][k] * w.l1[k]
                    + a[2][k] * w.l2[k]
                    + a[3][k] * w.c0[k]
                    + a[4][k] * w.c1[k]
                    + a[5][k] * w.c2[k]
                    + a[6][k] * w.r0[k]
                    + a[7][k] * w.r1[k]
                    + a[8][k] * w.r2[k];
            }
        }
    }

    /// `apply` from the element conductivities: y = A x, 0 at held nodes
    /// (whose x is 0, so no coupling to them needs zeroing).
    #[inline(always)]
    fn apply_elementwise_body(&self, x: &[f64], y: &mut [f64]) {
        for c in 0..=self.ec {
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            let w = Window::new(x, s, n, self.stride);
            let e = Elements::new(&self.kel, s, n, self.stride);
            let free = &self.free[s..s + n];
            let y = &mut y[s..s + n];
            for k in 0..n {
                let (t, up, down, diag) = e.couplings(&w, k);
                y[k] = (t + up * w.c0[k] + down * w.c2[k] + diag * w.c1[k]) * free[k];
            }
        }
    }

    /// One Gauss-Seidel sweep on `a x = b`, forward or backward (column by
    /// column, down or up each column). Everything but the coupling to the node
    /// just updated (above going down, below going up) is summed first over the
    /// whole column and scaled by the inverse diagonal (vectorisable); the
    /// sequential part is one multiply-add per two nodes.
    fn gauss_seidel(&mut self, forward: bool) {
        if self.kel.is_empty() {
            simd(
                #[inline(always)]
                || self.gauss_seidel_body(forward),
            );
        } else {
            simd(
                #[inline(always)]
                || self.gauss_seidel_elementwise_body(forward),
            );
        }
    }

    #[inline(always)]
    fn gauss_seidel_body(&mut self, forward: bool) {
        let a = &self.soa;
        let mut side = std::mem::take(&mut self.tmp);
        for cc in 0..=self.ec {
            let c = if forward { cc } else { self.ec - cc };
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            {
                let w = Window::new(&self.x, s, n, self.stride);
                let a: [&[f64]; 9] = std::array::from_fn(|j| &a[j][s..s + n]);
                let (b, inv) = (&self.b[s..s + n], &self.inv_diag[s..s + n]);
                let side = &mut side[..n];
                // The old value of the node not yet updated in this column.
                let (a_old, x_old) = if forward { (a[5], w.c2) } else { (a[3], w.c0) };
                for k in 0..n {
                    side[k] = (b[k]
                        - (a[0][k] * w.l0[k]
                            + a[1][k] * w.l1[k]
                            + a[2][k] * w.l2[k]
                            + a_old[k] * x_old[k]
                            + a[6][k] * w.r0[k]
                            + a[7][k] * w.r1[k]
                            + a[8][k] * w.r2[k]))
                        * inv[k];
                }
            }
            let coupling = if forward {
                &self.up_scaled[s..s + n]
            } else {
                &self.down_scaled[s..s + n]
            };
            sweep_column(
                forward,
                &side[..n],
                coupling,
                &mut self.pair_b[..n],
                &mut self.pair_m[..n],
                &mut self.x[s - 1..s + n + 1],
            );
        }
        self.tmp = side;
    }

    /// `gauss_seidel` from the element conductivities.
    #[inline(always)]
    fn gauss_seidel_elementwise_body(&mut self, forward: bool) {
        let mut side = std::mem::take(&mut self.tmp);
        let mut coupling = std::mem::take(&mut self.coupling);
        for cc in 0..=self.ec {
            let c = if forward { cc } else { self.ec - cc };
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            {
                let w = Window::new(&self.x, s, n, self.stride);
                let e = Elements::new(&self.kel, s, n, self.stride);
                let (b, inv) = (&self.b[s..s + n], &self.inv_diag[s..s + n]);
                let (side, coupling) = (&mut side[..n], &mut coupling[..n]);
                for k in 0..n {
                    let (t, up, down, _) = e.couplings(&w, k);
                    // The old value of the node not yet updated in this column.
                    let (old, new) = if forward {
                        (down * w.c2[k], up)
                    } else {
                        (up * w.c0[k], down)
                    };
                    side[k] = (b[k] - (t + old)) * inv[k];
                    coupling[k] = new * inv[k];
                }
            }
            sweep_column(
                forward,
                &side[..n],
                &coupling[..n],
                &mut self.pair_b[..n],
                &mut self.pair_m[..n],
                &mut self.x[s - 1..s + n + 1],
            );
        }
        self.tmp = side;
        self.coupling = coupling;
    }

    /// The first (forward) Gauss-Seidel sweep of a V-cycle, from `x = 0`:
    /// the nodes after the one being updated (below it, and the column to
    /// the right) are still 0, so only the column to the left and the node
    /// just above are read, and `x` needs no clearing first (every interior
    /// node is written; ghosts stay 0).
    fn gauss_seidel_from_zero(&mut self) {
        if self.kel.is_empty() {
            simd(
                #[inline(always)]
                || self.gauss_seidel_from_zero_body(),
            );
        } else {
            simd(
                #[inline(always)]
                || self.gauss_seidel_from_zero_elementwise_body(),
            );
        }
    }

    #[inline(always)]
    fn gauss_seidel_from_zero_body(&mut self) {
        let a = &self.soa;
        let mut side = std::mem::take(&mut self.tmp);
        for c in 0..=self.ec {
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            {
                let x = &self.x;
                let (l0, l1, l2) = (
                    &x[s - self.stride - 1..s - self.stride - 1 + n],
                    &x[s - self.stride..s - self.stride + n],
                    &x[s - self.stride + 1..s - self.stride + 1 + n],
                );
                let (a0, a1, a2) = (&a[0][s..s + n], &a[1][s..s + n], &a[2][s..s + n]);
                let (b, inv) = (&self.b[s..s + n], &self.inv_diag[s..s + n]);
                let side = &mut side[..n];
                for k in 0..n {
                    side[k] = (b[k] - (a0[k] * l0[k] + a1[k] * l1[k] + a2[k] * l2[k])) * inv[k];
                }
            }
            sweep_column(
                true,
                &side[..n],
                &self.up_scaled[s..s + n],
                &mut self.pair_b[..n],
                &mut self.pair_m[..n],
                &mut self.x[s - 1..s + n + 1],
            );
        }
        self.tmp = side;
    }

    #[inline(always)]
    fn gauss_seidel_from_zero_elementwise_body(&mut self) {
        let (d, h, g) = (KE[0][0], KE[0][1], KE[0][2]);
        let _ = d;
        let mut side = std::mem::take(&mut self.tmp);
        let mut coupling = std::mem::take(&mut self.coupling);
        for c in 0..=self.ec {
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            {
                let x = &self.x;
                let st = self.stride;
                let (l0, l1, l2) = (
                    &x[s - st - 1..s - st - 1 + n],
                    &x[s - st..s - st + n],
                    &x[s - st + 1..s - st + 1 + n],
                );
                let e = Elements::new(&self.kel, s, n, st);
                let (b, inv) = (&self.b[s..s + n], &self.inv_diag[s..s + n]);
                let (side, coupling) = (&mut side[..n], &mut coupling[..n]);
                for k in 0..n {
                    let (nw, sw, ne) = (e.nw[k], e.sw[k], e.ne[k]);
                    let left = g * (nw * l0[k] + sw * l2[k]) + h * (nw + sw) * l1[k];
                    side[k] = (b[k] - left) * inv[k];
                    coupling[k] = h * (nw + ne) * inv[k];
                }
            }
            sweep_column(
                true,
                &side[..n],
                &coupling[..n],
                &mut self.pair_b[..n],
                &mut self.pair_m[..n],
                &mut self.x[s - 1..s + n + 1],
            );
        }
        self.tmp = side;
        self.coupling = coupling;
    }

    /// `r = b - A x` right after [`Level::gauss_seidel_from_zero`]: that sweep
    /// left `(D + L) x = b` (L: the couplings to the nodes updated before), so
    /// `r = -U x`, the couplings to the node below and the column to the
    /// right only (0 at held nodes).
    fn residual_after_forward(&self, r: &mut [f64]) {
        if self.kel.is_empty() {
            simd(
                #[inline(always)]
                || self.residual_after_forward_body(r),
            );
        } else {
            simd(
                #[inline(always)]
                || self.residual_after_forward_elementwise_body(r),
            );
        }
    }

    #[inline(always)]
    fn residual_after_forward_body(&self, r: &mut [f64]) {
        let a = &self.soa;
        let st = self.stride;
        for c in 0..=self.ec {
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            let x = &self.x;
            let (c2, r0, r1, r2) = (
                &x[s + 1..s + 1 + n],
                &x[s + st - 1..s + st - 1 + n],
                &x[s + st..s + st + n],
                &x[s + st + 1..s + st + 1 + n],
            );
            let (a5, a6, a7, a8) = (
                &a[5][s..s + n],
                &a[6][s..s + n],
                &a[7][s..s + n],
                &a[8][s..s + n],
            );
            let r = &mut r[s..s + n];
            for k in 0..n {
                r[k] = -(a5[k] * c2[k] + a6[k] * r0[k] + a7[k] * r1[k] + a8[k] * r2[k]);
            }
        }
    }

    #[inline(always)]
    fn residual_after_forward_elementwise_body(&self, r: &mut [f64]) {
        let (h, g) = (KE[0][1], KE[0][2]);
        let st = self.stride;
        for c in 0..=self.ec {
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            let x = &self.x;
            let (c2, r0, r1, r2) = (
                &x[s + 1..s + 1 + n],
                &x[s + st - 1..s + st - 1 + n],
                &x[s + st..s + st + n],
                &x[s + st + 1..s + st + 1 + n],
            );
            let e = Elements::new(&self.kel, s, n, st);
            let (free, r) = (&self.free[s..s + n], &mut r[s..s + n]);
            for k in 0..n {
                let (sw, ne, se) = (e.sw[k], e.ne[k], e.se[k]);
                let u = g * (ne * r0[k] + se * r2[k]) + h * ((ne + se) * r1[k] + (sw + se) * c2[k]);
                r[k] = -u * free[k];
            }
        }
    }
}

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
    fn stencil_at(&self, i: usize) -> [f64; 9] {
        if self.kel.is_empty() {
            return std::array::from_fn(|j| self.soa[j][i]);
        }
        let s = self.stride;
        let (nw, sw, ne, se) = (
            self.kel[i - s - 1],
            self.kel[i - s],
            self.kel[i - 1],
            self.kel[i],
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
    fn operator_weights(&mut self) {
        let mut pw = std::mem::take(&mut self.pw);
        for w in pw.iter_mut() {
            w.fill(0.0);
        }
        let free = |lv: &Level, i: usize| !lv.fixed[i] && lv.free[i] > 0.0;
        for c in 0..=self.ec {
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
    }

    /// The piece of `P` for fine element `(fr, fc)` inside coarse element
    /// `(cr, cc)`: `p[a][I]`, the weight of coarse-element node `I` in the
    /// fine element's node `a` (both in [`LOCAL`] order).
    #[inline(always)]
    fn child_p(&self, (fr, fc): (usize, usize), (cr, cc): (usize, usize)) -> [[f64; 4]; 4] {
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

/// The coarse element matrices `P^T A P` for operator-dependent `P`: each
/// coarse element sums its (up to) four children's matrices (on the finest
/// level `k KE`, above it the Galerkin ones) transformed by their pieces of
/// `P`, as with bilinear weights, but with each child's own weights.
fn galerkin_operator(fine: &Level, coarse: &mut Level) {
    let ke: [f64; 16] = std::array::from_fn(|s| KE[s / 4][s % 4]);
    for cr in 0..coarse.er {
        for cc in 0..coarse.ec {
            let mut m = [0.0; 16];
            for t in 0..4 {
                let (fr, fc) = (2 * cr + t / 2, 2 * cc + t % 2);
                if fr >= fine.er || fc >= fine.ec {
                    continue;
                }
                let child = if fine.kel.is_empty() {
                    fine.elem[fr * fine.ec + fc]
                } else {
                    let k = fine.kel[fine.idx(fr, fc)];
                    if k == 0.0 {
                        continue;
                    }
                    ke.map(|v| k * v)
                };
                add_galerkin(&mut m, &child, &fine.child_p((fr, fc), (cr, cc)));
            }
            coarse.elem[cr * coarse.ec + cc] = m;
        }
    }
}

/// `P^T` with operator-dependent weights: `b_c(R, C)` sums the fine residuals
/// of the 3x3 nodes around `(2R, 2C)`, each by its weight towards `(R, C)`.
fn restrict_operator(fine: &Level, coarse: &mut Level) {
    let fs = fine.stride;
    for cc in 0..=coarse.ec {
        let cs = coarse.idx(0, cc);
        for cr in 0..=coarse.er {
            let mut b = 0.0;
            for dc in 0..3 {
                // Fine column 2cc - 1 + dc is padded column 2cc + dc; the
                // left one sees (R, C) as its right-hand parent.
                let colbit = usize::from(dc == 0);
                let base = (2 * cc + dc) * fs + 2 * cr;
                for dr in 0..3 {
                    let rowbit = usize::from(dr == 0);
                    let i = base + dr;
                    b += fine.pw[2 * rowbit + colbit][i] * fine.r[i];
                }
            }
            coarse.b[cs + cr] = b * coarse.free[cs + cr];
        }
    }
}

/// `P` with operator-dependent weights, added to the fine solution.
fn prolong_operator(coarse: &Level, fine: &mut Level) {
    let [w0, w1, w2, w3] = &fine.pw;
    for c in 0..=fine.ec {
        let (c0, c1) = (coarse.idx(0, c / 2), coarse.idx(0, c / 2 + 1));
        let s = fine.idx(0, c);
        for r in 0..=fine.er {
            let (i, rr) = (s + r, r / 2);
            let e = w0[i] * coarse.x[c0 + rr]
                + w1[i] * coarse.x[c1 + rr]
                + w2[i] * coarse.x[c0 + rr + 1]
                + w3[i] * coarse.x[c1 + rr + 1];
            fine.x[i] += e;
        }
    }
}

/// A node's 9-point stencil (order `(dc+1)*3 + (dr+1)`) from the
/// conductivities of its four elements, each contributing `k KE`.
#[inline(always)]
fn element_stencil(nw: f64, ne: f64, sw: f64, se: f64) -> [f64; 9] {
    let (d, h, g) = (KE[0][0], KE[0][1], KE[0][2]);
    [
        g * nw,
        h * (nw + sw),
        g * sw,
        h * (nw + ne),
        d * (nw + ne + sw + se),
        h * (sw + se),
        g * ne,
        h * (ne + se),
        g * se,
    ]
}

/// The sequential part of a Gauss-Seidel sweep down (`forward`) or up one
/// column: `side` is everything but the coupling to the node just updated,
/// scaled by the inverse diagonal, `coupling` that coupling so scaled; `mid`
/// the column's solution with a ghost at either end. Two nodes a step: node
/// k + 1 straight from node k - 1 (its coefficients summed in a vectorisable
/// pass into `pb`, `pm`), so the dependency chain is half the column long.
#[inline(always)]
fn sweep_column(
    forward: bool,
    side: &[f64],
    coupling: &[f64],
    pb: &mut [f64],
    pm: &mut [f64],
    mid: &mut [f64],
) {
    let n = side.len();
    // mid[k + 1] is node k of this column; mid[0], mid[n + 1] its ghosts (0).
    if forward {
        let up = coupling;
        for k in 0..n - 1 {
            pb[k] = side[k + 1] - up[k + 1] * side[k];
            pm[k] = up[k + 1] * up[k];
        }
        let mut prev = mid[0];
        let mut k = 0;
        while k + 1 < n {
            mid[k + 1] = side[k] - up[k] * prev;
            prev = pb[k] + pm[k] * prev;
            mid[k + 2] = prev;
            k += 2;
        }
        if k < n {
            mid[k + 1] = side[k] - up[k] * prev;
        }
    } else {
        let down = coupling;
        for k in 1..n {
            pb[k] = side[k - 1] - down[k - 1] * side[k];
            pm[k] = down[k - 1] * down[k];
        }
        let mut next = mid[n + 1];
        let mut k = n;
        while k >= 2 {
            let j = k - 1;
            mid[j + 1] = side[j] - down[j] * next;
            next = pb[j] + pm[j] * next;
            mid[j] = next;
            k -= 2;
        }
        if k == 1 {
            mid[1] = side[0] - down[0] * next;
        }
    }
}

/// The four elements around each node of a column (see [`Level::kel`]):
/// north-west, south-west (the column to the left), north-east, south-east.
struct Elements<'a> {
    nw: &'a [f64],
    sw: &'a [f64],
    ne: &'a [f64],
    se: &'a [f64],
}

impl<'a> Elements<'a> {
    #[inline(always)]
    fn new(kel: &'a [f64], s: usize, n: usize, stride: usize) -> Elements<'a> {
        let at = |o: usize| &kel[o..o + n];
        Elements {
            nw: at(s - stride - 1),
            sw: at(s - stride),
            ne: at(s - 1),
            se: at(s),
        }
    }

    /// Node `k`'s stencil from its four elements' `k KE`: the sum over the
    /// six neighbours left and right of it, times `x` (`w`), and its
    /// couplings up, down and to itself.
    #[inline(always)]
    fn couplings(&self, w: &Window<'_>, k: usize) -> (f64, f64, f64, f64) {
        let (d, h, g) = (KE[0][0], KE[0][1], KE[0][2]);
        let (nw, sw, ne, se) = (self.nw[k], self.sw[k], self.ne[k], self.se[k]);
        let sides = g * (nw * w.l0[k] + sw * w.l2[k] + ne * w.r0[k] + se * w.r2[k])
            + h * ((nw + sw) * w.l1[k] + (ne + se) * w.r1[k]);
        (sides, h * (nw + ne), h * (sw + se), d * (nw + ne + sw + se))
    }
}

/// Runs `f` compiled for the best vector instructions this CPU offers (AVX2
/// and FMA where present, detected once): the sweeps are plain loops over
/// columns, which the compiler vectorises per instruction set. Element-wise
/// loops give the same values with either width.
#[inline(always)]
fn simd<R>(f: impl FnOnce() -> R) -> R {
    pulp::Arch::new().dispatch(f)
}

/// `a . b`, summed in eight interleaved partial sums so that it vectorises
/// (a single running sum is one long chain of dependent additions).
fn dot(a: &[f64], b: &[f64]) -> f64 {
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
fn step(alpha: f64, p: &[f64], q: &[f64], u: &mut [f64], r: &mut [f64]) -> f64 {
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

/// The restriction (`P^T`): `b_c(R, C)` = the fine residuals of the 3x3 nodes
/// around `(2R, 2C)`, weights 1/2 and 1 each way; the three fine columns are
/// combined first (a vectorisable pass), then the rows. Ghost residuals are 0.
fn restrict(fine: &Level, coarse: &mut Level) {
    simd(
        #[inline(always)]
        || restrict_body(fine, coarse),
    );
}

#[inline(always)]
fn restrict_body(fine: &Level, coarse: &mut Level) {
    let fs = fine.stride;
    let mut t = std::mem::take(&mut coarse.tmp);
    if t.len() < fs {
        t.resize(fs, 0.0);
    }
    for cc in 0..=coarse.ec {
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
        let cs = coarse.idx(0, cc);
        let (b, free) = (
            &mut coarse.b[cs..cs + coarse.er + 1],
            &coarse.free[cs..cs + coarse.er + 1],
        );
        // Fine row 2R - 1 is padded row 2R.
        for (cr, (b, &m)) in b.iter_mut().zip(free).enumerate() {
            *b = (0.5 * (t[2 * cr] + t[2 * cr + 2]) + t[2 * cr + 1]) * m;
        }
    }
    coarse.tmp = t;
}

/// The bilinear prolongation (`P`), added to the fine solution: the coarse
/// column (or the mean of two) first, then along the fine column.
fn prolong_add(coarse: &Level, fine: &mut Level) {
    simd(
        #[inline(always)]
        || prolong_body(coarse, fine),
    );
}

#[inline(always)]
fn prolong_body(coarse: &Level, fine: &mut Level) {
    let nc = coarse.er + 1;
    let mut t = std::mem::take(&mut fine.tmp);
    if t.len() < nc {
        t.resize(nc, 0.0);
    }
    for c in 0..=fine.ec {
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
        let fsr = fine.idx(0, c);
        let n = fine.er + 1;
        let (x, free) = (&mut fine.x[fsr..fsr + n], &fine.free[fsr..fsr + n]);
        for r in 0..n {
            let e = if r % 2 == 0 {
                t[r / 2]
            } else {
                0.5 * (t[r / 2] + t[r / 2 + 1])
            };
            x[r] += e * free[r];
        }
    }
    fine.tmp = t;
}

/// The 3x3 neighbourhood of a column of `n` nodes starting at padded index `s`:
/// nine slices of length `n` (left, centre, right column; above, at, below).
struct Window<'a> {
    l0: &'a [f64],
    l1: &'a [f64],
    l2: &'a [f64],
    c0: &'a [f64],
    c1: &'a [f64],
    c2: &'a [f64],
    r0: &'a [f64],
    r1: &'a [f64],
    r2: &'a [f64],
}

impl<'a> Window<'a> {
    #[inline(always)]
    fn new(x: &'a [f64], s: usize, n: usize, stride: usize) -> Window<'a> {
        let at = |o: usize| &x[o..o + n];
        let (l, c, r) = (s - stride - 1, s - 1, s + stride - 1);
        Window {
            l0: at(l),
            l1: at(l + 1),
            l2: at(l + 2),
            c0: at(c),
            c1: at(c + 1),
            c2: at(c + 2),
            r0: at(r),
            r1: at(r + 1),
            r2: at(r + 2),
        }
    }
}

/// The pieces of `P` for the four child positions `t = 2 sr + sc` (sub-row
/// and sub-column in the coarse element): `CHILD_P[t][a][I]` = weight of
/// coarse-element node `I` in child node `a`. Constants, so that
/// [`add_galerkin_child`] multiplies by known 0, 1/4, 1/2 and 1.
const CHILD_P: [[[f64; 4]; 4]; 4] = {
    let mut p = [[[0.0; 4]; 4]; 4];
    let mut t = 0;
    while t < 4 {
        let mut a = 0;
        while a < 4 {
            let y = (t / 2 + LOCAL[a].0) as f64 / 2.0;
            let x = (t % 2 + LOCAL[a].1) as f64 / 2.0;
            p[t][a] = [(1.0 - y) * (1.0 - x), (1.0 - y) * x, y * x, y * (1.0 - x)];
            a += 1;
        }
        t += 1;
    }
    p
};

/// `out += P^T m P` for child position `T` (see [`CHILD_P`]): the same sum
/// as [`add_galerkin`], with the prolongation known at compile time.
#[inline(always)]
fn add_galerkin_child<const T: usize>(out: &mut [f64; 16], m: &[f64; 16]) {
    let p = &CHILD_P[T];
    let mut mp = [[0.0; 4]; 4];
    for a in 0..4 {
        for jj in 0..4 {
            mp[a][jj] = m[a * 4] * p[0][jj]
                + m[a * 4 + 1] * p[1][jj]
                + m[a * 4 + 2] * p[2][jj]
                + m[a * 4 + 3] * p[3][jj];
        }
    }
    for ii in 0..4 {
        for jj in 0..4 {
            out[ii * 4 + jj] += p[0][ii] * mp[0][jj]
                + p[1][ii] * mp[1][jj]
                + p[2][ii] * mp[2][jj]
                + p[3][ii] * mp[3][jj];
        }
    }
}

/// `out += P^T m P` for 4x4 `m`, `P` a child piece.
fn add_galerkin(out: &mut [f64; 16], m: &[f64; 16], p: &[[f64; 4]; 4]) {
    // mp[a][J] = sum_b m[a][b] p[b][J]
    let mut mp = [[0.0; 4]; 4];
    for a in 0..4 {
        for b in 0..4 {
            let mab = m[a * 4 + b];
            if mab != 0.0 {
                for jj in 0..4 {
                    mp[a][jj] += mab * p[b][jj];
                }
            }
        }
    }
    for a in 0..4 {
        for ii in 0..4 {
            let pa = p[a][ii];
            if pa != 0.0 {
                for jj in 0..4 {
                    out[ii * 4 + jj] += pa * mp[a][jj];
                }
            }
        }
    }
}

/// How a CG solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CgOutcome {
    /// The residual reached the tolerance.
    Converged,
    /// The iteration cap (or a breakdown) came first.
    NotConverged,
    /// The observer asked to stop.
    Cancelled,
}

/// How a coarse grid's correction is carried to the finer grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Bilinear weights (geometric multigrid): constant, so the first coarse
    /// level's element products are made once per leg. The fastest where
    /// most of the map conducts.
    #[default]
    Bilinear,
    /// Weights from the operator (black box multigrid): robust where
    /// insulating walls cross the grid, at the price of products rebuilt
    /// every iteration.
    Operator,
}

impl Interpolation {
    /// The interpolation for one leg: operator-dependent on big maps whose
    /// walls are one cell thick somewhere (laser scans, game maps: bilinear
    /// weights pass corrections straight through such a wall) and where most
    /// of the map is walled off; bilinear elsewhere (the study's cases and
    /// their refinements, whose walls are as thick as the refinement factor,
    /// keep the cheaper products made once per leg). Without insulation
    /// (seed, euclidean) every element conducts: bilinear.
    pub fn for_leg(map: &crate::map::Map, active: &[bool], insulating: bool) -> Interpolation {
        let (rows, cols) = (map.rows(), map.cols());
        if !insulating || rows * cols <= super::optimize::MULTIRES_CELLS {
            return Interpolation::Bilinear;
        }
        let conducting = active.iter().filter(|&&a| a).count();
        if 2 * conducting < rows * cols {
            return Interpolation::Operator;
        }
        // An obstacle element with conducting elements on opposite sides.
        let at = |r: usize, c: usize| active[r * cols + c];
        let thin = (1..rows.saturating_sub(1)).any(|r| {
            (1..cols.saturating_sub(1)).any(|c| {
                !at(r, c) && ((at(r, c - 1) && at(r, c + 1)) || (at(r - 1, c) && at(r + 1, c)))
            })
        });
        if thin {
            Interpolation::Operator
        } else {
            Interpolation::Bilinear
        }
    }
}

/// Where a hierarchy's mesh lies in the leg's mesh when it covers only part
/// of it, and the values copied in and out.
struct Crop {
    /// The leg's element rows and columns.
    rows: usize,
    cols: usize,
    /// The first element row and column covered.
    r0: usize,
    c0: usize,
    /// Conductivities, loads and temperatures on the covered part.
    k: Vec<f64>,
    f: Vec<f64>,
    u: Vec<f64>,
}

/// Multigrid-preconditioned CG for one mesh and one set of held nodes.
pub struct Multigrid {
    /// The mesh the hierarchy covers.
    rows: usize,
    cols: usize,
    /// Set when that mesh is part of the leg's.
    crop: Option<Crop>,
    interpolation: Interpolation,
    levels: Vec<Level>,
    /// Level 1's element matrices as sums over their children: per coarse
    /// element, each child's fine element (`u32::MAX`: none, or insulating)
    /// and its `P^T KE P` in `first_mats` (the child position's, or one with
    /// the child's held nodes masked), to be scaled by its conductivity.
    first_terms: Vec<[(u32, u32); 4]>,
    first_mats: Vec<[f64; 16]>,
    /// Fine-level held nodes, padded.
    held: Vec<bool>,
    /// Conducting elements (row-major).
    active: Vec<bool>,
    /// Coarsest grid: interior padded indices and the dense Cholesky factor.
    coarse_nodes: Vec<usize>,
    coarse_l: Vec<f64>,
    // CG vectors on the padded fine grid.
    u: Vec<f64>,
    f: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    /// CG iterations of the last solve.
    pub last_cg_iterations: usize,
    /// Coarse cycles a level: 1, a V-cycle (bilinear weights); 2, a W-cycle
    /// (operator-dependent ones). Measured on the shipped depot (one solve
    /// to 1e-8 from 0, uniform field): V 39 CG iterations, 4.7 ms each; W 22,
    /// 6.2 ms each; two sweeps each way instead of one, 30 (V) and 15 (W) at
    /// 6.4 and 9.5 ms. Thin walls that the coarse grids cannot follow leave
    /// error that only the coarse levels' own smoothing removes, and the
    /// W-cycle smooths them twice. Bilinear maps gain nothing (a W-cycle cost
    /// the depot 199 CG iterations against the V-cycle's 213, at 1.5x each).
    gamma: usize,
}

/// Stop coarsening when a grid has at most this many nodes.
const COARSEST_NODES: usize = 100;

impl Multigrid {
    /// The hierarchy for a `rows x cols` element mesh; `held[node]` marks nodes held
    /// at 0, `active[e]` elements that conduct. It covers only the box of
    /// nodes that are not held (and one more node each way, for the elements
    /// around them): on a map that is mostly walled off (the Nav2 sandbox: 5 %
    /// conducts) every pass then runs over the part that conducts.
    pub fn new(
        rows: usize,
        cols: usize,
        held: &[bool],
        active: &[bool],
        interpolation: Interpolation,
    ) -> Multigrid {
        let (mut r0, mut r1, mut c0, mut c1) = (usize::MAX, 0, usize::MAX, 0);
        for c in 0..=cols {
            for r in 0..=rows {
                if !held[c * (rows + 1) + r] {
                    (r0, r1, c0, c1) = (r0.min(r), r1.max(r), c0.min(c), c1.max(c));
                }
            }
        }
        if r0 == usize::MAX {
            return Multigrid::new_on(rows, cols, held, active, interpolation);
        }
        let (r0, c0) = (r0.saturating_sub(1), c0.saturating_sub(1));
        let (r1, c1) = ((r1 + 1).min(rows), (c1 + 1).min(cols));
        if (r0, c0, r1, c1) == (0, 0, rows, cols) {
            return Multigrid::new_on(rows, cols, held, active, interpolation);
        }
        // Element rows r0..r1 and columns c0..c1, nodes r0..=r1, c0..=c1.
        let (sr, sc) = (r1 - r0, c1 - c0);
        let sub_held: Vec<bool> = (0..=sc)
            .flat_map(|c| (0..=sr).map(move |r| (r, c)))
            .map(|(r, c)| held[(c + c0) * (rows + 1) + r + r0])
            .collect();
        let sub_active: Vec<bool> = (0..sr)
            .flat_map(|r| (0..sc).map(move |c| (r, c)))
            .map(|(r, c)| active[(r + r0) * cols + c + c0])
            .collect();
        let mut mg = Multigrid::new_on(sr, sc, &sub_held, &sub_active, interpolation);
        mg.crop = Some(Crop {
            rows,
            cols,
            r0,
            c0,
            k: vec![0.0; sr * sc],
            f: vec![0.0; (sr + 1) * (sc + 1)],
            u: vec![0.0; (sr + 1) * (sc + 1)],
        });
        mg
    }

    /// The hierarchy on exactly this mesh.
    fn new_on(
        rows: usize,
        cols: usize,
        held: &[bool],
        active: &[bool],
        interpolation: Interpolation,
    ) -> Multigrid {
        // A grid small enough to be the coarsest keeps a stored stencil (its
        // dense factor is built from it); otherwise the finest level works
        // from the element conductivities.
        let single = (rows + 1) * (cols + 1) <= COARSEST_NODES;
        let mut levels = vec![Level::new(rows, cols, !single)];
        loop {
            let l = &levels[levels.len() - 1];
            let (er, ec) = (l.er, l.ec);
            if (er + 1) * (ec + 1) <= COARSEST_NODES || levels.len() >= 24 {
                break;
            }
            let mut next = Level::new(er.div_ceil(2), ec.div_ceil(2), false);
            next.elem = vec![[0.0; 16]; next.er * next.ec];
            levels.push(next);
        }
        let ke: [f64; 16] = std::array::from_fn(|s| KE[s / 4][s % 4]);
        let mut first_mats: Vec<[f64; 16]> = (0..4)
            .map(|t| {
                let mut m = [0.0; 16];
                add_galerkin(&mut m, &ke, &CHILD_P[t]);
                m
            })
            .collect();
        let fine = &mut levels[0];
        let mut held_p = vec![true; fine.x.len()];
        for c in 0..=cols {
            for r in 0..=rows {
                held_p[fine.idx(r, c)] = held[c * (rows + 1) + r];
            }
        }
        fine.fixed.clone_from(&held_p);
        let mut first_terms = Vec::new();
        if interpolation == Interpolation::Operator {
            let last = levels.len() - 1;
            for lv in &mut levels[..last] {
                let len = lv.x.len();
                lv.pw = std::array::from_fn(|_| vec![0.0; len]);
            }
        } else if levels.len() > 1 {
            let (fine, coarse) = (&levels[0], &levels[1]);
            for cr in 0..coarse.er {
                for cc in 0..coarse.ec {
                    let terms = std::array::from_fn(|t| {
                        let (fr, fc) = (2 * cr + t / 2, 2 * cc + t % 2);
                        if fr >= rows || fc >= cols || !active[fr * cols + fc] {
                            return (u32::MAX, 0);
                        }
                        let e = (fr * cols + fc) as u32;
                        let held = LOCAL.map(|(dr, dc)| fine.fixed[fine.idx(fr + dr, fc + dc)]);
                        if !held.contains(&true) {
                            return (e, t as u32);
                        }
                        // KE without the held nodes' rows and columns.
                        let mut child = ke;
                        for (a, &ha) in held.iter().enumerate() {
                            if ha {
                                for b in 0..4 {
                                    child[a * 4 + b] = 0.0;
                                    child[b * 4 + a] = 0.0;
                                }
                            }
                        }
                        let mut m = [0.0; 16];
                        add_galerkin(&mut m, &child, &CHILD_P[t]);
                        first_mats.push(m);
                        (e, (first_mats.len() - 1) as u32)
                    });
                    first_terms.push(terms);
                }
            }
        }
        let n = levels[0].x.len();
        let coarse = &levels[levels.len() - 1];
        let coarse_nodes: Vec<usize> = coarse.columns().flatten().collect();
        let cn = coarse_nodes.len();
        Multigrid {
            rows,
            cols,
            crop: None,
            interpolation,
            levels,
            first_terms,
            first_mats,
            held: held_p,
            active: active.to_vec(),
            coarse_nodes,
            coarse_l: vec![0.0; cn * cn],
            u: vec![0.0; n],
            f: vec![0.0; n],
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
            last_cg_iterations: 0,
            gamma: if interpolation == Interpolation::Operator {
                2
            } else {
                1
            },
        }
    }

    /// The interpolation between its grids.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// Grids in the hierarchy.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Rebuilds every level's operator for element conductivities `k`
    /// (row-major over the leg's mesh; inactive elements are ignored).
    pub fn update(&mut self, k: &[f64]) -> Result<(), String> {
        let Some(mut crop) = self.crop.take() else {
            return self.update_on(k);
        };
        let (sr, sc) = (self.rows, self.cols);
        for r in 0..sr {
            let s = (r + crop.r0) * crop.cols + crop.c0;
            crop.k[r * sc..(r + 1) * sc].copy_from_slice(&k[s..s + sc]);
        }
        let out = self.update_on(&crop.k);
        self.crop = Some(crop);
        out
    }

    fn update_on(&mut self, k: &[f64]) -> Result<(), String> {
        let (rows, cols) = (self.rows, self.cols);
        if !self.levels[0].kel.is_empty() {
            let fine = &mut self.levels[0];
            for r in 0..rows {
                for c in 0..cols {
                    let e = r * cols + c;
                    let i = fine.idx(r, c);
                    fine.kel[i] = if self.active[e] { k[e] } else { 0.0 };
                }
            }
            let d = KE[0][0];
            for c in 0..=cols {
                for r in 0..=rows {
                    let i = fine.idx(r, c);
                    let s = fine.stride;
                    let diag =
                        d * (fine.kel[i - s - 1] + fine.kel[i - s] + fine.kel[i - 1] + fine.kel[i]);
                    let free = !self.held[i] && diag > 0.0;
                    fine.free[i] = if free { 1.0 } else { 0.0 };
                    fine.inv_diag[i] = if free { 1.0 / diag } else { 0.0 };
                }
            }
        } else {
            // Fine stencil: each node gathers from its four elements.
            let fine = &mut self.levels[0];
            let ke = |r: isize, c: isize| -> f64 {
                if r < 0 || c < 0 || r >= rows as isize || c >= cols as isize {
                    return 0.0;
                }
                let e = r as usize * cols + c as usize;
                if self.active[e] { k[e] } else { 0.0 }
            };
            for c in 0..=cols {
                for r in 0..=rows {
                    let i = fine.idx(r, c);
                    if self.held[i] {
                        for (j, soa) in fine.soa.iter_mut().enumerate() {
                            soa[i] = if j == 4 { 1.0 } else { 0.0 };
                        }
                        continue;
                    }
                    let (ri, ci) = (r as isize, c as isize);
                    let (nw, ne, sw, se) = (
                        ke(ri - 1, ci - 1),
                        ke(ri - 1, ci),
                        ke(ri, ci - 1),
                        ke(ri, ci),
                    );
                    let mut s = element_stencil(nw, ne, sw, se);
                    let off = fine.offsets();
                    for j in 0..9 {
                        if j != 4 && self.held[(i as isize + off[j]) as usize] {
                            s[j] = 0.0;
                        }
                    }
                    if s[4] <= 0.0 {
                        s = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
                    }
                    for (soa, &v) in fine.soa.iter_mut().zip(&s) {
                        soa[i] = v;
                    }
                }
            }
            fine.finish();
        }
        if self.interpolation == Interpolation::Operator {
            for l in 1..self.levels.len() {
                let (fine_levels, coarse_levels) = self.levels.split_at_mut(l);
                let (fine, coarse) = (&mut fine_levels[l - 1], &mut coarse_levels[0]);
                fine.operator_weights();
                galerkin_operator(fine, coarse);
                coarse.stencil_from_elements();
            }
            return self.factor_coarsest();
        }
        // Level 1 from the fine elements, then each level from the one above.
        for l in 1..self.levels.len() {
            let (fine_levels, coarse_levels) = self.levels.split_at_mut(l);
            let (fine, coarse) = (&fine_levels[l - 1], &mut coarse_levels[0]);
            if l == 1 {
                // Each child's P^T KE P (held nodes masked) was made once:
                // only its conductivity changes between iterations.
                let (terms, mats) = (&self.first_terms, &self.first_mats);
                simd(
                    #[inline(always)]
                    || {
                        for (m, terms) in coarse.elem.iter_mut().zip(terms) {
                            let mut acc = [0.0; 16];
                            for &(e, id) in terms {
                                if e != u32::MAX {
                                    let (ke, mat) = (k[e as usize], &mats[id as usize]);
                                    for (o, v) in acc.iter_mut().zip(mat) {
                                        *o += ke * v;
                                    }
                                }
                            }
                            *m = acc;
                        }
                    },
                );
            } else {
                for cr in 0..coarse.er {
                    for cc in 0..coarse.ec {
                        let mut m = [0.0; 16];
                        let (fr, fc) = (2 * cr, 2 * cc);
                        let (down, right) = (fr + 1 < fine.er, fc + 1 < fine.ec);
                        let at = |r: usize, c: usize| &fine.elem[r * fine.ec + c];
                        add_galerkin_child::<0>(&mut m, at(fr, fc));
                        if right {
                            add_galerkin_child::<1>(&mut m, at(fr, fc + 1));
                        }
                        if down {
                            add_galerkin_child::<2>(&mut m, at(fr + 1, fc));
                            if right {
                                add_galerkin_child::<3>(&mut m, at(fr + 1, fc + 1));
                            }
                        }
                        coarse.elem[cr * coarse.ec + cc] = m;
                    }
                }
            }
            coarse.stencil_from_elements();
        }
        self.factor_coarsest()
    }

    /// Dense Cholesky of the coarsest operator over its interior nodes.
    fn factor_coarsest(&mut self) -> Result<(), String> {
        let lv = &self.levels[self.levels.len() - 1];
        let n = self.coarse_nodes.len();
        let mut pos = vec![usize::MAX; lv.x.len()];
        for (k, &i) in self.coarse_nodes.iter().enumerate() {
            pos[i] = k;
        }
        let l = &mut self.coarse_l;
        l.fill(0.0);
        let off = lv.offsets();
        for (row, &i) in self.coarse_nodes.iter().enumerate() {
            for (j, &o) in off.iter().enumerate() {
                let nb = (i as isize + o) as usize;
                if pos[nb] != usize::MAX {
                    l[row * n + pos[nb]] += lv.soa[j][i];
                }
            }
        }
        for j in 0..n {
            let mut d = l[j * n + j];
            for k in 0..j {
                d -= l[j * n + k] * l[j * n + k];
            }
            if d.is_nan() || d <= 0.0 {
                return Err("the coarsest multigrid operator is not positive definite".into());
            }
            let d = d.sqrt();
            l[j * n + j] = d;
            for i in j + 1..n {
                let mut s = l[i * n + j];
                for k in 0..j {
                    s -= l[i * n + k] * l[j * n + k];
                }
                l[i * n + j] = s / d;
            }
        }
        Ok(())
    }

    fn solve_coarsest(&mut self) {
        let last = self.levels.len() - 1;
        let n = self.coarse_nodes.len();
        let l = &self.coarse_l;
        let lv = &mut self.levels[last];
        let mut y: Vec<f64> = self.coarse_nodes.iter().map(|&i| lv.b[i]).collect();
        for i in 0..n {
            let mut s = y[i];
            for k in 0..i {
                s -= l[i * n + k] * y[k];
            }
            y[i] = s / l[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            for k in i + 1..n {
                s -= l[k * n + i] * y[k];
            }
            y[i] = s / l[i * n + i];
        }
        for (k, &i) in self.coarse_nodes.iter().enumerate() {
            lv.x[i] = if lv.fixed[i] { 0.0 } else { y[k] };
        }
    }

    /// One V-cycle on level `l` for its `b`, from `x = 0`.
    fn vcycle(&mut self, l: usize) {
        self.cycle(l, true);
    }

    /// One cycle on level `l` for its `b`, from `x = 0` (`zero`) or from its
    /// current `x` (a W-cycle's second visit): a forward sweep, the coarse
    /// correction by [`Multigrid::gamma`] cycles of the next level, a
    /// backward sweep. Symmetric, so CG may use it.
    fn cycle(&mut self, l: usize, zero: bool) {
        if l + 1 == self.levels.len() {
            self.solve_coarsest();
            return;
        }
        {
            let lv = &mut self.levels[l];
            let mut r = std::mem::take(&mut lv.r);
            if zero {
                lv.gauss_seidel_from_zero();
                lv.residual_after_forward(&mut r);
            } else {
                lv.gauss_seidel(true);
                lv.apply(&lv.x, &mut r);
                for (r, b) in r.iter_mut().zip(&lv.b) {
                    *r = b - *r;
                }
            }
            lv.r = r;
        }
        let operator = self.interpolation == Interpolation::Operator;
        {
            let (fl, cl) = self.levels.split_at_mut(l + 1);
            if operator {
                restrict_operator(&fl[l], &mut cl[0]);
            } else {
                restrict(&fl[l], &mut cl[0]);
            }
        }
        self.cycle(l + 1, true);
        if l + 2 < self.levels.len() {
            for _ in 1..self.gamma {
                self.cycle(l + 1, false);
            }
        }
        let (fl, cl) = self.levels.split_at_mut(l + 1);
        let fine = &mut fl[l];
        if operator {
            prolong_operator(&cl[0], fine);
        } else {
            prolong_add(&cl[0], fine);
        }
        // Then smooth backwards.
        fine.gauss_seidel(false);
    }

    /// The preconditioner: z = M^-1 r (one V-cycle from 0).
    fn precondition(&mut self) {
        // The fine level reads r as its right-hand side and leaves z as its
        // solution: swapped in and out, not copied.
        std::mem::swap(&mut self.r, &mut self.levels[0].b);
        self.vcycle(0);
        std::mem::swap(&mut self.r, &mut self.levels[0].b);
        std::mem::swap(&mut self.z, &mut self.levels[0].x);
    }

    /// Solves `A u = f` by PCG, warm-started from `u` (node arrays over the
    /// leg's mesh, held nodes 0), until `|r| <= rel_tol |f|` or `max_iter`.
    /// `cancelled` is asked between iterations.
    pub fn solve(
        &mut self,
        f: &[f64],
        u: &mut [f64],
        rel_tol: f64,
        max_iter: usize,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> CgOutcome {
        let Some(mut crop) = self.crop.take() else {
            return self.solve_on(f, u, rel_tol, max_iter, cancelled);
        };
        let (sr, sc) = (self.rows, self.cols);
        let full = crop.rows + 1;
        for c in 0..=sc {
            let s = (c + crop.c0) * full + crop.r0;
            crop.f[c * (sr + 1)..(c + 1) * (sr + 1)].copy_from_slice(&f[s..s + sr + 1]);
            crop.u[c * (sr + 1)..(c + 1) * (sr + 1)].copy_from_slice(&u[s..s + sr + 1]);
        }
        let out = self.solve_on(&crop.f, &mut crop.u, rel_tol, max_iter, cancelled);
        // Outside the box every node is held: 0.
        u.fill(0.0);
        for c in 0..=sc {
            let s = (c + crop.c0) * full + crop.r0;
            u[s..s + sr + 1].copy_from_slice(&crop.u[c * (sr + 1)..(c + 1) * (sr + 1)]);
        }
        self.crop = Some(crop);
        out
    }

    fn solve_on(
        &mut self,
        f: &[f64],
        u: &mut [f64],
        rel_tol: f64,
        max_iter: usize,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> CgOutcome {
        let rows = self.rows;
        let fine = &self.levels[0];
        for c in 0..=self.cols {
            for r in 0..=rows {
                let (i, n) = (fine.idx(r, c), c * (rows + 1) + r);
                let held = self.held[i];
                self.f[i] = if held { 0.0 } else { f[n] };
                self.u[i] = if held { 0.0 } else { u[n] };
            }
        }
        // Every vector is 0 at ghosts and held nodes: dots run over whole arrays.
        let fnorm = dot(&self.f, &self.f).sqrt().max(f64::MIN_POSITIVE);
        self.levels[0].apply(&self.u, &mut self.q);
        // Held nodes and ghosts: f = 0 and u = 0, so r = 0 there too.
        for ((r, f), q) in self.r.iter_mut().zip(&self.f).zip(&self.q) {
            *r = f - q;
        }
        let mut converged = dot(&self.r, &self.r).sqrt() <= rel_tol * fnorm;
        let mut it = 0;
        if !converged {
            self.precondition();
            self.p.copy_from_slice(&self.z);
            let mut rz = dot(&self.r, &self.z);
            while it < max_iter {
                if cancelled() {
                    return CgOutcome::Cancelled;
                }
                it += 1;
                self.levels[0].apply(&self.p, &mut self.q);
                let pq = dot(&self.p, &self.q);
                if pq.is_nan() || pq <= 0.0 {
                    break;
                }
                let alpha = rz / pq;
                let rr = step(alpha, &self.p, &self.q, &mut self.u, &mut self.r);
                if rr.sqrt() <= rel_tol * fnorm {
                    converged = true;
                    break;
                }
                self.precondition();
                let rz_new = dot(&self.r, &self.z);
                let beta = rz_new / rz;
                rz = rz_new;
                simd(
                    #[inline(always)]
                    || {
                        for (p, z) in self.p.iter_mut().zip(&self.z) {
                            *p = z + beta * *p;
                        }
                    },
                );
            }
        }
        let fine = &self.levels[0];
        for c in 0..=self.cols {
            for r in 0..=rows {
                u[c * (rows + 1) + r] = self.u[fine.idx(r, c)];
            }
        }
        self.last_cg_iterations = it;
        if converged {
            CgOutcome::Converged
        } else {
            CgOutcome::NotConverged
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::tom::fe::System;

    /// A small deterministic generator.
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// MG-PCG against the direct Cholesky solve on random SIMP fields, odd and
    /// even sizes, with held nodes and insulating elements.
    #[test]
    fn matches_the_direct_solve() {
        let mut st = 3u64;
        // The last two conduct only inside a box (the hierarchy covers it alone).
        for &(rows, cols, boxed) in &[
            (7, 5, false),
            (40, 40, false),
            (33, 61, false),
            (64, 17, false),
            (40, 40, true),
            (37, 52, true),
        ] {
            let ne = rows * cols;
            let nodes = (rows + 1) * (cols + 1);
            let inside = |e: usize| {
                let (r, c) = (e / cols, e % cols);
                !boxed || (5..rows - 7).contains(&r) && (9..cols - 4).contains(&c)
            };
            let active: Vec<bool> = (0..ne).map(|e| lcg(&mut st) > 0.1 && inside(e)).collect();
            let mut held = vec![false; nodes];
            // Nodes no active element touches are held, as in auto mode.
            let mut touched = vec![false; nodes];
            for e in (0..ne).filter(|&e| active[e]) {
                let (r, c) = (e / cols, e % cols);
                for (dr, dc) in LOCAL {
                    touched[(c + dc) * (rows + 1) + r + dr] = true;
                }
            }
            for n in 0..nodes {
                held[n] = !touched[n] || n == 0 || n == rows + 2 || n == 14 * (rows + 1) + 10;
            }
            let k: Vec<f64> = (0..ne)
                .map(|_| 1e-3 + 0.999 * lcg(&mut st).powi(3))
                .collect();
            let f: Vec<f64> = (0..nodes)
                .map(|n| if held[n] { 0.0 } else { 0.01 + lcg(&mut st) })
                .collect();
            let mut sys = System::new(rows, cols, &held, &active).unwrap();
            sys.assemble(&k);
            sys.factorize().unwrap();
            let mut uf: Vec<f64> = (0..sys.n).map(|_| 0.0).collect();
            for (n, &fv) in f.iter().enumerate() {
                if let Some(i) = sys.free(n) {
                    uf[i] = fv;
                }
            }
            sys.solve_direct(&mut uf);
            for interpolation in [Interpolation::Bilinear, Interpolation::Operator] {
                let mut mg = Multigrid::new(rows, cols, &held, &active, interpolation);
                mg.update(&k).unwrap();
                let mut u = vec![0.0; nodes];
                let out = mg.solve(&f, &mut u, 1e-12, 200, &mut || false);
                assert_eq!(out, CgOutcome::Converged, "{rows}x{cols} {interpolation:?}");
                let scale = uf.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (n, &un) in u.iter().enumerate() {
                    let want = sys.free(n).map_or(0.0, |i| uf[i]);
                    assert!(
                        (un - want).abs() <= 1e-8 * scale,
                        "{rows}x{cols} {interpolation:?} node {n}: {un} vs {want}"
                    );
                }
            }
        }
    }

    /// CG iterations to 1e-8 from a zero start (at most 500, `None` beyond)
    /// on a `rows` x `cols` element grid with these obstacle elements and
    /// conductivities `k`, a uniform load, set up as auto mode sets up a leg
    /// from element `start` (`optimize::insulated`; its nodes held).
    fn cg_iterations(
        rows: usize,
        cols: usize,
        obstacle: &[bool],
        k: &[f64],
        start: usize,
        interpolation: Interpolation,
    ) -> Option<usize> {
        use crate::planner::tom::optimize::{element_nodes, insulated};
        let start = (start / cols, start % cols);
        let (active, mut held) = insulated(rows, cols, obstacle, start);
        for n in element_nodes(rows, start) {
            held[n] = true;
        }
        let f: Vec<f64> = held.iter().map(|&h| if h { 0.0 } else { 0.01 }).collect();
        let mut mg = Multigrid::new(rows, cols, &held, &active, interpolation);
        mg.update(k).ok()?;
        let mut u = vec![0.0; held.len()];
        let out = mg.solve(&f, &mut u, 1e-8, 500, &mut || false);
        (out == CgOutcome::Converged).then_some(mg.last_cg_iterations)
    }

    /// Bilinear and operator-dependent interpolation's CG iterations.
    fn both(
        rows: usize,
        cols: usize,
        obstacle: &[bool],
        k: &[f64],
        start: usize,
    ) -> (Option<usize>, Option<usize>) {
        (
            cg_iterations(rows, cols, obstacle, k, start, Interpolation::Bilinear),
            cg_iterations(rows, cols, obstacle, k, start, Interpolation::Operator),
        )
    }

    /// Thin walls: shelves one element thick with a one-element gap at
    /// alternate ends (a serpentine), where bilinear weights carry a
    /// correction straight through each shelf and operator-dependent ones do
    /// not; racks with a gap every 16 elements; and the shipped depot scan, on a uniform field and on a SIMP-like one
    /// (solid material, 1, along A*'s path and 2 cells around it, the floor
    /// 0.001 elsewhere). The README's section on the solver quotes these
    /// counts; the test checks it says what they are.
    #[test]
    fn operator_interpolation_follows_thin_walls() {
        let fmt =
            |n: Option<usize>| n.map_or("no convergence in 500".to_string(), |n| n.to_string());
        let shelves = |gap: &dyn Fn(usize, usize) -> bool| {
            let (rows, cols) = (95, 128);
            let shelf: Vec<bool> = (0..rows * cols)
                .map(|e| {
                    let (r, c) = (e / cols, e % cols);
                    r % 4 == 3 && !gap(r, c)
                })
                .collect();
            both(rows, cols, &shelf, &vec![1.0; rows * cols], 0)
        };
        // A gap at the right end of every other shelf, at the left of the rest.
        let serpentine = shelves(&|r, c| {
            if (r / 4).is_multiple_of(2) {
                c + 1 == 128
            } else {
                c == 0
            }
        });
        let racks = shelves(&|_, c| c % 16 == 15);
        let (bilinear, operator) = (serpentine.0.unwrap_or(500), serpentine.1.unwrap_or(500));
        assert!(
            10 * operator <= 6 * bilinear,
            "bilinear {bilinear}, operator {operator} CG iterations"
        );
        // The depot, cells as elements.
        let map = crate::io::read_map(
            std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/nav2_depot.map")),
            Default::default(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let (rows, cols) = (map.rows(), map.cols());
        let obstacle: Vec<bool> = map
            .cells()
            .iter()
            .map(|&c| c == crate::map::Cell::Obstacle)
            .collect();
        let problem = map.problem().unwrap_or_else(|e| panic!("{e}"));
        let start = map.index(problem.start);
        let uniform = both(rows, cols, &obstacle, &vec![1.0; rows * cols], start);
        let path = crate::planner::plan(
            &problem,
            &crate::planner::PlannerSpec::AStar(Default::default()),
            &mut crate::planner::NoObserver,
        )
        .unwrap_or_else(|e| panic!("{e}"))
        .path;
        let mut k = vec![1e-3; rows * cols];
        for &(r, c) in &path {
            for rr in r.saturating_sub(2)..(r + 3).min(rows) {
                for cc in c.saturating_sub(2)..(c + 3).min(cols) {
                    k[rr * cols + cc] = 1.0;
                }
            }
        }
        let simp = both(rows, cols, &obstacle, &k, start);
        assert!(
            uniform.1.is_some() && simp.1.is_some(),
            "{uniform:?} {simp:?}"
        );
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
            .unwrap_or_else(|e| panic!("{e}"));
        let readme = readme.split_whitespace().collect::<Vec<_>>().join(" ");
        let said = format!(
            "on the depot {} against {} CG iterations on a uniform field and {} against {} on a \
             SIMP-like one; on a serpentine of shelves one element thick {} against {} \
             (`operator_interpolation_follows_thin_walls`); on racks with a one-element gap every \
             16 elements {} against {}",
            fmt(uniform.1),
            fmt(uniform.0),
            fmt(simp.1),
            fmt(simp.0),
            fmt(serpentine.1),
            fmt(serpentine.0),
            fmt(racks.1),
            fmt(racks.0),
        );
        assert!(readme.contains(&said), "the README should say: {said}");
    }
}
