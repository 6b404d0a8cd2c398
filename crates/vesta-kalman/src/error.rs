//! The error type of `vesta-kalman`.

use vesta_estimate::EstimateError;
use vesta_linalg::LinalgError;

/// What can go wrong when building a system or filtering with it.
///
/// At most two levels deep: a matrix or vector problem is a [`KalmanError::Linalg`]
/// naming the argument at fault (`"Σw"`, `"C"`, `"measurement y"`, `"innovation
/// covariance S"`), whatever layer found it; a problem only a Gaussian has (a
/// covariance with a negative eigenvalue) is a [`KalmanError::Estimate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KalmanError {
    /// A matrix or vector is unusable: a size mismatch
    /// ([`LinalgError::DimensionMismatch`]), a NaN or infinite entry
    /// ([`LinalgError::NonFinite`]), a covariance that is not symmetric, or an
    /// innovation or predicted covariance that is not positive definite (naming the
    /// failing pivot).
    #[error(transparent)]
    Linalg(LinalgError),
    /// A covariance that is not positive semi-definite, or another failure particular to
    /// Gaussians (never wraps a [`LinalgError`]: those are [`KalmanError::Linalg`]).
    #[error(transparent)]
    Estimate(EstimateError),
    /// A model parameter out of its range.
    #[error("invalid parameter {what}: {value}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A sequence operation was given sequences of different lengths, or none.
    #[error("sequence length mismatch: {what}")]
    Sequence {
        /// What disagreed.
        what: &'static str,
    },
}

impl From<LinalgError> for KalmanError {
    fn from(e: LinalgError) -> Self {
        Self::Linalg(e)
    }
}

impl From<EstimateError> for KalmanError {
    /// Flattens `EstimateError::Linalg(e)` into `KalmanError::Linalg(e)`.
    fn from(e: EstimateError) -> Self {
        match e {
            EstimateError::Linalg(e) => Self::Linalg(e),
            other => Self::Estimate(other),
        }
    }
}

/// `Result` with [`KalmanError`].
pub type Result<T, E = KalmanError> = core::result::Result<T, E>;

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    Ok(vesta_linalg::check_dim(what, expected, got)?)
}

/// Checks that every value of a vector is finite.
pub(crate) fn check_finite(what: &'static str, x: impl IntoIterator<Item = f64>) -> Result<()> {
    match x.into_iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(row) => Err(LinalgError::NonFinite { what, row, col: 0 }.into()),
    }
}
