//! Small symmetric-matrix operations: symmetrisation, quadratic forms, congruence `A S Aᵀ`.

use crate::Result;
use crate::check::{blame, check_dim, check_finite, check_square};
use faer::{ColRef, Mat, MatMut, MatRef};

/// Replaces `a` by its symmetric part in place:
///
/// $$ A \leftarrow \tfrac12 (A + A^\top) $$
///
/// Covariance updates such as `A Σ Aᵀ + Q` drift from symmetry by rounding; this
/// removes the drift exactly (the result is bitwise symmetric).
///
/// # Errors
/// [`crate::LinalgError::NotSquare`].
pub fn symmetrize(mut a: MatMut<'_, f64>) -> Result<()> {
    let n = check_square(a.as_ref())?;
    for col in 0..n {
        for row in col + 1..n {
            let m = 0.5 * (a[(row, col)] + a[(col, row)]);
            a[(row, col)] = m;
            a[(col, row)] = m;
        }
    }
    Ok(())
}

/// The quadratic form
///
/// $$ x^\top A x = \sum_{ij} x_i a_{ij} x_j $$
///
/// # Errors
/// [`crate::LinalgError::NotSquare`] or [`crate::LinalgError::DimensionMismatch`];
/// [`crate::LinalgError::NonFinite`] naming `"A"` or `"vector"` when one holds a NaN or
/// an infinity, [`crate::LinalgError::Overflow`] when the finite sum overflows.
pub fn quad_form(a: MatRef<'_, f64>, x: ColRef<'_, f64>) -> Result<f64> {
    let n = check_square(a)?;
    check_dim("vector", n, x.nrows())?;
    let mut s = 0.0;
    for j in 0..n {
        let mut t = 0.0;
        for i in 0..n {
            t += x[i] * a[(i, j)];
        }
        s += t * x[j];
    }
    if !s.is_finite() {
        return Err(blame("quadratic form", &[("A", a), ("vector", x.as_mat())]));
    }
    Ok(s)
}

/// The congruence `A S Aᵀ`, returned exactly symmetric; how a covariance `S` maps
/// under the linear map `A` (`Cov[AX] = A Cov[X] Aᵀ`).
///
/// # Errors
/// [`crate::LinalgError::NotSquare`] if `S` is not square, or
/// [`crate::LinalgError::DimensionMismatch`] if `A` does not have as many columns as `S` has rows;
/// [`crate::LinalgError::NonFinite`] naming `"A"` or `"S"` when one holds a NaN or an
/// infinity, [`crate::LinalgError::Overflow`] when the finite product overflows.
pub fn congruence(a: MatRef<'_, f64>, s: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let n = check_square(s)?;
    check_dim("columns of A", n, a.ncols())?;
    let mut out = a * s * a.transpose();
    symmetrize(out.as_mut())?;
    if check_finite(out.as_ref()).is_err() {
        return Err(blame("congruence A S Aᵀ", &[("A", a), ("S", s)]));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::{col, mat};

    #[test]
    fn quad_form_by_hand() {
        let a = mat![[2.0, 1.0], [0.0, 3.0]];
        // 2·1 + (1 + 0)·1·2 + 3·4 = 16
        assert_eq!(quad_form(a.as_ref(), col![1.0, 2.0].as_ref()).unwrap(), 16.0);
    }

    #[test]
    fn symmetrize_is_exact() {
        let mut a = mat![[1.0, 2.0], [4.0, 5.0]];
        symmetrize(a.as_mut()).unwrap();
        assert_eq!(a, mat![[1.0, 3.0], [3.0, 5.0]]);
    }

    #[test]
    fn congruence_by_hand() {
        let a = mat![[1.0, 1.0]];
        let s = mat![[2.0, 0.5], [0.5, 3.0]];
        // Var[x + y] = 2 + 3 + 2·0.5
        assert_eq!(congruence(a.as_ref(), s.as_ref()).unwrap(), mat![[6.0]]);
        assert!(congruence(mat![[1.0]].as_ref(), s.as_ref()).is_err());
    }
}
