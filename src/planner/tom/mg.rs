//! Multigrid-preconditioned conjugate gradients for TOM's heat-conduction system.
//!
//! Geometric coarsening by 2 of the element grid, bilinear prolongation `P`, and
//! Galerkin coarse operators `P^T A P` built element by element: a fine element
//! lies inside one coarse element, so each coarse element's 4x4 matrix is the sum
//! of its (up to) four children's matrices transformed by the child's fixed 4x4
//! piece of `P`. The coarse operators therefore carry the SIMP floor, insulating
//! (inactive) elements and the held nodes exactly, which rediscretisation would
//! not. Every level is a 9-point stencil on a padded node grid, smoothed by one
//! forward Gauss-Seidel sweep before and one backward sweep after the coarse
//! correction (a symmetric V-cycle, so CG may use it); the coarsest grid is
//! solved by a dense Cholesky factor.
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
    /// 9-point stencil per padded node, `(dc+1)*3 + (dr+1)`.
    a: Vec<[f64; 9]>,
    /// The same, one array per stencil entry (for the sweeps), and the inverse
    /// diagonal (0 at held nodes, which so stay 0).
    soa: [Vec<f64>; 9],
    inv_diag: Vec<f64>,
    /// One column's worth of scratch for the sweeps.
    tmp: Vec<f64>,
    /// Nodes held at 0 (and ghosts).
    fixed: Vec<bool>,
    /// Element matrices (row-major elements, 4x4 row-major), levels >= 1.
    elem: Vec<[f64; 16]>,
    /// Solution, right-hand side and residual of this level's correction.
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
}

impl Level {
    fn new(er: usize, ec: usize) -> Level {
        let stride = er + 1 + PAD_LO + PAD_HI;
        let len = stride * (ec + 1 + PAD_LO + PAD_HI);
        Level {
            er,
            ec,
            stride,
            a: vec![[0.0; 9]; len],
            soa: std::array::from_fn(|_| vec![0.0; len]),
            inv_diag: vec![0.0; len],
            tmp: vec![0.0; stride],
            fixed: vec![true; len],
            elem: Vec::new(),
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

    /// The stencil from the element matrices (levels >= 1); nodes no element
    /// couples become held nodes with an identity row.
    fn stencil_from_elements(&mut self) {
        for a in self.a.iter_mut() {
            *a = [0.0; 9];
        }
        for r in 0..self.er {
            for c in 0..self.ec {
                let m = &self.elem[r * self.ec + c];
                for (i, &(ri, ci)) in LOCAL.iter().enumerate() {
                    let node = self.idx(r + ri, c + ci);
                    for (j, &(rj, cj)) in LOCAL.iter().enumerate() {
                        let off = (cj + 1 - ci) * 3 + (rj + 1 - ri);
                        self.a[node][off] += m[i * 4 + j];
                    }
                }
            }
        }
        self.fixed.fill(true);
        for c in 0..=self.ec {
            for r in 0..=self.er {
                let i = self.idx(r, c);
                if self.a[i][4] > 0.0 {
                    self.fixed[i] = false;
                } else {
                    self.a[i] = [0.0; 9];
                    self.a[i][4] = 1.0;
                }
            }
        }
        self.finish();
    }

    /// Copies the stencil into the per-entry arrays the sweeps use.
    fn finish(&mut self) {
        for (i, a) in self.a.iter().enumerate() {
            for (soa, &v) in self.soa.iter_mut().zip(a) {
                soa[i] = v;
            }
            self.inv_diag[i] = if self.fixed[i] { 0.0 } else { 1.0 / a[4] };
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

    /// One Gauss-Seidel sweep on `a x = b`, forward or backward (column by
    /// column, down or up each column). The left and right columns' part of each
    /// row is summed first over the whole column (vectorisable); only the
    /// coupling along the column is sequential.
    fn gauss_seidel(&mut self, forward: bool) {
        let a = &self.soa;
        let mut side = std::mem::take(&mut self.tmp);
        for cc in 0..=self.ec {
            let c = if forward { cc } else { self.ec - cc };
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            {
                let w = Window::new(&self.x, s, n, self.stride);
                let a: [&[f64]; 9] = std::array::from_fn(|j| &a[j][s..s + n]);
                let b = &self.b[s..s + n];
                let side = &mut side[..n];
                for k in 0..n {
                    side[k] = b[k]
                        - (a[0][k] * w.l0[k]
                            + a[1][k] * w.l1[k]
                            + a[2][k] * w.l2[k]
                            + a[6][k] * w.r0[k]
                            + a[7][k] * w.r1[k]
                            + a[8][k] * w.r2[k]);
                }
            }
            // mid[k + 1] is node k of this column; mid[0], mid[n + 1] its ghosts.
            let mid = &mut self.x[s - 1..s + n + 1];
            let (a3, a5, inv) = (&a[3][s..s + n], &a[5][s..s + n], &self.inv_diag[s..s + n]);
            if forward {
                for k in 0..n {
                    mid[k + 1] = (side[k] - a5[k] * mid[k + 2] - a3[k] * mid[k]) * inv[k];
                }
            } else {
                for k in (0..n).rev() {
                    mid[k + 1] = (side[k] - a3[k] * mid[k] - a5[k] * mid[k + 2]) * inv[k];
                }
            }
        }
        self.tmp = side;
    }

    /// r = b - A x over the interior.
    fn residual(&self, r: &mut [f64]) {
        let a = &self.soa;
        for c in 0..=self.ec {
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            let w = Window::new(&self.x, s, n, self.stride);
            let a: [&[f64]; 9] = std::array::from_fn(|j| &a[j][s..s + n]);
            let (b, r) = (&self.b[s..s + n], &mut r[s..s + n]);
            for k in 0..n {
                r[k] = b[k]
                    - (a[0][k] * w.l0[k]
                        + a[1][k] * w.l1[k]
                        + a[2][k] * w.l2[k]
                        + a[3][k] * w.c0[k]
                        + a[4][k] * w.c1[k]
                        + a[5][k] * w.c2[k]
                        + a[6][k] * w.r0[k]
                        + a[7][k] * w.r1[k]
                        + a[8][k] * w.r2[k]);
            }
        }
    }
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

/// The child (sub-position `sr, sc` in its coarse element) piece of `P`:
/// `p[a][I]` = weight of coarse-element node `I` in child node `a`.
fn child_prolongation(sr: usize, sc: usize) -> [[f64; 4]; 4] {
    std::array::from_fn(|a| {
        let (y, x) = (
            (sr + LOCAL[a].0) as f64 / 2.0,
            (sc + LOCAL[a].1) as f64 / 2.0,
        );
        [(1.0 - y) * (1.0 - x), (1.0 - y) * x, y * x, y * (1.0 - x)]
    })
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

/// Multigrid-preconditioned CG for one mesh and one set of held nodes.
pub struct Multigrid {
    rows: usize,
    cols: usize,
    levels: Vec<Level>,
    /// `P^T KE P` for the four child positions.
    child_ke: [[f64; 16]; 4],
    child_p: [[[f64; 4]; 4]; 4],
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
}

/// Stop coarsening when a grid has at most this many nodes.
const COARSEST_NODES: usize = 100;

impl Multigrid {
    /// The hierarchy for a `rows x cols` element mesh; `held[node]` marks nodes held
    /// at 0, `active[e]` elements that conduct.
    pub fn new(rows: usize, cols: usize, held: &[bool], active: &[bool]) -> Multigrid {
        let mut levels = vec![Level::new(rows, cols)];
        loop {
            let l = &levels[levels.len() - 1];
            let (er, ec) = (l.er, l.ec);
            if (er + 1) * (ec + 1) <= COARSEST_NODES || levels.len() >= 24 {
                break;
            }
            let mut next = Level::new(er.div_ceil(2), ec.div_ceil(2));
            next.elem = vec![[0.0; 16]; next.er * next.ec];
            levels.push(next);
        }
        let child_p: [[[f64; 4]; 4]; 4] = std::array::from_fn(|t| child_prolongation(t / 2, t % 2));
        let ke: [f64; 16] = std::array::from_fn(|s| KE[s / 4][s % 4]);
        let child_ke = std::array::from_fn(|t| {
            let mut m = [0.0; 16];
            add_galerkin(&mut m, &ke, &child_p[t]);
            m
        });
        let fine = &mut levels[0];
        let mut held_p = vec![true; fine.x.len()];
        for c in 0..=cols {
            for r in 0..=rows {
                held_p[fine.idx(r, c)] = held[c * (rows + 1) + r];
            }
        }
        fine.fixed.clone_from(&held_p);
        let n = fine.x.len();
        let coarse = &levels[levels.len() - 1];
        let coarse_nodes: Vec<usize> = coarse.columns().flatten().collect();
        let cn = coarse_nodes.len();
        Multigrid {
            rows,
            cols,
            levels,
            child_ke,
            child_p,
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
        }
    }

    /// Grids in the hierarchy.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Rebuilds every level's operator for element conductivities `k`
    /// (row-major; inactive elements are ignored).
    pub fn update(&mut self, k: &[f64]) -> Result<(), String> {
        let (rows, cols) = (self.rows, self.cols);
        // Fine stencil: each node gathers from its four elements.
        {
            let fine = &mut self.levels[0];
            let ke = |r: isize, c: isize| -> f64 {
                if r < 0 || c < 0 || r >= rows as isize || c >= cols as isize {
                    return 0.0;
                }
                let e = r as usize * cols + c as usize;
                if self.active[e] { k[e] } else { 0.0 }
            };
            let (d, h, g) = (KE[0][0], KE[0][1], KE[0][2]);
            for c in 0..=cols {
                for r in 0..=rows {
                    let i = fine.idx(r, c);
                    if self.held[i] {
                        fine.a[i] = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
                        continue;
                    }
                    let (ri, ci) = (r as isize, c as isize);
                    let (nw, ne, sw, se) = (
                        ke(ri - 1, ci - 1),
                        ke(ri - 1, ci),
                        ke(ri, ci - 1),
                        ke(ri, ci),
                    );
                    // Order (dc+1)*3 + (dr+1).
                    let mut s = [
                        g * nw,
                        h * (nw + sw),
                        g * sw,
                        h * (nw + ne),
                        d * (nw + ne + sw + se),
                        h * (sw + se),
                        g * ne,
                        h * (ne + se),
                        g * se,
                    ];
                    let off = fine.offsets();
                    for j in 0..9 {
                        if j != 4 && self.held[(i as isize + off[j]) as usize] {
                            s[j] = 0.0;
                        }
                    }
                    if s[4] <= 0.0 {
                        s = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
                    }
                    fine.a[i] = s;
                }
            }
            fine.finish();
        }
        // Level 1 from the fine elements, then each level from the one above.
        for l in 1..self.levels.len() {
            let (fine_levels, coarse_levels) = self.levels.split_at_mut(l);
            let (fine, coarse) = (&fine_levels[l - 1], &mut coarse_levels[0]);
            for cr in 0..coarse.er {
                for cc in 0..coarse.ec {
                    let mut m = [0.0; 16];
                    for t in 0..4 {
                        let (fr, fc) = (2 * cr + t / 2, 2 * cc + t % 2);
                        if fr >= fine.er || fc >= fine.ec {
                            continue;
                        }
                        if l == 1 {
                            let e = fr * cols + fc;
                            if !self.active[e] {
                                continue;
                            }
                            let held = LOCAL.map(|(dr, dc)| fine.fixed[fine.idx(fr + dr, fc + dc)]);
                            if !held.contains(&true) {
                                for (o, v) in m.iter_mut().zip(&self.child_ke[t]) {
                                    *o += k[e] * v;
                                }
                            } else {
                                let mut child: [f64; 16] =
                                    std::array::from_fn(|s| k[e] * KE[s / 4][s % 4]);
                                for (a, &ha) in held.iter().enumerate() {
                                    if ha {
                                        for b in 0..4 {
                                            child[a * 4 + b] = 0.0;
                                            child[b * 4 + a] = 0.0;
                                        }
                                    }
                                }
                                add_galerkin(&mut m, &child, &self.child_p[t]);
                            }
                        } else {
                            add_galerkin(&mut m, &fine.elem[fr * fine.ec + fc], &self.child_p[t]);
                        }
                    }
                    coarse.elem[cr * coarse.ec + cc] = m;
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
                    l[row * n + pos[nb]] += lv.a[i][j];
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
        if l + 1 == self.levels.len() {
            self.solve_coarsest();
            return;
        }
        {
            let lv = &mut self.levels[l];
            lv.x.fill(0.0);
            lv.gauss_seidel(true);
            let mut r = std::mem::take(&mut lv.r);
            lv.residual(&mut r);
            lv.r = r;
        }
        // Restrict: b_c(R, C) = sum over the 3x3 fine nodes around (2R, 2C).
        {
            let (fl, cl) = self.levels.split_at_mut(l + 1);
            let (fine, coarse) = (&fl[l], &mut cl[0]);
            const W: [f64; 3] = [0.5, 1.0, 0.5];
            for cc in 0..=coarse.ec {
                for cr in 0..=coarse.er {
                    let ci = coarse.idx(cr, cc);
                    if coarse.fixed[ci] {
                        coarse.b[ci] = 0.0;
                        continue;
                    }
                    let mut s = 0.0;
                    for (dc, wc) in W.iter().enumerate() {
                        // Fine column 2cc + dc - 1, padded: may be the low ghost.
                        let fcol = (2 * cc + dc + PAD_LO - 1) * fine.stride;
                        for (dr, wr) in W.iter().enumerate() {
                            s += wc * wr * fine.r[fcol + 2 * cr + dr + PAD_LO - 1];
                        }
                    }
                    coarse.b[ci] = s;
                }
            }
        }
        self.vcycle(l + 1);
        // Prolong and correct, then smooth backwards.
        let (fl, cl) = self.levels.split_at_mut(l + 1);
        let (fine, coarse) = (&mut fl[l], &cl[0]);
        for c in 0..=fine.ec {
            let (c0, c1, wc) = if c % 2 == 0 {
                (c / 2, c / 2, 1.0)
            } else {
                (c / 2, c / 2 + 1, 0.5)
            };
            for r in 0..=fine.er {
                let i = fine.idx(r, c);
                if fine.fixed[i] {
                    continue;
                }
                let (r0, r1, wr) = if r % 2 == 0 {
                    (r / 2, r / 2, 1.0)
                } else {
                    (r / 2, r / 2 + 1, 0.5)
                };
                let e = if r0 == r1 && c0 == c1 {
                    coarse.x[coarse.idx(r0, c0)]
                } else if c0 == c1 {
                    wr * (coarse.x[coarse.idx(r0, c0)] + coarse.x[coarse.idx(r1, c0)])
                } else if r0 == r1 {
                    wc * (coarse.x[coarse.idx(r0, c0)] + coarse.x[coarse.idx(r0, c1)])
                } else {
                    0.25 * (coarse.x[coarse.idx(r0, c0)]
                        + coarse.x[coarse.idx(r1, c0)]
                        + coarse.x[coarse.idx(r0, c1)]
                        + coarse.x[coarse.idx(r1, c1)])
                };
                fine.x[i] += e;
            }
        }
        fine.gauss_seidel(false);
    }

    /// The preconditioner: z = M^-1 r (one V-cycle from 0).
    fn precondition(&mut self) {
        let r = std::mem::take(&mut self.r);
        self.levels[0].b.copy_from_slice(&r);
        self.r = r;
        self.vcycle(0);
        self.z.copy_from_slice(&self.levels[0].x);
    }

    /// Solves `A u = f` by PCG, warm-started from `u` (node arrays, held nodes 0),
    /// until `|r| <= rel_tol |f|` or `max_iter`. `cancelled` is asked between
    /// iterations.
    pub fn solve(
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
        let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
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
                for ((u, r), (p, q)) in self
                    .u
                    .iter_mut()
                    .zip(self.r.iter_mut())
                    .zip(self.p.iter().zip(&self.q))
                {
                    *u += alpha * p;
                    *r -= alpha * q;
                }
                if dot(&self.r, &self.r).sqrt() <= rel_tol * fnorm {
                    converged = true;
                    break;
                }
                self.precondition();
                let rz_new = dot(&self.r, &self.z);
                let beta = rz_new / rz;
                rz = rz_new;
                for (p, z) in self.p.iter_mut().zip(&self.z) {
                    *p = z + beta * *p;
                }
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
        for &(rows, cols) in &[(7, 5), (40, 40), (33, 61), (64, 17)] {
            let ne = rows * cols;
            let nodes = (rows + 1) * (cols + 1);
            let active: Vec<bool> = (0..ne).map(|_| lcg(&mut st) > 0.1).collect();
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
                held[n] = !touched[n] || n == 0 || n == rows + 2;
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
            let mut mg = Multigrid::new(rows, cols, &held, &active);
            mg.update(&k).unwrap();
            let mut u = vec![0.0; nodes];
            let out = mg.solve(&f, &mut u, 1e-12, 200, &mut || false);
            assert_eq!(out, CgOutcome::Converged, "{rows}x{cols}");
            let scale = uf.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (n, &un) in u.iter().enumerate() {
                let want = sys.free(n).map_or(0.0, |i| uf[i]);
                assert!(
                    (un - want).abs() <= 1e-8 * scale,
                    "{rows}x{cols} node {n}: {un} vs {want}"
                );
            }
        }
    }
}
