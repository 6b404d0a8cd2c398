//! The small linear-algebra vocabulary that the estimation crates of vesta share.
//!
//! `vesta-linalg` re-exports [`faer`] (so that every vesta crate uses one version of it)
//! and adds the few helpers the estimation code needs, each validating its input and
//! returning a typed [`LinalgError`] instead of panicking or producing NaN:
//!
//! - [`Cholesky`]: `A = L Lᵀ` of a symmetric positive-definite matrix, with solves,
//!   whitening, `xᵀA⁻¹x` and `log det A`, all through triangular solves (never an
//!   explicit inverse); a failure names the pivot that was not positive.
//! - [`symmetrize`], [`quad_form`], [`congruence`] (`A S Aᵀ`, kept exactly symmetric).
//! - [`sample_mean`], [`sample_covariance`] of a set of vectors, one sample per row.
//! - [`dot`], [`weighted_dot`], [`first_non_finite`]: vectorised slice kernels.
//! - [`small`]: fixed-size matrices as arrays, for the tiny matrices of filtering.
//! - [`simd`]: which instruction set the vectorised kernels of every vesta crate run on,
//!   and [`simd::set_max_simd_level`] to pin it (the results are the same bits on every level).
//!
//! Everything here is `f64`: covariances lose positive definiteness in `f32` far too early.
//!
//! ```
//! use vesta_linalg::{faer::mat, sample_covariance, Cholesky};
//! // three samples of a 2-vector
//! let x = mat![[1.0, 2.0], [3.0, 2.0], [5.0, 8.0]];
//! let s = sample_covariance(x.as_ref()).unwrap();
//! assert_eq!(s[(0, 1)], 6.0);
//! // det S = 4·12 − 36 = 12
//! let chol = Cholesky::new(s.as_ref()).unwrap();
//! assert!((chol.log_det() - 12f64.ln()).abs() < 1e-12);
//! ```

pub use faer;

mod check;
mod cholesky;
mod error;
mod kernels;
mod ops;
pub mod simd;
pub mod small;
mod stats;

pub use check::{SYMMETRY_TOL, check_dim, check_finite, check_square, check_symmetric, max_abs};
pub use cholesky::{Cholesky, spd_solve};
pub use error::{LinalgError, Named, Result};
pub use kernels::{dot, first_non_finite, weighted_dot};
pub use ops::{congruence, quad_form, symmetrize};
pub use stats::{sample_covariance, sample_mean};

#[cfg(test)]
mod proptests;
