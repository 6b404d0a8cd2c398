//! Whole sequences through the general path's nonlinear filters, and their RTS smoother,
//! with the linear path's vocabulary: [`Observation`]s in, a [`FilterRun`] out.

use super::general::{DynManifold, DynMeasurementModel, DynProcessModel, Ekf, Ukf};
use crate::error::check_len;
use crate::{FilterRun, Innovation, KalmanError, Observation, Result, StateEstimate};
use vesta_linalg::faer::{Col, ColRef, Mat};
use vesta_linalg::{Cholesky, LinalgError, Named, congruence, symmetrize};

/// What [`filter_dyn`] and [`rts_smooth_dyn`] need of a general-path filter: [`Ekf`] and
/// [`Ukf`] implement it with their own methods.
pub trait DynNonlinearFilter {
    /// The state's manifold.
    type Space: DynManifold;
    /// The current estimate.
    fn current(&self) -> &StateEstimate;
    /// The state's manifold.
    fn state_space(&self) -> &Self::Space;
    /// Predicts and returns `Cov(x_k, x_{k+1})` (see [`super::NonlinearFilter`]).
    ///
    /// # Errors
    /// As the filter's `predict`.
    fn predict_with_cross<F: DynProcessModel>(
        &mut self,
        model: &F,
        u: Option<ColRef<'_, f64>>,
        dt: f64,
    ) -> Result<Mat<f64>>;
    /// Updates with one step's [`Observation`] (`None` for [`Observation::Missing`] or
    /// nothing present).
    ///
    /// # Errors
    /// As the filter's `update` and `update_partial`.
    fn observe<H: DynMeasurementModel>(&mut self, model: &H, obs: &Observation)
    -> Result<Option<Innovation>>;
}

/// The two filters answer [`DynNonlinearFilter`] with the same calls of their own.
macro_rules! dyn_nonlinear_filter {
    ($filter:ident) => {
        impl<S: DynManifold> DynNonlinearFilter for $filter<S> {
            type Space = S;
            fn current(&self) -> &StateEstimate {
                self.state()
            }
            fn state_space(&self) -> &S {
                self.space()
            }
            fn predict_with_cross<F: DynProcessModel>(
                &mut self,
                model: &F,
                u: Option<ColRef<'_, f64>>,
                dt: f64,
            ) -> Result<Mat<f64>> {
                self.predict_cross(model, u, dt)
            }
            fn observe<H: DynMeasurementModel>(
                &mut self,
                model: &H,
                obs: &Observation,
            ) -> Result<Option<Innovation>> {
                match obs {
                    Observation::Full(y) => self.update(model, y.as_ref()).map(Some),
                    Observation::Partial(y) => self.update_partial(model, y),
                    Observation::Missing => Ok(None),
                }
            }
        }
    };
}

dyn_nonlinear_filter!(Ekf);
dyn_nonlinear_filter!(Ukf);

/// The result of [`filter_dyn`]: the linear path's [`FilterRun`] and the
/// cross-covariances the smoother needs.
#[derive(Clone, Debug)]
pub struct DynNonlinearRun {
    /// The estimates, innovations and log-likelihood, as [`crate::filter`] gives them.
    pub run: FilterRun,
    /// `Cov(x_k, x_{k+1} | y_0, …, y_k)` for `k = 0..T−2`.
    pub cross: Vec<Mat<f64>>,
}

/// [`super::filter`] on the general path, with [`crate::filter`]'s arguments: from the
/// prior, at each step update with `observations[k]`, then predict with `inputs(k)`
/// (`None`: zeros) over `dt`.
///
/// # Errors
/// [`KalmanError::Sequence`] for no observations; those of the filter's calls;
/// `Overflow` when the summed log-likelihood overflows.
pub fn filter_dyn<K, F, H>(
    mut kf: K,
    process: &F,
    measurement: &H,
    mut inputs: impl FnMut(usize) -> Option<Col<f64>>,
    dt: f64,
    observations: &[Observation],
) -> Result<DynNonlinearRun>
where
    K: DynNonlinearFilter,
    F: DynProcessModel,
    H: DynMeasurementModel,
{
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
    let mut cross = Vec::with_capacity(n - 1);
    for (k, obs) in observations.iter().enumerate() {
        run.predicted.push(kf.current().clone());
        let inn = kf.observe(measurement, obs)?;
        run.log_likelihood += inn.as_ref().map_or(0.0, Innovation::log_likelihood);
        run.innovations.push(inn);
        run.filtered.push(kf.current().clone());
        if k + 1 < n {
            let u = inputs(k);
            cross.push(kf.predict_with_cross(process, u.as_ref().map(|u| u.as_ref()), dt)?);
        }
    }
    if !run.log_likelihood.is_finite() {
        return Err(LinalgError::Overflow { what: "log-likelihood of the run" }.into());
    }
    Ok(DynNonlinearRun { run, cross })
}

/// [`super::rts_smooth`] on the general path: the extended or unscented RTS smoother from
/// the cross-covariances `C_k` of a [`DynNonlinearRun`], `G_k = C_k Σ_{k+1|k}⁻¹`, the means
/// through the manifold `space`.
///
/// # Errors
/// [`KalmanError::Sequence`] for a run whose lists disagree in length;
/// [`KalmanError::Linalg`]: `DimensionMismatch` for estimates of different shapes,
/// `NonFinite` (`"filtered"`, `"predicted"`, `"cross"`), `NotPositiveDefinite` naming
/// `"predicted covariance Σ_{k+1|k}"`, `Overflow` for a smoothed estimate that overflows.
pub fn rts_smooth_dyn(run: &DynNonlinearRun, space: &impl DynManifold) -> Result<Vec<StateEstimate>> {
    let (f, p) = (&run.run.filtered, &run.run.predicted);
    let n = f.len();
    if n == 0 || p.len() != n || run.cross.len() + 1 != n {
        return Err(KalmanError::Sequence {
            what: "a run with as many predictions as steps and one cross-covariance fewer",
        });
    }
    let dim = f[0].mean.nrows();
    for (what, list) in [("filtered", f), ("predicted", p)] {
        for e in list {
            check_len("length of an estimate's mean", dim, e.mean.nrows())?;
            check_len("rows of an estimate's covariance", dim, e.cov.nrows())?;
            check_len("columns of an estimate's covariance", dim, e.cov.ncols())?;
            vesta_linalg::check_finite(e.mean.as_mat()).named(what)?;
            vesta_linalg::check_finite(e.cov.as_ref()).named(what)?;
        }
    }
    for c in &run.cross {
        check_len("rows of a cross-covariance", dim, c.nrows())?;
        check_len("columns of a cross-covariance", dim, c.ncols())?;
        vesta_linalg::check_finite(c.as_ref()).named("cross")?;
    }
    let mut out = vec![f[n - 1].clone()];
    for k in (0..n - 1).rev() {
        let chol = Cholesky::new(p[k + 1].cov.as_ref()).named("predicted covariance Σ_{k+1|k}")?;
        // G = C Σp⁻¹ = (Σp⁻¹ Cᵀ)ᵀ, Σp symmetric
        let g = chol.solve(run.cross[k].transpose())?.transpose().to_owned();
        let next = out.last().expect("at least the last step");
        let d = space.difference(&to_vec(&next.mean), &to_vec(&p[k + 1].mean));
        check_len("length of the manifold's difference a ⊖ b", dim, d.len())?;
        let dx = &g * Col::from_fn(dim, |i| d[i]);
        let mean = space.add(&to_vec(&f[k].mean), &to_vec(&dx));
        check_len("length of the manifold's sum x ⊕ dx", dim, mean.len())?;
        let mut dcov = &next.cov - &p[k + 1].cov;
        symmetrize(dcov.as_mut())?;
        let mut cov: Mat<f64> = &f[k].cov + congruence(g.as_ref(), dcov.as_ref())?;
        symmetrize(cov.as_mut())?;
        let finite = mean.iter().all(|v| v.is_finite()) && vesta_linalg::check_finite(cov.as_ref()).is_ok();
        if !finite {
            return Err(LinalgError::Overflow { what: "smoothed estimate" }.into());
        }
        out.push(StateEstimate { mean: Col::from_fn(dim, |i| mean[i]), cov });
    }
    out.reverse();
    Ok(out)
}

fn to_vec(c: &Col<f64>) -> Vec<f64> {
    c.iter().copied().collect()
}
