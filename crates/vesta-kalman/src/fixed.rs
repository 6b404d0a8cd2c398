//! The fast path for small fixed dimensions: the same filter on arrays whose sizes are
//! const generics (`N` states, `M` measurement components, `P` inputs), no allocation and
//! no per-call overhead, for the few-state systems of robotics.

use crate::error::{check_finite, check_len};
use crate::{KalmanError, LinearSystem, Result};
use vesta_estimate::CovarianceForm;
use vesta_linalg::LinalgError;
use vesta_linalg::small::{
    SMat, SVec, add, cholesky_in_place, from_faer, inverse_diagonal, mul, mul_t, mul_t_symmetric, mul_vec,
    solve_lower_in_place, solve_upper_t_in_place, symmetrize_in_place, to_faer,
};

/// `log 2π`.
const LOG_TAU: f64 = 1.837_877_066_409_345_5;

/// A [`LinearSystem`] with its sizes fixed at compile time (`P = 0` for no input). It
/// can only be built validated, exactly as a `LinearSystem` is (shapes, finiteness, `Σw`
/// and `Σv` symmetric positive semi-definite): from one, with `try_from`, or from
/// arrays with [`FixedSystem::new`].
///
/// ```
/// use vesta_kalman::{FixedSystem, KalmanError};
/// let sys = FixedSystem::<1, 1, 0>::new([[1.0]], [[]], [[1.0]], [[0.1]], [[1.0]]).unwrap();
/// assert_eq!(sys.process_cov(), &[[0.1]]);
/// // a negative variance is not a covariance
/// assert!(matches!(FixedSystem::<1, 1, 0>::new([[1.0]], [[]], [[1.0]], [[-0.1]], [[1.0]]),
///     Err(KalmanError::Estimate(_))));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedSystem<const N: usize, const M: usize, const P: usize> {
    a: SMat<N, N>,
    b: SMat<N, P>,
    c: SMat<M, N>,
    sw: SMat<N, N>,
    sv: SMat<M, M>,
}

impl<const N: usize, const M: usize, const P: usize> FixedSystem<N, M, P> {
    /// The system `(A, B, C, Σw, Σv)` from arrays, validated as [`LinearSystem::new`]
    /// validates (`b = [[]; N]`, written `[[]]` for one state, when `P = 0`).
    ///
    /// # Errors
    /// As [`LinearSystem::new`].
    pub fn new(a: SMat<N, N>, b: SMat<N, P>, c: SMat<M, N>, sw: SMat<N, N>, sv: SMat<M, M>) -> Result<Self> {
        let b = (P > 0).then(|| to_faer(&b));
        let sys = LinearSystem::new(
            to_faer(&a).as_ref(),
            b.as_ref().map(|b| b.as_ref()),
            to_faer(&c).as_ref(),
            to_faer(&sw).as_ref(),
            to_faer(&sv).as_ref(),
        )?;
        Self::try_from(&sys)
    }

    /// A system from parts already validated (the lanes of a bank, filled from systems
    /// that were).
    pub(crate) fn from_parts(
        a: SMat<N, N>,
        b: SMat<N, P>,
        c: SMat<M, N>,
        sw: SMat<N, N>,
        sv: SMat<M, M>,
    ) -> Self {
        Self { a, b, c, sw, sv }
    }

    /// `A`.
    pub fn a(&self) -> &SMat<N, N> {
        &self.a
    }

    /// `B`.
    pub fn b(&self) -> &SMat<N, P> {
        &self.b
    }

    /// `C`.
    pub fn c(&self) -> &SMat<M, N> {
        &self.c
    }

    /// `Σw`, exactly symmetric.
    pub fn process_cov(&self) -> &SMat<N, N> {
        &self.sw
    }

    /// `Σv`, exactly symmetric.
    pub fn measurement_cov(&self) -> &SMat<M, M> {
        &self.sv
    }
}

impl<const N: usize, const M: usize, const P: usize> TryFrom<&LinearSystem> for FixedSystem<N, M, P> {
    type Error = KalmanError;

    fn try_from(s: &LinearSystem) -> Result<Self> {
        check_len("state dimension", N, s.state_dim())?;
        check_len("measurement dimension", M, s.measurement_dim())?;
        check_len("input dimension", P, s.input_dim())?;
        Ok(Self {
            a: from_faer(s.a())?,
            b: from_faer(s.b())?,
            c: from_faer(s.c())?,
            sw: from_faer(s.process_cov())?,
            sv: from_faer(s.measurement_cov())?,
        })
    }
}

/// What a [`FixedKalman`] update learnt: the same fields and methods as
/// [`crate::Innovation`], on arrays. Entries of absent components are 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedInnovation<const M: usize> {
    /// Which components were present.
    pub present: [bool; M],
    /// The residual `e = y − C μ` (for the nonlinear filters, `y ⊖ h(μ)` or `y ⊖ ẑ`; 0 for
    /// absent components).
    pub residual: SVec<M>,
    /// The normalised innovation squared `eᵀ S⁻¹ e`.
    pub nis: f64,
    /// The pivots `l_aa` of `S = L Lᵀ` (the present components first); the logarithms
    /// are taken only when asked for, as they are the most expensive operation of a step.
    pub(crate) pivots: SVec<M>,
}

impl<const M: usize> FixedInnovation<M> {
    /// Number of components present.
    pub fn dim(&self) -> usize {
        self.present.iter().filter(|&&p| p).count()
    }

    /// `log det S = 2 Σ log l_aa`, from the Cholesky pivots (finite even where `det S`
    /// itself would underflow).
    pub fn log_det(&self) -> f64 {
        2.0 * self.pivots[..self.dim()].iter().map(|l| l.ln()).sum::<f64>()
    }

    /// `log N(y; C μ, S) = −½ (eᵀS⁻¹e + log det S + k log 2π)` for `k` present components.
    pub fn log_likelihood(&self) -> f64 {
        -0.5 * (self.nis + self.log_det() + self.dim() as f64 * LOG_TAU)
    }
}

/// The Kalman filter on fixed-size arrays: the same equations (26–29), the same
/// conventions, the same default (the Joseph form) and the same shape as
/// [`crate::KalmanFilter`] (built from a prior, [`FixedKalman::from_gaussian`]; the system
/// is passed to each call, so it may vary over time; the innovations share their fields),
/// cross-checked against it in the tests. What differs is what arrays change: vectors
/// are `[f64; N]`, an absent input is `&[0.0; P]` (or `&[]` when `P = 0`) rather than
/// `None`, and `predict` also reports a predicted estimate that overflows. A step of a 4-state, 2-measurement
/// system takes about 0.13 µs (the peer kit's 100,000 steps in 12–15 ms on the
/// development machine).
///
/// ```
/// use vesta_kalman::{FixedKalman, FixedSystem};
/// let sys = FixedSystem::<1, 1, 0>::new([[1.0]], [[]], [[1.0]], [[1.0]], [[1.0]]).unwrap();
/// let mut kf = FixedKalman::new([0.0], [[1.0]]).unwrap();
/// let inn = kf.update(&sys, &[2.0]).unwrap();
/// let near = |a: f64, b: f64| (a - b).abs() < 1e-15;
/// assert!(near(kf.mean()[0], 1.0) && near(kf.cov()[0][0], 0.5) && near(inn.nis, 2.0));
/// kf.predict(&sys, &[]).unwrap();
/// assert!(near(kf.cov()[0][0], 1.5));
/// ```
#[derive(Clone, Copy, Debug)]
pub struct FixedKalman<const N: usize, const M: usize, const P: usize> {
    mean: SVec<N>,
    cov: SMat<N, N>,
    form: CovarianceForm,
}

impl<const N: usize, const M: usize, const P: usize> FixedKalman<N, M, P> {
    /// The filter from the prior `N(μ₀, Σ₀)`, with the Joseph form.
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] for a non-finite or non-symmetric prior;
    /// [`KalmanError::Estimate`] for a prior covariance that is not positive
    /// semi-definite.
    pub fn new(mean: SVec<N>, cov: SMat<N, N>) -> Result<Self> {
        check_finite("prior mean", mean)?;
        let g = vesta_estimate::Gaussian::new(
            vesta_linalg::faer::Col::from_fn(N, |i| mean[i]).as_ref(),
            to_faer(&cov).as_ref(),
        )?;
        let cov = from_faer(g.cov())?;
        Ok(Self { mean, cov, form: CovarianceForm::default() })
    }

    /// The filter from a prior given as a [`Gaussian`](vesta_estimate::Gaussian), as
    /// [`crate::KalmanFilter::new`] takes it.
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] with `DimensionMismatch` unless the prior has `N` entries.
    pub fn from_gaussian(prior: &vesta_estimate::Gaussian) -> Result<Self> {
        check_len("dimension of the prior", N, prior.dim())?;
        let mean: SVec<N> = std::array::from_fn(|i| prior.mean()[i]);
        Ok(Self { mean, cov: from_faer(prior.cov())?, form: CovarianceForm::default() })
    }

    /// A filter from parts already validated (by [`FixedKalman::new`] or a step of one).
    pub(crate) fn from_parts(mean: SVec<N>, cov: SMat<N, N>, form: CovarianceForm) -> Self {
        Self { mean, cov, form }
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

    /// The current mean.
    pub fn mean(&self) -> &SVec<N> {
        &self.mean
    }

    /// The current covariance (exactly symmetric).
    pub fn cov(&self) -> &SMat<N, N> {
        &self.cov
    }

    /// Prediction (equations 26 and 27) with the input `u` (`&[]` when `P = 0`; zeros for
    /// no input).
    ///
    /// # Errors
    /// [`KalmanError::Linalg`] with `NonFinite` when the input is not finite or the
    /// predicted mean or covariance overflows (the estimate is then left as it was).
    #[inline]
    pub fn predict(&mut self, system: &FixedSystem<N, M, P>, u: &SVec<P>) -> Result<()> {
        let (mut mean, mut cov) = (self.mean, self.cov);
        predict_in_place(system, &mut mean, &mut cov, u);
        // every entry (near f64::MAX rounding can overflow an off-diagonal entry of a
        // covariance whose diagonal is finite); a NaN input reaches the mean
        if !(mean.iter().all(|v| v.is_finite()) && cov_finite(&cov)) {
            check_finite("control input u", *u)?;
            // the system and the estimate are finite: anything else is an overflow
            let what =
                if mean.iter().all(|v| v.is_finite()) { "predicted covariance" } else { "predicted mean" };
            return Err(LinalgError::Overflow { what }.into());
        }
        (self.mean, self.cov) = (mean, cov);
        Ok(())
    }

    /// Update with a whole measurement (equations 28 and 29, or the Joseph form).
    ///
    /// # Errors
    /// [`KalmanError::Linalg`]: `NonFinite` for a NaN in `y`, `NotPositiveDefinite` for an
    /// innovation covariance that is not positive definite, `Overflow` when the posterior
    /// or the NIS overflows (the estimate is then left as it was).
    #[inline]
    pub fn update(&mut self, system: &FixedSystem<N, M, P>, y: &SVec<M>) -> Result<FixedInnovation<M>> {
        check_finite("measurement y", *y)?;
        let (residual, nis, pivots) = self.apply(&system.c, &system.sv, y, M)?;
        Ok(FixedInnovation { present: [true; M], residual, nis, pivots })
    }

    /// Update with some components absent (`None`), as
    /// [`crate::KalmanFilter::update_partial`]: `Ok(None)` with none present.
    ///
    /// # Errors
    /// As [`FixedKalman::update`].
    pub fn update_partial(
        &mut self,
        system: &FixedSystem<N, M, P>,
        y: &[Option<f64>; M],
    ) -> Result<Option<FixedInnovation<M>>> {
        let present: [bool; M] = std::array::from_fn(|i| y[i].is_some());
        // idx[0..k]: the present components, gathered to the front
        let mut idx = [0usize; M];
        let mut k = 0;
        for (i, v) in y.iter().enumerate() {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(LinalgError::NonFinite { what: "measurement y", row: i, col: 0 }.into());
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
        let c: SMat<M, N> = std::array::from_fn(|a| system.c[at(a)]);
        let r: SMat<M, M> = std::array::from_fn(|a| std::array::from_fn(|b| system.sv[at(a)][at(b)]));
        let yk: SVec<M> = std::array::from_fn(|a| y[at(a)].unwrap_or(0.0));
        let (e, nis, pivots) = self.apply(&c, &r, &yk, k)?;
        let mut residual = [0.0; M];
        for a in 0..k {
            residual[idx[a]] = e[a];
        }
        Ok(Some(FixedInnovation { present, residual, nis, pivots }))
    }

    #[inline(always)]
    fn apply(
        &mut self,
        c: &SMat<M, N>,
        r: &SMat<M, M>,
        y: &SVec<M>,
        k: usize,
    ) -> Result<(SVec<M>, f64, SVec<M>)> {
        let (mut mean, mut cov) = (self.mean, self.cov);
        let out = update_in_place(&mut mean, &mut cov, self.form, c, r, y, k)?;
        // finite input can still overflow: report it and keep the estimate as it was
        let finite = out.1.is_finite()
            && out.2[..k].iter().all(|l| l.is_finite())
            && mean.iter().all(|v| v.is_finite())
            && cov_finite(&cov);
        if !finite {
            return Err(LinalgError::Overflow { what: "posterior or innovation statistics" }.into());
        }
        (self.mean, self.cov) = (mean, cov);
        Ok(out)
    }
}

/// `true` when every entry of a covariance is finite. Every entry is looked at: a
/// diagonal in range does not vouch for the rest (found in review: a predicted covariance
/// with a finite diagonal and NaN off it, from a badly scaled `A`).
#[inline(always)]
fn cov_finite<const N: usize>(cov: &SMat<N, N>) -> bool {
    cov.iter().flatten().all(|v| v.is_finite())
}

/// The update with the leading `k` rows of `c`, block of `r` and entries of `y`;
/// returns the residual, the NIS and the Cholesky pivots of `S`. Always inlined: with the sizes known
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
) -> Result<(SVec<M>, f64, SVec<M>)> {
    let cx = mul_vec(c, &*mean);
    let e: SVec<M> = std::array::from_fn(|a| if a < k { y[a] - cx[a] } else { 0.0 });
    let (pct, alpha, nis, pivots) = update_core(cov, form, c, r, &e, k)?;
    for i in 0..N {
        for a in 0..k {
            mean[i] += pct[i][a] * alpha[a];
        }
    }
    Ok((e, nis, pivots))
}

/// The covariance half of the update, shared with the extended filter: given the
/// residual `e` (leading `k` entries), replaces `Σ` by the posterior covariance and
/// returns `Σxy = Σ Cᵀ`, `α = S⁻¹ e` (so that the mean moves by `Σxy α = K e`), the NIS
/// and the Cholesky pivots of `S`.
#[inline(always)]
pub(crate) fn update_core<const N: usize, const M: usize>(
    cov: &mut SMat<N, N>,
    form: CovarianceForm,
    c: &SMat<M, N>,
    r: &SMat<M, M>,
    e: &SVec<M>,
    k: usize,
) -> Result<(SMat<N, M>, SVec<M>, f64, SVec<M>)> {
    // Σxy = Σ Cᵀ (N × k) and S = C Σ Cᵀ + Σv (k × k)
    let pct: SMat<N, M> = mul_t(&*cov, c);
    let mut l = add(&mul(c, &pct), r);
    cholesky_in_place(&mut l, k).map_err(|e| KalmanError::from(e.named("innovation covariance S")))?;
    let d = inverse_diagonal(&l, k);
    // α = S⁻¹ e; NIS = eᵀ α = ‖L⁻¹ e‖²; log det S = 2 Σ log l_ii
    let mut alpha = *e;
    solve_lower_in_place(&l, &d, k, &mut alpha);
    let nis: f64 = alpha[..k].iter().map(|z| z * z).sum();
    solve_upper_t_in_place(&l, &d, k, &mut alpha);
    let pivots: SVec<M> = std::array::from_fn(|a| l[a][a]);
    // K = Σxy S⁻¹: row i of K solves S Kᵢᵀ = (row i of Σxy)ᵀ
    let mut gain: SMat<N, M> = pct;
    for row in &mut gain {
        for v in row[k..].iter_mut() {
            *v = 0.0;
        }
        solve_lower_in_place(&l, &d, k, row);
        solve_upper_t_in_place(&l, &d, k, row);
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
    Ok((pct, alpha, nis, pivots))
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
