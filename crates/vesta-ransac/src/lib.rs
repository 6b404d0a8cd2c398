//! RANSAC (the homework's Problem 2): a generic engine and line, plane and circle models,
//! on `glam` vectors.
//!
//! # The engine
//! [`ransac`] is the homework's procedure: `K` times, pick a minimal random sample, fit
//! the model through it, count the points within the threshold `d`, and keep the model
//! with the largest inlier set. [`RansacParams::new`] gives exactly that; the options add
//! adaptive termination ([`trial_count`]), MSAC scoring, a final least-squares refit (the
//! inliers re-counted against it; both sets are reported), local optimisation, and a
//! minimum inlier count. [`sequential`] extracts several models by removing each one's
//! inliers. The random generator is passed in: a seed gives the same result, bit for
//! bit.
//!
//! A new model needs a [`Model`] (the squared residual of a point) and an [`Estimator`]
//! (sample size, the fit through a minimal sample, the least-squares refit).
//!
//! # The line through two points (Problem 2, question 1)
//! Take `x(t) = t` as the parameter. A straight line through `(x₁, y₁)` with slope
//! `m = (y₂ − y₁)/(x₂ − x₁)` is the set of points with `y − y₁ = m (x − x₁)`, so
//! `y(t) = m (t − x₁) + y₁`, which is equation 7:
//!
//! $$ l(t) = \begin{bmatrix} t \\ m (t - x_1) + y_1 \end{bmatrix}. $$
//!
//! It passes through both points: `l(x₁) = (x₁, y₁)`, and `l(x₂) = (x₂, y₁ + (y₂ − y₁)) =
//! (x₂, y₂)`. (It cannot describe a vertical line, `x₁ = x₂`; [`Line2`] uses the normal
//! form instead, which can.)
//!
//! # The distance to it (Problem 2, question 2)
//! The squared distance from `p` to the point `l(t)` is
//! `f(t) = (t − p_x)² + (m (t − x₁) + y₁ − p_y)²`. Setting `f′(t) = 0`:
//!
//! $$ (t - p_x) + m\,(m (t - x_1) + y_1 - p_y) = 0 \quad\Rightarrow\quad t^* = \frac{p_x + m (p_y - y_1 + m x_1)}{1 + m^2}, $$
//!
//! a minimum since `f″ = 2 (1 + m²) > 0`. Write `e = p_y − y₁ − m (p_x − x₁)`, the
//! vertical gap between `p` and the line; then `t* − p_x = m e / (1 + m²)` and
//! `m (t* − x₁) + y₁ − p_y = −e / (1 + m²)`, so
//!
//! $$ d^2 = f(t^*) = \frac{m^2 e^2 + e^2}{(1 + m^2)^2} = \frac{(p_y - y_1 - m p_x + m x_1)^2}{m^2 + 1}, $$
//!
//! which is equation 8 ([`slope_form_squared_distance`]). It is the normal form's
//! distance with `(a, b, c) = (−m, 1, m x₁ − y₁) / √(m² + 1)`; the tests check the two
//! against each other and against a brute-force minimum over `t`.
//!
//! ```
//! use vesta_ransac::rand::{SeedableRng, rngs::StdRng};
//! use vesta_ransac::{ransac, DVec2, LineEstimator, RansacParams};
//! // ten points on y = 2x + 1 and three outliers
//! let mut pts: Vec<DVec2> = (0..10).map(|i| DVec2::new(i as f64, 2.0 * i as f64 + 1.0)).collect();
//! pts.extend([DVec2::new(3.0, -4.0), DVec2::new(7.0, 30.0), DVec2::new(-2.0, 9.0)]);
//! let fit = ransac(&LineEstimator, &pts, &RansacParams::new(0.1, 50), &mut StdRng::seed_from_u64(1))
//!     .unwrap()
//!     .unwrap();
//! assert_eq!(fit.inliers, (0..10).collect::<Vec<_>>());
//! assert!((fit.model.slope().unwrap() - 2.0).abs() < 1e-12);
//! ```

mod circle;
mod engine;
mod error;
mod line;
mod plane;

pub use circle::{Circle2, CircleEstimator};
pub use engine::{
    Consensus, Estimator, Fit, Model, Point, RansacParams, Scoring, TrialCount, ransac, sequential,
    trial_count,
};

// What the public signatures use, so that this crate is the only dependency a user needs.
pub use error::{RansacError, Result};
pub use glam;
pub use glam::{DVec2, DVec3};
pub use line::{Line2, LineEstimator, slope_form_point, slope_form_squared_distance};
pub use plane::{Plane3, PlaneEstimator};
pub use rand;
/// Which SIMD level the consensus kernels run on, and [`simd::set_max_simd_level`] to pin it.
pub use vesta_linalg::simd;

#[cfg(test)]
mod tests;
