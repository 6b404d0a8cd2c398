//! Filtering a whole sequence, and the Rauch–Tung–Striebel smoother over the result.

use crate::error::check_len;
use crate::{Innovation, KalmanError, KalmanFilter, LinearSystem, Result, StateEstimate};
use vesta_linalg::faer::{Col, Mat};
use vesta_linalg::{Cholesky, LinalgError, Named, congruence, symmetrize};

/// The measurement of one step.
#[derive(Clone, Debug, PartialEq)]
pub enum Observation {
    /// Every component measured.
    Full(Col<f64>),
    /// Some components measured (`Some`), the others absent (`None`).
    Partial(Vec<Option<f64>>),
    /// Nothing measured at this step: predict only.
    Missing,
}

/// The result of [`filter`] over steps `k = 0..N−1`.
#[derive(Clone, Debug)]
pub struct FilterRun {
    /// `x_{k|k−1}`: the estimate before the measurement of step `k` (the prior at `k = 0`).
    pub predicted: Vec<StateEstimate>,
    /// `x_{k|k}`: the estimate after it.
    pub filtered: Vec<StateEstimate>,
    /// What each update learnt (`None` where nothing was measured).
    pub innovations: Vec<Option<Innovation>>,
    /// `log p(y_0, …, y_{N−1})`, the sum of the updates' log-likelihoods.
    pub log_likelihood: f64,
}

/// Runs the filter over a sequence with the convention of the homework (and of the peer
/// kit): start from the prior `x_{0|−1}`, and at each step `k` update with `y_k`, then
/// predict to `k + 1` with `system(k)` and the input `inputs(k)`.
///
/// `system(k)` gives the system of step `k` (`|_| &sys` for a time-invariant one).
///
/// # Errors
/// [`KalmanError::Sequence`] for no observations, and those of
/// [`KalmanFilter::predict`] and [`KalmanFilter::update`]; `Overflow` when the summed
/// log-likelihood overflows.
pub fn filter<'s>(
    mut kf: KalmanFilter,
    system: impl Fn(usize) -> &'s LinearSystem,
    mut inputs: impl FnMut(usize) -> Option<Col<f64>>,
    observations: &[Observation],
) -> Result<FilterRun> {
    if observations.is_empty() {
        return Err(KalmanError::Sequence { what: "no observations" });
    }
    let n = observations.len();
    let mut run = FilterRun {
        predicted: Vec::with_capacity(n),
        filtered: Vec::with_capacity(n),
        innovations: Vec::with_capacity(n),
        log_likelihood: 0.0,
    };
    for (k, obs) in observations.iter().enumerate() {
        let sys = system(k);
        run.predicted.push(kf.state().clone());
        let innovation = match obs {
            Observation::Full(y) => Some(kf.update(sys, y.as_ref())?),
            Observation::Partial(y) => kf.update_partial(sys, y)?,
            Observation::Missing => None,
        };
        run.log_likelihood += innovation.as_ref().map_or(0.0, Innovation::log_likelihood);
        run.innovations.push(innovation);
        run.filtered.push(kf.state().clone());
        if k + 1 < n {
            let u = inputs(k);
            kf.predict(sys, u.as_ref().map(|u| u.as_ref()))?;
        }
    }
    // each term is finite; their sum can still overflow (found in review)
    if !run.log_likelihood.is_finite() {
        return Err(LinalgError::Overflow { what: "log-likelihood of the run" }.into());
    }
    Ok(run)
}

/// The Rauch–Tung–Striebel smoother: `x_{k|N−1}`, the estimate of each state given every
/// measurement, by the backward recursion
///
/// $$ G_k = \Sigma_{k|k} A_k^\top \Sigma_{k+1|k}^{-1}, \qquad \mu_{k|N} = \mu_{k|k} + G_k (\mu_{k+1|N} - \mu_{k+1|k}), \qquad \Sigma_{k|N} = \Sigma_{k|k} + G_k (\Sigma_{k+1|N} - \Sigma_{k+1|k}) G_k^\top, $$
///
/// from `x_{N−1|N−1}`. `G_k` comes from a Cholesky solve with `Σ_{k+1|k}`; `system(k)`
/// must be the one the run was filtered with.
///
/// # Errors
/// [`KalmanError::Linalg`]: `NotPositiveDefinite` if a predicted covariance is singular (no
/// smoother gain), `DimensionMismatch` for a system of another size or a run whose
/// estimates disagree in shape, `NonFinite` (`"filtered"` or `"predicted"`) for an
/// estimate of the run holding a NaN or an infinity, `Overflow` when a smoothed estimate
/// overflows.
pub fn rts_smooth<'s>(
    run: &FilterRun,
    system: impl Fn(usize) -> &'s LinearSystem,
) -> Result<Vec<StateEstimate>> {
    let n = run.filtered.len();
    if n == 0 || run.predicted.len() != n {
        return Err(KalmanError::Sequence { what: "a filter run with as many predictions as steps" });
    }
    // the run's fields are public: check that every estimate has one shape and is finite
    // (found in review: a hand-built last step of NaN came back as the smoothed one)
    let dim = run.filtered[0].mean.nrows();
    for (what, list) in [("filtered", &run.filtered), ("predicted", &run.predicted)] {
        for e in list {
            check_len("length of an estimate's mean", dim, e.mean.nrows())?;
            check_len("rows of an estimate's covariance", dim, e.cov.nrows())?;
            check_len("columns of an estimate's covariance", dim, e.cov.ncols())?;
            vesta_linalg::check_finite(e.mean.as_mat()).named(what)?;
            vesta_linalg::check_finite(e.cov.as_ref()).named(what)?;
        }
    }
    let mut out = vec![run.filtered[n - 1].clone()];
    for k in (0..n - 1).rev() {
        let (f, p) = (&run.filtered[k], &run.predicted[k + 1]);
        let a = system(k).a();
        check_len("state of the system", f.mean.nrows(), a.nrows())?;
        let chol = Cholesky::new(p.cov.as_ref()).named("predicted covariance Σ_{k+1|k}")?;
        // G = Σf Aᵀ Σp⁻¹ = (Σp⁻¹ A Σf)ᵀ, Σf and Σp symmetric
        let g = chol.solve((a * &f.cov).as_ref())?.transpose().to_owned();
        let next = out.last().expect("at least the last step");
        let mean = &f.mean + &g * (&next.mean - &p.mean);
        let mut dcov = &next.cov - &p.cov;
        symmetrize(dcov.as_mut())?;
        let mut cov: Mat<f64> = &f.cov + congruence(g.as_ref(), dcov.as_ref())?;
        symmetrize(cov.as_mut())?;
        // finite estimates can still overflow through a huge gain: report it
        let finite = mean.iter().all(|v| v.is_finite()) && vesta_linalg::check_finite(cov.as_ref()).is_ok();
        if !finite {
            return Err(LinalgError::Overflow { what: "smoothed estimate" }.into());
        }
        out.push(StateEstimate { mean, cov });
    }
    out.reverse();
    Ok(out)
}
