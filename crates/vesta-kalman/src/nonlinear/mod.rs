//! Nonlinear estimation, beyond the homework: the extended ([`FixedEkf`]) and unscented
//! ([`FixedUkf`]) Kalman filters, on fixed-size arrays, with models as traits and states
//! and measurements that may hold angles.
//!
//! # Models
//! A [`ProcessModel`] gives `x_{k+1} = f(x_k, u_k, Δt) + w_k` and the covariance `Q` of
//! `w_k`; a [`MeasurementModel`] gives `y = h(x) + v` and the covariance `R` of `v`. Both
//! are written once on a generic scalar ([`Real`]): evaluated on `f64` for the values and
//! on dual numbers ([`Dual`]) for the Jacobians, exact to rounding, which the EKF needs
//! (the UKF needs no Jacobian). A hand-written Jacobian replaces the default
//! ([`ProcessModel::jacobian`]), checked with [`check_jacobian`]; a model that can only be
//! evaluated on `f64` gives its Jacobian by [`central_difference`].
//!
//! # Angles and other manifolds
//! The filters never add, subtract or average states or measurements themselves: a
//! state's [`Manifold`] does (`⊕`, `⊖`, the weighted mean), and so do a measurement
//! model's [`MeasurementModel::residual`] and [`MeasurementModel::mean`]. [`Vector`] is
//! plain arithmetic; [`Angles`] wraps the components it marks to `(−π, π]` and averages
//! them by the circular mean, so a heading crossing ±π, or a bearing measured at −179°
//! and predicted at 179°, is 2° away and not 358° ([`wrap_angle`]).
//!
//! # The same conventions as the linear filter
//! The updates report [`FixedInnovation`](crate::FixedInnovation)s (residual, NIS,
//! log-likelihood), take partial measurements (`update_partial`), use the Joseph form by
//! default (the EKF: it runs [`FixedKalman`](crate::FixedKalman)'s update code with
//! `C = H`), and refuse bad input or non-finite model output with a typed
//! [`KalmanError`](crate::KalmanError) naming it, leaving the estimate as it was.
//!
//! ```
//! use vesta_kalman::nonlinear::{Angles, FixedEkf, FixedUkf, Manifold, MeasurementModel,
//!     ProcessModel, Real, SigmaPoints, WeightedPoints};
//! use vesta_kalman::SMat;
//! /// A unicycle, state [x, y, θ], input [speed, turn rate].
//! struct Unicycle;
//! impl ProcessModel<3, 2> for Unicycle {
//!     fn f<S: Real>(&self, x: &[S; 3], u: &[f64; 2], dt: f64) -> [S; 3] {
//!         [x[0] + x[2].cos() * (u[0] * dt), x[1] + x[2].sin() * (u[0] * dt), x[2] + u[1] * dt]
//!     }
//!     fn noise(&self, _x: &[f64; 3], _u: &[f64; 2], dt: f64) -> SMat<3, 3> {
//!         [[1e-3 * dt, 0.0, 0.0], [0.0, 1e-3 * dt, 0.0], [0.0, 0.0, 1e-4 * dt]]
//!     }
//! }
//! /// Range and bearing to a landmark.
//! struct Landmark([f64; 2]);
//! const RB: Angles<2> = Angles::new([false, true]);
//! impl MeasurementModel<3, 2> for Landmark {
//!     fn h<S: Real>(&self, x: &[S; 3]) -> [S; 2] {
//!         let (dx, dy) = (-(x[0] - self.0[0]), -(x[1] - self.0[1]));
//!         [dx.hypot(dy), dy.atan2(dx) - x[2]]
//!     }
//!     fn noise(&self, _x: &[f64; 3]) -> SMat<2, 2> { [[0.01, 0.0], [0.0, 1e-4]] }
//!     fn residual(&self, y: &[f64; 2], p: &[f64; 2]) -> [f64; 2] { RB.difference(y, p) }
//!     fn mean(&self, p: &WeightedPoints<'_, 2>) -> [f64; 2] { RB.mean(p) }
//! }
//! let pose = Angles::new([false, false, true]);
//! let prior = ([0.0, 0.0, 3.1], [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]);
//! let mut ekf = FixedEkf::new(prior.0, prior.1).unwrap().with_space(pose);
//! let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
//! let mut ukf = FixedUkf::new(prior.0, prior.1, points).unwrap().with_space(pose);
//! let landmark = Landmark([-5.0, 0.5]);
//! for _ in 0..20 {
//!     // turning left through θ = π
//!     ekf.predict(&Unicycle, &[1.0, 0.5], 0.1).unwrap();
//!     ukf.predict(&Unicycle, &[1.0, 0.5], 0.1).unwrap();
//!     let y = landmark.h(ekf.mean());
//!     ekf.update(&landmark, &y).unwrap();
//!     ukf.update(&landmark, &y).unwrap();
//! }
//! // the heading went past π and wrapped; both filters followed it
//! assert!(ekf.mean()[2] < 0.0 && (ekf.mean()[2] - ukf.mean()[2]).abs() < 1e-2);
//! ```

mod check;
mod dual;
mod ekf;
mod general;
mod general_run;
mod model;
mod models;
mod run;
mod ukf;

pub use dual::{
    Dual, JacobianCheck, Real, central_difference, central_difference_step, check_jacobian, jacobian,
};
pub use ekf::{FixedEkf, MAX_ITERATIONS};
pub use general::{AsDyn, DynAngles, DynManifold, DynMeasurementModel, DynProcessModel, DynVector, Ekf, Ukf};
pub use general_run::{DynNonlinearFilter, DynNonlinearRun, filter_dyn, rts_smooth_dyn};
pub use model::{Angles, Manifold, MeasurementModel, ProcessModel, Vector, WeightedPoints, wrap_angle};
pub use models::{RangeBearing, Unicycle};
pub use run::{FixedEstimate, NonlinearFilter, NonlinearRun, filter, rts_smooth};
pub use ukf::{FixedUkf, SigmaPoints, SigmaWeights};

#[cfg(test)]
mod tests;
