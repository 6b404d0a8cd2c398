//! Fixed-size dense matrices as plain arrays, `[[f64; C]; R]` (row-major), for the tiny
//! matrices of filtering (states of a few components) where a general library's
//! per-call overhead dominates the arithmetic.
//!
//! Every size is a const generic, so the loops unroll and the compiler keeps the
//! operands in registers. The factorisation takes a run-time `k ≤ N` so that one routine
//! serves both a full measurement and one with components missing (the leading `k × k`
//! block is used).

use crate::{LinalgError, Result};

/// A fixed-size matrix, row-major: `m[i][j]` is row `i`, column `j`.
pub type SMat<const R: usize, const C: usize> = [[f64; C]; R];

/// A fixed-size vector.
pub type SVec<const N: usize> = [f64; N];

/// The `N × N` identity.
pub fn identity<const N: usize>() -> SMat<N, N> {
    let mut m = [[0.0; N]; N];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

/// `A B`.
#[inline]
pub fn mul<const R: usize, const K: usize, const C: usize>(a: &SMat<R, K>, b: &SMat<K, C>) -> SMat<R, C> {
    let mut out = [[0.0; C]; R];
    for i in 0..R {
        for k in 0..K {
            let aik = a[i][k];
            for j in 0..C {
                out[i][j] += aik * b[k][j];
            }
        }
    }
    out
}

/// `A Bᵀ`.
#[inline]
pub fn mul_t<const R: usize, const K: usize, const C: usize>(a: &SMat<R, K>, b: &SMat<C, K>) -> SMat<R, C> {
    let mut out = [[0.0; C]; R];
    for i in 0..R {
        for j in 0..C {
            let mut s = 0.0;
            for k in 0..K {
                s += a[i][k] * b[j][k];
            }
            out[i][j] = s;
        }
    }
    out
}

/// `A Bᵀ` for a product known to be symmetric (such as `(A Σ) Aᵀ` with `Σ` symmetric):
/// the upper triangle is computed and mirrored, so the result is exactly symmetric at
/// about half the cost.
#[inline]
pub fn mul_t_symmetric<const N: usize, const K: usize>(a: &SMat<N, K>, b: &SMat<N, K>) -> SMat<N, N> {
    let mut out = [[0.0; N]; N];
    for i in 0..N {
        for j in i..N {
            let mut s = 0.0;
            for k in 0..K {
                s += a[i][k] * b[j][k];
            }
            out[i][j] = s;
            out[j][i] = s;
        }
    }
    out
}

/// `A x`.
#[inline]
pub fn mul_vec<const R: usize, const C: usize>(a: &SMat<R, C>, x: &SVec<C>) -> SVec<R> {
    let mut out = [0.0; R];
    for i in 0..R {
        let mut s = 0.0;
        for j in 0..C {
            s += a[i][j] * x[j];
        }
        out[i] = s;
    }
    out
}

/// `Aᵀ`.
#[inline]
pub fn transpose<const R: usize, const C: usize>(a: &SMat<R, C>) -> SMat<C, R> {
    let mut out = [[0.0; R]; C];
    for i in 0..R {
        for j in 0..C {
            out[j][i] = a[i][j];
        }
    }
    out
}

/// `A + B`.
#[inline]
pub fn add<const R: usize, const C: usize>(a: &SMat<R, C>, b: &SMat<R, C>) -> SMat<R, C> {
    let mut out = *a;
    for i in 0..R {
        for j in 0..C {
            out[i][j] += b[i][j];
        }
    }
    out
}

/// Replaces `A` by `(A + Aᵀ)/2`, exactly symmetric.
#[inline]
pub fn symmetrize_in_place<const N: usize>(a: &mut SMat<N, N>) {
    for i in 0..N {
        for j in 0..i {
            let s = 0.5 * (a[i][j] + a[j][i]);
            a[i][j] = s;
            a[j][i] = s;
        }
    }
}

/// Cholesky factorisation of the leading `k × k` block of a symmetric matrix (lower
/// triangle read), `A = L Lᵀ`, in place: on success the lower triangle of that block
/// holds `L` (the rest of `a` is left as it was).
///
/// # Errors
/// [`LinalgError::NotPositiveDefinite`] naming the first pivot that is not positive (a
/// NaN pivot included); [`LinalgError::DimensionMismatch`] for `k > N`.
///
/// ```
/// use vesta_linalg::small::cholesky_in_place;
/// let mut a = [[4.0, 2.0], [2.0, 3.0]];
/// cholesky_in_place(&mut a, 2).unwrap();
/// assert_eq!((a[0][0], a[1][0]), (2.0, 1.0));
/// assert!((a[1][1] - 2f64.sqrt()).abs() < 1e-15);
/// ```
#[inline]
pub fn cholesky_in_place<const N: usize>(a: &mut SMat<N, N>, k: usize) -> Result<()> {
    if k > N {
        return Err(LinalgError::DimensionMismatch { what: "block size", expected: N, got: k });
    }
    for j in 0..k {
        let mut d = a[j][j];
        for p in 0..j {
            d -= a[j][p] * a[j][p];
        }
        // a NaN pivot fails too
        if d.is_nan() || d <= 0.0 {
            return Err(LinalgError::NotPositiveDefinite { what: "matrix", index: j });
        }
        let d = d.sqrt();
        a[j][j] = d;
        let inv = 1.0 / d;
        for i in j + 1..k {
            let mut s = a[i][j];
            for p in 0..j {
                s -= a[i][p] * a[j][p];
            }
            a[i][j] = s * inv;
        }
    }
    Ok(())
}

/// The reciprocals `1/l_ii` of the leading `k` diagonal entries of a factor from
/// [`cholesky_in_place`], for the solves (a multiplication is several times cheaper than
/// a division, and each diagonal entry is used by every right-hand side).
#[inline]
pub fn inverse_diagonal<const N: usize>(l: &SMat<N, N>, k: usize) -> SVec<N> {
    std::array::from_fn(|i| if i < k { 1.0 / l[i][i] } else { 0.0 })
}

/// Solves `L z = b` in place for the leading `k` entries, `L` the factor left in the
/// lower triangle by [`cholesky_in_place`] and `inv_diag` its [`inverse_diagonal`].
#[inline]
pub fn solve_lower_in_place<const N: usize>(l: &SMat<N, N>, inv_diag: &SVec<N>, k: usize, b: &mut SVec<N>) {
    for i in 0..k.min(N) {
        let mut s = b[i];
        for p in 0..i {
            s -= l[i][p] * b[p];
        }
        b[i] = s * inv_diag[i];
    }
}

/// Solves `Lᵀ x = z` in place for the leading `k` entries.
#[inline]
pub fn solve_upper_t_in_place<const N: usize>(l: &SMat<N, N>, inv_diag: &SVec<N>, k: usize, b: &mut SVec<N>) {
    for i in (0..k.min(N)).rev() {
        let mut s = b[i];
        for p in i + 1..k.min(N) {
            s -= l[p][i] * b[p];
        }
        b[i] = s * inv_diag[i];
    }
}

/// Converts a faer matrix of the right shape into a fixed-size one.
///
/// # Errors
/// [`LinalgError::DimensionMismatch`] for the wrong number of rows or columns.
pub fn from_faer<const R: usize, const C: usize>(a: faer::MatRef<'_, f64>) -> Result<SMat<R, C>> {
    crate::check_dim("rows", R, a.nrows())?;
    crate::check_dim("columns", C, a.ncols())?;
    Ok(std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)])))
}

/// Converts a fixed-size matrix into a faer one.
pub fn to_faer<const R: usize, const C: usize>(a: &SMat<R, C>) -> faer::Mat<f64> {
    faer::Mat::from_fn(R, C, |i, j| a[i][j])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_match_faer() {
        let a: SMat<3, 2> = [[1.0, 2.0], [3.0, -1.0], [0.5, 4.0]];
        let b: SMat<2, 4> = [[1.0, 0.0, -2.0, 3.0], [2.0, 1.0, 0.0, -1.0]];
        let fa = to_faer(&a);
        let fb = to_faer(&b);
        assert_eq!(to_faer(&mul(&a, &b)), &fa * &fb);
        assert_eq!(to_faer(&mul_t(&a, &transpose(&b))), &fa * &fb);
        assert_eq!(mul_vec(&a, &[1.0, -1.0]), [-1.0, 4.0, -3.5]);
        assert_eq!(add(&a, &a), mul(&a, &[[2.0, 0.0], [0.0, 2.0]]));
        // (A S) Aᵀ with S symmetric
        let s: SMat<2, 2> = [[2.0, 0.5], [0.5, 1.0]];
        let sym = mul_t_symmetric(&mul(&a, &s), &a);
        assert_eq!(sym, transpose(&sym));
        assert_eq!(to_faer(&sym), &fa * to_faer(&s) * fa.transpose());
    }

    #[test]
    fn cholesky_solves_and_names_the_pivot() {
        let a: SMat<3, 3> = [[4.0, 2.0, 0.4], [2.0, 5.0, 1.0], [0.4, 1.0, 3.0]];
        let mut l = a;
        cholesky_in_place(&mut l, 3).unwrap();
        let mut x = [1.0, 2.0, 3.0];
        let d = inverse_diagonal(&l, 3);
        solve_lower_in_place(&l, &d, 3, &mut x);
        solve_upper_t_in_place(&l, &d, 3, &mut x);
        let back = mul_vec(&a, &x);
        for i in 0..3 {
            assert!((back[i] - [1.0, 2.0, 3.0][i]).abs() < 1e-14);
        }
        // a leading block only: the 2 × 2 system
        let mut l2 = a;
        cholesky_in_place(&mut l2, 2).unwrap();
        let mut y = [1.0, 1.0, 99.0];
        let d2 = inverse_diagonal(&l2, 2);
        solve_lower_in_place(&l2, &d2, 2, &mut y);
        solve_upper_t_in_place(&l2, &d2, 2, &mut y);
        assert!((4.0 * y[0] + 2.0 * y[1] - 1.0).abs() < 1e-15 && y[2] == 99.0);
        let mut bad: SMat<2, 2> = [[1.0, 2.0], [2.0, 1.0]];
        assert_eq!(
            cholesky_in_place(&mut bad, 2),
            Err(LinalgError::NotPositiveDefinite { what: "matrix", index: 1 })
        );
        let mut nan: SMat<1, 1> = [[f64::NAN]];
        assert_eq!(
            cholesky_in_place(&mut nan, 1),
            Err(LinalgError::NotPositiveDefinite { what: "matrix", index: 0 })
        );
        assert!(cholesky_in_place(&mut nan, 2).is_err());
    }
}
