//! The fast path for small fixed dimensions: the same filter on arrays whose sizes are
//! const generics (`N` states, `M` measurement components, `P` inputs), no allocation and
//! no per-call overhead, for the few-state systems of robotics.

use crate::{KalmanError, LinearSystem, Result};
use vesta_estimate::CovarianceForm;
use vesta_linalg::small::{
    SMat, SVec, cholesky_in_place, from_faer, mul, mul_t, mul_vec, solve_lower_in_place,
    solve_upper_t_in_place, symmetrize_in_place,
};

/// `log 2π`.
const LOG_TAU: f64 = 1.837_877_066_409_345_5;

/// A [`LinearSystem`] with its sizes fixed at compile time. Built from a validated
/// `LinearSystem` (so validated the same way), with `P = 0` for no input.
///
/// ```
/// use vesta_kalman::{FixedSystem, LinearSystem};
/// use vesta_linalg::faer::mat;
/// let sys = LinearSystem::new(mat![[1.0]], None, mat![[1.0]], mat![[0.1]], mat![[1.0]]).unwrap();
/// let fixed = FixedSystem::<1, 1, 0>::try_from(&sys).unwrap();
/// assert!(FixedSystem::<2, 1, 0>::try_from(&sys).is_err());
/// # let _ = fixed;
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedSystem<const N: usize, const M: usize, const P: usize> {
    /// `A`.
    pub a: SMat<N, N>,
    /// `B`.
    pub b: SMat<N, P>,
    /// `C`.
    pub c: SMat<M, N>,
    /// `Σw`.
    pub sw: SMat<N, N>,
    /// `Σv`.
    pub sv: SMat<M, M>,
}

impl<const N: usize, const M: usize, const P: usize> TryFrom<&LinearSystem> for FixedSystem<N, M, P> {
    type Error = KalmanError;

    fn try_from(s: &LinearSystem) -> Result<Self> {
        let dims = |what, e, g| {
            if e == g { Ok(()) } else { Err(KalmanError::DimensionMismatch { what, expected: e, got: g }) }
        };
        dims("state dimension", N, s.state_dim())?;
        dims("measurement dimension", M, s.measurement_dim())?;
        dims("input dimension", P, s.input_dim())?;
        Ok(Self {
            a: from_faer(s.a())?,
            b: from_faer(s.b())?,
            c: from_faer(s.c())?,
            sw: from_faer(s.process_cov())?,
            sv: from_faer(s.measurement_cov())?,
        })
    }
}

/// What a [`FixedKalman`] update learnt; entries of absent components are 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedInnovation<const M: usize> {
    /// Which components were present.
    pub present: [bool; M],
    /// `e = y − C μ` (present components).
    pub residual: SVec<M>,
    /// `eᵀ S⁻¹ e`.
    pub nis: f64,
    /// `log N(y; C μ, S)`.
    pub log_likelihood: f64,
}

/// The Kalman filter on fixed-size arrays: the same equations (26–29), the same
/// conventions and the same default (the Joseph form) as [`crate::KalmanFilter`],
/// cross-checked against it in the tests. A step of a 4-state, 2-measurement system
/// takes about a tenth of a microsecond.
///
/// ```
/// use vesta_kalman::{FixedKalman, FixedSystem, LinearSystem};
/// use vesta_linalg::faer::mat;
/// let sys = LinearSystem::new(mat![[1.0]], None, mat![[1.0]], mat![[1.0]], mat![[1.0]]).unwrap();
/// let mut kf = FixedKalman::new(FixedSystem::<1, 1, 0>::try_from(&sys).unwrap(), [0.0], [[1.0]]).unwrap();
/// let inn = kf.update(&[2.0]).unwrap();
/// let near = |a: f64, b: f64| (a - b).abs() < 1e-15;
/// assert!(near(kf.mean()[0], 1.0) && near(kf.cov()[0][0], 0.5) && near(inn.nis, 2.0));
/// kf.predict(&[]);
/// assert!(near(kf.cov()[0][0], 1.5));
/// ```
#[derive(Clone, Copy, Debug)]
pub struct FixedKalman<const N: usize, const M: usize, const P: usize> {
    sys: FixedSystem<N, M, P>,
    at: SMat<N, N>,
    mean: SVec<N>,
    cov: SMat<N, N>,
    form: CovarianceForm,
}

impl<const N: usize, const M: usize, const P: usize> FixedKalman<N, M, P> {
    /// The filter from the prior `N(μ₀, Σ₀)`, with the Joseph form.
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] for a non-finite prior; [`KalmanError::Estimate`] for a
    /// prior covariance that is not symmetric positive semi-definite.
    pub fn new(system: FixedSystem<N, M, P>, mean: SVec<N>, cov: SMat<N, N>) -> Result<Self> {
        crate::error::check_finite("prior mean", &mean)?;
        let g = vesta_estimate::Gaussian::new(
            vesta_linalg::faer::Col::from_fn(N, |i| mean[i]),
            vesta_linalg::small::to_faer(&cov),
        )?;
        let cov = from_faer(g.cov())?;
        let at = std::array::from_fn(|i| std::array::from_fn(|j| system.a[j][i]));
        Ok(Self { sys: system, at, mean, cov, form: CovarianceForm::default() })
    }

    /// The same filter with another covariance form.
    #[must_use]
    pub fn with_form(mut self, form: CovarianceForm) -> Self {
        self.form = form;
        self
    }

    /// The current mean.
    pub fn mean(&self) -> &SVec<N> {
        &self.mean
    }

    /// The current covariance (exactly symmetric).
    pub fn cov(&self) -> &SMat<N, N> {
        &self.cov
    }

    /// The system.
    pub fn system(&self) -> &FixedSystem<N, M, P> {
        &self.sys
    }

    /// Prediction (equations 26 and 27) with the input `u` (`&[]` when `P = 0`; zeros for
    /// no input). The input is not checked for NaN here: this is the fast path.
    #[inline]
    pub fn predict(&mut self, u: &SVec<P>) {
        let mut mean = mul_vec(&self.sys.a, &self.mean);
        let bu = mul_vec(&self.sys.b, u);
        for i in 0..N {
            mean[i] += bu[i];
        }
        self.mean = mean;
        let ap = mul(&self.sys.a, &self.cov);
        let mut p = mul(&ap, &self.at);
        for i in 0..N {
            for j in 0..N {
                p[i][j] += self.sys.sw[i][j];
            }
        }
        symmetrize_in_place(&mut p);
        self.cov = p;
    }

    /// Update with a whole measurement (equations 28 and 29, or the Joseph form).
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] for a NaN in `y`; [`KalmanError::Estimate`] for an
    /// innovation covariance that is not positive definite.
    #[inline]
    pub fn update(&mut self, y: &SVec<M>) -> Result<FixedInnovation<M>> {
        crate::error::check_finite("measurement y", y)?;
        self.update_rows([true; M], y)
    }

    /// Update with some components absent (`None`), as
    /// [`crate::KalmanFilter::update_partial`]: `Ok(None)` with none present.
    ///
    /// # Errors
    /// As [`FixedKalman::update`].
    pub fn update_partial(&mut self, y: &[Option<f64>; M]) -> Result<Option<FixedInnovation<M>>> {
        let present: [bool; M] = std::array::from_fn(|i| y[i].is_some());
        if !present.contains(&true) {
            return Ok(None);
        }
        let y: SVec<M> = std::array::from_fn(|i| y[i].unwrap_or(0.0));
        crate::error::check_finite("measurement y", &y)?;
        self.update_rows(present, &y).map(Some)
    }

    /// The update over the present components, gathered to the front: `k` of them.
    #[inline]
    fn update_rows(&mut self, present: [bool; M], y: &SVec<M>) -> Result<FixedInnovation<M>> {
        // idx[0..k]: the present components
        let mut idx = [0usize; M];
        let mut k = 0;
        for (i, &p) in present.iter().enumerate() {
            if p {
                idx[k] = i;
                k += 1;
            }
        }
        let full = k == M;
        // rows of C and the block of Σv that are present (the identity gather when full)
        let c: SMat<M, N> =
            if full { self.sys.c } else { std::array::from_fn(|a| self.sys.c[idx[a.min(k - 1)]]) };
        let r: SMat<M, M> = if full {
            self.sys.sv
        } else {
            std::array::from_fn(|a| {
                std::array::from_fn(|b| self.sys.sv[idx[a.min(k - 1)]][idx[b.min(k - 1)]])
            })
        };
        // Σxy = Σ Cᵀ (N × k) and S = C Σ Cᵀ + Σv (k × k)
        let pct: SMat<N, M> = mul_t(&self.cov, &c);
        let mut s: SMat<M, M> = mul(&c, &pct);
        for a in 0..M {
            for b in 0..M {
                s[a][b] += r[a][b];
            }
        }
        let cx = mul_vec(&c, &self.mean);
        let mut e: SVec<M> = std::array::from_fn(|a| if a < k { y[idx[a]] - cx[a] } else { 0.0 });
        let mut l = s;
        cholesky_in_place(&mut l, k).map_err(KalmanError::from)?;
        // α = S⁻¹ e; NIS = eᵀ α = ‖L⁻¹ e‖²
        let mut alpha = e;
        solve_lower_in_place(&l, k, &mut alpha);
        let nis: f64 = alpha[..k].iter().map(|z| z * z).sum();
        solve_upper_t_in_place(&l, k, &mut alpha);
        let log_det: f64 = 2.0 * (0..k).map(|a| l[a][a].ln()).sum::<f64>();
        // K = Σxy S⁻¹: row i of K solves S Kᵢᵀ = (row i of Σxy)ᵀ
        let mut gain: SMat<N, M> = pct;
        for row in &mut gain {
            for v in row[k..].iter_mut() {
                *v = 0.0;
            }
            solve_lower_in_place(&l, k, row);
            solve_upper_t_in_place(&l, k, row);
        }
        for i in 0..N {
            let mut s = 0.0;
            for a in 0..k {
                s += pct[i][a] * alpha[a];
            }
            self.mean[i] += s;
        }
        let mut p = match self.form {
            CovarianceForm::Joseph => {
                // (I − K C) Σ (I − K C)ᵀ + K Σv Kᵀ
                let kc = mul(&gain, &c);
                let ikc: SMat<N, N> =
                    std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j)) - kc[i][j]));
                let left = mul(&ikc, &self.cov);
                let mut p = mul_t(&left, &ikc);
                let kr = mul(&gain, &r);
                let krk = mul_t(&kr, &gain);
                for i in 0..N {
                    for j in 0..N {
                        p[i][j] += krk[i][j];
                    }
                }
                p
            }
            CovarianceForm::Conditioning => {
                // Σ − K Σyx
                let kpc = mul_t(&gain, &pct);
                std::array::from_fn(|i| std::array::from_fn(|j| self.cov[i][j] - kpc[i][j]))
            }
        };
        symmetrize_in_place(&mut p);
        self.cov = p;
        // scatter the residual back to the components' own places
        let mut residual = [0.0; M];
        for a in 0..k {
            residual[idx[a]] = e[a];
        }
        e = residual;
        Ok(FixedInnovation {
            present,
            residual: e,
            nis,
            log_likelihood: -0.5 * (nis + log_det + k as f64 * LOG_TAU),
        })
    }
}
