//! The fast path for small fixed dimensions: the same filter on arrays whose sizes are
//! const generics (`N` states, `M` measurement components, `P` inputs), no allocation and
//! no per-call overhead, for the few-state systems of robotics.

use crate::{KalmanError, LinearSystem, Result};
use vesta_estimate::CovarianceForm;
use vesta_linalg::small::{
    SMat, SVec, add, cholesky_in_place, from_faer, inverse_diagonal, mul, mul_t, mul_t_symmetric, mul_vec,
    solve_lower_in_place, solve_upper_t_in_place, symmetrize_in_place,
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
    /// `det S` (the logarithm is taken only when [`FixedInnovation::log_likelihood`] is
    /// asked for: it is the most expensive operation of a step).
    pub det: f64,
}

impl<const M: usize> FixedInnovation<M> {
    /// `log N(y; C μ, S) = −½ (eᵀS⁻¹e + log det S + k log 2π)` for `k` present components.
    pub fn log_likelihood(&self) -> f64 {
        let k = self.present.iter().filter(|&&p| p).count();
        -0.5 * (self.nis + self.det.ln() + k as f64 * LOG_TAU)
    }
}

/// The Kalman filter on fixed-size arrays: the same equations (26–29), the same
/// conventions and the same default (the Joseph form) as [`crate::KalmanFilter`],
/// cross-checked against it in the tests. A step of a 4-state, 2-measurement system
/// takes about 0.13 µs (the peer kit's 100,000 steps in 12–15 ms on the development
/// machine).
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
        crate::error::check_finite("prior mean", mean)?;
        let g = vesta_estimate::Gaussian::new(
            vesta_linalg::faer::Col::from_fn(N, |i| mean[i]),
            vesta_linalg::small::to_faer(&cov),
        )?;
        let cov = from_faer(g.cov())?;
        Ok(Self { sys: system, mean, cov, form: CovarianceForm::default() })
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
        predict_in_place(&self.sys, &mut self.mean, &mut self.cov, u);
    }

    /// Update with a whole measurement (equations 28 and 29, or the Joseph form).
    ///
    /// # Errors
    /// [`KalmanError::NonFinite`] for a NaN in `y`; [`KalmanError::Estimate`] for an
    /// innovation covariance that is not positive definite.
    #[inline]
    pub fn update(&mut self, y: &SVec<M>) -> Result<FixedInnovation<M>> {
        crate::error::check_finite("measurement y", *y)?;
        let (c, r) = (self.sys.c, self.sys.sv);
        let (residual, nis, det) = self.apply(&c, &r, y, M)?;
        Ok(FixedInnovation { present: [true; M], residual, nis, det })
    }

    /// Update with some components absent (`None`), as
    /// [`crate::KalmanFilter::update_partial`]: `Ok(None)` with none present.
    ///
    /// # Errors
    /// As [`FixedKalman::update`].
    pub fn update_partial(&mut self, y: &[Option<f64>; M]) -> Result<Option<FixedInnovation<M>>> {
        let present: [bool; M] = std::array::from_fn(|i| y[i].is_some());
        // idx[0..k]: the present components, gathered to the front
        let mut idx = [0usize; M];
        let mut k = 0;
        for (i, v) in y.iter().enumerate() {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(KalmanError::NonFinite { what: "measurement y" });
                }
                idx[k] = i;
                k += 1;
            }
        }
        if k == 0 {
            return Ok(None);
        }
        // the rows of C, the block of Σv and the entries of y that are present (rows past
        // k repeat the last one and are never read: the solves stop at k)
        let at = |a: usize| idx[a.min(k - 1)];
        let c: SMat<M, N> = std::array::from_fn(|a| self.sys.c[at(a)]);
        let r: SMat<M, M> = std::array::from_fn(|a| std::array::from_fn(|b| self.sys.sv[at(a)][at(b)]));
        let yk: SVec<M> = std::array::from_fn(|a| y[at(a)].unwrap_or(0.0));
        let (e, nis, det) = self.apply(&c, &r, &yk, k)?;
        let mut residual = [0.0; M];
        for a in 0..k {
            residual[idx[a]] = e[a];
        }
        Ok(Some(FixedInnovation { present, residual, nis, det }))
    }

    #[inline(always)]
    fn apply(
        &mut self,
        c: &SMat<M, N>,
        r: &SMat<M, M>,
        y: &SVec<M>,
        k: usize,
    ) -> Result<(SVec<M>, f64, f64)> {
        update_in_place(&mut self.mean, &mut self.cov, self.form, c, r, y, k)
    }
}

/// The update with the leading `k` rows of `c`, block of `r` and entries of `y`;
/// returns the residual, the NIS and `det S`. Always inlined: with the sizes known
/// (and `k = M` for a whole measurement) the loops unroll into straight-line code.
#[inline(always)]
fn update_in_place<const N: usize, const M: usize>(
    mean: &mut SVec<N>,
    cov: &mut SMat<N, N>,
    form: CovarianceForm,
    c: &SMat<M, N>,
    r: &SMat<M, M>,
    y: &SVec<M>,
    k: usize,
) -> Result<(SVec<M>, f64, f64)> {
    // Σxy = Σ Cᵀ (N × k) and S = C Σ Cᵀ + Σv (k × k)
    let pct: SMat<N, M> = mul_t(&*cov, c);
    let cx = mul_vec(c, &*mean);
    let e: SVec<M> = std::array::from_fn(|a| if a < k { y[a] - cx[a] } else { 0.0 });
    let mut l = add(&mul(c, &pct), r);
    cholesky_in_place(&mut l, k).map_err(KalmanError::from)?;
    let d = inverse_diagonal(&l, k);
    // α = S⁻¹ e; NIS = eᵀ α = ‖L⁻¹ e‖²; det S = (Π l_ii)²
    let mut alpha = e;
    solve_lower_in_place(&l, &d, k, &mut alpha);
    let nis: f64 = alpha[..k].iter().map(|z| z * z).sum();
    solve_upper_t_in_place(&l, &d, k, &mut alpha);
    let root_det = (0..k).map(|a| l[a][a]).product::<f64>();
    // K = Σxy S⁻¹: row i of K solves S Kᵢᵀ = (row i of Σxy)ᵀ
    let mut gain: SMat<N, M> = pct;
    for row in &mut gain {
        for v in row[k..].iter_mut() {
            *v = 0.0;
        }
        solve_lower_in_place(&l, &d, k, row);
        solve_upper_t_in_place(&l, &d, k, row);
    }
    for i in 0..N {
        for a in 0..k {
            mean[i] += pct[i][a] * alpha[a];
        }
    }
    *cov = match form {
        CovarianceForm::Joseph => {
            // (I − K C) Σ (I − K C)ᵀ + K Σv Kᵀ: both terms symmetric, each half computed;
            // the left factor (I − K C) Σ is Σ − K (Σ Cᵀ)ᵀ, which reuses Σxy = Σ Cᵀ
            let kc = mul(&gain, c);
            let ikc: SMat<N, N> =
                std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j)) - kc[i][j]));
            let kpc = mul_t(&gain, &pct);
            let left: SMat<N, N> = std::array::from_fn(|i| std::array::from_fn(|j| cov[i][j] - kpc[i][j]));
            let p = mul_t_symmetric(&left, &ikc);
            add(&p, &mul_t_symmetric(&mul(&gain, r), &gain))
        }
        CovarianceForm::Conditioning => {
            // Σ − K Σyx, symmetric in exact arithmetic; made so exactly
            let kpc = mul_t(&gain, &pct);
            let mut p: SMat<N, N> = std::array::from_fn(|i| std::array::from_fn(|j| cov[i][j] - kpc[i][j]));
            symmetrize_in_place(&mut p);
            p
        }
    };
    Ok((e, nis, root_det * root_det))
}

/// Equations 26 and 27 on arrays; `(A Σ) Aᵀ` is symmetric, so half of it is computed,
/// and `Σw` is exactly symmetric.
#[inline(always)]
fn predict_in_place<const N: usize, const M: usize, const P: usize>(
    sys: &FixedSystem<N, M, P>,
    mean: &mut SVec<N>,
    cov: &mut SMat<N, N>,
    u: &SVec<P>,
) {
    let mut next = mul_vec(&sys.a, mean);
    let bu = mul_vec(&sys.b, u);
    for i in 0..N {
        next[i] += bu[i];
    }
    *mean = next;
    *cov = add(&mul_t_symmetric(&mul(&sys.a, cov), &sys.a), &sys.sw);
}
