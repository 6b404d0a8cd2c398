//! Jointly Gaussian vectors `(X, Y)` and conditioning: the homework's equations 10, 11
//! and 16.

use crate::error::check_len;
use crate::{EstimateError, Gaussian, Result};
use vesta_linalg::faer::{Col, ColRef, Mat, MatRef};
use vesta_linalg::{Cholesky, Named, SYMMETRY_TOL, check_finite, check_symmetric, congruence, symmetrize};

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
    /// [`crate::EstimateError::Linalg`] naming the block at fault: a size mismatch, a
    /// non-finite entry, a `Σxx` or `Σyy` that is not square or not symmetric.
    pub fn new(
        mean_x: ColRef<'_, f64>,
        mean_y: ColRef<'_, f64>,
        sxx: MatRef<'_, f64>,
        sxy: MatRef<'_, f64>,
        syy: MatRef<'_, f64>,
    ) -> Result<Self> {
        Self::from_owned(mean_x.to_owned(), mean_y.to_owned(), sxx.to_owned(), sxy.to_owned(), syy.to_owned())
    }

    /// [`JointGaussian::new`] taking ownership.
    fn from_owned(
        mean_x: Col<f64>,
        mean_y: Col<f64>,
        sxx: Mat<f64>,
        sxy: Mat<f64>,
        syy: Mat<f64>,
    ) -> Result<Self> {
        let (n, m) = (mean_x.nrows(), mean_y.nrows());
        check_len("rows of Σxx", n, sxx.nrows())?;
        check_len("rows of Σyy", m, syy.nrows())?;
        check_len("rows of Σxy", n, sxy.nrows())?;
        check_len("columns of Σxy", m, sxy.ncols())?;
        check_finite(mean_x.as_ref().as_mat()).named("mean_x")?;
        check_finite(mean_y.as_ref().as_mat()).named("mean_y")?;
        check_finite(sxy.as_ref()).named("Σxy")?;
        let (mut sxx, mut syy) = (sxx, syy);
        for (what, s) in [("Σxx", &mut sxx), ("Σyy", &mut syy)] {
            check_symmetric(s.as_ref(), SYMMETRY_TOL).named(what)?;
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
    /// [`crate::EstimateError::Linalg`] with `DimensionMismatch` unless `H` is `m × n` and `R` is
    /// `m × m`; [`crate::EstimateError::Linalg`] for a non-symmetric or non-finite `R`.
    pub fn from_linear(prior: &Gaussian, h: MatRef<'_, f64>, r: MatRef<'_, f64>) -> Result<Self> {
        let n = prior.dim();
        check_len("columns of H", n, h.ncols())?;
        check_len("rows of R", h.nrows(), r.nrows())?;
        check_len("columns of R", h.nrows(), r.ncols())?;
        check_finite(h).named("H")?;
        check_symmetric(r, SYMMETRY_TOL).named("R")?;
        let mean_y = h * prior.mean();
        let sxy = prior.cov() * h.transpose();
        let syy = congruence(h, prior.cov())? + r;
        Self::from_owned(prior.mean().to_owned(), mean_y, prior.cov().to_owned(), sxy, syy)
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
        Gaussian::from_owned(self.mean_x.clone(), self.sxx.clone())
    }

    /// The distribution of `X` given `Y = y` (the homework's equation 16 and its
    /// covariance):
    ///
    /// $$ \mathbb E\[X \mid Y = y\] = \mu_x + \Sigma_{xy} \Sigma_{yy}^{-1} (y - \mu_y), \qquad \operatorname{Cov}\[X \mid Y\] = \Sigma_{xx} - \Sigma_{xy} \Sigma_{yy}^{-1} \Sigma_{yx}. $$
    ///
    /// Through the Cholesky factor `Σyy = L Lᵀ`, never an explicit inverse: one forward
    /// solve gives `W = L⁻¹ Σyx` and `z = L⁻¹ (y − μy)`, then the mean is `μx + Wᵀ z` and
    /// the covariance `Σxx − Wᵀ W`, symmetric by construction (and then exactly).
    /// `O(m³/3 + m²n)`.
    ///
    /// ```
    /// use vesta_estimate::JointGaussian;
    /// use vesta_estimate::faer::{col, mat};
    /// // X ~ N(0, 1), Y = X + V with V ~ N(0, 1): E[X | Y = 2] = 1, Var = 1/2
    /// let (zero, one, two) = (col![0.0], mat![[1.0]], mat![[2.0]]);
    /// let j = JointGaussian::new(zero.as_ref(), zero.as_ref(), one.as_ref(), one.as_ref(), two.as_ref()).unwrap();
    /// let post = j.condition(col![2.0].as_ref()).unwrap();
    /// assert!((post.mean()[0] - 1.0).abs() < 1e-15 && (post.cov()[(0, 0)] - 0.5).abs() < 1e-15);
    /// ```
    ///
    /// # Errors
    /// [`crate::EstimateError::Linalg`]: `NotPositiveDefinite { index }` naming the
    /// failing pivot of `Σyy`; `NonFinite` for a non-finite `y`; `DimensionMismatch`;
    /// `Overflow` when the posterior overflows.
    pub fn condition(&self, y: ColRef<'_, f64>) -> Result<Gaussian> {
        check_len("length of the observation y", self.dim_y(), y.nrows())?;
        check_finite(y.as_mat()).named("observation y")?;
        let residual = Col::from_fn(self.dim_y(), |i| y[i] - self.mean_y[i]);
        // Σyy was validated and made exactly symmetric at construction
        let c = condition_blocks(
            self.mean_x.as_ref(),
            self.sxx.as_ref(),
            self.sxy.as_ref(),
            self.syy.as_ref(),
            residual,
        )?;
        Gaussian::from_owned(c.mean, c.cov)
    }

    /// Conditioning given the residual `e = y ⊖ μy` rather than `y`, with the innovation
    /// statistics: the same code as [`JointGaussian::condition`] (equation 16),
    ///
    /// $$ \mu = \mu_x + \Sigma_{xy} \Sigma_{yy}^{-1} e, \qquad \Sigma = \Sigma_{xx} - \Sigma_{xy} \Sigma_{yy}^{-1} \Sigma_{yx}, $$
    ///
    /// for measurements whose difference from their mean is not a subtraction (a bearing,
    /// wrapped to `(−π, π]`): the unscented filter's update. The covariance is the
    /// conditioning form (there is no `H` for a Joseph form); the result is not re-validated
    /// as a [`Gaussian`] (a filter's estimate), only checked finite.
    ///
    /// ```
    /// use vesta_estimate::JointGaussian;
    /// use vesta_estimate::faer::{col, mat};
    /// let j = JointGaussian::new(col![0.0].as_ref(), col![0.0].as_ref(), mat![[1.0]].as_ref(),
    ///     mat![[1.0]].as_ref(), mat![[2.0]].as_ref()).unwrap();
    /// let u = j.condition_residual(col![2.0].as_ref()).unwrap();
    /// assert!((u.mean[0] - 1.0).abs() < 1e-15 && (u.cov[(0, 0)] - 0.5).abs() < 1e-15);
    /// assert!((u.nis - 2.0).abs() < 1e-15 && (u.gain[(0, 0)] - 0.5).abs() < 1e-15);
    /// ```
    ///
    /// # Errors
    /// As [`JointGaussian::condition`], the residual named `"residual e"`.
    pub fn condition_residual(&self, residual: ColRef<'_, f64>) -> Result<LinearUpdate> {
        let m = self.dim_y();
        check_len("length of the residual e", m, residual.nrows())?;
        check_finite(residual.as_mat()).named("residual e")?;
        let c = condition_blocks(
            self.mean_x.as_ref(),
            self.sxx.as_ref(),
            self.sxy.as_ref(),
            self.syy.as_ref(),
            residual.to_owned(),
        )?;
        let mut lw = c.w.clone();
        c.chol.solve_lower_transpose_in_place(lw.as_mut())?;
        let nis = c.whitened.squared_norm_l2();
        let log_det = c.chol.log_det();
        let log_likelihood = -0.5 * (nis + log_det + m as f64 * (2.0 * std::f64::consts::PI).ln());
        if !(nis.is_finite() && log_likelihood.is_finite()) {
            return Err(vesta_linalg::LinalgError::Overflow { what: "innovation statistics" }.into());
        }
        Ok(LinearUpdate {
            mean: c.mean,
            cov: c.cov,
            innovation: c.residual,
            innovation_cov: self.syy.clone(),
            gain: lw.transpose().to_owned(),
            nis,
            log_likelihood,
            log_det,
        })
    }
}

/// What conditioning on `Y = y` computes, kept for the callers that need more than the
/// posterior (the Kalman update needs the factor of `Σyy` and the whitened residual).
pub(crate) struct Conditioned {
    pub(crate) mean: Col<f64>,
    pub(crate) cov: Mat<f64>,
    pub(crate) residual: Col<f64>,
    /// `z = L⁻¹ (y − μy)`, so that `(y − μy)ᵀ Σyy⁻¹ (y − μy) = ‖z‖²`.
    pub(crate) whitened: Col<f64>,
    /// `W = L⁻¹ Σyx`.
    pub(crate) w: Mat<f64>,
    pub(crate) chol: Cholesky,
}

/// The one implementation of equation 16 and its covariance, shared by
/// [`JointGaussian::condition`] and [`condition_linear`] (and so by the Kalman update).
/// With `Σyy = L Lᵀ`, one forward solve with `n + 1` right-hand sides gives
/// `[W | z] = L⁻¹ [Σyx | y − μy]`, and then
///
/// $$ \mu = \mu_x + \Sigma_{xy} \Sigma_{yy}^{-1} (y - \mu_y) = \mu_x + W^\top z, \qquad \Sigma = \Sigma_{xx} - \Sigma_{xy} \Sigma_{yy}^{-1} \Sigma_{yx} = \Sigma_{xx} - W^\top W. $$
///
/// `syy` must be exactly symmetric and `residual = y − μy`.
pub(crate) fn condition_blocks(
    mean_x: ColRef<'_, f64>,
    sxx: MatRef<'_, f64>,
    sxy: MatRef<'_, f64>,
    syy: MatRef<'_, f64>,
    residual: Col<f64>,
) -> Result<Conditioned> {
    let chol = Cholesky::from_symmetric(syy).named("innovation covariance Σyy")?;
    let (n, m) = (sxy.nrows(), sxy.ncols());
    let mut rhs = Mat::from_fn(m, n + 1, |i, j| if j < n { sxy[(j, i)] } else { residual[i] });
    chol.solve_lower_in_place(rhs.as_mut())?;
    let w = rhs.as_ref().subcols(0, n).to_owned();
    let whitened = rhs.col(n).to_owned();
    let mean = mean_x + w.transpose() * &whitened;
    let mut cov = sxx - w.transpose() * &w;
    symmetrize(cov.as_mut())?;
    // finite input can still overflow (entries near f64::MAX): report it, never return ∞
    overflow_check("conditional mean", mean.as_ref().as_mat())?;
    overflow_check("conditional covariance", cov.as_ref())?;
    overflow_check("whitened residual", whitened.as_ref().as_mat())?;
    Ok(Conditioned { mean, cov, residual, whitened, w, chol })
}

/// `Err(Overflow { what })` unless every entry of `m` is finite.
/// The diagonal of a covariance `what` holds variances: finite and not negative (an
/// O(n) check that catches the common slips before they surface as a failed pivot).
fn check_variances(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    for index in 0..m.nrows().min(m.ncols()) {
        let value = m[(index, index)];
        if !value.is_finite() {
            return Err(vesta_linalg::LinalgError::NonFinite { what, row: index, col: index }.into());
        }
        if value < 0.0 {
            return Err(EstimateError::NegativeVariance { what, index, value });
        }
    }
    Ok(())
}

fn overflow_check(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    match check_finite(m) {
        Ok(()) => Ok(()),
        Err(_) => Err(vesta_linalg::LinalgError::Overflow { what }.into()),
    }
}

/// How the posterior covariance of a linear-Gaussian update is formed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CovarianceForm {
    /// The Joseph form (the default),
    ///
    /// $$ \Sigma^+ = (I - K H) \Sigma (I - K H)^\top + K R K^\top, $$
    ///
    /// a sum of two positive semi-definite terms: it stays symmetric positive
    /// semi-definite under rounding, and even for a gain `K` that is not the optimal one,
    /// at the price of two extra `n × n` products. This is what long runs need.
    #[default]
    Joseph,
    /// The conditioning form of equation 16, `Σ − Σxy Σyy⁻¹ Σyx = Σ − Wᵀ W`. Cheaper,
    /// symmetric by construction, but a difference of two terms: with a very precise
    /// measurement it can lose positive definiteness to cancellation.
    Conditioning,
}

/// The result of [`condition_linear`]: the posterior and the innovation statistics.
#[derive(Clone, Debug)]
pub struct LinearUpdate {
    /// Posterior mean `E[X | Y = y]`.
    pub mean: Col<f64>,
    /// Posterior covariance `Cov[X | Y]`, exactly symmetric.
    pub cov: Mat<f64>,
    /// The innovation `e = y − H μ`.
    pub innovation: Col<f64>,
    /// Its covariance `S = H Σ Hᵀ + R` (that is, `Σyy`).
    pub innovation_cov: Mat<f64>,
    /// The gain `K = Σ Hᵀ S⁻¹` (that is, `Σxy Σyy⁻¹`).
    pub gain: Mat<f64>,
    /// The normalised innovation squared `eᵀ S⁻¹ e`, `χ²(m)` distributed when the model
    /// is right.
    pub nis: f64,
    /// `log N(y; H μ, S) = −½ (eᵀS⁻¹e + log det S + m log 2π)`.
    pub log_likelihood: f64,
    /// `log det S`, from the Cholesky factor of `S`.
    pub log_det: f64,
}

/// Conditions `X ~ N(μ, Σ)` on a linear-Gaussian measurement `Y = H X + V`,
/// `V ~ N(0, R)`, observed as `y`: the joint of [`JointGaussian::from_linear`]
/// (`Σxy = Σ Hᵀ`, `Σyy = H Σ Hᵀ + R`) conditioned by the same code as
/// [`JointGaussian::condition`], with the covariance formed as `form` says. This is
/// the Kalman update (homework equations 28 and 29).
///
/// `Σ` and `R` must be symmetric (the caller has validated them: a Gaussian's covariance,
/// a validated system); every input is checked for finiteness here, and the diagonals of
/// `Σ` and `R` for negative variances.
///
/// ```
/// use vesta_estimate::{condition_linear, CovarianceForm};
/// use vesta_estimate::faer::{col, mat};
/// // X ~ N(0, 1), Y = X + V, V ~ N(0, 1), y = 2
/// let u = condition_linear(col![0.0].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(),
///     mat![[1.0]].as_ref(), col![2.0].as_ref(), CovarianceForm::Joseph).unwrap();
/// assert!((u.mean[0] - 1.0).abs() < 1e-15 && (u.cov[(0, 0)] - 0.5).abs() < 1e-15);
/// assert!((u.gain[(0, 0)] - 0.5).abs() < 1e-15 && (u.nis - 2.0).abs() < 1e-15);
/// ```
///
/// # Errors
/// [`crate::EstimateError::Linalg`]: `DimensionMismatch`; `NonFinite` for a non-finite
/// `y`, mean, `H`, `R` or covariance (named `"measurement y"`, `"mean"`, `"H"`, `"R"`,
/// `"covariance"`); `NotPositiveDefinite { index }` for an innovation covariance that
/// is not positive definite; `Overflow` when the posterior or the innovation statistics
/// overflow. [`crate::EstimateError::NegativeVariance`] for a negative diagonal entry
/// of `R` or of the covariance.
pub fn condition_linear(
    mean: ColRef<'_, f64>,
    cov: MatRef<'_, f64>,
    h: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    y: ColRef<'_, f64>,
    form: CovarianceForm,
) -> Result<LinearUpdate> {
    let (n, m) = (mean.nrows(), h.nrows());
    check_len("rows of the covariance", n, cov.nrows())?;
    check_len("columns of the covariance", n, cov.ncols())?;
    check_len("columns of H", n, h.ncols())?;
    check_len("rows of R", m, r.nrows())?;
    check_len("columns of R", m, r.ncols())?;
    check_len("length of the measurement y", m, y.nrows())?;
    check_finite(mean.as_mat()).named("mean")?;
    check_finite(h).named("H")?;
    check_finite(r).named("R")?;
    check_variances("R", r)?;
    check_variances("covariance", cov)?;
    check_finite(y.as_mat()).named("measurement y")?;
    // a non-finite off-diagonal entry of Σ is found only if something overflows, so that
    // the n² scan costs nothing on good input, and it is blamed rather than the overflow
    let blame_cov = |e: EstimateError| match check_finite(cov) {
        Err(bad) => bad.named("covariance").into(),
        Ok(()) => e,
    };
    let sxy = cov * h.transpose();
    let mut syy = h * &sxy + r;
    symmetrize(syy.as_mut())?;
    overflow_check("innovation covariance Σyy", syy.as_ref()).map_err(blame_cov)?;
    let hx = h * mean;
    let residual = Col::from_fn(m, |i| y[i] - hx[i]);
    let c = condition_blocks(mean, cov, sxy.as_ref(), syy.as_ref(), residual)?;
    // K = Σxy Σyy⁻¹ = (Σyy⁻¹ Σyx)ᵀ = (L⁻ᵀ W)ᵀ: only the backward half of the solve is left
    let mut lw = c.w.clone();
    c.chol.solve_lower_transpose_in_place(lw.as_mut())?;
    let gain = lw.transpose().to_owned();
    let cov_post = match form {
        CovarianceForm::Conditioning => c.cov,
        CovarianceForm::Joseph => {
            // (I − K H) Σ (I − K H)ᵀ with the products distributed so that every one is
            // thin (n × m or m × n): the left factor is (I − K H) Σ = Σ − K Σxyᵀ, and
            // G (I − K H)ᵀ = G − (G Hᵀ) Kᵀ; then + K R Kᵀ
            let left = cov - &gain * sxy.transpose();
            let mut p = &left - (&left * h.transpose()) * gain.transpose() + congruence(gain.as_ref(), r)?;
            symmetrize(p.as_mut())?;
            p
        }
    };
    let nis = c.whitened.squared_norm_l2();
    let log_det = c.chol.log_det();
    let log_likelihood = -0.5 * (nis + log_det + m as f64 * (2.0 * std::f64::consts::PI).ln());
    overflow_check("posterior covariance", cov_post.as_ref()).map_err(blame_cov)?;
    if !(nis.is_finite() && log_likelihood.is_finite()) {
        return Err(blame_cov(vesta_linalg::LinalgError::Overflow { what: "innovation statistics" }.into()));
    }
    Ok(LinearUpdate {
        mean: c.mean,
        cov: cov_post,
        innovation: c.residual,
        innovation_cov: syy,
        gain,
        nis,
        log_likelihood,
        log_det,
    })
}
