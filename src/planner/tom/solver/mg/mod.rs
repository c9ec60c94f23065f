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
//! correction (a symmetric V-cycle, so CG may use it; with operator-dependent
//! weights a W-cycle, see `Multigrid::cycle`); the coarsest grid is solved
//! by a dense Cholesky factor. A V-cycle starts each level from 0, so
//! its forward sweep reads only what it has already updated and the residual
//! after it is `-U x` (the couplings to later nodes): 4 of the 9 stencil terms.
//! Only conductivities change between TOM iterations, so level 1's element
//! matrices are sums of per-child `P^T KE P` made once per leg, scaled by the
//! children's conductivities.
//!
//! The files follow the phases: `level` (one grid: its stencil, the sweeps,
//! the residual), `transfer` (restriction and prolongation, bilinear or by
//! the operator), `galerkin` (the coarse operators), `split` (sweeps shared
//! between two threads); this file holds the hierarchy and the cycle, and
//! [`super::cg`] the CG it preconditions.
//!
//! The hierarchy stores and computes in single precision (`level::Real`):
//! it is only the preconditioner, and its passes are bound by memory
//! traffic. CG, its products `A p` (from the finest level's double-precision
//! conductivities) and the coarsest grid's dense factor stay in double
//! precision, so CG solves the leg's system as exactly as before.
//!
//! Node numbering as [`super::direct::System`]: column-major, `node(r, c) = c*(rows+1) + r`;
//! elements row-major. Held nodes are 0 in the solution.

mod galerkin;
mod level;
mod split;
mod transfer;

use super::super::aside::FreedAside;
use super::cg::{CgError, CgInfo, Preconditioned, Problem, Vectors, conjugate_gradient};
use super::kernels::simd;
use super::kernels::{CHECKED_BLOCK, blocks};
use super::{SolverError, ask};
use crate::planner::tom::fe::KE;
use galerkin::{CHILD_P, add_galerkin, add_galerkin_child, galerkin_operator};
use level::{LOCAL, Level, PAD_LO, Real, zeroed};
use transfer::{prolong_add, prolong_operator, restrict, restrict_operator};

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
    /// (seed, euclidean) every element conducts: bilinear. `any_size`: the
    /// rule for big maps on maps of every size
    /// ([`crate::planner::tom::TomParams::operator_on_thin_walls`]).
    pub fn for_leg(
        map: &crate::map::Map,
        active: &[bool],
        insulating: bool,
        any_size: bool,
    ) -> Interpolation {
        let (rows, cols) = (map.rows(), map.cols());
        if !insulating || (rows * cols <= crate::planner::tom::fe::MULTIRES_CELLS && !any_size) {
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
/// of it (its conductivities and solution are read and written through these
/// offsets).
struct Crop {
    /// The leg's element columns.
    cols: usize,
    /// The first element row and column covered.
    r0: usize,
    c0: usize,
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
    /// element, each child's `P^T KE P` as an index into `first_mats`
    /// ([`child_matrix`]: its position and which of its nodes are held), or
    /// [`NO_CHILD`] (outside the mesh, or insulating), to be scaled by the
    /// child's conductivity. The child's element follows from its position:
    /// 4 bytes a coarse element where an element index and a matrix index per
    /// child took 32 (on a 4080x4080 map 116 MB less).
    first_terms: Vec<[u8; 4]>,
    /// Every child position's `P^T KE P` with every pattern of held nodes.
    first_mats: Vec<[Real; 16]>,
    /// Coarsest grid: interior padded indices and the dense Cholesky factor.
    coarse_nodes: Vec<usize>,
    coarse_l: Vec<f64>,
    /// CG's vectors on the padded fine grid.
    cg: Vectors,
}

/// Stop coarsening when a grid has at most this many nodes.
const COARSEST_NODES: usize = 100;

/// A first-grid element's child that is outside the mesh or insulating.
const NO_CHILD: u8 = u8::MAX;

/// The fine element of child `t` (0 top-left, 1 top-right, 2 bottom-left,
/// 3 bottom-right) of coarse element `(cr, cc)`.
#[inline(always)]
fn child_element(cr: usize, cc: usize, t: usize) -> (usize, usize) {
    (2 * cr + t / 2, 2 * cc + t % 2)
}

/// The index in `Multigrid::first_mats` of child position `t`'s matrix with
/// the local nodes `held` (in [`LOCAL`] order) held.
fn child_matrix(t: usize, held: [bool; 4]) -> u8 {
    let pattern = held
        .iter()
        .enumerate()
        .fold(0, |p, (a, &h)| p | (usize::from(h) << a));
    (t * 16 + pattern) as u8
}

impl Multigrid {
    /// The hierarchy for a `rows x cols` element mesh; `held[node]` marks nodes held
    /// at 0, `active[e]` elements that conduct. It covers only the box of
    /// nodes that are not held (and one more node each way, for the elements
    /// around them): on a map that is mostly walled off (the Nav2 sandbox: 5 %
    /// conducts) every pass then runs over the part that conducts.
    /// `cancelled` is asked between its passes (the whole set-up takes 0.7 s
    /// at 4080x4080).
    pub fn new(
        rows: usize,
        cols: usize,
        held: &[bool],
        active: &[bool],
        interpolation: Interpolation,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<Multigrid, SolverError> {
        // The box of the nodes not held: each node column's first and last.
        let (mut r0, mut r1, mut c0, mut c1) = (usize::MAX, 0, usize::MAX, 0);
        for (c, column) in held.chunks(rows + 1).enumerate() {
            if c % (CHECKED_BLOCK / (rows + 1)).max(1) == 0 {
                ask(cancelled)?;
            }
            if let (Some(first), Some(last)) = (
                column.iter().position(|&h| !h),
                column.iter().rposition(|&h| !h),
            ) {
                (r0, r1, c0, c1) = (r0.min(first), r1.max(last), c0.min(c), c1.max(c));
            }
        }
        ask(cancelled)?;
        if r0 == usize::MAX {
            return Multigrid::new_on(rows, cols, held, active, interpolation, cancelled);
        }
        let (r0, c0) = (r0.saturating_sub(1), c0.saturating_sub(1));
        let (r1, c1) = ((r1 + 1).min(rows), (c1 + 1).min(cols));
        if (r0, c0, r1, c1) == (0, 0, rows, cols) {
            return Multigrid::new_on(rows, cols, held, active, interpolation, cancelled);
        }
        // Element rows r0..r1 and columns c0..c1, nodes r0..=r1, c0..=c1.
        let (sr, sc) = (r1 - r0, c1 - c0);
        let sub_held: Vec<bool> = (0..=sc)
            .flat_map(|c| (0..=sr).map(move |r| (r, c)))
            .map(|(r, c)| held[(c + c0) * (rows + 1) + r + r0])
            .collect();
        ask(cancelled)?;
        let sub_active: Vec<bool> = (0..sr)
            .flat_map(|r| (0..sc).map(move |c| (r, c)))
            .map(|(r, c)| active[(r + r0) * cols + c + c0])
            .collect();
        ask(cancelled)?;
        let mut mg = Multigrid::new_on(sr, sc, &sub_held, &sub_active, interpolation, cancelled)?;
        mg.crop = Some(Crop { cols, r0, c0 });
        Ok(mg)
    }

    /// The hierarchy on exactly this mesh.
    fn new_on(
        rows: usize,
        cols: usize,
        held: &[bool],
        active: &[bool],
        interpolation: Interpolation,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<Multigrid, SolverError> {
        // The finest level works from the element conductivities, even when
        // it is also the coarsest (its dense factor is then made from them).
        // Freed aside if the set-up is cancelled: its arrays are written.
        let cells = (rows + 1) * (cols + 1);
        let mut levels = FreedAside::new(Vec::new(), cells);
        levels.push(Level::new(rows, cols, true, cancelled)?);
        loop {
            ask(cancelled)?;
            let l = &levels[levels.len() - 1];
            let (er, ec) = (l.er, l.ec);
            if (er + 1) * (ec + 1) <= COARSEST_NODES || levels.len() >= 24 {
                break;
            }
            let mut next = Level::new(er.div_ceil(2), ec.div_ceil(2), false, cancelled)?;
            // With bilinear weights the first coarse grid's element
            // matrices are not stored (see `first_coarse_level`).
            if interpolation == Interpolation::Operator || levels.len() >= 2 {
                ask(cancelled)?;
                next.elem = zeroed(next.er * next.ec, cancelled)?;
            }
            levels.push(next);
        }
        ask(cancelled)?;
        let ke: [Real; 16] = std::array::from_fn(|s| KE[s / 4][s % 4] as Real);
        // Child position t with held-node pattern `held` (bit a: local node a,
        // see LOCAL): KE without the held nodes' rows and columns, P^T . P.
        let first_mats: Vec<[Real; 16]> = (0..4 * 16)
            .map(|id| {
                let (t, held) = (id / 16, id % 16);
                let mut child = ke;
                for a in (0..4).filter(|a| held >> a & 1 == 1) {
                    for b in 0..4 {
                        child[a * 4 + b] = 0.0;
                        child[b * 4 + a] = 0.0;
                    }
                }
                let mut m = [0.0; 16];
                add_galerkin(&mut m, &child, &CHILD_P[t]);
                m
            })
            .collect();
        let fine = &mut levels[0];
        let mut held_p = vec![true; fine.len()];
        ask(cancelled)?;
        for columns in blocks(cols + 1, (CHECKED_BLOCK / (rows + 1)).max(1)) {
            for c in columns {
                for r in 0..=rows {
                    held_p[fine.idx(r, c)] = held[c * (rows + 1) + r];
                }
            }
            ask(cancelled)?;
        }
        fine.fixed = held_p;
        ask(cancelled)?;
        let mut first_terms = Vec::new();
        if interpolation == Interpolation::Operator {
            let last = levels.len() - 1;
            for lv in &mut levels[..last] {
                let len = lv.len();
                lv.pw = std::array::from_fn(|_| vec![0.0; len]);
            }
        } else if levels.len() > 1 {
            let (fine, coarse) = (&levels[0], &levels[1]);
            first_terms.reserve_exact(coarse.er * coarse.ec);
            for cr in 0..coarse.er {
                if cr % (CHECKED_BLOCK / 4 / coarse.ec.max(1)).max(1) == 0 {
                    ask(cancelled)?;
                }
                for cc in 0..coarse.ec {
                    first_terms.push(std::array::from_fn(|t| {
                        let (fr, fc) = child_element(cr, cc, t);
                        if fr >= rows || fc >= cols || !active[fr * cols + fc] {
                            return NO_CHILD;
                        }
                        let held = LOCAL.map(|(dr, dc)| fine.fixed[fine.idx(fr + dr, fc + dc)]);
                        child_matrix(t, held)
                    }));
                }
            }
        }
        let n = levels[0].len();
        let coarse = &levels[levels.len() - 1];
        let coarse_nodes: Vec<usize> = coarse.columns().flatten().collect();
        let cn = coarse_nodes.len();
        ask(cancelled)?;
        // CG's solution; its scratch vectors are made by the first solve,
        // as after a `take_scratch`.
        let x = zeroed(n, cancelled)?;
        Ok(Multigrid {
            rows,
            cols,
            crop: None,
            interpolation,
            levels: levels.into_inner(),
            first_terms,
            first_mats,
            coarse_nodes,
            coarse_l: vec![0.0; cn * cn],
            cg: Vectors {
                x,
                ..Vectors::default()
            },
        })
    }

    /// The interpolation between its grids.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// Grids in the hierarchy.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Rebuilds every level's operator for element conductivities `k(e)`
    /// (`e` row-major over the leg's mesh; elements not `active` are ignored).
    /// `cancelled` is asked between its passes (each well under 100 ms up to
    /// 2040x2040; the whole update takes 1.2 s at 4080x4080).
    pub fn update(
        &mut self,
        k: &(impl Fn(usize) -> f64 + Sync),
        active: &[bool],
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        let (r0, c0, leg_cols) = self
            .crop
            .as_ref()
            .map_or((0, 0, self.cols), |crop| (crop.r0, crop.c0, crop.cols));
        let conductivity = |r: usize, c: usize| {
            let e = (r + r0) * leg_cols + c + c0;
            if active[e] { k(e) } else { 0.0 }
        };
        self.update_on(&conductivity, cancelled)
    }

    fn update_on(
        &mut self,
        conductivity: &(impl Fn(usize, usize) -> f64 + Sync),
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        let (rows, cols) = (self.rows, self.cols);
        {
            let fine = &mut self.levels[0];
            // Column c of `kel` holds the elements of column c (the last
            // node column and row hold none: 0).
            // Each pass asks cancel between blocks of columns; the arrays
            // taken out are put back before an `Err` is returned.
            let mut kel = std::mem::take(&mut fine.kel);
            let out = fine.each_column_checked(
                &mut kel,
                || (),
                #[inline(always)]
                |_, c, col| {
                    if c < cols {
                        for (r, v) in col[..rows].iter_mut().enumerate() {
                            *v = conductivity(r, c);
                        }
                    }
                },
                cancelled,
            );
            fine.kel = kel;
            out?;
            let (d, s) = (KE[0][0], fine.stride);
            let held = &fine.fixed;
            let diag =
                |kel: &[f64], i: usize| d * (kel[i - s - 1] + kel[i - s] + kel[i - 1] + kel[i]);
            // 0 off the free nodes (held, or touched by no conducting
            // element): the mark of a free node (`Level::is_free`).
            let mut inv_diag = std::mem::take(&mut fine.inv_diag);
            let at = |c: usize| fine.idx(0, c);
            let out = fine.each_column_checked(
                &mut inv_diag,
                || (),
                #[inline(always)]
                |_, c, col| {
                    let s0 = at(c);
                    for (r, v) in col.iter_mut().enumerate() {
                        let i = s0 + r;
                        let di = diag(&fine.kel, i);
                        *v = if !held[i] && di > 0.0 {
                            (1.0 / di) as Real
                        } else {
                            0.0
                        };
                    }
                },
                cancelled,
            );
            fine.inv_diag = inv_diag;
            out?;
        }
        if self.interpolation == Interpolation::Operator {
            for l in 1..self.levels.len() {
                ask(cancelled)?;
                let (fine_levels, coarse_levels) = self.levels.split_at_mut(l);
                let (fine, coarse) = (&mut fine_levels[l - 1], &mut coarse_levels[0]);
                fine.operator_weights(cancelled)?;
                ask(cancelled)?;
                galerkin_operator(fine, coarse, cancelled)?;
                coarse.stencil_from_elements(cancelled)?;
            }
            return self.factor_coarsest();
        }
        // Level 1 from the fine elements (with level 2's element matrices),
        // then each level from the one above.
        for l in 1..self.levels.len() {
            ask(cancelled)?;
            if l == 1 {
                self.first_coarse_level(cancelled)?;
                continue;
            }
            let (fine_levels, coarse_levels) = self.levels.split_at_mut(l);
            let (fine, coarse) = (&fine_levels[l - 1], &mut coarse_levels[0]);
            if l > 2 {
                let per_block = (CHECKED_BLOCK / 4 / coarse.ec.max(1)).max(1);
                for coarse_rows in blocks(coarse.er, per_block) {
                    for cr in coarse_rows {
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
                    ask(cancelled)?;
                }
            }
            ask(cancelled)?;
            coarse.stencil_from_elements(cancelled)?;
        }
        self.factor_coarsest()
    }

    /// The first coarse grid's stencil straight from the fine conductivities
    /// (the finest level's `kel`), and the second coarse grid's element matrices. Each first-grid
    /// element matrix (the sum of its children's `k P^T KE P`, held nodes
    /// masked, made once in [`Multigrid::new`]) is made in element-column
    /// order and used at once by the node columns on either side of it and
    /// by its parent, so only two columns of them are held: on a 4080x4080
    /// map 0.5 GB less than storing them all, and the same sums in the same
    /// order. `cancelled` is asked between blocks of columns.
    fn first_coarse_level(
        &mut self,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        let (terms, mats) = (&self.first_terms, &self.first_mats);
        let (head, rest) = self.levels.split_at_mut(2);
        let (fine, first) = head.split_at_mut(1);
        let (fine, first) = (&fine[0], &mut first[0]);
        let mut second = rest.first_mut();
        let (er, ec) = (first.er, first.ec);
        let (mut prev, mut cur) = (vec![[0.0; 16]; er], vec![[0.0; 16]; er]);
        let per_block = (CHECKED_BLOCK / 4 / er.max(1)).max(1);
        for columns in blocks(ec + 1, per_block) {
            simd(
                #[inline(always)]
                || {
                    for c in columns {
                        if c < ec {
                            for (r, m) in cur.iter_mut().enumerate() {
                                let mut acc = [0.0; 16];
                                for (t, &id) in terms[r * ec + c].iter().enumerate() {
                                    if id != NO_CHILD {
                                        let (fr, fc) = child_element(r, c, t);
                                        let ke = fine.kel[fine.idx(fr, fc)] as Real;
                                        let mat = &mats[usize::from(id)];
                                        for (o, v) in acc.iter_mut().zip(mat) {
                                            *o += ke * v;
                                        }
                                    }
                                }
                                *m = acc;
                            }
                        }
                        // Node column c lies between element columns c - 1
                        // (`prev`) and c (`cur`).
                        first.stencil_column(c, |r, e| if e + 1 == c { &prev[r] } else { &cur[r] });
                        // The parent column once both its children are made
                        // (or its one child, in a last odd column).
                        if let Some(second) = second.as_deref_mut()
                            && c < ec
                            && (c % 2 == 1 || c + 1 == ec)
                        {
                            let (left, right) = if c % 2 == 1 {
                                (&prev, Some(&cur))
                            } else {
                                (&cur, None)
                            };
                            for cr in 0..second.er {
                                let fr = 2 * cr;
                                let mut m = [0.0; 16];
                                add_galerkin_child::<0>(&mut m, &left[fr]);
                                if let Some(right) = right {
                                    add_galerkin_child::<1>(&mut m, &right[fr]);
                                }
                                if fr + 1 < er {
                                    add_galerkin_child::<2>(&mut m, &left[fr + 1]);
                                    if let Some(right) = right {
                                        add_galerkin_child::<3>(&mut m, &right[fr + 1]);
                                    }
                                }
                                second.elem[cr * second.ec + c / 2] = m;
                            }
                        }
                        std::mem::swap(&mut prev, &mut cur);
                    }
                },
            );
            ask(cancelled)?;
        }
        first.finish_in_blocks(cancelled)
    }

    /// Dense Cholesky of the coarsest operator over its interior nodes.
    fn factor_coarsest(&mut self) -> Result<(), SolverError> {
        let lv = &self.levels[self.levels.len() - 1];
        let n = self.coarse_nodes.len();
        let mut pos = vec![usize::MAX; lv.len()];
        for (k, &i) in self.coarse_nodes.iter().enumerate() {
            pos[i] = k;
        }
        let l = &mut self.coarse_l;
        l.fill(0.0);
        let off = lv.offsets();
        for (row, &i) in self.coarse_nodes.iter().enumerate() {
            let stencil = lv.wide_stencil(i);
            for (j, &o) in off.iter().enumerate() {
                let nb = (i as isize + o) as usize;
                if pos[nb] != usize::MAX {
                    l[row * n + pos[nb]] += stencil[j];
                }
            }
        }
        for j in 0..n {
            let mut d = l[j * n + j];
            for k in 0..j {
                d -= l[j * n + k] * l[j * n + k];
            }
            if d.is_nan() || d <= 0.0 {
                return Err(SolverError::CoarsestNotDefinite);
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
        let mut y: Vec<f64> = self
            .coarse_nodes
            .iter()
            .map(|&i| {
                // The finest level's right-hand side is CG's residual, read
                // narrowed (it is the coarsest on tiny grids).
                f64::from(if lv.b.is_empty() {
                    lv.b_wide[i] as Real
                } else {
                    lv.b[i]
                })
            })
            .collect();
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
            // `is_free`, not `fixed`: on a finest level that is also the
            // coarsest, a node no conducting element touches is not free.
            lv.x[i] = if lv.is_free(i) { y[k] as Real } else { 0.0 };
        }
    }

    /// One cycle on level `l` for its `b`, from `x = 0` (`zero`) or from its
    /// current `x` (a W-cycle's second visit): a forward sweep, the coarse
    /// correction, a backward sweep. Symmetric, so CG may use it.
    ///
    /// The coarse correction is one cycle of the next level with bilinear
    /// weights (a V-cycle) and two with operator-dependent ones (a W-cycle).
    /// Measured on the shipped depot (one solve to 1e-8 from 0, uniform
    /// field): V 39 CG iterations, 4.7 ms each; W 22, 6.2 ms each; two sweeps
    /// each way instead of one, 30 (V) and 15 (W) at 6.4 and 9.5 ms. Thin
    /// walls that the coarse grids cannot follow leave error that only the
    /// coarse levels' own smoothing removes, and the W-cycle smooths them
    /// twice. Bilinear maps gain nothing (a W-cycle cost the depot 199 CG
    /// iterations against the V-cycle's 213, at 1.5x each).
    ///
    /// `cancelled` is asked after each pass (a V-cycle on 16 million nodes
    /// takes 200 ms); `Err(Cancelled)` leaves `x` unusable.
    fn cycle(
        &mut self,
        l: usize,
        zero: bool,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        if l + 1 == self.levels.len() {
            self.solve_coarsest();
            return Ok(());
        }
        ask(cancelled)?;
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
        ask(cancelled)?;
        let operator = self.interpolation == Interpolation::Operator;
        {
            let (fl, cl) = self.levels.split_at_mut(l + 1);
            if operator {
                restrict_operator(&fl[l], &mut cl[0]);
            } else {
                restrict(&fl[l], &mut cl[0]);
            }
        }
        self.cycle(l + 1, true, cancelled)?;
        // The coarsest grid is solved exactly: a second visit would change nothing.
        if operator && l + 2 < self.levels.len() {
            self.cycle(l + 1, false, cancelled)?;
        }
        let (fl, cl) = self.levels.split_at_mut(l + 1);
        let fine = &mut fl[l];
        if operator {
            prolong_operator(&cl[0], fine);
        } else {
            prolong_add(&cl[0], fine);
        }
        ask(cancelled)?;
        // Then smooth backwards.
        fine.gauss_seidel(false);
        Ok(())
    }

    /// Solves `A u = f` by PCG, warm-started from the last solve's solution
    /// (zero at first; held nodes stay 0), until `|r| <= rel_tol |f|` or
    /// `max_iter`; `f(r, c)` is the load of node (r, c) of the leg's mesh,
    /// read once. The solution stays in CG's vector, read through
    /// [`Multigrid::solution`] (no copy over the mesh: 8 bytes a node less).
    /// `cancelled` is asked between iterations.
    pub fn solve(
        &mut self,
        f: impl Fn(usize, usize) -> f64,
        rel_tol: f64,
        max_iter: usize,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<CgInfo, CgError> {
        let (r0, c0) = self.origin();
        let rows = self.rows;
        // Scratch not made yet (the first solve) or given back between
        // solves (`take_scratch`) is made anew, zero (ghosts included), its
        // pages touched where a cancel is heard (the one error `zeroed` has).
        let n = self.cg.x.len();
        let kept = Vectors::keeps_product(self, n);
        let Vectors { r, p, q, .. } = &mut self.cg;
        for w in [Some(r), Some(p), kept.then_some(q)].into_iter().flatten() {
            if w.len() != n {
                *w = zeroed(n, cancelled).map_err(|_| CgError::Cancelled { iterations: 0 })?;
            }
        }
        let mut v = std::mem::take(&mut self.cg);
        let fine = &self.levels[0];
        // Every vector is 0 at ghosts and held nodes: dots run over whole arrays.
        // In blocks of columns, a cancel asked between them.
        let per_block = (CHECKED_BLOCK / (rows + 1)).max(1);
        let mut stopped = false;
        for columns in blocks(self.cols + 1, per_block) {
            for c in columns {
                for r in 0..=rows {
                    let i = fine.idx(r, c);
                    v.r[i] = if fine.fixed[i] {
                        0.0
                    } else {
                        f(r + r0, c + c0)
                    };
                }
            }
            if cancelled() {
                stopped = true;
                break;
            }
        }
        let out = if stopped {
            Err(CgError::Cancelled { iterations: 0 })
        } else {
            conjugate_gradient(self, &mut v, rel_tol, max_iter, cancelled)
        };
        self.cg = v;
        out
    }

    /// Hands over CG's residual, direction and product (the last empty
    /// where CG streams it; only used inside a solve; the solution stays),
    /// for the caller to free: the next solve makes them anew.
    pub fn take_scratch(&mut self) -> [Vec<f64>; 3] {
        let v = &mut self.cg;
        [
            std::mem::take(&mut v.r),
            std::mem::take(&mut v.p),
            std::mem::take(&mut v.q),
        ]
    }

    /// Takes `from` (another hierarchy's solution on the same leg) as this
    /// one's solution, so the next solve starts from it;
    /// `cancelled` is asked between blocks of columns.
    pub fn start_from(
        &mut self,
        from: Solution<'_>,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(), SolverError> {
        let (r0, c0) = self.origin();
        let fine = &self.levels[0];
        for columns in blocks(self.cols + 1, (CHECKED_BLOCK / (self.rows + 1)).max(1)) {
            for c in columns {
                for r in 0..=self.rows {
                    let i = fine.idx(r, c);
                    self.cg.x[i] = if fine.fixed[i] {
                        0.0
                    } else {
                        from.at(r + r0, c + c0)
                    };
                }
            }
            ask(cancelled)?;
        }
        Ok(())
    }

    /// The first node row and column of the hierarchy's mesh in the leg's
    /// ((0, 0) unless it is cropped).
    fn origin(&self) -> (usize, usize) {
        self.crop.as_ref().map_or((0, 0), |crop| (crop.r0, crop.c0))
    }

    /// The last solve's solution, node by node over the leg's mesh.
    pub fn solution(&self) -> Solution<'_> {
        let fine = &self.levels[0];
        let (r0, c0) = self.origin();
        Solution {
            x: &self.cg.x,
            stride: fine.stride,
            r0,
            c0,
            rows: self.rows,
            cols: self.cols,
        }
    }
}

/// A multigrid solve's solution in CG's vector on the padded grid of the
/// box of nodes the hierarchy covers (every node outside it is held: 0).
#[derive(Clone, Copy)]
pub struct Solution<'a> {
    x: &'a [f64],
    stride: usize,
    /// The box's first node row and column in the leg's mesh, and its size
    /// in elements.
    r0: usize,
    c0: usize,
    rows: usize,
    cols: usize,
}

impl Solution<'_> {
    /// The temperature of node (r, c) of the leg's mesh.
    #[inline(always)]
    pub fn at(&self, r: usize, c: usize) -> f64 {
        let (r, c) = (r.wrapping_sub(self.r0), c.wrapping_sub(self.c0));
        if r > self.rows || c > self.cols {
            return 0.0;
        }
        self.x[(c + PAD_LO) * self.stride + r + PAD_LO]
    }
}

impl Problem for Multigrid {
    fn apply(&self, x: &[f64], start: usize, y: &mut [f64]) {
        if start == 0 && y.len() == x.len() {
            self.levels[0].apply_wide(x, y);
        } else {
            self.levels[0].apply_wide_from(x, start, y);
        }
    }

    fn stretches(&self) -> bool {
        true
    }

    /// One cycle from 0 (see [`Multigrid::cycle`]). The cycle runs in the
    /// hierarchy's precision: `r` is the finest level's right-hand side,
    /// read narrowed (lent, not copied), and `z` is its solution.
    fn precondition<'a>(
        &'a mut self,
        r: &mut Vec<f64>,
        _: &'a mut [f64],
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Option<Preconditioned<'a>> {
        std::mem::swap(r, &mut self.levels[0].b_wide);
        let out = self.cycle(0, true, cancelled);
        std::mem::swap(r, &mut self.levels[0].b_wide);
        out.ok()?;
        Some(Preconditioned::Narrow(&self.levels[0].x))
    }
}

#[cfg(test)]
mod tests {
    use super::super::direct::System;
    use super::*;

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
            sys.assemble(&|e| k[e]);
            sys.factorize().unwrap();
            let mut uf: Vec<f64> = (0..sys.n).map(|_| 0.0).collect();
            for (n, &fv) in f.iter().enumerate() {
                if let Some(i) = sys.free(n) {
                    uf[i] = fv;
                }
            }
            sys.solve_direct(&mut uf);
            // Every pass on one thread, then every grid's passes shared
            // between threads as on big maps (the split sweeps too).
            let mut one_thread = [0; 2];
            for (interpolation, shared) in [
                (Interpolation::Bilinear, false),
                (Interpolation::Operator, false),
                (Interpolation::Bilinear, true),
                (Interpolation::Operator, true),
            ] {
                let from = if shared { 0 } else { usize::MAX };
                let mut u = vec![0.0; nodes];
                let out = super::super::kernels::shared_from(from, || {
                    let mut mg =
                        Multigrid::new(rows, cols, &held, &active, interpolation, &mut || false)
                            .unwrap_or_else(|e| panic!("{e}"));
                    mg.update(&|e| k[e], &active, &mut || false).unwrap();
                    let out = mg.solve(|r, c| f[c * (rows + 1) + r], 1e-12, 200, &mut || false);
                    let solution = mg.solution();
                    for (n, un) in u.iter_mut().enumerate() {
                        *un = solution.at(n % (rows + 1), n / (rows + 1));
                    }
                    out
                });
                let its = out
                    .unwrap_or_else(|e| {
                        panic!("{rows}x{cols} {interpolation:?} shared {shared}: {e}")
                    })
                    .iterations;
                // The split sweeps smooth about as well as one thread's.
                if shared {
                    let alone = one_thread[usize::from(interpolation == Interpolation::Operator)];
                    assert!(
                        its <= alone + 3,
                        "{rows}x{cols} {interpolation:?}: {its} CG iterations shared, {alone} alone"
                    );
                } else {
                    one_thread[usize::from(interpolation == Interpolation::Operator)] = its;
                }
                let scale = uf.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (n, &un) in u.iter().enumerate() {
                    let want = sys.free(n).map_or(0.0, |i| uf[i]);
                    assert!(
                        (un - want).abs() <= 1e-8 * scale,
                        "{rows}x{cols} {interpolation:?} shared {shared} node {n}: {un} vs {want}"
                    );
                }
            }
        }
    }

    /// CG iterations to 1e-8 from a zero start (at most 500, `None` beyond)
    /// on a `rows` x `cols` element grid with these obstacle elements and
    /// conductivities `k`, a uniform load, set up as auto mode sets up a leg
    /// from element `start` (`fe::insulated`; its nodes held).
    fn cg_iterations(
        rows: usize,
        cols: usize,
        obstacle: &[bool],
        k: &[f64],
        start: usize,
        interpolation: Interpolation,
    ) -> Option<usize> {
        use crate::planner::tom::fe::{element_nodes, insulated};
        let start = (start / cols, start % cols);
        let (active, mut held) = insulated(rows, cols, obstacle, start, &mut || false).ok()?;
        for n in element_nodes(rows, start) {
            held[n] = true;
        }
        let f: Vec<f64> = held.iter().map(|&h| if h { 0.0 } else { 0.01 }).collect();
        let mut mg =
            Multigrid::new(rows, cols, &held, &active, interpolation, &mut || false).ok()?;
        mg.update(&|e| k[e], &active, &mut || false).ok()?;
        mg.solve(|r, c| f[c * (rows + 1) + r], 1e-8, 500, &mut || false)
            .ok()
            .map(|info| info.iterations)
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
