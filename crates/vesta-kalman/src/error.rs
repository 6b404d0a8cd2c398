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
    /// One filter of a [`KalmanBank`](crate::KalmanBank) was given bad input (a NaN or
    /// infinite measurement or input); the call changed nothing.
    #[error("filter {filter} at step {step}: {error}")]
    InFilter {
        /// The filter's index in the bank.
        filter: usize,
        /// The step of the call (0 for a single step).
        step: usize,
        /// What was wrong, as [`FixedKalman`](crate::FixedKalman) reports it (a field of
        /// its own rather than the error's `source()`, as the message already says it).
        error: Box<KalmanError>,
    },
    /// Some filters of a [`KalmanBank`](crate::KalmanBank) failed numerically (an
    /// innovation covariance that is not positive definite, an overflow): each failure is
    /// the error [`FixedKalman`](crate::FixedKalman) gives for that filter's step. Each kept
    /// the estimate it had before the failing step; **every other filter took its steps**.
    #[error("{}", failures_message(.failures))]
    FiltersFailed {
        /// Every failure, in the order of steps and then filters.
        failures: Vec<FilterFailure>,
    },
    /// A [`KalmanBank`](crate::KalmanBank) was used against the way it was set up (a
    /// per-filter system given to a bank that shares one, a filter of another covariance
    /// form).
    #[error("filter bank: {what}")]
    Bank {
        /// What was asked.
        what: &'static str,
    },
    /// An unscented filter's sigma point does not stand where its offset from the mean
    /// says, on the state's manifold: an offset along an angle past ±π wraps around. The
    /// covariance is too wide along that component for the unscented transform (a heading
    /// known to no better than about `π/√c` radians).
    #[error(
        "sigma point offset {offset} along state component {index} wraps on the state's manifold: the covariance is too wide there for sigma points"
    )]
    SigmaPointsWrap {
        /// The state component.
        index: usize,
        /// The offset `±√c L_ij` along it.
        offset: f64,
    },
    /// An index past the last filter of a [`KalmanBank`](crate::KalmanBank).
    #[error("no filter {index} in a bank of {len}")]
    NoSuchFilter {
        /// The index asked for.
        index: usize,
        /// The number of filters.
        len: usize,
    },
}

/// One filter's failure in a step of a [`KalmanBank`](crate::KalmanBank).
#[derive(Debug, Clone, PartialEq)]
pub struct FilterFailure {
    /// The filter's index in the bank.
    pub filter: usize,
    /// The step at which it failed (0 for a single step).
    pub step: usize,
    /// What [`FixedKalman`](crate::FixedKalman) reports for the same step.
    pub error: KalmanError,
}

fn failures_message(failures: &[FilterFailure]) -> String {
    match failures.first() {
        None => "no filter failed".to_string(),
        Some(f) => format!(
            "{} filter step(s) failed and kept their estimate, the others stepped; the first: filter {} at step {}: {}",
            failures.len(),
            f.filter,
            f.step,
            f.error
        ),
    }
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
