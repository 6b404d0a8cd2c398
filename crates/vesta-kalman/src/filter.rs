//! The Kalman filter on the general (faer) path: predict and update, with whole or
//! partial measurements.

use crate::error::{check_finite, check_len};
use crate::{KalmanError, LinearSystem, Result};
use vesta_estimate::{CovarianceForm, Gaussian, condition_linear};
use vesta_linalg::LinalgError;
use vesta_linalg::faer::{Col, ColRef, Mat, MatRef};
use vesta_linalg::{congruence, symmetrize};

/// A state estimate `N(μ, Σ)`: a mean and a covariance as the filter carries them
/// (exactly symmetric; not re-validated at every step as a [`Gaussian`] would be).
#[derive(Clone, Debug, PartialEq)]
pub struct StateEstimate {
    /// `μ`.
    pub mean: Col<f64>,
    /// `Σ`.
    pub cov: Mat<f64>,
}

impl StateEstimate {
    /// As a validated [`Gaussian`].
    ///
    /// # Errors
    /// [`crate::KalmanError::Estimate`] if `Σ` has lost positive semi-definiteness,
    /// [`crate::KalmanError::Linalg`] if it has lost symmetry.
    pub fn to_gaussian(&self) -> Result<Gaussian> {
        Ok(Gaussian::new(self.mean.as_ref(), self.cov.as_ref())?)
    }

    /// The normalised estimation error squared against a known true state,
    /// `(x − μ)ᵀ Σ⁻¹ (x − μ)`: `χ²(n)` distributed for a consistent filter.
    ///
    /// # Errors
    /// [`crate::KalmanError::Linalg`]: `DimensionMismatch`, `NonFinite` for the true state,
    /// `NotPositiveDefinite` naming `"covariance Σ"` for a singular `Σ`.
    pub fn nees(&self, truth: ColRef<'_, f64>) -> Result<f64> {
        check_len("true state", self.mean.nrows(), truth.nrows())?;
        crate::error::check_finite("true state", truth.iter().copied())?;
        let chol = vesta_linalg::Cholesky::new(self.cov.as_ref()).map_err(|e| e.named("covariance Σ"))?;
        let e = truth - &self.mean;
        Ok(chol.inv_quad_form(e.as_ref())?)
    }
}

/// What an update learnt from its measurement: the same fields and methods as
/// [`crate::FixedInnovation`] (`present`, `residual`, `nis`; `dim`, `log_det`,
/// `log_likelihood`), plus the innovation covariance.
#[derive(Clone, Debug)]
pub struct Innovation {
    /// Which components of `y` were present (all of them for a whole measurement).
    pub present: Vec<bool>,
    /// The innovation `e = y − C μ`, one entry per component of `y` (0 for absent ones).
    pub residual: Col<f64>,
    /// Its covariance `S = C Σ Cᵀ + Σv`, over the present components only (`k × k`, in
    /// the order of `y`).
    pub cov: Mat<f64>,
    /// The normalised innovation squared `eᵀ S⁻¹ e`, `χ²(k)` for `k` present components
    /// when the model is right.
    pub nis: f64,
    pub(crate) log_det: f64,
}

impl Innovation {
    /// Number of components present, `k`.
    pub fn dim(&self) -> usize {
        self.cov.nrows()
    }

    /// `log det S`, from the Cholesky factor of `S`.
    pub fn log_det(&self) -> f64 {
        self.log_det
    }

    /// The log-likelihood of the measurement given the past ones,
    /// `log N(y; C μ, S) = −½ (eᵀS⁻¹e + log det S + k log 2π)`.
    pub fn log_likelihood(&self) -> f64 {
        -0.5 * (self.nis + self.log_det + self.dim() as f64 * (2.0 * std::f64::consts::PI).ln())
    }
}

/// The Kalman filter for a [`LinearSystem`], on the general path (faer matrices, any
/// size; for a few states [`crate::FixedKalman`] is several times faster).
///
/// It carries the current estimate `N(μ, Σ)`; [`KalmanFilter::predict`] moves it one
/// step ahead and [`KalmanFilter::update`] conditions it on a measurement. The update
/// *is* the conditioning of Problem 3: the joint of the state and the measurement has
/// `Σxy = Σ Cᵀ` and `Σyy = C Σ Cᵀ + Σv`, and the update calls
/// [`vesta_estimate::condition_linear`], which runs the same code as
/// [`vesta_estimate::JointGaussian::condition`].
///
/// ```
/// use vesta_kalman::faer::{col, mat};
/// use vesta_kalman::{Gaussian, KalmanFilter, LinearSystem};
/// let sys = LinearSystem::new(mat![[1.0]].as_ref(), None, mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref()).unwrap();
/// let mut kf = KalmanFilter::new(&Gaussian::new(col![0.0].as_ref(), mat![[1.0]].as_ref()).unwrap());
/// // gain 1/(1 + 1) = 1/2: the mean moves halfway to the measurement
/// let inn = kf.update(&sys, col![2.0].as_ref()).unwrap();
/// let near = |a: f64, b: f64| (a - b).abs() < 1e-15;
/// assert!(near(kf.mean()[0], 1.0) && near(kf.cov()[(0, 0)], 0.5) && near(inn.nis, 2.0));
/// kf.predict(&sys, None).unwrap();
/// assert!(near(kf.cov()[(0, 0)], 1.5));
/// ```
#[derive(Clone, Debug)]
pub struct KalmanFilter {
    state: StateEstimate,
    form: CovarianceForm,
}

impl KalmanFilter {
    /// Starts from the prior `x_{0|−1} ~ N(μ₀, Σ₀)`, with the Joseph covariance update
    /// (see [`CovarianceForm`] for why that is the default).
    pub fn new(prior: &Gaussian) -> Self {
        Self {
            state: StateEstimate { mean: prior.mean().to_owned(), cov: prior.cov().to_owned() },
            form: CovarianceForm::default(),
        }
    }

    /// The same filter with another covariance form.
    #[must_use]
    pub fn with_form(mut self, form: CovarianceForm) -> Self {
        self.form = form;
        self
    }

    /// The covariance form in use.
    pub fn form(&self) -> CovarianceForm {
        self.form
    }

    /// The current mean `μ`.
    pub fn mean(&self) -> ColRef<'_, f64> {
        self.state.mean.as_ref()
    }

    /// The current covariance `Σ`.
    pub fn cov(&self) -> MatRef<'_, f64> {
        self.state.cov.as_ref()
    }

    /// The current estimate.
    pub fn state(&self) -> &StateEstimate {
        &self.state
    }

    /// Prediction, the homework's equations 26 and 27:
    ///
    /// $$ \mu_{k+1|k} = A \mu_{k|k} + B u_k, \qquad \Sigma_{k+1|k} = A \Sigma_{k|k} A^\top + \Sigma_w. $$
    ///
    /// `u = None` means no input (`B u = 0`).
    ///
    /// # Errors
    /// [`crate::KalmanError::Linalg`]: `DimensionMismatch` for a system of another state
    /// size or an input of the wrong size; `NonFinite` for a NaN input; `Overflow` for a
    /// predicted mean or covariance that overflows (the estimate is then left as it was).
    pub fn predict(&mut self, system: &LinearSystem, u: Option<ColRef<'_, f64>>) -> Result<()> {
        check_len("state of the system", self.state.mean.nrows(), system.state_dim())?;
        system.check_input(u)?;
        let mean = system.propagate(self.state.mean.as_ref(), u);
        // the inputs are finite (a validated system and estimate, a checked u), so anything
        // non-finite here is an overflow; the estimate is then left as it was
        let overflow = |what| KalmanError::from(vesta_linalg::LinalgError::Overflow { what });
        let mut cov = congruence(system.a(), self.state.cov.as_ref())
            .map_err(|_| overflow("predicted covariance"))?
            + system.process_cov();
        symmetrize(cov.as_mut())?;
        // every entry: near f64::MAX rounding can overflow an off-diagonal entry of a
        // covariance whose diagonal is still finite
        if !mean.iter().all(|v| v.is_finite()) {
            return Err(overflow("predicted mean"));
        }
        if vesta_linalg::check_finite(cov.as_ref()).is_err() {
            return Err(overflow("predicted covariance"));
        }
        self.state = StateEstimate { mean, cov };
        Ok(())
    }

    /// Update with a whole measurement, the homework's equations 28 and 29:
    ///
    /// $$ K = \Sigma C^\top (C \Sigma C^\top + \Sigma_v)^{-1}, \qquad \mu^+ = \mu + K (y - C\mu), $$
    ///
    /// and `Σ⁺ = Σ − K C Σ` (equation 29, [`CovarianceForm::Conditioning`]) or its Joseph
    /// form. Through a Cholesky factorisation of the innovation covariance, never an
    /// explicit inverse.
    ///
    /// # Errors
    /// [`crate::KalmanError::Linalg`]: `DimensionMismatch`; `NonFinite` for a NaN in `y`
    /// (say a missing component with [`KalmanFilter::update_partial`]), naming the
    /// component; `NotPositiveDefinite` naming `"innovation covariance S"` and the failing
    /// pivot if `S = C Σ Cᵀ + Σv` is not positive definite.
    pub fn update(&mut self, system: &LinearSystem, y: ColRef<'_, f64>) -> Result<Innovation> {
        check_len("measurement y", system.measurement_dim(), y.nrows())?;
        self.update_components(system, system.c(), system.measurement_cov(), y, vec![true; y.nrows()])
    }

    /// Update with a measurement of which some components may be absent (`None`): the
    /// rows of `C`, the entries of `y` and the block of `Σv` of the present ones are used,
    /// which is exactly conditioning on the present components. With none present the
    /// estimate is left as it is and `Ok(None)` returned.
    ///
    /// # Errors
    /// As [`KalmanFilter::update`].
    pub fn update_partial(&mut self, system: &LinearSystem, y: &[Option<f64>]) -> Result<Option<Innovation>> {
        check_len("measurement y", system.measurement_dim(), y.len())?;
        // a NaN is reported at its component of y, before the present ones are gathered
        check_finite("measurement y", y.iter().map(|v| v.unwrap_or(0.0)))?;
        let idx: Vec<usize> = (0..y.len()).filter(|&i| y[i].is_some()).collect();
        if idx.is_empty() {
            return Ok(None);
        }
        let k = idx.len();
        let c = Mat::from_fn(k, system.state_dim(), |a, j| system.c()[(idx[a], j)]);
        let r = Mat::from_fn(k, k, |a, b| system.measurement_cov()[(idx[a], idx[b])]);
        let yk = Col::from_fn(k, |a| y[idx[a]].unwrap_or_default());
        let present = y.iter().map(Option::is_some).collect();
        self.update_components(system, c.as_ref(), r.as_ref(), yk.as_ref(), present).map(Some)
    }

    fn update_components(
        &mut self,
        system: &LinearSystem,
        c: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        y: ColRef<'_, f64>,
        present: Vec<bool>,
    ) -> Result<Innovation> {
        check_len("state of the system", self.state.mean.nrows(), system.state_dim())?;
        check_finite("measurement y", y.iter().copied())?;
        let u = condition_linear(self.state.mean.as_ref(), self.state.cov.as_ref(), c, r, y, self.form)
            .map_err(|e| match e {
                // the Kalman name of Σyy, as the fixed path says it
                vesta_estimate::EstimateError::Linalg(LinalgError::NotPositiveDefinite { index, .. }) => {
                    KalmanError::Linalg(LinalgError::NotPositiveDefinite {
                        what: "innovation covariance S",
                        index,
                    })
                }
                other => other.into(),
            })?;
        self.state = StateEstimate { mean: u.mean, cov: u.cov };
        // the residual spread back over every component of y, 0 where absent
        let mut residual = Col::zeros(present.len());
        for (a, i) in (0..present.len()).filter(|&i| present[i]).enumerate() {
            residual[i] = u.innovation[a];
        }
        Ok(Innovation { present, residual, cov: u.innovation_cov, nis: u.nis, log_det: u.log_det })
    }
}
