//! Whole sequences through a nonlinear filter, and the Rauch–Tung–Striebel smoother
//! over the result (extended or unscented, one recursion for both).

use super::check::{check_mat, check_vec};
use super::model::{Manifold, MeasurementModel, ProcessModel};
use super::{FixedEkf, FixedUkf};
use crate::{FixedInnovation, KalmanError, Result};
use vesta_linalg::LinalgError;
use vesta_linalg::small::{
    SMat, SVec, cholesky_in_place, inverse_diagonal, mul, mul_t_symmetric, solve_lower_in_place,
    solve_upper_t_in_place,
};

/// A state estimate `N(μ, Σ)` on arrays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedEstimate<const N: usize> {
    /// `μ`.
    pub mean: SVec<N>,
    /// `Σ`.
    pub cov: SMat<N, N>,
}

/// What [`filter`] and [`rts_smooth`] need of a nonlinear filter: [`FixedEkf`] and
/// [`FixedUkf`] implement it with their own methods.
pub trait NonlinearFilter<const N: usize> {
    /// The state's manifold.
    type Space: Manifold<N>;
    /// The current estimate.
    fn estimate(&self) -> FixedEstimate<N>;
    /// The state's manifold.
    fn state_space(&self) -> &Self::Space;
    /// Predicts, and returns the cross-covariance `Cov(x_k, x_{k+1})` of the estimate
    /// before and after (what the smoother's gain needs): `Σ Fᵀ` for the EKF,
    /// `Σ_i W^c_i (χ_i ⊖ μ)(Y_i ⊖ μ⁻)ᵀ` for the UKF.
    ///
    /// # Errors
    /// As the filter's `predict`.
    fn predict_with_cross<const P: usize, F: ProcessModel<N, P>>(
        &mut self,
        model: &F,
        u: &SVec<P>,
        dt: f64,
    ) -> Result<SMat<N, N>>;
    /// The filter's `update_partial`.
    ///
    /// # Errors
    /// As the filter's `update_partial`.
    fn update_partial_with<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &[Option<f64>; M],
    ) -> Result<Option<FixedInnovation<M>>>;
}

impl<const N: usize, S: Manifold<N>> NonlinearFilter<N> for FixedEkf<N, S> {
    type Space = S;
    fn estimate(&self) -> FixedEstimate<N> {
        FixedEstimate { mean: *self.mean(), cov: *self.cov() }
    }
    fn state_space(&self) -> &S {
        self.space()
    }
    fn predict_with_cross<const P: usize, F: ProcessModel<N, P>>(
        &mut self,
        model: &F,
        u: &SVec<P>,
        dt: f64,
    ) -> Result<SMat<N, N>> {
        self.predict_cross(model, u, dt)
    }
    fn update_partial_with<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &[Option<f64>; M],
    ) -> Result<Option<FixedInnovation<M>>> {
        self.update_partial(model, y)
    }
}

impl<const N: usize, S: Manifold<N>> NonlinearFilter<N> for FixedUkf<N, S> {
    type Space = S;
    fn estimate(&self) -> FixedEstimate<N> {
        FixedEstimate { mean: *self.mean(), cov: *self.cov() }
    }
    fn state_space(&self) -> &S {
        self.space()
    }
    fn predict_with_cross<const P: usize, F: ProcessModel<N, P>>(
        &mut self,
        model: &F,
        u: &SVec<P>,
        dt: f64,
    ) -> Result<SMat<N, N>> {
        self.predict_cross(model, u, dt)
    }
    fn update_partial_with<const M: usize, H: MeasurementModel<N, M>>(
        &mut self,
        model: &H,
        y: &[Option<f64>; M],
    ) -> Result<Option<FixedInnovation<M>>> {
        self.update_partial(model, y)
    }
}

/// The result of [`filter`] over steps `k = 0..T−1`.
#[derive(Clone, Debug)]
pub struct NonlinearRun<const N: usize, const M: usize> {
    /// `x_{k|k−1}`: the estimate before the measurement of step `k` (the prior at `k = 0`).
    pub predicted: Vec<FixedEstimate<N>>,
    /// `x_{k|k}`: the estimate after it.
    pub filtered: Vec<FixedEstimate<N>>,
    /// `Cov(x_k, x_{k+1} | y_0, …, y_k)` for `k = 0..T−2`, from each prediction.
    pub cross: Vec<SMat<N, N>>,
    /// What each update learnt (`None` where nothing was measured).
    pub innovations: Vec<Option<FixedInnovation<M>>>,
    /// `log p(y_0, …, y_{T−1})` under the filter's approximation: the sum of the
    /// updates' log-likelihoods.
    pub log_likelihood: f64,
}

/// Runs a nonlinear filter over a sequence with the convention of the linear
/// [`crate::filter`]: from the prior `x_{0|−1}`, at each step `k` update with `y_k`
/// (`[None; M]` for no measurement), then predict to `k + 1` with the input `inputs(k)`
/// over `dt`.
///
/// # Errors
/// [`KalmanError::Sequence`] for no observations; those of the filter's `predict` and
/// `update_partial`; `Overflow` when the summed log-likelihood overflows.
pub fn filter<const N: usize, const M: usize, const P: usize, K, F, H>(
    mut kf: K,
    process: &F,
    measurement: &H,
    mut inputs: impl FnMut(usize) -> SVec<P>,
    dt: f64,
    observations: &[[Option<f64>; M]],
) -> Result<NonlinearRun<N, M>>
where
    K: NonlinearFilter<N>,
    F: ProcessModel<N, P>,
    H: MeasurementModel<N, M>,
{
    if observations.is_empty() {
        return Err(KalmanError::Sequence { what: "no observations" });
    }
    let n = observations.len();
    let mut run = NonlinearRun {
        predicted: Vec::with_capacity(n),
        filtered: Vec::with_capacity(n),
        cross: Vec::with_capacity(n - 1),
        innovations: Vec::with_capacity(n),
        log_likelihood: 0.0,
    };
    for (k, y) in observations.iter().enumerate() {
        run.predicted.push(kf.estimate());
        let inn = kf.update_partial_with(measurement, y)?;
        run.log_likelihood += inn.as_ref().map_or(0.0, FixedInnovation::log_likelihood);
        run.innovations.push(inn);
        run.filtered.push(kf.estimate());
        if k + 1 < n {
            let u = inputs(k);
            run.cross.push(kf.predict_with_cross(process, &u, dt)?);
        }
    }
    if !run.log_likelihood.is_finite() {
        return Err(LinalgError::Overflow { what: "log-likelihood of the run" }.into());
    }
    Ok(run)
}

/// The Rauch–Tung–Striebel smoother over a [`NonlinearRun`]: the extended smoother for a
/// run of the EKF, the unscented one (Särkkä's) for a run of the UKF, one recursion for
/// both, since each prediction stored the cross-covariance `C_k = Cov(x_k, x_{k+1})`:
///
/// $$ G_k = C_k \Sigma_{k+1|k}^{-1}, \qquad \mu_{k|T} = \mu_{k|k} \oplus G_k (\mu_{k+1|T} \ominus \mu_{k+1|k}), \qquad \Sigma_{k|T} = \Sigma_{k|k} + G_k (\Sigma_{k+1|T} - \Sigma_{k+1|k}) G_k^\top, $$
///
/// from `x_{T−1|T−1}`, with `⊕`, `⊖` the state's manifold `space` (the filter's
/// [`NonlinearFilter::state_space`]). With `C_k = Σ_{k|k} Aᵀ` this is the linear
/// [`crate::rts_smooth`] (a test checks it).
///
/// # Errors
/// [`KalmanError::Sequence`] for a run whose lists disagree in length;
/// [`KalmanError::Linalg`]: `NonFinite` (`"filtered"`, `"predicted"` or `"cross"`) for
/// an estimate of the run holding a NaN or an infinity, `NotPositiveDefinite` naming
/// `"predicted covariance Σ_{k+1|k}"`, `Overflow` for a smoothed estimate that overflows.
pub fn rts_smooth<const N: usize, const M: usize>(
    run: &NonlinearRun<N, M>,
    space: &impl Manifold<N>,
) -> Result<Vec<FixedEstimate<N>>> {
    let n = run.filtered.len();
    if n == 0 || run.predicted.len() != n || run.cross.len() + 1 != n {
        return Err(KalmanError::Sequence {
            what: "a run with as many predictions as steps and one cross-covariance fewer",
        });
    }
    for (what, list) in [("filtered", &run.filtered), ("predicted", &run.predicted)] {
        for e in list {
            check_vec(what, &e.mean)?;
            check_mat(what, &e.cov)?;
        }
    }
    for c in &run.cross {
        check_mat("cross", c)?;
    }
    let mut out = vec![run.filtered[n - 1]; n];
    for k in (0..n - 1).rev() {
        let (f, p, c) = (&run.filtered[k], &run.predicted[k + 1], &run.cross[k]);
        let mut l = p.cov;
        cholesky_in_place(&mut l, N)
            .map_err(|e| KalmanError::from(e.named("predicted covariance Σ_{k+1|k}")))?;
        let inv = inverse_diagonal(&l, N);
        // row i of G solves Σp gᵢᵀ = (row i of C)ᵀ (Σp symmetric)
        let mut g = *c;
        for row in &mut g {
            solve_lower_in_place(&l, &inv, N, row);
            solve_upper_t_in_place(&l, &inv, N, row);
        }
        let next = out[k + 1];
        let d = space.difference(&next.mean, &p.mean);
        let dx: SVec<N> = std::array::from_fn(|i| (0..N).map(|j| g[i][j] * d[j]).sum());
        let mean = space.add(&f.mean, &dx);
        let dcov: SMat<N, N> = std::array::from_fn(|i| {
            std::array::from_fn(|j| 0.5 * ((next.cov[i][j] - p.cov[i][j]) + (next.cov[j][i] - p.cov[j][i])))
        });
        let gdg = mul_t_symmetric(&mul(&g, &dcov), &g);
        let cov: SMat<N, N> = std::array::from_fn(|i| std::array::from_fn(|j| f.cov[i][j] + gdg[i][j]));
        let finite = mean.iter().all(|v| v.is_finite()) && cov.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(LinalgError::Overflow { what: "smoothed estimate" }.into());
        }
        out[k] = FixedEstimate { mean, cov };
    }
    Ok(out)
}
