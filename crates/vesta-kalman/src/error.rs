//! The error type of `vesta-kalman`.

use vesta_estimate::EstimateError;
use vesta_linalg::LinalgError;

/// What can go wrong when building a system or filtering with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KalmanError {
    /// A covariance or a Gaussian was invalid, or conditioning failed (for example an
    /// innovation covariance that is not positive definite, naming the failing pivot).
    #[error(transparent)]
    Estimate(#[from] EstimateError),
    /// Operands disagree in size.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which operand.
        what: &'static str,
        /// The size needed.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A matrix, input or measurement holds NaN or an infinity. (A missing measurement
    /// is said explicitly, with `None`, never with NaN.)
    #[error("{what} is not finite")]
    NonFinite {
        /// Which operand.
        what: &'static str,
    },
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
        Self::Estimate(EstimateError::Linalg(e))
    }
}

/// `Result` with [`KalmanError`].
pub type Result<T, E = KalmanError> = core::result::Result<T, E>;

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got { Ok(()) } else { Err(KalmanError::DimensionMismatch { what, expected, got }) }
}

pub(crate) fn check_finite(what: &'static str, x: impl IntoIterator<Item = f64>) -> Result<()> {
    if x.into_iter().all(f64::is_finite) { Ok(()) } else { Err(KalmanError::NonFinite { what }) }
}
