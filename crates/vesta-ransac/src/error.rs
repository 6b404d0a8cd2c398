//! The error type of `vesta-ransac`.

/// What can go wrong when fitting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RansacError {
    /// Fewer points than a minimal sample.
    #[error("too few points: a minimal sample needs {needed}, got {got}")]
    TooFewPoints {
        /// The minimal sample size of the model.
        needed: usize,
        /// The number of points given.
        got: usize,
    },
    /// A point has a NaN or infinite coordinate.
    #[error("point {index} is not finite")]
    NonFinite {
        /// Index of the first such point.
        index: usize,
    },
    /// A parameter is out of its range (a threshold that is not finite and positive, a
    /// probability outside `[0, 1]`, no iterations).
    #[error("invalid parameter {what}: {value}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// The value given.
        value: f64,
    },
}

/// `Result` with [`RansacError`].
pub type Result<T, E = RansacError> = core::result::Result<T, E>;
