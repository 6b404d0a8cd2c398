//! Gaussian vectors, conditioning, and least-squares state estimation: the homework's
//! Problem 3, and the API none of OpenCV, filterpy or statrs offers: condition a jointly
//! Gaussian vector on an observation.
//!
//! - [`Gaussian`]: `N(μ, Σ)` validated once; sampling with a passed-in generator,
//!   log-density, Mahalanobis distance, marginals, affine maps.
//! - [`JointGaussian`]: `(X, Y)` from `E[X]`, `E[Y]`, `Σxx`, `Σxy`, `Σyy` (equations 10,
//!   11) or from a prior and a linear measurement `Y = HX + V`; [`JointGaussian::condition`]
//!   is equation (16) with its covariance, through a Cholesky factor of `Σyy`.
//! - [`InformationEstimator`]: the same posterior for `k` stacked measurements in
//!   `O(k·n²)`; [`stationary_car`]: the homework's car, estimate after each measurement.
//! - [`Gaussian::from_samples`]: the sample mean and covariance, for when `Σ` must be
//!   estimated from data.
//!
//! # Why the conditional mean is the least-squares estimate (equations 12–15)
//! Fix the observation `Y = y` and write `E_y[·]` for `E[· | Y = y]`. For a deterministic
//! `z ∈ ℝⁿ`, expand the square and use linearity of the conditional expectation, with
//! `E_y[z] = z`:
//!
//! $$ \mathbb E_y\big\[\lVert X - z \rVert^2\big\] = \mathbb E_y\big\[X^\top X - 2 z^\top X + z^\top z\big\] = \mathbb E_y\[X^\top X\] - 2 z^\top \mathbb E_y\[X\] + z^\top z , $$
//!
//! which is equation (13). As a function of `z` this is a quadratic with gradient
//! `−2 E_y[X] + 2z` and Hessian `2I`, positive definite, so its only stationary point is
//! its global minimum:
//!
//! $$ \nabla_z = 0 \iff z = \mathbb E\[X \mid Y = y\] , $$
//!
//! equation (15). The minimum value is `E_y[XᵀX] − E_y[X]ᵀE_y[X] = tr Cov[X | Y = y]`:
//! the posterior covariance measures exactly the error the estimate cannot remove. Both
//! identities are checked by Monte Carlo in this crate's tests, with a seeded generator.
//!
//! ```
//! use vesta_estimate::{stationary_car, Gaussian};
//! use vesta_estimate::faer::{col, mat, Col};
//! // a car on a 1-D track: prior N(0, 100), a sensor with noise variance 4
//! let prior = Gaussian::new(col![0.0].as_ref(), mat![[100.0]].as_ref()).unwrap();
//! let ys: Vec<Col<f64>> = [5.2, 4.8, 5.1, 4.9].iter().map(|&y| col![y]).collect();
//! let post = stationary_car(&prior, mat![[1.0]].as_ref(), mat![[4.0]].as_ref(), &ys).unwrap();
//! // after k measurements the variance is 1 / (1/100 + k/4)
//! assert!((post[3].cov()[(0, 0)] - 1.0 / (0.01 + 1.0)).abs() < 1e-12);
//! // and the mean the precision-weighted average of the prior and the data
//! assert!((post[3].mean()[0] - (20.0 / 4.0) / (0.01 + 1.0)).abs() < 1e-12);
//! ```

mod error;
mod gaussian;
mod information;
mod joint;

pub use error::{EstimateError, Result};
pub use gaussian::Gaussian;
pub use information::{InformationEstimator, stationary_car};
pub use joint::{CovarianceForm, JointGaussian, LinearUpdate, condition_linear};

// What the public signatures use, so that this crate is the only dependency a user needs.
pub use rand;
pub use vesta_linalg::{Cholesky, LinalgError, faer, simd};

#[cfg(test)]
mod tests;
