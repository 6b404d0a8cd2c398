//! The extended Kalman filter on fixed-size arrays.

use super::check::{check_iterations, check_mat, check_noise, check_vec, gather, split_partial};
use super::model::{Manifold, MeasurementModel, ProcessModel, Vector};
use crate::fixed::update_core;
use crate::{FixedInnovation, FixedKalman, Result};
use vesta_estimate::CovarianceForm;
use vesta_linalg::LinalgError;
use vesta_linalg::small::{SMat, SVec, add, mul, mul_t, mul_t_symmetric};

/// The most iterations [`FixedEkf::with_iterations`] accepts.
pub const MAX_ITERATIONS: usize = 100;

/// The extended Kalman filter on fixed-size arrays, `N` states: the linear filter's
/// equations (26–29) applied to the linearisation of the models at the current estimate.
///
/// Prediction, with `F = ∂f/∂x` at `μ` ([`ProcessModel::jacobian`]):
///
/// $$ \mu^- = f(\mu, u, \Delta t), \qquad \Sigma^- = F \Sigma F^\top + Q(\mu, u, \Delta t). $$
///
/// Update, with `H = ∂h/∂x` at `μ` ([`MeasurementModel::jacobian`]) and the residual
/// `e = y ⊖ h(μ)` ([`MeasurementModel::residual`]):
///
/// $$ S = H \Sigma H^\top + R, \qquad K = \Sigma H^\top S^{-1}, \qquad \mu^+ = \mu \oplus K e, \qquad \Sigma^+ = (I - K H) \Sigma (I - K H)^\top + K R K^\top, $$
///
/// the Joseph form by default, as everywhere in vesta (or `Σ − K H Σ`, chosen with
/// [`FixedEkf::with_form`]). The update runs **the code of [`FixedKalman`]'s update** with
/// `C = H`, so on a linear model the two filters agree to rounding (a test checks it).
/// `⊕` is the state's [`Manifold`] (`S`, [`Vector`] by default; an [`Angles`](super::Angles)
/// keeps a heading in `(−π, π]`).
///
/// The filter does not hold its models: each call takes them, so one filter can be
/// updated by sensors of different sizes (`M` is a parameter of the update, not of the
/// filter), and a model may change from step to step. Innovations are
/// [`FixedInnovation`]s, with the NIS and the log-likelihood of `e ~ N(0, S)`.
///
/// **Iterated EKF.** [`FixedEkf::with_iterations`] relinearises the update around its own
/// result (Gauss–Newton on the posterior), for measurements too nonlinear for one
/// linearisation:
///
/// $$ x_{i+1} = \mu \oplus K_i \big( y \ominus h(x_i) - H_i (\mu \ominus x_i) \big), \qquad x_0 = \mu, $$
///
/// with `H_i`, `K_i` at `x_i`, until a step moves every component by at most the
/// tolerance times its posterior standard deviation (of that linearisation). The covariance is that of the last
/// linearisation; the innovation statistics are those of the first (the measurement's
/// predictive distribution given the past, `N(h(μ), S)`).
///
/// ```
/// use vesta_kalman::nonlinear::{FixedEkf, MeasurementModel, Real};
/// use vesta_kalman::SMat;
/// /// The squared distance from the origin, measured.
/// struct Square;
/// impl MeasurementModel<1, 1> for Square {
///     fn h<S: Real>(&self, x: &[S; 1]) -> [S; 1] { [x[0] * x[0]] }
///     fn noise(&self, _x: &[f64; 1]) -> SMat<1, 1> { [[0.04]] }
/// }
/// let mut ekf = FixedEkf::new([2.0], [[0.01]]).unwrap();
/// // H = 2μ = 4, S = 16 · 0.01 + 0.04 = 0.2, K = 0.04 / 0.2 = 0.2
/// let inn = ekf.update(&Square, &[4.4]).unwrap();
/// assert!((ekf.mean()[0] - 2.08).abs() < 1e-12);
/// assert!((inn.nis - 0.16 / 0.2).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct FixedEkf<const N: usize, S = Vector> {
    mean: SVec<N>,
    cov: SMat<N, N>,
    form: CovarianceForm,
    space: S,
    iterations: usize,
    tolerance: f64,
}

impl<const N: usize> FixedEkf<N, Vector> {
    /// The filter from the prior `N(μ₀, Σ₀)`, on plain vectors, with the Joseph form and
    /// one linearisation per update.
    ///
    /// # Errors
    /// As [`FixedKalman::new`]: a non-finite or non-symmetric prior, or a covariance that
    /// is not positive semi-definite.
    pub fn new(mean: SVec<N>, cov: SMat<N, N>) -> Result<Self> {
        let prior = FixedKalman::<N, 0, 0>::new(mean, cov)?;
        Ok(Self {
            mean: *prior.mean(),
            cov: *prior.cov(),
            form: CovarianceForm::default(),
            space: Vector,
            iterations: 1,
            tolerance: 0.0,
        })
    }
}

impl<const N: usize> FixedEkf<N, Vector> {
    /// The filter from a prior given as a [`Gaussian`](vesta_estimate::Gaussian), as
    /// [`FixedKalman::from_gaussian`] takes it.
    ///
    /// # Errors
    /// [`crate::KalmanError::Linalg`] with `DimensionMismatch` unless the prior has `N`
    /// entries.
    pub fn from_gaussian(prior: &vesta_estimate::Gaussian) -> Result<Self> {
        let p = FixedKalman::<N, 0, 0>::from_gaussian(prior)?;
        Self::new(*p.mean(), *p.cov())
    }
}

impl<const N: usize, S: Manifold<N>> FixedEkf<N, S> {
    /// The same filter on the manifold `space` (an [`Angles`](super::Angles) for a state
    /// holding a heading). The mean is put on it (`μ ⊕ 0`: a heading is wrapped).
    pub fn with_space<T: Manifold<N>>(self, space: T) -> FixedEkf<N, T> {
        let mean = space.add(&self.mean, &[0.0; N]);
        FixedEkf {
            mean,
            cov: self.cov,
            form: self.form,
            space,
            iterations: self.iterations,
            tolerance: self.tolerance,
        }
    }

    /// The same filter with another covariance form.
    #[must_use]
    pub fn with_form(mut self, form: CovarianceForm) -> Self {
        self.form = form;
        self
    }

    /// The iterated EKF: at most `max_iterations` linearisations per update (1 is the
    /// plain EKF), stopping early once a step moves every component by at most
    /// `tolerance` posterior standard deviations.
    ///
    /// # Errors
    /// [`KalmanError::InvalidParameter`](crate::KalmanError::InvalidParameter) unless `1 ≤ max_iterations ≤ 100`
    /// ([`MAX_ITERATIONS`]) and `tolerance` is finite and non-negative.
    pub fn with_iterations(mut self, max_iterations: usize, tolerance: f64) -> Result<Self> {
        check_iterations(max_iterations, tolerance)?;
        (self.iterations, self.tolerance) = (max_iterations, tolerance);
        Ok(self)
    }

    /// The covariance form in use.
    pub fn form(&self) -> CovarianceForm {
        self.form
    }

    /// The state's manifold.
    pub fn space(&self) -> &S {
        &self.space
    }

    /// The current mean.
    pub fn mean(&self) -> &SVec<N> {
        &self.mean
    }

    /// The current covariance (exactly symmetric).
    pub fn cov(&self) -> &SMat<N, N> {
        &self.cov
    }

    /// Prediction through the process model with input `u` over `dt` (see the type's
    /// docs for the equations).
    ///
    /// # Errors
    /// [`KalmanError::Linalg`](crate::KalmanError::Linalg): `NonFinite` naming `"control input u"`, `"time step dt"`,
    /// `"process model f(x, u, dt)"`, `"Jacobian F of the process model"` or
    /// `"process noise Q"`; `NotSymmetric` or [`KalmanError::Estimate`](crate::KalmanError::Estimate) (a negative
    /// variance) for `Q`; `Overflow` for a predicted covariance that overflows. The
    /// estimate is then left as it was.
    pub fn predict<const P: usize, F: ProcessModel<N, P>>(
        &mut self,
        model: &F,
        u: &SVec<P>,
        dt: f64,
    ) -> Result<()> {
        self.predict_cross(model, u, dt).map(|_| ())
    }

    /// [`FixedEkf::predict`], returning `Cov(x_k, x_{k+1}) = Σ Fᵀ` (for the smoother) from
    /// the same Jacobian.
    pub(crate) fn predict_cross<const P: usize, F: ProcessModel<N, P>>(
        &mut self,
        model: &F,
        u: &SVec<P>,
        dt: f64,
    ) -> Result<SMat<N, N>> {
        check_vec("control input u", u)?;
        check_vec("time step dt", &[dt])?;
        let (fx, jac) = model.jacobian(&self.mean, u, dt);
        check_vec("process model f(x, u, dt)", &fx)?;
        check_mat("Jacobian F of the process model", &jac)?;
        let q = check_noise("process noise Q", model.noise(&self.mean, u, dt))?;
        let mean = self.space.add(&fx, &[0.0; N]);
        check_vec("process model f(x, u, dt)", &mean)?;
        let cov = add(&mul_t_symmetric(&mul(&jac, &self.cov), &jac), &q);
        check_mat("predicted covariance", &cov)
            .map_err(|_| LinalgError::Overflow { what: "predicted covariance" })?;
        let cross = mul_t(&self.cov, &jac);
        check_mat("cross-covariance", &cross)
            .map_err(|_| LinalgError::Overflow { what: "cross-covariance" })?;
        (self.mean, self.cov) = (mean, cov);
        Ok(cross)
    }

    /// Update with a whole measurement `y` of the model (see the type's docs).
    ///
    /// # Errors
    /// [`KalmanError::Linalg`](crate::KalmanError::Linalg): `NonFinite` naming `"measurement y"`,
    /// `"measurement model h(x)"`, `"Jacobian H of the measurement model"`,
    /// `"measurement residual"` or `"measurement noise R"`; `NotSymmetric` or
    /// [`KalmanError::Estimate`](crate::KalmanError::Estimate) for `R`; `NotPositiveDefinite` naming
    /// `"innovation covariance S"`; `Overflow` for a posterior that overflows. The
    /// estimate is then left as it was.
    pub fn update<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &SVec<M>,
    ) -> Result<FixedInnovation<M>> {
        check_vec("measurement y", y)?;
        self.update_mask(model, y, &[true; M])
    }

    /// Update with some components absent (`None`): conditioning on the present ones, as
    /// [`FixedKalman::update_partial`]; `Ok(None)`, the estimate unchanged, with none
    /// present.
    ///
    /// # Errors
    /// As [`FixedEkf::update`].
    pub fn update_partial<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &[Option<f64>; M],
    ) -> Result<Option<FixedInnovation<M>>> {
        match split_partial(y)? {
            None => Ok(None),
            Some((present, values)) => self.update_mask(model, &values, &present).map(Some),
        }
    }

    fn update_mask<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &SVec<M>,
        present: &[bool; M],
    ) -> Result<FixedInnovation<M>> {
        let r = check_noise("measurement noise R", model.noise(&self.mean))?;
        let g = gather(present);
        let rk = g.block(&r);
        let mut x = self.mean;
        let mut first: Option<FixedInnovation<M>> = None;
        let mut cov = self.cov;
        for it in 0..self.iterations {
            let (yhat, jac) = model.jacobian(&x);
            check_vec("measurement model h(x)", &yhat)?;
            check_mat("Jacobian H of the measurement model", &jac)?;
            // absent components take the predicted value: their residual is never read
            let yfull: SVec<M> = std::array::from_fn(|i| if present[i] { y[i] } else { yhat[i] });
            let mut e = model.residual(&yfull, &yhat);
            check_vec("measurement residual", &e)?;
            if it > 0 {
                // y ⊖ h(x_i) − H_i (μ ⊖ x_i)
                let d = self.space.difference(&self.mean, &x);
                for (ei, row) in e.iter_mut().zip(&jac) {
                    *ei -= row.iter().zip(&d).map(|(h, d)| h * d).sum::<f64>();
                }
            }
            let hk: SMat<M, N> = std::array::from_fn(|a| jac[g.at(a)]);
            let ek = g.vec(&e);
            cov = self.cov;
            // a whole measurement with the count known at compile time, so that the
            // factorisation and the solves unroll (as FixedKalman::update's do)
            let (pct, alpha, nis, pivots) = if g.k == M {
                update_core(&mut cov, self.form, &hk, &rk, &ek, M)?
            } else {
                update_core(&mut cov, self.form, &hk, &rk, &ek, g.k)?
            };
            // alpha is 0 past k: the sum runs over all M entries, unrolled
            let dx: SVec<N> = std::array::from_fn(|i| (0..M).map(|a| pct[i][a] * alpha[a]).sum());
            let next = self.space.add(&self.mean, &dx);
            if first.is_none() {
                first = Some(FixedInnovation { present: *present, residual: g.scatter(&ek), nis, pivots });
            }
            let step = self.space.difference(&next, &x);
            x = next;
            // in units of this linearisation's posterior deviations: the prior's would stop
            // far from the mode when the measurement is informative (found in review)
            let converged = (0..N).all(|j| step[j].abs() <= self.tolerance * cov[j][j].sqrt());
            if converged {
                break;
            }
        }
        let inn = first.expect("at least one iteration");
        let finite = inn.nis.is_finite()
            && inn.pivots[..g.k].iter().all(|l| l.is_finite())
            && x.iter().all(|v| v.is_finite())
            && cov.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(LinalgError::Overflow { what: "posterior or innovation statistics" }.into());
        }
        (self.mean, self.cov) = (x, cov);
        Ok(inn)
    }
}
