//! The Kalman filter (the homework's Problem 4): prediction and update with a control
//! input, whole or partial measurements, innovation statistics and likelihoods; whole
//! sequences, the Rauch–Tung–Striebel smoother, NEES for consistency checks; simulation;
//! a fixed-size fast path for few-state systems; a bank of many such filters stepped
//! together; and, beyond the homework, the extended and unscented filters
//! ([`nonlinear`]).
//!
//! # The model and the conventions
//! A [`LinearSystem`] (equations 17–19):
//!
//! $$ x_{k+1} = A x_k + B u_k + w_k, \qquad y_k = C x_k + v_k, \qquad w_k \sim \mathcal N(0, \Sigma_w),\ v_k \sim \mathcal N(0, \Sigma_v). $$
//!
//! `μ_{k|j}` and `Σ_{k|j}` are the mean and covariance of `X_k` given `y_0, …, y_j`
//! (equations 20 and 21). A run starts from the prior `x_{0|−1}` and at each step updates
//! with `y_k`, then predicts to `k + 1` ([`filter`]).
//!
//! # One step ahead (Problem 4, questions 1 and 2)
//! Write `X_1 = A X_0 + B u_0 + W_0`, with `W_0` independent of `X_0` and of `y_0`
//! (it is drawn after `y_0 = C X_0 + V_0`, and independent of `V_0`). Conditioning on
//! `y_0` is linear in what is random, and `E[W_0 | y_0] = E[W_0] = 0`, so
//!
//! $$ \mu_{1|0} = \mathbb E[X_1 \mid y_0] = A\,\mathbb E[X_0 \mid y_0] + B u_0 + \mathbb E[W_0 \mid y_0] = A \mu_{0|0} + B u_0 \quad (22). $$
//!
//! Then `X_1 − μ_{1|0} = A (X_0 − μ_{0|0}) + W_0`, and expanding the outer product, the
//! cross terms `E[A (X_0 − μ_{0|0}) W_0ᵀ | y_0] = A E[X_0 − μ_{0|0} | y_0] E[W_0]ᵀ`
//! vanish by independence, leaving
//!
//! $$ \Sigma_{1|0} = A\,\mathbb E[(X_0 - \mu_{0|0})(X_0 - \mu_{0|0})^\top \mid y_0]\,A^\top + \mathbb E[W_0 W_0^\top] = A \Sigma_{0|0} A^\top + \Sigma_w \quad (25). $$
//!
//! The same argument at step `k` gives [`KalmanFilter::predict`] (equations 26 and 27),
//! and the update (28 and 29) is Problem 3's conditioning applied to the joint of `X_k`
//! and `y_k`: `Σxy = Σ Cᵀ`, `Σyy = C Σ Cᵀ + Σv`. The tests check 22 and 25 by Monte
//! Carlo with a seeded generator, and check the filter against conditioning the stacked
//! joint Gaussian of a whole trajectory with `vesta-estimate`.
//!
//! # Covariance form
//! The default is the Joseph form (see [`CovarianceForm`]): it keeps `Σ` symmetric
//! positive semi-definite under rounding over arbitrarily long runs, which the form of
//! equation 29 (a difference) does not guarantee, for two extra `n × n` products.
//!
//! # Three paths
//! [`KalmanFilter`] works with faer matrices of any size, calling
//! [`vesta_estimate::condition_linear`] for the update. [`FixedKalman`] runs the same
//! equations on arrays with compile-time sizes, for the few-state systems where a general
//! library's per-call overhead is most of the cost. [`KalmanBank`] runs many independent
//! `FixedKalman`s of the same sizes together (a multi-target tracker's tracks, a fleet),
//! one filter per SIMD lane and, with the feature `rayon`, across threads; see
//! [`KalmanBank`] for what it computes and how it fails.
//!
//! # Nonlinear models
//! [`nonlinear`] holds the extended ([`nonlinear::FixedEkf`], [`nonlinear::Ekf`]) and
//! unscented ([`nonlinear::FixedUkf`], [`nonlinear::Ukf`]) filters for models written as
//! traits, with Jacobians by automatic differentiation and states and measurements that
//! hold angles; the EKF's update runs this crate's linear update with `C = H`.
//!
//! ```
//! use vesta_kalman::faer::{col, mat};
//! use vesta_kalman::rand::{SeedableRng, rngs::StdRng};
//! use vesta_kalman::{filter, rts_smooth, Gaussian, KalmanFilter, LinearSystem, Observation};
//! // a 1-D constant-velocity target, position measured
//! let dt = 0.1;
//! let sys = LinearSystem::new(mat![[1.0, dt], [0.0, 1.0]].as_ref(), None, mat![[1.0, 0.0]].as_ref(),
//!     mat![[1e-4, 0.0], [0.0, 1e-2]].as_ref(), mat![[0.25]].as_ref()).unwrap();
//! let prior = Gaussian::new(col![0.0, 1.0].as_ref(), mat![[1.0, 0.0], [0.0, 1.0]].as_ref()).unwrap();
//! let sim = sys.simulate(&prior, 50, |_| None, &mut StdRng::seed_from_u64(1)).unwrap();
//! let obs: Vec<Observation> = sim.measurements.into_iter().map(Observation::Full).collect();
//! let run = filter(KalmanFilter::new(&prior), |_| &sys, |_| None, &obs).unwrap();
//! let smoothed = rts_smooth(&run, |_| &sys).unwrap();
//! // the smoother knows at least as much as the filter
//! assert!(smoothed[10].cov[(0, 0)] <= run.filtered[10].cov[(0, 0)]);
//! ```

mod bank;
mod error;
mod filter;
mod fixed;
pub mod nonlinear;
mod run;
mod stats;
mod system;

pub use bank::{BANK_LANES, BankStructure, KalmanBank};
pub use error::{FilterFailure, KalmanError, Result};
pub use filter::{Innovation, KalmanFilter, StateEstimate};
pub use fixed::{FixedInnovation, FixedKalman, FixedSystem};
pub use run::{FilterRun, Observation, filter, rts_smooth};
pub use stats::{MAX_CHI_SQUARE_DOF, chi_square_quantile};
pub use system::{ConstantVelocity, Control, LinearSystem, Simulation};

// What the public signatures use, so that this crate is the only dependency a user needs.
pub use rand;
pub use vesta_estimate::{CovarianceForm, EstimateError, Gaussian};
pub use vesta_linalg::small::{self, SMat, SVec};
pub use vesta_linalg::{Cholesky, LinalgError, faer, simd};

#[cfg(test)]
mod tests;
