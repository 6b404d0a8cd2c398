//! Jointly Gaussian vectors `(X, Y)` and conditioning: the homework's equations 10, 11
//! and 16.

use crate::error::check_len;
use crate::{Gaussian, Result};
use vesta_linalg::faer::{Col, ColRef, Mat, MatRef};
use vesta_linalg::{Cholesky, SYMMETRY_TOL, check_finite, check_symmetric, congruence, symmetrize};

/// A jointly Gaussian pair `(X, Y)`, `X ∈ ℝⁿ`, `Y ∈ ℝᵐ`:
///
/// $$ \begin{bmatrix} X \\ Y \end{bmatrix} \sim \mathcal N\left( \begin{bmatrix} \mu_x \\ \mu_y \end{bmatrix}, \begin{bmatrix} \Sigma_{xx} & \Sigma_{xy} \\ \Sigma_{yx} & \Sigma_{yy} \end{bmatrix} \right), \qquad \Sigma_{yx} = \Sigma_{xy}^\top $$
///
/// (the auto- and cross-covariances of the homework's equations 10 and 11).
#[derive(Clone, Debug)]
pub struct JointGaussian {
    mean_x: Col<f64>,
    mean_y: Col<f64>,
    sxx: Mat<f64>,
    sxy: Mat<f64>,
    syy: Mat<f64>,
}

impl JointGaussian {
    /// The joint from its blocks. `Σxx` and `Σyy` must be symmetric (within
    /// [`SYMMETRY_TOL`]; they are then symmetrised) and everything finite; positive
    /// definiteness of `Σyy` is checked when conditioning, where it is needed.
    ///
    /// # Errors
    /// [`crate::EstimateError::DimensionMismatch`], [`crate::EstimateError::Linalg`].
    pub fn new(
        mean_x: Col<f64>,
        mean_y: Col<f64>,
        sxx: Mat<f64>,
        sxy: Mat<f64>,
        syy: Mat<f64>,
    ) -> Result<Self> {
        let (n, m) = (mean_x.nrows(), mean_y.nrows());
        check_len("rows of Sxx", n, sxx.nrows())?;
        check_len("rows of Syy", m, syy.nrows())?;
        check_len("rows of Sxy", n, sxy.nrows())?;
        check_len("columns of Sxy", m, sxy.ncols())?;
        for v in [mean_x.as_ref(), mean_y.as_ref()] {
            check_finite(v.as_mat())?;
        }
        check_finite(sxy.as_ref())?;
        let (mut sxx, mut syy) = (sxx, syy);
        for s in [&mut sxx, &mut syy] {
            check_symmetric(s.as_ref(), SYMMETRY_TOL)?;
            symmetrize(s.as_mut())?;
        }
        Ok(Self { mean_x, mean_y, sxx, sxy, syy })
    }

    /// The joint of a state `X ~ prior` and a linear-Gaussian measurement
    /// `Y = H X + V`, `V ~ N(0, R)` independent of `X`:
    ///
    /// $$ \mu_y = H\mu_x, \qquad \Sigma_{xy} = \Sigma_{xx} H^\top, \qquad \Sigma_{yy} = H \Sigma_{xx} H^\top + R. $$
    ///
    /// # Errors
    /// [`crate::EstimateError::DimensionMismatch`] unless `H` is `m × n` and `R` is
    /// `m × m`; [`crate::EstimateError::Linalg`] for a non-symmetric or non-finite `R`.
    pub fn from_linear(prior: &Gaussian, h: MatRef<'_, f64>, r: MatRef<'_, f64>) -> Result<Self> {
        let n = prior.dim();
        check_len("columns of H", n, h.ncols())?;
        check_len("rows of R", h.nrows(), r.nrows())?;
        check_len("columns of R", h.nrows(), r.ncols())?;
        check_finite(h)?;
        check_symmetric(r, SYMMETRY_TOL)?;
        let mean_y = h * prior.mean();
        let sxy = prior.cov() * h.transpose();
        let syy = congruence(h, prior.cov())? + r;
        Self::new(prior.mean().to_owned(), mean_y, prior.cov().to_owned(), sxy, syy)
    }

    /// Dimension `n` of `X`.
    pub fn dim_x(&self) -> usize {
        self.mean_x.nrows()
    }

    /// Dimension `m` of `Y`.
    pub fn dim_y(&self) -> usize {
        self.mean_y.nrows()
    }

    /// `E[Y]`.
    pub fn mean_y(&self) -> ColRef<'_, f64> {
        self.mean_y.as_ref()
    }

    /// `Σyy`.
    pub fn syy(&self) -> MatRef<'_, f64> {
        self.syy.as_ref()
    }

    /// `Σxy`.
    pub fn sxy(&self) -> MatRef<'_, f64> {
        self.sxy.as_ref()
    }

    /// The marginal of `X`, `N(μx, Σxx)`.
    ///
    /// # Errors
    /// [`crate::EstimateError::NotPositiveSemiDefinite`] if `Σxx` is not a covariance.
    pub fn marginal_x(&self) -> Result<Gaussian> {
        Gaussian::new(self.mean_x.clone(), self.sxx.clone())
    }

    /// The distribution of `X` given `Y = y` (the homework's equation 16 and its
    /// covariance):
    ///
    /// $$ \mathbb E\[X \mid Y = y\] = \mu_x + \Sigma_{xy} \Sigma_{yy}^{-1} (y - \mu_y), \qquad \operatorname{Cov}\[X \mid Y\] = \Sigma_{xx} - \Sigma_{xy} \Sigma_{yy}^{-1} \Sigma_{yx}. $$
    ///
    /// Through the Cholesky factor `Σyy = L Lᵀ`, never an explicit inverse: the mean
    /// solves `Σyy α = y − μy`, and the covariance is `Σxx − Wᵀ W` with `W = L⁻¹ Σyx`,
    /// symmetric by construction (and then exactly). `O(m³/3 + m²n)`.
    ///
    /// ```
    /// use vesta_estimate::JointGaussian;
    /// use vesta_linalg::faer::{col, mat};
    /// // X ~ N(0, 1), Y = X + V with V ~ N(0, 1): E[X | Y = 2] = 1, Var = 1/2
    /// let j = JointGaussian::new(col![0.0], col![0.0], mat![[1.0]], mat![[1.0]], mat![[2.0]]).unwrap();
    /// let post = j.condition(col![2.0].as_ref()).unwrap();
    /// assert!((post.mean()[0] - 1.0).abs() < 1e-15 && (post.cov()[(0, 0)] - 0.5).abs() < 1e-15);
    /// ```
    ///
    /// # Errors
    /// [`crate::EstimateError::Linalg`] with `NotPositiveDefinite { index }` naming the
    /// failing pivot of `Σyy`; a non-finite `y`; [`crate::EstimateError::DimensionMismatch`].
    pub fn condition(&self, y: ColRef<'_, f64>) -> Result<Gaussian> {
        check_len("observation y", self.dim_y(), y.nrows())?;
        check_finite(y.as_mat())?;
        // Σyy was validated and made exactly symmetric at construction
        let chol = Cholesky::from_symmetric(self.syy.as_ref())?;
        let residual = Col::from_fn(self.dim_y(), |i| y[i] - self.mean_y[i]);
        let alpha = chol.solve_vec(residual.as_ref())?;
        let mean = &self.mean_x + &self.sxy * &alpha;
        let mut w = self.sxy.transpose().to_owned();
        chol.solve_lower_in_place(w.as_mut())?;
        let mut cov = &self.sxx - w.transpose() * &w;
        symmetrize(cov.as_mut())?;
        Gaussian::new(mean, cov)
    }
}
