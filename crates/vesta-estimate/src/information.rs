//! The information form of linear-Gaussian estimation: `k` stacked measurements in
//! `O(k·n²)` instead of the `O((k·m)³)` of conditioning on all of them at once.

use crate::error::check_len;
use crate::{EstimateError, Gaussian, Result};
use std::borrow::Cow;
use vesta_linalg::faer::{Col, ColRef, Mat, MatRef};
use vesta_linalg::{Cholesky, LinalgError, Named, check_finite, symmetrize, weighted_dot};

/// Accumulates the information matrix and vector of a state `X ~ N(μ₀, Σ₀)` observed
/// through independent linear-Gaussian measurements `y_k = H_k X + v_k`,
/// `v_k ~ N(0, R_k)`:
///
/// $$ \Lambda = \Sigma_0^{-1} + \sum_k H_k^\top R_k^{-1} H_k, \qquad \eta = \Sigma_0^{-1}\mu_0 + \sum_k H_k^\top R_k^{-1} y_k, $$
///
/// and the posterior is `N(Λ⁻¹η, Λ⁻¹)`: the same as [`crate::JointGaussian::condition`]
/// on the stacked measurements (the two routes are cross-checked in the tests), at a
/// cost linear in the number of measurements. Each `R_k` is applied through its Cholesky
/// factor (`H_k` and `y_k` are whitened), never inverted.
///
/// ```
/// use vesta_estimate::{Gaussian, InformationEstimator};
/// use vesta_estimate::faer::{col, mat};
/// // prior N(0, 4), two measurements of x with variance 1: precision 1/4 + 2
/// let mut est = InformationEstimator::new(&Gaussian::new(col![0.0].as_ref(), mat![[4.0]].as_ref()).unwrap()).unwrap();
/// est.add_independent(mat![[1.0], [1.0]].as_ref(), &[1.0, 1.0], col![1.0, 2.0].as_ref()).unwrap();
/// let post = est.estimate().unwrap();
/// assert!((post.cov()[(0, 0)] - 1.0 / 2.25).abs() < 1e-15);
/// assert!((post.mean()[0] - 3.0 / 2.25).abs() < 1e-15);
/// ```
#[derive(Clone, Debug)]
pub struct InformationEstimator {
    info: Mat<f64>,
    eta: Col<f64>,
    count: usize,
}

impl InformationEstimator {
    /// Starts from the prior: `Λ = Σ₀⁻¹`, `η = Σ₀⁻¹ μ₀` (by Cholesky solves).
    ///
    /// # Errors
    /// [`EstimateError::Singular`] for a prior without a density (a singular `Σ₀`);
    /// [`EstimateError::Linalg`] with `Overflow` when `Σ₀⁻¹` overflows (a covariance near
    /// the smallest `f64`).
    pub fn new(prior: &Gaussian) -> Result<Self> {
        let chol = prior.cholesky().ok_or(EstimateError::Singular { what: "prior" })?;
        let n = prior.dim();
        // a prior covariance near the smallest f64 has an information beyond the largest
        let mut info =
            chol.solve(Mat::<f64>::identity(n, n).as_ref()).named("information matrix Λ = Σ₀⁻¹")?;
        symmetrize(info.as_mut())?;
        let eta = chol.solve_vec(prior.mean()).named("information vector η = Σ₀⁻¹ μ₀")?;
        Ok(Self { info, eta, count: 0 })
    }

    /// Dimension `n` of the state.
    pub fn dim(&self) -> usize {
        self.eta.nrows()
    }

    /// Number of measurement rows added so far.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Adds `y = H X + v`, `v ~ N(0, R)` with a full `m × m` covariance `R`.
    ///
    /// # Errors
    /// [`EstimateError::Linalg`] with `DimensionMismatch`; [`EstimateError::Linalg`] for an `R` that is
    /// not symmetric positive definite (naming the pivot) or non-finite input, and
    /// `Overflow` when `Λ` or `η` would overflow (the estimator is then left as it was).
    pub fn add(&mut self, h: MatRef<'_, f64>, r: MatRef<'_, f64>, y: ColRef<'_, f64>) -> Result<()> {
        self.check(h, y)?;
        check_len("rows of R", h.nrows(), r.nrows())?;
        let chol = Cholesky::new(r).named("R")?;
        let mut hw = h.to_owned();
        chol.solve_lower_in_place(hw.as_mut()).named("whitened H")?;
        let mut yw = y.to_owned();
        chol.solve_lower_in_place(yw.as_mat_mut()).named("whitened y")?;
        self.accumulate(hw.as_ref(), yw.as_ref(), |_| 1.0)
    }

    /// Adds `m` independent scalar measurements `y_i = h_iᵀ X + v_i`, `v_i ~ N(0, r_i)`
    /// (a diagonal `R`), in `O(m·n²)`.
    ///
    /// # Errors
    /// [`EstimateError::Linalg`]: `DimensionMismatch`; `NonFinite` or `NotPositiveDefinite`
    /// naming `"variances"` for a variance that is not finite and positive; non-finite
    /// input; `Overflow` when `Λ` or `η` would overflow (the estimator is then left as it
    /// was).
    pub fn add_independent(
        &mut self,
        h: MatRef<'_, f64>,
        variances: &[f64],
        y: ColRef<'_, f64>,
    ) -> Result<()> {
        self.check(h, y)?;
        check_len("variances", h.nrows(), variances.len())?;
        if let Some(i) = variances.iter().position(|v| !v.is_finite()) {
            return Err(LinalgError::NonFinite { what: "variances", row: i, col: 0 }.into());
        }
        // each variance is a 1x1 covariance that must be positive definite (its inverse
        // is the measurement's weight)
        if let Some(i) = variances.iter().position(|&v| v <= 0.0) {
            return Err(LinalgError::NotPositiveDefinite { what: "variances", index: i }.into());
        }
        self.accumulate(h, y, |i| 1.0 / variances[i])
    }

    fn check(&self, h: MatRef<'_, f64>, y: ColRef<'_, f64>) -> Result<()> {
        check_len("columns of H", self.dim(), h.ncols())?;
        check_len("length of the measurement y", h.nrows(), y.nrows())?;
        check_finite(h).named("H")?;
        check_finite(y.as_mat()).named("measurement y")?;
        Ok(())
    }

    /// `Λ += Σ_i w_i h_i h_iᵀ`, `η += Σ_i w_i h_i y_i` over the rows `h_i` of `H`: the
    /// `n(n+3)/2` weighted dot products over the (contiguous) columns of `H`, vectorised,
    /// in blocks of rows small enough for all the columns of a block to stay in L1.
    fn accumulate(
        &mut self,
        h: MatRef<'_, f64>,
        y: ColRef<'_, f64>,
        weight: impl Fn(usize) -> f64,
    ) -> Result<()> {
        const BLOCK: usize = 512;
        let (m, n) = (h.nrows(), self.dim());
        let cols: Vec<Cow<'_, [f64]>> = (0..n).map(|a| contiguous(h.col(a))).collect();
        let y = contiguous(y);
        let w: Vec<f64> = (0..m).map(&weight).collect();
        // the inputs are finite (checked), so a dot product fails only by overflowing,
        // and so does a weight 1/r of a subnormal r
        let overflow = || EstimateError::from(LinalgError::Overflow { what: "information matrix Λ" });
        if w.iter().any(|v| !v.is_finite()) {
            return Err(overflow());
        }
        let mut sums = vec![0.0; n * (n + 1)];
        for start in (0..m).step_by(BLOCK) {
            let r = start..m.min(start + BLOCK);
            let w = &w[r.clone()];
            for a in 0..n {
                let ca = &cols[a][r.clone()];
                sums[a * (n + 1) + n] += weighted_dot(w, ca, &y[r.clone()]).map_err(|_| overflow())?;
                for b in 0..=a {
                    sums[a * (n + 1) + b] +=
                        weighted_dot(w, ca, &cols[b][r.clone()]).map_err(|_| overflow())?;
                }
            }
        }
        // commit only a finite result
        let eta = Col::from_fn(n, |a| self.eta[a] + sums[a * (n + 1) + n]);
        let info = Mat::from_fn(n, n, |a, b| {
            let (a, b) = (a.max(b), a.min(b));
            self.info[(a, b)] + sums[a * (n + 1) + b]
        });
        if eta.iter().chain(info.col_iter().flat_map(|c| c.iter())).any(|v| !v.is_finite()) {
            return Err(overflow());
        }
        (self.eta, self.info) = (eta, info);
        self.count += m;
        Ok(())
    }

    /// The posterior `N(Λ⁻¹η, Λ⁻¹)`, by a Cholesky factorisation of `Λ` (the covariance
    /// is the one inverse the result needs, computed as the solve `Λ Σ = I`).
    ///
    /// # Errors
    /// [`EstimateError::Linalg`] if `Λ` has lost positive definiteness to rounding.
    pub fn estimate(&self) -> Result<Gaussian> {
        // Λ is exactly symmetric by construction (the lower triangle is mirrored)
        let chol = Cholesky::from_symmetric(self.info.as_ref()).named("information matrix Λ")?;
        let n = self.dim();
        let mean = chol.solve_vec(self.eta.as_ref())?;
        let mut cov = chol.solve(Mat::<f64>::identity(n, n).as_ref())?;
        symmetrize(cov.as_mut())?;
        Gaussian::from_owned(mean, cov)
    }
}

/// A column as a slice: borrowed when it is contiguous (as faer allocates them), copied
/// otherwise.
fn contiguous(c: ColRef<'_, f64>) -> Cow<'_, [f64]> {
    match c.try_as_col_major() {
        Some(c) => Cow::Borrowed(c.as_slice()),
        None => Cow::Owned(c.iter().copied().collect()),
    }
}

/// The stationary car of the homework's Problem 3: a position `x ∈ ℝⁿ` with prior
/// `N(μ₀, Σ₀)` measured `k` times as `y_i = H x + v_i`, `v_i ~ N(0, R)` independent.
/// Returns the posterior after each measurement, `E[X | y₁..y_i]` and its covariance, for
/// `i = 1..k`, each in `O(n³ + m³)` (information accumulated, never re-solving the past).
/// As `k` grows the covariance shrinks like `(Σ₀⁻¹ + k HᵀR⁻¹H)⁻¹ ~ (HᵀR⁻¹H)⁻¹/k`.
///
/// # Errors
/// [`EstimateError::Empty`] for no measurements, and those of [`InformationEstimator`].
pub fn stationary_car(
    prior: &Gaussian,
    h: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    measurements: &[Col<f64>],
) -> Result<Vec<Gaussian>> {
    if measurements.is_empty() {
        return Err(EstimateError::Empty);
    }
    let mut est = InformationEstimator::new(prior)?;
    measurements
        .iter()
        .map(|y| {
            est.add(h, r, y.as_ref())?;
            est.estimate()
        })
        .collect()
}
