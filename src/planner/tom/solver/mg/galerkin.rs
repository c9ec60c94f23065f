//! Galerkin coarse operators `P^T A P`, element by element.

use super::super::SolverError;
use super::super::kernels::CHECKED_BLOCK;
use super::level::{LOCAL, Level, Real, ke};

/// The coarse element matrices `P^T A P` for operator-dependent `P`: each
/// coarse element sums its (up to) four children's matrices (on the finest
/// level `k KE`, above it the Galerkin ones) transformed by their pieces of
/// `P`, as with bilinear weights, but with each child's own weights.
/// `cancelled` is asked between blocks of coarse rows.
pub(super) fn galerkin_operator(
    fine: &Level,
    coarse: &mut Level,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<(), SolverError> {
    let ke: [Real; 16] = std::array::from_fn(|s| ke(s / 4, s % 4));
    let per_block = (CHECKED_BLOCK / 16 / coarse.ec.max(1)).max(1);
    for cr in 0..coarse.er {
        if cr % per_block == 0 && cancelled() {
            return Err(SolverError::Cancelled);
        }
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
                    let k = fine.kel[fine.idx(fr, fc)] as Real;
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
    Ok(())
}

/// The pieces of `P` for the four child positions `t = 2 sr + sc` (sub-row
/// and sub-column in the coarse element): `CHILD_P[t][a][I]` = weight of
/// coarse-element node `I` in child node `a`. Constants, so that
/// [`add_galerkin_child`] multiplies by known 0, 1/4, 1/2 and 1.
pub(super) const CHILD_P: [[[Real; 4]; 4]; 4] = {
    let mut p = [[[0.0; 4]; 4]; 4];
    let mut t = 0;
    while t < 4 {
        let mut a = 0;
        while a < 4 {
            let y = (t / 2 + LOCAL[a].0) as Real / 2.0;
            let x = (t % 2 + LOCAL[a].1) as Real / 2.0;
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
pub(super) fn add_galerkin_child<const T: usize>(out: &mut [Real; 16], m: &[Real; 16]) {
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
pub(super) fn add_galerkin(out: &mut [Real; 16], m: &[Real; 16], p: &[[Real; 4]; 4]) {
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
