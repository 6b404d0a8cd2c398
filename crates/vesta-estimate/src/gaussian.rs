//! Gaussian random vectors `X ~ N(μ, Σ)`: validation, sampling, density, Mahalanobis
//! distance, marginals and affine maps.

use crate::error::check_len;
use crate::{EstimateError, Result};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use vesta_linalg::faer::{Col, ColRef, Mat, MatRef, Side};
use vesta_linalg::{
    Cholesky, Named, SYMMETRY_TOL, check_finite, check_square, check_symmetric, congruence,
    sample_covariance, sample_mean, symmetrize,
};

/// A Gaussian random vector `X ~ N(μ, Σ)` of dimension `n`.
///
/// The covariance is checked once, at construction: finite, symmetric within
/// [`SYMMETRY_TOL`] (then symmetrised exactly), and positive semi-definite. A positive
/// definite `Σ` is kept with its Cholesky factor `L`; a singular one (allowed: a
/// component may be known exactly) with a square root from its eigendecomposition, and
/// then has no density.
///
/// ```
/// use vesta_estimate::Gaussian;
/// use vesta_estimate::faer::{col, mat};
/// let g = Gaussian::new(col![1.0, 2.0].as_ref(), mat![[4.0, 0.0], [0.0, 1.0]].as_ref()).unwrap();
/// // Mahalanobis distance of (3, 2): (3 − 1)/2 = 1 standard deviation
/// assert!((g.mahalanobis(col![3.0, 2.0].as_ref()).unwrap() - 1.0).abs() < 1e-15);
/// ```
#[derive(Clone, Debug)]
pub struct Gaussian {
    mean: Col<f64>,
    cov: Mat<f64>,
    /// `S` with `S Sᵀ = Σ`: the Cholesky factor when `Σ` is positive definite.
    sqrt: Mat<f64>,
    chol: Option<Cholesky>,
}

impl Gaussian {
    /// `N(mean, cov)`, validated as described above. Like every constructor of the
    /// workspace it borrows its matrices (`MatRef`/`ColRef`: pass `m.as_ref()`) and owns
    /// what it returns.
    ///
    /// # Errors
    /// [`EstimateError::Linalg`] for a covariance that is not square, finite or
    /// symmetric, a non-finite mean, or a mean of the wrong length (each naming `"mean"`
    /// or `"covariance"`); [`EstimateError::NotPositiveSemiDefinite`] for an eigenvalue
    /// below `−n·10⁻¹²·max|λ|`.
    pub fn new(mean: ColRef<'_, f64>, cov: MatRef<'_, f64>) -> Result<Self> {
        Self::from_owned(mean.to_owned(), cov.to_owned())
    }

    /// [`Gaussian::new`] taking ownership (no copy), for this crate's own results.
    pub(crate) fn from_owned(mean: Col<f64>, cov: Mat<f64>) -> Result<Self> {
        let n = check_square(cov.as_ref()).named("covariance")?;
        check_len("length of the mean", n, mean.nrows())?;
        check_finite(mean.as_ref().as_mat()).named("mean")?;
        check_symmetric(cov.as_ref(), SYMMETRY_TOL).named("covariance")?;
        let mut cov = cov;
        symmetrize(cov.as_mut())?;
        if let Ok(chol) = Cholesky::from_symmetric(cov.as_ref()) {
            let sqrt = chol.l().to_owned();
            return Ok(Self { mean, cov, sqrt, chol: Some(chol) });
        }
        let evd = cov
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| EstimateError::Decomposition { what: "covariance" })?;
        let s = evd.S().column_vector();
        let max = (0..n).map(|i| s[i].abs()).fold(0.0, f64::max);
        let min = (0..n).map(|i| s[i]).fold(f64::INFINITY, f64::min);
        if min < -(n as f64) * 1e-12 * max {
            return Err(EstimateError::NotPositiveSemiDefinite { what: "covariance", min_eigenvalue: min });
        }
        let u = evd.U();
        let sqrt = Mat::from_fn(n, n, |i, j| u[(i, j)] * s[j].max(0.0).sqrt());
        Ok(Self { mean, cov, sqrt, chol: None })
    }

    /// The Gaussian fitted to data, for when `Σ` must be estimated: the sample mean and
    /// the unbiased sample covariance of the rows of `samples` (`k × n`, one sample per
    /// row; see [`vesta_linalg::sample_covariance`]).
    ///
    /// ```
    /// use vesta_estimate::Gaussian;
    /// use vesta_estimate::faer::mat;
    /// let g = Gaussian::from_samples(mat![[1.0, 2.0], [3.0, 2.0], [5.0, 8.0]].as_ref()).unwrap();
    /// assert_eq!((g.mean()[0], g.cov()[(0, 1)]), (3.0, 6.0));
    /// ```
    ///
    /// # Errors
    /// [`EstimateError::Linalg`] with `TooFewSamples` for fewer than two samples, or
    /// `NonFinite`.
    pub fn from_samples(samples: MatRef<'_, f64>) -> Result<Self> {
        Self::from_owned(sample_mean(samples)?, sample_covariance(samples)?)
    }

    /// The standard normal `N(0, I)` of dimension `n`.
    ///
    /// # Panics
    /// If the `n × n` identity cannot be allocated (`n²` overflowing or beyond memory),
    /// as any matrix of that size would.
    pub fn standard(n: usize) -> Self {
        Self::from_owned(Col::zeros(n), Mat::identity(n, n)).expect("the identity is a covariance")
    }

    /// Dimension `n`.
    pub fn dim(&self) -> usize {
        self.mean.nrows()
    }

    /// The mean `μ = E[X]`.
    pub fn mean(&self) -> ColRef<'_, f64> {
        self.mean.as_ref()
    }

    /// The covariance `Σ = E[(X − μ)(X − μ)ᵀ]` (homework equation 10), exactly symmetric.
    pub fn cov(&self) -> MatRef<'_, f64> {
        self.cov.as_ref()
    }

    /// The Cholesky factor of `Σ`, if `Σ` is positive definite (the type is re-exported
    /// as `vesta_estimate::Cholesky`).
    pub fn cholesky(&self) -> Option<&Cholesky> {
        self.chol.as_ref()
    }

    /// One draw `μ + S z` with `z ~ N(0, I)` drawn from `rng` and `S Sᵀ = Σ`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Col<f64> {
        let n = self.dim();
        let z = Col::<f64>::from_fn(n, |_| StandardNormal.sample(rng));
        Col::from_fn(n, |i| self.mean[i] + (0..n).map(|j| self.sqrt[(i, j)] * z[j]).sum::<f64>())
    }

    /// The squared Mahalanobis distance `(x − μ)ᵀ Σ⁻¹ (x − μ)`, through one triangular
    /// solve.
    ///
    /// # Errors
    /// [`EstimateError::Singular`]; [`EstimateError::Linalg`]: `DimensionMismatch`,
    /// `NonFinite` for a non-finite point, `Overflow` when the distance overflows.
    pub fn mahalanobis_squared(&self, x: ColRef<'_, f64>) -> Result<f64> {
        let chol = self.chol.as_ref().ok_or(EstimateError::Singular { what: "covariance" })?;
        check_len("length of the point x", self.dim(), x.nrows())?;
        check_finite(x.as_mat()).named("point x")?;
        let d = Col::from_fn(self.dim(), |i| x[i] - self.mean[i]);
        let q = chol.inv_quad_form(d.as_ref())?;
        // a point so far out that the distance overflows is reported, not returned as ∞
        if q.is_finite() {
            Ok(q)
        } else {
            Err(vesta_linalg::LinalgError::Overflow { what: "Mahalanobis distance" }.into())
        }
    }

    /// The Mahalanobis distance `√((x − μ)ᵀ Σ⁻¹ (x − μ))`.
    ///
    /// # Errors
    /// As [`Gaussian::mahalanobis_squared`].
    pub fn mahalanobis(&self, x: ColRef<'_, f64>) -> Result<f64> {
        Ok(self.mahalanobis_squared(x)?.sqrt())
    }

    /// The log-density
    ///
    /// $$ \log p(x) = -\tfrac12 \big( n \log 2\pi + \log\det\Sigma + (x - \mu)^\top \Sigma^{-1} (x - \mu) \big) $$
    ///
    /// # Errors
    /// As [`Gaussian::mahalanobis_squared`].
    pub fn log_pdf(&self, x: ColRef<'_, f64>) -> Result<f64> {
        let q = self.mahalanobis_squared(x)?;
        let log_det = self.chol.as_ref().map_or(0.0, Cholesky::log_det);
        Ok(-0.5 * (self.dim() as f64 * (2.0 * std::f64::consts::PI).ln() + log_det + q))
    }

    /// The marginal of the components `idx` (in that order): `N(μ[idx], Σ[idx, idx])`.
    ///
    /// # Errors
    /// [`EstimateError::InvalidIndex`] for an index out of range or repeated.
    pub fn marginal(&self, idx: &[usize]) -> Result<Gaussian> {
        let n = self.dim();
        for (k, &i) in idx.iter().enumerate() {
            if i >= n || idx[..k].contains(&i) {
                return Err(EstimateError::InvalidIndex { index: i, dim: n });
            }
        }
        let k = idx.len();
        Gaussian::from_owned(
            Col::from_fn(k, |a| self.mean[idx[a]]),
            Mat::from_fn(k, k, |a, b| self.cov[(idx[a], idx[b])]),
        )
    }

    /// The affine image `A X + b ~ N(Aμ + b, A Σ Aᵀ)`.
    ///
    /// # Errors
    /// [`EstimateError::Linalg`] with `DimensionMismatch` unless `A` is `m × n` and `b` has length `m`.
    pub fn affine(&self, a: MatRef<'_, f64>, b: ColRef<'_, f64>) -> Result<Gaussian> {
        check_len("columns of A", self.dim(), a.ncols())?;
        check_len("length of the offset b", a.nrows(), b.nrows())?;
        check_finite(a).named("A")?;
        check_finite(b.as_mat()).named("offset b")?;
        let mean = Col::from_fn(a.nrows(), |i| {
            b[i] + (0..self.dim()).map(|j| a[(i, j)] * self.mean[j]).sum::<f64>()
        });
        Gaussian::from_owned(mean, congruence(a, self.cov.as_ref())?)
    }
}
