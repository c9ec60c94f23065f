//! One grid of the hierarchy: its 9-point stencil over a padded node grid,
//! the operator, the Gauss-Seidel sweeps and the residual.

use super::super::SolverError;
use super::super::kernels::{CHECKED_BLOCK, blocks, parallel_len, simd};
use crate::planner::tom::fe::KE;
use rayon::prelude::*;

/// The hierarchy's number type: single precision. The hierarchy is only
/// CG's preconditioner (CG's vectors, its products `A p` and its stopping
/// rule stay in double precision, see [`Level::apply_wide`]), and its
/// passes are bound by memory traffic: half the bytes a value halves the
/// hierarchy's memory and the time of its passes.
pub(super) type Real = f32;

/// The element conduction matrix's entry `(a, b)` in [`Real`].
#[inline(always)]
pub(super) fn ke(a: usize, b: usize) -> Real {
    KE[a][b] as Real
}

/// The two precisions the element arithmetic below runs in: the hierarchy's
/// ([`Real`]) and CG's (`f64`), with the same operations in the same order.
pub(super) trait Value:
    Copy + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self>
{
    /// `KE`'s diagonal, edge and corner entries `(d, h, g)` in this precision.
    fn ke_entries() -> (Self, Self, Self);
}

impl Value for f32 {
    fn ke_entries() -> (f32, f32, f32) {
        (KE[0][0] as f32, KE[0][1] as f32, KE[0][2] as f32)
    }
}

impl Value for f64 {
    fn ke_entries() -> (f64, f64, f64) {
        (KE[0][0], KE[0][1], KE[0][2])
    }
}

/// The first stencil entry stored (see [`Level::soa`]).
pub(super) const KEPT: usize = 4;

/// 1 at a free node, 0 elsewhere, from its inverse diagonal (see
/// [`Level::is_free`]): the factor that keeps a pass's output 0 off the
/// free nodes.
#[inline(always)]
pub(super) fn free_mask(inv_diag: Real) -> Real {
    if inv_diag > 0.0 { 1.0 } else { 0.0 }
}

/// Low-side ghost layers of every padded grid (one), high side two (so the
/// restriction's 3x3 gather never leaves the array for odd sizes).
pub(super) const PAD_LO: usize = 1;
pub(super) const PAD_HI: usize = 2;

/// Local node positions (dr, dc) of an element's nodes TL, TR, BR, BL.
pub(super) const LOCAL: [(usize, usize); 4] = [(0, 0), (0, 1), (1, 1), (1, 0)];

/// `n` zeros whose pages are touched here, in blocks with `cancelled` asked
/// between them, rather than by the first pass that uses them: their
/// first-touch faults (on a 4080x4080 map 0.5 GB for the first coarse grid
/// alone, ~0.15 s) then fall where a cancel is heard, not inside a V-cycle.
/// One write a page: the kernel zeroes the page as it maps it.
pub(super) fn zeroed<T: Clone + Default>(
    n: usize,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<Vec<T>, SolverError> {
    if cancelled() {
        return Err(SolverError::Cancelled);
    }
    let mut v = vec![T::default(); n];
    let size = std::mem::size_of::<T>().max(1);
    let per_page = (4096 / size).max(1);
    // Blocks of 8 MB.
    let per_block = (CHECKED_BLOCK * 8 / size).max(1);
    for block in blocks(n, per_block) {
        for i in block.step_by(per_page) {
            v[i] = T::default();
        }
        if cancelled() {
            return Err(SolverError::Cancelled);
        }
    }
    Ok(v)
}

/// One grid of the hierarchy.
pub(super) struct Level {
    /// Element rows and columns.
    pub(super) er: usize,
    pub(super) ec: usize,
    /// Padded node-grid stride (rows of nodes plus ghosts).
    pub(super) stride: usize,
    /// The 9-point stencil, one array per entry `(dc+1)*3 + (dr+1)` over the
    /// padded nodes (for the sweeps), and the inverse diagonal (0 at held
    /// nodes, which so stay 0). The stencil is symmetric, so only the centre
    /// and the couplings to the nodes after a node (below it, and the column
    /// to its right: entries 4 to 8) are stored; entry `j < 4` of node `i` is
    /// entry `8 - j` of the node before it ([`Level::stencil_slices`]): 16
    /// bytes a coarse node less. Entries 0 to 3 are empty. A held node's
    /// row is the identity, whatever its shared entries hold (see
    /// [`Level::stencil_column`]).
    pub(super) soa: [Vec<Real>; 9],
    pub(super) inv_diag: Vec<Real>,
    /// One column's worth of scratch for the sweeps and the transfers.
    pub(super) tmp: Vec<Real>,
    /// Two more for the sweeps' two-node steps.
    pub(super) pair_b: Vec<Real>,
    pub(super) pair_m: Vec<Real>,
    /// The sweeps' scratch: one column's coupling to the node just updated,
    /// scaled by the inverse diagonal (made as the column is swept rather
    /// than stored for the whole grid: 8 bytes a coarse node less).
    pub(super) coupling: Vec<Real>,
    /// Nodes held at 0 (and ghosts).
    pub(super) fixed: Vec<bool>,
    /// Element matrices (row-major elements, 4x4 row-major): every level
    /// from 1 with operator-dependent weights, from 2 with bilinear ones
    /// (the first coarse grid's are made as needed, see
    /// `Multigrid::first_coarse_level`).
    pub(super) elem: Vec<[Real; 16]>,
    /// The finest level of a hierarchy: each element's conductivity, stored at
    /// its top-left node's padded index (0 for ghosts and insulating elements).
    /// Its sweeps build the 9-point stencil from these on the fly, reading one
    /// array where the stored stencil needs nine: the passes are bound by memory
    /// traffic, not arithmetic. Empty on coarse levels (their Galerkin stencils
    /// are no longer element-wise `k KE`), which use `a`/`soa`.
    pub(super) kel: Vec<f64>,
    /// Operator-dependent interpolation only: each node's weights towards
    /// the (up to) four coarse nodes around it, `(R, C)`, `(R, C + 1)`,
    /// `(R + 1, C)`, `(R + 1, C + 1)` with `R = r / 2`, `C = c / 2`; 0 at
    /// held nodes and ghosts. Empty on the coarsest level and with bilinear
    /// interpolation.
    pub(super) pw: [Vec<Real>; 4],
    /// Solution, right-hand side and residual of this level's correction (on
    /// the finest level the solution is CG's preconditioned residual, which
    /// CG reads from here, widened, and the right-hand side is `b_wide`).
    pub(super) x: Vec<Real>,
    pub(super) b: Vec<Real>,
    /// The finest level's right-hand side: CG's residual itself (double
    /// precision, read rounded to single), lent for each cycle
    /// (`Problem::precondition`), so that level stores no `b` (4 bytes a node
    /// less) and no pass copies it. Empty on coarse levels.
    pub(super) b_wide: Vec<f64>,
    pub(super) r: Vec<Real>,
}

impl Level {
    /// A level with a stored stencil, or (`elementwise`) one that keeps only
    /// element conductivities (see [`Level::kel`]). `cancelled` is asked
    /// while its arrays are written (see [`zeroed`]).
    pub(super) fn new(
        er: usize,
        ec: usize,
        elementwise: bool,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<Level, SolverError> {
        let stride = er + 1 + PAD_LO + PAD_HI;
        let len = stride * (ec + 1 + PAD_LO + PAD_HI);
        let stored = if elementwise { 0 } else { len };
        // Double precision: CG's products are made from them (`apply_wide`).
        let kel = zeroed::<f64>(if elementwise { len } else { 0 }, cancelled)?;
        let mut zeros = |n: usize| zeroed(n, cancelled);
        let mut soa: [Vec<Real>; 9] = Default::default();
        for entry in &mut soa[KEPT..] {
            *entry = zeros(stored)?;
        }
        // Every level has its own solution; the coarse levels their own
        // right-hand side (the finest level's is CG's residual, lent).
        let own_vectors = len;
        Ok(Level {
            er,
            ec,
            stride,
            soa,
            kel,
            inv_diag: zeros(len)?,
            tmp: zeros(stride.max(er + 2))?,
            pair_b: zeros(stride)?,
            pair_m: zeros(stride)?,
            coupling: zeros(stride)?,
            fixed: vec![true; len],
            elem: Vec::new(),
            pw: std::array::from_fn(|_| Vec::new()),
            x: zeros(own_vectors)?,
            b: zeros(if elementwise { 0 } else { own_vectors })?,
            b_wide: Vec::new(),
            r: zeros(len)?,
        })
    }

    /// Node `i`'s 9-point stencil row in double precision, for the coarsest
    /// grid's dense factor: the stored one, or on the finest level the one
    /// from its conductivities (couplings to nodes that are not free left
    /// out, an identity row at such a node).
    pub(super) fn wide_stencil(&self, i: usize) -> [f64; 9] {
        if self.kel.is_empty() {
            return self.stencil_row(i).map(f64::from);
        }
        let mut row = [0.0; 9];
        if !self.is_free(i) {
            row[4] = 1.0;
            return row;
        }
        let s = self.stride;
        let (nw, sw, ne, se) = (
            self.kel[i - s - 1],
            self.kel[i - s],
            self.kel[i - 1],
            self.kel[i],
        );
        row = element_stencil(nw, ne, sw, se);
        for (j, o) in self.offsets().into_iter().enumerate() {
            if j != 4 && !self.is_free((i as isize + o) as usize) {
                row[j] = 0.0;
            }
        }
        row
    }

    /// The stored stencil's entries for the `n` nodes from padded index `s`:
    /// entries 4 to 8 as stored, entry `j < 4` (the coupling to the node
    /// before) as entry `8 - j` of that node. A held node's slices may hold
    /// its free neighbours' couplings: a pass that writes held rows masks
    /// them ([`free_mask`]).
    #[inline(always)]
    pub(super) fn stencil_slices(&self, s: usize, n: usize) -> [&[Real]; 9] {
        let st = self.stride;
        let before = [s - st - 1, s - st, s - st + 1, s - 1];
        std::array::from_fn(|j| {
            if j < KEPT {
                &self.soa[8 - j][before[j]..before[j] + n]
            } else {
                &self.soa[j][s..s + n]
            }
        })
    }

    /// Node `i`'s row of the stored stencil (the identity at a held node).
    pub(super) fn stencil_row(&self, i: usize) -> [Real; 9] {
        if self.fixed[i] {
            return [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        }
        let offsets = self.offsets();
        std::array::from_fn(|j| {
            if j < KEPT {
                self.soa[8 - j][i.wrapping_add_signed(offsets[j])]
            } else {
                self.soa[j][i]
            }
        })
    }

    /// Whether node `i` is free: its inverse diagonal is positive (0 at
    /// held nodes, ghosts and nodes no conducting element touches), so no
    /// mask of its own is stored (4 bytes a node).
    #[inline(always)]
    pub(super) fn is_free(&self, i: usize) -> bool {
        self.inv_diag[i] > 0.0
    }

    /// Length of every padded array of this grid.
    pub(super) fn len(&self) -> usize {
        self.stride * (self.ec + 1 + PAD_LO + PAD_HI)
    }

    /// Padded index of node (r, c).
    #[inline(always)]
    pub(super) fn idx(&self, r: usize, c: usize) -> usize {
        (c + PAD_LO) * self.stride + r + PAD_LO
    }

    /// Stencil offsets in the padded array, in stencil order.
    pub(super) fn offsets(&self) -> [isize; 9] {
        let s = self.stride as isize;
        std::array::from_fn(|j| (j as isize / 3 - 1) * s + (j as isize % 3 - 1))
    }

    /// Interior (non-ghost) padded indices, column by column.
    pub(super) fn columns(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        (0..=self.ec).map(move |c| {
            let s = self.idx(0, c);
            s..s + self.er + 1
        })
    }

    /// The stencil from the stored element matrices, gathered node by
    /// node from the (up to) four elements around it straight into the
    /// per-entry arrays; nodes no element couples become held nodes with an
    /// identity row. `cancelled` is asked between blocks of columns (on a grid of 4
    /// million nodes the whole pass takes ~450 ms).
    pub(super) fn stencil_from_elements(
        &mut self,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        let per_block = (CHECKED_BLOCK / (self.er + 1)).max(1);
        let elem = std::mem::take(&mut self.elem);
        let ec = self.ec;
        for columns in blocks(self.ec + 1, per_block) {
            simd(
                #[inline(always)]
                || {
                    for c in columns {
                        self.stencil_column(c, |r, e| &elem[r * ec + e]);
                    }
                },
            );
            if cancelled() {
                self.elem = elem;
                return Err(SolverError::Cancelled);
            }
        }
        self.elem = elem;
        self.finish_in_blocks(cancelled)
    }

    /// Once the stencil is made: the inverse diagonal
    /// ([`Level::finish_range`]); in blocks, `cancelled` asked between them.
    pub(super) fn finish_in_blocks(
        &mut self,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        for range in blocks(self.inv_diag.len(), CHECKED_BLOCK) {
            self.finish_range(range);
            if cancelled() {
                return Err(SolverError::Cancelled);
            }
        }
        Ok(())
    }

    /// The stencil at the nodes of node column `c`, from the element
    /// matrices `elem(row, column)` of element columns `c - 1` and `c` (the
    /// first coarse grid hands them over as it makes them, two columns at a
    /// time, rather than storing them all).
    #[inline(always)]
    pub(super) fn stencil_column<'e>(
        &mut self,
        c: usize,
        elem: impl Fn(usize, usize) -> &'e [Real; 16],
    ) {
        // The elements around a node: (element row, column offset, the node's
        // local index in it).
        const AROUND: [(usize, usize, usize); 4] = [(0, 0, 2), (0, 1, 3), (1, 0, 1), (1, 1, 0)];
        let offsets = self.offsets();
        {
            for r in 0..=self.er {
                let mut st = [0.0; 9];
                for &(pr, pc, i) in &AROUND {
                    // Element (r - 1 + pr, c - 1 + pc), if inside the grid.
                    let (er, ec) = ((r + pr).wrapping_sub(1), (c + pc).wrapping_sub(1));
                    if er >= self.er || ec >= self.ec {
                        continue;
                    }
                    let m = elem(er, ec);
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
                for (entry, &v) in self.soa[KEPT..].iter_mut().zip(&st[KEPT..]) {
                    entry[node] = v;
                }
                // The couplings to the nodes before this one (made already)
                // share their entries: where both nodes are free, the mean of
                // the two ways (a Galerkin product sums (I, J) and (J, I) in
                // different orders, ~1e-7 apart in single precision, and CG
                // needs a symmetric preconditioner); where only this one is,
                // its own (a held node's row is the identity, and readers
                // mask it so).
                if free {
                    for (j, o) in offsets.into_iter().enumerate().take(KEPT) {
                        let nb = node.wrapping_add_signed(o);
                        let shared = &mut self.soa[8 - j][nb];
                        *shared = if self.fixed[nb] {
                            st[j]
                        } else {
                            0.5 * (st[j] + *shared)
                        };
                    }
                }
            }
        }
    }

    /// The inverse diagonal (0 off the free nodes, see [`Level::is_free`])
    /// over these padded entries, from the stencil.
    pub(super) fn finish_range(&mut self, range: std::ops::Range<usize>) {
        for i in range {
            self.inv_diag[i] = if self.fixed[i] {
                0.0
            } else {
                1.0 / self.soa[4][i]
            };
        }
    }

    /// The padded index range of column `c` (interior rows only).
    #[inline(always)]
    pub(super) fn col_range(&self, c: usize) -> std::ops::Range<usize> {
        let s = self.idx(0, c);
        s..s + self.er + 1
    }

    /// Whether this grid's column passes share their columns between threads
    /// (see [`super::super::kernels::PARALLEL_LEN`]).
    pub(super) fn parallel(&self) -> bool {
        self.len() >= parallel_len()
    }

    /// Runs `f(scratch, c, column)` for every interior column `c`, `column`
    /// being that column's interior entries of `out` (a padded array); on
    /// big grids the columns are shared between threads, each with its own
    /// `scratch` from `init`. Each column's values are the same either way.
    #[inline(always)]
    pub(super) fn each_column<S, T: Send>(
        &self,
        out: &mut [T],
        init: impl Fn() -> S + Sync + Send,
        f: impl Fn(&mut S, usize, &mut [T]) + Sync + Send,
    ) {
        self.each_column_in(0..self.ec + 1, out, init, f);
    }

    /// [`Level::each_column`] in blocks of columns (about [`CHECKED_BLOCK`]
    /// entries), `cancelled` asked after each (a whole pass over 16 million
    /// nodes takes 50-200 ms).
    #[inline(always)]
    pub(super) fn each_column_checked<S, T: Send>(
        &self,
        out: &mut [T],
        init: impl Fn() -> S + Sync + Send,
        f: impl Fn(&mut S, usize, &mut [T]) + Sync + Send,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        for columns in blocks(self.ec + 1, (CHECKED_BLOCK / (self.er + 1)).max(1)) {
            self.each_column_in(columns, out, &init, &f);
            if cancelled() {
                return Err(SolverError::Cancelled);
            }
        }
        Ok(())
    }

    /// [`Level::each_column`] over the interior columns in `columns`.
    #[inline(always)]
    pub(super) fn each_column_in<S, T: Send>(
        &self,
        columns: std::ops::Range<usize>,
        out: &mut [T],
        init: impl Fn() -> S + Sync + Send,
        f: impl Fn(&mut S, usize, &mut [T]) + Sync + Send,
    ) {
        let n = self.er + 1;
        if self.parallel() {
            out.par_chunks_mut(self.stride)
                .enumerate()
                .skip(PAD_LO + columns.start)
                .take(columns.len())
                .with_min_len(16)
                .for_each_init(init, |scratch, (pc, col)| {
                    simd(
                        #[inline(always)]
                        || f(scratch, pc - PAD_LO, &mut col[PAD_LO..PAD_LO + n]),
                    )
                });
        } else {
            let mut scratch = init();
            simd(
                #[inline(always)]
                || {
                    for c in columns {
                        let s = self.idx(0, c);
                        f(&mut scratch, c, &mut out[s..s + n]);
                    }
                },
            );
        }
    }

    /// CG's product `y = A x` on the finest level, in double precision
    /// from its double-precision conductivities, on CG's vectors: CG solves
    /// the leg's system as exactly as with a double-precision hierarchy.
    pub(super) fn apply_wide(&self, x: &[f64], y: &mut [f64]) {
        self.each_column(
            y,
            || (),
            #[inline(always)]
            |_, c, y| self.product_wide(x, self.idx(0, c), y),
        );
    }

    /// [`Level::apply_wide`] on the stretch `y` of the padded product that
    /// starts at index `start` (ghosts 0): node for node the same values.
    pub(super) fn apply_wide_from(&self, x: &[f64], start: usize, y: &mut [f64]) {
        y.fill(0.0);
        let (n, end) = (self.er + 1, start + y.len());
        let first = (start / self.stride).saturating_sub(PAD_LO);
        let last = (end.div_ceil(self.stride)).min(self.ec + 1);
        simd(
            #[inline(always)]
            || {
                for c in first..last {
                    let s = self.idx(0, c);
                    let (a, b) = (s.max(start), (s + n).min(end));
                    if a < b {
                        self.product_wide(x, a, &mut y[a - start..b - start]);
                    }
                }
            },
        );
    }

    /// `y = (A x)[s..s + y.len()]` for a stretch of one column's interior.
    #[inline(always)]
    fn product_wide(&self, x: &[f64], s: usize, y: &mut [f64]) {
        let n = y.len();
        let w = Window::new(x, s, n, self.stride);
        let e = Elements::new(&self.kel, s, n, self.stride);
        let inv_diag = &self.inv_diag[s..s + n];
        for k in 0..n {
            let (t, up, down, diag) = e.couplings_wide(&w, k);
            y[k] = (t + up * w.c0[k] + down * w.c2[k] + diag * w.c1[k])
                * f64::from(free_mask(inv_diag[k]));
        }
    }

    /// y = A x over the interior from the stored stencil (held rows give x
    /// there, which is 0): a coarse level's residual on a W-cycle's second
    /// visit (the finest level's residuals are `-U x` after its first
    /// sweep, and CG's products are [`Level::apply_wide`]).
    pub(super) fn apply(&self, x: &[Real], y: &mut [Real]) {
        self.each_column(
            y,
            || (),
            #[inline(always)]
            |_, c, y| {
                let (s, n) = (self.idx(0, c), y.len());
                let w = Window::new(x, s, n, self.stride);
                let a = self.stencil_slices(s, n);
                let inv = &self.inv_diag[s..s + n];
                for k in 0..n {
                    y[k] = (a[0][k] * w.l0[k]
                        + a[1][k] * w.l1[k]
                        + a[2][k] * w.l2[k]
                        + a[3][k] * w.c0[k]
                        + a[4][k] * w.c1[k]
                        + a[5][k] * w.c2[k]
                        + a[6][k] * w.r0[k]
                        + a[7][k] * w.r1[k]
                        + a[8][k] * w.r2[k])
                        * free_mask(inv[k]);
                }
            },
        );
    }

    /// One Gauss-Seidel sweep on `a x = b`, forward or backward (column by
    /// column, down or up each column). Everything but the coupling to the node
    /// just updated (above going down, below going up) is summed first over the
    /// whole column and scaled by the inverse diagonal (vectorisable); the
    /// sequential part is one multiply-add per two nodes.
    pub(super) fn gauss_seidel(&mut self, forward: bool) {
        if !forward && self.parallel() {
            self.sweep_split_backward();
        } else if self.kel.is_empty() {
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
    pub(super) fn gauss_seidel_body(&mut self, forward: bool) {
        let mut side = std::mem::take(&mut self.tmp);
        let mut coupling = std::mem::take(&mut self.coupling);
        for cc in 0..=self.ec {
            let c = if forward { cc } else { self.ec - cc };
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            {
                let w = Window::new(&self.x, s, n, self.stride);
                let a = self.stencil_slices(s, n);
                let (b, inv) = (&self.b[s..s + n], &self.inv_diag[s..s + n]);
                let (side, coupling) = (&mut side[..n], &mut coupling[..n]);
                // The old value of the node not yet updated in this column,
                // and the coupling to the one just updated.
                let (a_old, x_old, a_new) = if forward {
                    (a[5], w.c2, a[3])
                } else {
                    (a[3], w.c0, a[5])
                };
                for k in 0..n {
                    coupling[k] = a_new[k] * inv[k];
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

    /// `gauss_seidel` from the element conductivities.
    #[inline(always)]
    pub(super) fn gauss_seidel_elementwise_body(&mut self, forward: bool) {
        let mut side = std::mem::take(&mut self.tmp);
        let mut coupling = std::mem::take(&mut self.coupling);
        for cc in 0..=self.ec {
            let c = if forward { cc } else { self.ec - cc };
            let rg = self.col_range(c);
            let (s, n) = (rg.start, rg.len());
            {
                let w = Window::new(&self.x, s, n, self.stride);
                let e = Elements::new(&self.kel, s, n, self.stride);
                let (b, inv) = (&self.b_wide[s..s + n], &self.inv_diag[s..s + n]);
                let (side, coupling) = (&mut side[..n], &mut coupling[..n]);
                for k in 0..n {
                    let (t, up, down, _) = e.couplings(&w, k);
                    // The old value of the node not yet updated in this column.
                    let (old, new) = if forward {
                        (down * w.c2[k], up)
                    } else {
                        (up * w.c0[k], down)
                    };
                    side[k] = (b[k] as Real - (t + old)) * inv[k];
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
    pub(super) fn gauss_seidel_from_zero(&mut self) {
        if self.parallel() {
            self.sweep_split_from_zero();
        } else if self.kel.is_empty() {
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
    pub(super) fn gauss_seidel_from_zero_body(&mut self) {
        let mut side = std::mem::take(&mut self.tmp);
        let mut coupling = std::mem::take(&mut self.coupling);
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
                let a = self.stencil_slices(s, n);
                let (a0, a1, a2, a3) = (a[0], a[1], a[2], a[3]);
                let (b, inv) = (&self.b[s..s + n], &self.inv_diag[s..s + n]);
                let (side, coupling) = (&mut side[..n], &mut coupling[..n]);
                for k in 0..n {
                    side[k] = (b[k] - (a0[k] * l0[k] + a1[k] * l1[k] + a2[k] * l2[k])) * inv[k];
                    coupling[k] = a3[k] * inv[k];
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

    #[inline(always)]
    pub(super) fn gauss_seidel_from_zero_elementwise_body(&mut self) {
        let (d, h, g) = (ke(0, 0), ke(0, 1), ke(0, 2));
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
                let (b, inv) = (&self.b_wide[s..s + n], &self.inv_diag[s..s + n]);
                let (side, coupling) = (&mut side[..n], &mut coupling[..n]);
                for k in 0..n {
                    let (nw, sw, ne) = (e.nw[k] as Real, e.sw[k] as Real, e.ne[k] as Real);
                    let left = g * (nw * l0[k] + sw * l2[k]) + h * (nw + sw) * l1[k];
                    side[k] = (b[k] as Real - left) * inv[k];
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
    pub(super) fn residual_after_forward(&self, r: &mut [Real]) {
        if self.kel.is_empty() {
            self.residual_after_forward_body(r);
        } else {
            self.residual_after_forward_elementwise_body(r);
        }
        if self.parallel() {
            self.residual_at_cut(r);
        }
    }

    #[inline(always)]
    pub(super) fn residual_after_forward_body(&self, r: &mut [Real]) {
        let st = self.stride;
        self.each_column(
            r,
            || (),
            #[inline(always)]
            |_, c, r| {
                let (s, n) = (self.idx(0, c), r.len());
                let w = Window::new(&self.x, s, n, st);
                let a = self.stencil_slices(s, n);
                let (a5, a6, a7, a8) = (a[5], a[6], a[7], a[8]);
                let inv = &self.inv_diag[s..s + n];
                for k in 0..n {
                    r[k] = -(a5[k] * w.c2[k] + a6[k] * w.r0[k] + a7[k] * w.r1[k] + a8[k] * w.r2[k])
                        * free_mask(inv[k]);
                }
            },
        );
    }

    #[inline(always)]
    pub(super) fn residual_after_forward_elementwise_body(&self, r: &mut [Real]) {
        let (h, g) = (ke(0, 1), ke(0, 2));
        let st = self.stride;
        self.each_column(
            r,
            || (),
            #[inline(always)]
            |_, c, r| {
                let (s, n) = (self.idx(0, c), r.len());
                let w = Window::new(&self.x, s, n, st);
                let e = Elements::new(&self.kel, s, n, st);
                let inv_diag = &self.inv_diag[s..s + n];
                for k in 0..n {
                    let (sw, ne, se) = (e.sw[k] as Real, e.ne[k] as Real, e.se[k] as Real);
                    let u = g * (ne * w.r0[k] + se * w.r2[k])
                        + h * ((ne + se) * w.r1[k] + (sw + se) * w.c2[k]);
                    r[k] = -u * free_mask(inv_diag[k]);
                }
            },
        );
    }
}

/// A node's 9-point stencil (order `(dc+1)*3 + (dr+1)`) from the
/// conductivities of its four elements, each contributing `k KE`.
#[inline(always)]
pub(super) fn element_stencil<T: Value>(nw: T, ne: T, sw: T, se: T) -> [T; 9] {
    let (d, h, g) = T::ke_entries();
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
pub(super) fn sweep_column(
    forward: bool,
    side: &[Real],
    coupling: &[Real],
    pb: &mut [Real],
    pm: &mut [Real],
    mid: &mut [Real],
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
pub(super) struct Elements<'a> {
    pub(super) nw: &'a [f64],
    pub(super) sw: &'a [f64],
    pub(super) ne: &'a [f64],
    pub(super) se: &'a [f64],
}

impl<'a> Elements<'a> {
    #[inline(always)]
    pub(super) fn new(kel: &'a [f64], s: usize, n: usize, stride: usize) -> Elements<'a> {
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
    pub(super) fn couplings(&self, w: &Window<'_>, k: usize) -> (Real, Real, Real, Real) {
        let at = |v: &[f64]| v[k] as Real;
        couplings_of((at(self.nw), at(self.sw), at(self.ne), at(self.se)), w, k)
    }

    /// [`Elements::couplings`] in double precision (CG's products).
    #[inline(always)]
    pub(super) fn couplings_wide(&self, w: &Window<'_, f64>, k: usize) -> (f64, f64, f64, f64) {
        couplings_of((self.nw[k], self.sw[k], self.ne[k], self.se[k]), w, k)
    }
}

/// [`Elements::couplings`] in either precision: from the four element
/// conductivities `(nw, sw, ne, se)` around node `k` of the window.
#[inline(always)]
fn couplings_of<T: Value>(
    (nw, sw, ne, se): (T, T, T, T),
    w: &Window<'_, T>,
    k: usize,
) -> (T, T, T, T) {
    let (d, h, g) = T::ke_entries();
    let sides = g * (nw * w.l0[k] + sw * w.l2[k] + ne * w.r0[k] + se * w.r2[k])
        + h * ((nw + sw) * w.l1[k] + (ne + se) * w.r1[k]);
    (sides, h * (nw + ne), h * (sw + se), d * (nw + ne + sw + se))
}

/// The 3x3 neighbourhood of a column of `n` nodes starting at padded index `s`:
/// nine slices of length `n` (left, centre, right column; above, at, below),
/// of the hierarchy's values or (for CG's products) of CG's.
pub(super) struct Window<'a, T = Real> {
    pub(super) l0: &'a [T],
    pub(super) l1: &'a [T],
    pub(super) l2: &'a [T],
    pub(super) c0: &'a [T],
    pub(super) c1: &'a [T],
    pub(super) c2: &'a [T],
    pub(super) r0: &'a [T],
    pub(super) r1: &'a [T],
    pub(super) r2: &'a [T],
}

impl<'a, T> Window<'a, T> {
    /// The window of a column's `n` interior nodes from the three padded
    /// columns around it (each a whole column, ghosts included).
    #[inline(always)]
    pub(super) fn of_columns(left: &'a [T], mid: &'a [T], right: &'a [T], n: usize) -> Self {
        let at = |col: &'a [T], o: usize| &col[PAD_LO + o - 1..PAD_LO + o - 1 + n];
        Window {
            l0: at(left, 0),
            l1: at(left, 1),
            l2: at(left, 2),
            c0: at(mid, 0),
            c1: at(mid, 1),
            c2: at(mid, 2),
            r0: at(right, 0),
            r1: at(right, 1),
            r2: at(right, 2),
        }
    }

    #[inline(always)]
    pub(super) fn new(x: &'a [T], s: usize, n: usize, stride: usize) -> Self {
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
