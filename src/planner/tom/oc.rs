//! The optimality-criteria (OC) density update, fast but with the study's result.
//!
//! The study finds the Lagrange multiplier by bisecting `(0.1, 1e9)` until the
//! bracket is 1e-3 wide (relative), each step a pass over every element with a
//! square root: ~43 passes. Every step's decision (`volume(lmid) > bound`) only
//! says on which side of the exact multiplier `lambda*` the midpoint lies, so we
//! find `lambda*` first, by a safeguarded Newton on the piecewise-linear volume
//! (a handful of passes of multiply, clamp and add), then replay the bisection's
//! decisions as scalar comparisons. Only a midpoint within 1e-9 of `lambda*`
//! (where rounding could tip the study's comparison) is decided by the study's own
//! sum. The final update is then computed with the study's formula at the study's
//! final midpoint, so the field is the one the plain bisection gives.

use super::solver::kernels::CHECKED_BLOCK;

/// What the update counts (it keeps no per-element buffers: each pass
/// recomputes an element's clamp and slope from its density and
/// sensitivity, which costs a square root and saves 24 bytes a cell, 0.4 GB
/// at 4080x4080).
#[derive(Default)]
pub struct OcWork {
    /// Passes over the elements in the last update (Newton plus exact checks plus the final one).
    pub passes: usize,
}

/// `f(lo, hi, b)` for every element whose value depends on the multiplier,
/// in element order (the sums over them add in that order); `false` when
/// `cancelled`, asked every [`CHECKED_BLOCK`] elements, said stop (a pass
/// over 16 million elements takes 20-60 ms, more on a slow hour).
#[inline(always)]
fn each_variable(
    x: &[f64],
    dcf: &[f64],
    obstacle: &[bool],
    mv: f64,
    f: &mut impl FnMut(f64, f64, f64),
    cancelled: &mut dyn FnMut() -> bool,
) -> bool {
    for e in 0..x.len() {
        if e % CHECKED_BLOCK == 0 && cancelled() {
            return false;
        }
        if !obstacle[e]
            && let Some((lo, hi, b)) = variable(x[e], dcf[e], mv)
        {
            f(lo, hi, b);
        }
    }
    true
}

/// An element whose value depends on the multiplier: its lower and upper
/// clamp and `b = x sqrt(-dc)`; `None` for one whose value does not (or
/// whose data is not finite: the first pass has dealt with those).
#[inline(always)]
fn variable(xe: f64, dce: f64, mv: f64) -> Option<(f64, f64, f64)> {
    let lo = 0.0f64.max(xe - mv);
    let hi = 1.0f64.min(xe + mv);
    let b = xe * (-dce).sqrt();
    if !b.is_finite() || !lo.is_finite() || !hi.is_finite() || b <= 0.0 || hi <= lo {
        return None;
    }
    Some((lo, hi, b))
}

/// Why the update gave no field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum OcError {
    /// The bisection ran 1000 steps (a non-finite sensitivity).
    #[error("the OC bisection did not converge")]
    NotConverged,
    /// `cancelled` said so between two passes.
    #[error("cancelled")]
    Cancelled,
}

/// The study's update of one element for multiplier `lmid`
/// (`max(0, max(x - m, min(1, min(x + m, x sqrt(-dc / lmid)))))`).
#[inline(always)]
fn oc_value(xe: f64, dcf: f64, mv: f64, lmid: f64) -> f64 {
    0.0f64.max((xe - mv).max(1.0f64.min((xe + mv).min(xe * (-dcf / lmid).sqrt()))))
}

/// The study's volume sum for multiplier `lmid` (sequential, as the study
/// sums); `None` when `cancelled`, asked every [`CHECKED_BLOCK`] elements,
/// said stop.
fn study_sum(
    x: &[f64],
    dcf: &[f64],
    obstacle: &[bool],
    mv: f64,
    lmid: f64,
    cancelled: &mut dyn FnMut() -> bool,
) -> Option<f64> {
    let mut sum = 0.0;
    for e in 0..x.len() {
        if e % CHECKED_BLOCK == 0 && cancelled() {
            return None;
        }
        if !obstacle[e] {
            sum += oc_value(x[e], dcf[e], mv, lmid);
        }
    }
    Some(sum)
}

/// What bounds one update.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// How far one density may move.
    pub move_limit: f64,
    /// The sum of densities the update must not exceed.
    pub bound: f64,
}

/// What an update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Updated {
    /// The multiplier used (the study's final bisection midpoint).
    pub multiplier: f64,
    /// The largest change of one density.
    pub change: f64,
}

/// The OC update of the densities `x`, in place (no second field: 8 bytes a
/// cell), within `limits`. `Err` if the bisection does not terminate (a
/// non-finite sensitivity) or `cancelled` said so (asked every
/// million elements of each pass; `x` is then part updated).
pub fn update(
    x: &mut [f64],
    dcf: &[f64],
    obstacle: &[bool],
    limits: Limits,
    work: &mut OcWork,
    cancelled: &mut dyn FnMut() -> bool,
) -> Result<Updated, OcError> {
    let Limits {
        move_limit: mv,
        bound,
    } = limits;
    let (lambda_star, window) = exact_multiplier(&*x, dcf, obstacle, mv, bound, work, cancelled)
        .ok_or(OcError::Cancelled)?;
    let (mut l1, mut l2) = (0.1_f64, 1e9_f64);
    let mut lmid = 0.5 * (l2 + l1);
    let mut cnt = 0;
    while (l2 - l1) / (l1 + l2) > 1e-3 {
        cnt += 1;
        if cnt > 1000 {
            return Err(OcError::NotConverged);
        }
        lmid = 0.5 * (l2 + l1);
        let near = lambda_star.is_nan()
            || (lambda_star.is_finite() && (lmid - lambda_star).abs() <= window * lambda_star);
        let above = if near {
            work.passes += 1;
            study_sum(x, dcf, obstacle, mv, lmid, cancelled).ok_or(OcError::Cancelled)? > bound
        } else {
            lmid < lambda_star
        };
        if above {
            l1 = lmid;
        } else {
            l2 = lmid;
        }
    }
    work.passes += 1;
    let mut change = 0.0f64;
    for e in 0..x.len() {
        if e % CHECKED_BLOCK == 0 && cancelled() {
            return Err(OcError::Cancelled);
        }
        let new = if obstacle[e] {
            0.0
        } else {
            oc_value(x[e], dcf[e], mv, lmid)
        };
        change = change.max((new - x[e]).abs());
        x[e] = new;
    }
    Ok(Updated {
        multiplier: lmid,
        change,
    })
}

/// `lambda* = sup { lambda : volume(lambda) > bound }`, where
/// `volume(lambda) = sum_e clamp(b_e / sqrt(lambda), lo_e, hi_e)` with
/// `b_e = x_e sqrt(-dc_e)`. Solved in `s = 1 / sqrt(lambda)`, where the volume is
/// nondecreasing and piecewise linear: Newton steps inside a bisection bracket,
/// exact once the set of unclamped elements stops changing. Returns `+inf` when
/// every multiplier leaves the volume above the bound, 0 when none does, and NaN
/// if the data is not finite or the bound is within rounding of those limits (the
/// caller then decides every step exactly); with the relative window around
/// `lambda*` inside which rounding of the study's sum could decide differently.
fn exact_multiplier(
    x: &[f64],
    dcf: &[f64],
    obstacle: &[bool],
    mv: f64,
    bound: f64,
    work: &mut OcWork,
    cancelled: &mut dyn FnMut() -> bool,
) -> Option<(f64, f64)> {
    work.passes = 0;
    let mut fixed = 0.0; // elements whose value does not depend on lambda
    for e in 0..x.len() {
        if e % CHECKED_BLOCK == 0 && cancelled() {
            return None;
        }
        if obstacle[e] {
            continue;
        }
        let xe = x[e];
        let lo = 0.0f64.max(xe - mv);
        let hi = 1.0f64.min(xe + mv);
        let b = xe * (-dcf[e]).sqrt();
        if !b.is_finite() || !lo.is_finite() || !hi.is_finite() {
            // sqrt of a positive sensitivity is NaN: the study's min() then
            // picks the upper limit for every lambda.
            if b.is_nan() && lo.is_finite() && hi.is_finite() {
                fixed += lo.max(hi);
                continue;
            }
            return Some((f64::NAN, 0.0));
        }
        if b <= 0.0 || hi <= lo {
            fixed += lo.max(hi.min(0.0f64.max(b)));
        }
    }
    // Volume and slope at s (`None`: cancelled).
    let eval = |s: f64, cancelled: &mut dyn FnMut() -> bool| -> Option<(f64, f64)> {
        let (mut f, mut g) = (0.0, 0.0);
        let done = each_variable(
            x,
            dcf,
            obstacle,
            mv,
            &mut |lo, hi, b| {
                let t = b * s;
                if t <= lo {
                    f += lo;
                } else if t >= hi {
                    f += hi;
                } else {
                    f += t;
                    g += b;
                }
            },
            cancelled,
        );
        done.then_some((f + fixed, g))
    };
    let (mut lo_sum, mut hi_sum, mut bsum) = (0.0, 0.0, 0.0);
    let done = each_variable(
        x,
        dcf,
        obstacle,
        mv,
        &mut |lo, hi, b| {
            lo_sum += lo;
            hi_sum += hi;
            bsum += b;
        },
        cancelled,
    );
    if !done {
        return None;
    }
    let f_min = fixed + lo_sum;
    let f_max = fixed + hi_sum;
    // What rounding in a sum of this size can move: far more than it does.
    let f_tol = 1e-10 * (bound.abs() + f_max.abs() + 1.0);
    if (f_min - bound).abs() <= f_tol || (f_max - bound).abs() <= f_tol {
        return Some((f64::NAN, 0.0));
    }
    if f_min > bound {
        return Some((f64::INFINITY, 0.0));
    }
    if f_max < bound {
        return Some((0.0, 0.0));
    }
    // Bracket: f(sa) <= bound < f(sb).
    let (mut sa, mut sb) = (0.0f64, f64::INFINITY);
    let mut s = (bound - fixed) / bsum.max(f64::MIN_POSITIVE);
    for _ in 0..200 {
        work.passes += 1;
        let (f, g) = eval(s, cancelled)?;
        if f > bound {
            sb = s;
        } else {
            sa = s;
        }
        let newton = if g > 0.0 {
            s + (bound - f) / g
        } else {
            f64::NAN
        };
        let next = if newton > sa && newton < sb {
            newton
        } else if sb.is_finite() {
            0.5 * (sa + sb)
        } else {
            2.0 * s.max(f64::MIN_POSITIVE)
        };
        // Newton's correction negligible, or the bracket closed.
        if (next - s).abs() <= 1e-14 * s || (sb.is_finite() && sb - sa <= 1e-14 * sb) {
            s = next;
            break;
        }
        s = next;
    }
    // Near s*, the volume moves by at least `slope * ds`: a sum off by `f_tol`
    // can only flip a decision within `f_tol / slope` of s* (x2 in lambda).
    work.passes += 1;
    let (_, slope) = eval(s * (1.0 - 1e-9), cancelled)?;
    let window = if slope > 0.0 && s > 0.0 {
        (2.0 * f_tol / (slope * s)).max(1e-9)
    } else {
        f64::INFINITY
    };
    Some((1.0 / (s * s), window))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The study's update, literally.
    fn study(x: &[f64], dcf: &[f64], obstacle: &[bool], mv: f64, bound: f64) -> Vec<f64> {
        let (mut l1, mut l2) = (0.1_f64, 1e9_f64);
        let mut xnew = vec![0.0; x.len()];
        while (l2 - l1) / (l1 + l2) > 1e-3 {
            let lmid = 0.5 * (l2 + l1);
            let mut sum = 0.0;
            for e in 0..x.len() {
                let v = if obstacle[e] {
                    0.0
                } else {
                    oc_value(x[e], dcf[e], mv, lmid)
                };
                xnew[e] = v;
                sum += v;
            }
            if sum > bound {
                l1 = lmid;
            } else {
                l2 = lmid;
            }
        }
        xnew
    }

    /// The fast update of a copy of `x` (move limit 0.2).
    fn updated(x: &[f64], dcf: &[f64], obstacle: &[bool], bound: f64) -> Vec<f64> {
        let mut xnew = x.to_vec();
        let limits = Limits {
            move_limit: 0.2,
            bound,
        };
        update(
            &mut xnew,
            dcf,
            obstacle,
            limits,
            &mut OcWork::default(),
            &mut || false,
        )
        .unwrap();
        xnew
    }

    /// A small deterministic generator (no dependency for a test).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn gives_the_study_bisection_field_on_random_data() {
        let mut st = 7u64;
        for case in 0..300 {
            let n = 1 + (lcg(&mut st) * 400.0) as usize;
            let x: Vec<f64> = (0..n)
                .map(|_| {
                    if lcg(&mut st) < 0.3 {
                        1.0
                    } else {
                        lcg(&mut st)
                    }
                })
                .collect();
            let scale = 10f64.powf(lcg(&mut st) * 12.0 - 2.0);
            let dcf: Vec<f64> = (0..n)
                .map(|_| -scale * lcg(&mut st) * lcg(&mut st))
                .collect();
            let obstacle: Vec<bool> = (0..n).map(|_| lcg(&mut st) < 0.2).collect();
            let bound = lcg(&mut st) * n as f64 * 0.9;
            let want = study(&x, &dcf, &obstacle, 0.2, bound);
            assert_eq!(updated(&x, &dcf, &obstacle, bound), want, "case {case}");
        }
    }

    #[test]
    fn bound_out_of_reach_either_way() {
        let x = vec![0.5; 10];
        let dcf = vec![-1.0; 10];
        let obstacle = vec![false; 10];
        for bound in [0.0, 100.0] {
            assert_eq!(
                updated(&x, &dcf, &obstacle, bound),
                study(&x, &dcf, &obstacle, 0.2, bound)
            );
        }
    }
}
