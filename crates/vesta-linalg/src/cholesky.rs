//! Cholesky factorisation `A = L Lᵀ` of symmetric positive-definite matrices, and solves through it.

use crate::check::{SYMMETRY_TOL, check_dim, check_symmetric};
use crate::{LinalgError, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltError, cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::{Col, ColRef, Mat, MatMut, MatRef, Par};

/// The Cholesky factorisation of a symmetric positive-definite matrix:
///
/// $$ A = L L^\top, \qquad L \text{ lower triangular with } l_{ii} > 0. $$
///
/// Solves go through two triangular solves, never through an explicit inverse:
/// `A x = b` is `L z = b`, then `Lᵀ x = z`. Everything is `f64`.
///
/// ```
/// use vesta_linalg::{faer::mat, Cholesky};
/// let a = mat![[4.0, 2.0], [2.0, 3.0]];
/// let chol = Cholesky::new(a.as_ref()).unwrap();
/// let x = chol.solve(mat![[2.0], [1.0]].as_ref()).unwrap();
/// // 4·0.5 + 2·0 = 2 and 2·0.5 + 3·0 = 1
/// assert!((x[(0, 0)] - 0.5).abs() < 1e-15 && x[(1, 0)].abs() < 1e-15);
/// // log det = log(4·3 − 2·2) = log 8
/// assert!((chol.log_det() - 8f64.ln()).abs() < 1e-14);
/// ```
#[derive(Debug, Clone)]
pub struct Cholesky {
    /// `L`, with exact zeros above the diagonal.
    l: Mat<f64>,
}

impl Cholesky {
    /// Factorises `a`, after checking that it is square, finite and symmetric within
    /// [`SYMMETRY_TOL`] (relative to its largest entry). Only the lower triangle is read
    /// by the factorisation itself.
    ///
    /// # Errors
    /// [`LinalgError::NotSquare`], [`LinalgError::NonFinite`], [`LinalgError::NotSymmetric`],
    /// or [`LinalgError::NotPositiveDefinite`] naming the first pivot that is not positive
    /// (the leading block of that size is singular or indefinite).
    pub fn new(a: MatRef<'_, f64>) -> Result<Self> {
        check_symmetric(a, SYMMETRY_TOL)?;
        Self::from_symmetric(a)
    }

    /// Factorises a matrix the caller has already validated (square, finite and exactly
    /// symmetric, e.g. after [`crate::symmetrize`]), skipping the `O(n²)` checks of
    /// [`Cholesky::new`]; only the lower triangle is read. A matrix that is not
    /// positive definite is still reported.
    ///
    /// # Errors
    /// [`LinalgError::NotSquare`], [`LinalgError::NotPositiveDefinite`] naming the
    /// first pivot that is not positive (a NaN pivot included).
    pub fn from_symmetric(a: MatRef<'_, f64>) -> Result<Self> {
        let n = crate::check_square(a)?;
        // faer's blocked in-place factorisation on a copy of the lower triangle of `a`
        // (all it reads); it uses the upper triangle as workspace, which is cleared after
        let mut l = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            let mut dst = l.as_mut().col_mut(j).subrows_mut(j, n - j);
            dst.copy_from(a.col(j).subrows(j, n - j));
        }
        let mut scratch = MemBuffer::new(cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default()));
        cholesky_in_place(
            l.as_mut(),
            Default::default(),
            Par::Seq,
            MemStack::new(&mut scratch),
            Default::default(),
        )
        .map_err(|e| match e {
            LltError::NonPositivePivot { index } => {
                LinalgError::NotPositiveDefinite { what: "matrix", index }
            }
        })?;
        for j in 1..n {
            for v in &mut l
                .as_mut()
                .col_mut(j)
                .try_as_col_major_mut()
                .expect("a fresh matrix is column-major")
                .as_slice_mut()[..j]
            {
                *v = 0.0;
            }
        }
        Ok(Self { l })
    }

    /// The dimension `n` of the factorised `n × n` matrix.
    pub fn dim(&self) -> usize {
        self.l.nrows()
    }

    /// The lower-triangular factor `L` (zeros above the diagonal).
    pub fn l(&self) -> MatRef<'_, f64> {
        self.l.as_ref()
    }

    /// Solves `A X = B` for a matrix of right-hand sides.
    ///
    /// # Errors
    /// [`LinalgError::DimensionMismatch`] if `B` does not have `n` rows.
    pub fn solve(&self, b: MatRef<'_, f64>) -> Result<Mat<f64>> {
        let mut x = b.to_owned();
        self.solve_in_place(x.as_mut())?;
        Ok(x)
    }

    /// Solves `A x = b` for one right-hand side.
    ///
    /// # Errors
    /// [`LinalgError::DimensionMismatch`] if `b` does not have length `n`; `NonFinite` and
    /// `Overflow` as for [`Cholesky::solve_in_place`].
    pub fn solve_vec(&self, b: ColRef<'_, f64>) -> Result<Col<f64>> {
        check_dim("right-hand side", self.dim(), b.nrows())?;
        let mut x = b.to_owned();
        self.solve_in_place(x.as_mat_mut())?;
        Ok(x)
    }

    /// Solves `A X = B` in place, overwriting `B` with `X`.
    ///
    /// # Errors
    /// [`LinalgError::DimensionMismatch`] if `B` does not have `n` rows;
    /// [`LinalgError::NonFinite`] (`"right-hand side"`, `B` left as it was) if `B` holds a
    /// NaN or an infinity; [`LinalgError::Overflow`] if the solution overflows (a nearly
    /// singular `A`; `B` then holds the overflowed solution).
    pub fn solve_in_place(&self, b: MatMut<'_, f64>) -> Result<()> {
        self.checked(b, |l, mut b| {
            solve_lower_triangular_in_place(l, b.as_mut(), Par::Seq);
            solve_upper_triangular_in_place(l.transpose(), b, Par::Seq);
        })
    }

    /// Runs a triangular solve `f(L, B)` in place between the checks every solve makes:
    /// `B` has `n` rows and is finite before, and the result is finite after.
    fn checked(
        &self,
        mut b: MatMut<'_, f64>,
        f: impl FnOnce(MatRef<'_, f64>, MatMut<'_, f64>),
    ) -> Result<()> {
        check_dim("right-hand side rows", self.dim(), b.nrows())?;
        crate::check_finite(b.as_ref()).map_err(|e| e.named("right-hand side"))?;
        f(self.l(), b.as_mut());
        if crate::check_finite(b.as_ref()).is_err() {
            return Err(LinalgError::Overflow { what: "solution" });
        }
        Ok(())
    }

    /// Applies `L⁻¹` in place (the whitening transform: if `Cov[x] = A`, then
    /// `Cov[L⁻¹x] = I`).
    ///
    /// # Errors
    /// As [`Cholesky::solve_in_place`].
    pub fn solve_lower_in_place(&self, b: MatMut<'_, f64>) -> Result<()> {
        self.checked(b, |l, b| solve_lower_triangular_in_place(l, b, Par::Seq))
    }

    /// Applies `L⁻ᵀ` in place (the second half of a solve: `A⁻¹ B = L⁻ᵀ (L⁻¹ B)`).
    ///
    /// # Errors
    /// As [`Cholesky::solve_in_place`].
    pub fn solve_lower_transpose_in_place(&self, b: MatMut<'_, f64>) -> Result<()> {
        self.checked(b, |l, b| solve_upper_triangular_in_place(l.transpose(), b, Par::Seq))
    }

    /// The inverse quadratic form (squared Mahalanobis norm) through one triangular solve:
    ///
    /// $$ x^\top A^{-1} x = \lVert L^{-1} x \rVert^2 $$
    ///
    /// # Errors
    /// [`LinalgError::DimensionMismatch`] if `x` does not have length `n`;
    /// [`LinalgError::NonFinite`] (`"vector"`) for a NaN or infinite entry;
    /// [`LinalgError::Overflow`] if the form overflows.
    pub fn inv_quad_form(&self, x: ColRef<'_, f64>) -> Result<f64> {
        check_dim("vector", self.dim(), x.nrows())?;
        crate::check_finite(x.as_mat()).map_err(|e| e.named("vector"))?;
        let mut z = x.to_owned();
        solve_lower_triangular_in_place(self.l(), z.as_mat_mut(), Par::Seq);
        let q: f64 = z.iter().map(|v| v * v).sum();
        if !q.is_finite() {
            return Err(LinalgError::Overflow { what: "inverse quadratic form" });
        }
        Ok(q)
    }

    /// `log det A = 2 Σᵢ log lᵢᵢ`, without forming the determinant (which over- or
    /// underflows long before its logarithm does).
    pub fn log_det(&self) -> f64 {
        let l = self.l();
        2.0 * (0..self.dim()).map(|i| l[(i, i)].ln()).sum::<f64>()
    }

    /// Rebuilds `L Lᵀ`, the matrix that was factorised (up to rounding); for checks.
    pub fn reconstruct(&self) -> Mat<f64> {
        self.l() * self.l().transpose()
    }
}

/// Solves `A X = B` for symmetric positive-definite `A`, through [`Cholesky`].
///
/// # Errors
/// As [`Cholesky::new`] and [`Cholesky::solve`].
pub fn spd_solve(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Mat<f64>> {
    Cholesky::new(a)?.solve(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    #[test]
    fn factor_of_known_matrix() {
        // A = L Lᵀ with L = [2 0 0; 1 3 0; -1 2 1]
        let l = mat![[2.0, 0.0, 0.0], [1.0, 3.0, 0.0], [-1.0, 2.0, 1.0]];
        let a = &l * l.transpose();
        let chol = Cholesky::new(a.as_ref()).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!((chol.l()[(i, j)] - l[(i, j)]).abs() < 1e-14, "({i},{j})");
            }
        }
        // det A = (2·3·1)² = 36
        assert!((chol.log_det() - 36f64.ln()).abs() < 1e-13);
    }

    #[test]
    fn indefinite_names_pivot() {
        // leading 1x1 block is fine, 2x2 block has det 1 − 4 < 0
        let a = mat![[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(
            Cholesky::new(a.as_ref()).unwrap_err(),
            LinalgError::NotPositiveDefinite { what: "matrix", index: 1 }
        );
        let z = mat![[0.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            Cholesky::new(z.as_ref()).unwrap_err(),
            LinalgError::NotPositiveDefinite { what: "matrix", index: 0 }
        );
    }

    #[test]
    fn bad_input_is_typed() {
        let r = Mat::<f64>::zeros(2, 3);
        assert_eq!(
            Cholesky::new(r.as_ref()).unwrap_err(),
            LinalgError::NotSquare { what: "matrix", rows: 2, cols: 3 }
        );
        let nan = mat![[1.0, 0.0], [f64::NAN, 1.0]];
        assert_eq!(
            Cholesky::new(nan.as_ref()).unwrap_err(),
            LinalgError::NonFinite { what: "matrix", row: 1, col: 0 }
        );
        let asym = mat![[1.0, 0.5], [0.0, 1.0]];
        assert!(matches!(
            Cholesky::new(asym.as_ref()).unwrap_err(),
            LinalgError::NotSymmetric { row: 1, col: 0, .. }
        ));
        let chol = Cholesky::new(mat![[2.0]].as_ref()).unwrap();
        assert!(matches!(
            chol.solve(Mat::<f64>::zeros(2, 1).as_ref()).unwrap_err(),
            LinalgError::DimensionMismatch { expected: 1, got: 2, .. }
        ));
    }

    #[test]
    fn inv_quad_form_matches_solve() {
        let a = mat![[4.0, 1.0], [1.0, 2.0]];
        let chol = Cholesky::new(a.as_ref()).unwrap();
        let x = faer::col![1.0, -2.0];
        let y = chol.solve_vec(x.as_ref()).unwrap();
        let direct: f64 = x.iter().zip(y.iter()).map(|(a, b)| a * b).sum();
        assert!((chol.inv_quad_form(x.as_ref()).unwrap() - direct).abs() < 1e-14);
        // by hand: A⁻¹ = [2 -1; -1 4]/7, xᵀA⁻¹x = (2 + 4 + 16)/7
        assert!((direct - 22.0 / 7.0).abs() < 1e-14);
    }
}
