//! The finite-element heat-conduction problem of TOM: bilinear square elements,
//! the sparsity pattern built once, per-iteration value rewrites, and the solvers.
//!
//! Nodes are numbered column-major as in the study (`node(r, c) = c*(rows+1) + r`);
//! elements row-major (`e = r*cols + c`), matching the map.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side, Spec};

/// The element conductivity matrix for unit conductivity (nodes TL, TR, BR, BL).
pub const KE: [[f64; 4]; 4] = [
    [2.0 / 3.0, -1.0 / 6.0, -1.0 / 3.0, -1.0 / 6.0],
    [-1.0 / 6.0, 2.0 / 3.0, -1.0 / 6.0, -1.0 / 3.0],
    [-1.0 / 3.0, -1.0 / 6.0, 2.0 / 3.0, -1.0 / 6.0],
    [-1.0 / 6.0, -1.0 / 3.0, -1.0 / 6.0, 2.0 / 3.0],
];

const FIXED: u32 = u32::MAX;

/// Which linear solver to use for `K U = F`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolver {
    /// The measured fastest: `Mg` where every element conducts (seed and
    /// euclidean modes: 40 % faster than `Direct` at 240x240) and in auto mode
    /// where at least half the map conducts (240x240 0.25 against 0.37 s CPU,
    /// 960x960 2.45 against 3.9 s and 418 against 680 MB), with
    /// operator-dependent interpolation where walls are one element thick
    /// (the depot) or after a bilinear solve needed more than 40 CG
    /// iterations; `Direct` where most of the map is walled off.
    #[default]
    Auto,
    /// A fresh sparse Cholesky factorisation every iteration (the reference).
    Direct,
    /// Conjugate gradients preconditioned by the last Cholesky factor, which is
    /// refreshed only when CG needs too many iterations. Measured slower than
    /// `Direct` (CG needs 20-50 iterations as densities move by 0.2 per step).
    Recycled,
    /// Multigrid-preconditioned CG (Galerkin coarse operators), warm-started
    /// from the last temperature ([`super::solver::mg`]); cancellable between CG
    /// iterations. A leg whose CG does not converge falls back to `Direct`.
    Mg,
}

impl LinearSolver {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            LinearSolver::Auto => "auto",
            LinearSolver::Direct => "direct",
            LinearSolver::Recycled => "recycled",
            LinearSolver::Mg => "mg",
        }
    }

    /// The solver `Auto` stands for in a mode where obstacles insulate or not,
    /// when the map's conducting share is not known (see [`LinearSolver::choose`]).
    pub fn resolve(self, insulating: bool) -> LinearSolver {
        self.choose(insulating, 0.0)
    }

    /// The solver `Auto` stands for, given whether obstacles insulate and the
    /// share of the map's elements that conduct: multigrid, which works on the
    /// box of nodes that conduct, where every element conducts or at least
    /// half do (with operator-dependent interpolation where walls are one
    /// element thick, [`super::solver::mg::Interpolation::for_leg`]); the direct
    /// solver, which sees only the conducting part, where most of the map is
    /// walled off (a real map's unknown surroundings: the arena, 1.9 s direct;
    /// its multigrid solves, even with operator-dependent weights, do not yet
    /// converge reliably there).
    pub fn choose(self, insulating: bool, conducting_share: f64) -> LinearSolver {
        match self {
            LinearSolver::Auto if insulating && conducting_share < 0.5 => LinearSolver::Direct,
            LinearSolver::Auto => LinearSolver::Mg,
            other => other,
        }
    }
}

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
    // CG work vectors.
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    x: Vec<f64>,
    /// CG iterations of the last solve (0 for a direct solve).
    pub last_cg_iterations: usize,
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
    ) -> Result<System, String> {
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
        .map_err(|e| format!("symbolic factorisation failed: {e:?}"))?;
        let l_len = symbolic.len_val();
        let mut l_values = Vec::new();
        l_values
            .try_reserve_exact(l_len)
            .map_err(|_| format!("out of memory for a factor of {l_len} nonzeros"))?;
        l_values.resize(l_len, 0.0);
        let factor_stack = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Spec::default()),
        )
        .map_err(|_| "out of memory for the factorisation workspace".to_string())?;
        let solve_stack = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|_| "out of memory for the solve workspace".to_string())?;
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
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
            x: vec![0.0; n],
            last_cg_iterations: 0,
            factorisations: 0,
        })
    }

    /// Nonzeros in the Cholesky factor.
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Rewrites the values of K for element conductivities `k` (one per element).
    pub fn assemble(&mut self, k: &[f64]) {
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
                sum += ke_flat[self.contrib_ke[i] as usize] * k[self.contrib_elem[i] as usize];
            }
            *v = sum;
        }
    }

    /// Numeric Cholesky factorisation of the current values.
    pub fn factorize(&mut self) -> Result<(), String> {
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
            .map_err(|_| {
                "the conductivity matrix is not positive definite (its Cholesky factorisation met a pivot <= 0: the cells' conductivities are too far apart)".to_string()
            })?;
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
        self.last_cg_iterations = 0;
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

    /// Preconditioned CG with the stored factor, warm-started from `u`. Returns
    /// `Ok(true)` if it converged to `rel_tol` within `max_iter`.
    pub fn solve_pcg(&mut self, f: &[f64], u: &mut [f64], rel_tol: f64, max_iter: usize) -> bool {
        let n = self.n;
        let mut x = std::mem::take(&mut self.x);
        let mut r = std::mem::take(&mut self.r);
        let mut z = std::mem::take(&mut self.z);
        let mut p = std::mem::take(&mut self.p);
        let mut q = std::mem::take(&mut self.q);
        x.copy_from_slice(&u[..n]);
        Self::spmv(&self.col_ptr, &self.row_idx, &self.values, &x, &mut q);
        let fnorm = f
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        for i in 0..n {
            r[i] = f[i] - q[i];
        }
        z.copy_from_slice(&r);
        self.apply_factor(&mut z);
        p.copy_from_slice(&z);
        let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let mut converged = false;
        let mut it = 0;
        while it < max_iter {
            let rnorm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            if rnorm <= rel_tol * fnorm {
                converged = true;
                break;
            }
            it += 1;
            Self::spmv(&self.col_ptr, &self.row_idx, &self.values, &p, &mut q);
            let pq: f64 = p.iter().zip(&q).map(|(a, b)| a * b).sum();
            if pq.is_nan() || pq <= 0.0 {
                break;
            }
            let alpha = rz / pq;
            for i in 0..n {
                x[i] += alpha * p[i];
                r[i] -= alpha * q[i];
            }
            z.copy_from_slice(&r);
            self.apply_factor(&mut z);
            let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                p[i] = z[i] + beta * p[i];
            }
        }
        if !converged {
            let rnorm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            converged = rnorm <= rel_tol * fnorm;
        }
        u[..n].copy_from_slice(&x);
        self.last_cg_iterations = it;
        self.x = x;
        self.r = r;
        self.z = z;
        self.p = p;
        self.q = q;
        converged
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
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stopped {
    /// `cancelled` said so while the work ran.
    Cancelled,
    /// The work failed (the message says why).
    Failed(String),
}

/// Runs `work` on a worker thread, asking `cancelled` every 10 ms while it
/// runs, so a cancel is honoured within that even when the work (a sparse
/// factorisation: 1.4 s at 1000x1000) cannot be interrupted: the call returns
/// at once and the worker finishes on its own, dropping what it made.
pub fn cancellable<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, String> + Send + 'static,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<T, Stopped> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("tom-solver-work".into())
        .spawn(move || {
            // After a cancel nobody receives: the result is dropped here.
            let _ = tx.send(work());
        })
        .map_err(|e| Stopped::Failed(format!("could not start a worker thread: {e}")))?;
    loop {
        match rx.recv_timeout(CANCEL_POLL) {
            Ok(outcome) => return outcome.map_err(Stopped::Failed),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if cancelled() {
                    return Err(Stopped::Cancelled);
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(Stopped::Failed(
                    "a worker thread stopped without a result".into(),
                ));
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
