//! The direct solver: the sparsity pattern and a nested-dissection ordering
//! built once per leg, the values rewritten and the sparse Cholesky factor
//! (faer) made again each iteration; a big factorisation runs on a worker
//! thread so that a cancel is honoured while it runs. CG preconditioned by
//! the last factor ([`LinearSolver::Recycled`](crate::planner::tom::fe::LinearSolver::Recycled))
//! is [`super::cg`]'s.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side, Spec};

use super::SolverError;
use super::cg::{CgError, CgInfo, Preconditioned, Problem, Vectors, conjugate_gradient};
use crate::planner::tom::fe::KE;

const FIXED: u32 = u32::MAX;

/// The assembled system for one mesh: pattern, numbering, factor storage.
pub struct System {
    /// Elements across: columns (the study's `nelx`).
    pub cols: usize,
    /// Elements down: rows (the study's `nely`).
    pub rows: usize,
    /// Free-dof number of every node, or `u32::MAX` for eliminated nodes.
    free_of_node: Vec<u32>,
    /// Assembly as a gather: the contributions to `values[j]` are
    /// `contrib_elem[i]`, `contrib_ke[i]` (an index into KE) for `i` in
    /// `contrib_ptr[j]..contrib_ptr[j + 1]`, in element order, so the sums are
    /// the same as a scatter over elements, written sequentially.
    contrib_ptr: Vec<u32>,
    contrib_elem: Vec<u32>,
    contrib_ke: Vec<u8>,
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    /// Upper-triangle values of K over the free dofs, rewritten every iteration.
    values: Vec<f64>,
    symbolic: SymbolicCholesky<u32>,
    l_values: Vec<f64>,
    factor_stack: MemBuffer,
    solve_stack: MemBuffer,
    has_factor: bool,
    /// Unknowns (free dofs).
    pub n: usize,
    /// CG's vectors, for the recycled factor's solves (allocated at the first).
    cg: Vectors,
    /// Numeric factorisations done so far.
    pub factorisations: usize,
}

impl System {
    /// Builds the pattern for a `rows x cols` mesh. `eliminated[node]` marks nodes held
    /// at 0 (the start element's nodes, and in `auto` mode nodes not reachable through
    /// conducting elements); `active[e]` marks elements that conduct at all.
    pub fn new(
        rows: usize,
        cols: usize,
        eliminated: &[bool],
        active: &[bool],
    ) -> Result<System, SolverError> {
        let nodes = (rows + 1) * (cols + 1);
        let mut free_of_node = vec![FIXED; nodes];
        let mut n = 0u32;
        for (node, f) in free_of_node.iter_mut().enumerate() {
            if !eliminated[node] {
                *f = n;
                n += 1;
            }
        }
        let n = n as usize;
        // The four nodes (TL, TR, BR, BL) of each conducting element, made on
        // the fly: nothing here is sized by the whole map but the node
        // numbering (on a walled-off map most elements do not conduct, and
        // these set-up arrays were the run's peak memory).
        let e1 = (rows + 1) as u32;
        let conducting = || {
            (0..rows * cols).filter(|&e| active[e]).map(move |e| {
                let (r, c) = (e / cols, e % cols);
                let tl = (c * (rows + 1) + r) as u32;
                (e, [tl, tl + e1, tl + e1 + 1, tl + 1])
            })
        };
        let count = active.iter().filter(|&&a| a).count();
        // Upper-triangle pattern: per column, its rows.
        let mut entries: Vec<(u32, u32)> = Vec::with_capacity(count * 10 + n);
        for (_, nodes_e) in conducting() {
            for &a in &nodes_e {
                for &b in &nodes_e {
                    let (fa, fb) = (free_of_node[a as usize], free_of_node[b as usize]);
                    if fa != FIXED && fb != FIXED && fa <= fb {
                        entries.push((fb, fa)); // (col, row)
                    }
                }
            }
        }
        // Every free dof keeps a diagonal entry, so K stays square and definite.
        entries.extend((0..n as u32).map(|i| (i, i)));
        entries.sort_unstable();
        entries.dedup();
        let mut col_ptr = vec![0u32; n + 1];
        let mut row_idx = Vec::with_capacity(entries.len());
        for &(col, row) in &entries {
            col_ptr[col as usize + 1] += 1;
            row_idx.push(row);
        }
        drop(entries);
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let find = |row: u32, col: u32| -> u32 {
            let (s, t) = (
                col_ptr[col as usize] as usize,
                col_ptr[col as usize + 1] as usize,
            );
            match row_idx[s..t].binary_search(&row) {
                Ok(k) => (s + k) as u32,
                Err(_) => FIXED,
            }
        };
        // Each conducting element's slots in `values` (local index a*4 + b),
        // visited twice: once to count per slot, once to fill.
        let slots = |mut visit: Box<dyn FnMut(usize, usize, u32) + '_>| {
            for (e, nodes_e) in conducting() {
                for a in 0..4 {
                    for b in 0..4 {
                        let (fa, fb) = (
                            free_of_node[nodes_e[a] as usize],
                            free_of_node[nodes_e[b] as usize],
                        );
                        if fa != FIXED && fb != FIXED && fa <= fb {
                            let s = find(fa, fb);
                            if s != FIXED {
                                visit(e, a * 4 + b, s);
                            }
                        }
                    }
                }
            }
        };
        let nnz = row_idx.len();
        let mut contrib_ptr = vec![0u32; nnz + 1];
        slots(Box::new(|_, _, s| contrib_ptr[s as usize + 1] += 1));
        for j in 0..nnz {
            contrib_ptr[j + 1] += contrib_ptr[j];
        }
        let total = contrib_ptr[nnz] as usize;
        let (mut contrib_elem, mut contrib_ke) = (vec![0u32; total], vec![0u8; total]);
        let mut next: Vec<u32> = contrib_ptr[..nnz].to_vec();
        slots(Box::new(|e, local, s| {
            let at = next[s as usize] as usize;
            contrib_elem[at] = e as u32;
            contrib_ke[at] = local as u8;
            next[s as usize] += 1;
        }));
        drop(next);
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        // Nested dissection of the structured node grid: on 240x240 its numeric
        // factorisation takes 28 ms against AMD's 65 ms (measured here).
        let (fwd, inv) = nested_dissection(rows + 1, cols + 1, &free_of_node, n);
        let perm = faer::perm::PermRef::new_checked(&fwd, &inv, n);
        let symbolic = factorize_symbolic_cholesky(
            sym,
            Side::Upper,
            SymmetricOrdering::Custom(perm),
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| SolverError::Symbolic(format!("{e:?}")))?;
        let l_len = symbolic.len_val();
        let mut l_values = Vec::new();
        l_values
            .try_reserve_exact(l_len)
            .map_err(|_| SolverError::OutOfMemory(format!("a factor of {l_len} nonzeros")))?;
        l_values.resize(l_len, 0.0);
        let factor_stack = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Spec::default()),
        )
        .map_err(|_| SolverError::OutOfMemory("the factorisation workspace".into()))?;
        let solve_stack = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|_| SolverError::OutOfMemory("the solve workspace".into()))?;
        Ok(System {
            cols,
            rows,
            free_of_node,
            contrib_ptr,
            contrib_elem,
            contrib_ke,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
            symbolic,
            l_values,
            factor_stack,
            solve_stack,
            has_factor: false,
            n,
            cg: Vectors::default(),
            factorisations: 0,
        })
    }

    /// Nonzeros in the Cholesky factor.
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Rewrites the values of K for element conductivities `k(e)`.
    pub fn assemble(&mut self, k: &impl Fn(usize) -> f64) {
        let ke_flat: [f64; 16] = std::array::from_fn(|s| KE[s / 4][s % 4]);
        for (j, v) in self.values.iter_mut().enumerate() {
            let (a, b) = (
                self.contrib_ptr[j] as usize,
                self.contrib_ptr[j + 1] as usize,
            );
            // Only a diagonal can have no element (a dof no conducting element
            // touches): 1 keeps K definite and that dof at 0.
            if a == b {
                *v = 1.0;
                continue;
            }
            let mut sum = 0.0;
            for i in a..b {
                sum += ke_flat[self.contrib_ke[i] as usize] * k(self.contrib_elem[i] as usize);
            }
            *v = sum;
        }
    }

    /// Numeric Cholesky factorisation of the current values.
    pub fn factorize(&mut self) -> Result<(), SolverError> {
        let sym = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let a = SparseColMatRef::new(sym, &self.values);
        self.symbolic
            .factorize_numeric_llt::<f64>(
                &mut self.l_values,
                a,
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.factor_stack),
                Spec::default(),
            )
            .map_err(|_| SolverError::NotDefinite)?;
        self.has_factor = true;
        self.factorisations += 1;
        Ok(())
    }

    /// Whether a factor from an earlier iteration is available.
    pub fn has_factor(&self) -> bool {
        self.has_factor
    }

    fn apply_factor(&mut self, v: &mut [f64]) {
        let llt = LltRef::<'_, u32, f64>::new(&self.symbolic, &self.l_values);
        let rhs = MatMut::from_column_major_slice_mut(v, self.n, 1);
        llt.solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut self.solve_stack),
        );
    }

    /// Solves with the current factor: `u` holds the right-hand side on entry.
    pub fn solve_direct(&mut self, u: &mut [f64]) {
        self.apply_factor(u);
    }

    /// y = K x (upper-stored symmetric matrix).
    fn spmv(col_ptr: &[u32], row_idx: &[u32], values: &[f64], x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for j in 0..x.len() {
            let (s, t) = (col_ptr[j] as usize, col_ptr[j + 1] as usize);
            let xj = x[j];
            let mut acc = 0.0;
            for k in s..t {
                let i = row_idx[k] as usize;
                let v = values[k];
                if i == j {
                    acc += v * xj;
                } else {
                    y[i] += v * xj;
                    acc += v * x[i];
                }
            }
            y[j] += acc;
        }
    }

    /// CG preconditioned by the stored factor, warm-started from `u` (free
    /// dofs), for the right-hand side `f`.
    pub fn solve_pcg(
        &mut self,
        f: &[f64],
        u: &mut [f64],
        rel_tol: f64,
        max_iter: usize,
    ) -> Result<CgInfo, CgError> {
        let n = self.n;
        let mut v = std::mem::take(&mut self.cg);
        if v.x.len() != n {
            v = Vectors::new(n);
        }
        v.x.copy_from_slice(&u[..n]);
        v.r.copy_from_slice(&f[..n]);
        let out = conjugate_gradient(self, &mut v, rel_tol, max_iter, &mut || false);
        u[..n].copy_from_slice(&v.x);
        self.cg = v;
        out
    }

    /// Free-dof number of every node (`u32::MAX`: eliminated).
    pub fn free_of_node(&self) -> &[u32] {
        &self.free_of_node
    }

    /// Free-dof number of a node, if it is free.
    pub fn free(&self, node: usize) -> Option<usize> {
        let f = self.free_of_node[node];
        (f != FIXED).then_some(f as usize)
    }
}

/// Unknowns above which [`factorize_cancellable`] and [`System::new_cancellable`]
/// work on a worker thread: below, a factorisation takes under ~40 ms (18 ms at
/// 240x240) and the set-up less.
pub const WORKER_UNKNOWNS: usize = 100_000;

/// How often a waiting [`cancellable`] asks whether to stop.
const CANCEL_POLL: std::time::Duration = std::time::Duration::from_millis(10);

/// Why a [`cancellable`] piece of work gave no result.
#[derive(Debug, Clone, PartialEq)]
pub enum Stopped {
    /// `cancelled` said so while the work ran.
    Cancelled,
    /// The work failed.
    Failed(SolverError),
}

/// Runs `work` on a worker thread, asking `cancelled` every 10 ms while it
/// runs, so a cancel is honoured within that even when the work (a sparse
/// factorisation: 1.4 s at 1000x1000) cannot be interrupted: the call returns
/// at once and the worker finishes on its own, dropping what it made.
pub fn cancellable<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, SolverError> + Send + 'static,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<T, Stopped> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("tom-solver-work".into())
        .spawn(move || {
            // After a cancel nobody receives: the result is dropped here.
            let _ = tx.send(work());
        })
        .map_err(|e| {
            Stopped::Failed(SolverError::Worker(format!(
                "could not start a worker thread: {e}"
            )))
        })?;
    loop {
        match rx.recv_timeout(CANCEL_POLL) {
            Ok(outcome) => return outcome.map_err(Stopped::Failed),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if cancelled() {
                    return Err(Stopped::Cancelled);
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(Stopped::Failed(SolverError::Worker(
                    "a worker thread stopped without a result".into(),
                )));
            }
        }
    }
}

/// Factorises `system`; a big one (over [`WORKER_UNKNOWNS`]) on a worker
/// thread, so that `cancelled` is honoured within 10 ms while it runs.
pub fn factorize_cancellable(
    mut system: Box<System>,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<Box<System>, Stopped> {
    if system.n < WORKER_UNKNOWNS {
        system.factorize().map_err(Stopped::Failed)?;
        return Ok(system);
    }
    cancellable(
        move || {
            system.factorize()?;
            Ok(system)
        },
        cancelled,
    )
}

impl System {
    /// [`System::new`], on a worker thread where the mesh has more than
    /// [`WORKER_UNKNOWNS`] nodes (its symbolic factorisation is a few hundred
    /// ms at a million cells), honouring `cancelled` meanwhile.
    pub fn new_cancellable(
        rows: usize,
        cols: usize,
        eliminated: &[bool],
        active: &[bool],
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<Box<System>, Stopped> {
        if eliminated.len() < WORKER_UNKNOWNS {
            return System::new(rows, cols, eliminated, active)
                .map(Box::new)
                .map_err(Stopped::Failed);
        }
        let (eliminated, active) = (eliminated.to_vec(), active.to_vec());
        cancellable(
            move || System::new(rows, cols, &eliminated, &active).map(Box::new),
            cancelled,
        )
    }
}

/// A nested-dissection ordering of the free dofs of a `ny x nx` node grid
/// (column-major node numbers, as [`System`]): recursively split the longer side
/// at its middle line, order both halves, then the separator. Returns
/// `(forward, inverse)` with `forward[new] = old`.
fn nested_dissection(ny: usize, nx: usize, free_of_node: &[u32], n: usize) -> (Vec<u32>, Vec<u32>) {
    let mut order: Vec<u32> = Vec::with_capacity(n);
    // Explicit stack of tasks: Split(rect) or Emit(rect).
    enum Task {
        Split(usize, usize, usize, usize),
        Emit(usize, usize, usize, usize),
    }
    let mut stack = vec![Task::Split(0, ny, 0, nx)];
    while let Some(t) = stack.pop() {
        match t {
            Task::Emit(r0, r1, c0, c1) => {
                for c in c0..c1 {
                    for r in r0..r1 {
                        let f = free_of_node[c * ny + r];
                        if f != FIXED {
                            order.push(f);
                        }
                    }
                }
            }
            Task::Split(r0, r1, c0, c1) => {
                let (h, w) = (r1 - r0, c1 - c0);
                if h * w <= 16 || h < 3 && w < 3 {
                    stack.push(Task::Emit(r0, r1, c0, c1));
                } else if w >= h {
                    let m = c0 + w / 2;
                    // Popped last-in first-out: left, right, then the separator.
                    stack.push(Task::Emit(r0, r1, m, m + 1));
                    stack.push(Task::Split(r0, r1, m + 1, c1));
                    stack.push(Task::Split(r0, r1, c0, m));
                } else {
                    let m = r0 + h / 2;
                    stack.push(Task::Emit(m, m + 1, c0, c1));
                    stack.push(Task::Split(m + 1, r1, c0, c1));
                    stack.push(Task::Split(r0, m, c0, c1));
                }
            }
        }
    }
    let mut inv = vec![0u32; n];
    for (new, &old) in order.iter().enumerate() {
        inv[old as usize] = new as u32;
    }
    (order, inv)
}

impl Problem for System {
    /// The whole product only (the matrix is stored as its upper triangle).
    fn apply(&self, x: &[f64], start: usize, y: &mut [f64]) {
        debug_assert_eq!((start, y.len()), (0, x.len()));
        Self::spmv(&self.col_ptr, &self.row_idx, &self.values, x, y);
    }

    /// Two triangular solves: not interrupted (this solver serves maps
    /// whose factor is small enough to recycle).
    fn precondition<'a>(
        &'a mut self,
        r: &mut Vec<f64>,
        z: &'a mut [f64],
        _: &mut dyn FnMut() -> bool,
    ) -> Option<Preconditioned<'a>> {
        z.copy_from_slice(r);
        self.apply_factor(z);
        Some(Preconditioned::Wide(z))
    }
}
